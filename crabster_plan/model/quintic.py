"""The quintic-Hermite basis of the one interpolant every layer evaluates between knots.

Between consecutive knots the exported trajectory (:class:`crabster_plan.motion.trajectory.Trajectory`) is the
unique quintic matching ``q, qd, qdd`` at both ends; the NLPs bound that same interpolant between their points
(:func:`crabster_plan.ocp.nlp.step_samples`). One basis, so that what the NLP bounds is what is exported.
"""

from __future__ import annotations


def quintic_basis(s):
    """The basis on ``s`` in [0, 1] (a number or an array) and its first two derivatives in ``s``: three lists of
    six, the weights of ``(p0, v0 h, a0 h^2, p1, v1 h, a1 h^2)`` for a step of length ``h``."""
    s2, s3, s4, s5 = s * s, s**3, s**4, s**5
    H = [1 - 10 * s3 + 15 * s4 - 6 * s5, s - 6 * s3 + 8 * s4 - 3 * s5, 0.5 * (s2 - 3 * s3 + 3 * s4 - s5),
         10 * s3 - 15 * s4 + 6 * s5, -4 * s3 + 7 * s4 - 3 * s5, 0.5 * (s3 - 2 * s4 + s5)]
    dH = [-30 * s2 + 60 * s3 - 30 * s4, 1 - 18 * s2 + 32 * s3 - 15 * s4, 0.5 * (2 * s - 9 * s2 + 12 * s3 - 5 * s4),
          30 * s2 - 60 * s3 + 30 * s4, -12 * s2 + 28 * s3 - 15 * s4, 0.5 * (3 * s2 - 8 * s3 + 5 * s4)]
    ddH = [-60 * s + 180 * s2 - 120 * s3, -36 * s + 96 * s2 - 60 * s3, 0.5 * (2 - 18 * s + 36 * s2 - 20 * s3),
           60 * s - 180 * s2 + 120 * s3, -24 * s + 84 * s2 - 60 * s3, 0.5 * (6 * s - 24 * s2 + 20 * s3)]
    return H, dH, ddH
