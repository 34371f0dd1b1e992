"""The gait's physics against independent references: the leg's Newton-Euler pass on a moving base (the
equivalence principle in vacuum, the momentum of a carried leg), the whole robot standing still (the stance
study's foot forces, zero body acceleration, the holding power in vacuum), symmetry in a head current, a side
current loading the downstream feet, and the textbook gait's forces balancing the body."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from crabster_plan.gait.evaluate import ExactGait
from crabster_plan.gait.problem import load_gait_problem
from crabster_plan.gait.run import baseline_phases, evaluate_textbook
from crabster_plan.gait.transcription import weight_in_water
from crabster_plan.model.actuators import actuator_arrays
from crabster_plan.model.environment import CurrentProfile, current_from
from crabster_plan.model.hydrodynamics import RECOMMENDED
from crabster_plan.model.kinematics import forward_kinematics
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.points import nominal_foot, solve_foot_ik
from crabster_plan.model.robot import Fluid
from crabster_plan.motion.trajectory import Trajectory
from crabster_plan.posture.stance import Stance, StanceConditions, StanceModel, evaluate_stance

ROOT = Path(__file__).resolve().parents[2]
PROBLEM = ROOT / "problems" / "gaits" / "tripod_head_current.yaml"
HEXAPOD = Path(__file__).resolve().parent / "hexapod_tripod.yaml"


@pytest.fixture(scope="module")
def problem():
    return load_gait_problem(PROBLEM)


def _vacuum(robot):
    return dataclasses.replace(robot, fluid=Fluid(0.0, (0.0, 0.0, 0.0)))


def standing(problem, height=1.0, reach=1.05):
    """The robot standing still, level, every foot at its nominal place: body (18, 1), q per leg (n, 1)."""
    body = np.zeros((18, 1))
    body[2] = height
    q = {}
    for leg in problem.legs:
        m = LegModel(problem.robot, leg)
        res = solve_foot_ik(m, nominal_foot(leg, height, reach), np.zeros(leg.dof), *problem.q_bounds[leg.name])
        assert res.q is not None
        q[leg.name] = res.q[:, None]
    zero = {k: np.zeros_like(v) for k, v in q.items()}
    return body, q, zero


def in_current(problem, speed, from_deg):
    env = dataclasses.replace(problem.environment, current_world=tuple(current_from(speed, from_deg)))
    return dataclasses.replace(problem, environment=env)


# ---- the leg on a moving base ----------------------------------------------------------------------------------
def test_a_base_acceleration_is_gravity_in_vacuum():
    """Einstein's elevator: in vacuum a base accelerating at a0 loads the joints as gravity -a0 would."""
    robot = _vacuum(load_gait_problem(PROBLEM).robot)
    rng = np.random.default_rng(4)
    for leg in (robot.legs[0], robot.legs[2]):
        m = LegModel(robot, leg)
        mb = m.moving_base_dynamics
        for _ in range(3):
            q, qd, qdd = (rng.uniform(-1, 1, leg.dof) for _ in range(3))
            a0, g = rng.normal(size=3), np.array([0.0, 0.0, -9.81])
            tau = np.asarray(mb(q, qd, qdd, np.zeros(3), g, 0.0, a0, np.zeros(3), np.zeros(3))[0]).ravel()
            # the leg base sits off the body origin: its acceleration there is a0 (the body does not turn here)
            ref = np.asarray(m.inverse_dynamics(q, qd, qdd, np.zeros(3), g - a0, 0.0)).ravel()
            np.testing.assert_allclose(tau, ref, rtol=1e-12, atol=1e-9)
            still = np.asarray(mb(q, qd, qdd, np.zeros(3), g, 0.0, np.zeros(3), np.zeros(3), np.zeros(3))[0])
            np.testing.assert_allclose(still.ravel(), np.asarray(m.inverse_dynamics(q, qd, qdd, np.zeros(3), g,
                                                                                   0.0)).ravel(), rtol=1e-12)


def test_the_momentum_of_a_carried_leg():
    """A still leg on a base accelerating at a0 (vacuum): the momentum rate is m a0 and its moment c x m a0, with m
    the links' masses and c their centre of mass (summed independently from the link inertias and the frames)."""
    robot = _vacuum(load_gait_problem(PROBLEM).robot)
    leg = robot.legs[2]
    m = LegModel(robot, leg)
    q = np.array([0.3, -0.4, 0.7, 0.1])
    a0 = np.array([0.2, -0.5, 1.5])
    _tau, F, M = (np.asarray(v).ravel() for v in m.moving_base_dynamics(q, np.zeros(4), np.zeros(4), np.zeros(3),
                                                                           np.zeros(3), 0.0, a0, np.zeros(3),
                                                                           np.zeros(3)))
    fr = forward_kinematics(leg, ca.DM(q))
    mass = sum(li.mass for li in m.inertias)
    first = sum(li.mass * np.asarray(fr.o[j] + ca.mtimes(fr.R[j], ca.DM(li.com))).ravel()
                for j, li in enumerate(m.inertias, start=1))
    np.testing.assert_allclose(F, mass * a0, rtol=1e-12)
    # about the body origin: the links' centre of mass from the body origin
    Rb, pb = np.array(leg.base_rotation), np.array(leg.base_xyz)
    np.testing.assert_allclose(M, np.cross(pb * mass + Rb @ first, a0), rtol=1e-10, atol=1e-9)


# ---- the whole robot standing still --------------------------------------------------------------------------
def test_standing_still_gives_the_stance_studys_foot_forces(problem):
    """Zero speed, zero current: the gait's least-squares foot forces are the stance study's, whose distribution
    is a separate NLP with friction cones (not binding here) on its own load functions."""
    p = in_current(problem, 0.0, 0.0)
    ex = ExactGait(p)
    body, q, zero = standing(p)
    stance = np.ones((len(p.legs), 1), bool)
    f = ex.balance_forces(body, q, zero, zero, stance)[:, :, 0]
    sm = StanceModel(p.robot)
    rep = evaluate_stance(sm, Stance(np.concatenate([q[leg.name][:, 0] for leg in p.legs]), 0.0, 0.0, 1.0),
                          StanceConditions(friction=p.friction))
    np.testing.assert_allclose(f, rep.foot_forces, rtol=1e-6, atol=1e-6 * np.abs(f).max())
    # and they carry the robot's weight in water
    assert f[2].sum() == pytest.approx(weight_in_water(p.robot), rel=1e-9)


def in_profile(problem, profile):
    env = dataclasses.replace(problem.environment, profile=profile)
    return dataclasses.replace(problem, environment=env)


@pytest.fixture(scope="module")
def hexapod():
    """The test hexapod (one leg file: one profiled leg function to build, not the CR6000's two)."""
    return load_gait_problem(HEXAPOD)


def test_standing_in_a_current_profile_gives_the_stance_studys_foot_forces(hexapod):
    """Standing still in a 0.4 m/s side current over the seabed's boundary layer: every strip of the gait's legs
    and the body see the current at their own height (the gait's water column is built from its body pose
    variables), and the least-squares foot forces are the stance study's, whose profiled loads are written
    separately on the stance's attitude and height. The profile slows the water near the bed: less drag, so the
    downstream feet carry less than in the uniform current."""
    profile = CurrentProfile("log_law", 1.0, roughness=0.01)
    p = in_profile(in_current(hexapod, 0.4, 90.0), profile)
    body, q, zero = standing(p, height=0.9)
    stance = np.ones((len(p.legs), 1), bool)
    f = ExactGait(p).balance_forces(body, q, zero, zero, stance)[:, :, 0]
    sm = StanceModel(p.robot, RECOMMENDED, profile)
    rep = evaluate_stance(sm, Stance(np.concatenate([q[leg.name][:, 0] for leg in p.legs]), 0.0, 0.0, 0.9),
                          StanceConditions(current=tuple(current_from(0.4, 90.0)), friction=p.friction))
    np.testing.assert_allclose(f, rep.foot_forces, rtol=1e-6, atol=1e-6 * np.abs(f).max())
    uniform = ExactGait(in_current(hexapod, 0.4, 90.0)).balance_forces(body, q, zero, zero, stance)[:, :, 0]
    # the current from the left (+y) pushes the robot towards -y (the seabed's friction holds it back: +y), and
    # its moment loads the right (downstream) feet
    right = [i for i, leg in enumerate(p.legs) if leg.name.endswith("right")]
    drag_uniform, drag_profile = uniform[1].sum(), f[1].sum()
    assert 0 < drag_profile < 0.9 * drag_uniform
    assert f[2, right].sum() < uniform[2, right].sum()


def test_a_profile_of_factor_one_is_the_uniform_current(hexapod):
    """A power law of exponent 0 is 1 at every height: the profiled functions (a water column per strip) give the
    uniform current's foot forces."""
    p = in_current(hexapod, 0.4, 30.0)
    body, q, zero = standing(p, height=0.9)
    stance = np.ones((len(p.legs), 1), bool)
    flat = ExactGait(in_profile(p, CurrentProfile("power_law", 1.0, exponent=0.0)))
    f = flat.balance_forces(body, q, zero, zero, stance)[:, :, 0]
    assert flat.leg_fn[p.legs[0].name][0].name().endswith("power_law_exact")  # the profiled function indeed
    np.testing.assert_allclose(f, ExactGait(p).balance_forces(body, q, zero, zero, stance)[:, :, 0], rtol=0,
                               atol=1e-9 * np.abs(f).max())


def test_a_still_body_with_fixed_feet_does_not_accelerate(problem):
    """With the balancing forces the body's residual is zero at zero acceleration; it is affine in the
    acceleration with an invertible mass matrix (at least the robot's rigid mass along each axis), so zero is the
    body's acceleration."""
    p = in_current(problem, 0.2, 30.0)
    ex = ExactGait(p)
    body, q, zero = standing(p)
    stance = np.ones((len(p.legs), 1), bool)
    f = ex.balance_forces(body, q, zero, zero, stance)
    r0, _ = ex.body_at(body, ex.legs_at(body, q, zero, zero, f))
    W = weight_in_water(p.robot)
    assert np.abs(r0).max() < 1e-9 * W
    cols = []
    for i in range(6):
        b = body.copy()
        b[12 + i] = 1.0
        r, _ = ex.body_at(b, ex.legs_at(b, q, zero, zero, f))
        cols.append(r[:, 0] - r0[:, 0])
    Mb = -np.array(cols).T
    acc = np.linalg.solve(Mb, -r0[:, 0])
    assert np.abs(acc).max() < 1e-9
    rigid = p.robot.body.mass + sum(li.mass for leg in p.robot.legs for li in LegModel(p.robot, leg).inertias)
    assert np.all(np.diag(Mb)[0:3] > rigid)


def test_in_vacuum_standing_costs_the_holding_power(problem):
    """In vacuum at zero speed the electrical power is the copper loss of the holding torques, R (k tau)^2 summed,
    with the torques from the stance study's holding function (inverse dynamics minus J^T f)."""
    p = dataclasses.replace(in_current(problem, 0.0, 0.0), robot=_vacuum(problem.robot))
    ex = ExactGait(p)
    body, q, zero = standing(p)
    stance = np.ones((len(p.legs), 1), bool)
    f = ex.balance_forces(body, q, zero, zero, stance)
    t = np.array([0.0, 1.0])
    rep = lambda a: np.repeat(a, 2, axis=1)  # noqa: E731
    ev = ex.evaluate(t, rep(body), {k: rep(v) for k, v in q.items()}, {k: rep(v) for k, v in zero.items()},
                     {k: rep(v) for k, v in zero.items()}, np.repeat(f, 2, axis=2), np.ones((len(p.legs), 2), bool),
                     1e-9)
    sm = StanceModel(p.robot)
    qq = np.concatenate([q[leg.name][:, 0] for leg in p.legs])
    tau = np.asarray(sm.holding(qq, 0.0, 0.0, np.zeros(3), f[:, :, 0], 0.0, 1.0)).ravel()
    loss = 0.0
    for leg, sl in zip(p.legs, sm.slices, strict=True):
        a = actuator_arrays(leg)
        i = tau[sl] * a["current_per_torque"]
        loss += float(np.nansum(a["resistance"] * i * i))
    assert loss > 10.0  # the CR6000 holds itself up with copper losses
    assert ev.electrical_power[0] == pytest.approx(loss, rel=1e-9)


def test_mirrored_legs_in_a_head_current_carry_mirrored_loads(problem):
    """Standing in a current from ahead, the left and right feet's forces are mirror images (f_y opposite) and the
    mirrored legs' torques equal up to the joint signs of the mirror map."""
    p = in_current(problem, 0.4, 0.0)
    ex = ExactGait(p)
    body, q, zero = standing(p)
    f = ex.balance_forces(body, q, zero, zero, np.ones((len(p.legs), 1), bool))[:, :, 0]
    sm = StanceModel(p.robot)
    for i, j in enumerate(sm.mirror_leg):
        np.testing.assert_allclose(f[:, i] * [1, -1, 1], f[:, j], rtol=1e-8, atol=1e-6)
    legs = ex.legs_at(body, q, zero, zero, f[:, :, None])
    for i, j in enumerate(sm.mirror_leg):
        a, b = p.legs[i].name, p.legs[j].name
        np.testing.assert_allclose(np.abs(legs[a]["tau"][:, 0]), np.abs(legs[b]["tau"][:, 0]), rtol=1e-8,
                                   atol=1e-6)


def test_a_side_current_loads_the_downstream_feet(problem):
    """A current from the left (flowing to -y) pushes the robot to the right: the right feet press harder on the
    seabed than in still water, the left feet less."""
    ex0 = ExactGait(in_current(problem, 0.0, 0.0))
    p = in_current(problem, 0.5, 90.0)
    ex = ExactGait(p)
    body, q, zero = standing(p)
    on = np.ones((len(p.legs), 1), bool)
    f0 = ex0.balance_forces(body, q, zero, zero, on)[2, :, 0]
    f = ex.balance_forces(body, q, zero, zero, on)[2, :, 0]
    right = np.array([leg.base_xyz[1] < 0 for leg in p.legs])
    assert np.all(f[right] > f0[right] + 1.0)
    assert np.all(f[~right] < f0[~right] - 1.0)
    assert f.sum() == pytest.approx(f0.sum(), rel=1e-6)  # a horizontal current leaves the vertical balance


def test_the_textbook_gaits_forces_balance_the_body(problem):
    """The baseline's least-squares forces zero the body's Newton-Euler residual at every sample, and its stance
    feet stay on their places (the cycloid swing and the stance strokes of the textbook gait)."""
    ex = ExactGait(problem)
    ev = evaluate_textbook(problem, ex, baseline_phases(problem), 6.0, 0.6, 25)
    W = weight_in_water(problem.robot)
    assert np.abs(ev.body_residual).max() < 1e-8 * W
    assert np.all(np.abs(ev.feet[2][ev.stance]) < 1e-6)
    assert np.all(ev.normal_force[ev.stance] > 0)
    assert ev.speed == pytest.approx(0.1)
    # a head current: the stance feet push the robot forward against the drag (sum f_x > 0)
    assert np.all(ev.forces[0].sum(axis=0) > 0)


def test_the_nlp_holds_the_limits_at_every_sample_the_verification_checks(monkeypatch):
    """The joints' position rows between the points are the exported interpolant at every sample of the
    verification grid inside a step (not only the middle), the speed rows its rate at the middles, and the
    torque-speed envelope rows are moved in by ``torque_margin`` (their bound ``m`` keeps ``|tau|/stall +
    |qd|/no_load <= m``)."""
    from crabster_plan.gait.run import initial_guess
    from crabster_plan.gait.transcription import GaitTranscription

    monkeypatch.setenv("CRABSTER_PLAN_NO_COMPILE", "1")  # rows and bounds only: no solve, no compile needed
    p = dataclasses.replace(load_gait_problem(HEXAPOD), torque_margin=0.8)
    tr = GaitTranscription(p)
    assert tr.step_fractions == (0.25, 0.5, 0.75)
    x = initial_guess(tr, ExactGait(p))
    g = np.asarray(ca.Function("lin", [tr.var.x], [tr.core.linear])(x)).ravel()
    lo, hi = tr.core.linear_rows.bounds
    rows, o = {}, 0
    for label, n in tr.core.linear_rows.labels:
        rows[label] = slice(o, o + n)
        o += n
    W, T = (np.asarray(v) for v in tr.report_fn(x)[0:2])
    T = float(T.ravel()[0])
    t_pts = tr.scheme.times(tr.N, T)
    fine = np.linspace(0.0, T, tr.N * p.samples_per_interval + 1)
    inside = fine[np.min(np.abs(fine[:, None] - t_pts[None, :]), axis=1) > 1e-9]
    for leg in p.legs:
        q, qd, qdd = (W[tr.lay.leg(leg.name, k)] * s[leg.name][:, None]
                      for k, s in (("q", tr.q_s), ("qd", tr.v_s), ("qdd", tr.a_s)))
        qi = Trajectory(t_pts, q, qd, qdd, leg.joint_names).sample(inside)[0]
        rq = g[rows[f"joint limits between points {leg.name}"]].reshape(leg.dof, -1, order="F")
        rv = g[rows[f"speed between points {leg.name}"]].reshape(leg.dof, -1, order="F") * tr.v_s[leg.name][:, None]
        # the positions: the interpolant at every sample of the verification grid inside a step; the speeds: at
        # the middle of each step (ocp.nlp.add_midstep_limits says why)
        assert rq.shape[1] == inside.size
        assert np.allclose(np.sort(rq, axis=1), np.sort(qi, axis=1), rtol=0, atol=1e-12)
        mid = Trajectory(t_pts, q, qd, qdd, leg.joint_names).sample(0.5 * (t_pts[1:] + t_pts[:-1]))[1]
        assert np.allclose(rv, mid, rtol=0, atol=1e-10)
        lq, uq = p.q_bounds[leg.name]
        sl = rows[f"joint limits between points {leg.name}"]
        assert np.array_equal(lo[sl].reshape(leg.dof, -1, order="F")[:, 0], lq)
        assert np.array_equal(hi[sl].reshape(leg.dof, -1, order="F")[:, 0], uq)
    pr, o = tr.core.point_rows, 0
    envelope = 0
    for label, n in pr.labels:
        if label.startswith("torque-speed envelope"):
            assert set(pr.lo[o:o + n]) == {-0.8} and set(pr.hi[o:o + n]) == {0.8}
            envelope += n
        o += n
    assert envelope == len(p.legs) * 2 * 4 * tr.P
