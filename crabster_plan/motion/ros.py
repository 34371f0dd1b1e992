"""A joint trajectory as the ROS 2 message a controller takes: ``trajectory_msgs/msg/JointTrajectory``, written as
the YAML that ``ros2 topic pub`` reads and as an MCAP file (CDR, ``ros2msg`` schema) that Foxglove and
``ros2 bag play`` replay, without a ROS installation.

The message (ROS 2 ``trajectory_msgs``, ``std_msgs``, ``builtin_interfaces``)::

    std_msgs/Header header              stamp {sec: 0, nanosec: 0}: a controller starts the trajectory on receipt
    string[] joint_names
    JointTrajectoryPoint[] points       per sample: positions [rad or m], velocities [rad/s or m/s],
                                        accelerations [rad/s^2 or m/s^2], effort [N m or N] (the exact model's
                                        joint torque tau of MODEL.md eq. (1)), time_from_start {sec, nanosec}

Everything is SI as ROS expects (REP 103): nothing is converted, the trajectory already is.

``time_from_start`` is the trajectory's own time ``t`` [s] (0 at its first sample for every output of this
package) rounded to the nearest nanosecond; rounding is monotone, and a running maximum keeps it from ever
going backwards where two samples lie within half a nanosecond.

Joint names (:func:`controller_joint_names`): those of the robot's URDF export (``crabster-plan urdf``), so that a
controller configured from that URDF knows them: the joint's own name on a one-leg robot, else
``<leg>__<joint>`` for every joint of the robot (``rear_left__hip_yaw``); a message for several legs names each
joint once and the same joint has the same name in every output.

The MCAP file holds one message on the topic :func:`topic_of` (``/<robot>/joint_trajectory``) with log and
publish time 0 and the schema text in the form rosbag2 records (the top-level definition, then each dependency
after a line of 80 ``=`` and ``MSG: <package>/<Type>``, depth first in sorted order), so the same input gives
the same bytes. ``mcap`` and ``mcap_ros2`` are imported in :func:`write_mcap` only: the writer stack costs
0.07 s of imports (0.3 s from a cold disk) that the commands exporting no MCAP (and ``--help``) need not pay.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

MESSAGE_TYPE = "trajectory_msgs/msg/JointTrajectory"
POINT_FIELDS = ("positions", "velocities", "accelerations", "effort")

# The ROS 2 definitions (field lines of trajectory_msgs, std_msgs and builtin_interfaces as released since
# Humble; the upstream comments left out, they carry no type information), keyed by the name rosbag2 writes
# after "MSG:", with each definition's dependencies.
_DEFINITIONS: dict[str, tuple[str, tuple[str, ...]]] = {
    "trajectory_msgs/JointTrajectory": (
        "std_msgs/Header header\nstring[] joint_names\nJointTrajectoryPoint[] points\n",
        ("std_msgs/Header", "trajectory_msgs/JointTrajectoryPoint")),
    "trajectory_msgs/JointTrajectoryPoint": (
        "float64[] positions\nfloat64[] velocities\nfloat64[] accelerations\nfloat64[] effort\n"
        "builtin_interfaces/Duration time_from_start\n", ("builtin_interfaces/Duration",)),
    "std_msgs/Header": ("builtin_interfaces/Time stamp\nstring frame_id\n", ("builtin_interfaces/Time",)),
    "builtin_interfaces/Time": ("int32 sec\nuint32 nanosec\n", ()),
    "builtin_interfaces/Duration": ("int32 sec\nuint32 nanosec\n", ()),
}


def schema_text(root: str = "trajectory_msgs/JointTrajectory") -> str:
    """The concatenated ``ros2msg`` definition of ``root`` with its dependencies, as rosbag2 writes it."""
    seen: set[str] = set()

    def text(name: str) -> str:
        body, deps = _DEFINITIONS[name]
        for dep in sorted(deps):
            if dep not in seen:
                seen.add(dep)
                body += "\n" + "=" * 80 + "\nMSG: " + dep + "\n" + text(dep)
        return body

    return text(root)


@dataclass(frozen=True)
class JointTrajectoryMessage:
    """The content of one ``JointTrajectory``: ``t`` (K,) [s] from the start, ``joint_names`` (n,), and
    ``positions``, ``velocities``, ``accelerations``, ``effort`` (n x K) in SI units (rad or m, /s, /s^2,
    N m or N). ``note``: a line for the YAML's comment and the MCAP's metadata (e.g. UNVERIFIED)."""

    t: np.ndarray
    joint_names: tuple[str, ...]
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    effort: np.ndarray
    frame_id: str = ""
    note: str = ""

    def __post_init__(self) -> None:
        t = np.asarray(self.t, float)
        n, K = len(self.joint_names), t.size
        for f in POINT_FIELDS:
            if np.shape(getattr(self, f)) != (n, K):
                raise ValueError(f"{f}: expected {n} joints x {K} samples, got shape {np.shape(getattr(self, f))}")
        if len(set(self.joint_names)) != n:
            raise ValueError(f"joint names must be unique, got {', '.join(self.joint_names)}")
        if K and (t[0] < 0 or np.any(np.diff(t) < 0) or not np.all(np.isfinite(t))):
            raise ValueError("expected finite, non-decreasing times from 0")

    def time_from_start(self) -> list[tuple[int, int]]:
        """``(sec, nanosec)`` of each point: ``t`` rounded to the nanosecond, never decreasing."""
        ns = np.maximum.accumulate(np.rint(np.asarray(self.t, float) * 1e9).astype(np.int64))
        return [(int(v) // 1_000_000_000, int(v) % 1_000_000_000) for v in ns]

    def as_dict(self) -> dict:
        """The message as the nested dicts and lists ``ros2 topic pub`` loads from its YAML (and the MCAP
        writer encodes)."""
        cols = {f: np.asarray(getattr(self, f), float).T.tolist() for f in POINT_FIELDS}
        points = [{**{f: cols[f][k] for f in POINT_FIELDS}, "time_from_start": {"sec": s, "nanosec": ns}}
                  for k, (s, ns) in enumerate(self.time_from_start())]
        return {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": self.frame_id},
                "joint_names": list(self.joint_names), "points": points}


def joined(parts: list[JointTrajectoryMessage], note: str = "") -> JointTrajectoryMessage:
    """One message for several legs sampled at the same times: their joints side by side, in order."""
    t = np.asarray(parts[0].t, float)
    for p in parts[1:]:
        if not np.array_equal(np.asarray(p.t, float), t):
            raise ValueError("the legs' trajectories must share their sample times to go into one message")
    return JointTrajectoryMessage(t, tuple(nm for p in parts for nm in p.joint_names),
                                  *(np.vstack([getattr(p, f) for p in parts]) for f in POINT_FIELDS),
                                  frame_id=parts[0].frame_id, note=note or parts[0].note)


def controller_joint_names(robot, leg_name: str) -> tuple[str, ...]:
    """The names a controller knows the joints of leg ``leg_name`` of ``robot`` by: the exported URDF's
    (:meth:`~crabster_plan.model.robot.Robot.joint_ids`)."""
    return robot.joint_ids(leg_name)


def topic_of(robot_name: str) -> str:
    """``/<robot>/joint_trajectory``, the robot's name made a valid ROS name (letters, digits, underscores, not
    starting with a digit)."""
    name = re.sub(r"[^A-Za-z0-9_]", "_", robot_name) or "robot"
    if name[0].isdigit():
        name = "_" + name
    return f"/{name}/joint_trajectory"


# ---- YAML ---------------------------------------------------------------------------------------------------------
def _float(v: float) -> str:
    """A float that PyYAML (YAML 1.1, as ``ros2 topic pub`` reads it) loads back to the same double: the shortest
    repr, with a ``.0`` in a bare exponent form (``1e-05`` would load as a string)."""
    v = float(v)
    if math.isnan(v):
        return ".nan"
    if math.isinf(v):
        return ".inf" if v > 0 else "-.inf"
    s = repr(v)
    if "e" in s and "." not in s:
        s = s.replace("e", ".0e")
    return s


def _floats(values) -> str:
    return "[" + ", ".join(_float(v) for v in values) + "]"


def yaml_text(msg: JointTrajectoryMessage, topic: str | None = None) -> str:
    """The message as one YAML document for ``ros2 topic pub --once TOPIC trajectory_msgs/msg/JointTrajectory
    "$(cat FILE)"``: block mappings, one flow list per field, strings double-quoted (a joint called ``yes`` or
    ``1`` stays a string), floats written to round-trip. A comment heads it (what it is, units, ``note``)."""
    topic = topic or "/joint_trajectory"
    lines = [f"# {MESSAGE_TYPE}: {len(msg.joint_names)} joints, {np.size(msg.t)} points; SI units (rad or m, "
             "rad/s, rad/s^2, effort N m or N)"]
    if msg.note:
        lines.append(f"# {msg.note}")
    lines += [f'# ros2 topic pub --once {topic} {MESSAGE_TYPE} "$(cat FILE)"',
              "header:", "  stamp:", "    sec: 0", "    nanosec: 0", f"  frame_id: {json.dumps(msg.frame_id)}",
              "joint_names: [" + ", ".join(json.dumps(n) for n in msg.joint_names) + "]"]
    if np.size(msg.t) == 0:
        lines.append("points: []")
    else:
        lines.append("points:")
        cols = {f: np.asarray(getattr(msg, f), float) for f in POINT_FIELDS}
        for k, (s, ns) in enumerate(msg.time_from_start()):
            first = True
            for f in POINT_FIELDS:
                lines.append(f"{'- ' if first else '  '}{f}: {_floats(cols[f][:, k])}")
                first = False
            lines += ["  time_from_start:", f"    sec: {s}", f"    nanosec: {ns}"]
    return "\n".join(lines) + "\n"


# ---- MCAP ---------------------------------------------------------------------------------------------------------
def write_mcap(path: str | Path, msg: JointTrajectoryMessage, topic: str, metadata: dict[str, str] | None = None
               ) -> None:
    """Write ``msg`` as the one message of an MCAP file at ``path`` (CDR, ``ros2msg`` schema
    :func:`schema_text`, profile ``ros2``) on ``topic``, log and publish time 0; ``metadata`` (and ``note``) as
    the file's ``crabster_plan`` metadata record. Deterministic: the same input gives the same bytes."""
    from mcap_ros2.writer import Writer  # optional heavy-ish import: only where an MCAP file is written

    meta = {"message_type": MESSAGE_TYPE, "units": "SI (rad or m, rad/s, rad/s^2, N m or N)", **(metadata or {})}
    if msg.note:
        meta["note"] = msg.note
    with open(path, "wb") as fh:
        writer = Writer(fh)
        schema = writer.register_msgdef(MESSAGE_TYPE, schema_text())
        writer.write_message(topic, schema, msg.as_dict(), log_time=0, publish_time=0, sequence=0)
        writer.add_metadata("crabster_plan", {k: str(v) for k, v in meta.items()})
        writer.finish()
