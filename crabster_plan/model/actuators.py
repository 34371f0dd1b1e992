"""Actuator models: motor through a gear (MODEL.md §9).

Per joint, with gear ratio G, gear efficiency eta, motor torque constant k_t [N m/A] and winding resistance
R [ohm], mechanical (joint) power ``p = tau qd`` [W]:

=====================  =========================================================================
torque limit           ``|tau| <= G eta tau_peak``
speed limit            ``|qd| <= omega_nl / G``
torque-speed envelope  ``|tau| <= G eta tau_stall (1 - |qd| / (omega_nl / G))``
motor current          ``i = tau / (G eta k_t)``  [A]
electrical power       motoring (``p > 0``): ``P = p / eta + R i^2``  [W]
                       generating (``p < 0``), drive that feeds back (``regeneration: true``):
                       ``P = eta p + R i^2``; drive that cannot (``regeneration: false``):
                       ``P = max(p, 0) / eta + R i^2``, so ``P >= R i^2``
=====================  =========================================================================

Both cases are one formula in the positive part ``p+ = max(p, 0)``:

    regeneration:     P = eta p + (1/eta - eta) p+ + R i^2
    no regeneration:  P = p+ / eta + R i^2

so ``P >= p`` at every instant (the gear loses ``(1/eta - 1) p`` motoring and ``(1 - eta)|p|`` braking):
a motion never returns more energy than it absorbed.

**Smoothing.** ``p+`` has a kink at ``p = 0``, which IPOPT does not like. Inside an NLP it is replaced by
the smooth maximum ``p+_s = (p + sqrt(p^2 + s^2)) / 2`` with scale ``s`` [W] (:data:`POWER_SMOOTHING_W`,
1 W, unless given). ``p+_s >= p+`` and ``p+_s - p+ <= s/2`` (largest at ``p = 0``, falling like
``s^2 / (4|p|)``), so the smoothed power is an *upper* bound of the exact one, by at most
``(1/eta - eta) s/2`` per joint (``s/(2 eta)`` without regeneration): a power budget met by the optimiser
is met by the exact model. It is exact at ``s = 0``, which is what numeric callers (verification, export,
stroke evaluation) get by default.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from crabster_plan.model.robot import Leg

POWER_SMOOTHING_W = 1.0
"""Default scale ``s`` [W] of the smooth positive part of the joint power in CasADi expressions."""


def actuator_arrays(leg: Leg) -> dict[str, np.ndarray]:
    """Per-joint arrays (NaN where a joint has no such data): ``torque_limit`` [N m], ``velocity_limit``
    [rad/s], ``stall`` [N m], ``no_load`` [rad/s], ``current_per_torque`` [A/(N m)], ``resistance`` [ohm],
    ``efficiency``, ``regeneration`` (1 where the drive can feed back, 0 where it cannot)."""
    nan = float("nan")
    out: dict[str, list[float]] = {k: [] for k in ("torque_limit", "velocity_limit", "stall", "no_load",
                                                    "current_per_torque", "resistance", "efficiency",
                                                    "regeneration")}
    for j in leg.joints:
        a = j.actuator
        out["torque_limit"].append(j.torque_limit if j.torque_limit is not None else nan)
        out["velocity_limit"].append(j.velocity_limit if j.velocity_limit is not None else nan)
        out["stall"].append(a.joint_stall_torque if a else nan)
        out["no_load"].append(a.joint_no_load_speed if a else nan)
        ok = a is not None and a.torque_constant is not None
        out["current_per_torque"].append(1.0 / (a.gear_ratio * a.efficiency * a.torque_constant) if ok else nan)
        out["resistance"].append(a.resistance if a is not None and a.resistance is not None else nan)
        out["efficiency"].append(a.efficiency if a else 1.0)
        out["regeneration"].append(1.0 if a is None or a.regeneration else 0.0)
    return {k: np.array(v) for k, v in out.items()}


def has_copper_model(leg: Leg) -> bool:
    a = actuator_arrays(leg)
    return bool(np.all(np.isfinite(a["current_per_torque"])) and np.all(np.isfinite(a["resistance"])))


def _is_symbolic(x) -> bool:
    return isinstance(x, ca.SX | ca.MX)


def positive_part(p, smoothing_W=0.0):
    """``max(p, 0)`` for ``smoothing_W = 0``, else the smooth maximum ``(p + sqrt(p^2 + s^2)) / 2`` [W].

    Numbers, numpy arrays or CasADi expressions; ``smoothing_W`` may be a CasADi symbol (an NLP parameter)."""
    if _is_symbolic(p) or _is_symbolic(smoothing_W):
        return 0.5 * (p + ca.sqrt(p * p + smoothing_W * smoothing_W))
    if np.all(np.asarray(smoothing_W) == 0):
        return ca.fmax(p, 0.0) if isinstance(p, ca.DM) else np.maximum(p, 0.0)
    return 0.5 * (p + np.sqrt(p * p + smoothing_W * smoothing_W))


def electrical_power(leg: Leg, tau, qd, smoothing_W=None):
    """Electrical power [W] summed over the joints (numbers, numpy arrays of n x K, or CasADi expressions of
    length n): ``P = eta p + (1/eta - eta) p+ + R i^2`` with regeneration, ``P = p+ / eta + R i^2`` without
    (module docstring; MODEL.md §9).

    ``smoothing_W`` [W] is the scale of the smooth ``p+``; ``None`` (default) means
    :data:`POWER_SMOOTHING_W` when ``tau`` or ``qd`` is symbolic (the NLPs) and 0, exact, for numbers (the
    verification and export). Joints without a winding model have no copper term."""
    if smoothing_W is None:
        smoothing_W = POWER_SMOOTHING_W if _is_symbolic(tau) or _is_symbolic(qd) else 0.0
    a = actuator_arrays(leg)
    total = 0
    for i in range(leg.dof):
        eta = float(a["efficiency"][i])
        p = tau[i] * qd[i]
        pp = positive_part(p, smoothing_W)
        P = (eta * p + (1.0 / eta - eta) * pp) if a["regeneration"][i] else pp / eta
        if np.isfinite(a["current_per_torque"][i]) and np.isfinite(a["resistance"][i]):
            cur = tau[i] * a["current_per_torque"][i]
            P = P + a["resistance"][i] * cur * cur
        total = total + P
    return total


def motor_current(leg: Leg, tau: np.ndarray) -> np.ndarray:
    """Motor currents [A] for joint torques ``tau`` (n x K); NaN for joints without a torque constant."""
    a = actuator_arrays(leg)
    return np.asarray(tau) * a["current_per_torque"][:, None]


def envelope_ratio(leg: Leg, tau: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """``|tau| / (stall (1 - |qd|/no_load))`` per joint and sample (>1 breaks the torque-speed envelope;
    inf at or beyond no-load speed). NaN for joints without an actuator."""
    a = actuator_arrays(leg)
    avail = a["stall"][:, None] * (1 - np.abs(qd) / a["no_load"][:, None])
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(avail > 0, np.abs(tau) / avail, np.inf)
    r[~np.isfinite(a["stall"])] = np.nan
    return r
