"""The exported interpolant (quintic Hermite between knots carrying q, qd, qdd) against closed forms."""

from __future__ import annotations

import numpy as np

from crabster_plan.motion.trajectory import quintic_rest_to_rest


def test_quintic_hermite_interpolant_reproduces_the_minimum_jerk_quintic_from_any_knots():
    """A quintic polynomial is reproduced exactly by its quintic Hermite interpolant, whatever the knots: the
    comparison's baseline can carry as few knots as the plans it is compared with (closed form
    q0 + (q1 - q0) (10 s^3 - 15 s^4 + 6 s^5), s = t / T)."""
    q0, q1, T = np.array([0.3, -1.2, 0.5]), np.array([-0.4, 0.8, 1.1]), 1.7
    t = np.linspace(0.0, T, 1001)
    s = t / T
    dq = (q1 - q0)[:, None]
    q = q0[:, None] + dq * (10 * s**3 - 15 * s**4 + 6 * s**5)
    qd = dq * (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    qdd = dq * (60 * s - 180 * s**2 + 120 * s**3) / T**2
    for knots in (2, 3, 17, 801):
        qs, qds, qdds = quintic_rest_to_rest(q0, q1, T, knots, ("a", "b", "c")).sample(t)
        np.testing.assert_allclose(qs, q, rtol=0, atol=1e-13)
        np.testing.assert_allclose(qds, qd, rtol=0, atol=1e-10)  # roundoff / h at 801 knots
        np.testing.assert_allclose(qdds, qdd, rtol=0, atol=1e-8)
