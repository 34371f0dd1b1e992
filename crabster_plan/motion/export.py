"""What a motion is exported with: the exact model's outputs along it and the text of its CSV.

``model_outputs`` evaluates ``tau`` and its breakdown (MODEL.md §7: inertial ``M qdd + C qd``, the drag and lift
parts of ``D = -tau_fluid``, gravity-buoyancy ``G``, the added mass of the relative flow ``tau_A``, zero in still
water), the power the water takes ``qd . D`` [W] and, where the
actuators give a winding model, the motor currents [A] and the electrical power [W]; ``csv_text`` writes them
with SI units in the column names. Every task's export (plans, retimed paths, strokes) uses these.

``write_trajectory`` is the one writer of a trajectory's files in the formats asked for (``--format``,
:func:`export_formats`): ``<name>.csv``, ``<name>.npz``, ``<name>.ros2.yaml`` and ``<name>.mcap``
(:mod:`crabster_plan.motion.ros`), each named ``<name>_UNVERIFIED.*`` when the trajectory fails its check, and
the task's JSON metadata; every file written atomically.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from crabster_plan.io.atomic import write_atomic, write_text_atomic
from crabster_plan.io.errors import InputError, VerificationError
from crabster_plan.model.actuators import electrical_power, has_copper_model, motor_current
from crabster_plan.model.leg_model import TERM_OUTPUTS, LegModel
from crabster_plan.motion.ros import JointTrajectoryMessage, write_mcap, yaml_text
from crabster_plan.motion.trajectory import Trajectory

EXPORT_FORMATS = ("csv", "npz", "json", "ros2", "mcap")
DEFAULT_FORMATS = ("csv", "npz", "json")  # what the commands wrote before --format existed
SUFFIXES = {"csv": ".csv", "npz": ".npz", "ros2": ".ros2.yaml", "mcap": ".mcap"}  # the trajectory files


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


def export_formats(value: str | Sequence[str] | None, option: str = "--format") -> tuple[str, ...]:
    """The export formats of a comma-separated list (or a sequence) of names from :data:`EXPORT_FORMATS`, in
    that order; None: :data:`DEFAULT_FORMATS`. Raises :class:`InputError` naming ``option`` and the allowed
    names."""
    if value is None:
        return DEFAULT_FORMATS
    names = [v.strip() for v in (value.split(",") if isinstance(value, str) else value)]
    names = [v for v in names if v]
    bad = [v for v in names if v not in EXPORT_FORMATS]
    if bad or not names:
        got = f"unknown {', '.join(repr(b) for b in bad)}" if bad else "none"
        raise InputError(None, option, f"expected a comma-separated list of {', '.join(EXPORT_FORMATS)}; got {got}")
    return tuple(f for f in EXPORT_FORMATS if f in names)


def trajectory_files(name: str) -> tuple[str, ...]:
    """Every file name :func:`write_trajectory` may write for ``name`` (verified or not, any format)."""
    return tuple(f"{name}{v}{suffix}" for v in ("", "_UNVERIFIED") for suffix in SUFFIXES.values())


def unverified_file(name: str, formats: Sequence[str], json_name: str) -> str:
    """The file an UNVERIFIED export is named by in messages: its first trajectory file in ``formats``
    (``trajectory_UNVERIFIED.csv`` by default), else the JSON that says ``"verified": false``."""
    return next((f"{name}_UNVERIFIED{SUFFIXES[f]}" for f in formats if f in SUFFIXES), json_name)


def finish_run(kind: str, file: str, report: str | None, reasons: Sequence[str], shown: str | None,
               formats: Sequence[str]) -> None:
    """The end of a run that exported a trajectory (a stroke, a gait): print its ``report`` (None: quiet) with
    the folder ``shown`` it wrote (None: none), and when verification gave ``reasons`` raise
    :class:`~crabster_plan.io.errors.VerificationError` naming the problem ``file`` and the UNVERIFIED export
    (:func:`unverified_file` of ``kind``, ``kind.json``)."""
    if report is not None:
        print(report + (f"\n  wrote {shown}/" if shown else ""))
    if reasons:
        shown_file = Path(shown) / unverified_file(kind, formats, f"{kind}.json") if shown else None
        raise VerificationError(f"{file}: the {kind} fails verification: {'; '.join(reasons)}"
                                + (f"; exported as {shown_file}" if shown_file else ""))


def message_of(arrays: dict[str, np.ndarray], joint_names: tuple[str, ...]) -> JointTrajectoryMessage:
    """The ROS 2 message of an export's arrays (:func:`outputs_of`): ``t``, ``q``, ``qd``, ``qdd`` and the exact
    model's ``tau`` as the effort, under the controller's ``joint_names``."""
    return JointTrajectoryMessage(arrays["t"], tuple(joint_names), arrays["q"], arrays["qd"], arrays["qdd"],
                                  arrays["tau"])


def write_trajectory(out_dir: str | Path, name: str, verified: bool, formats: Sequence[str], *,
                     table: str | None = None, arrays: dict | None = None,
                     message: JointTrajectoryMessage | None = None,
                     topic: str | None = None, metadata: dict | None = None,
                     json_file: tuple[str, dict] | None = None) -> dict[str, Path]:
    """Write one trajectory into ``out_dir`` in each of ``formats`` it has content for: ``csv`` (``table``, the
    CSV text), ``npz`` (``arrays``), ``ros2``/``mcap`` (``message`` on ``topic``, ``metadata`` into the MCAP) under
    ``<name>`` or, when not ``verified``, ``<name>_UNVERIFIED`` (the message then also says so in its YAML
    comment and MCAP metadata); ``json`` the ``(file name, content)`` of the task's metadata. Returns the paths
    by format."""
    out = Path(out_dir)
    stem = name if verified else f"{name}_UNVERIFIED"
    paths: dict[str, Path] = {}
    if "csv" in formats and table is not None:
        paths["csv"] = write_text_atomic(out / f"{stem}{SUFFIXES['csv']}", table)
    if "npz" in formats and arrays is not None:
        def write_npz(p: Path) -> None:
            with open(p, "wb") as fh:
                np.savez(fh, **arrays)

        paths["npz"] = write_atomic(out / f"{stem}{SUFFIXES['npz']}", write_npz)
    if message is not None and ("ros2" in formats or "mcap" in formats):
        if not verified:
            message = dataclasses.replace(message, note="UNVERIFIED: this trajectory fails its verification against "
                                          "the exact model; do not send it to a robot")
        meta = {"verified": str(bool(verified)).lower(), **(metadata or {})}
        if "ros2" in formats:
            paths["ros2"] = write_text_atomic(out / f"{stem}{SUFFIXES['ros2']}", yaml_text(message, topic))
        if "mcap" in formats:
            paths["mcap"] = write_atomic(out / f"{stem}{SUFFIXES['mcap']}",
                                         lambda p: write_mcap(p, message, topic or "/joint_trajectory", meta))
    if "json" in formats and json_file is not None:
        paths["json"] = write_text_atomic(out / json_file[0], json.dumps(json_file[1], indent=2, default=jsonable)
                                          + "\n")
    return paths
