"""Swimming strokes (issue 6): physical properties of periodic strokes, checked against closed forms and second
methods rather than against the code under test.

- periodicity to solver tolerance; the mean inertial reaction (rate of the legs' momentum, by a spectral
  derivative of the link centres of mass) of a periodic stroke is zero;
- a time-reversible stroke of circular links in still water gives zero mean thrust, a feathered flat paddle
  gives thrust (and the mirrored feathering the opposite thrust);
- thrust scales with the square of the stroke rate for a fixed path (quadratic drag, eps = 0);
- free swimming: mean thrust equals the body's drag (closed form 1/2 rho C_D A U^2) at the resulting speed;
- the mirror coupling gives mirrored forces; the leg functions on the canonical leg plus the base pose equal the
  placed leg's own; the compiled derivatives give the same solution as CasADi's automatic ones.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from crabster_plan import LegModel, load_robot
from crabster_plan.cli import main
from crabster_plan.io.errors import InputError
from crabster_plan.model.kinematics import forward_kinematics
from crabster_plan.model.robot import canonical_leg
from crabster_plan.stroke.problem import load_stroke_problem
from crabster_plan.stroke.run import (
    ExactModels,
    StrokeMotion,
    baseline_stroke,
    evaluate,
    feathering_joints,
    integrate_surge,
    motion_of_solution,
    period_mean,
    retime_stroke,
    surge_rate,
    verify_stroke,
)
from crabster_plan.stroke.transcription import StrokeTranscription, surge_mass

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = ROOT / "problems"
REAR = PROBLEMS / "stroke_rear_leg.yaml"
FOUR = PROBLEMS / "stroke_four_legs_surge.yaml"


def coarse(path: Path, intervals: int):
    return dataclasses.replace(load_stroke_problem(path), intervals=intervals)


@pytest.fixture(scope="module", autouse=True)
def _virtual_machine():
    """The whole module in CasADi's virtual machine: the same numbers bit for bit (tests/test_repeatability.py
    compares them with compiled code), without the 30-80 s of gcc that each stroke NLP's per-point Hessian costs
    on a cold compile cache, more than all of this module's solves take to evaluate."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("CRABSTER_PLAN_NO_COMPILE", "1")
        yield


@pytest.fixture(scope="module")
def rear_run():
    p = coarse(REAR, 20)
    tr = StrokeTranscription(p)
    sol = tr.solve(progress=False)
    ex = ExactModels(p)
    return p, tr, sol, ex, evaluate(p, motion_of_solution(sol), ex)


@pytest.fixture(scope="module")
def four_run():
    # a coarse mesh overshoots the speed limits between its points by ~0.3 %: the NLP keeps 1 % inside them
    p = dataclasses.replace(coarse(FOUR, 12), speed_margin=0.99)
    sol = StrokeTranscription(p).solve(progress=False)
    ex = ExactModels(p)
    return p, sol, ex, evaluate(p, motion_of_solution(sol), ex)


def write_problem(tmp_path: Path, spec: dict, name: str = "stroke.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    return path


def still_problem(tmp_path: Path, robot: str, legs: list, period: float = 2.0):
    spec = {"kind": "stroke", "name": "still", "robot": str(PROBLEMS / "robots" / robot), "legs": legs,
            "period": {"period_s": period}, "motion": {"kind": "still"},
            "objective": {"kind": "max_thrust"}, "transcription": {"intervals": 20}}
    return load_stroke_problem(write_problem(tmp_path, spec))


def sinusoid_motion(problem, q_of_t, period: float, K: int = 801) -> StrokeMotion:
    """A motion from ``q_of_t(t) -> q`` (n x K) with rates by central differences of the analytic function."""
    t = np.linspace(0.0, period, K)
    h = 1e-5
    name = problem.legs[0].name
    q = q_of_t(t)
    qd = (q_of_t(t + h) - q_of_t(t - h)) / (2 * h)
    qdd = (q_of_t(t + h) - 2 * q + q_of_t(t - h)) / h**2
    return StrokeMotion(t, {name: q}, {name: qd}, {name: qdd}, np.zeros(K))


# ---- periodicity, inertial reaction ----------------------------------------------------------------------------
def test_stroke_is_periodic_and_verified(rear_run):
    p, tr, sol, ex, ev = rear_run
    assert sol.success
    assert sol.periodicity_error < 1e-9
    q, qd, qdd = sol.q["rear"], sol.qd["rear"], sol.qdd["rear"]
    np.testing.assert_allclose(q[:, -1], q[:, 0], atol=1e-9)
    np.testing.assert_allclose(qd[:, -1], qd[:, 0], atol=1e-9)
    np.testing.assert_allclose(qdd[:, -1], qdd[:, 0], atol=1e-9)
    ver = verify_stroke(p, sol, ev, ex)
    assert ver.passed, ver.reasons
    # the power budget binds (max thrust) and the exact model agrees with the NLP's to 2 %
    assert ev.mean_power == pytest.approx(p.power_budget, rel=0.02)
    assert ev.mean_thrust == pytest.approx(float(sol.mean_force @ np.array(p.direction)), rel=0.02)
    assert ev.mean_thrust > 20.0


def test_feathering_is_discovered(rear_run):
    """The guess holds the roll joint at 0 (edge-on); the optimum turns it through a wide range, with the paddle
    at a higher incidence when it pushes (positive thrust) than when it recovers."""
    p, _tr, sol, _ex, ev = rear_run
    assert p.guess.amplitude["rear"][3] == 0.0
    roll = sol.q["rear"][feathering_joints(p.legs[0].leg)[0]]
    assert np.ptp(roll) > math.radians(60)
    d = np.array(p.direction)
    thrust = d @ ev.force["rear"]
    inc = ev.incidence["rear"]
    assert np.mean(inc[thrust > 0]) > np.mean(inc[thrust < 0])


def test_mean_inertial_reaction_is_zero(rear_run):
    """The legs' rigid-body momentum p(t) = sum m_j dc_j/dt is periodic, so its rate -- the inertial reaction the
    legs load the body with -- has zero mean: the mean force on the body is the mean hydrodynamic force.
    p is differentiated spectrally from the centres of mass (forward kinematics, independent of the NLP)."""
    p, _tr, sol, ex, ev = rear_run
    leg = p.legs[0].leg
    model = LegModel(p.robot, leg)
    m = ev.motion
    K = m.t.size - 1  # periodic samples, last = first
    com = np.zeros((3, K))
    for k in range(K):
        fr = forward_kinematics(leg, m.q["rear"][:, k])
        for j, li in enumerate(model.inertias, start=1):
            c = np.asarray(fr.o[j]).ravel() + np.asarray(fr.R[j]) @ li.com
            com[:, k] += li.mass * c
    omega = 2 * np.pi * np.fft.fftfreq(K, d=m.period / K)
    rate2 = np.real(np.fft.ifft(-(omega**2) * np.fft.fft(com, axis=1), axis=1))  # d2/dt2 sum m c = dp/dt
    assert np.max(np.abs(rate2)) > 10.0  # a substantial reaction within the period
    mean_reaction = rate2.mean(axis=1)
    np.testing.assert_allclose(mean_reaction, 0.0, atol=1e-8 * np.max(np.abs(rate2)))
    hydro = ev.force["rear"][:, :K].mean(axis=1)
    np.testing.assert_allclose(hydro - mean_reaction, period_mean(m.t, ev.force["rear"]), atol=1e-6)


# ---- reciprocal strokes, feathering, rate scaling ------------------------------------------------------------
def test_reciprocal_circular_stroke_gives_no_thrust(tmp_path):
    """Both SCARA links (circular, paper Fig. 6) sweep q = a sin(w t) together: the motion retraces its path
    with mirrored speeds, quadratic drag is odd in the velocity, so the mean force vanishes."""
    p = still_problem(tmp_path, "scara_paper.yaml", [{"name": "arm"}])
    T = 2.0
    w = 2 * np.pi / T
    motion = sinusoid_motion(p, lambda t: np.vstack([0.6 * np.sin(w * t), 0.4 * np.sin(w * t),
                                                     -0.3 * np.sin(w * t)]), T)
    ev = evaluate(p, motion)
    peak = np.max(np.abs(ev.total_force))
    assert peak > 1.0
    np.testing.assert_allclose(ev.mean_force, 0.0, atol=1e-9 * peak)


def _rear_still(tmp_path, period=2.0):
    return still_problem(tmp_path, "cr6000_rear_leg.yaml", [{"name": "rear"}], period)


def _paddle(mode: str, period: float):
    """Hip yaw a sin(w t) with the roll joint: ``"plus"`` broadside (90 deg) when the yaw rate is largest
    positive and edge-on when it is largest negative, ``"minus"`` the other way round, ``"plus_mirrored"`` as
    ``"plus"`` but turning to -90 deg, ``"edge"`` held edge-on."""
    w = 2 * np.pi / period
    roll = {"plus": lambda t: (np.pi / 4) * (1 + np.cos(w * t)), "minus": lambda t: (np.pi / 4) * (1 - np.cos(w * t)),
            "plus_mirrored": lambda t: -(np.pi / 4) * (1 + np.cos(w * t)), "edge": lambda t: 0 * t}[mode]

    def q(t):
        t = np.atleast_1d(t)
        z = np.zeros_like(t)
        return np.vstack([0.4 * np.sin(w * t), z + 0.2, z - 0.3, roll(t)])

    return q


def test_feathered_flat_paddle_gives_thrust(tmp_path):
    p = _rear_still(tmp_path)
    T = p.period
    F = {m: evaluate(p, sinusoid_motion(p, _paddle(m, T), T)).mean_force
         for m in ("plus", "minus", "plus_mirrored", "edge")}
    # power stroke towards +y (positive yaw rate, broadside): the water pushes the leg towards -y
    assert F["plus"][1] < -10.0
    # broadside on the other half stroke: the thrust turns round (the leg's path is symmetric about the
    # yaw's centre, so exactly)
    assert F["minus"][1] == pytest.approx(-F["plus"][1], rel=1e-6)
    # +90 and -90 deg are the same broadside orientation of the symmetric plate
    np.testing.assert_allclose(F["plus_mirrored"], F["plus"], rtol=1e-9, atol=1e-9)
    # held edge-on, the stroke is reciprocal: no mean force
    np.testing.assert_allclose(F["edge"], 0.0, atol=1e-9 * abs(F["plus"][1]))


def test_thrust_scales_with_square_of_stroke_rate(tmp_path):
    """Same path, period halved: every velocity doubles, quadratic drag quadruples at every phase, and so does
    the mean thrust (still water, eps = 0; the added-mass loads are inertial, not in the wrench)."""
    p = _rear_still(tmp_path)
    f = []
    for T in (2.0, 1.0, 0.5):
        ev = evaluate(p, sinusoid_motion(p, _paddle("plus", T), T))
        f.append(ev.mean_force)
    np.testing.assert_allclose(f[1], 4 * f[0], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(f[2], 16 * f[0], rtol=1e-6, atol=1e-9)


# ---- free swimming ---------------------------------------------------------------------------------------------
def test_free_swimming_thrust_equals_body_drag(four_run):
    p, sol, ex, ev = four_run
    assert sol.success
    body = p.robot.body
    rho = p.robot.fluid.density
    U = ev.mean_speed
    assert abs(U - p.mean_speed) < 1e-3 * p.mean_speed
    drag_closed = 0.5 * rho * body.drag_coefficients[0] * body.size[1] * body.size[2] * U * U
    mean_body_drag = -period_mean(ev.motion.t, ev.body_force[0])
    # the periodic surge equation forces <F_legs,x> = <drag> (the NLP model to its tolerance; the exact model on
    # the interpolant differs by the NLP's quadrature, smoothing and grid)
    assert ev.mean_thrust == pytest.approx(mean_body_drag, rel=3e-3)
    # and the drag at the mean speed equals the mean drag up to the speed's fluctuation within the period
    fluct = (np.max(ev.motion.U) - np.min(ev.motion.U)) / U
    assert ev.mean_thrust == pytest.approx(drag_closed, rel=1e-2 + fluct**2)
    ver = verify_stroke(p, sol, ev, ex)
    assert ver.passed, ver.reasons
    assert ver.figures["surge_deviation_m_s"] < 5e-3
    # m_eff: body mass, its added mass and every leg's mass
    legs = sum(li.mass for leg in p.robot.legs for li in LegModel(p.robot, leg).inertias)
    assert surge_mass(p) == pytest.approx(body.mass + body.added_mass[0] + legs)


def test_surge_integration_in_one_native_call_equals_the_loop_over_instants(four_run):
    """The ``mapaccum`` RK4 of the body speed against RK4 written out in Python over ``surge_rate`` (the loads of
    one instant through the batched per-leg calls): the same steps, to roundoff."""
    p, sol, ex, _ = four_run
    T, steps, U0 = sol.period, 24, float(np.mean(sol.U)) + 0.02

    def sampler(times):
        m = motion_of_solution(sol)  # the collocation interpolant, periodic
        idx = np.searchsorted(m.t, times % T * (1 - 1e-15))
        return ({k: v[:, np.minimum(idx, m.t.size - 1)] for k, v in m.q.items()},
                {k: v[:, np.minimum(idx, m.t.size - 1)] for k, v in m.qd.items()})

    t, U = integrate_surge(p, sampler, T, U0, steps, ex)
    q, qd = sampler(np.linspace(0.0, T, 2 * steps + 1))
    h, u, loop = T / steps, U0, [U0]
    for i in range(steps):
        a, b, c = ({k: v[:, j] for k, v in q.items()} for j in (2 * i, 2 * i + 1, 2 * i + 2))
        qa, qb, qc = ({k: v[:, j] for k, v in qd.items()} for j in (2 * i, 2 * i + 1, 2 * i + 2))
        k1 = surge_rate(p, ex, a, qa, u)
        k2 = surge_rate(p, ex, b, qb, u + 0.5 * h * k1)
        k3 = surge_rate(p, ex, b, qb, u + 0.5 * h * k2)
        k4 = surge_rate(p, ex, c, qc, u + h * k3)
        u = u + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        loop.append(u)
    np.testing.assert_allclose(t, np.linspace(0.0, T, steps + 1))
    np.testing.assert_allclose(U, loop, rtol=0, atol=1e-13)
    assert abs(U[-1] - U[0]) > 1e-4  # started off the periodic speed: the integration did move


def test_legs_keep_out_of_the_body(four_run):
    """The shipped free-swimming stroke keeps every leg point from the femur on 5 cm outside the body's box: the
    NLP's smooth norm is checked here with the exact box test on the exported interpolant's fine grid."""
    from crabster_plan.model.body import body_point_indices, box_depth

    p, sol, ex, ev = four_run
    assert p.body_clearance == 0.05
    body = p.robot.body
    for sl in p.legs:
        pts = ex.body_points(sl.name)
        assert pts.size2_out(0) == len(body_point_indices(sl.leg)) == 3 + 2 * 3  # frames 2-4, 3 segments
        q = ev.motion.q[sl.name]
        depth = max(float(np.max(box_depth(np.asarray(pts(q[:, i])), body, 0.05))) for i in range(q.shape[1]))
        assert depth <= 1e-3
        assert float(np.min(ev.body_clearance[sl.name])) == pytest.approx(0.05 - depth, abs=1e-9)  # same test
    assert verify_stroke(p, sol, ev, ex).figures["body_clearance_m"] >= 0.05 - 1e-3


def test_body_gap_is_a_conservative_smooth_box_test():
    """body_gap >= 0 implies outside the grown box (random points), is exact on the face centres' scale
    3^(1/16), and its CasADi form equals its numpy form."""
    import casadi as ca

    from crabster_plan.model.body import GAP_POWER, body_gap, box_depth

    body = load_robot(PROBLEMS / "robots" / "cr6000.yaml").body
    rng = np.random.default_rng(3)
    P = rng.uniform(-2.0, 2.0, (3, 20000))
    g = body_gap(P, body, 0.05)
    d = box_depth(P, body, 0.05)
    assert np.all(d[g >= 0] <= 1e-12)  # never inside when the smooth test says outside
    assert np.mean(g >= 0) > 0.5 * np.mean(d <= 0)  # and not uselessly conservative
    corner = (0.5 * np.asarray(body.size) + 0.05).reshape(3, 1)
    assert body_gap(corner, body, 0.05)[0] == pytest.approx(0.0, abs=1e-12)  # the box corner: exactly on it
    face = np.array([[0.0], [(0.5 * body.size[1] + 0.05) * 3 ** (1 / GAP_POWER)], [0.0]])
    assert body_gap(face, body, 0.05)[0] == pytest.approx(0.0, abs=1e-12)
    S = ca.DM(P[:, :50])
    np.testing.assert_allclose(np.asarray(body_gap(S, body, 0.05)).ravel(), g[:50], rtol=1e-12)


def test_mirrored_legs_give_mirrored_forces(four_run):
    p, _sol, _ex, ev = four_run
    for a, b in (("middle_left", "middle_right"), ("rear_left", "rear_right")):
        Fa, Fb = ev.force[a], ev.force[b]
        np.testing.assert_allclose(Fb[0], Fa[0], atol=1e-8 * np.max(np.abs(Fa)))
        np.testing.assert_allclose(Fb[1], -Fa[1], atol=1e-8 * np.max(np.abs(Fa)))
        np.testing.assert_allclose(Fb[2], Fa[2], atol=1e-8 * np.max(np.abs(Fa)))
    assert abs(ev.mean_force[1]) < 1e-6 * abs(ev.mean_force[0])


def test_phase_coupling_shifts_the_reference(four_run):
    p, sol, _ex, _ev = four_run
    P1 = sol.t.size - 1
    shift = round(0.5 * p.intervals) * 2  # hermite-simpson: two points per interval
    q_ref, q_rear = sol.q["middle_left"], sol.q["rear_left"]
    idx = [(k + shift) % P1 for k in range(P1)]
    np.testing.assert_allclose(q_rear[:, :P1], q_ref[:, idx], atol=1e-12)


def test_canonical_leg_with_base_pose_equals_placed_leg():
    robot = load_robot(PROBLEMS / "robots" / "cr6000.yaml")
    leg = robot.leg("rear_right")
    placed = LegModel(robot, leg)
    canon = LegModel(robot, canonical_leg(leg))
    R, pb = np.array(leg.base_rotation), np.array(leg.base_xyz)
    rng = np.random.default_rng(7)
    for _ in range(3):
        q, qd = rng.uniform(-1, 1, 4), rng.uniform(-1.5, 1.5, 4)
        flow = rng.uniform(-0.5, 0.5, 3)
        a = placed.fluid_torque(q, qd, flow, 0.0)
        b = canon.fluid_torque(q, qd, R.T @ flow, 0.0)
        F = R @ np.asarray(b[4]).ravel()
        np.testing.assert_allclose(np.asarray(a[4]).ravel(), F, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(np.asarray(a[5]).ravel(), R @ np.asarray(b[5]).ravel() + np.cross(pb, F),
                                   rtol=1e-12, atol=1e-10)
        np.testing.assert_allclose(np.asarray(a[2]).ravel(), np.asarray(b[2]).ravel(), rtol=1e-12, atol=1e-12)


def test_compiled_and_automatic_derivatives_agree(rear_run):
    """The same NLP with CasADi's own derivatives reaches the same optimum: the objective (thrust along the
    direction) and the binding power budget to 1e-6. The optimum is flat across the thrust direction (the
    other force components and the joint paths move by ~1e-4 for no change in thrust), so those agree only to
    the accuracy the optimiser needs, 1e-3."""
    p, tr, sol, _ex, _ev = rear_run
    auto = tr.solve(progress=False, derivatives="automatic")
    d = np.asarray(p.direction)
    assert auto.mean_force @ d == pytest.approx(sol.mean_force @ d, rel=1e-6)
    assert auto.mean_power == pytest.approx(sol.mean_power, rel=1e-6)
    np.testing.assert_allclose(auto.mean_force, sol.mean_force, rtol=0, atol=1e-3 * np.linalg.norm(sol.mean_force))
    np.testing.assert_allclose(auto.q["rear"], sol.q["rear"], atol=1e-3)


# ---- baseline and retiming -------------------------------------------------------------------------------------
def test_baseline_keeps_amplitude_and_holds_the_roll_joint(rear_run):
    p, _tr, sol, ex, ev = rear_run
    base = baseline_stroke(p, sol)
    q = sol.q["rear"]
    qb = base.q["rear"]
    for j in range(3):
        assert np.ptp(qb[j]) == pytest.approx(np.ptp(q[j]), rel=1e-2)
    assert np.ptp(qb[3]) == 0.0
    assert feathering_joints(p.legs[0].leg) == [3]
    bev = evaluate(p, base, ex)
    # the optimised stroke beats it per watt
    assert ev.mean_thrust / ev.mean_power > 2 * bev.mean_thrust / max(bev.mean_power, 1e-9)


def test_retimed_middle_period_is_periodic(rear_run):
    p, _tr, sol, ex, _ev = rear_run
    (r,) = retime_stroke(p, sol, ex, gridpoints=300)
    assert r.valid, r.reasons
    assert r.sd_mismatch < 1e-6
    assert r.period > 0
    q = r.trajectory.q
    np.testing.assert_allclose(q[:, -1], q[:, 0], atol=1e-6)


# ---- problems, CLI ----------------------------------------------------------------------------------------------
def _base_spec() -> dict:
    return {"kind": "stroke", "name": "x", "robot": str(PROBLEMS / "robots" / "cr6000.yaml"),
            "legs": [{"name": "middle_left"}, {"name": "middle_right", "follows": "middle_left", "phase": 0.5,
                                                "signs": [-1, 1, 1, -1]}],
            "period": {"period_s": 2.0}, "motion": {"kind": "prescribed", "speed_m_s": 0.2},
            "objective": {"kind": "max_thrust"}, "transcription": {"intervals": 20}}


@pytest.mark.parametrize("edit, key, expected", [
    (lambda s: s["legs"][1].update(phase=0.33), "legs[1].phase", "multiple of 1/20"),
    (lambda s: s["legs"][1].update(follows="rear_left"), "legs[1].follows", "expected one of middle_left"),
    (lambda s: s["legs"][1].update(signs=[1, 2, 1, 1]), "legs[1].signs", "1 or -1"),
    (lambda s: s.update(period={"min_s": 3, "max_s": 2}), "period.max_s", "min_s < max_s"),
    (lambda s: s["objective"].update(kind="max_thrus"), "objective.kind", "did you mean 'max_thrust'"),
    (lambda s: s.update(motion={"kind": "surge"}) or s["objective"].update(direction=[0, 1, 0]),
     "objective.direction", "body's x axis"),
    (lambda s: s["legs"][0].update(phse=0.5), "legs[0].phse", "unknown key"),
])
def test_bad_stroke_input_names_file_key_and_expectation(tmp_path, edit, key, expected):
    spec = _base_spec()
    edit(spec)
    path = write_problem(tmp_path, spec)
    with pytest.raises(InputError) as err:
        load_stroke_problem(path)
    assert err.value.file == str(path)
    assert err.value.key == key
    assert expected in err.value.expected


def test_every_shipped_stroke_problem_solves_coarse(rear_run, four_run):
    """Smoke test: every shipped stroke file solves on a coarse mesh. The rear-leg and four-leg surge files are
    the module's fixtures (20 and 12 intervals); any other is solved here on 10 intervals (where the four-leg
    hover converges in 73 iterations; it takes 208 on 8)."""
    files = sorted(PROBLEMS.glob("stroke_*.yaml"))
    assert len(files) >= 3
    solved = {REAR: rear_run[2], FOUR: four_run[1]}
    for f in files:
        sol = solved.get(f) or StrokeTranscription(coarse(f, 10)).solve(progress=False)
        assert sol.success, f
        assert sol.periodicity_error < 1e-9


def test_cli_stroke_writes_verified_outputs(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["stroke", str(REAR), "-o", str(out), "--intervals", "20", "--no-retime", "--quiet",
                 "--format", "csv,npz,json,ros2"]) == 0
    folder = out / "rear_leg_stroke"
    for name in ("stroke.csv", "stroke.npz", "stroke.json", "stroke.ros2.yaml", "thrust.png", "angle_of_attack.png",
                 "postures.png"):
        assert (folder / name).exists(), name
    # the ROS 2 message: one period of the leg, the NPZ's columns bit for bit
    msg = yaml.safe_load((folder / "stroke.ros2.yaml").read_text())
    names = ["hip_yaw", "hip_pitch", "knee", "roll"]
    assert msg["joint_names"] == names
    with np.load(folder / "stroke.npz") as z:
        for field, key, unit in (("positions", "q", "rad"), ("effort", "tau", "N_m")):
            np.testing.assert_array_equal([p[field] for p in msg["points"]],
                                          np.array([z[f"rear.{key}_{n}_{unit}"] for n in names]).T)
        t = [p["time_from_start"]["sec"] + 1e-9 * p["time_from_start"]["nanosec"] for p in msg["points"]]
        assert np.max(np.abs(np.array(t) - z["time_s"])) <= 1e-9
    meta = json.loads((folder / "stroke.json").read_text())
    assert meta["verified"] is True
    assert meta["exact"]["mean_thrust_N"] > 0
    header = (folder / "stroke.csv").read_text().splitlines()[0].split(",")
    assert "rear.force_y_N" in header and "total_force_x_N" in header
    assert "| rear_leg_stroke | baseline |" in (out / "summary.md").read_text()
    # plot redraws every figure of the strokes' folder from stroke.npz, through the run's own plot_stroke: the same
    # bytes as the run drew (in its child processes), and nothing but the PNGs rewritten
    files = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    pngs = sorted(str(p) for p in files if p.suffix == ".png")
    assert pngs == sorted(f"rear_leg_stroke/{n}.png" for n in ("thrust", "angle_of_attack", "joints", "postures",
                                                               "posture_strip"))
    capsys.readouterr()
    assert main(["plot", str(out)]) == 0
    wrote = sorted(str(Path(line.split(" ", 1)[1]).relative_to(out)) for line in capsys.readouterr().out.splitlines())
    assert wrote == pngs
    after = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert after == files


def test_cli_bad_stroke_file_is_one_line_exit_2(tmp_path, capsys):
    spec = _base_spec()
    spec["legs"][1]["phase"] = 1.5
    path = write_problem(tmp_path, spec)
    assert main(["stroke", str(path), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "legs[1].phase" in err[0] and str(path) in err[0]


def test_cli_infeasible_stroke_reports_ipopt_status_exit_3(tmp_path, capsys):
    """A thrust no leg can give: IPOPT's status on one line, exit 3, and nothing written."""
    spec = {"kind": "stroke", "name": "impossible", "robot": str(PROBLEMS / "robots" / "cr6000_rear_leg.yaml"),
            "legs": [{"name": "rear"}], "period": {"period_s": 3.0},
            "motion": {"kind": "prescribed", "speed_m_s": 0.2},
            "objective": {"kind": "cost_of_transport", "direction": [0, 1, 0], "required_thrust_N": 1e5},
            "transcription": {"intervals": 10}, "solver": {"ipopt": {"max_iter": 150}}}
    path = write_problem(tmp_path, spec)
    out = tmp_path / "o"
    assert main(["stroke", str(path), "-o", str(out), "--quiet"]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert any("IPOPT returned" in line and str(path) in line for line in err)
    assert not (out / "impossible").exists()


def test_failed_verification_is_exported_as_unverified(tmp_path, capsys, monkeypatch):
    """A stroke that fails verification is written under an UNVERIFIED name only, and the command exits 3."""
    import crabster_plan.stroke.run as stroke

    def failing(*args, **kwargs):
        return stroke.StrokeVerification(False, ("torque reaches 1.5 x its limit",), {})

    monkeypatch.setattr(stroke, "verify_stroke", failing)
    out = tmp_path / "o"
    assert main(["stroke", str(REAR), "-o", str(out), "--intervals", "10", "--no-retime", "--no-plots",
                 "--quiet", "--format", "csv,npz,json,ros2"]) == 3
    folder = out / "rear_leg_stroke"
    assert (folder / "stroke_UNVERIFIED.csv").exists()
    assert not (folder / "stroke.csv").exists()
    assert "# UNVERIFIED" in (folder / "stroke_UNVERIFIED.ros2.yaml").read_text()
    assert json.loads((folder / "stroke.json").read_text())["verified"] is False
    assert "fails verification" in capsys.readouterr().err


def test_speed_margin_holds_the_nlp_inside_a_fraction_of_the_speed_limits(tmp_path):
    text = REAR.read_text().replace("bounds: {speed_margin: 0.99}", "bounds: {speed_margin: 0.6}")
    assert "speed_margin: 0.6" in text
    path = tmp_path / "stroke_rear_leg.yaml"
    path.write_text(text.replace("robot: robots/", f"robot: {PROBLEMS / 'robots'}/"), encoding="utf-8")
    p = dataclasses.replace(load_stroke_problem(path), intervals=20)
    assert p.speed_margin == 0.6
    sol = StrokeTranscription(p).solve(progress=False)
    vb = p.velocity_bounds["rear"]
    finite = np.isfinite(vb)
    ratio = np.max(np.abs(sol.qd["rear"][finite]), axis=1) / vb[finite]
    assert np.max(ratio) <= 0.6 + 1e-8
    assert np.max(ratio) > 0.59  # it binds: the unconstrained stroke runs faster than 60 % somewhere
