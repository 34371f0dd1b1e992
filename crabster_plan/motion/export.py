"""What a motion is exported with: the exact model's outputs along it and the text of its CSV.

``model_outputs`` evaluates ``tau`` and its breakdown (MODEL.md §7: inertial ``M qdd + C qd``, the drag and lift
parts of ``D = -tau_fluid``, gravity-buoyancy ``G``, the added mass of the relative flow ``tau_A``, zero in still
water), the power the water takes ``qd . D`` [W] and, where the
actuators give a winding model, the motor currents [A] and the electrical power [W]; ``csv_text`` writes them
with SI units in the column names. Every task's export (plans, retimed paths, strokes) uses these.
"""

from __future__ import annotations

import csv
import io

import numpy as np

from crabster_plan.model.actuators import electrical_power, has_copper_model, motor_current
from crabster_plan.model.leg_model import TERM_OUTPUTS, LegModel
from crabster_plan.motion.trajectory import Trajectory


def model_outputs(model: LegModel, traj: Trajectory, flow, gravity) -> dict[str, np.ndarray]:
    """q, qd, qdd, tau and its breakdown (exact model, ``eps = 0``), the power the water takes and, where the
    actuators give a winding model, the motor currents and the electrical power."""
    flow = np.asarray(flow, float)
    g = np.asarray(gravity, float)
    out = dict(zip(TERM_OUTPUTS, model.batched("dynamics_terms")(traj.q, traj.qd, traj.qdd, flow, g, 0.0),
                   strict=True))
    return outputs_of(model.leg, traj, out)


def outputs_of(leg, traj: Trajectory, out: dict) -> dict[str, np.ndarray]:
    arrays = {"t": traj.t, "q": traj.q, "qd": traj.qd, "qdd": traj.qdd, "tau": out["tau"],
              "D_drag": -out["tau_drag"], "D_lift": -out["tau_lift"],  # shares of tau: D = -tau_fluid, split
              "tau_inertial": out["inertial"] + out["coriolis"], "tau_gravity_buoyancy": out["G"],
              "tau_added_flow": out["added_flow"],
              "water_power": np.sum(traj.qd * out["D"], axis=0)}
    if has_copper_model(leg):
        arrays["current"] = motor_current(leg, out["tau"])
        arrays["electrical_power"] = np.asarray(electrical_power(leg, out["tau"], traj.qd), float)
    return arrays


def csv_text(names: tuple[str, ...], arrays: dict[str, np.ndarray]) -> str:
    cols = [("time_s", arrays["t"][None, :])]
    units = {"q": "rad", "qd": "rad_s", "qdd": "rad_s2", "tau": "N_m", "D_drag": "N_m", "D_lift": "N_m",
             "tau_inertial": "N_m", "tau_gravity_buoyancy": "N_m", "tau_added_flow": "N_m"}
    header = ["time_s"]
    for key, unit in units.items():
        header += [f"{key}_{nm}_{unit}" for nm in names]
        cols.append((key, arrays[key]))
    header.append("water_power_W")
    cols.append(("water_power_W", arrays["water_power"][None, :]))
    if "current" in arrays:
        header += [f"current_{nm}_A" for nm in names] + ["electrical_power_W"]
        cols += [("current", arrays["current"]), ("electrical_power", arrays["electrical_power"][None, :])]
    data = np.vstack([c for _, c in cols]).T
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in data:
        w.writerow([f"{v:.10g}" for v in row])
    return buf.getvalue()


def jsonable(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    raise TypeError(type(o))
