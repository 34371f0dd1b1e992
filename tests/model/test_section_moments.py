"""Section moments about a segment's own axis (MODEL.md §6; ``hydrodynamics.axial_damping_moment``).

Strip theory puts the drag and lift of a strip on the segment's centre line, so a flat paddle turning about
its own axis would feel nothing. The rotational damping added per unit length, ``rho C_D(90) w|w| c^4 / 64``,
is checked against the integral of quadratic drag across the chord done numerically here, against the value
issue 13 quotes for the CR6000 paddle (about 2.7 N m at 3.8 rad/s), and for the properties the fluid torque
must keep: it only takes energy, it is quadratic in the rates in still water, and circular sections get none.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from crabster_plan import LegModel

RHO, CN, CHORD, THICK, LENGTH = 1025.0, 1.98, 0.30, 0.05, 0.75


def spinner(build, shape="flat"):
    """One revolute joint about z0 whose link is a segment lying on z0: it turns about its own axis."""
    section = ({"shape": "flat", "major_m": CHORD, "minor_m": THICK} if shape == "flat"
               else {"shape": "circle", "diameter_m": CHORD})
    seg = {"from_m": [0, 0, -LENGTH], "to_m": [0, 0, 0], "section": section,
           "drag": {"model": "flat_plate", "C_N": CN} if shape == "flat" else {"model": "cylinder"}}
    if shape == "flat":
        seg["lift"] = {"model": "flat_plate", "C_N": CN}
    return LegModel(build.load(build.robot([build.joint("spin", segments=[seg])], rho=RHO)))


def chord_integral(w: float, points: int = 200_001) -> float:
    """Moment [N m] on the plate from the water: each chord element at r from the axis moves at w r and takes
    the drag 1/2 rho C_N (w r)|w r| per unit area, at lever arm r; integrated over the chord and the length."""
    r = np.linspace(-CHORD / 2, CHORD / 2, points)
    f = -0.5 * RHO * CN * (w * r) * np.abs(w * r)
    return float(np.trapezoid(f * r, r)) * LENGTH


@pytest.mark.parametrize("w", [3.8, -3.8, 0.7, -12.0])
def test_plate_turning_about_its_axis_matches_the_chord_integral(build, w):
    model = spinner(build)
    out = model.evaluate_fluid([0.4], [w])
    assert out["tau_drag"][0] == pytest.approx(chord_integral(w), rel=1e-9)
    assert out["tau_drag"][0] == pytest.approx(-RHO * CN * w * abs(w) * CHORD**4 * LENGTH / 64, rel=1e-13)
    assert abs(out["tau_lift"][0]) < 1e-14  # no strip moves through the water: no lift, no strip drag
    # a pure moment about z0 on the leg: no net force, the moment in the body frame along z
    np.testing.assert_allclose(out["force_body"], 0.0, atol=1e-13)
    np.testing.assert_allclose(out["moment_body"], [0, 0, out["tau_drag"][0]], atol=1e-13)


def test_cr6000_paddle_feathering_torque(model_cache):
    """Issue 13: about 2.7 N m for the CR6000 paddle (0.30 m chord, 0.75 m, C_N 1.98) at 3.8 rad/s."""
    model = model_cache("cr6000_rear_leg.yaml")
    out = model.evaluate_fluid([0.3, -0.5, -1.0, 0.4], [0.0, 0.0, 0.0, 3.8])
    assert out["tau_drag"][3] == pytest.approx(-RHO * CN * 3.8**2 * CHORD**4 * LENGTH / 64, rel=1e-12)
    assert -2.9 < out["tau_drag"][3] < -2.7


def test_circular_section_turning_about_its_axis_feels_nothing(build):
    out = spinner(build, "circle").evaluate_fluid([0.4], [3.8])
    assert abs(out["tau_fluid"][0]) < 1e-14


def test_axial_damping_only_takes_energy_and_is_quadratic(model_cache):
    model = model_cache("cr6000_rear_leg.yaml")
    rng = np.random.default_rng(5)
    q = rng.uniform(-1.5, 1.5, (4, 300))
    qd = rng.uniform(-1, 1, (4, 300))
    qd[3] *= 4.0  # fast feathering: the axial damping matters
    D = model.evaluate_fluid(q, qd)["D"]
    D2 = model.evaluate_fluid(q, -2.5 * qd)["D"]
    assert np.all(np.sum(qd * D, axis=0) >= 0)
    np.testing.assert_allclose(D2, -6.25 * D, rtol=1e-10, atol=1e-12)


def test_smooth_at_rest_with_eps(build):
    """With eps > 0 the moment is differentiable through w = 0 (the NLPs); with eps = 0 exact."""
    model = spinner(build)
    q, qd = ca.SX.sym("q", 1), ca.SX.sym("qd", 1)
    tau = model.fluid_torque(q, qd, ca.DM.zeros(3), 0.01)[0]
    J = ca.Function("J", [q, qd], [ca.jacobian(tau, qd)])
    assert math.isfinite(float(J(0.3, 0.0)))
    assert abs(float(J(0.3, 0.0))) > 0  # eps gives a small linear damping at rest
    f = ca.Function("f", [q, qd], [tau])
    w = 3.8
    smooth = float(f(0.3, w))
    # |w| smoothed at the tip speed: sqrt((w c/2)^2 + eps^2) / (c/2), 1.5e-4 above |w| here
    tip = math.sqrt((w * CHORD / 2) ** 2 + 0.01**2) / (CHORD / 2)
    assert smooth == pytest.approx(chord_integral(w) * tip / w, rel=1e-9)
    assert smooth == pytest.approx(chord_integral(w), rel=2e-4)


def cp_paddle(build, moment):
    """The spinner's flat paddle with a centre-of-pressure moment coefficient, its major axis along x at q = 0."""
    seg = {"from_m": [0, 0, -LENGTH], "to_m": [0, 0, 0],
           "section": {"shape": "flat", "major_m": CHORD, "minor_m": THICK, "major_ref": "x"},
           "drag": {"model": "flat_plate", "C_N": CN}, "lift": {"model": "flat_plate", "C_N": CN},
           "moment": moment}
    return LegModel(build.load(build.robot([build.joint("roll", segments=[seg])], rho=RHO)))


@pytest.mark.parametrize("th", [0.3, 1.2, 2.2])
def test_centre_of_pressure_moment_of_a_flat_plate_in_a_cross_flow(build, th, monkeypatch):
    """At rest in a cross flow U along x, the paddle's major axis at th from the flow: the normal force
    ``1/2 rho c C_N U^2 |sin|`` acts ``c/4 cos(sigma)`` ahead of mid-chord (``flat_plate`` C_M), a moment
    ``1/2 rho c^2 C_N/4 sin cos U^2 L`` that turns the plate broadside (towards th = 90 deg)."""
    monkeypatch.setenv("CRABSTER_PLAN_NO_COMPILE", "1")  # one-joint functions no other test uses
    U = 0.4
    out = cp_paddle(build, {"model": "flat_plate", "C_N": CN}).evaluate_fluid([th], [0.0], [U, 0.0, 0.0])
    # sigma is the angle from the major axis to v_n = -U x: sigma = pi - th
    sig = math.pi - th
    expected = -0.5 * RHO * CHORD**2 * (CN / 4) * math.sin(sig) * math.cos(sig) * U * U * LENGTH
    assert out["tau_drag"][0] == pytest.approx(expected, rel=1e-12)
    assert np.sign(out["tau_drag"][0]) == np.sign(math.sin(th) * math.cos(th))  # towards broadside


def test_centre_of_pressure_table_matches_the_strip_loop(build, monkeypatch):
    """A tabulated C_M on a turning, translating paddle: the model against the numpy strip loop."""
    monkeypatch.setenv("CRABSTER_PLAN_NO_COMPILE", "1")
    from crabster_plan.model import reference
    table = {"model": "table", "sigma_deg": [0, 30, 60, 90, 120, 150], "C": [0.0, 0.12, 0.1, 0.0, -0.1, -0.12]}
    model = cp_paddle(build, table)
    plain = cp_paddle(build, {"model": "table", "sigma_deg": [0, 60, 120], "C": [0.0, 0.0, 0.0]})
    for q, qd, flow in (([0.4], [2.0], [0.3, 0.1, 0.0]), ([2.0], [-1.0], [0.0, 0.5, 0.1])):
        got = model.evaluate_fluid(q, qd, flow)["tau_drag"][0]
        ref = reference.fluid_torque_strips(model.leg, RHO, q, qd, flow, strips=20000)["tau_drag"][0]
        assert got == pytest.approx(ref, rel=1e-6)
        assert abs(got - plain.evaluate_fluid(q, qd, flow)["tau_drag"][0]) > 0.05 * abs(got)
