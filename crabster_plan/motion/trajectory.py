"""A joint trajectory: knots with positions, rates and accelerations, and a C2 quintic-Hermite interpolant.

Between consecutive knots the interpolant is the unique quintic matching ``q, qd, qdd`` at both ends, so
the trajectory that is verified, exported and sent to a controller is one well-defined function of time,
exact at the collocation points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from crabster_plan.model.quintic import quintic_basis


@dataclass(frozen=True)
class Trajectory:
    """``t`` (K,) [s], ``q``, ``qd``, ``qdd`` (n x K) [rad or m, /s, /s^2], joint names."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    joint_names: tuple[str, ...]

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    def sample(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``q, qd, qdd`` (n x len(times)) at ``times`` [s] (clipped to the knot range)."""
        t = np.clip(np.asarray(times, float), self.t[0], self.t[-1])
        k = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.t.size - 2)
        h = self.t[k + 1] - self.t[k]
        s = (t - self.t[k]) / h
        p0, v0, a0 = self.q[:, k], self.qd[:, k] * h, self.qdd[:, k] * h * h
        p1, v1, a1 = self.q[:, k + 1], self.qd[:, k + 1] * h, self.qdd[:, k + 1] * h * h
        H, dH, ddH = quintic_basis(s)
        coef = (p0, v0, a0, p1, v1, a1)
        q = sum(c * b for c, b in zip(coef, H, strict=True))
        qd = sum(c * b for c, b in zip(coef, dH, strict=True)) / h
        qdd = sum(c * b for c, b in zip(coef, ddH, strict=True)) / (h * h)
        return q, qd, qdd

    def resample(self, dt: float) -> Trajectory:
        """The trajectory sampled every ``dt`` [s] (the last sample at the end time)."""
        n = int(np.floor(self.duration / dt + 1e-9))
        times = self.t[0] + dt * np.arange(n + 1)
        if times[-1] < self.t[-1] - 1e-12:
            times = np.append(times, self.t[-1])
        q, qd, qdd = self.sample(times)
        return Trajectory(times, q, qd, qdd, self.joint_names)


def _min_jerk(q0, q1, s):
    """Rest-to-rest quintic ``q0 -> q1`` at ``s`` in [0, 1]: position, d/ds and d2/ds2."""
    p = 10 * s**3 - 15 * s**4 + 6 * s**5
    v = 30 * s**2 - 60 * s**3 + 30 * s**4
    a = 60 * s - 180 * s**2 + 120 * s**3
    d = (np.asarray(q1) - np.asarray(q0))[:, None]
    return np.asarray(q0)[:, None] + d * p, d * v, d * a


def quintic_guess(waypoints: list[tuple[float, np.ndarray]], t: np.ndarray):
    """Minimum-jerk segments between successive ``(time [s], q)`` waypoints, sampled at ``t``: q, qd, qdd."""
    n = waypoints[0][1].size
    Q, V, A = np.zeros((n, t.size)), np.zeros((n, t.size)), np.zeros((n, t.size))
    for (ta, qa), (tb, qb) in zip(waypoints, waypoints[1:], strict=False):
        sel = (t >= ta - 1e-12) & (t <= tb + 1e-12)
        q, v, a = _min_jerk(qa, qb, (t[sel] - ta) / (tb - ta))
        Q[:, sel], V[:, sel], A[:, sel] = q, v / (tb - ta), a / (tb - ta) ** 2
    return Q, V, A


def quintic_rest_to_rest(q0: np.ndarray, q1: np.ndarray, duration: float, samples: int,
                         names: tuple[str, ...]) -> Trajectory:
    """The naive baseline: minimum-jerk joint interpolation ``q0 -> q1`` in ``duration`` [s], rest to rest."""
    t = np.linspace(0.0, duration, samples)
    q, qd, qdd = quintic_guess([(0.0, np.asarray(q0, float)), (duration, np.asarray(q1, float))], t)
    return Trajectory(t, q, qd, qdd, names)


def period_mean(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Mean over one period of samples ``y`` (... x K) on the uniform periodic grid ``t`` [s]: the trapezoidal
    rule (exact for a trigonometric polynomial of degree below K - 1 sampled over the period)."""
    return np.trapezoid(y, t, axis=-1) / (t[-1] - t[0])
