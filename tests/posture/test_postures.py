"""The posture study (paper Sec. 4, Figs. 7-8): the sweeps reproduce the paper's statements, the 2-D map
agrees with the 1-D sweeps, bad problem files fail with a clear message, and the CLI writes every output.

Reference numbers come from outside the code under test: closed forms of strip theory for the paper's SCARA
(three unit links, rho C_D d = 1) and the plain numpy strip loop of :mod:`crabster_plan.model.reference`.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from crabster_plan.cli import main
from crabster_plan.io.errors import InputError
from crabster_plan.model.reference import fluid_torque_strips
from crabster_plan.model.robot_file import load_robot
from crabster_plan.posture.scara import (
    check_claims,
    curve_features,
    load_problem,
    map_slices,
    run,
    solve_sweep,
)

ROOT = Path(__file__).resolve().parents[2]
PROBLEM = ROOT / "problems" / "scara_paper.yaml"
ROBOT = ROOT / "problems" / "robots" / "scara_paper.yaml"
LEG = load_robot(ROBOT).leg()


def drag_moment_reversal_deg(lever: float) -> float:
    """Angle q3 [deg] in (90, 180) where the drag moment about joint 3 of the paper's link 3 vanishes while
    the arm turns rigidly about a joint ``lever`` away from joint 3 (links before it straight).

    A point of link 3 at s from joint 3 then has normal speed ``lever cos q3 + s``, so
    ``tau_3 = -1/2 int_0^1 s v|v| ds``; midpoint rule with 200,000 strips and bisection, independent of the
    package's model.
    """
    s = (np.arange(200_000) + 0.5) / 200_000

    def tau3(q3_deg: float) -> float:
        v = lever * math.cos(math.radians(q3_deg)) + s
        return float(-0.5 * np.mean(s * v * np.abs(v)))

    lo, hi = 90.0, 180.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if tau3(lo) * tau3(mid) <= 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


@pytest.fixture(scope="module")
def problem():
    return load_problem(PROBLEM)


@pytest.fixture(scope="module")
def results(problem):
    # timing repeats only serve the summary's benchmark
    return {s.name: solve_sweep(problem, replace(s, timing_repeats=0)) for s in problem.sweeps}


def feature(result, velocity, joint, kind, near):
    found = result.find(velocity, joint, kind)
    assert found, f"no {kind} of tau_{joint} for {velocity}"
    return min(found, key=lambda f: abs((f.angle - near + 180) % 360 - 180))


# --------------------------------------------------------------------------------------------------------
# Fig. 7
# --------------------------------------------------------------------------------------------------------

def test_fig7a_tau3_constant_minus_one_eighth(results):
    # One unit link turning about its end: tau = -rho C_D d L^4 / 8 (MODEL.md §5), whatever q3 is.
    r = results["fig7"]
    tau3 = r.value[r.case("unit_qd3"), 2]
    assert np.allclose(tau3, -1 / 8, rtol=0, atol=1e-12)
    assert r.find("unit_qd3", "q3", "constant")


def test_fig7a_other_joints_peak_at_full_reach(results):
    # Straight arm, link 3 turning: a point at x in [2, 3] from joint 1 moves at x - 2, so
    # tau_i = -1/2 int_2^3 (x - (i - 1)) (x - 2)^2 dx: -11/24, -7/24.
    r = results["fig7"]
    c = r.case("unit_qd3")
    theta = r.sweep.axes[0].values
    for j, peak in ((0, -11 / 24), (1, -7 / 24)):
        a = np.abs(r.value[c, j])
        assert set(theta[np.isclose(a, a.max(), rtol=1e-12)]) == {0.0, 360.0}
        assert r.value[c, j, 0] == pytest.approx(peak, abs=1e-12)
        assert feature(r, "unit_qd3", f"q{j + 1}", "max_abs", 0.0).angle % 360 == pytest.approx(0.0, abs=1e-6)


def test_fig7c_tau3_reverses_near_100_deg(results):
    r = results["fig7"]
    f = feature(r, "unit_qd1", "q3", "sign_change", 100.0)
    # the paper: "approximately 100 deg"
    assert abs(f.angle - 100.0) <= 10.0
    # strip theory's own answer: lever 2 (links 1 and 2 straight)
    assert f.angle == pytest.approx(drag_moment_reversal_deg(2.0), abs=0.01)
    # the independent numpy strip loop agrees that tau_3 vanishes there
    out = fluid_torque_strips(LEG, 1.0, [0.0, 0.0, math.radians(f.angle)], [1.0, 0.0, 0.0],
                              strips=4000)
    assert abs(out["tau_fluid"][2]) < 1e-5
    # the mirror posture reverses too
    mirror = feature(r, "unit_qd1", "q3", "sign_change", 260.0).angle
    assert mirror == pytest.approx(360.0 - f.angle, abs=1e-6)


def test_fig7c_least_abs_tau1_tau2_near_100_but_not_at_the_reversal(results):
    r = results["fig7"]
    rev = feature(r, "unit_qd1", "q3", "sign_change", 100.0).angle
    m1 = feature(r, "unit_qd1", "q1", "min_abs", 100.0)
    m2 = feature(r, "unit_qd1", "q2", "min_abs", 100.0)
    for m in (m1, m2):
        assert abs(m.angle - 100.0) <= 10.0
        assert m.is_global
    # |tau_2| is least almost exactly at the reversal, |tau_1| about 4 deg earlier: a near-coincidence only.
    assert abs(m2.angle - rev) < 0.5
    assert 3.0 < rev - m1.angle < 6.0
    # the independent numpy strip loop agrees that |tau_1| is least there: larger 0.2 deg either side
    def abs_tau1(q3_deg):
        out = fluid_torque_strips(LEG, 1.0, [0.0, 0.0, math.radians(q3_deg)], [1.0, 0.0, 0.0], strips=4000)
        return abs(out["tau_fluid"][0])

    assert abs_tau1(m1.angle) < min(abs_tau1(m1.angle - 0.2), abs_tau1(m1.angle + 0.2))
    assert abs_tau1(m1.angle) == pytest.approx(m1.refined_value, rel=1e-6)


def test_fig7b_tau3_reverses_near_130_deg(results):
    # The paper's "130 deg" (attributed to Fig. 8(c)) is the reversal of tau_3 for unit qd2, lever 1.
    f = feature(results["fig7"], "unit_qd2", "q3", "sign_change", 130.0)
    assert abs(f.angle - 130.0) <= 10.0
    assert f.angle == pytest.approx(drag_moment_reversal_deg(1.0), abs=0.01)


# --------------------------------------------------------------------------------------------------------
# Fig. 8
# --------------------------------------------------------------------------------------------------------

def test_fig8_tau3_never_reverses(results):
    # q3 = 0: links 2 and 3 are one straight link; the normal speed along link 3 is >= 0 for every case.
    r = results["fig8"]
    assert np.all(r.value[:, 2] < 0)
    for c in r.sweep.cases:
        assert not r.find(c.name, "q3", "sign_change")
    # unit qd1: |tau_1|, |tau_2| least with the arm folded back, q2 = 180
    for j in ("q1", "q2"):
        # (a very flat minimum: |tau_1| stays within 1 % of it from 162 to 198 deg)
        assert feature(r, "unit_qd1", j, "min_abs", 180.0).angle == pytest.approx(180.0, abs=1e-2)


def test_claims_against_the_paper(problem, results):
    checks = check_claims(problem, list(results.values()), sensitivity=False)
    by = {(c.claim.sweep, c.claim.velocity, c.claim.feature, c.joint): c for c in checks}
    assert by[("fig7", "unit_qd3", "constant", "q3")].ok
    assert by[("fig7", "unit_qd1", "sign_change", "q3")].ok
    assert by[("fig7", "unit_qd1", "min_abs", "q1")].ok
    fig8 = by[("fig8", "unit_qd1", "sign_change", "q3")]
    assert not fig8.ok and "keeps one sign" in fig8.detail
    # ... and the check points at where the statement does hold
    assert fig8.elsewhere.startswith("fig7 / unit_qd2: 129.8")


def test_strip_rule_moves_the_reversal_towards_100(problem):
    # The paper's s-strip rule (eq. (11)) with few strips puts the reversal earlier than the exact integral.
    from crabster_plan.model.hydrodynamics import Quadrature

    angles = []
    for s in (2, 5, 20):
        r = solve_sweep(problem, problem.sweep("fig7"), Quadrature("strips", s), refine=False)
        angles.append(feature(r, "unit_qd1", "q3", "sign_change", 100.0).angle)
    exact = drag_moment_reversal_deg(2.0)
    assert angles[0] < angles[1] < angles[2] < exact


# --------------------------------------------------------------------------------------------------------
# 2-D map
# --------------------------------------------------------------------------------------------------------

def test_map_slices_equal_the_1d_sweeps(results):
    m = results["map_q2_q3"]
    assert m.value.shape == (3, 3, 360, 360)
    slices = {s.line: s for s in map_slices(list(results.values()))}
    assert set(slices) == {"fig7", "fig8"}
    for s in slices.values():
        assert s.points == 361 and len(s.cases) == 3
        assert s.max_abs_diff < 1e-12
    # directly: q2 = 0 is index 180 of -180..179; q3 = 100 deg is index 280
    f7 = results["fig7"]
    assert np.array_equal(m.value[:, :, 180, 280], f7.value[:, :, 100])


# --------------------------------------------------------------------------------------------------------
# features on known curves
# --------------------------------------------------------------------------------------------------------

def test_curve_features_of_known_functions():
    theta = np.arange(0.0, 361.0, 1.0)
    f = curve_features(theta, np.cos(np.radians(theta)), "closed")
    sc = sorted(t for k, t, _, _ in f if k == "sign_change")
    assert sc == pytest.approx([90.0, 270.0], abs=1e-9)
    assert sorted(t for k, t, _, _ in f if k == "max_abs") == pytest.approx([0.0, 180.0], abs=1e-9)
    theta = np.arange(-180.0, 180.0, 1.0)
    f = curve_features(theta, 2.0 + np.cos(np.radians(theta - 0.3)), "open")
    mins = [(t, v) for k, t, v, _ in f if k == "min_abs"]
    assert len(mins) == 1
    t, v = mins[0]
    assert t == pytest.approx(-179.7, abs=1e-3) and v == pytest.approx(1.0, abs=1e-6)
    assert curve_features(theta, np.full_like(theta, -0.5))[0][0] == "constant"


# --------------------------------------------------------------------------------------------------------
# bad problem files
# --------------------------------------------------------------------------------------------------------

def _problem_dict() -> dict:
    d = yaml.safe_load(PROBLEM.read_text(encoding="utf-8"))
    d["robot"] = str(ROBOT)  # absolute: the mutated copy lives in tmp_path
    return d


def _set(d, path, value):
    *head, last = path
    for k in head:
        d = d[k]
    if value is _DELETE:
        del d[last]
    else:
        d[last] = value


_DELETE = object()

BAD = [
    (("sweps",), [], "sweps", "did you mean 'sweeps'"),
    (("quantity",), "tau_fluids", "quantity", "expected one of tau_fluid"),
    (("kind",), "trajectory", "kind", "expected one of postures"),
    (("robot",), "robots/nowhere.yaml", "robot", "robot file not found"),
    (("sweeps", 0, "axes", 0, "joint"), "q4", "sweeps[0].axes[0].joint", "unknown joint 'q4'"),
    (("sweeps", 0, "axes", 0, "step_deg"), 7, "sweeps[0].axes[0].step_deg", "divides"),
    (("sweeps", 0, "axes", 0, "to_deg"), -5, "sweeps[0].axes[0].to_deg", "to_deg > from_deg"),
    (("sweeps", 0, "posture_deg", "q1"), _DELETE, "sweeps[0].posture_deg", "missing q1"),
    (("sweeps", 0, "posture_deg", "q3"), 0, "sweeps[0].posture_deg.q3", "swept"),
    (("sweeps", 0, "velocities", 0), "unit_qd4", "sweeps[0].velocities[0]", "did you mean 'unit_qd3'"),
    (("sweeps", 1, "name"), "fig7", "sweeps[1].name", "unique"),
    (("sweeps", 0, "plot"), {"velocity": "unit_qd1"}, "sweeps[0].plot", "2-D maps only"),
    (("velocities", 0, "qd_rad_s"), {"q3": 0.0}, "velocities[0].qd_rad_s", "non-zero"),
    (("velocities", 0, "qd_rad_s"), {"q9": 1.0}, "velocities[0].qd_rad_s.q9", "unknown joint"),
    (("paper", 0, "sweep"), "map_q2_q3", "paper[0].sweep", "2-D map"),
    (("paper", 2, "tolerance_deg"), _DELETE, "paper[2].tolerance_deg", "required key is missing"),
    (("model", "quadrature", "method"), "simpson", "model.quadrature.method", "expected one of"),
]


@pytest.mark.parametrize(("path", "value", "key", "expected"), BAD, ids=[b[2] for b in BAD])
def test_bad_problem_names_file_and_key(tmp_path, path, value, key, expected):
    d = _problem_dict()
    _set(d, path, value)
    file = tmp_path / "bad.yaml"
    file.write_text(yaml.safe_dump(d, sort_keys=False), encoding="utf-8")
    with pytest.raises(InputError) as err:
        load_problem(file)
    assert err.value.file == str(file)
    assert err.value.key == key
    assert expected in str(err.value)


def test_too_many_axes(tmp_path):
    d = _problem_dict()
    d["sweeps"][2]["axes"].append({"joint": "q1", "from_deg": 0, "to_deg": 10, "step_deg": 1})
    file = tmp_path / "bad.yaml"
    file.write_text(yaml.safe_dump(d, sort_keys=False), encoding="utf-8")
    with pytest.raises(InputError, match=r"sweeps\[2\]\.axes: expected 1 axis"):
        load_problem(file)


def test_cli_reports_bad_input_with_exit_code_2(tmp_path, capsys):
    d = _problem_dict()
    d["sweeps"][0]["axes"][0]["joint"] = "q4"
    file = tmp_path / "bad.yaml"
    file.write_text(yaml.safe_dump(d, sort_keys=False), encoding="utf-8")
    assert main(["postures", str(file), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert f"{file}: sweeps[0].axes[0].joint: unknown joint 'q4'" in err
    assert main(["postures", str(PROBLEM), "-o", str(tmp_path / "out"), "--workers", "0"]) == 2
    assert not (tmp_path / "out").exists()


# --------------------------------------------------------------------------------------------------------
# the command line and parallel sweeps
# --------------------------------------------------------------------------------------------------------

def test_cli_writes_every_output(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    assert main(["postures", "problems/scara_paper.yaml", "-o", str(tmp_path)]) == 0
    err = capsys.readouterr().err
    assert "[3/3]" in err  # progress on stderr
    for name in ("fig7", "fig8"):
        rows = list(csv.reader(io.StringIO((tmp_path / f"{name}.csv").read_text())))
        assert rows[0][0] == "angle_deg" and len(rows[0]) == 1 + 3 * 3 and len(rows) == 1 + 361
        assert (tmp_path / f"{name}_features.csv").read_text().startswith("velocity,joint,feature,angle_deg")
    for png in ("fig7.png", "fig8.png", "map_q2_q3.png"):
        assert (tmp_path / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    summary = (tmp_path / "summary.md").read_text()
    assert "## The paper's statements" in summary and "388,800 states in one batched call" in summary
    assert not [p for p in os.listdir(tmp_path) if p.startswith(".")]  # no temporary files left


def test_workers_give_the_same_result(tmp_path):
    d = _problem_dict()
    for s in d["sweeps"][:2]:
        s["axes"][0]["step_deg"] = 10
    d["sweeps"] = d["sweeps"][:2]
    d["paper"] = d["paper"][:1]
    d["model"].pop("compare_quadratures")
    file = tmp_path / "small.yaml"
    file.write_text(yaml.safe_dump(d, sort_keys=False), encoding="utf-8")
    inline = run(file, tmp_path / "one", workers=1, progress=False)
    pooled = run(file, tmp_path / "two", workers=2, progress=False)
    for a, b in zip(inline.results, pooled.results, strict=True):
        assert a.sweep.name == b.sweep.name
        assert np.array_equal(a.value, b.value)
    assert (tmp_path / "one" / "fig7.csv").read_text() == (tmp_path / "two" / "fig7.csv").read_text()
