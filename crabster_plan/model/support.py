"""The support polygon of feet on a flat seabed: convex hull and signed margins (shared by standing and walking).

Points are (2 x K) arrays of world x-y coordinates [m]; a polygon is counter-clockwise.
"""

from __future__ import annotations

import numpy as np


def edge_distances(points_xy: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Signed distances [m] of ``c`` from the lines through consecutive ``points_xy`` (2 x K, in cyclic
    counter-clockwise order): positive on the inner (left) side."""
    P = np.asarray(points_xy, float)
    a, b = P, np.roll(P, -1, axis=1)
    e = b - a
    cr = e[0] * (c[1] - a[1]) - e[1] * (c[0] - a[0])
    return cr / np.linalg.norm(e, axis=0)


def is_convex_ccw(points_xy: np.ndarray, tol: float = 1e-9) -> bool:
    """The polygon through ``points_xy`` (2 x K) in this order is convex and counter-clockwise."""
    P = np.asarray(points_xy, float)
    e = np.roll(P, -1, axis=1) - P
    en = np.roll(e, -1, axis=1)
    return bool(np.all(e[0] * en[1] - e[1] * en[0] > tol))


def polygon_margin(hull_xy: np.ndarray, c: np.ndarray) -> float:
    """Signed distance [m] from ``c`` to the boundary of the convex polygon ``hull_xy`` (2 x K, ccw); > 0 inside."""
    d = edge_distances(hull_xy, c)
    if np.all(d >= 0):
        return float(d.min())
    P = np.asarray(hull_xy, float)
    best = np.inf
    for a, b in zip(P.T, np.roll(P, -1, axis=1).T, strict=True):
        t = np.clip(np.dot(c - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
        best = min(best, float(np.linalg.norm(c - (a + t * (b - a)))))
    return -best


def convex_hull(points_xy: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (2 x K) of ``points_xy`` (2 x N), Andrew's monotone chain."""
    pts = sorted(map(tuple, np.asarray(points_xy, float).T))

    def half(seq):
        out: list = []
        for p in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])) <= 1e-12:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1]).T
