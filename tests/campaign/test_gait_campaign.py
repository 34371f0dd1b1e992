"""Gait campaigns at the level of the campaign file (no gait is solved here: a solve takes half a minute): the
cases a speed-and-bearing parameter on a gait's ``current`` block expands into, read back by the gait's own
reader; the endurance study off in the cases unless the campaign asks; bad gait campaigns refused in one line
before any work, by ``campaign`` and by ``validate``. The figures read back from a finished gait folder are
tested in tests/gait/test_gait_run.py, on its solved hexapod."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from crabster_plan.campaign.kinds import KINDS
from crabster_plan.campaign.spec import expand, load_campaign, validate_cases, write_case_inputs
from crabster_plan.cli import main
from crabster_plan.gait.problem import load_gait_problem

ROOT = Path(__file__).resolve().parents[2]
HEXAPOD = ROOT / "tests" / "gait" / "hexapod_tripod.yaml"
ENDURANCE = {"max_speed_m_s": 0.6, "tolerance_m_s": 0.05}


def write_gait_base(folder: Path, **changes) -> Path:
    """The test hexapod's tripod (its robot by absolute path), with ``changes`` to its top-level keys (None
    removes one)."""
    data = yaml.safe_load(HEXAPOD.read_text())
    data["robot"] = str(HEXAPOD.parent / data["robot"])
    for k, v in changes.items():
        if v is None:
            data.pop(k, None)
        else:
            data[k] = v
    path = folder / "gait.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def write_gait_campaign(folder: Path, parameters: dict, base: dict | None = None, **extra) -> Path:
    write_gait_base(folder, **(base or {}))
    doc = {"kind": "campaign", "name": "gait_campaign", "base": "gait.yaml", "parameters": parameters, **extra}
    path = folder / "campaign.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def case_problems(camp: Path, tmp: Path):
    c = load_campaign(camp)
    cases = expand(c)
    validate_cases(c, cases)
    return c, cases, [load_gait_problem(write_case_inputs(cs, tmp / "inputs" / cs.id)) for cs in cases]


CURRENT = {"current": {"key": "current", "speed_m_s": [0.0, 0.2], "bearing_deg": [0, 90, 200]}}


def test_a_current_parameter_sets_the_gait_s_current_block_and_its_reader_agrees(tmp_path):
    camp = write_gait_campaign(tmp_path, CURRENT)
    c, cases, problems = case_problems(camp, tmp_path)
    assert c.kind == "gait" and c.metrics == KINDS["gait"].default_metrics
    assert [cs.values for cs in cases] == [{"current.speed_m_s": s, "current.bearing_deg": b}
                                           for s in (0.0, 0.2) for b in (0, 90, 200)]
    for cs, p in zip(cases, problems, strict=True):
        s, b = cs.values["current.speed_m_s"], math.radians(cs.values["current.bearing_deg"])
        # the water comes FROM the bearing (0 from ahead, 90 from the left): it flows towards -(cos b, sin b)
        np.testing.assert_allclose(p.environment.current_world, [-s * math.cos(b), -s * math.sin(b), 0.0],
                                   atol=1e-15)
        assert cs.problem["current"] == {"speed_m_s": s, "from_deg": cs.values["current.bearing_deg"] if s else 0}
        # everything else is the base's
        assert {k: v for k, v in cs.problem.items() if k != "current"} == \
            {k: v for k, v in yaml.safe_load((tmp_path / "gait.yaml").read_text()).items() if k != "current"}
    # still water from any bearing is one case; the other three are three
    assert len({cs.id for cs in cases}) == 4
    assert len({cs.id for cs in cases if cs.values["current.speed_m_s"] == 0.0}) == 1


def test_a_still_water_base_gets_a_current_block(tmp_path):
    camp = write_gait_campaign(tmp_path, {"current": {"key": "current", "speed_m_s": [0.25], "bearing_deg": [90]}},
                               base={"current": None})
    _, _, (p,) = case_problems(camp, tmp_path)
    np.testing.assert_allclose(p.environment.current_world, [0.0, -0.25, 0.0], atol=1e-15)  # from the left


def test_the_endurance_study_is_off_in_the_cases_unless_the_campaign_asks(tmp_path):
    params = {"mu": {"key": "seabed.friction", "values": [0.4, 0.6]}}
    off_dir, on_dir = tmp_path / "off", tmp_path / "on"
    off_dir.mkdir()
    on_dir.mkdir()
    _, off_cases, off = case_problems(write_gait_campaign(off_dir, params, base={"endurance": ENDURANCE}), off_dir)
    assert [p.endurance for p in off] == [None, None]
    assert [p.friction for p in off] == [0.4, 0.6]
    _, on_cases, on = case_problems(write_gait_campaign(on_dir, params, base={"endurance": ENDURANCE},
                                                        case_outputs={"endurance": True}), on_dir)
    assert [p.endurance for p in on] == [(0.6, 0.05), (0.6, 0.05)]
    # the study is in the cases' problems, so the ids tell the two apart (a resumed campaign recomputes)
    assert not {cs.id for cs in off_cases} & {cs.id for cs in on_cases}
    # with it asked for, a parameter may vary the study itself
    vary = {"vmax": {"key": "endurance.max_speed_m_s", "values": [0.5, 0.8]}}
    _, _, ps = case_problems(write_gait_campaign(tmp_path, vary, base={"endurance": None},
                                                 case_outputs={"endurance": True}), tmp_path)
    assert [p.endurance for p in ps] == [(0.5, 0.02), (0.8, 0.02)]  # the reader's default tolerance


def test_the_gait_kind_s_metrics(tmp_path):
    kind = KINDS["gait"]
    assert set(kind.default_metrics) <= set(kind.metrics) and set(kind.larger_is_better) <= set(kind.metrics)
    assert {"cost_of_transport_J_m", "peak_torque_ratio", "peak_friction_usage"} == set(kind.default_metrics)
    assert "min_tipover_margin_m" in kind.larger_is_better and "cost_of_transport_J_m" not in kind.larger_is_better
    camp = write_gait_campaign(tmp_path, CURRENT, summary={"metrics": ["mean_electrical_power_W"],
                                                           "pareto": ["cost_of_transport_J_m",
                                                                      "min_tipover_margin_m"]})
    c = load_campaign(camp)
    assert c.metrics == ("mean_electrical_power_W",) and c.pareto == ("cost_of_transport_J_m", "min_tipover_margin_m")


BAD = [
    ({"v": {"key": "current.speed_m_s", "values": [-0.1]}}, {}, {}, "case 0 (v=-0.1): current.speed_m_s"),
    ({"v": {"key": "motion.sped_m_s", "values": [0.1]}}, {}, {}, "sped_m_s"),
    ({"n": {"key": "transcription.intervals", "values": [13]}}, {}, {},
     "case 0 (n=13): transcription.intervals: expected a multiple of 2"),
    ({"v": {"key": "endurance.max_speed_m_s", "values": [0.5]}}, {"endurance": ENDURANCE}, {},
     "parameters.v.key"),
    ({"v": {"key": "seabed.friction", "values": [0.5]}}, {}, {"case_outputs": {"endurance": True}},
     "case_outputs.endurance"),
    ({"v": {"key": "seabed.friction", "values": [0.5]}}, {}, {"summary": {"metrics": ["drag_energy_J"]}},
     "summary.metrics[0]"),
    ({"peak_friction_usage": {"key": "seabed.friction", "values": [0.5]}}, {}, {},
     "is a column of the results table"),
    ({"v": {"key": "seabed.friction", "values": [0.5]}}, {}, {"warm_start": "v"}, "warm_start"),
]


@pytest.mark.parametrize("params, base, extra, expect", BAD)
def test_bad_gait_campaigns_get_one_line_and_exit_2(tmp_path, capsys, params, base, extra, expect):
    camp = write_gait_campaign(tmp_path, params, base=base, **extra)
    for argv in (["campaign", str(camp), "-o", str(tmp_path / "out"), "--quiet"], ["validate", str(camp)]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and expect in err[0] and str(camp) in err[0], err
    assert not (tmp_path / "out").exists()  # nothing ran, nothing was written


def test_only_a_gait_campaign_has_an_endurance_case_output(tmp_path, capsys):
    base = yaml.safe_load((ROOT / "problems" / "rear_leg_swing.yaml").read_text())
    base["robot"] = str(ROOT / "problems" / "robots" / "cr6000_rear_leg.yaml")
    (tmp_path / "plan.yaml").write_text(yaml.safe_dump(base))
    doc = {"kind": "campaign", "name": "p", "base": "plan.yaml", "case_outputs": {"endurance": True},
           "parameters": {"d": {"key": "task.duration_s", "values": [2.0]}}}
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(doc))
    assert main(["validate", str(tmp_path / "c.yaml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "case_outputs.endurance" in err[0] and "plan" in err[0], err


def test_validate_reads_the_gait_campaign_example_and_each_of_its_cases(capsys):
    example = ROOT / "docs" / "examples" / "campaign_gait.yaml"
    assert main(["validate", str(example)]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1 and "ok: campaign campaign_gait_example: 9 parameter sets" in out[0]
    assert "9 distinct gait cases" in out[0], out
