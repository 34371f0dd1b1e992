"""The leg posture benchmark from YAML (crabster_plan.posture.leg): validation, symmetry, optimiser vs grid,
outputs and the command line."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from crabster_plan.cli import main
from crabster_plan.io.errors import InputError
from crabster_plan.model.environment import bearing_from
from crabster_plan.posture import leg as lp
from crabster_plan.posture import search as ps
from crabster_plan.posture.sweep import SweepResult

ROOT = Path(__file__).resolve().parents[2]
ROBOT = (ROOT / "problems" / "robots" / "cr6000.yaml").as_posix()
DEG = math.pi / 180.0

SMALL = """kind: leg_postures
name: small
robot: ROBOT
leg: LEG
nominal_deg: {hip_yaw: 0, hip_pitch: 0, knee: -45, roll: 0}
foot: {height: nominal, kind: equal}
velocities:
  - {name: yaw_pitch, qd_rad_s: {hip_yaw: 1.0, hip_pitch: 0.5}}
searches:
  - {name: free, quantity: drag_torque, foot: false, seeds: {samples: 512, best: 3, random: 2}}
  - {name: standing, quantity: drag_torque, seeds: {samples: 512, best: 3, random: 2}}
  - {name: hold, quantity: holding_torque, flow_m_s: FLOW, seeds: {samples: 512, best: 3, random: 2}}
sweeps:
  - name: pk
    quantity: drag_torque
    velocity: yaw_pitch
    axes:
      - {joint: hip_pitch, from_deg: -45, to_deg: 90, step_deg: 5}
      - {joint: knee, from_deg: -120, to_deg: 60, step_deg: 5}
  - name: knee_line
    quantity: drag_torque
    velocity: yaw_pitch
    axes: [{joint: knee, from_deg: -120, to_deg: 60, step_deg: 5}]
currents:
  - {name: cur, quantity: holding_torque, speeds_m_s: [0.4], from_deg: [315, 45]}
"""


def _text(leg: str = "rear_left", flow=(-0.3, 0.4, 0.0)) -> str:
    return SMALL.replace("ROBOT", ROBOT).replace("LEG", leg).replace("FLOW", str(list(flow)))


def _write(tmp_path: Path, name: str, leg: str = "rear_left", flow=(-0.3, 0.4, 0.0), text: str | None = None) -> Path:
    p = tmp_path / name
    p.write_text(text if text is not None else _text(leg, flow), encoding="utf-8")
    return p


@pytest.fixture(scope="module")
def left(tmp_path_factory):
    path = _write(tmp_path_factory.mktemp("lp"), "left.yaml")
    problem = lp.load_problem(path)
    return problem, lp.solve_all(problem, progress=False)


def _by(results, cls, name=None):
    out = [r for r in results if isinstance(r, cls)]
    if name is not None:
        out = [r for r in out if (r.search if cls is lp.SearchCase else r.spec.name) == name]
    return out[0]


def test_problem_is_validated_in_si(left):
    problem, _ = left
    assert problem.nominal == pytest.approx((0.0, 0.0, -45 * DEG, 0.0))
    assert problem.velocity("yaw_pitch").qd == (1.0, 0.5, 0.0, 0.0)  # rad/s, not converted
    assert problem.searches[2].flow == (-0.3, 0.4, 0.0)
    assert problem.foot.kind == "equal"
    assert problem.foot.height == pytest.approx(float(ps.foot_height(problem.model(), np.array(problem.nominal))[0]))
    assert [j[0] for j in lp.jobs(problem)] == ["search", "search", "search", "sweep", "sweep", "current"]


@pytest.mark.parametrize(("edit", "key", "expected"), [
    (("knee: -45", "knees: -45"), "nominal_deg.knees", "no joint 'knees'"),
    (("knee: -45", "knee: -150"), "nominal_deg.knee", "outside its limits"),
    (("velocity: yaw_pitch", "velocity: yaw"), "sweeps[0].velocity", "no velocity case 'yaw'"),
    (("quantity: holding_torque, speeds", "quantity: drag_torque, speeds"), "currents[0].quantity",
     "expected one of"),
    (("step_deg: 5}\n      - {joint: knee", "step_deg: -5}\n      - {joint: knee"), "sweeps[0].axes[0].step_deg",
     "> 0"),
    (("name: hold,", "name: free,"), "searches[2].name", "appears twice"),
    (("seeds: {samples: 512, best: 3, random: 2}}\n  - {name: standing",
      "seedz: {samples: 512}}\n  - {name: standing"), "searches[0].seedz", "did you mean 'seeds'"),
])
def test_bad_input_names_file_key_and_expectation(tmp_path, edit, key, expected):
    text = _text()
    assert edit[0] in text, edit[0]
    path = _write(tmp_path, "bad.yaml", text=text.replace(edit[0], edit[1], 1))
    with pytest.raises(InputError) as err:
        lp.load_problem(path)
    msg = str(err.value)
    assert str(path) in msg and key in msg and expected in msg


def test_a_line_of_the_map_equals_the_1d_sweep(left):
    _, results = left
    grid, line = (r for r in results if isinstance(r, SweepResult))
    assert grid.value.shape == (28, 37) and line.value.shape == (37,)
    row = int(np.flatnonzero(np.isclose(grid.grids[0], 0.0))[0])  # hip_pitch = 0, the 1-D sweep's posture
    np.testing.assert_allclose(grid.value[row], line.value, rtol=1e-12)
    assert line.value.max() > 1.0


def test_optimiser_is_no_worse_than_the_grid_and_meets_its_constraints(left):
    problem, results = left
    model = problem.model()
    grid = next(r for r in results if isinstance(r, SweepResult) and len(r.grids) == 2)
    free = _by(results, lp.SearchCase, "free")
    standing = _by(results, lp.SearchCase, "standing")
    # the free search ranges over every joint, the map over two of them with the others at 0: a superset
    assert free.best.value <= float(grid.value.min()) + 1e-9
    assert free.best.value <= free.sample_best + 1e-12
    assert standing.best.value <= standing.sample_best + 1e-12
    assert standing.best.value <= standing.nominal_value
    assert free.best.value <= standing.best.value + 1e-9  # the foot constraint can only cost
    lo, hi = ps.search_box(model)
    for case in (free, standing, _by(results, lp.SearchCase, "hold")):
        for o in case.result.optima:
            assert np.all(o.q >= lo - 1e-9) and np.all(o.q <= hi + 1e-9)
            # re-evaluated independently of the search's bookkeeping
            c = ps.Conditions(flow=problem.searches[2].flow if case.search == "hold" else (0.0, 0.0, 0.0),
                              qd_dir=problem.velocity("yaw_pitch").qd if case.quantity == "drag_torque" else None)
            assert ps.evaluate(model, case.quantity, o.q, c)["value"][0] == pytest.approx(o.value, rel=1e-9)
    for o in standing.result.optima:
        assert float(ps.foot_height(model, o.q)[0]) == pytest.approx(problem.foot.height, abs=1e-6)
    assert 0.0 < standing.saving < 1.0


def test_mirrored_legs_give_mirrored_optima(tmp_path, left):
    """rear_right is rear_left reflected in the body's x-z plane: with the current reflected too (vy -> -vy)
    the best holding posture is reflected (hip yaw and roll change sign) and holds with the same torque."""
    problem_l, results_l = left
    path = _write(tmp_path, "right.yaml", leg="rear_right", flow=(-0.3, -0.4, 0.0))
    problem_r = lp.load_problem(path)
    results_r = lp.solve_all(problem_r, progress=False)
    a, b = _by(results_l, lp.SearchCase, "hold"), _by(results_r, lp.SearchCase, "hold")
    assert a.nominal_value == pytest.approx(b.nominal_value, rel=1e-10)
    assert a.best.value == pytest.approx(b.best.value, rel=1e-6)
    mirror = np.array([-1.0, 1.0, 1.0, -1.0])
    model_r = problem_r.model()
    reflected = ps.evaluate(model_r, "holding_torque", a.best.q * mirror,
                            ps.Conditions(flow=(-0.3, -0.4, 0.0)))["value"][0]
    assert reflected == pytest.approx(a.best.value, rel=1e-9)
    # a current from the opposite side (from 315 <-> 45 deg, flowing towards 135 <-> 225) mirrors the best
    # posture of one leg
    cur = _by(results_l, lp.CurrentResult).cases
    assert sorted(bearing_from(c.direction_deg) for c in cur) == [45.0, 315.0]
    c135, c225 = (next(c for c in cur if c.direction_deg == d) for d in (135.0, 225.0))
    # the two local searches agree to their tolerance (1.6e-4 apart with the relative-flow added mass)
    assert c135.best.value == pytest.approx(c225.best.value, rel=1e-3)


def test_run_writes_tables_figures_and_summary(tmp_path, left):
    path = _write(tmp_path, "left.yaml")
    out = tmp_path / "out"
    assert main(["postures", str(path), "-o", str(out), "--workers", "2"]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["best_postures.png", "currents.csv", "currents.png", "knee_line.csv", "knee_line.png", "pk.csv",
                     "pk.png", "searches.csv", "summary.md"]
    # plot redraws best_postures.png from searches.csv through the run's own path (the run draws from the table it
    # writes): the same bytes; the folder does not name its problem, so --problem is needed
    drawn = (out / "best_postures.png").read_bytes()
    assert main(["plot", str(out)]) == 2
    assert main(["plot", str(out), "--problem", str(path)]) == 0
    assert (out / "best_postures.png").read_bytes() == drawn
    assert sorted(p.name for p in out.iterdir()) == names
    rows = list(csv.DictReader((out / "searches.csv").open()))
    _, results = left
    standing = _by(results, lp.SearchCase, "standing")
    best = next(r for r in rows if r["search"] == "standing" and r["rank"] == "1")
    # two processes give the serial run's numbers
    assert float(best["value"]) == pytest.approx(standing.best.value, rel=1e-8)
    pk = list(csv.reader((out / "pk.csv").open()))
    assert len(pk) == 1 + 28 and len(pk[0]) == 1 + 37
    grid = next(r for r in results if isinstance(r, SweepResult) and len(r.grids) == 2)
    assert float(pk[1 + 9][1 + 24]) == pytest.approx(grid.value[9, 24], rel=1e-7)
    line = list(csv.DictReader((out / "knee_line.csv").open()))
    assert len(line) == 37 and float(line[0]["knee_deg"]) == -120.0
    d = np.array([float(line[5][f"D_{j}"]) for j in ("hip_yaw", "hip_pitch", "knee", "roll")])
    assert np.linalg.norm(d) == pytest.approx(float(line[5]["value"]), rel=1e-8)  # value = |D|
    text = (out / "summary.md").read_text()
    assert "| standing | yaw_pitch | drag_torque [N m] |" in text and "jobs in" in text
    assert (out / "pk.png").read_bytes()[:4] == b"\x89PNG"


def test_validate_and_errors_from_the_command_line(tmp_path, capsys):
    path = _write(tmp_path, "left.yaml")
    assert main(["validate", str(path)]) == 0
    out = capsys.readouterr().out
    assert "leg posture benchmark small (rear_left, 4 joints): 3 search cases, 2 sweeps, 2 current" in out
    bad = _write(tmp_path, "bad.yaml", text=path.read_text().replace("leg: rear_left", "leg: rear_centre"))
    assert main(["postures", str(bad), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "leg" in err[0] and "rear_left" in err[0]

