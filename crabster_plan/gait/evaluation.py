"""A gait evaluated with the exact model on a time grid: what verification judges, export writes and figures
draw (the optimised gait and the baseline alike); and :class:`GaitCycle`, the motion and foot forces of one cycle
that it shares with the collocation solution."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, kw_only=True)
class GaitCycle:
    """One cycle of a gait at the times ``t`` (K,) [s] (the collocation points of a solution, the fine grid of an
    evaluation; world frame as in :class:`GaitEvaluation`): ``stride`` [m] the advance per cycle; the body's
    ``pose`` (6, K) [m, rad], ``pose_rate`` (6, K) [m/s, rad/s], ``pose_acc`` (6, K); per leg name ``q``, ``qd``,
    ``qdd`` (n, K) [rad, rad/s, rad/s^2]; ``feet`` (3, L, K) [m, world] the foot positions, ``forces`` (3, L, K)
    [N, world] the seabed's force on each foot, ``stance`` (L, K) booleans. Keyword-only, so the records that
    derive from it keep their own fields' order."""

    t: np.ndarray
    stride: float
    pose: np.ndarray
    pose_rate: np.ndarray
    pose_acc: np.ndarray
    q: dict
    qd: dict
    qdd: dict
    feet: np.ndarray
    forces: np.ndarray
    stance: np.ndarray


@dataclass(frozen=True)
class GaitEvaluation(GaitCycle):
    """One cycle of a gait on ``K`` samples, exact model (eps = 0, the recommended quadrature).

    World frame: origin on the seabed plane (z = 0) below the body's initial position, z up; body pose
    ``[x, y, z, roll, pitch, yaw]`` with ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (world <- body).

    - ``t`` (K,) [s], from 0 to ``period``; ``stride`` [m] the advance per cycle along ``direction`` (3,);
    - ``pose`` (6, K) [m, rad], ``pose_rate`` (6, K) [m/s, rad/s], ``pose_acc`` (6, K);
    - per leg name (``legs``, in order): ``q``, ``qd``, ``qdd``, ``tau`` (n, K) [rad, rad/s, rad/s^2, N m],
      ``torque_ratio`` (n, K) |tau| / limit, ``envelope_ratio`` (n, K) (torque-speed envelope, 0 without one),
      ``power`` (K,) [W] the leg's electrical power;
    - ``feet`` (3, L, K) [m, world] the foot positions, ``forces`` (3, L, K) [N, world] the seabed's force on
      each foot (zero in swing), ``stance`` (L, K) booleans;
    - ``friction_usage`` (L, K) ``|f_xy| / (mu f_z)`` of the stance feet (0 in swing), ``normal_force`` (L, K);
    - ``tipover_margin`` (K,) [m] signed distance of the centre of pressure from the polygon of the loaded feet
      (positive inside; NaN where no foot carries load), ``clearance`` (L, K) [m] the lowest leg point's height
      above the seabed other than the foot; ``foot_height`` (L, K) [m];
    - ``body_residual`` (6, K) [N, N m] the body's Newton-Euler residual (zero for a dynamically consistent
      gait); ``electrical_power`` (K,) [W]; ``drag_power`` (K,) [W] the power the water takes from the legs
      and the body;
    - ``current`` (3,) [m/s, world] at the profile's reference height.
    """

    period: float
    direction: np.ndarray
    legs: tuple[str, ...]
    tau: dict
    torque_ratio: dict
    envelope_ratio: dict
    power: dict
    friction_usage: np.ndarray
    normal_force: np.ndarray
    tipover_margin: np.ndarray
    clearance: np.ndarray
    foot_height: np.ndarray
    body_residual: np.ndarray
    electrical_power: np.ndarray
    drag_power: np.ndarray
    current: np.ndarray

    @property
    def speed(self) -> float:
        """Mean speed over the ground [m/s]."""
        return self.stride / self.period

    def mean(self, x: np.ndarray) -> float:
        """Time mean over the cycle (trapezoid) of samples ``x`` (K,)."""
        return float(np.trapezoid(x, self.t) / self.period)

    @property
    def cost_of_transport(self) -> float:
        """Electrical energy per metre over the ground [J/m]."""
        return self.mean(self.electrical_power) / self.speed if self.speed > 0 else float("inf")
