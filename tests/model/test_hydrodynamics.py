"""Physics tests of the hydrodynamic-torque model (MODEL.md §1-5; the paper's eq. (2)-(24)).

Every expected number comes from something that shares no code with the model under test: a closed form
worked by hand (with exact fractions where the numbers are rational), an independent numpy integration,
the numpy midpoint-strip baseline (:mod:`crabster_plan.model.reference`, 40000 strips per segment), or a
physical property (homogeneity, power, invariance, symmetry).

Conventions (MODEL.md §1, §4): ``flow`` is the water velocity relative to the body, in the body frame; a
strip's relative velocity is ``v = J qd - flow``; ``f_D = -1/2 rho d C_D |v_n| v_n``; ``tau_fluid`` is the
torque the water exerts, ``D = -tau_fluid``.
"""

from __future__ import annotations

import dataclasses
import math
from fractions import Fraction
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import yaml

from crabster_plan import RECOMMENDED, LegModel, Quadrature
from crabster_plan.model.hydrodynamics import speed_moments
from crabster_plan.model.reference import fluid_torque_strips
from crabster_plan.model.robot import Joint

OUT = ("tau_drag", "tau_lift", "tau_fluid", "D", "force_body", "moment_body")
SCARA = "scara_paper.yaml"
REAR = "cr6000_rear_leg.yaml"
FORWARD = "cr6000_forward_leg.yaml"
WHOLE = "cr6000.yaml"
ROBOTS = Path(__file__).resolve().parents[2] / "problems" / "robots"


def sx_eval(model: LegModel, q, qd, flow=(0.0, 0.0, 0.0), eps=0.0) -> dict[str, np.ndarray]:
    """One state through the uncompiled SX function (no C compilation: cheap for one-off quadratures)."""
    res = model.fluid_torque(np.asarray(q, float), np.asarray(qd, float), np.asarray(flow, float), eps)
    return {k: np.array(v).ravel() for k, v in zip(OUT, res, strict=True)}


def rel_err(x, ref) -> float:
    return float(np.linalg.norm(np.asarray(x) - np.asarray(ref)) / np.linalg.norm(ref))


def rot_z(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_x(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def random_states(rng, n: int, count: int, flow: bool = True):
    """q uniform in +-2 rad, qd in +-1 rad/s, flow in +-0.3 m/s (zero when ``flow`` is False)."""
    q = rng.uniform(-2, 2, (n, count))
    qd = rng.uniform(-1, 1, (n, count))
    fl = rng.uniform(-0.3, 0.3, (3, count)) if flow else np.zeros((3, count))
    return q, qd, fl


# ========================================================================================================
# 1. closed forms (MODEL.md §5)
# ========================================================================================================

@pytest.fixture(scope="module")
def one_link_models(build):
    """Single circular links turning about z0, keyed by (L, r0, beta_deg, dh): an ordinary DH link (``dh``:
    a = L, segment (-L, 0, 0) -> (0, 0, 0) in frame 1, eq. (9)), or, with a = 0, a segment of length L that
    starts at distance r0 from the axis (radially, beta = 90 deg) or at the axis, inclined by beta to it."""
    rho, C, d = 1.3, 0.9, 0.07  # k = rho C d
    models = {}
    for L, r0, beta, dh in ((0.5, 0.0, 90.0, True), (1.0, 0.0, 90.0, True), (2.3, 0.0, 90.0, True),
                            (1.4, 0.0, 90.0, False), (0.8, 0.35, 90.0, False), (1.2, 0.0, 40.0, False)):
        if dh:
            joint = build.joint("j1", a=L, segments=[build.circle((-L, 0, 0), (0, 0, 0), d, C)])
        else:
            b = math.radians(beta)
            seg = build.circle((r0, 0.0, 0.0), (r0 + L * math.sin(b), 0.0, L * math.cos(b)), d, C)
            joint = build.joint("j1", segments=[seg])
        robot = build.load(build.robot([joint], rho=rho))
        for quad in (Quadrature("exact", 10), Quadrature("gauss_split", 3)):
            models[(L, r0, beta, dh, quad.method)] = LegModel(robot, quadrature=quad)
    return models, rho * C * d


@pytest.mark.parametrize("w", [1.0, 2.5, -0.7, -3.0])
@pytest.mark.parametrize("method", ["exact", "gauss_split"])
def test_single_link_turning_about_its_end(one_link_models, w, method):
    """``tau = -k w|w| L^4 / 8``; generalised: radial segment from r0 to r0 + L gives
    ``-k w|w| ((r0+L)^4 - r0^4) / 8``; a segment through the axis at angle beta to it has normal speed
    ``w x sin(beta)`` and lever arm ``x sin(beta)``, so ``-k w|w| sin^3(beta) L^4 / 8``."""
    models, k = one_link_models
    for (L, r0, beta, _dh, meth), model in models.items():
        if meth != method:
            continue
        sb = math.sin(math.radians(beta))
        expected = -k * w * abs(w) * (((r0 + L) ** 4 - r0**4) if r0 > 0 else sb**3 * L**4) / 8
        q = 0.37  # the answer does not depend on the joint position
        out = sx_eval(model, [q], [w])
        assert out["tau_fluid"][0] == pytest.approx(expected, rel=1e-12, abs=0.0)
        assert out["tau_drag"][0] == pytest.approx(expected, rel=1e-12)
        assert out["tau_lift"][0] == 0.0
        assert out["D"][0] == pytest.approx(-expected, rel=1e-12)


def _poly_mul(p, r):
    out = [Fraction(0)] * (len(p) + len(r) - 1)
    for i, a in enumerate(p):
        for j, b in enumerate(r):
            out[i + j] += a * b
    return out


def _poly_integral(p, lo, hi) -> Fraction:
    return sum(c * (Fraction(hi) ** (i + 1) - Fraction(lo) ** (i + 1)) / (i + 1) for i, c in enumerate(p))


def scara_straight_closed_form(k: int) -> list[Fraction]:
    """Paper SCARA (links of length 1 along x, joints at x = 0, 1, 2), straight, ``qd = e_k``, rho C d = 1.

    A point at x >= k - 1 moves at speed ``x - (k-1)`` along +y, so ``f_y = -1/2 (x-k+1)^2``; its lever arm
    about joint i (at x = i - 1) is ``x - i + 1``, and only points distal to joint i load it:
    ``tau_i = -1/2 int_{max(i,k)-1}^3 (x - i + 1)(x - k + 1)^2 dx``.
    """
    tau = []
    for i in (1, 2, 3):
        sq = _poly_mul([Fraction(1 - k), Fraction(1)], [Fraction(1 - k), Fraction(1)])
        integrand = _poly_mul([Fraction(1 - i), Fraction(1)], sq)
        tau.append(-Fraction(1, 2) * _poly_integral(integrand, max(i, k) - 1, 3))
    return tau


# Hand-worked (MODEL.md §5 for joint 1; joints 2 and 3 derived the same way, r = distance from the joint):
#   qd2 = 1: tau1 = -1/2 int_0^2 (1+r) r^2 dr = -1/2 (8/3 + 4) = -10/3, tau2 = -1/2 int_0^2 r^3 dr = -2,
#            tau3 = -1/2 int_1^2 (r-1) r^2 dr = -1/2 (15/4 - 7/3) = -17/24
#   qd3 = 1: tau1 = -1/2 int_0^1 (2+r) r^2 dr = -11/24, tau2 = -1/2 int_0^1 (1+r) r^2 dr = -7/24,
#            tau3 = -1/2 int_0^1 r^3 dr = -1/8
SCARA_HAND = {
    1: (Fraction(-81, 8), Fraction(-17, 3), Fraction(-43, 24)),
    2: (-Fraction(1, 2) * (Fraction(8, 3) + 4),
        Fraction(-2),
        -Fraction(1, 2) * (Fraction(15, 4) - Fraction(7, 3))),
    3: (-Fraction(1, 2) * (Fraction(2, 3) + Fraction(1, 4)),
        -Fraction(1, 2) * (Fraction(1, 3) + Fraction(1, 4)),
        Fraction(-1, 8)),
}


def test_scara_hand_arithmetic():
    """The hand-worked values agree with the exact polynomial integration (and the paper's joint-1 row)."""
    for k, hand in SCARA_HAND.items():
        assert tuple(scara_straight_closed_form(k)) == hand
    assert SCARA_HAND[2] == (Fraction(-10, 3), -2, Fraction(-17, 24))
    assert SCARA_HAND[3] == (Fraction(-11, 24), Fraction(-7, 24), Fraction(-1, 8))


@pytest.mark.parametrize("k", [1, 2, 3])
@pytest.mark.parametrize("scale", [1.0, -2.0])
def test_scara_straight_closed_form(model_cache, k, scale):
    """Paper SCARA straight, ``qd = scale * e_k``: ``tau = scale|scale| * closed form`` to 1e-12 (exact)."""
    model = model_cache(SCARA)
    assert model.quadrature.method == "exact"
    qd = np.zeros(3)
    qd[k - 1] = scale
    out = model.evaluate_fluid(np.zeros(3), qd)
    expected = np.array([float(t) for t in SCARA_HAND[k]]) * scale * abs(scale)
    np.testing.assert_allclose(out["tau_fluid"], expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(out["D"], -expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(out["tau_lift"], 0.0)


# ========================================================================================================
# 11. net wrench (MODEL.md §5, last paragraph)
# ========================================================================================================

@pytest.mark.parametrize("k", [1, 2, 3])
def test_scara_straight_net_wrench(model_cache, k):
    """Straight SCARA, ``qd = e_k``: the moving part x in [k-1, 3] is pushed against its motion (-y) with
    ``F_y = -1/2 int_0^{4-k} r^2 dr``; the z moment about the body origin (joint 1's axis) equals tau_1."""
    qd = np.zeros(3)
    qd[k - 1] = 1.0
    out = model_cache(SCARA).evaluate_fluid(np.zeros(3), qd)
    Fy = -Fraction(1, 2) * Fraction(4 - k) ** 3 / 3
    np.testing.assert_allclose(out["force_body"], [0.0, float(Fy), 0.0], atol=1e-12)
    np.testing.assert_allclose(out["moment_body"], [0.0, 0.0, float(SCARA_HAND[k][0])], atol=1e-12)
    assert float(Fy) == {1: -4.5, 2: -4 / 3, 3: -1 / 6}[k]


# ========================================================================================================
# 2. still water: homogeneity and power (MODEL.md §5)
# ========================================================================================================

def test_still_water_homogeneity_and_power(model_cache, shipped_leg):
    """``D(q, l qd) = l|l| D(q, qd)`` (also for the lift torque and the net wrench), ``qd . D > 0`` and
    ``qd . tau_lift = 0``: lift is normal to ``v_n`` and does no work in still water."""
    file, leg = shipped_leg
    model = model_cache(file, leg)
    rng = np.random.default_rng(20240 + len(leg) + 7 * len(file))
    N = 24
    q, qd, _ = random_states(rng, model.n, N, flow=False)
    lam = rng.uniform(-3, 3, N)
    lam[:4] = (-1.0, 2.0, -0.5, 1e-3)
    base = model.evaluate_fluid(q, qd)
    scaled = model.evaluate_fluid(q, qd * lam)
    for key in ("D", "tau_drag", "tau_lift", "force_body", "moment_body"):
        ref = base[key] * (lam * np.abs(lam))
        scale = np.linalg.norm(base["D"], axis=0) * lam**2
        err = np.linalg.norm(scaled[key] - ref, axis=0)
        assert np.all(err <= 1e-11 * scale + 1e-300), key
    power = np.einsum("ij,ij->j", qd, base["D"])
    assert np.all(power > 0)
    lift_power = np.einsum("ij,ij->j", qd, base["tau_lift"])
    has_lift = any(s.section.lift is not None for j in model.leg.joints for s in j.segments)
    bound = 1e-12 * np.linalg.norm(qd, axis=0) * (np.linalg.norm(base["tau_lift"], axis=0)
                                                  + np.linalg.norm(base["tau_drag"], axis=0))
    assert np.all(np.abs(lift_power) <= bound)
    if has_lift:  # the check has teeth: the lift torques themselves are not small
        assert np.median(np.linalg.norm(base["tau_lift"], axis=0) / np.linalg.norm(base["D"], axis=0)) > 1e-2
    else:
        np.testing.assert_array_equal(base["tau_lift"], 0.0)


def test_lift_does_work_in_a_current(model_cache):
    """Contrast to the still-water property: with a current the rear leg's lift does work (the still-water
    zero above is physics, not an identically vanishing lift power)."""
    model = model_cache(REAR)
    rng = np.random.default_rng(11)
    q, qd, fl = random_states(rng, model.n, 20)
    out = model.evaluate_fluid(q, qd, fl)
    lift_power = np.abs(np.einsum("ij,ij->j", qd, out["tau_lift"]))
    assert np.max(lift_power / (np.linalg.norm(qd, axis=0) * np.linalg.norm(out["tau_lift"], axis=0))) > 0.05


# ========================================================================================================
# 3. the roll case (MODEL.md §2, eq. (24))
# ========================================================================================================

@pytest.fixture(scope="module")
def roll_models(build):
    """Two-joint arms: joint 1 about z0 with a coxa along x1, twist 90 deg; joint 2 rolls about z1.

    ``rolled``: link 2 is a circular cylinder lying on the roll axis z1 (from o1 to o2 = o1 + 0.8 z1).
    ``proximal``: link 1 carries a cylinder along z1 (in frame 1 from (0,0,0) to (0,0,0.6)), link 2 is bare.
    """
    coxa = build.circle((-0.4, 0, 0), (0, 0, 0), 0.15, 1.2)
    rolled = build.robot([
        build.joint("yaw", a=0.4, alpha_deg=90, segments=[coxa]),
        build.joint("roll", theta_deg=20, d=0.8, segments=[build.circle((0, 0, -0.8), (0, 0, 0), 0.12, 1.1)]),
    ], rho=1025.0)
    proximal = build.robot([
        build.joint("yaw", a=0.4, alpha_deg=90,
                    segments=[coxa, build.circle((0, 0, 0), (0, 0, 0.6), 0.1, 1.0)]),
        build.joint("roll", theta_deg=20, d=0.8),
    ], rho=1025.0)
    return {name: LegModel(build.load(spec)) for name, spec in (("rolled", rolled), ("proximal", proximal))}


@pytest.mark.parametrize("case", ["rolled", "proximal"])
def test_roll_joint_gets_no_torque_from_a_link_on_its_axis(roll_models, case):
    """Drag on a circular link lying on a joint's axis has no moment about that axis, for any state and
    current; the other joint is loaded (so the zero is not trivial)."""
    model = roll_models[case]
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, qd, fl = rng.uniform(-2, 2, 2), rng.uniform(-1, 1, 2), rng.uniform(-0.3, 0.3, 3)
        out = sx_eval(model, q, qd, fl)
        assert abs(out["tau_fluid"][0]) > 1e-3
        assert abs(out["tau_fluid"][1]) <= 1e-13 * abs(out["tau_fluid"][0])


def test_rear_leg_roll_with_round_and_flat_paddle(build, model_cache):
    """The rear leg's roll joint q4 turns link 4 about z3, on which the paddle's centre line lies. Strip
    theory puts every strip force on that line, so the strip forces exert no torque on the roll joint, for a
    round tibia and for the flat paddle alike; the flat paddle's only roll torque is its section's rotational
    damping about its own axis, ``-rho C_N c^4 L / 64 w_e |w_e|`` with ``w_e = z3 . w_4`` (the round tibia has
    none). The flat paddle's feathering angle q4 does change the loads on the other joints (it is what makes a
    swimming stroke); a round tibia's does not."""
    spec = yaml.safe_load((ROBOTS / REAR).read_text())
    seg = spec["legs"][0]["joints"][3]["link"]["segments"][0]
    seg["section"] = {"shape": "circle", "diameter_m": 0.2}
    seg["drag"] = {"model": "cylinder"}
    seg.pop("lift")
    round_model = LegModel(build.load(spec))
    flat_model = model_cache(REAR)
    rng = np.random.default_rng(4)
    q, qd, fl = random_states(rng, 4, 20)
    q2 = q.copy()
    q2[3] += rng.uniform(0.3, 1.2, 20)  # feather
    for model, feather_matters in ((round_model, False), (flat_model, True)):
        out, out2 = model.evaluate_fluid(q, qd, fl), model.evaluate_fluid(q2, qd, fl)
        scale = np.linalg.norm(out["tau_fluid"], axis=0)
        roll = np.zeros(q.shape[1])
        if feather_matters:  # the paddle's axial damping, from the frames' z axes
            for k in range(q.shape[1]):
                z = np.asarray(model.frames(q[:, k])[1])
                we = z[:, 3] @ (z[:, :4] @ qd[:, k])
                roll[k] = -1025.0 * 1.98 * 0.30**4 * 0.75 / 64 * we * abs(we)
            assert np.median(np.abs(roll) / scale) > 1e-4  # the check is not vacuous
        assert np.all(np.abs(out["tau_fluid"][3] - roll) <= 1e-13 * scale)
        change = np.linalg.norm(out2["tau_fluid"][:3] - out["tau_fluid"][:3], axis=0) / scale
        if feather_matters:
            assert np.median(change) > 1e-2
        else:
            assert np.all(change < 1e-12)


# ========================================================================================================
# 5. quadrature convergence (MODEL.md §5, "report convergence with s")
# ========================================================================================================

@pytest.fixture(scope="module")
def scara_quadratures(shipped_robots):
    robot = shipped_robots[SCARA]
    quads = [Quadrature(m, s) for m in ("midpoint", "strips") for s in (4, 8, 16, 32, 64)]
    quads += [Quadrature("gauss", n) for n in (2, 8)] + [Quadrature("gauss_split", n) for n in (2, 3)]
    quads += [Quadrature("exact", 10)]
    return {qd: LegModel(robot, quadrature=qd) for qd in quads}


@pytest.fixture(scope="module")
def unit_link_rules(build):
    """A unit link (rho C d = 1) turning about its proximal end, with the strip rules."""
    spec = build.robot([build.joint("j1", a=1.0, segments=[build.circle((-1, 0, 0), (0, 0, 0))])], rho=1.0)
    robot = build.load(spec)
    return {(m, s): LegModel(robot, quadrature=Quadrature(m, s)) for m in ("strips", "midpoint")
            for s in (1, 3, 8)}


@pytest.mark.parametrize("s", [1, 3, 8])
def test_strip_rules_sum_exactly(unit_link_rules, s):
    """The rules' sums for ``tau = -1/2 int_0^1 x^3 dx`` (unit rate) in closed form. The paper's strips
    (eq. (11)-(12): ``r = -x l/s``, x = 1..s from the distal frame) sample the proximal distances
    ``i/s``, i = 0..s-1: ``-1/2 sum (i/s)^3 / s = -1/2 ((s-1)s/2)^2 / s^4``. Midpoint:
    ``-1/2 sum ((i+1/2)/s)^3 / s = -(2 s^2 - 1) / (16 s^2)``."""
    strips = -Fraction(1, 2) * Fraction((s - 1) * s, 2) ** 2 / Fraction(s) ** 4
    midpoint = -Fraction(2 * s * s - 1, 16 * s * s)
    assert midpoint == -Fraction(1, 2) * sum((Fraction(2 * i + 1, 2 * s)) ** 3 for i in range(s)) / s
    for method, expected in (("strips", strips), ("midpoint", midpoint)):
        out = sx_eval(unit_link_rules[(method, s)], [0.2], [1.0])
        assert out["tau_fluid"][0] == pytest.approx(float(expected), rel=1e-13, abs=1e-15)


def test_midpoint_second_order_strips_first_order(scara_quadratures):
    """Smooth integrand (a current with a z component keeps ``|v_n|`` away from 0): doubling s divides the
    midpoint error by ~4 and the paper's end-point strips' error by ~2."""
    q, qd, fl = (0.3, -0.5, 0.7), (0.8, -0.6, 0.5), (0.1, -0.2, 0.4)
    ref = sx_eval(scara_quadratures[Quadrature("exact", 10)], q, qd, fl)["tau_fluid"]
    for method, order in (("midpoint", 2), ("strips", 1)):
        errs = [rel_err(sx_eval(scara_quadratures[Quadrature(method, s)], q, qd, fl)["tau_fluid"], ref)
                for s in (4, 8, 16, 32, 64)]
        ratios = np.array(errs[:-1]) / np.array(errs[1:])
        np.testing.assert_allclose(ratios[1:], 2.0**order, rtol=0.12)
        assert errs[-1] < (2e-4 if order == 2 else 2e-2)


def test_gauss_split_exact_for_planar_kink(scara_quadratures):
    """Planar SCARA in still water: ``v_n`` is affine and one-dimensional per segment, so the integrand
    ``x^k |v_n| v_n`` is a cubic on each side of the zero of ``v_n``. Gauss-Legendre split there is exact
    with 2 points per side; unsplit Gauss is not (the kink)."""
    q, qd = (0.4, -1.1, 0.9), (1.0, -2.0, 0.5)
    exact = scara_quadratures[Quadrature("exact", 10)]
    ref = sx_eval(exact, q, qd)["tau_fluid"]
    assert rel_err(ref, fluid_torque_strips(exact.leg, exact.rho, q, qd, strips=40000)["tau_fluid"]) < 1e-8
    for n in (2, 3):
        split = sx_eval(scara_quadratures[Quadrature("gauss_split", n)], q, qd)["tau_fluid"]
        assert rel_err(split, ref) < 1e-13
    e2 = rel_err(sx_eval(scara_quadratures[Quadrature("gauss", 2)], q, qd)["tau_fluid"], ref)
    e8 = rel_err(sx_eval(scara_quadratures[Quadrature("gauss", 8)], q, qd)["tau_fluid"], ref)
    assert 1e-6 < e8 < e2  # converges, slowly, because of the kink


def test_gauss_split_converges_on_rear_paddle(shipped_robots):
    """Rear leg (flat-plate paddle with lift): gauss_split error vs the 40000-strip numpy baseline falls
    with n on every random state, to the baseline's own accuracy."""
    robot = shipped_robots[REAR]
    leg = robot.leg()
    rng = np.random.default_rng(5)
    states = [(rng.uniform(-2, 2, 4), rng.uniform(-1, 1, 4), rng.uniform(-0.3, 0.3, 3)) for _ in range(5)]
    refs = [fluid_torque_strips(leg, robot.fluid.density, q, qd, fl, strips=40000)["tau_fluid"]
            for q, qd, fl in states]
    ns = (1, 2, 4, 8, 12)
    errs = np.array([[rel_err(sx_eval(LegModel(robot, quadrature=Quadrature("gauss_split", n)), q, qd, fl)
                              ["tau_fluid"], ref) for (q, qd, fl), ref in zip(states, refs, strict=True)]
                     for n in ns])
    assert np.all(errs[0] > 1e-2)  # one point per side is crude
    assert np.all(errs[1] < errs[0]) and np.all(errs[2] < errs[1])
    assert np.all(errs[3] < 1e-5)
    assert np.all(errs[4] < 1e-7)


# ========================================================================================================
# 6. agreement with brute force
# ========================================================================================================

def _check_against_baseline(model: LegModel, q, qd, fl, tol=1e-6):
    out = model.evaluate_fluid(q, qd, fl)
    for c in range(q.shape[1]):
        ref = fluid_torque_strips(model.leg, model.rho, q[:, c], qd[:, c], fl[:, c], strips=40000)
        for key in ("tau_fluid", "force_body", "moment_body"):
            assert rel_err(out[key][:, c], ref[key]) < tol, (key, c)
        tn = np.linalg.norm(ref["tau_fluid"])
        for key in ("tau_drag", "tau_lift"):
            assert np.linalg.norm(out[key][:, c] - ref[key]) < tol * tn, (key, c)


def test_recommended_matches_brute_force(model_cache, shipped_leg):
    """crabster_plan.RECOMMENDED vs 40000 numpy midpoint strips, random states with a current, to 1e-6."""
    file, leg = shipped_leg
    model = model_cache(file, leg)
    assert model.quadrature == RECOMMENDED
    rng = np.random.default_rng(600 + 13 * len(leg) + len(file))
    q, qd, fl = random_states(rng, model.n, 6)
    _check_against_baseline(model, q, qd, fl)


@pytest.fixture(scope="module")
def random_segment_chains(build):
    """Random twisted chains (alpha in {0, +-90 deg, random}) with a prismatic joint and a roll joint, every
    link carrying a segment: circles, and flat plates / table ellipses with lift, in random directions."""
    chains = []
    for seed in (21, 22):
        rng = np.random.default_rng(seed)
        n = 5
        joints = []
        for i in range(n):
            alpha = [0.0, 90.0, -90.0, float(rng.uniform(-180, 180))][i % 4]
            a = float(rng.uniform(0.1, 0.6)) if i % 3 != 2 else 0.0
            d = float(rng.uniform(-0.4, 0.4))
            start = rng.uniform(-0.4, 0.4, 3)
            end = start + rng.normal(size=3) * 0.3
            if i % 2 == 0:
                seg = build.circle(start, end, float(rng.uniform(0.05, 0.2)), float(rng.uniform(0.8, 1.3)))
            elif i == 1:
                seg = {"from_m": start.tolist(), "to_m": end.tolist(),
                       "section": {"shape": "flat", "major_m": 0.3, "minor_m": 0.05, "major_ref": "z",
                                   "sigma0_deg": float(rng.uniform(-90, 90))},
                       "drag": {"model": "flat_plate", "C_N": 1.9},
                       "lift": {"model": "flat_plate", "C_N": 1.7}}
            else:
                seg = {"from_m": start.tolist(), "to_m": end.tolist(),
                       "section": {"shape": "ellipse", "major_m": 0.2, "minor_m": 0.08, "major_ref": "x"},
                       "drag": {"model": "table", "sigma_deg": [0, 45, 90, 135], "C": [0.3, 1.0, 1.6, 1.0]},
                       "lift": {"model": "table", "sigma_deg": [0, 45, 90, 135], "C": [0.0, 0.5, 0.0, -0.5]}}
            jt = "prismatic" if i == 3 else "revolute"
            joints.append(build.joint(f"j{i}", float(rng.uniform(-180, 180)), d, a, alpha, [seg], jt))
        # a roll-type twist (alpha = 90 deg, a = 0) before the prismatic joint 4, which slides along z3
        joints[2]["dh"]["alpha_deg"], joints[2]["dh"]["a_m"] = 90.0, 0.0
        spec = build.robot(joints, name=f"chain{seed}", rho=1000.0, base_xyz=rng.uniform(-1, 1, 3),
                           base_rpy_deg=rng.uniform(-60, 60, 3))
        chains.append(LegModel(build.load(spec)))
    return chains


def test_random_chains_match_brute_force(random_segment_chains):
    """The same comparison on twisted chains with prismatic joints, which no shipped robot has."""
    for k, model in enumerate(random_segment_chains):
        rng = np.random.default_rng(700 + k)
        q, qd, fl = random_states(rng, model.n, 5)
        _check_against_baseline(model, q, qd, fl)


# ========================================================================================================
# 7. a flat plate's force is normal to the plate (MODEL.md §4)
# ========================================================================================================

def test_flat_plate_force_normal_to_plate(build):
    """Flat-plate drag ``C_N sin^2 s`` and lift ``C_N sin s cos s`` with the same C_N add up to
    ``F = -1/2 rho d C_N L |v_n| (n . v_n) n`` with ``n = e x m`` (here ``v_n = -flow_n``, qd = 0), a force
    normal to the plate, and, the load being uniform, acting at the segment's midpoint."""
    rho, CN, width = 1025.0, 1.98, 0.3
    start, end = np.array([0.1, 0.2, -0.3]), np.array([0.5, -0.1, 0.4])
    seg = {"from_m": start.tolist(), "to_m": end.tolist(),
           "section": {"shape": "flat", "major_m": width, "minor_m": 0.05, "major_ref": "y",
                       "sigma0_deg": 25.0},
           "drag": {"model": "flat_plate", "C_N": CN}, "lift": {"model": "flat_plate", "C_N": CN}}
    xyz, rpy = np.array([0.3, -0.2, 0.5]), (10.0, -20.0, 30.0)
    spec = build.robot([build.joint("j1", theta_deg=15, d=0.1, a=0.2, alpha_deg=37, segments=[seg])], rho=rho,
                       base_xyz=xyz, base_rpy_deg=rpy)
    model = LegModel(build.load(spec))
    q = 0.6
    # independent geometry: base rotation Rz(yaw) Ry(pitch) Rx(roll), then Rz(theta + q) Tz Tx Rx(alpha)
    Rb = rot_z(math.radians(rpy[2])) @ rot_y(math.radians(rpy[1])) @ rot_x(math.radians(rpy[0]))
    R1 = rot_z(math.radians(15) + q) @ rot_x(math.radians(37))
    o1 = rot_z(math.radians(15) + q) @ np.array([0.2, 0.0, 0.1])
    L = np.linalg.norm(end - start)
    e_link = (end - start) / L
    y_n = np.array([0.0, 1.0, 0.0]) - e_link * e_link[1]
    y_n /= np.linalg.norm(y_n)
    s0 = math.radians(25.0)
    m_link = math.cos(s0) * y_n + math.sin(s0) * np.cross(e_link, y_n)  # sigma0 about e from y (eq. (21))
    e, m = Rb @ R1 @ e_link, Rb @ R1 @ m_link
    n = np.cross(e, m)
    mid = xyz + Rb @ (o1 + R1 @ (start + end) / 2)

    rng = np.random.default_rng(7)
    flows = rng.normal(size=(3, 40))
    flows *= rng.uniform(0.05, 0.5, 40) / np.linalg.norm(flows, axis=0)
    flows[:, 0] = 0.2 * n  # broadside
    flows[:, 1] = 0.2 * (m + 0.3 * e)  # edge-on (with an axial part): no force
    out = model.evaluate_fluid(np.full((1, 40), q), np.zeros((1, 40)), flows)
    F, M = out["force_body"], out["moment_body"]
    for c in range(40):
        f = flows[:, c]
        fn = f - e * (e @ f)
        expected = 0.5 * rho * width * CN * L * np.linalg.norm(fn) * (n @ fn) * n  # v_n = -f_n
        scale = 0.5 * rho * width * CN * L * (f @ f)
        np.testing.assert_allclose(F[:, c], expected, atol=1e-12 * scale)
        assert np.linalg.norm(np.cross(F[:, c], n)) <= 1e-12 * scale
        assert abs(F[:, c] @ e) <= 1e-12 * scale and abs(F[:, c] @ m) <= 1e-12 * scale
        np.testing.assert_allclose(M[:, c], np.cross(mid, F[:, c]), atol=1e-11 * scale)
    assert np.linalg.norm(F[:, 0]) == pytest.approx(0.5 * rho * width * CN * L * 0.04, rel=1e-12)
    np.testing.assert_allclose(F[:, 1], 0.0, atol=1e-12)


# ========================================================================================================
# tables of C_D(sigma), C_L(sigma) (MODEL.md §2, §4)
# ========================================================================================================

def _node_cases():
    from crabster_plan.model.robot import Coefficient

    cases = {}
    for n, period in ((5, 180.0), (7, 180.0), (6, 180.0), (4, 180.0), (9, 360.0), (8, 360.0)):
        rng = np.random.default_rng(n + int(period))
        sig = tuple(math.radians(period * k / n) for k in range(n))
        cases[f"N{n}_P{period:g}"] = Coefficient("table", sigma=sig, values=tuple(rng.uniform(-1, 2, n)),
                                                 period=math.radians(period))
    return cases


NODE_CASES = _node_cases()


@pytest.mark.parametrize("name", list(NODE_CASES))
def test_table_coefficient_reproduces_equally_spaced_nodes(name):
    """robot.Coefficient / sections.py: a table is "interpolated by a trigonometric series (smooth and
    periodic; exact at equally spaced nodes)". At each node, and a period later, the value is the table's."""
    from crabster_plan.model.sections import coefficient

    coef = NODE_CASES[name]
    s = np.asarray(coef.sigma)
    for shift in (0.0, coef.period):
        for kind in ("drag", "lift"):
            got = np.array([coefficient(coef, math.cos(x + shift), math.sin(x + shift), kind) for x in s])
            np.testing.assert_allclose(got, coef.values, atol=1e-12)


def test_shipped_gripper_tables_reproduce_their_nodes(shipped_robots):
    """cr6000_forward_leg.yaml, gripper: drag C_D = 0.35 edge-on ... 1.65 broadside, lift 0 ... +-0.55, at
    sigma = 0, 30, ..., 150 deg. The model must use these numbers at these angles."""
    from crabster_plan.model.sections import coefficient

    sec = shipped_robots[FORWARD].leg().joints[5].segments[0].section
    for coef, kind, table in ((sec.drag, "drag", [0.35, 0.75, 1.45, 1.65, 1.45, 0.75]),
                              (sec.lift, "lift", [0.0, 0.55, 0.45, 0.0, -0.45, -0.55])):
        s = np.radians([0, 30, 60, 90, 120, 150])
        got = [coefficient(coef, math.cos(x), math.sin(x), kind) for x in s]
        np.testing.assert_allclose(got, table, atol=1e-12, err_msg=kind)


def test_table_forces_at_nodes_follow_sigma_convention(build):
    """An elliptic segment with asymmetric 7-node tables (exactly interpolated) and distinct reference widths
    for drag and lift, in a uniform current set at the angle of attack sigma_k of a node (MODEL.md §4:
    ``v_n = |v_n| (cos sigma m + sin sigma n)``, ``n = e x m``):
    ``F = -1/2 rho L |v_n| (d_D C_D(sigma_k) v_n + d_L C_L(sigma_k) e x v_n)``."""
    sig = [180.0 * k / 7 for k in range(7)]
    CD = [0.4, 0.9, 1.5, 1.7, 1.2, 0.8, 0.5]
    CL = [0.1, 0.6, 0.3, -0.2, -0.5, -0.4, -0.1]
    start, end = np.array([0.1, -0.2, 0.0]), np.array([0.4, 0.2, 0.5])
    dD, dL, rho = 0.2, 0.15, 1000.0
    seg = {"from_m": start.tolist(), "to_m": end.tolist(),
           "section": {"shape": "ellipse", "major_m": 0.25, "minor_m": 0.1, "major_ref": "z"},
           "drag": {"model": "table", "sigma_deg": sig, "C": CD, "d_ref_m": dD},
           "lift": {"model": "table", "sigma_deg": sig, "C": CL, "d_ref_m": dL}}
    model = LegModel(build.load(build.robot([build.joint("j1", segments=[seg])], rho=rho)))
    L = np.linalg.norm(end - start)
    e = (end - start) / L
    m = np.array([0.0, 0.0, 1.0]) - e * e[2]
    m /= np.linalg.norm(m)
    n = np.cross(e, m)
    cols, expected = [], []
    for k, sk in enumerate(sig):
        for turn in (0.0, 180.0):  # the tables have period 180 deg
            t = math.radians(sk + turn)
            vn = 0.3 * (math.cos(t) * m + math.sin(t) * n)
            cols.append(-vn + 0.2 * e)  # water velocity; its axial part exerts nothing
            f = dD * CD[k] * vn + dL * CL[k] * np.cross(e, vn)
            expected.append(-0.5 * rho * L * np.linalg.norm(vn) * f)
    flows = np.array(cols).T
    out = model.evaluate_fluid(np.zeros((1, flows.shape[1])), np.zeros((1, flows.shape[1])), flows)
    np.testing.assert_allclose(out["force_body"], np.array(expected).T, atol=1e-12 * rho * L * 0.09)


# ========================================================================================================
# 8. Galilean invariance (MODEL.md §1: a body moving at U sees v_c - U)
# ========================================================================================================

def _dh_np(theta, d, a, alpha) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rot_z(theta) @ rot_x(alpha)
    T[:3, 3] = rot_z(theta) @ np.array([a, 0.0, d])
    return T


def test_moving_base_equals_relative_current(shipped_robots):
    """Three prismatic joints (sliding along z0, y0, x0: DH rows theta, d, a, alpha = (0, q, 0, -90),
    (90, q, 0, 90), (30, q, 0, 0)) carry the rear leg; their rates give the leg base the velocity U. With
    the current v_c this must equal the plain rear leg (base placed at the chain's end frame) in the
    current v_c - U; the sliders' forces are the leg's net force along their axes."""
    robot = shipped_robots[REAR]
    rear = robot.leg()
    deg = math.pi / 180
    rows = ((0.0, -90 * deg), (90 * deg, 90 * deg), (30 * deg, 0.0))
    sliders = tuple(Joint(name=f"slide{i}", type="prismatic", theta=t, d=0.0, a=0.0, alpha=al, segments=())
                    for i, (t, al) in enumerate(rows))
    carried = dataclasses.replace(rear, name="carried", joints=sliders + rear.joints)
    chain_model = LegModel(robot, carried)
    rng = np.random.default_rng(8)
    for _ in range(6):
        qs = rng.uniform(-0.5, 0.5, 3)
        T = [np.eye(4)]
        for (t, al), qi in zip(rows, qs, strict=True):
            T.append(T[-1] @ _dh_np(t, qi, 0.0, al))
        Z = np.column_stack([T[i][:3, 2] for i in range(3)])  # slide axes in the body frame
        np.testing.assert_allclose(np.abs(Z), np.eye(3)[:, ::-1], atol=1e-14)  # z0, y0, x0: they span R^3
        U, vc = rng.uniform(-0.5, 0.5, 3), rng.uniform(-0.3, 0.3, 3)
        q, qd = rng.uniform(-2, 2, 4), rng.uniform(-1, 1, 4)
        qd_slide = np.linalg.solve(Z, U)
        moving = sx_eval(chain_model, np.r_[qs, q], np.r_[qd_slide, qd], vc)
        placed = dataclasses.replace(rear, name="placed", base_xyz=tuple(T[3][:3, 3]),
                                     base_rotation=tuple(map(tuple, T[3][:3, :3])))
        fixed = sx_eval(LegModel(robot, placed), q, qd, vc - U)
        scale = np.linalg.norm(fixed["tau_fluid"])
        np.testing.assert_allclose(moving["tau_fluid"][3:], fixed["tau_fluid"], atol=1e-12 * scale)
        np.testing.assert_allclose(moving["tau_lift"][3:], fixed["tau_lift"], atol=1e-12 * scale)
        fs = np.linalg.norm(fixed["force_body"])
        np.testing.assert_allclose(moving["force_body"], fixed["force_body"], atol=1e-12 * fs)
        np.testing.assert_allclose(moving["moment_body"], fixed["moment_body"], atol=1e-11 * fs)
        np.testing.assert_allclose(moving["tau_fluid"][:3], Z.T @ fixed["force_body"], atol=1e-12 * fs)
        # and the current matters (the comparison is not between two zeros)
        still = sx_eval(LegModel(robot, placed), q, qd, np.zeros(3))
        assert rel_err(still["tau_fluid"], fixed["tau_fluid"]) > 1e-3


# ========================================================================================================
# 9. batched == one by one, SX == compiled
# ========================================================================================================

@pytest.mark.parametrize("N", [200, 300])  # 300: the batch is split over threads (>= 256)
@pytest.mark.parametrize("file", [REAR, FORWARD])
def test_batched_equals_single_and_sx_equals_compiled(model_cache, file, N):
    model = model_cache(file)
    rng = np.random.default_rng(9 + N)
    q, qd, fl = random_states(rng, model.n, N)
    for eps in (0.0, 0.01):
        batch = model.evaluate_fluid(q, qd, fl, eps)
        for c in range(N):
            single = model.evaluate_fluid(q[:, c], qd[:, c], fl[:, c], eps)
            for key in OUT:
                np.testing.assert_allclose(batch[key][:, c], single[key], rtol=1e-12, atol=1e-12)
        for c in range(0, N, 20):
            sx = sx_eval(model, q[:, c], qd[:, c], fl[:, c], eps)
            for key in OUT:
                scale = max(1.0, np.linalg.norm(sx[key]))
                np.testing.assert_allclose(batch[key][:, c], sx[key], rtol=1e-12, atol=1e-12 * scale)
    # a flow broadcast from one 3-vector equals the same flow repeated per column
    one = model.evaluate_fluid(q[:, :5], qd[:, :5], fl[:, 0])
    rep = model.evaluate_fluid(q[:, :5], qd[:, :5], np.repeat(fl[:, :1], 5, axis=1))
    for key in OUT:
        np.testing.assert_array_equal(one[key], rep[key])


# ========================================================================================================
# 10. smoothing of |v_n|
# ========================================================================================================

def test_smoothing_converges_to_exact(model_cache):
    """``eps = 0`` gives the closed form. ``0 <= sqrt(v^2 + eps^2) - |v| <= eps`` bounds
    ``|tau(eps) - tau(0)|`` by ``eps/2 int |lever| |v_n| dx``; the difference also falls faster than eps."""
    model = model_cache(SCARA)
    q, qd = np.zeros(3), np.array([1.0, 0.0, 0.0])
    np.testing.assert_allclose(model.evaluate_fluid(q, qd, eps=0.0)["tau_fluid"],
                               [-81 / 8, -17 / 3, -43 / 24], rtol=1e-13)
    # a state with zero crossings of v_n inside the links
    q, qd = np.array([0.4, -1.1, 0.9]), np.array([1.0, -2.0, 0.5])
    t0 = model.evaluate_fluid(q, qd)["tau_fluid"]
    epss = np.array([1e-1, 1e-2, 1e-3, 1e-4])
    diffs = np.array([np.linalg.norm(model.evaluate_fluid(q, qd, eps=e)["tau_fluid"] - t0) for e in epss])
    # With rho C d = 1, |f_eps - f_0| <= eps |v_n| / 2 per unit length; on the 3 m arm the lever is <= 3 m
    # and |v_n| <= 3 |qd|_1, so |dtau_i| <= eps/2 * 3 (length) * 3 (lever) * 3 |qd|_1, and |dtau| <= sqrt(3)x.
    bound = 0.5 * epss * 3 * 3 * (np.abs(qd).sum() * 3) * math.sqrt(3)
    assert np.all(diffs <= bound)
    assert np.all(diffs[1:] < diffs[:-1] / 10)  # faster than first order: O(eps^2 log(1/eps))
    assert diffs[-1] < 1e-6 * np.linalg.norm(t0)


@pytest.mark.parametrize("file", [REAR, FORWARD])
def test_smoothing_is_second_order_on_shipped_legs(model_cache, file):
    """With a current (``|v_n|`` bounded away from 0 almost everywhere), ``sqrt(v^2 + eps^2) - |v| =
    eps^2 / (2|v|) + O(eps^4)``: the torque difference falls 100-fold per decade of eps, on flat-plate and
    table sections too (whose angle-of-attack terms also see eps)."""
    model = model_cache(file)
    rng = np.random.default_rng(10)
    q, qd, fl = random_states(rng, model.n, 5)
    t0 = model.evaluate_fluid(q, qd, fl)["tau_fluid"]
    diffs = np.array([np.linalg.norm(model.evaluate_fluid(q, qd, fl, eps=e)["tau_fluid"] - t0, axis=0)
                      for e in (1e-2, 1e-3, 1e-4)])
    ratios = diffs[:-1] / diffs[1:]
    assert np.all((ratios > 70) & (ratios < 130))
    assert np.all(diffs[-1] < 1e-6 * np.linalg.norm(t0, axis=0))


def _numpy_single_link(rho, C, d, L, q, w, flow, eps, N=400_000):
    """Midpoint integration (N points) of ``f = -1/2 rho C d sqrt(|v_n|^2 + eps^2) v_n`` on a link along
    ``e = Rz(q) x`` from the z axis, turning at ``w`` about z, in the current ``flow``."""
    x = (np.arange(N) + 0.5) * (L / N)
    e = np.array([math.cos(q), math.sin(q), 0.0])
    p = np.outer(x, e)
    v = np.cross([0.0, 0.0, w], p) - flow
    vn = v - np.outer(v @ e, e)
    f = -0.5 * rho * C * d * np.sqrt(np.einsum("ij,ij->i", vn, vn) + eps**2)[:, None] * vn * (L / N)
    M = np.cross(p, f).sum(axis=0)
    return M[2], f.sum(axis=0), M


@pytest.fixture(scope="module")
def single_link_exact(build):
    rho, C, d, L = 1025.0, 1.1, 0.12, 0.9
    link = build.joint("j1", a=L, segments=[build.circle((-L, 0, 0), (0, 0, 0), d, C)])
    spec = build.robot([link], rho=rho)
    return LegModel(build.load(spec), quadrature=Quadrature("exact", 10)), (rho, C, d, L)


@pytest.mark.parametrize("eps", [0.0, 0.003, 0.05, 0.5])
@pytest.mark.parametrize("case", [0, 1, 2])
def test_exact_with_smoothing_matches_numpy_integral(single_link_exact, eps, case):
    """The asinh closed form with ``eps > 0`` against a fine numpy integral of ``sqrt(|v_n|^2+eps^2) v_n``:
    a kink inside the link (in-plane current), a near-kink (small out-of-plane current), no kink."""
    model, (rho, C, d, L) = single_link_exact
    q, w = 0.4, 1.1
    e = np.array([math.cos(q), math.sin(q), 0.0])
    t = np.cross([0.0, 0.0, 1.0], e)
    z = np.array([0.0, 0.0, 1.0])
    flow = [0.45 * t + 0.2 * e, 0.5 * t + 0.01 * z, -0.3 * t + 0.2 * z][case]
    tau, F, M = _numpy_single_link(rho, C, d, L, q, w, flow, eps)
    out = sx_eval(model, [q], [w], flow, eps)
    assert out["tau_fluid"][0] == pytest.approx(tau, rel=1e-8)
    np.testing.assert_allclose(out["force_body"], F, rtol=1e-8, atol=1e-9 * np.linalg.norm(F))
    np.testing.assert_allclose(out["moment_body"], M, rtol=1e-8, atol=1e-9 * np.linalg.norm(M))


def _graded_gauss_moments(a, b, L, eps) -> np.ndarray:
    """Reference ``int_0^L x^k sqrt(|a + x b|^2 + eps^2) dx``, k = 0, 1, 2: split at the point of least speed,
    then on each side a mesh graded geometrically towards it (ratio 1/2, 60 cells) with 20-point
    Gauss-Legendre per cell, which resolves ``sqrt(u^2 + h^2)`` to rounding for any h >= 0."""
    bb = b @ b
    xs = min(max(-(a @ b) / bb, 0.0), L) if bb > 0 else 0.0
    t, w = np.polynomial.legendre.leggauss(20)
    out = np.zeros(3)
    for lo, hi in ((xs, 0.0), (xs, L)):  # from the split point outwards
        span = hi - lo
        if span == 0.0:
            continue
        edges = np.r_[0.0, 0.5 ** np.arange(60, -1, -1)] * span + lo
        for c0, c1 in zip(edges[:-1], edges[1:], strict=True):
            x = (c1 + c0) / 2 + (c1 - c0) / 2 * t
            v = a[None, :] + x[:, None] * b[None, :]
            sp = np.sqrt(np.einsum("ij,ij->i", v, v) + eps**2)
            out += [abs(c1 - c0) / 2 * np.sum(w * x**k * sp) for k in range(3)]
    return out


L_SM = 0.8
SPEED_REGIMES = {  # (a, b, eps); with b = (1, 0, 0): x* = -a_x, h = |a_y| (eps = 0)
    "kink": ([0.3, -0.2, 0.0], [-0.6, 0.4, 0.0], 0.0),  # v_n = 0 at x = 0.5
    "kink_at_end": ([0.0, 0.0, 0.0], [0.3, -0.7, 0.2], 0.0),  # turning about the segment's start
    "near_kink": ([0.3, -0.2, 1e-4], [-0.6, 0.4, 0.0], 0.0),
    "tiny_h": ([-0.4, 1e-9, 0.0], [1.0, 0.0, 0.0], 0.0),
    "crossing_outside": ([0.3, 0.2, 0.1], [0.2, 0.1, -0.1], 0.01),
    "h_below_switch": ([-0.4, 1.45 * L_SM, 0.0], [1.0, 0.0, 0.0], 0.0),  # closed form
    "h_above_switch": ([-0.4, 1.55 * L_SM, 0.0], [1.0, 0.0, 0.0], 0.0),  # Gauss fallback
    "xs_inside_switch": ([-(0.5 + 1.95) * L_SM, 0.3, 0.0], [1.0, 0.0, 0.0], 0.0),
    "xs_outside_switch": ([-(0.5 + 2.05) * L_SM, 0.3, 0.0], [1.0, 0.0, 0.0], 0.0),
    "xs_before_start": ([(1.95 - 0.5) * L_SM, 0.3, 0.0], [1.0, 0.0, 0.0], 0.0),
    "no_turn": ([0.3, -0.2, 0.1], [0.0, 0.0, 0.0], 0.02),
    "barely_turns": ([0.3, -0.2, 0.1], [1e-5, 2e-5, 0.0], 0.0),
    "large_eps": ([0.3, -0.2, 0.0], [-0.6, 0.4, 0.0], 2.0),
    "small_eps_at_kink": ([0.3, -0.2, 0.0], [-0.6, 0.4, 0.0], 1e-6),
    "axial_only": ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 0.1),
    "fast": ([30.0, -20.0, 5.0], [-60.0, 40.0, 0.0], 0.0),
}


@pytest.mark.parametrize("regime", list(SPEED_REGIMES))
def test_speed_moments_closed_form(regime):
    """``speed_moments(a, b, L, eps) = int_0^L x^k sqrt(|a + x b|^2 + eps^2) dx`` (k = 0, 1, 2) in every
    regime of its closed-form / Gauss-fallback switch and at the switch's thresholds, to 1e-12."""
    a, b, eps = (np.array(v, float) if i < 2 else v for i, v in enumerate(SPEED_REGIMES[regime]))
    got = np.array([float(v) for v in speed_moments(ca.DM(a), ca.DM(b), L_SM, eps)])
    ref = _graded_gauss_moments(a, b, L_SM, eps)
    np.testing.assert_allclose(got, ref, rtol=1e-12)


def test_graded_gauss_reference_is_exact_on_a_kink():
    """The reference itself on a case with a hand closed form: ``a = 0``, ``|b| = 1``, eps = 0, so the speed
    is x and ``I_k = L^(k+2) / (k+2)``."""
    np.testing.assert_allclose(_graded_gauss_moments(np.zeros(3), np.array([0.0, 1.0, 0.0]), 0.8, 0.0),
                               [0.8**2 / 2, 0.8**3 / 3, 0.8**4 / 4], rtol=1e-14)


# ========================================================================================================
# 12. the whole robot: rotated copies of the leg files
# ========================================================================================================

def _hip_placements(file: str) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """Yaw [rad] and hip position [m] of each leg, read from the raw YAML (the legs are only yawed)."""
    spec = yaml.safe_load((ROBOTS / file).read_text())
    assert all(leg["base"]["rpy_deg"][:2] == [0, 0] for leg in spec["legs"])
    return ({leg["name"]: math.radians(leg["base"]["rpy_deg"][2]) for leg in spec["legs"]},
            {leg["name"]: np.array(leg["base"]["xyz_m"], float) for leg in spec["legs"]})


@pytest.mark.parametrize("pair", [("middle_left", "middle_right"), ("rear_left", "rear_right"),
                                  ("forward_left", "forward_right")])
def test_left_right_legs_are_rotated_copies(model_cache, pair):
    """Same q, qd: equal joint torques in still water; force_body related by the yaw rotation between the
    hips; the moment about each hip likewise. In a current, rotating the current with the leg keeps the
    torques equal. Each leg also equals its own leg file placed by hand (Rz(yaw), hip position)."""
    left_name, right_name = pair
    yaw, hip = _hip_placements(WHOLE)
    left, right = model_cache(WHOLE, left_name), model_cache(WHOLE, right_name)
    single = model_cache(FORWARD if left_name.startswith("forward") else REAR)
    rng = np.random.default_rng(12)
    N = 30
    q, qd, _ = random_states(rng, left.n, N, flow=False)
    L, R = left.evaluate_fluid(q, qd), right.evaluate_fluid(q, qd)
    S = single.evaluate_fluid(q, qd)
    Rlr = rot_z(yaw[left_name] - yaw[right_name])
    assert abs(yaw[left_name] - yaw[right_name]) > 0.5  # the legs really are rotated
    tscale = np.linalg.norm(L["tau_fluid"], axis=0)
    for key in ("tau_fluid", "tau_drag", "tau_lift"):
        assert np.all(np.linalg.norm(L[key] - R[key], axis=0) <= 1e-12 * tscale)
        assert np.all(np.linalg.norm(L[key] - S[key], axis=0) <= 1e-12 * tscale)
    fscale = np.linalg.norm(L["force_body"], axis=0)
    np.testing.assert_allclose(L["force_body"], Rlr @ R["force_body"], atol=1e-12 * fscale.max())
    M_hip_l = L["moment_body"] - np.cross(hip[left_name], L["force_body"].T).T
    M_hip_r = R["moment_body"] - np.cross(hip[right_name], R["force_body"].T).T
    np.testing.assert_allclose(M_hip_l, Rlr @ M_hip_r, atol=1e-12 * fscale.max())
    for name, out in ((left_name, L), (right_name, R)):
        Rz = rot_z(yaw[name])
        np.testing.assert_allclose(out["force_body"], Rz @ S["force_body"], atol=1e-12 * fscale.max())
        np.testing.assert_allclose(out["moment_body"],
                                   Rz @ S["moment_body"] + np.cross(hip[name], (Rz @ S["force_body"]).T).T,
                                   atol=1e-12 * fscale.max())
    # a current: the right leg in c, the left leg in the rotated current Rlr c, see the same water
    cur = rng.uniform(-0.3, 0.3, (3, N))
    Lc, Rc = left.evaluate_fluid(q, qd, Rlr @ cur), right.evaluate_fluid(q, qd, cur)
    np.testing.assert_allclose(Lc["tau_fluid"], Rc["tau_fluid"], atol=1e-12 * tscale.max())
    assert rel_err(Lc["tau_fluid"], L["tau_fluid"]) > 1e-3  # and the current does change the torques


@pytest.mark.parametrize("robot", [REAR, FORWARD])
def test_vectorised_numpy_baseline_is_the_strip_loop(robot):
    """The benchmark's vectorised numpy baseline (states and strips in array operations) computes what the
    per-state strip loop does, in still water and in a current, for every state of a batch."""
    from crabster_plan.model.reference import fluid_torque_strips_batched
    from crabster_plan.model.robot_file import load_robot

    r = load_robot(ROBOTS / robot)
    leg, rho = r.leg(), r.fluid.density
    rng = np.random.default_rng(7)
    q, qd = rng.uniform(-1.2, 1.2, (leg.dof, 25)), rng.uniform(-2.5, 2.5, (leg.dof, 25))
    for flow in (np.zeros(3), np.array([0.4, -0.25, 0.1])):
        batch = fluid_torque_strips_batched(leg, rho, q, qd, flow, strips=30)
        for k in range(q.shape[1]):
            loop = fluid_torque_strips(leg, rho, q[:, k], qd[:, k], flow, strips=30)["tau_fluid"]
            assert rel_err(batch[:, k], loop) < 1e-13
