"""The largest admissible value of a scalar by bisection: the strongest current a stance or a gait withstands,
the fastest time scaling of a cycle."""

from __future__ import annotations

from collections.abc import Callable


def largest_admissible(holds: Callable[[float], tuple[bool, str]], lo: float, hi: float, tol: float,
                       step: Callable[[float, bool, str], None] | None = None) -> tuple[float, str]:
    """The largest ``x`` in ``[lo, hi]`` (to ``tol``) with ``holds(x)`` true, ``holds(lo)`` taken as true, by
    bisection; ``holds(x) -> (ok, why)``. Returns ``(x, why)`` with ``why`` the reason of the nearest failure
    above ``x`` ("" when ``hi`` holds). ``step(x, ok, why)`` is told of every trial, ``hi`` first (progress)."""
    ok, why = holds(hi)
    if step is not None:
        step(hi, ok, why)
    if ok:
        return hi, ""
    limit = why
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        ok, why = holds(mid)
        if step is not None:
            step(mid, ok, why)
        if ok:
            lo = mid
        else:
            hi, limit = mid, why
    return lo, limit
