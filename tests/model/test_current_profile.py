"""The current's profile over the seabed (MODEL.md §1; ``environment.CurrentProfile``, issue 13 part 3).

The profile is evaluated per strip (per Gauss point): checked against closed forms for a link in a linear
shear, against the independent numpy strip loop with the same profile evaluated at each strip, for the
profile laws themselves, and through the problem files (a uniform profile is today's model; a profile needs
a seabed; a near-bed leg sees less current).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from crabster_plan import LegModel
from crabster_plan.io.errors import InputError
from crabster_plan.model import reference
from crabster_plan.model.environment import CurrentProfile, WaterColumn
from crabster_plan.plan.problem import load_problem

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def _virtual_machine(monkeypatch):
    """CasADi's virtual machine for these models (bit-identical to the compiled code, tests/test_repeatability.py):
    most build functions no other test uses, and gcc on each would dominate the suite's cold-cache time."""
    monkeypatch.setenv("CRABSTER_PLAN_NO_COMPILE", "1")

RHO, D, CD, L = 1025.0, 0.12, 1.1, 0.8


def test_profile_laws():
    p = CurrentProfile("power_law", 2.0, 1 / 7)
    assert p.factor(2.0) == pytest.approx(1.0, rel=1e-6)
    assert p.factor(0.5) == pytest.approx(0.25 ** (1 / 7), rel=1e-6)
    # below the seabed the height is smoothly clamped at ~0: the law's least value, far below the bed's 1 cm
    assert p.factor(-0.3) < 0.15 < p.factor(0.01) < p.factor(0.1)
    lg = CurrentProfile("log_law", 1.0, roughness=0.005)
    assert lg.factor(1.0) == pytest.approx(1.0, rel=1e-6)
    assert lg.factor(0.2) == pytest.approx(math.log(0.2 / 0.005) / math.log(1 / 0.005), rel=1e-5)
    assert lg.factor(0.004) == 0.0
    assert CurrentProfile().factor(0.1) == 1.0


def vertical_link(build, origin_height: float, U: float, h_ref: float = 1.0):
    """One circular link standing up from a joint at ``origin_height`` above the seabed, turning about the body
    y axis, in a linear shear ``U h / h_ref`` along x (a power law with exponent 1)."""
    seg = build.circle((-L, 0, 0), (0, 0, 0), D, CD)
    robot = build.load(build.robot([build.joint("j", a=L, segments=[seg])], rho=RHO, base_rpy_deg=(-90, 0, 0)))
    water = WaterColumn(CurrentProfile("power_law", h_ref, 1.0), (U, 0.0, 0.0), (0.0, 0.0, 1.0), origin_height)
    return LegModel(robot, water=water), robot


def test_link_at_rest_in_a_linear_shear_matches_the_closed_form(build):
    """Drag per unit length ``k U(h)^2``, ``k = rho d C_D / 2``, ``U(h) = U (h1 + s) / h_ref`` along the link:
    ``F = k (U/h_ref)^2 ((h1 + L)^3 - h1^3) / 3`` downstream and the torque about the joint
    ``k (U/h_ref)^2 (h1^2 L^2 / 2 + 2 h1 L^3 / 3 + L^4 / 4)``."""
    h1, U = 0.5, 0.3
    model, _ = vertical_link(build, h1, U)
    q = [-math.pi / 2]  # the link points up (+z of the body)
    out = model.evaluate_fluid(q, [0.0], [U, 0.0, 0.0])
    k = 0.5 * RHO * D * CD * (U / 1.0) ** 2
    F = k * ((h1 + L) ** 3 - h1**3) / 3
    tau = k * (h1**2 * L**2 / 2 + 2 * h1 * L**3 / 3 + L**4 / 4)
    assert out["force_body"][0] == pytest.approx(F, rel=2e-6)
    assert abs(out["force_body"][2]) < 1e-9 * F
    # torque about the joint axis (body +y): the water pushes the top downstream (+x), a positive y moment
    axis = np.array([0.0, 1.0, 0.0])
    assert out["moment_body"] @ axis == pytest.approx(tau, rel=2e-6)
    assert abs(out["tau_fluid"][0]) == pytest.approx(tau, rel=2e-6)
    # a uniform current of the same reference speed would give k U^2 L: the shear matters
    assert F < 0.5 * 0.5 * RHO * D * CD * U * U * L * 2


def test_moving_legs_in_a_power_law_match_the_strip_loop(model_cache):
    """The rear and forward legs moving in a 1/7 power-law current, the hips 1.6 m above the seabed: the compiled model
    against the numpy strip loop (midpoint strips, the profile at every strip's centre)."""
    for file in ("cr6000_rear_leg.yaml", "cr6000_forward_leg.yaml"):
        base = model_cache(file)
        c = np.array([0.25, -0.1, 0.0])
        prof = CurrentProfile("power_law", 1.0, 1 / 7)
        model = LegModel(base.robot, base.leg, water=WaterColumn(prof, tuple(c), (0, 0, 1), 1.6))

        def water(p, prof=prof, c=c):
            return np.outer(prof.factor(p[:, 2] + 1.6), c)

        rng = np.random.default_rng(41)
        for _ in range(3):
            q, qd = rng.uniform(-1.0, 1.0, (2, model.n))
            got = model.evaluate_fluid(q, qd, c)
            ref = reference.fluid_torque_strips(model.leg, model.rho, q, qd, c, strips=4000, water=water)
            scale = np.abs(ref["tau_fluid"]).max()
            np.testing.assert_allclose(got["tau_fluid"], ref["tau_fluid"], rtol=0, atol=2e-5 * scale)
            np.testing.assert_allclose(got["force_body"], ref["force_body"], rtol=0,
                                       atol=2e-5 * np.abs(ref["force_body"]).max())


def test_a_near_bed_leg_sees_less_current(model_cache):
    """The same posture at rest: in a 1/7 power law referenced 1 m above the seabed, a leg whose base is at
    0.4 m takes less drag than in the uniform current, and more than a log-law boundary layer with a rough bed."""
    base = model_cache("cr6000_rear_leg.yaml")
    c = (0.3, 0.0, 0.0)
    q, qd = [0.2, -0.4, -1.2, 0.0], [0.0] * 4
    uniform = np.linalg.norm(base.evaluate_fluid(q, qd, c)["force_body"])
    power = LegModel(base.robot, base.leg, water=WaterColumn(CurrentProfile("power_law", 1.0), c, (0, 0, 1), 0.4))
    log = LegModel(base.robot, base.leg,
                   water=WaterColumn(CurrentProfile("log_law", 1.0, roughness=0.05), c, (0, 0, 1), 0.4))
    fp = np.linalg.norm(power.evaluate_fluid(q, qd, c)["force_body"])
    fl = np.linalg.norm(log.evaluate_fluid(q, qd, c)["force_body"])
    assert fl < fp < 0.9 * uniform


def plan_file(folder, name, profile=None, current=(0.2, 0.0, 0.0), seabed=True):
    """The shipped rear-leg swing with a current, a ``fluid.profile`` and optionally no seabed."""
    data = yaml.safe_load((ROOT / "problems" / "rear_leg_swing.yaml").read_text(encoding="utf-8"))
    data["robot"] = str(ROOT / "problems" / "robots" / "cr6000_rear_leg.yaml")
    data["fluid"]["current_m_s"] = list(current)
    if profile is not None:
        data["fluid"]["profile"] = profile
    if not seabed:
        del data["constraints"]["seabed"]
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def test_problem_files_read_the_profile(tmp_path):
    """``fluid.profile`` in a plan file: uniform is today's model (no water column), a power law is measured
    from the plan's seabed, and a profile without a seabed, or of an unknown kind, is one input error naming the
    key."""
    assert load_problem(plan_file(tmp_path, "u", {"kind": "uniform"})).water is None
    pw = load_problem(plan_file(tmp_path, "p", {"kind": "power_law", "reference_height_m": 1.5}))
    assert pw.water is not None and pw.water.origin_height == pytest.approx(-pw.seabed_z)
    assert pw.water.profile == CurrentProfile("power_law", 1.5, 1 / 7)
    with pytest.raises(InputError, match=r"n\.yaml.*fluid.*seabed"):
        load_problem(plan_file(tmp_path, "n", {"kind": "power_law"}, seabed=False))
    with pytest.raises(InputError, match=r"fluid\.profile\.kind"):
        load_problem(plan_file(tmp_path, "k", {"kind": "parabolic"}))
    with pytest.raises(InputError, match=r"roughness_m"):
        load_problem(plan_file(tmp_path, "r", {"kind": "log_law", "roughness_m": -1}))


def test_a_profile_changes_the_plan_the_uniform_one_does_not(tmp_path):
    """The plan's NLP and verification see the profile: the uniform profile reproduces the plan without one to
    the last digit, a power law near the bed gives a different optimum."""
    from crabster_plan.plan.transcription import Transcription
    base = load_problem(plan_file(tmp_path, "b"))
    uni = load_problem(plan_file(tmp_path, "u2", {"kind": "uniform"}))
    pw = load_problem(plan_file(tmp_path, "p2", {"kind": "power_law"}))
    small = {"intervals": 10}
    a, b, c = (Transcription(dataclasses.replace(p, intervals=small["intervals"])).solve(progress=False)
               for p in (base, uni, pw))
    assert a.terms["drag_energy"] == b.terms["drag_energy"]
    assert abs(c.terms["drag_energy"] - a.terms["drag_energy"]) > 1e-3 * a.terms["drag_energy"]
