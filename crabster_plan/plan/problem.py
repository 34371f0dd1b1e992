"""Planning problems: YAML -> validated, frozen :class:`PlanProblem` (units converted here only).

A problem names a robot file and a leg, may override the fluid, sets the body attitude (hence the gravity
direction in the body frame), and describes the task, bounds, path constraints, objective, transcription,
solver options, verification tolerances and outputs. Every key: ``docs/problem-files.md`` (``crabster-plan schema
plan``, generated from this reader's ``doc=`` texts).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from crabster_plan.io.errors import InputError
from crabster_plan.io.schema import (
    MAX_WEIGHT,
    Node,
    load_yaml,
)
from crabster_plan.model.constants import DEG
from crabster_plan.model.environment import Environment, WaterColumn, parse_environment, require_seabed
from crabster_plan.model.hydrodynamics import Quadrature
from crabster_plan.model.robot import Leg, Robot
from crabster_plan.model.robot_file import load_robot
from crabster_plan.ocp.blocks import (
    parse_bounds,
    parse_horizon,
    parse_seabed,
    parse_solver,
    parse_transcription,
    parse_verify,
)

OBJECTIVE_TERMS = ("drag_energy", "effort", "electrical_energy", "time", "acceleration")


@dataclass(frozen=True)
class Waypoint:
    """A posture ``q`` [rad] or a foot position ``foot`` [m, body frame] (exactly one is set)."""

    q: tuple[float, ...] | None = None
    foot: tuple[float, float, float] | None = None
    time: float | None = None  # [s] for via points; fraction of the duration when free: ``time_fraction``
    time_fraction: float | None = None


@dataclass(frozen=True)
class ObjectiveTerm:
    name: str
    weight: float


@dataclass(frozen=True)
class PlanProblem:
    file: str
    file_sha256: str
    name: str
    robot: Robot
    leg: Leg
    environment: Environment  # flow and gravity in the body frame
    start: Waypoint
    goal: Waypoint
    rest_to_rest: bool
    via: tuple[Waypoint, ...]
    duration: float | None  # fixed [s]
    duration_bounds: tuple[float, float] | None  # free [s]
    q_bounds: tuple[np.ndarray, np.ndarray]  # [rad], +-inf where unbounded
    velocity_bounds: np.ndarray  # [rad/s] (inf where unbounded)
    torque_bounds: np.ndarray  # [N m] (inf where unbounded)
    torque_margin: float  # fraction of torque_bounds the NLP enforces at its points (verification uses 1)
    seabed_z: float | None  # [m, body frame]
    clearance: float
    clearance_points: str  # "all" | "foot"
    objective: tuple[ObjectiveTerm, ...]
    scheme: str
    degree: int | None
    intervals: int
    eps: float  # [m/s] speed smoothing in the NLP
    quadrature: Quadrature  # of the NLP; verification uses crabster_plan.RECOMMENDED
    ipopt: dict = field(default_factory=dict)
    state_drift_tol: float = 0.5 * DEG  # [rad], over restart windows of drift_horizon
    drift_horizon: float = 0.1  # [s]
    limit_tol: float = 1e-3  # relative
    samples_per_interval: int = 8
    dt: float | None = None  # [s] export resampling

    @property
    def water(self) -> WaterColumn | None:
        """The current's profile over the seabed (None: uniform), for the leg models."""
        return self.environment.water_column(-self.seabed_z) if self.seabed_z is not None else None

    @property
    def n(self) -> int:
        return self.leg.dof

    @property
    def free_time(self) -> bool:
        return self.duration is None


def _joint_vector(node: Node, key: str, n: int, scale, **kw) -> np.ndarray:  # kw: Node.vector's
    return np.array(node.vector(key, n, **kw)) * scale


def _waypoint(node: Node, leg: Leg, via: bool = False) -> Waypoint:
    n = leg.dof
    has_q, has_foot = node.has("q_deg"), node.has("foot_m")
    if has_q == has_foot:
        raise node.error("expected exactly one of q_deg (joint angles) or foot_m (foot position, body frame)")
    # q_deg: degrees for revolute joints, metres for prismatic ones
    scale = np.array([DEG if j.type == "revolute" else 1.0 for j in leg.joints])
    q = tuple(_joint_vector(node, "q_deg", n, scale, per="joint", unit="deg (m: prismatic)",
                            doc="joint positions; give q_deg or foot_m")) if has_q else None
    foot = node.vector("foot_m", 3, doc="foot position, body frame (solved for a posture within the limits); "
                       "give q_deg or foot_m") if has_foot else None
    time = frac = None
    if via:
        if node.has("time_s") == node.has("time_fraction"):
            raise node.error("a via point needs exactly one of time_s or time_fraction")
        time = node.number("time_s", positive=True, doc="time of the via point (fixed duration); a knot time: a "
                           "multiple of duration/intervals") if node.has("time_s") else None
        frac = node.number("time_fraction", min=0.0, max=1.0, doc="time of the via point as a fraction of the "
                           "duration (fixed or free); a multiple of 1/intervals") if node.has("time_fraction") else None
    node.finish()
    return Waypoint(q=q, foot=foot, time=time, time_fraction=frac)


def load_problem(path: str | Path, intervals: int | None = None) -> PlanProblem:
    """Read and validate a planning problem; errors name the file, the key path and what was expected.
    ``intervals`` overrides ``transcription.intervals`` (``--intervals``) and goes through the same checks."""
    path = Path(path)
    node = Node(load_yaml(path), str(path))
    raw_text = path.read_bytes()
    if node.has("kind"):
        kind = node.data["kind"]
        command = kind if kind in ("stroke", "gait") else "postures"
        raise node.error(f"expected a planning problem (no kind key), got kind: {kind}; run it with crabster-plan "
                         f"{command}", "kind")
    name = node.string("name", doc="the problem's name (output file names and titles)")
    node.string("description", "", doc="free text")
    robot_rel = node.string("robot", doc="robot file, relative to this file (see robot)")
    robot_path = path.parent / robot_rel
    robot = load_robot(robot_path)
    leg_name = node.string("leg", None, doc="the leg to plan (a name in the robot file); optional with one leg"
                           ) if node.has("leg") else None
    if leg_name is None and len(robot.legs) > 1:
        raise node.error(f"the robot has several legs ({', '.join(lg.name for lg in robot.legs)}); name one",
                         "leg")
    try:
        leg = robot.leg(leg_name)
    except InputError as exc:
        raise node.error(exc.expected, "leg") from None
    n = leg.dof

    robot, environment = parse_environment(node, robot)

    task = node.child("task", doc="the motion: start, goal, via points, duration")
    start = _waypoint(task.child("start", doc="start posture (at rest)"), leg)
    goal = _waypoint(task.child("goal", doc="goal posture"), leg)
    rest = task.boolean("rest_to_rest", True, doc="start and end at rest (zero joint speeds)")
    via = tuple(_waypoint(v, leg, via=True) for v in task.children(
        "via", min_len=0, doc="postures to pass through at given times")) if task.has("via") else ()
    horizon = parse_horizon(task, "duration")
    duration, bounds = horizon.fixed, horizon.bounds
    for i, v in enumerate(via):
        if v.time is not None and duration is None:
            raise task.error("with a free duration, give via points as time_fraction", f"via[{i}]")
        if v.time is not None and duration is not None and v.time >= duration:
            raise task.error(f"expected a time before the end ({duration:g} s)", f"via[{i}].time_s")
    task.finish()

    jb = parse_bounds(node, (leg,), overrides=True, speed_margin=False)[leg.name]
    lower, upper, vel, tq, margin = jb.lower, jb.upper, jb.velocity, jb.torque, jb.torque_margin
    for i, w in enumerate((start, goal, *via)):
        if w.q is None:
            continue
        where = "task.start.q_deg" if i == 0 else "task.goal.q_deg" if i == 1 else f"task.via[{i - 2}].q_deg"
        bad = [k for k in range(n) if not lower[k] - 1e-12 <= w.q[k] <= upper[k] + 1e-12]
        if bad:
            k = bad[0]
            raise InputError(str(path), where, f"joint {leg.joints[k].name} at {w.q[k] / DEG:g} deg is outside "
                             f"its limits [{lower[k] / DEG:g}, {upper[k] / DEG:g}] deg")

    cn = node.child("constraints", None, doc="path constraints")
    seabed = parse_seabed(cn, points=True)
    seabed_z, clearance, points = (seabed.z, seabed.clearance, seabed.points) if seabed else (None, 0.0, "all")
    require_seabed(node, environment, seabed_z, "constraints.seabed.z_m")
    if cn is not None:
        cn.finish()

    terms = []
    for t in node.children("objective", doc="the cost: a weighted sum of terms"):
        terms.append(ObjectiveTerm(t.string("term", choices=OBJECTIVE_TERMS,
                                            doc="integrated over the motion: drag_energy qd.D (work of the "
                                            "water torques, J), effort |tau|^2, electrical_energy the motors' "
                                            "electrical power (J), acceleration |qdd/a_s|^2 (a regularization); "
                                            "time: the duration (free duration only)"),
                                   t.number("weight", 1.0, min=0.0, max=MAX_WEIGHT,
                                            why="weights are relative: scale the other terms down instead",
                                            doc="relative weight of the term")))
        t.finish()
    if any(t.name == "time" for t in terms) and duration is not None:
        raise node.error("a time objective needs a free duration (task.duration: {min_s, max_s})", "objective")
    if all(t.weight == 0 for t in terms):
        raise node.error("expected at least one objective term with a positive weight", "objective")

    scheme, degree, intervals, ikey = parse_transcription(node, intervals=50, min_intervals=2,
                                                          override=intervals, joints=n)
    for i, v in enumerate(via):
        if v.q is None:
            raise InputError(str(path), f"task.via[{i}]", "via points take q_deg (postures) only")
        frac = v.time / duration if v.time is not None else v.time_fraction
        k = frac * intervals
        if abs(k - round(k)) > 1e-6 or round(k) in (0, intervals):
            key = f"task.via[{i}]." + ("time_s" if v.time is not None else "time_fraction")
            step = f"{duration / intervals:g} s" if v.time is not None else f"1/{intervals}"
            raise InputError(str(path), key, f"expected an interior knot time (a multiple of T/N = {step} with "
                             f"{intervals} intervals{' from --intervals' if ikey == '--intervals' else ''})")

    eps, quad, ipopt = parse_solver(node)

    vf = parse_verify(node, drift=True)
    drift, horizon, ltol, spi = vf.state_drift_tol, vf.drift_horizon, vf.limit_tol, vf.samples_per_interval
    out = node.child("output", None, doc="exported trajectory files")
    dt = None
    if out is not None:
        dt = out.number("dt_s", None, positive=True, doc="resample the export every dt_s (default: the "
                        "collocation points)") if out.has("dt_s") else None
        out.finish()
    node.finish()
    return PlanProblem(file=str(path), file_sha256=hashlib.sha256(raw_text).hexdigest(), name=name, robot=robot,
                       leg=leg, environment=environment, start=start, goal=goal, rest_to_rest=rest, via=via,
                       duration=duration, duration_bounds=bounds, q_bounds=(lower, upper), velocity_bounds=vel,
                       torque_bounds=tq, torque_margin=margin, seabed_z=seabed_z, clearance=clearance,
                       clearance_points=points,
                       objective=tuple(terms), scheme=scheme, degree=degree, intervals=intervals, eps=eps,
                       quadrature=quad, ipopt=ipopt, state_drift_tol=drift, drift_horizon=horizon, limit_tol=ltol,
                       samples_per_interval=spi, dt=dt)


def describe(p: PlanProblem) -> str:
    """One line per aspect, for ``crabster-plan validate``."""
    dur = f"{p.duration:g} s" if p.duration is not None else f"free in [{p.duration_bounds[0]:g}, " \
        f"{p.duration_bounds[1]:g}] s"
    obj = " + ".join(f"{t.weight:g}*{t.name}" for t in p.objective)
    sch = p.scheme + (f"(degree {p.degree})" if p.degree else "")
    return (f"{p.file}: ok: {p.name}: robot {p.robot.name}, leg {p.leg.name} ({p.n} DOF), duration {dur}, "
            f"objective {obj}, {sch} with {p.intervals} intervals")


