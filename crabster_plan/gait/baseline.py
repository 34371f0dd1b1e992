"""The textbook gait: the baseline an optimised gait is judged against, and the NLP's initial guess.

The body walks at a constant height and speed, level, along the heading; each foot's stance place is its
nominal place (:func:`~crabster_plan.model.points.nominal_foot`, ``reach`` out from the hip) shifted along the
heading so that the stance stroke is centred on it; a swing foot moves on a cycloid from one stance place to the
next (zero speed and acceleration at lift-off and touchdown, apex ``clearance / 0.75`` so that the middle third
of the swing clears ``clearance``); the joints follow by inverse kinematics (the posture nearest the previous
one) and a periodic spline gives their rates; the foot forces are the least-squares distribution that balances
the body (:meth:`~crabster_plan.gait.evaluate.ExactGait.balance_forces`), moved into the friction cones where
they leave them and the motion allows it (:meth:`~crabster_plan.gait.evaluate.ExactGait.admissible_forces`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from crabster_plan.gait.problem import GaitProblem
from crabster_plan.gait.schedule import LegPhase, stance_table
from crabster_plan.io.errors import InputError
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.points import nominal_foot, solve_foot_ik

APEX_FACTOR = 1.0 / 0.75 * 1.02  # the cycloid's lowest point in the swing's middle third is 0.75 of its apex


@dataclass(frozen=True)
class GaitMotion:
    """One cycle sampled at ``t`` (K,) [s]: ``body`` (18, K) pose, rate, acceleration [world]; per leg ``q, qd,
    qdd`` (n, K); ``feet`` (3, L, K) the foot targets [m, world]; ``stance`` (L, K); ``stride`` [m]."""

    t: np.ndarray
    body: np.ndarray
    q: dict
    qd: dict
    qdd: dict
    feet: np.ndarray
    stance: np.ndarray
    stride: float


def foot_paths(problem: GaitProblem, phases: list[LegPhase], s: np.ndarray, stride: float) -> np.ndarray:
    """(3, L, K) [m, world] the feet on their stance places and cycloid swings at cycle fractions ``s``, for a
    body at ``stride * s`` along the heading and ``body_height`` above the seabed."""
    d = problem.direction
    L = len(problem.legs)
    out = np.zeros((3, L, s.size))
    apex = problem.clearance * APEX_FACTOR
    for i, (leg, ph) in enumerate(zip(problem.legs, phases, strict=True)):
        c = nominal_foot(leg, problem.body_height, problem.reach)
        c = np.array([c[0], c[1], 0.0])  # on the seabed, world (the body starts above the world origin)
        u = np.mod(s - ph.phase + 1e-12, 1.0) - 1e-12
        td = s - u  # cycle fraction of this step's touchdown (negative: the previous cycle's)
        stance = u <= ph.duty + 1e-12
        place = c[:, None] + np.outer(d, stride * (td + ph.duty / 2))
        xi = np.clip((u - ph.duty) / (1 - ph.duty), 0.0, 1.0)
        cyc = xi - np.sin(2 * math.pi * xi) / (2 * math.pi)
        swing = place + np.outer(d, stride * cyc)
        swing[2] = apex * 0.5 * (1 - np.cos(2 * math.pi * xi))
        out[:, i, :] = np.where(stance, place, swing)
    return out


def textbook_motion(problem: GaitProblem, phases: list[LegPhase], t: np.ndarray, period: float,
                    stride: float) -> GaitMotion:
    """The textbook gait (module docstring) with the contact ``phases`` at times ``t`` (K,) [s] over one
    ``period`` (``t[0] = 0``, ``t[-1] = period``)."""
    p = problem
    s = t / period
    feet = foot_paths(p, phases, s, stride)
    d = p.direction
    K = t.size
    body = np.zeros((18, K))
    body[0:3] = np.outer(d, stride * s) + np.array([0.0, 0.0, p.body_height])[:, None]
    body[6:9] = (d * stride / period)[:, None]
    # a fine periodic grid for the joints, so that the spline's rates do not depend on how t is spaced
    M = 240
    tf = np.linspace(0.0, period, M + 1)
    feet_f = foot_paths(p, phases, tf / period, stride)
    q, qd, qdd = {}, {}, {}
    for i, leg in enumerate(p.legs):
        model = LegModel(p.robot, leg)
        lo, hi = p.q_bounds[leg.name]
        q_prev = np.zeros(leg.dof)
        Q = np.zeros((leg.dof, M + 1))
        for k in range(M + 1):
            target = feet_f[:, i, k] - (np.outer(d, stride * tf[k:k + 1] / period)[:, 0]
                                        + np.array([0.0, 0.0, p.body_height]))
            res = solve_foot_ik(model, target, q_prev, lo, hi)
            if res.q is None:
                raise InputError(p.file, "nominal.reach_m", f"a textbook gait the leg {leg.name} can follow: its "
                                 f"foot cannot reach ({', '.join(f'{v:.3f}' for v in target)}) m from the body at "
                                 f"t = {tf[k]:.2f} s ({res.message}); change nominal.reach_m, body.height_m or the "
                                 f"stride")
            Q[:, k] = q_prev = res.q
        Q[:, -1] = Q[:, 0]  # the same posture one cycle on (the IK's path closes; force it to the last bit)
        sp = CubicSpline(tf, Q, axis=1, bc_type="periodic")
        q[leg.name], qd[leg.name], qdd[leg.name] = sp(t), sp(t, 1), sp(t, 2)
    return GaitMotion(t, body, q, qd, qdd, feet, stance_table(phases, s), stride)
