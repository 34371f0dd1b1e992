"""The whole-robot stance study from YAML (crabster_plan.posture.stance_problem): validation, mirrored currents,
optimised against nominal, outputs and the command line."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from crabster_plan.cli import main
from crabster_plan.io.errors import InputError
from crabster_plan.model.constants import DEG
from crabster_plan.model.environment import current_from
from crabster_plan.posture import stance_problem as sp
from crabster_plan.posture.stance import evaluate_stance, mirror_stance

ROOT = Path(__file__).resolve().parents[2]
ROBOT = (ROOT / "problems" / "robots" / "cr6000.yaml").as_posix()

SMALL = """kind: stance
name: small
robot: ROBOT
nominal: {height_m: 1.0, reach_m: 1.05}
friction: 0.5
bounds: {height_m: [0.6, 1.4], roll_deg: 15, pitch_deg: 15}
cases:
  - {name: left, speed_m_s: 0.5, from_deg: 90, objective: tipover_margin}
  - {name: right, speed_m_s: 0.5, from_deg: 270, objective: tipover_margin}
sweep: {objective: drag_force, speeds_m_s: [0.2, 0.4], from_deg: [0, 90]}
"""


def _write(tmp_path: Path, text: str = SMALL, name: str = "stance.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text.replace("ROBOT", ROBOT), encoding="utf-8")
    return p


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("stance")
    return sp.run(_write(tmp), tmp / "out", progress=False), tmp / "out"


def test_problem_is_validated(tmp_path):
    p = sp.load_problem(_write(tmp_path))
    assert [c.name for c in p.cases] == ["left", "right"]
    assert p.sweep.speeds == (0.2, 0.4) and p.attitude_bounds_deg == (15.0, 15.0)
    # from_deg is where the water comes from: 0 = from ahead, flowing towards -x
    assert current_from(0.5, 0.0) == pytest.approx([-0.5, 0.0, 0.0], abs=1e-15)
    assert current_from(0.5, 90.0) == pytest.approx([0.0, -0.5, 0.0], abs=1e-15)


def test_current_profile_is_read(tmp_path):
    """``fluid.profile`` of a stance: the current over the seabed, the model the jobs share built with it."""
    text = SMALL + "fluid: {profile: {kind: log_law, reference_height_m: 2.0, roughness_m: 0.02}}\n"
    p = sp.load_problem(_write(tmp_path, text))
    assert (p.profile.kind, p.profile.reference_height, p.profile.roughness) == ("log_law", 2.0, 0.02)
    assert sp.stance_model(p.robot, p.profile).profile == p.profile
    assert sp.load_problem(_write(tmp_path, SMALL, "plain.yaml")).profile.uniform
    with pytest.raises(InputError, match=r"fluid\.profile\.kind"):
        sp.load_problem(_write(tmp_path, SMALL + "fluid: {profile: {kind: quadratic}}\n", "bad.yaml"))


@pytest.mark.parametrize(("edit", "key", "expected"), [
    (("friction: 0.5", "friction: -0.5"), "friction", "> 0"),
    (("objective: tipover_margin}\n  - {name: right", "objective: tipover}\n  - {name: right"),
     "cases[0].objective", "expected one of"),
    (("height_m: [0.6, 1.4]", "height_m: [1.4, 0.6]"), "bounds.height_m", "lower < upper"),
    (("nominal: {height_m: 1.0", "nominal: {height_m: 2.0"), "nominal.height_m", "within bounds"),
    (("sweep: {objective", "sweep: {objectives"), "sweep.objectives", "unknown key"),
    (("robot: ROBOT", "robot: ROBOT_missing.yaml"), "robot", "robot file not found"),
])
def test_bad_input_names_file_key_and_expectation(tmp_path, edit, key, expected):
    assert edit[0] in SMALL
    path = _write(tmp_path, SMALL.replace(edit[0], edit[1], 1))
    with pytest.raises(InputError) as err:
        sp.load_problem(path)
    msg = str(err.value)
    assert str(path) in msg and key in msg and expected in msg


def test_a_leg_without_body_is_refused(tmp_path):
    text = SMALL.replace("ROBOT", (ROOT / "problems" / "robots" / "cr6000_rear_leg.yaml").as_posix())
    with pytest.raises(InputError, match="no body block"):
        sp.load_problem(_write(tmp_path, text))


def test_opposite_side_currents_mirror_the_best_stance(run):
    report, _ = run
    left, right = report.cases
    model = sp.StanceModel(report.problem.robot)
    a, b = left.best, right.best
    assert a.value == pytest.approx(b.value, rel=1e-4)
    assert left.nominal.tipover_margin == pytest.approx(right.nominal.tipover_margin, rel=1e-9)
    assert a.stance.roll == pytest.approx(-b.stance.roll, abs=1e-3)
    # the mirror image of the left case's best stance, evaluated in the right case's current, scores the same
    m = evaluate_stance(model, mirror_stance(model, a.stance), right.conditions)
    assert m.tipover_margin == pytest.approx(a.value, rel=1e-6)


def test_best_is_better_than_nominal_and_feasible(run):
    report, _ = run
    for r in report.cases:
        assert r.best.value >= r.nominal.tipover_margin  # maximised
        rep = r.best.report
        assert np.abs(rep.gaps).max() < 1e-6  # every foot on the seabed
        assert rep.distribution_feasible and rep.foot_normal.min() >= 10.0 - 1e-6
        assert np.all(rep.foot_tangential <= 0.5 * rep.foot_normal + 1e-6)
        assert rep.worst_ratio <= 1.0 + 1e-6
        assert np.sum(rep.foot_forces, axis=1) == pytest.approx(rep.reaction_force, rel=1e-8, abs=1e-6)
        assert rep.stance.height >= 0.6 - 1e-9 and abs(rep.stance.roll) <= 15 * DEG + 1e-9
    for row in report.sweep:
        assert row.value <= row.nominal_value + 1e-9
        assert 0.0 < row.saving < 1.0


def test_outputs(run):
    report, out = run
    names = sorted(p.name for p in out.iterdir())
    assert names == ["cases.csv", "foot_forces.csv", "stance_left.png", "stance_right.png", "summary.md",
                     "sweep.csv", "sweep.png"]
    rows = list(csv.DictReader((out / "cases.csv").open()))
    best = next(r for r in rows if r["case"] == "left" and r["stance"] == "optimum 1")
    assert float(best["tipover_margin_m"]) == pytest.approx(report.cases[0].best.value, rel=1e-7)
    sweep = list(csv.DictReader((out / "sweep.csv").open()))
    assert [(r["speed_m_s"], r["from_deg"]) for r in sweep] == [("0.2", "0"), ("0.2", "90"), ("0.4", "0"),
                                                                ("0.4", "90")]
    forces = list(csv.DictReader((out / "foot_forces.csv").open()))
    assert len(forces) == 2 * 2 * 6
    text = (out / "summary.md").read_text()
    assert "| left | 0.5 m/s from 90° | tipover_margin | best |" in text
    assert "4 conditions with optimisation in" in text


def test_command_line(tmp_path, capsys):
    path = _write(tmp_path)
    assert main(["validate", str(path)]) == 0
    assert "stance study small (cr6000, 6 legs): 2 cases, 4 sweep conditions" in capsys.readouterr().out
    bad = _write(tmp_path, SMALL.replace("friction: 0.5", "friction: lots"), "bad.yaml")
    assert main(["postures", str(bad), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "friction" in err[0] and "number" in err[0]


def test_endurance_bisection_brackets_the_limit():
    """The nominal stance holds at the reported speed and not one tolerance above it (checked with
    evaluate_stance, independently of the bisection); the optimised stance holds at least as strong a current,
    fails to be found just above; the mirror bearing brackets the same speeds (checked at the two ends of the
    bracket rather than by a second bisection)."""
    from dataclasses import replace

    from crabster_plan.model.environment import current_vector
    from crabster_plan.model.robot_file import load_robot
    from crabster_plan.posture.stance import StanceConditions, StanceModel, nominal_stance
    from crabster_plan.posture.stance_optimise import endurance, optimise_stance

    model = StanceModel(load_robot(ROBOT))
    nominal = nominal_stance(model, 1.0, 1.05)
    opts = {"height_bounds": (0.6, 1.4), "attitude_bounds_deg": (15.0, 15.0)}
    tol = 0.03
    a = endurance(model, 270.0, nominal, max_speed=1.5, tolerance=tol, **opts)  # from the left side
    assert 0.2 < a.nominal_speed < a.best_speed < 1.5

    def at(v, bearing=270.0):
        return StanceConditions(current=tuple(current_vector(v, bearing)))

    for bearing in (270.0, 90.0):  # the robot is left-right symmetric: the right side brackets the same speeds
        holds = evaluate_stance(model, nominal, at(a.nominal_speed, bearing))
        beyond = evaluate_stance(model, nominal, at(a.nominal_speed + tol, bearing))
        assert holds.friction_usage <= 1.0 and holds.distribution_feasible
        assert beyond.friction_usage > 1.0 or not beyond.distribution_feasible
    assert "slides" in a.nominal_limit
    # the optimised limit: a feasible stance at best_speed, none from the same seeds a tolerance above
    rep = a.best.report
    assert rep.friction_usage <= 1.0 + 1e-9 and np.abs(rep.gaps).max() < 1e-6
    assert a.limit in a.slack and a.slack[a.limit] == min(a.slack.values())
    above = optimise_stance(model, replace(at(a.best_speed + tol)), "friction_usage", seeds=[nominal], **opts)
    assert not above.optima
    assert all(not r["success"] or r["violated"] for r in above.runs)
    mirrored = optimise_stance(model, at(a.best_speed, 90.0), "friction_usage", seeds=[nominal], **opts)
    assert mirrored.optima and mirrored.optima[0].report.friction_usage <= 1.0 + 1e-9
    mirrored_above = optimise_stance(model, at(a.best_speed + tol, 90.0), "friction_usage", seeds=[nominal], **opts)
    assert not mirrored_above.optima


def test_grid_of_stances_passes_through_the_nominal_and_marks_unreachable(tmp_path):
    text = SMALL.replace("sweep: {objective", """grids:
  - name: g
    speed_m_s: 0.5
    from_deg: 90
    quantity: friction_usage
    axes: [{parameter: height_m, from: 0.9, to: 2.5, step: 0.1}]
sweep: {objective""")
    problem = sp.load_problem(_write(tmp_path, text))
    model = sp.StanceModel(problem.robot)
    nominal = sp.nominal_stance(model, problem.height, problem.reach)
    g = sp.solve_grid(problem, problem.grids[0], model, nominal)
    assert g.value.shape == (17,)
    assert g.value[1] == pytest.approx(g.nominal_value, rel=1e-8)  # height 1.0 is the nominal stance
    # a 2.5 m high body cannot put 1.05 m-reach feet on the seabed: those points are NaN and counted
    assert g.unreachable >= 1 and np.isnan(g.value[-1]) and np.isfinite(g.value[:3]).all()
    assert g.unreachable == int(np.isnan(g.value).sum())
    table = sp.grid_table(g).splitlines()
    assert table[0] == "height_m,friction_usage" and table[2].startswith("1,")


def test_grids_with_the_same_stances_share_them_and_give_the_same_values(tmp_path):
    """Two quantities over one grid are one job (their stances found once): the values are bit for bit those of
    each grid solved on its own; a grid over other points is a job of its own."""
    text = SMALL.replace("sweep: {objective", """grids:
  - {name: a, speed_m_s: 0.5, from_deg: 90, quantity: friction_usage,
     axes: [{parameter: height_m, from: 0.9, to: 1.1, step: 0.1}, {parameter: reach_m, from: 1.0, to: 1.1, step: 0.1}]}
  - {name: b, speed_m_s: 0.5, from_deg: 90, quantity: tipover_margin,
     axes: [{parameter: height_m, from: 0.9, to: 1.1, step: 0.1}, {parameter: reach_m, from: 1.0, to: 1.1, step: 0.1}]}
  - {name: c, speed_m_s: 0.3, from_deg: 0, quantity: friction_usage,
     axes: [{parameter: pitch_deg, from: -5, to: 5, step: 5}]}
sweep: {objective""")
    problem = sp.load_problem(_write(tmp_path, text))
    assert sp._grid_groups(problem.grids) == [(0, 1), (2,)]
    model = sp.StanceModel(problem.robot)
    nominal = sp.nominal_stance(model, problem.height, problem.reach)
    together = sp.solve_grids(problem, list(problem.grids), model, nominal)
    for spec, g in zip(problem.grids, together, strict=True):
        alone = sp.solve_grid(problem, spec, model, nominal)
        assert g.sweep is spec and g.value.shape == spec.shape
        assert np.array_equal(g.value, alone.value) and g.nominal_value == alone.nominal_value
    assert np.isfinite(together[0].value).all() and not np.array_equal(together[0].value, together[1].value)
