"""Collocation schemes (:mod:`crabster_plan.ocp.collocation`) against closed forms and polynomial exactness.

References are independent of the implementation: tabulated Radau IIA nodes and weights, exact integrals and
derivatives of monomials and random polynomials, and the degree of polynomial each scheme represents exactly
(trapezoidal: quadratic ``x`` with linear ``xd``; Hermite-Simpson: cubic ``x``; Radau of degree d: ``x`` of
degree d). Every exactness test has a partner one degree higher that must *not* be exact, so a test cannot
pass by accident (e.g. with all-zero defect matrices).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.polynomial import Polynomial
from numpy.polynomial import polynomial as P

from crabster_plan.ocp.collocation import (
    SCHEMES,
    hermite_simpson,
    lagrange_coefficients,
    make_scheme,
    radau,
    radau_roots,
    trapezoidal,
)

S6 = math.sqrt(6.0)
# Radau IIA abscissae (Hairer & Wanner, Solving ODEs II, Table IV.5.5 and the s = 4 scheme of Sec. IV.5)
RADAU_NODES = {
    1: [1.0],
    2: [1 / 3, 1.0],
    3: [(4 - S6) / 10, (4 + S6) / 10, 1.0],
    4: [0.088587959512703947, 0.40946686444073471, 0.78765946176084706, 1.0],
}
RADAU_WEIGHTS = {1: [1.0], 2: [3 / 4, 1 / 4], 3: [(16 - S6) / 36, (16 + S6) / 36, 1 / 9]}

# (scheme, degree of the polynomial trajectory it represents exactly)
EXACT_DEGREE = [(trapezoidal(), 2), (hermite_simpson(), 3)] + [(radau(d), d) for d in (1, 2, 3, 4, 5)]
IDS = [s.name for s, _ in EXACT_DEGREE]


def random_poly(degree: int, seed: int) -> np.ndarray:
    """Coefficients (increasing powers) of a polynomial of exactly ``degree``."""
    c = np.random.default_rng(seed).uniform(-2.0, 2.0, degree + 1)
    c[-1] = 1.5 if abs(c[-1]) < 0.5 else c[-1]
    return c


# ---- Radau nodes ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("d", sorted(RADAU_NODES))
def test_radau_roots_match_tabulated_nodes(d):
    np.testing.assert_allclose(radau_roots(d), RADAU_NODES[d], rtol=0, atol=1e-13)


@pytest.mark.parametrize("d", [1, 2, 3, 4, 5, 6, 7])
def test_radau_roots_give_a_quadrature_of_degree_2d_minus_2(d):
    """Characterises the right-Radau nodes: with the end t = 1 fixed, d nodes can integrate exactly up to
    degree 2d - 2 and no further. Weights from the first d moments only; the other d - 1 moments are a check."""
    t = radau_roots(d)
    assert t.shape == (d,) and np.all(np.diff(t) > 0) and t[0] > 0 and t[-1] == pytest.approx(1.0, abs=1e-15)
    V = np.vander(t, d, increasing=True).T
    w = np.linalg.solve(V, 1.0 / np.arange(1, d + 1))
    assert np.all(w > 0)
    for k in range(2 * d - 1):
        assert w @ t**k == pytest.approx(1.0 / (k + 1), abs=1e-12), k
    k = 2 * d - 1
    assert abs(w @ t**k - 1.0 / (k + 1)) > 1e-10  # rounding is ~1e-16


def test_radau_roots_reject_degree_zero():
    with pytest.raises(ValueError, match="degree"):
        radau_roots(0)


@pytest.mark.parametrize("d", sorted(RADAU_WEIGHTS))
def test_radau_scheme_weights_are_the_radau_iia_weights(d):
    s = radau(d)
    assert s.w[0] == 0.0  # the interval's start is not a collocation point
    np.testing.assert_allclose(s.w[1:], RADAU_WEIGHTS[d], rtol=0, atol=1e-13)


# ---- Lagrange basis -------------------------------------------------------------------------------------
POINT_SETS = {
    "two": (0.0, 1.0),
    "simpson": (0.0, 0.5, 1.0),
    "radau3": (0.0, *radau_roots(3).tolist()),
    "radau5": (0.0, *radau_roots(5).tolist()),
    "uneven": (0.0, 0.1, 0.35, 0.8),
    "interior": (0.2, 0.45, 0.7),  # 1 is not a node: D extrapolates
}


@pytest.mark.parametrize("name", sorted(POINT_SETS))
def test_lagrange_coefficients_exact_for_degree_below_m(name):
    pts = POINT_SETS[name]
    t = np.array(pts)
    m = len(pts)
    C, D, B = lagrange_coefficients(pts)
    assert C.shape == (m, m) and D.shape == (m,) and B.shape == (m,)
    for deg in range(m):
        c = random_poly(deg, seed=10 * m + deg)
        p = P.polyval(t, c)
        np.testing.assert_allclose(p @ C, P.polyval(t, P.polyder(c)), rtol=0, atol=1e-11)  # p'(t_r)
        assert p @ D == pytest.approx(P.polyval(1.0, c), abs=1e-12)  # p(1)
        ci = P.polyint(c)
        assert p @ B == pytest.approx(P.polyval(1.0, ci) - P.polyval(0.0, ci), abs=1e-12)  # int_0^1 p
    # one degree more: the interpolant can no longer reproduce t^m
    p = t**m
    assert np.max(np.abs(p @ C - m * t ** (m - 1))) > 1e-6


def test_lagrange_basis_is_cardinal_and_a_partition_of_unity():
    pts = POINT_SETS["uneven"]
    C, D, B = lagrange_coefficients(pts)
    np.testing.assert_allclose(C.sum(axis=0), 0.0, atol=1e-12)  # derivative of the constant 1
    assert D.sum() == pytest.approx(1.0, abs=1e-14)
    assert B.sum() == pytest.approx(1.0, abs=1e-14)
    # l_j(1) for nodes ending at 1 is the unit vector of the last node
    C3, D3, _ = lagrange_coefficients(POINT_SETS["radau3"])
    np.testing.assert_allclose(D3, [0, 0, 0, 1], atol=1e-12)


# ---- schemes: layout ------------------------------------------------------------------------------------
@pytest.mark.parametrize("scheme,deg", EXACT_DEGREE, ids=IDS)
def test_scheme_layout(scheme, deg):
    N, T = 4, 2.5
    t = scheme.times(N, T)
    assert t.shape == (N * scheme.m + 1,)
    assert t[0] == 0.0 and t[-1] == T and np.all(np.diff(t) > 0)
    for k in range(N):  # each interval starts at its knot
        assert t[scheme.knot_index(k)] == pytest.approx(k * T / N, abs=1e-14)
    A, Bm = scheme.defect_matrices(N)
    r = scheme.alpha.shape[0]
    assert A.shape == Bm.shape == (t.size, N * r)
    assert scheme.alpha.shape == scheme.beta.shape == (r, scheme.m + 1)
    assert scheme.w.shape == (scheme.m + 1,)


def test_scheme_points_inside_an_interval():
    assert trapezoidal().tau == (0.0,)
    assert hermite_simpson().tau == (0.0, 0.5)
    np.testing.assert_allclose(radau(3).tau, [0.0, (4 - S6) / 10, (4 + S6) / 10], atol=1e-14)
    assert (trapezoidal().order, hermite_simpson().order, radau(3).order, radau(4).order) == (2, 4, 5, 7)


# ---- schemes: defects vanish on the polynomials they represent ---------------------------------------
def defects(scheme, N: int, T: float, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Defects of x(t) = poly(c) sampled at the scheme's points, for the pair (x, x') and for (x', x'')."""
    t = scheme.times(N, T)
    A, Bm = scheme.defect_matrices(N)
    h = T / N
    x, xd, xdd = (P.polyval(t, P.polyder(c, k)) for k in (0, 1, 2))
    return x @ A - h * xd @ Bm, xd @ A - h * xdd @ Bm


@pytest.mark.parametrize("scheme,deg", EXACT_DEGREE, ids=IDS)
def test_defects_vanish_for_polynomials_the_scheme_represents(scheme, deg):
    N, T = 3, 1.7
    for shift in (0.0, 0.6):  # x(t) = p(t + shift): not only polynomials centred at the start
        cs = Polynomial(random_poly(deg, seed=deg))(Polynomial([shift, 1.0])).coef
        dq, dv = defects(scheme, N, T, cs)
        scale = max(1.0, np.max(np.abs(P.polyval(scheme.times(N, T), cs))))
        assert np.max(np.abs(dq)) < 1e-12 * scale
        assert np.max(np.abs(dv)) < 1e-12 * scale


@pytest.mark.parametrize("scheme,deg", EXACT_DEGREE, ids=IDS)
def test_defects_do_not_vanish_one_degree_higher(scheme, deg):
    """``t^(deg+1)`` is outside the scheme's polynomial space: its defects are of order h^(deg+2)."""
    N, T = 3, 1.7
    c = np.zeros(deg + 2)
    c[-1] = 1.0
    dq, _ = defects(scheme, N, T, c)
    assert np.max(np.abs(dq)) > 1e-6


def test_trapezoidal_defect_is_the_trapezoidal_rule():
    """Hand-computed: x = t^3 on one interval [0, h] gives h^3 - h (0 + 3 h^2) / 2 = -h^3 / 2."""
    h = 0.4
    dq, _ = defects(trapezoidal(), 1, h, np.array([0.0, 0.0, 0.0, 1.0]))
    assert dq == pytest.approx([-(h**3) / 2], abs=1e-15)


def test_hermite_simpson_defects_by_hand():
    """x = t^4 on one interval [0, h], xd = 4 t^3: Simpson's rule integrates the cubic xd exactly (defect 0);
    the Hermite midpoint residual is x_m - (x_0 + x_1)/2 - h/8 (xd_0 - xd_1) = h^4/16 - h^4/2 + h^4/2 = h^4/16."""
    h = 0.5
    dq, _ = defects(hermite_simpson(), 1, h, np.array([0.0, 0.0, 0.0, 0.0, 1.0]))
    assert dq == pytest.approx([0.0, h**4 / 16], abs=1e-15)


# ---- quadrature -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("scheme,deg", EXACT_DEGREE, ids=IDS)
@pytest.mark.parametrize("N", [1, 3])
def test_quadrature_exact_to_the_scheme_order(scheme, deg, N):
    """Composite weights on the unit horizon: sum to 1, integrate t^k exactly for k < order and not at
    k = order (trapezoidal 2, Simpson 4, Radau of degree d: 2d - 1)."""
    w = scheme.weights(N)
    t = scheme.times(N, 1.0)
    assert w.shape == t.shape
    assert w.sum() == pytest.approx(1.0, abs=1e-14)
    assert np.all(w >= -1e-15)
    for k in range(scheme.order):
        assert w @ t**k == pytest.approx(1.0 / (k + 1), abs=1e-13), k
    k = scheme.order
    assert abs(w @ t**k - 1.0 / (k + 1)) > 1e-11  # rounding is ~1e-16


def test_quadrature_scales_with_the_duration():
    """The planner multiplies the unit-horizon weights by T: int_0^T sin = 1 - cos T, to the scheme's order."""
    T = 2.0
    for s in (trapezoidal(), hermite_simpson(), radau(3)):
        e = []
        for N in (8, 16):
            t = s.times(N, T)
            e.append(abs(T * s.weights(N) @ np.sin(t) - (1 - math.cos(T))))
        assert math.log2(e[0] / e[1]) == pytest.approx(s.order, abs=0.3), (s.name, e)


# ---- registry -------------------------------------------------------------------------------------------
def test_make_scheme_by_name():
    assert set(SCHEMES) == {"trapezoidal", "hermite_simpson", "radau"}
    assert make_scheme("trapezoidal").name == "trapezoidal"
    assert make_scheme("hermite_simpson").name == "hermite_simpson"
    assert make_scheme("radau").name == "radau3"  # default degree
    assert make_scheme("radau", 5).m == 5
    with pytest.raises(ValueError, match="unknown scheme 'rk4'.*trapezoidal"):
        make_scheme("rk4")
