"""Electrical power of the actuators (MODEL.md §9, ``crabster_plan.model.actuators``) and the section solid.

Independent checks: the closed forms of a single geared motor worked by hand (motoring, generating with and
without regeneration), two properties (a gear never returns more than it takes in: over a closed cycle of
the rear leg at constant joint-space speed the electrical energy is at least the mechanical energy, and at
every instant ``P >= tau qd``; without regeneration ``P >= R i^2``), the smoothed NLP form bounding the
exact one from above within its stated error, the robot-file key being validated, and a flat section's
solid being the ellipse for volume, mass and buoyancy alike.
"""

from __future__ import annotations

import math
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from crabster_plan import LegModel
from crabster_plan.io.errors import InputError
from crabster_plan.model.actuators import POWER_SMOOTHING_W, electrical_power, motor_current
from crabster_plan.model.inertia import link_inertia

# One motor worked by hand: gear 100, efficiency 0.8, k_t 0.1 N m/A, R 0.5 ohm.
# i = tau / (G eta k_t) = 50 / 8 = 6.25 A; R i^2 = 19.53125 W.
ACT = {"gear_ratio": 100, "efficiency": 0.8, "motor_peak_torque_N_m": 2.0, "motor_continuous_torque_N_m": 1.0,
       "motor_no_load_speed_rpm": 3000, "torque_constant_N_m_A": 0.1, "winding_resistance_ohm": 0.5}
COPPER = 0.5 * 6.25**2


def _one_motor(build, **extra):
    j = build.joint("j1", a=1.0, segments=[build.circle((-1, 0, 0), (0, 0, 0), 0.1)])
    j["actuator"] = {**ACT, **extra}
    return build.load(build.robot([j])).leg()


@pytest.fixture(scope="module")
def motor(build):
    return _one_motor(build)


@pytest.fixture(scope="module")
def motor_no_regen(build):
    return _one_motor(build, regeneration=False)


def test_closed_forms(motor, motor_no_regen):
    # motoring: p = 50 * 2 = 100 W -> 100 / 0.8 + R i^2
    assert electrical_power(motor, [50.0], [2.0]) == pytest.approx(125.0 + COPPER, rel=1e-14)
    assert electrical_power(motor_no_regen, [50.0], [2.0]) == pytest.approx(125.0 + COPPER, rel=1e-14)
    # generating: p = -100 W -> 0.8 * (-100) + R i^2 with regeneration, R i^2 without
    assert electrical_power(motor, [50.0], [-2.0]) == pytest.approx(-80.0 + COPPER, rel=1e-14)
    assert electrical_power(motor_no_regen, [50.0], [-2.0]) == pytest.approx(COPPER, rel=1e-14)
    assert electrical_power(motor, [-50.0], [2.0]) == pytest.approx(-80.0 + COPPER, rel=1e-14)
    # holding still: copper loss only
    assert electrical_power(motor, [50.0], [0.0]) == pytest.approx(COPPER, rel=1e-14)
    assert motor_current(motor, np.array([[50.0]]))[0, 0] == pytest.approx(6.25, rel=1e-14)


def test_arrays_and_exact_casadi_agree(motor, motor_no_regen):
    """n x K arrays (the verification and export path) and an exact CasADi expression give the same numbers."""
    tau = np.array([[50.0, 50.0, -20.0, 0.0]])
    qd = np.array([[2.0, -2.0, 3.0, 1.0]])
    want = np.array([125.0 + COPPER, -80.0 + COPPER, -48.0 + 0.5 * 2.5**2, 0.0])
    np.testing.assert_allclose(electrical_power(motor, tau, qd), want, rtol=1e-14)
    t, v = ca.SX.sym("t", 1), ca.SX.sym("v", 1)
    f = ca.Function("p", [t, v], [electrical_power(motor, t, v, smoothing_W=0.0)])
    np.testing.assert_allclose(np.asarray(f(tau, qd)).ravel(), want, rtol=1e-14)
    g = ca.Function("p", [t, v], [electrical_power(motor_no_regen, t, v, smoothing_W=0.0)])
    np.testing.assert_allclose(np.asarray(g(tau, qd)).ravel(), [125.0 + COPPER, COPPER, 0.5 * 2.5**2, 0.0],
                               rtol=1e-14)


@pytest.mark.parametrize("regen", [True, False])
def test_smoothed_power_bounds_exact_from_above(motor, motor_no_regen, regen):
    """Symbolic inputs get the smooth positive part with s = POWER_SMOOTHING_W: an upper bound of the exact
    power, at most (1/eta - eta) s/2 (s/(2 eta) without regeneration) above it, and exact far from p = 0."""
    leg = motor if regen else motor_no_regen
    t, v = ca.SX.sym("t", 1), ca.SX.sym("v", 1)
    f = ca.Function("p", [t, v], [electrical_power(leg, t, v)])
    rng = np.random.default_rng(3)
    tau = rng.normal(0, 20, (1, 4000))
    qd = rng.normal(0, 0.3, (1, 4000))
    tau[0, :8] = [0, 1e-3, -1e-3, 10, -10, 0.0, 200, -200]
    qd[0, :8] = [1, 1, 1, 1e-3, 1e-3, 0, 1, 1]
    smooth = np.asarray(f(tau, qd)).ravel()
    exact = np.asarray(electrical_power(leg, tau, qd)).ravel()
    eta = 0.8
    bound = ((1 / eta - eta) if regen else 1 / eta) * POWER_SMOOTHING_W / 2
    err = smooth - exact
    assert np.all(err >= -1e-12)
    assert np.max(err) <= bound * (1 + 1e-12)
    assert np.max(err) > 0.5 * bound  # the bound is reached near p = 0
    far = np.abs(tau * qd).ravel() > 100 * POWER_SMOOTHING_W
    assert np.all(err[far] <= bound * 0.01)
    # differentiable at p = 0: finite gradient
    gfun = ca.Function("g", [t, v], [ca.gradient(electrical_power(leg, t, v), ca.vertcat(t, v))])
    assert np.all(np.isfinite(np.asarray(gfun(0.0, 0.0))))


@pytest.fixture(scope="module")
def rear(shipped_robots):
    return LegModel(shipped_robots["cr6000_rear_leg.yaml"])


def _no_regeneration(leg):
    return replace(leg, joints=tuple(replace(j, actuator=replace(j.actuator, regeneration=False))
                                     for j in leg.joints))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_closed_cycle_never_gains_energy(rear, seed):
    """A closed cycle of the rear leg at constant joint-space speed, in a current and under gravity: the
    electrical energy is at least the mechanical energy put in (``P >= tau qd`` at every sample), for the
    shipped drives and for drives without regeneration (``P >= R i^2`` there)."""
    rng = np.random.default_rng(seed)
    n = rear.n
    q0 = rng.uniform(-0.8, 0.8, n)
    e1, e2 = np.linalg.qr(rng.normal(size=(n, 2)))[0].T
    A, T = 0.4, 3.0
    w = 2 * math.pi / T
    t = np.linspace(0, T, 240, endpoint=False)
    q = q0[:, None] + A * (np.outer(e1, np.cos(w * t)) + np.outer(e2, np.sin(w * t)))
    qd = A * w * (np.outer(-e1, np.sin(w * t)) + np.outer(e2, np.cos(w * t)))
    qdd = -w * w * (q - q0[:, None])
    assert np.ptp(np.linalg.norm(qd, axis=0)) < 1e-12  # constant speed
    flow = rng.uniform(-0.2, 0.2, 3)
    ID = rear.inverse_dynamics.map(t.size)
    tau = np.asarray(ID(q, qd, qdd, flow, [0.0, 0.0, -9.81], 0.0))
    dt = T / t.size
    mech = tau * qd
    copper = np.asarray(electrical_power(rear.leg, tau, np.zeros_like(qd)))
    for leg in (rear.leg, _no_regeneration(rear.leg)):
        P = np.asarray(electrical_power(leg, tau, qd))
        assert np.all(mech.sum(axis=0) - 1e-9 <= P)
        assert P.sum() * dt >= mech.sum() * dt
    P = np.asarray(electrical_power(_no_regeneration(rear.leg), tau, qd))
    assert np.all(copper - 1e-9 <= P)
    # the cycle brakes somewhere, so regeneration is credited and is worth less than the old 1/eta credit
    assert np.any(mech < 0)


def test_no_regeneration_at_least_copper_loss(rear):
    rng = np.random.default_rng(7)
    tau = rng.normal(0, 100, (rear.n, 5000))
    qd = rng.normal(0, 1, (rear.n, 5000))
    leg = _no_regeneration(rear.leg)
    P = np.asarray(electrical_power(leg, tau, qd))
    copper = np.asarray(electrical_power(leg, tau, np.zeros_like(qd)))
    assert np.all(copper > 0)
    assert np.all(copper - 1e-9 <= P)
    regen = np.asarray(electrical_power(rear.leg, tau, qd))
    assert np.all(regen <= P + 1e-9)
    assert np.any(regen < copper)


def test_regeneration_key_is_validated(build):
    assert _one_motor(build, regeneration=False).joints[0].actuator.regeneration is False
    assert _one_motor(build).joints[0].actuator.regeneration is True
    with pytest.raises(InputError) as err:
        _one_motor(build, regeneration="maybe")
    assert "actuator.regeneration" in str(err.value) and "true or false" in str(err.value)
    with pytest.raises(InputError) as err:
        _one_motor(build, regenerate=False)
    assert "regeneration" in str(err.value)


def test_flat_section_solid_is_the_ellipse(build):
    """Volume, material mass and buoyancy of a flat section use the ellipse pi/4 d_m d_n, like its added mass
    (across the major axis: rho pi (d_m/2)^2 per unit length)."""
    seg = {"from_m": [-0.9, 0, 0], "to_m": [0, 0, 0],
           "section": {"shape": "flat", "major_m": 0.30, "minor_m": 0.05},
           "drag": {"model": "flat_plate"}}
    j = build.joint("j1", a=0.9, segments=[seg])
    j["link"]["material_density_kg_m3"] = 1500.0
    leg = build.load(build.robot([j], rho=1025.0)).leg()
    li = link_inertia(leg.joints[0], 1025.0)
    V = math.pi / 4 * 0.30 * 0.05 * 0.9
    assert li.volume == pytest.approx(V, rel=1e-14)
    assert li.mass == pytest.approx(1500.0 * V, rel=1e-14)
    e = replace(leg.joints[0].segments[0], section=replace(leg.joints[0].segments[0].section, shape="ellipse"))
    li_e = link_inertia(replace(leg.joints[0], segments=(e,)), 1025.0)
    np.testing.assert_allclose(li.S, li_e.S, rtol=0, atol=1e-14)
    n_axis = np.cross(leg.joints[0].segments[0].axis, leg.joints[0].segments[0].section.major_axis)
    assert n_axis @ li.S_added[:3, :3] @ n_axis == pytest.approx(1025.0 * math.pi * 0.15**2 * 0.9, rel=1e-12)
