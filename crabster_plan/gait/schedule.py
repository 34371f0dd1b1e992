"""Contact schedules of periodic gaits: which feet are on the seabed when (duty factors and phase offsets).

A leg with duty factor ``beta`` and phase offset ``phi`` (fractions of the cycle period ``T``) is in stance for
``((t / T - phi) mod 1) < beta`` (touchdown at ``t = phi T``) and in swing for the rest of the cycle.

Named patterns assign ``beta`` and ``phi`` from the legs' places on the body (front to back by the hip's x,
left or right by the sign of the hip's y), so that they apply to any robot with legs in pairs:

=========  ===================================================================================================
``tripod``  ``beta = 1/2``; front and rear legs of one side and the middle leg of the other side together
            (alternating tripods; on 4 legs: the diagonal pairs, a trot)
``ripple``  ``beta = 2/3``; on each side a wave from back to front, the right side half a cycle after the left
``wave``    ``beta = 1 - 1/L`` (L legs); one leg in swing at a time, from the rear to the front on the left side,
            then on the right side
=========  ===================================================================================================
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PATTERNS = ("tripod", "ripple", "wave")


@dataclass(frozen=True)
class LegPhase:
    """One leg's share of the cycle: ``duty`` (0, 1) the stance fraction and ``phase`` [0, 1) its touchdown."""

    duty: float
    phase: float

    def in_stance(self, s) -> np.ndarray:
        """Boolean: is the foot on the seabed at cycle fraction(s) ``s`` (stance closed at both ends, so that the
        touchdown and the lift-off instants carry a contact force)."""
        u = np.mod(np.asarray(s, float) - self.phase + 1e-12, 1.0) - 1e-12
        return u <= self.duty + 1e-12


def leg_places(bases_xy: list[tuple[float, float]]) -> tuple[list[int], list[int]]:
    """The left (hip y > 0) and right legs, each ordered from the rear to the front (hip x ascending)."""
    idx = range(len(bases_xy))
    left = sorted((i for i in idx if bases_xy[i][1] > 0), key=lambda i: bases_xy[i][0])
    right = sorted((i for i in idx if bases_xy[i][1] <= 0), key=lambda i: bases_xy[i][0])
    return left, right


def pattern_phases(pattern: str, bases_xy: list[tuple[float, float]]) -> list[LegPhase]:
    """Duty factors and phase offsets of a named pattern (module docstring) for legs with hips at ``bases_xy``
    [m, body frame]."""
    if pattern not in PATTERNS:
        raise ValueError(f"unknown gait pattern {pattern!r}; expected one of {', '.join(PATTERNS)}")
    L = len(bases_xy)
    left, right = leg_places(bases_xy)
    out: list[LegPhase | None] = [None] * L
    if pattern == "tripod":
        # rear-to-front index along each side; alternate along the side, and the two sides in anti-phase
        for side, offset in ((left, 0.0), (right, 0.5)):
            for k, i in enumerate(side):
                out[i] = LegPhase(0.5, (offset + 0.5 * (k % 2)) % 1.0)
    elif pattern == "ripple":
        for side, offset in ((left, 0.0), (right, 0.5)):
            n = len(side)
            for k, i in enumerate(side):
                out[i] = LegPhase(2.0 / 3.0, (offset + k / n) % 1.0)
    else:
        order = left + right
        for k, i in enumerate(order):
            out[i] = LegPhase(1.0 - 1.0 / L, k / L)
    return [p for p in out if p is not None]


def stance_table(phases: list[LegPhase], s: np.ndarray) -> np.ndarray:
    """(L, len(s)) booleans: leg l on the seabed at cycle fraction s."""
    return np.array([p.in_stance(s) for p in phases], dtype=bool).reshape(len(phases), -1)


def touchdown_index(phase: LegPhase, s: np.ndarray) -> int:
    """Index in ``s`` (cycle fractions of the collocation points, s[0] = 0, s[-1] = 1) where the leg's stance
    begins, in 1 .. len(s) - 1 (a touchdown at s = 0 is the next cycle's touchdown at s = 1)."""
    k = int(np.argmin(np.abs(s - phase.phase)))
    return k if k > 0 else len(s) - 1


def check_grid(phases: list[LegPhase], intervals: int, tol: float = 1e-9) -> list[tuple[int, str]]:
    """Legs whose touchdown or lift-off does not fall on an interval boundary of ``intervals`` equal intervals:
    ``(leg index, which)``; the contact switches must sit on the grid for the stance rows to be exact."""
    bad = []
    for i, p in enumerate(phases):
        for which, s in (("touchdown", p.phase), ("lift-off", (p.phase + p.duty) % 1.0)):
            k = s * intervals
            if abs(k - round(k)) > tol:
                bad.append((i, which))
    return bad


def grid_step(phases: list[LegPhase], limit: int) -> int | None:
    """The fewest equal intervals (at most ``limit``) that put every touchdown and lift-off on an interval
    boundary, or None; the counts that do are exactly its multiples (if ``s N1`` and ``s N2`` are whole, so is
    ``s gcd(N1, N2)``)."""
    return next((n for n in range(1, limit + 1) if not check_grid(phases, n)), None)


def least_support(phases: list[LegPhase]) -> tuple[int, float]:
    """``(fewest feet on the seabed, a cycle fraction where that happens)``, exact: the stance set changes only
    at the touchdowns and lift-offs and is closed at both ends, so its fewest feet are found at the midpoints
    between consecutive switches."""
    switches = sorted({0.0, *(p.phase % 1.0 for p in phases), *((p.phase + p.duty) % 1.0 for p in phases)})
    ends = np.array([*switches, switches[0] + 1.0])
    mid = 0.5 * (ends[:-1] + ends[1:]) % 1.0
    count = stance_table(phases, mid).sum(axis=0)
    k = int(np.argmin(count))
    return int(count[k]), float(mid[k])


def normal_force_floor(phase: LegPhase, s, intervals: int) -> np.ndarray:
    """The least normal force of a stance foot at cycle fractions ``s``, as a fraction of ``f_min``: 0 at its
    touchdown and lift-off, rising linearly to 1 over the first and last of the ``intervals`` equal intervals of
    its stance, 1 in between (0 in swing). A foot's force is continuous: it cannot carry ``f_min`` the instant it
    lands, nor the instant before it lifts; with a duty factor of 1/2 (the tripod) the handover instant then has
    no support, which the body's dynamics must ride through."""
    s = np.asarray(s, float)
    u = np.mod(s - phase.phase + 1e-12, 1.0) - 1e-12
    on = phase.in_stance(s)
    d = np.minimum(u, phase.duty - u) * intervals  # intervals from the nearer switch
    d = np.where(d < 1e-9, 0.0, d)  # the switch itself, whatever the rounding of s
    return np.where(on, np.clip(d, 0.0, 1.0), 0.0)
