"""Section coefficient models C_D(sigma), C_L(sigma) (MODEL.md §2, §4).

The angle of attack enters through ``cos sigma`` and ``sin sigma`` only, which the strip code computes
from the normal velocity without ``atan2``; this keeps every model smooth for IPOPT. ``sigma`` is the signed
angle about the segment axis ``e`` from the major axis ``m`` to ``v_n`` (MODEL.md §4): ``sigma = 90 deg`` is
broadside, ``sigma = 0`` edge-on.

Tables are interpolated by a trigonometric series with the table's period: smooth, periodic, and exact at
the nodes when they are equally spaced over one period (otherwise a least-squares fit with fewer harmonics
than nodes).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from crabster_plan.model.robot import Coefficient


@lru_cache(maxsize=256)
def fourier_series(coef: Coefficient) -> tuple[int, tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
    """Trigonometric fit ``C(s) = c0 + sum_k a_k cos(k w s) + b_k sin(k w s)``, ``w = 2 pi / period``.

    Returns ``(harmonic multiplier p = 2 pi / period, c, a, b)`` with ``p`` an integer so that
    ``cos(k w s)`` is ``cos(k p sigma)``. N nodes get N coefficients (harmonics up to N/2), so equally
    spaced nodes are interpolated exactly; unequally spaced ones are solved in the least-squares sense.
    """
    p = round(2 * math.pi / coef.period)
    s = np.asarray(coef.sigma)
    y = np.asarray(coef.values)
    N = len(s)
    K = (N - 1) // 2
    cols = [np.ones_like(s)]
    for k in range(1, K + 1):
        cols += [np.cos(k * p * s), np.sin(k * p * s)]
    # An even count needs the Nyquist cosine too, or equally spaced nodes are fitted, not interpolated.
    nyquist = N % 2 == 0
    if nyquist:
        cols.append(np.cos(N // 2 * p * s))
    A = np.column_stack(cols)
    sol, *_ = np.linalg.lstsq(A, y, rcond=None)
    a = [float(v) for v in sol[1:2 * K + 1:2]]
    b = [float(v) for v in sol[2:2 * K + 1:2]]
    if nyquist:
        a.append(float(sol[-1]))
        b.append(0.0)
    return p, (float(sol[0]),), tuple(a), tuple(b)


def _multiple_angles(c, s, kmax: int) -> list[tuple]:
    """``(cos k sigma, sin k sigma)`` for k = 0..kmax from ``cos sigma, sin sigma`` by complex powers."""
    out = [(1.0, 0.0)]
    ck, sk = 1.0, 0.0
    for _ in range(kmax):
        ck, sk = ck * c - sk * s, sk * c + ck * s
        out.append((ck, sk))
    return out


def coefficient(coef: Coefficient, c, s, kind: str):
    """Evaluate a drag (``kind='drag'``), lift (``kind='lift'``) or centre-of-pressure moment (``kind='moment'``)
    coefficient at ``cos sigma = c``, ``sin sigma = s`` (numbers or CasADi expressions)."""
    if coef.model == "constant":
        return coef.value
    if coef.model == "flat_plate":
        # Thin plate: normal-force coefficient C_N resolved along and across v_n; its moment about mid-chord with
        # the centre of pressure c/4 cos(sigma) ahead of it (quarter chord edge-on, mid-chord broadside).
        if kind == "moment":
            return 0.25 * coef.value * s * c
        return coef.value * s * s if kind == "drag" else coef.value * s * c
    p, c0, a, b = fourier_series(coef)
    mult = _multiple_angles(c, s, p * len(a))
    val = c0[0]
    for k in range(1, len(a) + 1):
        ck, sk = mult[k * p]
        val = val + a[k - 1] * ck + b[k - 1] * sk
    return val
