"""Transcription schemes for direct collocation, chosen by name (:data:`SCHEMES`).

Each scheme places the decision variables ``q, qd, qdd`` at points inside each of the N intervals and ties
them together with *defects* that are linear in the variables:

    sum_j alpha[r, j] q_{k,j} - h sum_j beta[r, j] qd_{k,j} = 0       (and the same for qd with qdd)

where ``j`` runs over the interval's points including the next interval's first point (the knot they share).
The dynamics are implicit: ``tau = inverse_dynamics(q, qd, qdd)`` at every point, so no ``M^-1`` appears.
A scheme also gives quadrature weights for integral objectives. Schemes:

``trapezoidal``      points {0}; defects by the trapezoidal rule; order 2
``hermite_simpson``  points {0, 1/2}; Simpson's rule and the Hermite midpoint condition (separated form);
                     order 4
``radau``            points {0} and the Legendre-Gauss-Radau roots tau_1..tau_d (tau_d = 1 is the next
                     knot); ``q`` and ``qd`` are Lagrange polynomials of degree d; order 2d - 1
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.polynomial import legendre
from numpy.polynomial import polynomial as P


def radau_roots(degree: int) -> np.ndarray:
    """The d Legendre-Gauss-Radau points on (0, 1], right end included: roots of ``P_{d-1} - P_d`` mapped
    from [-1, 1] with the flip that puts the fixed end at +1."""
    if degree < 1:
        raise ValueError("collocation degree must be >= 1")
    if degree == 1:
        return np.array([1.0])
    c = np.zeros(degree + 1)
    c[degree - 1], c[degree] = 1.0, -1.0  # P_{d-1} - P_d, vanishes at x = 1? no: at x = -1 after sign
    x = np.sort(np.real(legendre.legroots(c)))
    # P_{d-1}(x) - P_d(x) has a root at x = 1; the reflected set (-x) contains -1. Map 1 -> 1 directly.
    t = (x + 1) / 2
    return np.sort(t)


@lru_cache(maxsize=32)
def lagrange_coefficients(points: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For the Lagrange basis ``l_j`` on ``points`` (in [0, 1]):

    - ``C[j, r] = l_j'(points[r])`` (differentiation: ``p'(t_r) = sum_j C[j, r] p(t_j)`` for any polynomial p
      of degree < len(points));
    - ``D[j] = l_j(1)`` (value at the interval end);
    - ``B[j] = int_0^1 l_j`` (quadrature weights, exact for degree < len(points)).
    """
    t = np.asarray(points, float)
    m = len(t)
    C = np.zeros((m, m))
    D = np.zeros(m)
    B = np.zeros(m)
    for j in range(m):
        coeff = np.array([1.0])
        for r in range(m):
            if r != j:
                coeff = P.polymul(coeff, np.array([-t[r], 1.0]) / (t[j] - t[r]))
        D[j] = P.polyval(1.0, coeff)
        C[j, :] = P.polyval(t, P.polyder(coeff))
        integ = P.polyint(coeff)
        B[j] = P.polyval(1.0, integ) - P.polyval(0.0, integ)
    return C, D, B


@dataclass(frozen=True)
class Scheme:
    """A transcription: ``tau`` (local times of the m points an interval owns, starting at 0), and for the
    interval's m + 1 points (the owned ones and the next knot) the defect matrices ``alpha``, ``beta``
    (r x (m+1)) and the quadrature weights ``w`` (m+1,), all per unit interval length."""

    name: str
    tau: tuple[float, ...]
    alpha: np.ndarray
    beta: np.ndarray
    w: np.ndarray
    order: int

    @property
    def m(self) -> int:
        return len(self.tau)

    def times(self, n_intervals: int, duration: float = 1.0) -> np.ndarray:
        """Times [s] of all N m + 1 points."""
        h = duration / n_intervals
        ts = [(k + tj) * h for k in range(n_intervals) for tj in self.tau]
        return np.array([*ts, duration])

    def knot_index(self, k: int) -> int:
        return k * self.m

    def weights(self, n_intervals: int) -> np.ndarray:
        """Quadrature weights of all points for a unit-length horizon (multiply by the duration)."""
        w = np.zeros(n_intervals * self.m + 1)
        for k in range(n_intervals):
            w[k * self.m:(k + 1) * self.m + 1] += self.w / n_intervals
        return w

    def defect_matrices(self, n_intervals: int) -> tuple[np.ndarray, np.ndarray]:
        """``(A, Bm)`` with shape (points, N r) so that the defects of a row signal x with derivative xd are
        ``x @ A - h * xd @ Bm`` (h the interval length)."""
        npts = n_intervals * self.m + 1
        r = self.alpha.shape[0]
        A = np.zeros((npts, n_intervals * r))
        Bm = np.zeros((npts, n_intervals * r))
        for k in range(n_intervals):
            rows = slice(k * self.m, k * self.m + self.m + 1)
            A[rows, k * r:(k + 1) * r] = self.alpha.T
            Bm[rows, k * r:(k + 1) * r] = self.beta.T
        return A, Bm


def trapezoidal() -> Scheme:
    return Scheme("trapezoidal", (0.0,), np.array([[-1.0, 1.0]]), np.array([[0.5, 0.5]]), np.array([0.5, 0.5]), 2)


def hermite_simpson() -> Scheme:
    alpha = np.array([[-1.0, 0.0, 1.0],     # Simpson: x1 - x0 = h/6 (f0 + 4 fm + f1)
                      [-0.5, 1.0, -0.5]])   # Hermite midpoint: xm = (x0 + x1)/2 + h/8 (f0 - f1)
    beta = np.array([[1 / 6, 4 / 6, 1 / 6],
                     [1 / 8, 0.0, -1 / 8]])
    return Scheme("hermite_simpson", (0.0, 0.5), alpha, beta, np.array([1 / 6, 4 / 6, 1 / 6]), 4)


def radau(degree: int = 3) -> Scheme:
    roots = radau_roots(degree)
    pts = (0.0, *roots.tolist())
    C, _D, B = lagrange_coefficients(pts)
    alpha = C[:, 1:].T  # r = 1..d: p'(tau_r) = sum_j C[j, r] p_j
    beta = np.zeros((degree, degree + 1))
    beta[np.arange(degree), np.arange(1, degree + 1)] = 1.0
    # Radau quadrature uses the collocation points only; B[0] is 0 to rounding for the LGR nodes.
    w = np.zeros(degree + 1)
    w[1:] = _radau_weights(roots)
    return Scheme(f"radau{degree}", pts[:-1], alpha, beta, w, 2 * degree - 1)


def _radau_weights(roots: np.ndarray) -> np.ndarray:
    """Weights of the quadrature on (0, 1] with nodes ``roots`` exact for degree <= 2d - 2."""
    d = len(roots)
    V = np.vander(roots, d, increasing=True).T  # moments: sum_j w_j t_j^k = 1/(k+1)
    return np.linalg.solve(V, 1.0 / np.arange(1, d + 1))


SCHEMES = {"trapezoidal": lambda degree=None: trapezoidal(),
           "hermite_simpson": lambda degree=None: hermite_simpson(),
           "radau": lambda degree=3: radau(3 if degree is None else degree)}


def make_scheme(name: str, degree: int | None = None) -> Scheme:
    if name not in SCHEMES:
        raise ValueError(f"unknown scheme {name!r}; expected one of {', '.join(SCHEMES)}")
    return SCHEMES[name](degree)
