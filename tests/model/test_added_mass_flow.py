"""Added mass in a relative flow (MODEL.md §6; ``dynamics.added_mass_flow``, issue 13 part 1).

The water's kinetic energy is that of the strips' velocity relative to the water. Checked against a second
method (a numpy Lagrangian of that energy, differentiated numerically along the motion, sharing no code with the
CasADi model), two closed forms (the Munk moment of a slender link and of a paddle on its roll joint), and the
properties it must keep: it vanishes in still water, it is bilinear in rates and flow plus quadratic in the flow,
it does no net work over a closed path, and a current past the still body equals the body moving through
still water.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from crabster_plan import LegModel
from crabster_plan.model import reference
from crabster_plan.model.environment import CurrentProfile, WaterColumn

G0 = np.array([0.0, 0.0, -9.80665])
ZERO3 = np.zeros(3)


@pytest.fixture(autouse=True)
def _virtual_machine(monkeypatch):
    """CasADi's virtual machine for these models (bit-identical to the compiled code, tests/test_repeatability.py):
    most build functions no other test uses, and gcc on each would dominate the suite's cold-cache time."""
    monkeypatch.setenv("CRABSTER_PLAN_NO_COMPILE", "1")


def added_flow(model, q, qd, qdd, flow):
    return model.evaluate_terms(q, qd, qdd, flow, G0, 0.0)["added_flow"]


@pytest.mark.parametrize("file", ["cr6000_rear_leg.yaml", "cr6000_forward_leg.yaml"])
def test_matches_the_numerical_lagrangian_of_the_relative_velocity(model_cache, file):
    """``d/dt dT_A/dqd - dT_A/dq`` of ``T_A(v - u)`` minus the same in still water (the leg's own added mass, in
    ``M`` and ``C``), by central differences of an independent numpy energy."""
    model = model_cache(file)
    rng = np.random.default_rng(31)
    for _ in range(4):
        q, qd, qdd = rng.uniform(-1.2, 1.2, (3, model.n))
        flow = rng.uniform(-0.4, 0.4, 3)
        ref = (reference.added_mass_lagrange(model.leg, model.rho, q, qd, qdd, lambda p, f=flow: f)
               - reference.added_mass_lagrange(model.leg, model.rho, q, qd, qdd, lambda p: ZERO3))
        got = added_flow(model, q, qd, qdd, flow)
        assert np.abs(got).max() > 0.05  # N m: a real load at 0.4 m/s
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-7 * np.abs(ref).max() + 1e-9)


def test_still_water_leaves_the_dynamics_as_they_were(model_cache):
    model = model_cache("cr6000_rear_leg.yaml")
    rng = np.random.default_rng(32)
    q, qd, qdd = rng.uniform(-1, 1, (3, model.n))
    assert np.abs(added_flow(model, q, qd, qdd, ZERO3)).max() == 0.0


def test_bilinear_in_rates_and_flow_plus_quadratic_in_the_flow(model_cache):
    """``tau_A(q, qd, u) = G(q, qd, u) + K(q, u)``: the gyroscopic part linear in qd and in u, the Munk part
    quadratic in u and independent of qd, nothing depends on qdd."""
    model = model_cache("cr6000_rear_leg.yaml")
    rng = np.random.default_rng(33)
    q, qd, qdd = rng.uniform(-1, 1, (3, model.n))
    u = rng.uniform(-0.3, 0.3, 3)
    munk = added_flow(model, q, 0 * qd, qdd, u)
    np.testing.assert_allclose(added_flow(model, q, 0 * qd, 0 * qdd, 2.5 * u), 6.25 * munk, rtol=1e-12)
    gyro = added_flow(model, q, qd, qdd, u) - munk
    assert np.abs(gyro).max() > 1e-3
    np.testing.assert_allclose(added_flow(model, q, -3 * qd, qdd, u) - munk, -3 * gyro, rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(added_flow(model, q, qd, qdd, -2 * u) - 4 * munk, -2 * gyro, rtol=1e-10,
                               atol=1e-13)


def test_no_net_work_over_a_closed_path(model_cache):
    """``qd . tau_A = -dL2/dt``: over one period of a periodic motion the flow's added mass gives back what it
    took, while its instantaneous power is not small."""
    model = model_cache("cr6000_rear_leg.yaml")
    rng = np.random.default_rng(34)
    q0, amp, phase = rng.uniform(-0.8, 0.8, model.n), rng.uniform(0.3, 0.8, model.n), rng.uniform(0, 6, model.n)
    w, K = 2 * math.pi / 2.0, 4001
    t = np.linspace(0.0, 2.0, K)
    q = q0[:, None] + amp[:, None] * np.sin(w * t + phase[:, None])
    qd = amp[:, None] * w * np.cos(w * t + phase[:, None])
    qdd = -amp[:, None] * w * w * np.sin(w * t + phase[:, None])
    out = model.evaluate_terms(q, qd, qdd, np.array([0.25, -0.1, 0.05]), G0, 0.0)
    power = np.sum(out["added_flow"] * qd, axis=0)
    dt = t[1] - t[0]
    work, gross = float(np.sum(power[:-1]) * dt), float(np.sum(np.abs(power[:-1])) * dt)
    assert gross > 1.0  # J
    assert abs(work) < 1e-9 * gross


def test_galilean_invariance_of_the_full_dynamics(model_cache):
    """A still body in a current ``c`` and a body moving at ``-c`` through still water: the same relative flow,
    the same torques; the model is given only that relative flow (``Environment.relative_flow``)."""
    from crabster_plan.model.environment import Environment
    model = model_cache("cr6000_rear_leg.yaml")
    c = np.array([0.2, 0.07, 0.0])
    in_current = Environment(current_world=tuple(c)).relative_flow(ZERO3)
    swimming = Environment().relative_flow(-c)
    rng = np.random.default_rng(35)
    q, qd, qdd = rng.uniform(-1, 1, (3, model.n))
    a = model.evaluate_terms(q, qd, qdd, in_current, G0, 0.0)
    b = model.evaluate_terms(q, qd, qdd, swimming, G0, 0.0)
    for k in ("tau", "added_flow", "D"):
        np.testing.assert_array_equal(a[k], b[k])


def test_munk_moment_of_a_slender_link(build):
    """One circular link of length L turning about z0 in a uniform flow ``U`` along x: the water turns it
    broadside with ``mu L U^2 sin(th) cos(th)`` (slender body: no added mass along the axis), so the joint must
    hold ``-mu L U^2 sin cos``, whatever the rate (one joint: no gyroscopic term)."""
    L, d, rho, U = 0.8, 0.12, 1025.0, 0.3
    seg = build.circle((-L, 0, 0), (0, 0, 0), d)
    model = LegModel(build.load(build.robot([build.joint("j", a=L, segments=[seg])], rho=rho)))
    mu = rho * math.pi * d * d / 4
    for th, rate in ((0.3, 0.0), (1.1, 0.7), (-2.0, -1.3)):
        got = added_flow(model, [th], [rate], [0.4], [U, 0.0, 0.0])[0]
        assert got == pytest.approx(-mu * L * U * U * math.sin(th) * math.cos(th), rel=1e-12)


def test_munk_moment_of_a_paddle_on_its_roll_joint(build):
    """A flat paddle (chord c, thickness t) lying on its own joint axis, in a cross flow U: per unit length the
    2-D Munk moment of the section. With ``v`` the section's velocity relative to the water in its major (1) and
    minor (2) axes and the added masses ``m_11 = rho pi (t/2)^2`` (along the chord), ``m_22 = rho pi (c/2)^2``,
    the water's moment about the axis is ``-(m_22 - m_11) v_1 v_2`` (Newman, Marine Hydrodynamics §4.13): it
    turns the plate broadside, and the roll joint must hold ``(m_22 - m_11) v_1 v_2 L``."""
    c, t, L, rho, U = 0.30, 0.05, 0.75, 1025.0, 0.25
    seg = {"from_m": [0, 0, -L], "to_m": [0, 0, 0],
           "section": {"shape": "flat", "major_m": c, "minor_m": t, "major_ref": "x"},
           "drag": {"model": "flat_plate", "C_N": 1.98}}
    model = LegModel(build.load(build.robot([build.joint("roll", segments=[seg])], rho=rho)))
    m11, m22 = rho * math.pi * (t / 2) ** 2, rho * math.pi * (c / 2) ** 2
    for th in (0.2, 0.9, 2.5):
        v1, v2 = -U * math.cos(th), U * math.sin(th)  # -u on the axes m = (cos, sin), n = (-sin, cos)
        got = added_flow(model, [th], [0.0], [0.0], [U, 0.0, 0.0])[0]
        assert got == pytest.approx((m22 - m11) * v1 * v2 * L, rel=1e-12)
        # the water's moment -got turns the major axis away from the flow (x), towards broadside
        assert np.sign(-got) == np.sign(math.cos(th) * math.sin(th))


def test_issue_figures_on_the_rear_leg_stroke(model_cache):
    """Issue 13 measured about 20 / 25 / 22 / 8 N m of missing torque on the shipped rear-leg stroke at 0.2 m/s;
    the same order here at a representative paddling state (0.2 m/s surge, the leg at 1-3 rad/s)."""
    model = model_cache("cr6000_rear_leg.yaml")
    q, qd = np.array([0.3, -0.6, -1.4, 0.8]), np.array([1.5, 2.0, -2.5, 3.0])
    got = added_flow(model, q, qd, np.zeros(4), [-0.2, 0.0, 0.0])
    assert 1.0 < np.abs(got).max() < 60.0


def test_a_current_profile_follows_the_lagrangian_per_point(model_cache):
    """With a power-law profile the water's velocity differs along each strip; the same numerical Lagrangian
    with the profile evaluated at each of its points agrees."""
    model0 = model_cache("cr6000_rear_leg.yaml")
    profile = CurrentProfile("power_law", 1.0, 1 / 7)
    c = np.array([0.3, 0.1, 0.0])
    water = WaterColumn(profile, tuple(c), (0.0, 0.0, 1.0), 1.2)
    model = LegModel(model0.robot, model0.leg, water=water)

    def u(p):
        h = p[2] + 1.2
        return c * (max(h, 1e-9) / 1.0) ** (1 / 7)

    rng = np.random.default_rng(36)
    q, qd, qdd = rng.uniform(-0.8, 0.8, (3, model.n))
    ref = (reference.added_mass_lagrange(model.leg, model.rho, q, qd, qdd, u)
           - reference.added_mass_lagrange(model.leg, model.rho, q, qd, qdd, lambda p: ZERO3))
    got = added_flow(model, q, qd, qdd, c)
    np.testing.assert_allclose(got, ref, rtol=0, atol=2e-4 * np.abs(ref).max())
