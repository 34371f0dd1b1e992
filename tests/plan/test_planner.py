"""The direct-collocation planner end to end: closed-form optima, derivatives, scheme agreement under water,
the shipped problems, infeasible problems, the export and problem-file validation.

References are independent of the planner:

- a 1-DOF slider (prismatic joint, 1 kg, no segments: no drag, added mass or buoyancy; gravity 0) is a double
  integrator ``tau = qdd``. Moving 1 m rest to rest in 1 s with minimum ``int tau^2`` gives the cubic
  ``q = 3 t^2 - 2 t^3``: peak speed 1.5 m/s at t = 1/2, ``tau = 6 - 12 t`` (end forces +-6 N), effort 12;
  the same move in minimum time under ``|tau| <= 1`` is bang-bang (+1 then -1) with ``T* = 2 sqrt(1) = 2 s``;
- the NLP's hand-assembled gradient, Jacobian and Lagrangian Hessian against central finite differences;
- the three schemes against each other on the underwater rear-leg swing as the mesh refines (the exact-model
  drag energy of the verification), with a deliberately wrong scheme as a negative control.

Every solve reuses the same two legs (the slider and the CR6000 rear leg) so that the compiled NLP functions
come from the disk cache after the first build.
"""

from __future__ import annotations

import copy
import csv
import dataclasses
import hashlib
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from crabster_plan.cli import main
from crabster_plan.io.errors import InputError, SolveError
from crabster_plan.ocp.collocation import hermite_simpson
from crabster_plan.plan.problem import ObjectiveTerm, load_problem
from crabster_plan.plan.run import run_solve, trajectory_of
from crabster_plan.plan.transcription import Transcription
from crabster_plan.plan.verify import verify

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = ROOT / "problems"
REAR = PROBLEMS / "rear_leg_swing.yaml"
REAR_ROBOT = str(PROBLEMS / "robots" / "cr6000_rear_leg.yaml")
REAR_JOINTS = ("hip_yaw", "hip_pitch", "knee", "roll")

SLIDER = {
    "name": "slider",
    "fluid": {"density_kg_m3": 1000.0, "current_m_s": [0.0, 0.0, 0.0]},
    "legs": [{"name": "leg", "joints": [{
        "name": "slide", "type": "prismatic",
        "dh": {"theta_deg": 0.0, "d_m": 0.0, "a_m": 0.0, "alpha_deg": 0.0},
        "limits": {"force_N": 1.0},
        "link": {"segments": [], "mass_kg": 1.0, "com_m": [0.0, 0.0, 0.0],
                 "inertia_kg_m2": [1.0e-3, 1.0e-3, 1.0e-3]}}]}],
}


def write_yaml(path: Path, data: dict) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def slider_dir(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("slider")
    write_yaml(d / "slider.yaml", SLIDER)
    return d


def slider_problem(folder: Path, name: str, task: dict, objective: list, scheme="hermite_simpson", degree=None,
                   intervals=20, bounds=None) -> Path:
    tr = {"scheme": scheme, "intervals": intervals}
    if degree is not None:
        tr["degree"] = degree
    data = {"name": name, "robot": "slider.yaml", "body": {"rpy_deg": [0, 0, 0], "gravity_m_s2": 0},
            "task": {"start": {"q_deg": [0.0]}, "goal": {"q_deg": [1.0]}, **task},  # q_deg is metres here
            "objective": objective, "transcription": tr}
    if bounds is not None:
        data["bounds"] = bounds
    return write_yaml(folder / f"{name}.yaml", data)


def rear_dict() -> dict:
    """The shipped rear-leg problem as a dict, its robot by absolute path (so it can live in tmp_path)."""
    data = yaml.safe_load(REAR.read_text(encoding="utf-8"))
    data["robot"] = REAR_ROBOT
    return data


def run_cli(capsys, *args: str) -> tuple[int, str, str]:
    capsys.readouterr()
    rc = main(list(args))
    out = capsys.readouterr()
    return rc, out.out, out.err


def folder_snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


# ---- 1. closed forms on a double integrator ---------------------------------------------------------------
@pytest.mark.parametrize("intervals", [20, 50])
def test_min_effort_rest_to_rest_is_the_cubic(slider_dir, intervals):
    path = slider_problem(slider_dir, f"effort_{intervals}", {"duration_s": 1.0}, [{"term": "effort"}],
                          intervals=intervals, bounds={"actuator_limits": False})
    p = load_problem(path)
    assert p.goal.q == (1.0,)  # prismatic joints take metres in q_deg
    np.testing.assert_array_equal(p.environment.gravity, 0.0)
    sol = Transcription(p).solve(progress=False)
    assert sol.success, sol.status
    t, q, qd, tau = sol.t, sol.q[0], sol.qd[0], sol.tau[0]
    np.testing.assert_allclose(q, 3 * t**2 - 2 * t**3, atol=1e-6)
    np.testing.assert_allclose(qd, 6 * t - 6 * t**2, atol=1e-6)
    np.testing.assert_allclose(tau, 6 - 12 * t, atol=1e-6)
    assert qd.max() == pytest.approx(1.5, abs=1e-6) and t[np.argmax(qd)] == pytest.approx(0.5)
    assert (tau[0], tau[-1]) == pytest.approx((6.0, -6.0), abs=1e-6)
    assert sol.terms["effort"] == pytest.approx(12.0, abs=1e-6)  # int_0^1 (6 - 12 t)^2 dt
    assert sol.terms["drag_energy"] == pytest.approx(0.0, abs=1e-12)
    # the verification's interpolant (quintic Hermite through the points) is the cubic too
    ver = verify(p, trajectory_of(sol))
    tf = ver.t
    np.testing.assert_allclose(ver.q[0], 3 * tf**2 - 2 * tf**3, atol=1e-6)
    np.testing.assert_allclose(ver.terms["tau"][0], 6 - 12 * tf, atol=1e-5)
    assert ver.state_drift < 1e-6


def test_radau_initial_acceleration_is_determined(slider_dir):
    """Radau collocation has no collocation condition at an interval's start, so the acceleration at t = 0
    (the first point) is tied to nothing: it keeps its initial guess, and the torque there (and the exported,
    verified and re-simulated trajectory near t = 0) is wrong. Expected tau(0) = 6 N, like the interior
    points, which do match 6 - 12 t."""
    path = slider_problem(slider_dir, "effort_radau", {"duration_s": 1.0}, [{"term": "effort"}],
                          scheme="radau", degree=3, intervals=20, bounds={"actuator_limits": False})
    sol = Transcription(load_problem(path)).solve(progress=False)
    assert sol.success
    t, tau = sol.t, sol.tau[0]
    np.testing.assert_allclose(tau[1:], 6 - 12 * t[1:], atol=1e-6)  # the collocation points are right
    assert tau[0] == pytest.approx(6.0, abs=1e-3), "acceleration at t = 0 not determined by the Radau scheme"


def test_min_time_under_a_force_bound_is_bang_bang(slider_dir):
    path = slider_problem(slider_dir, "min_time", {"duration": {"min_s": 0.5, "max_s": 5.0}},
                          [{"term": "time"}], intervals=40)
    p = load_problem(path)
    assert p.free_time and p.torque_bounds[0] == 1.0
    sol = Transcription(p).solve(progress=False)
    assert sol.success, sol.status
    T = sol.duration
    assert abs(T - 2.0) < 1e-3, T
    assert sol.terms["time"] == pytest.approx(T)
    t, tau = sol.t, sol.tau[0]
    h = T / p.intervals
    assert np.max(np.abs(tau)) <= 1 + 1e-6
    np.testing.assert_allclose(tau[t < T / 2 - h], 1.0, atol=1e-3)
    np.testing.assert_allclose(tau[t > T / 2 + h], -1.0, atol=1e-3)
    assert sol.q[0, -1] == pytest.approx(1.0, abs=1e-9) and sol.qd[0, -1] == pytest.approx(0.0, abs=1e-9)
    # peak speed T/2 * 1 m/s^2 = 1 m/s; the switch falls on the knot t = T/2 (tau = 0 there), which Simpson's
    # rule smears over the last interval: qd(T/2) = 1 - h/6 (measured 0.99167 with h = 0.05 s)
    assert np.max(sol.qd[0]) == pytest.approx(1.0 - h / 6, abs=1e-3)


# ---- 2. the NLP's hand-made derivatives -------------------------------------------------------------------
def rear_variants() -> dict:
    p = load_problem(REAR)
    free = dataclasses.replace(p, duration=None, duration_bounds=(1.0, 4.0),
                               objective=(*p.objective, ObjectiveTerm("time", 1.0)))
    return {"trapezoidal": dataclasses.replace(p, scheme="trapezoidal", degree=None, intervals=3),
            "hermite_simpson": dataclasses.replace(p, intervals=3),
            "radau3": dataclasses.replace(p, scheme="radau", degree=3, intervals=3),
            "free_time": dataclasses.replace(free, intervals=3)}


@pytest.mark.parametrize("variant", ["trapezoidal", "hermite_simpson", "radau3", "free_time"])
def test_nlp_derivatives_match_finite_differences(variant):
    """grad f, jac g and the Lagrangian Hessian (assembled from the compiled per-point functions) against
    central differences of f, g and of grad f + J^T lam_g, at a perturbed point with random multipliers."""
    tr = Transcription(rear_variants()[variant])
    rng = np.random.default_rng(1)
    x0 = tr.initial_guess()
    x = x0 + 0.05 * rng.standard_normal(x0.size)
    if tr.problem.free_time:
        x[-1] = 1.1
    nx, ng = x.size, tr.lbg.size
    lam_f, lam_g = 0.7, rng.standard_normal(ng)
    gf, jg, hl = (tr.derivatives[k] for k in ("grad_f", "jac_g", "hess_lag"))

    def lag_grad(xx):
        return lam_f * np.asarray(gf(xx, [])[1]).ravel() + np.asarray(jg(xx, [])[1].full()).T @ lam_g

    grad = np.asarray(gf(x, [])[1]).ravel()
    J = np.asarray(jg(x, [])[1].full())
    Hu = np.asarray(hl(x, [], lam_f, lam_g).full())
    assert np.allclose(np.tril(Hu, -1), 0.0)  # IPOPT is given the upper triangle
    H = Hu + np.triu(Hu, 1).T
    d = 1e-6
    G_fd, J_fd, H_fd = np.zeros(nx), np.zeros((ng, nx)), np.zeros((nx, nx))
    for i in range(nx):
        e = np.zeros(nx)
        e[i] = d
        G_fd[i] = (float(gf(x + e, [])[0]) - float(gf(x - e, [])[0])) / (2 * d)
        J_fd[:, i] = (np.asarray(jg(x + e, [])[0]).ravel() - np.asarray(jg(x - e, [])[0]).ravel()) / (2 * d)
        H_fd[:, i] = (lag_grad(x + e) - lag_grad(x - e)) / (2 * d)

    def rel(a, b):
        return np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b)))

    assert rel(grad, G_fd) < 1e-6
    assert rel(J, J_fd) < 1e-6
    assert rel(H, H_fd) < 1e-6
    assert np.max(np.abs(H)) > 1.0  # not trivially zero


# ---- 3. all schemes agree under water as the mesh refines ------------------------------------------------
GRID = np.linspace(0.0, 2.0, 801)  # the rear-leg swing lasts 2 s


def solve_rear(scheme: str, degree, intervals: int) -> dict:
    """Exact-model drag energy [J] of the verified trajectory and the trajectory on a common grid [deg]."""
    p = dataclasses.replace(load_problem(REAR), scheme=scheme, degree=degree, intervals=intervals)
    sol = Transcription(p).solve(progress=False)
    assert sol.success, (scheme, intervals, sol.status)
    traj = trajectory_of(sol)
    ver = verify(p, traj, simulate_drift=False)
    q, qd, _ = traj.sample(GRID)
    return {"E": ver.drag_energy, "q": np.degrees(q), "qd": np.degrees(qd)}


def test_schemes_agree_on_the_rear_leg_swing_as_the_mesh_refines(monkeypatch):
    """The drag energy is stationary at the optimum, so it hides first-order errors of a scheme: the test
    also compares the trajectories (max |dq| [deg], |dqd| [deg/s] on a common grid). Measured: energies
    40 intervals trapezoidal 24.47, Hermite-Simpson 24.295, Radau-3 24.291 J; 80 intervals 24.344, 24.285,
    24.289 J (spread 0.75 % -> 0.24 %; Hermite-Simpson vs Radau 0.02 %); trajectories against Radau-3 at 80
    intervals: Hermite-Simpson@40 0.027 deg, 0.67 deg/s; Radau@40 0.006 deg, 0.61 deg/s; Hermite-Simpson@80
    0.010 deg, 0.26 deg/s; trapezoidal@40 0.24 deg, 3.8 deg/s and @80 0.066 deg, 1.36 deg/s."""
    schemes = (("trapezoidal", None), ("hermite_simpson", None), ("radau", 3))
    R = {(s, N): solve_rear(s, deg, N) for N in (40, 80) for s, deg in schemes}
    E = {k: v["E"] for k, v in R.items()}
    report = {f"{s}@{N}": round(v, 4) for (s, N), v in E.items()}
    ref_E = 0.5 * (E["hermite_simpson", 80] + E["radau", 80])
    assert 15.0 < ref_E < 35.0, report
    ref = R["radau", 80]

    def spread(N):
        vals = [E[s, N] for s, _ in schemes]
        return (max(vals) - min(vals)) / ref_E

    def dev(r):
        return float(np.max(np.abs(r["q"] - ref["q"]))), float(np.max(np.abs(r["qd"] - ref["qd"])))

    # energies: agree, and closer on the finer mesh
    assert spread(40) < 0.015, report  # measured 0.75 %
    assert spread(80) < 0.005, report  # measured 0.24 %
    assert spread(80) < 0.6 * spread(40), report
    for N in (40, 80):  # the two high-order schemes
        assert abs(E["hermite_simpson", N] - E["radau", N]) / ref_E < 1e-3, report  # measured 0.02 %
    trap_err = {N: abs(E["trapezoidal", N] - ref_E) / ref_E for N in (40, 80)}
    assert trap_err[80] < 0.45 * trap_err[40], report  # second order: ~0.3 (a first-order rule: ~0.5)

    # trajectories
    devs = {f"{s}@{N}": dev(R[s, N]) for s, N in R}
    TOL = {40: (0.06, 1.5), 80: (0.03, 0.8)}  # high-order schemes [deg, deg/s]
    for s, N in (("hermite_simpson", 40), ("radau", 40), ("hermite_simpson", 80)):
        dq, dv = dev(R[s, N])
        assert dq < TOL[N][0] and dv < TOL[N][1], (s, N, devs)
    tq40, tv40 = dev(R["trapezoidal", 40])
    tq80, tv80 = dev(R["trapezoidal", 80])
    assert tq40 < 0.5 and tq80 < 0.15 and tq80 < 0.45 * tq40 and tv80 < 0.6 * tv40, devs

    # negative control: Hermite-Simpson with a wrong Hermite midpoint coefficient (h/6 instead of h/8); the
    # tolerances above must see it (measured 0.10 deg, 3.6 deg/s from the reference at 40 intervals)
    hs = hermite_simpson()
    wrong = dataclasses.replace(hs, beta=np.array([[1 / 6, 4 / 6, 1 / 6], [1 / 6, 0.0, -1 / 6]]))
    monkeypatch.setattr("crabster_plan.plan.transcription.make_scheme", lambda name, degree=None: wrong)
    wq, wv = dev(solve_rear("hermite_simpson", None, 40))
    assert wq > 2 * TOL[40][0] or wv > 2 * TOL[40][1], (wq, wv)


# ---- 4. every shipped planning problem -------------------------------------------------------------------
def shipped_planning_problems() -> list[Path]:
    return [p for p in sorted(PROBLEMS.glob("*.yaml")) if "task" in (yaml.safe_load(p.read_text()) or {})]


def test_there_are_shipped_planning_problems():
    names = {p.name for p in shipped_planning_problems()}
    assert {"rear_leg_swing.yaml", "forward_leg_swing.yaml"} <= names
    assert "scara_paper.yaml" not in names  # the posture study has no task


@pytest.mark.parametrize("path", shipped_planning_problems(), ids=lambda p: p.stem)
def test_shipped_problem_validates_and_solves_on_a_coarse_mesh(path, capsys, record_property, virtual_machine):
    rc, out, err = run_cli(capsys, "validate", str(path))
    assert rc == 0 and err == ""
    assert out.startswith(f"{path}: ok: ")
    p = load_problem(path)
    assert p.duration is not None or p.duration_bounds is not None
    coarse = dataclasses.replace(p, intervals=15)
    sol = Transcription(coarse).solve(progress=False)
    assert sol.success, sol.status
    assert sol.max_defect < 1e-6
    ver = verify(coarse, trajectory_of(sol), max_defect=sol.max_defect)
    worst = ver.summary()["worst_torque_ratio"]
    assert math.isfinite(worst) and worst > 0
    assert math.isfinite(ver.drag_energy) and ver.drag_energy > 0
    # drift on a coarse mesh is reported, not enforced
    record_property("state_drift_deg", math.degrees(ver.state_drift))
    record_property("verification", "passed" if ver.passed else "; ".join(ver.reasons))
    print(f"{path.name} @15 intervals: {sol.iterations} iterations, worst torque ratio {worst:.3f}, drift "
          f"{math.degrees(ver.state_drift):.3g} deg, verification "
          f"{'passed' if ver.passed else 'failed: ' + '; '.join(ver.reasons)}")


# ---- 5. infeasible problems -----------------------------------------------------------------------------
@pytest.fixture
def existing_output(tmp_path) -> Path:
    out = tmp_path / "out"
    out.mkdir()
    (out / "trajectory.csv").write_text("time_s,q_hip_yaw_rad\n0,0.123\n", encoding="utf-8")
    (out / "solution.json").write_text('{"verified": true}\n', encoding="utf-8")
    return out


def test_goal_outside_the_joint_limits_is_an_input_error(tmp_path, capsys, existing_output):
    data = rear_dict()
    data["task"]["goal"]["q_deg"] = [70, 20, -40, 0]  # hip_yaw limits are +-60 deg
    path = write_yaml(tmp_path / "bad_goal.yaml", data)
    with pytest.raises(InputError) as ei:
        load_problem(path)
    e = ei.value
    assert e.file == str(path) and e.key == "task.goal.q_deg"
    assert "hip_yaw" in e.expected and "70" in e.expected and "[-60, 60]" in e.expected
    before = folder_snapshot(existing_output)
    for args in (("validate", str(path)), ("solve", str(path), "-o", str(existing_output), "--quiet")):
        rc, out, err = run_cli(capsys, *args)
        assert rc == 2
        assert err.strip() == f"crabster-plan: error: {e}"
        assert "Traceback" not in err
    assert folder_snapshot(existing_output) == before


def test_too_short_a_duration_fails_with_the_binding_torque_limits(tmp_path, capsys, existing_output):
    data = rear_dict()
    data["task"]["duration_s"] = 0.1  # 80 deg of hip yaw in 0.1 s: far beyond 300 N m
    data["transcription"]["intervals"] = 10
    path = write_yaml(tmp_path / "too_fast.yaml", data)
    before = folder_snapshot(existing_output)
    with pytest.raises(SolveError) as ei:
        run_solve(str(path), str(existing_output), progress=False)
    e = ei.value
    msg = str(e)
    assert e.exit_code == 3
    assert e.status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    assert msg.startswith(f"{path}: IPOPT returned {e.status}")
    assert re.search(r"torque limit of (" + "|".join(REAR_JOINTS) + r")\b", msg), msg
    assert "\n" not in msg
    assert folder_snapshot(existing_output) == before

    rc, out, err = run_cli(capsys, "solve", str(path), "-o", str(existing_output), "--quiet")
    assert rc == 3
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("crabster-plan: error: ") and "IPOPT returned" in lines[0]
    assert "torque limit of" in lines[0] and "Traceback" not in err
    assert folder_snapshot(existing_output) == before


# ---- 6. export ------------------------------------------------------------------------------------------
def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


def test_export_files_resampling_breakdown_and_warm_start(tmp_path, capsys):
    data = rear_dict()
    data.pop("output")  # no dt in the file: --dt decides, else the verification grid
    path = write_yaml(tmp_path / "swing.yaml", data)
    cold = tmp_path / "cold"
    rc, out, err = run_cli(capsys, "solve", str(path), "-o", str(cold), "--dt", "0.01", "--quiet")
    assert rc == 0, err
    assert "verification: passed" in out

    header, rows = read_csv(cold / "trajectory.csv")
    assert header[0] == "time_s" and "water_power_W" in header
    # the rear leg's actuators give a winding model: motor currents and electrical power close the row
    assert header[-1] == "electrical_power_W" and all(f"current_{nm}_A" in header for nm in REAR_JOINTS)
    assert header[1:5] == [f"q_{j}_rad" for j in REAR_JOINTS]
    for key, unit in (("qd", "rad_s"), ("qdd", "rad_s2"), ("tau", "N_m"), ("D_drag", "N_m"),
                      ("D_lift", "N_m"), ("tau_inertial", "N_m"), ("tau_gravity_buoyancy", "N_m"),
                      ("tau_added_flow", "N_m")):
        for j in REAR_JOINTS:
            assert f"{key}_{j}_{unit}" in header
    assert len(header) == 1 + 9 * 4 + 1 + 4 + 1
    assert rows.shape == (round(2.0 / 0.01) + 1, len(header))
    np.testing.assert_allclose(rows[:, 0], np.arange(201) * 0.01, atol=1e-12)
    col = {h: rows[:, i] for i, h in enumerate(header)}
    for j in REAR_JOINTS:
        parts = sum(col[f"{k}_{j}_N_m"] for k in ("tau_inertial", "D_drag", "D_lift", "tau_gravity_buoyancy",
                                                    "tau_added_flow"))
        tau = col[f"tau_{j}_N_m"]
        np.testing.assert_allclose(parts, tau, rtol=0, atol=1e-7 * max(1.0, np.max(np.abs(tau))))
    assert np.all(col["water_power_W"] >= -1e-9)  # still water: the water only takes energy
    # rest to rest, start and goal as in the file
    np.testing.assert_allclose(rows[0, 1:5], np.radians([-40, 20, -40, 0]), atol=1e-9)
    np.testing.assert_allclose(rows[-1, 1:5], np.radians([40, 20, -40, 0]), atol=1e-9)
    np.testing.assert_allclose(rows[[0, -1], 5:9], 0.0, atol=1e-9)

    meta = json.loads((cold / "solution.json").read_text(encoding="utf-8"))
    assert meta["problem_sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
    assert meta["verified"] is True
    assert meta["solver"]["status"] == "Solve_Succeeded" and meta["solver"]["success"] is True
    assert meta["verification"]["passed"] is True
    assert meta["samples"] == 201 and meta["export_dt_s"] == 0.01
    assert meta["joints"] == list(REAR_JOINTS)
    with np.load(cold / "trajectory.npz") as z:
        assert z["q"].shape == (4, 201) and z["t"].shape == (201,)
        np.testing.assert_allclose(z["tau"], rows[:, 13:17].T, rtol=1e-8, atol=1e-6)
        assert z["knot_q"].shape[1] == z["knot_t"].size == 2 * 50 + 1  # Hermite-Simpson: 2 N + 1 points
    pngs = sorted(cold.glob("*.png"))
    assert (cold / "postures.png") in pngs and len(pngs) >= 2
    for png in pngs:
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not (cold / "trajectory_UNVERIFIED.csv").exists()

    # warm start from the folder: same optimum in fewer iterations; no dt: the verification grid
    cold_iters = meta["solver"]["iterations"]
    sol, ver = run_solve(str(path), str(tmp_path / "warm"), warm=str(cold), plots=False, progress=False)
    assert sol.success and sol.iterations < cold_iters, (sol.iterations, cold_iters)
    assert sol.objective == pytest.approx(meta["solver"]["objective"], rel=1e-6)
    _, rows_w = read_csv(tmp_path / "warm" / "trajectory.csv")
    assert rows_w.shape[0] == ver.t.size
    assert not list((tmp_path / "warm").glob("*.png"))


# ---- 7. problem-file validation -------------------------------------------------------------------------
def _unknown_nested(d):
    d["task"]["rest_to_rets"] = True


def _unknown_top(d):
    d["transcripton"] = d.pop("transcription")


def _no_duration(d):
    del d["task"]["duration_s"]


def _both_durations(d):
    d["task"]["duration"] = {"min_s": 1.0, "max_s": 3.0}


def _short_q(d):
    d["task"]["start"]["q_deg"] = [-40, 20, -40]


def _misspelt_term(d):
    d["objective"][0]["term"] = "drag_enrgy"


def _time_with_fixed_duration(d):
    d["objective"].append({"term": "time", "weight": 1.0})


def _bad_duration_bounds(d):
    del d["task"]["duration_s"]
    d["task"]["duration"] = {"min_s": 3.0, "max_s": 1.0}


CASES = {
    "unknown_nested_key": (_unknown_nested, "task.rest_to_rets", r"unknown key \(did you mean 'rest_to_rest'\?\)"),
    "unknown_top_key": (_unknown_top, "transcripton", r"did you mean 'transcription'\?"),
    "missing_duration": (_no_duration, "task", r"exactly one of duration_s .* or duration"),
    "both_durations": (_both_durations, "task", r"exactly one of duration_s"),
    "q_deg_length": (_short_q, "task.start.q_deg", r"expected a list of 4 numbers"),
    "objective_term": (_misspelt_term, "objective[0].term",
                       r"expected one of .*drag_energy.*did you mean 'drag_energy'"),
    "time_needs_free_duration": (_time_with_fixed_duration, "objective", r"needs a free duration"),
    "duration_bounds_order": (_bad_duration_bounds, "task.duration.max_s", r"min_s < max_s"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_problem_file_errors_name_the_key(case, tmp_path, capsys):
    mutate, key, pattern = CASES[case]
    data = rear_dict()
    mutate(data)
    path = write_yaml(tmp_path / f"{case}.yaml", data)
    with pytest.raises(InputError) as ei:
        load_problem(path)
    e = ei.value
    assert (e.file, e.key) == (str(path), key)
    assert re.search(pattern, e.expected), e.expected
    rc, out, err = run_cli(capsys, "validate", str(path))
    assert rc == 2 and out == ""
    assert err == f"crabster-plan: error: {e}\n"


def _via_problem(tmp_path, time_s: float, intervals: int = 20) -> Path:
    data = rear_dict()
    data["task"]["via"] = [{"q_deg": [0, 30, -40, 0], "time_s": time_s}]
    data["transcription"]["intervals"] = intervals
    return write_yaml(tmp_path / f"via_{time_s:g}.yaml", data)


def test_via_point_off_the_knots_is_rejected_naming_its_key(tmp_path, capsys):
    path = _via_problem(tmp_path, 1.01)  # knots every 2 s / 20 = 0.1 s
    with pytest.raises(InputError) as ei:
        load_problem(path)
    e = ei.value
    assert (e.file, e.key) == (str(path), "task.via[0].time_s")
    assert "0.1 s" in e.expected
    rc, _, err = run_cli(capsys, "solve", str(path), "-o", str(tmp_path / "out"), "--quiet")
    assert rc == 2 and err == f"crabster-plan: error: {e}\n"
    assert not (tmp_path / "out").exists()


def test_validate_rejects_a_via_point_off_the_knots(tmp_path, capsys):
    """``validate`` catches every error of the file that ``solve`` reports as bad input (exit 2), the via-point
    knot check included."""
    path = _via_problem(tmp_path, 1.01)
    rc, out, err = run_cli(capsys, "validate", str(path))
    assert rc == 2, out
    assert "task.via[0].time_s" in err


def test_via_point_on_a_knot_is_met(tmp_path):
    path = _via_problem(tmp_path, 1.0)
    tr = Transcription(load_problem(path))
    sol = tr.solve(progress=False)
    assert sol.success, sol.status
    k = tr.scheme.knot_index(10)
    assert sol.t[k] == pytest.approx(1.0)
    np.testing.assert_allclose(sol.q[:, k], np.radians([0, 30, -40, 0]), atol=1e-9)


def test_an_unknown_nested_key_lists_the_allowed_ones(tmp_path):
    data = rear_dict()
    data["transcription"] = {**data["transcription"], "degre": 3}
    path = write_yaml(tmp_path / "degre.yaml", data)
    with pytest.raises(InputError) as ei:
        load_problem(path)
    assert ei.value.key == "transcription.degre"
    assert "allowed keys here" in ei.value.expected and "intervals" in ei.value.expected


def test_rear_dict_round_trips():
    """The fixture problem (shipped file, robot by absolute path) loads like the shipped file."""
    a, b = load_problem(REAR), copy.deepcopy(rear_dict())
    assert b["robot"] == REAR_ROBOT and a.name == b["name"] and a.intervals == b["transcription"]["intervals"]

