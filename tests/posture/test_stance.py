"""The whole robot standing in a current (crabster_plan.posture.stance, crabster_plan.posture.stance_optimise).

Independent checks: the loads against per-leg numeric calls of the leg and body models rotated with the
robot file's own ``rpy_matrix``; the weight in water against the summed masses and volumes; hand-made
reaction cases against closed forms; the centre of pressure against the foot-force centroid; the holding
torques against inverse dynamics minus a finite-difference foot Jacobian; mirror symmetry of loads and of the
optimiser's stances.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from crabster_plan.model.constants import DEG, G0
from crabster_plan.model.environment import current_from, current_vector
from crabster_plan.model.hydrodynamics import Quadrature
from crabster_plan.model.points import foot_position
from crabster_plan.model.robot import rpy_matrix
from crabster_plan.model.robot_file import load_robot
from crabster_plan.model.support import convex_hull, edge_distances, polygon_margin
from crabster_plan.posture.stance import (
    AT_REST,
    Stance,
    StanceConditions,
    StanceModel,
    evaluate_stance,
    mirror_stance,
    mirror_vector,
    nominal_stance,
    reaction_numbers,
)
from crabster_plan.posture.stance_optimise import OBJECTIVES, optimise_stance, stance_current_sweep

ROBOT = Path(__file__).resolve().parents[2] / "problems" / "robots" / "cr6000.yaml"
MIRROR_MOMENT = np.array([-1.0, 1.0, -1.0])  # a moment (axial vector) mirrors as -M m


@pytest.fixture(scope="module")
def robot():
    return load_robot(ROBOT)


@pytest.fixture(scope="module")
def model(robot):
    return StanceModel(robot)


@pytest.fixture(scope="module")
def nominal(model):
    return nominal_stance(model, 1.0)


def random_stance(model, seed=0) -> Stance:
    rng = np.random.default_rng(seed)
    q = model.lower + rng.random(model.n) * (model.upper - model.lower)
    return Stance(q, rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(0.8, 1.4))


def loads(model, s: Stance, current, eps=0.0):
    return [np.asarray(v, float) for v in model.loads(s.q, s.roll, s.pitch, s.height, np.asarray(current), eps)]


# ---- loads ---------------------------------------------------------------------------------------------
def test_loads_are_the_rotated_sums_of_the_leg_and_body_models(model):
    s = random_stance(model, 1)
    cur = np.array([0.3, -0.2, 0.05])
    R = rpy_matrix(s.roll, s.pitch, 0.0)  # Rz(0) Ry(pitch) Rx(roll), the robot file's convention
    flow, g = R.T @ cur, R.T @ np.array([0.0, 0.0, -G0])
    Fh = np.asarray(model.body.hydro(flow, 0.0)[0]).ravel()
    Mh = np.asarray(model.body.hydro(flow, 0.0)[1]).ravel()
    Fw, Mw = (np.asarray(v).ravel() for v in model.body.weight(g))
    feet = []
    for leg, sl in zip(model.legs, model.slices, strict=True):
        out = leg.fluid_torque(s.q[sl], np.zeros(leg.n), flow, 0.0)
        Fh, Mh = Fh + np.asarray(out[4]).ravel(), Mh + np.asarray(out[5]).ravel()
        fw, mw = leg.weight_wrench(s.q[sl], g)
        Fw, Mw = Fw + np.asarray(fw).ravel(), Mw + np.asarray(mw).ravel()
        feet.append(R @ np.asarray(foot_position(leg)(s.q[sl])).ravel())
    hf, hm, wf, wm, P, gaps = loads(model, s, cur)
    assert np.linalg.norm(Fh) > 10.0  # a real load, not a trivial zero
    np.testing.assert_allclose(hf.ravel(), R @ Fh, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(hm.ravel(), R @ Mh, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(wf.ravel(), R @ Fw, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(wm.ravel(), R @ Mw, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(P, np.array(feet).T, atol=1e-12)
    np.testing.assert_allclose(gaps.ravel(), np.array(feet)[:, 2] + s.height, atol=1e-12)


def test_a_current_profile_loads_the_stance_as_each_leg_in_its_water_column(robot, model, monkeypatch):
    """With a 1/7 power-law current the stance's loads are the sums of leg models built for the stance's own
    water column (seabed normal and height from its attitude and height) and the body's drag at its centre of
    pressure; the near-bed robot takes less than in the uniform current at the reference height, and the holding
    torques see the profile too."""
    from crabster_plan.model.environment import CurrentProfile, WaterColumn
    from crabster_plan.model.hydrodynamics import RECOMMENDED
    from crabster_plan.model.leg_model import LegModel
    monkeypatch.setenv("CRABSTER_PLAN_NO_COMPILE", "1")  # new functions only this test uses: no gcc for them
    profile = CurrentProfile("power_law", 1.5, 1 / 7)
    prof_model = StanceModel(robot, profile=profile)
    s = random_stance(model, 3)
    cur = np.array([0.4, 0.1, 0.0])
    R = rpy_matrix(s.roll, s.pitch, 0.0)
    flow = R.T @ cur
    column = WaterColumn(profile, tuple(flow), tuple(R.T @ np.array([0.0, 0.0, 1.0])), s.height)
    Fh = np.asarray(prof_model.body.hydro(flow + column.excess(np.asarray(robot.body.centre_of_pressure)), 0.0)[0])
    Fh = Fh.ravel()
    for leg, sl in zip(robot.legs, prof_model.slices, strict=True):
        m = LegModel(robot, leg, RECOMMENDED, water=column)
        Fh = Fh + m.evaluate_fluid(s.q[sl], np.zeros(m.n), flow)["force_body"]
    hf = loads(prof_model, s, cur)[0].ravel()
    np.testing.assert_allclose(hf, R @ Fh, rtol=1e-10, atol=1e-9)
    uniform = loads(model, s, cur)[0].ravel()
    assert np.linalg.norm(hf) < 0.97 * np.linalg.norm(uniform)
    f = np.tile([[0.0], [0.0], [500.0]], (1, prof_model.L))
    a = np.asarray(prof_model.holding(s.q, s.roll, s.pitch, cur, f, 0.0, s.height)).ravel()
    b = np.asarray(prof_model.holding(s.q, s.roll, s.pitch, cur, f, 0.0, s.height + 0.3)).ravel()
    assert np.abs(a - b).max() > 1e-3  # the height above the bed changes the current the legs hold against


def test_still_water_reaction_is_the_weight_in_water(model):
    s = random_stance(model, 2)
    mass = model.robot.body.mass + sum(li.mass for leg in model.legs for li in leg.inertias)
    volume = model.robot.body.volume + sum(li.volume for leg in model.legs for li in leg.inertias)
    W = (mass - 1025.0 * volume) * G0
    assert mass == pytest.approx(600.0, abs=1.0)  # MODEL.md §10: about 600 kg in air
    rep = evaluate_stance(model, s, StanceConditions(current=(0.0, 0.0, 0.0)))
    assert np.abs(rep.hydro_force).max() == 0.0 and np.abs(rep.hydro_moment).max() == 0.0
    assert rep.drag_force == 0.0 and rep.friction_usage < 1e-12  # the weight is vertical to rounding
    np.testing.assert_allclose(rep.reaction_force, [0.0, 0.0, W], atol=1e-9)  # vertical at any attitude
    assert pytest.approx(983.0, abs=1.0) == W


def test_quadrature_does_not_matter_at_rest(robot, model):
    """At rest in a uniform flow the normal speed is constant on each segment: every rule exact for affine
    integrands gives the same loads and holding torques."""
    s = random_stance(model, 3)
    cur = current_vector(0.6, 30.0)
    f = np.random.default_rng(0).normal(size=(3, model.L)) * 50
    ref = loads(model, s, cur)
    tau = np.asarray(model.holding(s.q, s.roll, s.pitch, cur, f, 0.0, s.height))
    for quad in (Quadrature("gauss", 2), Quadrature("exact", 10), Quadrature("midpoint", 3)):
        other = StanceModel(robot, quad)
        for a, b in zip(ref, loads(other, s, cur), strict=True):
            np.testing.assert_allclose(b, a, rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(np.asarray(other.holding(s.q, s.roll, s.pitch, cur, f, 0.0, s.height)), tau,
                                   rtol=1e-10, atol=1e-9)
    assert model.quadrature == AT_REST


# ---- conventions ---------------------------------------------------------------------------------------
def test_current_direction_convention():
    np.testing.assert_allclose(current_vector(0.5, 0.0), [0.5, 0.0, 0.0], atol=1e-15)  # from behind
    np.testing.assert_allclose(current_from(0.5, 0.0), [-0.5, 0.0, 0.0], atol=1e-15)  # from ahead
    np.testing.assert_allclose(current_from(0.5, 90.0), [0.0, -0.5, 0.0], atol=1e-15)  # from the left side


def test_cyclic_order_from_the_hip_angles(model):
    assert [model.leg_names[i] for i in model.order] == ["forward_left", "middle_left", "rear_left", "rear_right",
                                                         "middle_right", "forward_right"]


# ---- reaction, friction, centre of pressure, polygon ---------------------------------------------------
def test_friction_and_centre_of_pressure_closed_forms():
    # weight W at the body origin, a horizontal force F at height z above it, seabed h below: the reaction is
    # (-F, 0, W) with moment -(0, z F, 0); the CoP moves downstream by F (z + h) / W, usage F / (mu W)
    W, F, z, h, mu = 900.0, 120.0, 0.3, 1.1, 0.6
    floats, usage, cop = reaction_numbers([-F, 0.0, W], [0.0, -z * F, 0.0], h, mu)
    assert not floats
    assert usage == pytest.approx(F / (mu * W), rel=1e-14)
    np.testing.assert_allclose(cop, [F * (z + h) / W, 0.0], atol=1e-14)
    # a sideways force along +y moves it along +y; a pure moment about x shifts it by M_x / W
    _, _, cop = reaction_numbers([0.0, -F, W], [z * F + 45.0, 0.0, 0.0], h, mu)
    np.testing.assert_allclose(cop, [0.0, (F * (z + h) + 45.0) / W], atol=1e-14)
    floats, usage, cop = reaction_numbers([10.0, 0.0, -5.0], [0.0, 0.0, 0.0], h, mu)
    assert floats and usage == np.inf and np.all(np.isnan(cop))


def test_polygon_margin_on_a_square():
    sq = np.array([[0.0, 1.0, 1.0, 0.0], [0.0, 0.0, 1.0, 1.0]])
    assert polygon_margin(sq, np.array([0.25, 0.5])) == pytest.approx(0.25)
    assert polygon_margin(sq, np.array([1.5, 0.5])) == pytest.approx(-0.5)
    assert polygon_margin(sq, np.array([2.0, 2.0])) == pytest.approx(-np.sqrt(2.0))
    np.testing.assert_allclose(edge_distances(sq, np.array([0.5, 0.2])), [0.2, 0.5, 0.8, 0.5])
    pts = np.concatenate([sq, [[0.5, 0.3], [0.5, 0.7]]], axis=1)  # interior points are dropped
    hull = convex_hull(pts)
    assert hull.shape == (2, 4)
    assert np.sum(hull[0] * np.roll(hull[1], -1) - np.roll(hull[0], -1) * hull[1]) / 2 == pytest.approx(1.0)


def test_floating_robot_is_reported_not_divided(robot):
    light = replace(robot, body=replace(robot.body, volume=1.0))
    m = StanceModel(light)
    rep = evaluate_stance(m, nominal_stance(m), StanceConditions(current=tuple(current_from(0.2, 0.0))))
    assert rep.floats and rep.friction_usage == np.inf and rep.tipover_margin == -np.inf
    assert rep.distribution_status == "floats" and not rep.distribution_feasible


# ---- foot forces and holding torques -------------------------------------------------------------------
def test_foot_forces_balance_and_stay_in_the_cones(model, nominal):
    c = StanceConditions(current=tuple(current_from(0.4, 0.0)), friction=0.5)
    rep = evaluate_stance(model, nominal, c)
    f, P = rep.foot_forces, rep.feet
    assert rep.distribution_feasible  # judged below by the balance and the cones, not by IPOPT's status
    scale = np.linalg.norm(rep.reaction_force)
    np.testing.assert_allclose(f.sum(axis=1), rep.reaction_force, atol=1e-8 * scale)
    np.testing.assert_allclose(np.cross(P.T, f.T).sum(axis=0), rep.reaction_moment, atol=1e-8 * scale)
    assert np.all(f[2] >= 0.0)
    assert np.all(np.hypot(f[0], f[1]) <= c.friction * f[2] * (1 + 1e-7) + 1e-9)
    np.testing.assert_allclose(rep.foot_normal, f[2])
    # all feet on the seabed: the CoP is the normal forces' centroid
    np.testing.assert_allclose(rep.centre_of_pressure, (P[:2] * f[2]).sum(axis=1) / f[2].sum(), atol=1e-9)
    assert np.abs(rep.gaps).max() < 1e-9
    assert 0.0 < rep.friction_usage < 1.0 and rep.tipover_margin > 0.0 and rep.order_convex


def test_holding_torques_are_inverse_dynamics_minus_jacobian_transpose(model):
    s = random_stance(model, 4)
    cur = current_vector(0.3, 200.0)
    f = np.random.default_rng(5).normal(size=(3, model.L)) * 80.0
    tau = np.asarray(model.holding(s.q, s.roll, s.pitch, cur, f, 0.0, s.height)).ravel()
    R = rpy_matrix(s.roll, s.pitch, 0.0)
    flow, g = R.T @ cur, R.T @ np.array([0.0, 0.0, -G0])
    for i, (leg, sl) in enumerate(zip(model.legs, model.slices, strict=True)):
        q = s.q[sl]
        foot = foot_position(leg)
        J = np.zeros((3, leg.n))
        for k in range(leg.n):  # central differences of the foot position
            d = np.zeros(leg.n)
            d[k] = 1e-6
            J[:, k] = (np.asarray(foot(q + d)).ravel() - np.asarray(foot(q - d)).ravel()) / 2e-6
        z = np.zeros(leg.n)
        rnea = np.asarray(leg.inverse_dynamics(q, z, z, flow, g, 0.0)).ravel()
        np.testing.assert_allclose(tau[sl], rnea - J.T @ (R.T @ f[:, i]), rtol=1e-7, atol=1e-6)


# ---- symmetry ------------------------------------------------------------------------------------------
def test_mirrored_stance_gives_mirrored_loads(model):
    s = random_stance(model, 6)
    cur = np.array([0.2, 0.35, 0.0])
    ms = mirror_stance(model, s)
    hf, hm, wf, wm, P, gaps = loads(model, s, cur)
    hf2, hm2, wf2, wm2, P2, gaps2 = loads(model, ms, mirror_vector(cur))
    np.testing.assert_allclose(hf2.ravel(), mirror_vector(hf.ravel()), atol=1e-9)
    np.testing.assert_allclose(hm2.ravel(), MIRROR_MOMENT * hm.ravel(), atol=1e-9)
    np.testing.assert_allclose(wf2.ravel(), mirror_vector(wf.ravel()), atol=1e-9)
    np.testing.assert_allclose(wm2.ravel(), MIRROR_MOMENT * wm.ravel(), atol=1e-9)
    swap = model.mirror_leg
    np.testing.assert_allclose(P2[:, swap], mirror_vector(P.T).T, atol=1e-12)
    np.testing.assert_allclose(gaps2.ravel()[swap], gaps.ravel(), atol=1e-12)
    np.testing.assert_allclose(mirror_stance(model, ms).q, s.q)
    assert [model.leg_names[j] for j in swap] == ["forward_right", "forward_left", "middle_right", "middle_left",
                                                  "rear_right", "rear_left"]


def test_current_from_the_other_side_mirrors_the_optimum(model, nominal):
    left = StanceConditions(current=tuple(current_from(0.5, 90.0)))
    right = StanceConditions(current=tuple(current_from(0.5, -90.0)))
    a = optimise_stance(model, left, "drag_force", seeds=[nominal]).best
    b = optimise_stance(model, right, "drag_force", seeds=[nominal]).best
    assert b.value == pytest.approx(a.value, rel=1e-6)
    assert a.value < 0.6 * evaluate_stance(model, nominal, left).drag_force
    m = mirror_stance(model, a.stance)
    assert abs(a.stance.roll) > 1e-3  # the body leans, and the mirror image leans the other way
    np.testing.assert_allclose(b.stance.q, m.q, atol=1e-4)
    assert b.stance.roll == pytest.approx(m.roll, abs=1e-5)
    assert b.stance.pitch == pytest.approx(m.pitch, abs=1e-5)
    assert b.stance.height == pytest.approx(m.height, abs=1e-6)


# ---- optimiser -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("objective", OBJECTIVES)
def test_optimum_is_no_worse_than_nominal_and_feasible(model, nominal, objective):
    c = StanceConditions(current=tuple(current_from(0.3, 0.0)), friction=0.5, min_normal_force=10.0)
    nom = evaluate_stance(model, nominal, c)
    res = optimise_stance(model, c, objective, seeds=[nominal])
    assert all(r["success"] for r in res.runs)  # the optimum is judged below against the nominal stance
    best = res.best
    rep = best.report
    if objective == "tipover_margin":
        assert best.value >= nom.tipover_margin - 1e-9
    else:
        assert best.value <= nom.objective(objective) + 1e-9
    s = best.stance
    assert np.all(s.q >= model.lower - 1e-9) and np.all(s.q <= model.upper + 1e-9)
    assert np.abs(rep.gaps).max() <= 1e-6  # every foot on the seabed
    f = rep.foot_forces
    assert np.all(np.hypot(f[0], f[1]) <= c.friction * f[2] * (1 + 1e-6)) and np.all(f[2] >= 10.0 - 1e-6)
    np.testing.assert_allclose(f.sum(axis=1), rep.reaction_force, atol=1e-8 * np.linalg.norm(rep.reaction_force))
    assert rep.worst_ratio <= 1.0 + 1e-6 and rep.order_convex
    assert abs(s.roll) <= 15 * DEG + 1e-9 and abs(s.pitch) <= 15 * DEG + 1e-9 and 0.6 - 1e-9 <= s.height <= 1.6
    assert rep.friction_usage < 1.0 and rep.tipover_margin > 0.0


def test_optional_constraints_bind(model, nominal):
    c = StanceConditions(current=tuple(current_from(0.5, 0.0)), min_tipover_margin=1.6, max_friction_usage=0.7)
    best = optimise_stance(model, c, "drag_force", seeds=[nominal]).best
    assert best.report.tipover_margin >= 1.6 - 1e-6 and best.report.friction_usage <= 0.7 + 1e-6
    free = optimise_stance(model, replace(c, min_tipover_margin=None, max_friction_usage=None), "drag_force",
                           seeds=[nominal]).best
    assert free.report.tipover_margin < 1.6 and best.value > free.value  # the constraint costs drag


def test_unknown_objective_is_named(model):
    with pytest.raises(ValueError, match="drag_force"):
        optimise_stance(model, StanceConditions(), "drag")


def test_current_sweep_rows_and_progress(model, nominal):
    calls = []
    rows = stance_current_sweep(model, [0.2, 0.4], [180.0], nominal, "drag_force",
                                progress=lambda k, n, row: calls.append((k, n)))
    assert calls == [(1, 2), (2, 2)] and len(rows) == 2
    for r in rows:
        assert r.best is not None and r.value <= r.nominal_value and r.saving > 0.2
        assert r.gain == pytest.approx(r.nominal_value - r.value)
    # drag scales with the speed squared at a fixed stance (the nominal)
    assert rows[1].nominal_value == pytest.approx(4 * rows[0].nominal_value, rel=1e-9)


def test_feet_off_the_centre_of_pressure_edge_unload(model):
    """With the centre of pressure on the edge between two feet, only those two can carry the load."""
    ang = np.linspace(0.0, 2 * np.pi, model.L, endpoint=False)
    P = np.vstack([1.5 * np.cos(ang), 1.5 * np.sin(ang), np.full(model.L, -1.0)])
    W = 600.0
    c = 0.5 * (P[:, 0] + P[:, 1])
    f, status, feasible = model.distribute(P, [0.0, 0.0, W], np.cross(c, [0.0, 0.0, W]), 0.5)
    assert feasible, status  # IPOPT may stop at an acceptable level: the forces below are the test
    np.testing.assert_allclose(f[2], [W / 2, W / 2, 0, 0, 0, 0], atol=1e-6 * W)
    np.testing.assert_allclose(f[:2], 0.0, atol=1e-6 * W)


def test_a_failed_optimisation_is_reported(model, nominal):
    # 1.5 m/s from ahead: the drag exceeds mu times the weight in water in every stance, no stance stands
    res = optimise_stance(model, StanceConditions(current=tuple(current_from(1.5, 0.0))), "drag_force",
                          seeds=[nominal])
    assert res.optima == [] and len(res.runs) == 1
    run = res.runs[0]
    assert not run["success"] and run["status"] != "Solve_Succeeded" and run["violated"]
    with pytest.raises(RuntimeError, match=run["status"]):
        _ = res.best


def test_a_lower_iteration_limit_gives_the_same_bits_and_gives_up_sooner(model, nominal):
    """The endurance's solver (ENDURANCE_MAX_ITER, built from the first solver's derivative functions): a run that
    converges within both limits gives the same bits as the default solver; one that does not stops at the
    limit. The bisection's verdicts, and so its speeds, are then those of the 300-iteration solver wherever every
    converging run takes fewer iterations than the limit."""
    from crabster_plan.posture.stance_optimise import ENDURANCE_MAX_ITER, IPOPT

    opts = {"height_bounds": (0.6, 1.4)}
    ok = StanceConditions(current=tuple(current_from(0.3, 90.0)))
    a = optimise_stance(model, ok, "friction_usage", seeds=[nominal], **opts)
    b = optimise_stance(model, ok, "friction_usage", seeds=[nominal], max_iter=ENDURANCE_MAX_ITER, **opts)
    assert a.runs[0]["success"] and a.runs[0]["iterations"] < ENDURANCE_MAX_ITER
    assert np.array_equal(a.runs[0]["x"], b.runs[0]["x"]) and b.best.value == a.best.value
    # 1.5 m/s from ahead: no stance stands (test_a_failed_optimisation_is_reported)
    bad = StanceConditions(current=tuple(current_from(1.5, 0.0)))
    full = optimise_stance(model, bad, "friction_usage", seeds=[nominal], **opts).runs[0]
    short = optimise_stance(model, bad, "friction_usage", seeds=[nominal], max_iter=20, **opts).runs[0]
    assert not full["success"] and not short["success"]
    assert short["iterations"] <= 20 < full["iterations"] <= IPOPT["ipopt.max_iter"]
