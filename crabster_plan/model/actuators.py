"""Actuator models: motor through a gear (MODEL.md §9).

Per joint, with gear ratio G, gear efficiency eta, motor torque constant k_t [N m/A] and winding resistance
R [ohm]:

=====================  =========================================================================
torque limit           ``|tau| <= G eta tau_peak``
speed limit            ``|qd| <= omega_nl / G``
torque-speed envelope  ``|tau| <= G eta tau_stall (1 - |qd| / (omega_nl / G))``
motor current          ``i = tau / (G eta k_t)``  [A]
electrical power       ``P = tau qd / eta + R i^2``  [W]: shaft power through the gear plus copper loss
=====================  =========================================================================

Electrical power uses one efficiency both ways, so braking is credited as regeneration at the same
efficiency: smooth for the optimiser and, for rest-to-rest moves, a lower bound of the energy drawn.
"""

from __future__ import annotations

import numpy as np

from crabster_plan.model.robot import Leg


def actuator_arrays(leg: Leg) -> dict[str, np.ndarray]:
    """Per-joint arrays (NaN where a joint has no such data): ``torque_limit`` [N m], ``velocity_limit``
    [rad/s], ``stall`` [N m], ``no_load`` [rad/s], ``current_per_torque`` [A/(N m)], ``resistance`` [ohm],
    ``efficiency``."""
    nan = float("nan")
    out: dict[str, list[float]] = {k: [] for k in ("torque_limit", "velocity_limit", "stall", "no_load",
                                                    "current_per_torque", "resistance", "efficiency")}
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
    return {k: np.array(v) for k, v in out.items()}


def has_copper_model(leg: Leg) -> bool:
    a = actuator_arrays(leg)
    return bool(np.all(np.isfinite(a["current_per_torque"])) and np.all(np.isfinite(a["resistance"])))


def electrical_power(leg: Leg, tau, qd):
    """Electrical power [W] summed over the joints (numbers or CasADi expressions, vectors of length n).

    Joints without a winding model contribute their shaft power ``tau qd / eta`` only."""
    a = actuator_arrays(leg)
    total = 0
    for i in range(leg.dof):
        p = tau[i] * qd[i] / a["efficiency"][i]
        if np.isfinite(a["current_per_torque"][i]) and np.isfinite(a["resistance"][i]):
            cur = tau[i] * a["current_per_torque"][i]
            p = p + a["resistance"][i] * cur * cur
        total = total + p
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
