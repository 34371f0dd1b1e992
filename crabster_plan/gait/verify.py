"""Verification of a gait with the exact model on a fine grid: what makes an exported gait valid.

Judged on the :class:`~crabster_plan.gait.evaluation.GaitEvaluation` of the collocation solution's interpolant
(quintic Hermite in the body's pose and the joints, the foot forces linear between the points):

- **body balance**: the Newton-Euler residual within ``balance_tol`` of the robot's weight in water (force) and
  of that weight times 1 m (moment), with the foot forces that balance the interpolated motion (the
  collocation's forces, interpolated, and their least correction: the forces jump at the contact switches where
  the motion is smooth), and those forces admissible (below);
- **stance feet fixed**: each stance foot within ``slip_tol`` [m] of its touchdown place, on the seabed;
- **contact forces**: unilateral (``f_z >= 0``), ``f_z >= f_min`` to 1 % of it (the least ramped from zero over
  the first and last interval of a stance) and friction usage ``<= 1 + limit_tol``;
- **tip-over margin** ``>= 0``: the centre of pressure inside the polygon of the loaded feet (instants where no
  foot carries load, the handover of a tripod with its force ramps, are reported as ``unsupported_s``);
- **clearance**: every leg point but the foot above the seabed by ``leg_clearance - slip_tol``, a swing foot
  above ``-slip_tol``;
- **limits**: joint positions, speeds, torques and the torque-speed envelope within ``limit_tol`` (relative);
- **periodicity**: the state at ``T`` equals that at 0 (but the stride) to ``1e-6``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from crabster_plan.gait.evaluation import GaitEvaluation
from crabster_plan.gait.problem import GaitProblem

SLIP_TOL = 5e-3  # [m] a stance foot's drift from its place between the collocation points
BALANCE_TOL = 0.02  # of the weight in water: the interpolant's and the exact model's share of the residual
FLOOR_TOL = 0.01  # of f_min: how far a stance foot's normal force may fall below its least (ramped) value


@dataclass(frozen=True)
class GaitVerification:
    """``passed``, the ``reasons`` it fails and the ``figures`` it measured (JSON-ready numbers)."""

    passed: bool
    reasons: tuple[str, ...]
    figures: dict = field(default_factory=dict)


def verify_gait(problem: GaitProblem, ev: GaitEvaluation, weight_in_water: float, limit_tol: float | None = None,
                slip_tol: float = SLIP_TOL, balance_tol: float = BALANCE_TOL,
                force_correction: float | None = None, force_floor: np.ndarray | None = None) -> GaitVerification:
    """Check ``ev`` against the problem's constraints (module docstring); ``force_correction`` [N] (reported) is
    how far the foot forces of ``ev`` are from the collocation's, interpolated; ``force_floor`` (L, K) the least
    normal force as a fraction of ``f_min`` (:func:`~crabster_plan.gait.schedule.normal_force_floor`; None: 1)."""
    p = problem
    tol = p.limit_tol if limit_tol is None else limit_tol
    W = max(abs(weight_in_water), 1.0)
    reasons: list[str] = []
    fig: dict = {}
    res_F = float(np.max(np.linalg.norm(ev.body_residual[0:3], axis=0)))
    res_M = float(np.max(np.linalg.norm(ev.body_residual[3:6], axis=0)))
    fig["body_residual_force_N"], fig["body_residual_moment_N_m"] = res_F, res_M
    fig["weight_in_water_N"] = W
    if force_correction is not None:
        fig["foot_force_correction_N"] = force_correction
    if res_F > balance_tol * W or res_M > balance_tol * W * 1.0:
        reasons.append(f"the body's balance is off by {res_F:.3g} N / {res_M:.3g} N m (tolerance "
                       f"{balance_tol * W:.3g})")
    slip, lift = 0.0, 0.0
    for i, leg in enumerate(p.legs):
        st = ev.stance[i]
        if not st.any():
            continue
        # each stance run: the feet's drift from the run's first sample
        runs = _runs(st)
        for a, b in runs:
            P = ev.feet[:, i, a:b]
            slip = max(slip, float(np.max(np.linalg.norm(P[0:2] - P[0:2, :1], axis=0))))
            lift = max(lift, float(np.max(np.abs(P[2]))))
        del leg
    fig["stance_slip_m"], fig["stance_lift_m"] = slip, lift
    if slip > slip_tol or lift > slip_tol:
        reasons.append(f"a stance foot moves {max(slip, lift) * 1000:.3g} mm (tolerance {slip_tol * 1000:g} mm)")
    floor = p.min_normal_force * (np.ones_like(ev.normal_force) if force_floor is None else force_floor)
    # f_min is a design margin (the physics is f_z >= 0): its ramps are judged to FLOOR_TOL of it
    short = np.where(ev.stance, floor - FLOOR_TOL * p.min_normal_force - ev.normal_force, -np.inf)
    fz = np.where(ev.stance & (floor >= p.min_normal_force), ev.normal_force, np.inf)
    fig["min_normal_force_N"] = float(fz.min())
    if short.max() > 0 or np.any(ev.normal_force[ev.stance] < 0):
        reasons.append(f"a stance foot's normal force falls {short.max():.3g} N below its least "
                       f"({p.min_normal_force:g} N, ramped over the first and last interval of a stance)")
    use = float(np.max(np.where(ev.stance, ev.friction_usage, 0.0)))
    fig["max_friction_usage"] = use
    if use > 1 + tol:
        reasons.append(f"a stance foot would slide: friction usage {use:.3g} > 1")
    loaded = np.isfinite(ev.tipover_margin)
    margin = float(np.min(ev.tipover_margin[loaded])) if loaded.any() else float("nan")
    fig["min_tipover_margin_m"] = margin
    fig["unsupported_s"] = float(np.sum(~loaded) * (ev.t[1] - ev.t[0])) if ev.t.size > 1 else 0.0
    if not loaded.any() or margin < 0:
        reasons.append(f"the centre of pressure leaves the support polygon by {-margin:.3g} m")
    clear = float(np.min(ev.clearance))
    fig["min_clearance_m"] = clear
    if clear < p.leg_clearance - slip_tol:
        reasons.append(f"a leg point comes within {clear:.3g} m of the seabed (least {p.leg_clearance:g} m)")
    swing_z = np.where(ev.stance, np.inf, ev.foot_height)
    fig["min_swing_foot_height_m"] = float(swing_z.min())
    if swing_z.min() < -slip_tol:
        reasons.append(f"a swing foot goes {-swing_z.min() * 1000:.3g} mm into the seabed")
    peaks = {"torque": 0.0, "speed": 0.0, "position": 0.0, "envelope": 0.0}
    for leg in p.legs:
        n = leg.name
        peaks["torque"] = max(peaks["torque"], float(np.max(ev.torque_ratio[n])))
        vb = p.velocity_bounds[n]
        fin = np.isfinite(vb)
        if fin.any():
            peaks["speed"] = max(peaks["speed"], float(np.max(np.abs(ev.qd[n][fin]) / vb[fin, None])))
        lo, hi = p.q_bounds[n]
        span = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
        over = np.maximum(lo[:, None] - ev.q[n], ev.q[n] - hi[:, None]) / span[:, None]
        peaks["position"] = max(peaks["position"], float(np.max(np.where(np.isfinite(over), over, -np.inf))))
        peaks["envelope"] = max(peaks["envelope"], float(np.max(ev.envelope_ratio[n])))
    fig.update({"max_torque_ratio": peaks["torque"], "max_speed_ratio": peaks["speed"],
                "max_envelope_ratio": peaks["envelope"], "max_joint_limit_excess": peaks["position"]})
    for what, key in (("torque", "torque"), ("speed", "speed"), ("torque-speed envelope", "envelope")):
        if key == "envelope" and peaks[key] > 1e6:
            # the ratio |tau| / (stall (1 - |qd| / no_load)) has no torque left to divide by
            reasons.append("a joint runs at or beyond its no-load speed (the torque-speed envelope)")
        elif peaks[key] > 1 + tol:
            reasons.append(f"a joint exceeds its {what} limit: {peaks[key]:.3g} x")
    if peaks["position"] > tol:
        reasons.append(f"a joint leaves its limits by {peaks['position']:.3g} of its range")
    per = max(float(np.max(np.abs(ev.q[leg.name][:, -1] - ev.q[leg.name][:, 0]))) for leg in p.legs)
    adv = ev.pose[:, -1] - ev.pose[:, 0]
    adv[0:2] -= ev.stride * ev.direction[0:2]
    per = max(per, float(np.max(np.abs(adv))))
    fig["periodicity_error"] = per
    if per > 1e-6:
        reasons.append(f"the cycle does not close: {per:.3g}")
    return GaitVerification(not reasons, tuple(reasons), fig)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """``[a, b)`` index ranges of the True runs of a cyclic boolean sequence, split at the cycle's end (a run
    through ``t = T`` is checked as its two parts, each against its own first sample)."""
    out, a = [], None
    for k, v in enumerate(mask):
        if v and a is None:
            a = k
        elif not v and a is not None:
            out.append((a, k))
            a = None
    if a is not None:
        out.append((a, mask.size))
    return out
