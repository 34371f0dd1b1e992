"""Swimming-stroke problems: YAML -> validated, frozen :class:`StrokeProblem` (units converted here only).

A stroke problem names a robot file and the legs that paddle, the period (fixed or free within bounds), how the
body moves, the objective, the sediment-safety constraints, the transcription and the solver. Every periodic
quantity is periodic in ``q``, ``qd`` and ``qdd`` (a C2 periodic motion). Every key: ``docs/problem-files.md``
(``crabster-plan schema stroke``).

**Phase coupling.** A leg either has its own trajectory (a *reference* leg) or ``follows`` another one::

    q_j(t) = S_j q_ref(t + phi_j T)        S_j = diag(signs_j),  0 <= phi_j < 1

``signs`` maps the reference's joints to this leg's (``[-1, 1, 1, -1]`` is the mirror image of the
CR6000's 4-DOF legs across the body's x-z plane: the yaw and roll joints turn the other way). ``phi_j N`` must
be an integer, so that the shift maps collocation points onto collocation points and the coupling is exact.

**Body motion** (``motion``), MODEL.md §1: ``prescribed`` -- the body swims steadily at ``speed_m_s`` along
the thrust direction, the legs see ``flow = current - U d``; ``surge`` -- the body's forward speed ``U(t)``
along body x is a periodic state with ``m_eff dU/dt = F_legs,x + F_body,x`` (the robot's ``body:`` block is
required; see :mod:`.stroke_transcription` for the model and its stated simplifications).

Symbols: ``T`` period [s], ``N`` intervals, ``U`` body speed [m/s], ``d`` unit thrust direction (body frame).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from crabster_plan.io.errors import InputError
from crabster_plan.io.schema import (
    MAX_GRIDPOINTS,
    Node,
    load_yaml,
)
from crabster_plan.model.constants import DEG
from crabster_plan.model.environment import Environment, WaterColumn, parse_environment, require_seabed
from crabster_plan.model.hydrodynamics import Quadrature
from crabster_plan.model.robot import Leg, Robot
from crabster_plan.model.robot_file import load_robot
from crabster_plan.ocp.blocks import (
    parse_body_clearance,
    parse_bounds,
    parse_horizon,
    parse_seabed,
    parse_solver,
    parse_transcription,
    parse_verify,
)
from crabster_plan.ocp.collocation import SCHEMES

OBJECTIVES = ("max_thrust", "cost_of_transport", "match_force")
MOTIONS = ("still", "prescribed", "surge")


@dataclass(frozen=True)
class StrokeLeg:
    """One paddling leg. ``follows`` (name of a reference leg) with ``phase`` [fraction of T] and ``signs``
    (per joint, +-1) makes it a shifted, sign-mapped copy; ``None`` gives it its own trajectory."""

    leg: Leg
    follows: str | None = None
    phase: float = 0.0
    signs: tuple[float, ...] | None = None

    @property
    def name(self) -> str:
        return self.leg.name


@dataclass(frozen=True)
class Guess:
    """Initial guess of each reference leg: ``q(t) = centre + amplitude sin(2 pi t / T + phase)`` [rad]."""

    centre: dict  # leg name -> (n,) [rad]
    amplitude: dict
    phase: dict


@dataclass(frozen=True)
class StrokeProblem:
    file: str
    file_sha256: str
    name: str
    robot: Robot
    legs: tuple[StrokeLeg, ...]
    environment: Environment  # flow and gravity in the body frame
    period: float | None  # fixed [s]
    period_bounds: tuple[float, float] | None  # free [s]
    motion: str  # "still" | "prescribed" | "surge"
    speed: float  # [m/s] prescribed speed, or the initial guess of the mean surge speed
    objective: str
    direction: tuple[float, float, float]  # unit thrust direction, body frame
    power_budget: float | None  # [W] mean electrical power
    required_thrust: float | None  # [N] mean force along the direction (cost_of_transport)
    mean_speed: float | None  # [m/s] cost_of_transport with surge
    target_force: tuple[float, float, float] | None  # [N] match_force (None = auto: body drag, weight in water)
    force_components: tuple[int, ...]  # body axes whose mean force is matched (a mirrored pair cancels y exactly)
    torque_margin: float  # fraction of the joint torque limits the NLP enforces
    velocity_bounds: dict  # leg name -> (n,) [rad/s]
    torque_bounds: dict  # leg name -> (n,) [N m]
    q_bounds: dict  # leg name -> ((n,), (n,)) [rad]
    seabed_z: float | None  # [m, body frame]
    clearance: float  # [m]
    near_seabed_band: float | None  # [m] height above the seabed plane where the normal speed is bounded
    near_seabed_speed: float | None  # [m/s]
    scheme: str
    intervals: int
    eps: float  # [m/s]
    quadrature: Quadrature
    guess: Guess
    ipopt: dict = field(default_factory=dict)
    limit_tol: float = 1e-3
    samples_per_interval: int = 8
    gridpoints: int = 600
    body_clearance: float | None = None  # [m] leg points (from the second link on) outside the body's box + this
    speed_margin: float = 1.0  # fraction of the joint speed limits the NLP enforces (verified against the limits)

    @property
    def water(self) -> WaterColumn | None:
        """The current's profile over the seabed (None: uniform), for the leg models."""
        return self.environment.water_column(-self.seabed_z) if self.seabed_z is not None else None

    @property
    def free_period(self) -> bool:
        return self.period is None

    @property
    def references(self) -> tuple[StrokeLeg, ...]:
        return tuple(sl for sl in self.legs if sl.follows is None)

    def stroke_leg(self, name: str) -> StrokeLeg:
        return next(sl for sl in self.legs if sl.name == name)


def _angles(leg: Leg) -> np.ndarray:
    return np.array([DEG if j.type == "revolute" else 1.0 for j in leg.joints])


def load_stroke_problem(path: str | Path, intervals: int | None = None) -> StrokeProblem:
    """Read and validate a stroke problem; errors name the file, the key path and what was expected.
    ``intervals`` overrides ``transcription.intervals`` (``--intervals``) and goes through the same checks."""
    path = Path(path)
    node = Node(load_yaml(path), str(path))
    raw_text = path.read_bytes()
    if not node.has("kind") and node.has("task"):
        raise node.error("expected a stroke problem (kind: stroke); this is a planning problem (task), run it with "
                         "crabster-plan solve", "kind")
    node.string("kind", "stroke", choices=("stroke",), doc="the problem kind")
    name = node.string("name", doc="the problem's name (output folder and titles)")
    node.string("description", "", doc="free text")
    robot = load_robot(path.parent / node.string("robot", doc="robot file, relative to this file"))

    robot, environment = parse_environment(node, robot)

    legs = _legs(node, robot)
    scheme, _degree, intervals, ikey = parse_transcription(
        node, intervals=40, min_intervals=4, schemes=tuple(s for s in SCHEMES if s != "radau"), override=intervals,
        joints=sum(sl.leg.dof for sl in legs), what="legs")
    for i, sl in enumerate(legs):
        k = sl.phase * intervals
        if abs(k - round(k)) > 1e-9:
            raise InputError(str(path), f"legs[{i}].phase", f"expected a multiple of 1/{intervals} (one interval "
                             f"of the {intervals}-interval grid{' from --intervals' if ikey == '--intervals' else ''}"
                             f"), got {sl.phase:g}")

    horizon = parse_horizon(node, "period")
    period, bounds = horizon.fixed, horizon.bounds

    mo = node.child("motion", doc="how the body moves")
    motion = mo.string("kind", choices=MOTIONS, doc="still: the body holds still; prescribed: it swims steadily "
                       "along the thrust direction; surge: its speed along body x is a periodic state driven by "
                       "the legs (needs the robot's body block)")
    speed = 0.0
    if motion == "prescribed":
        speed = mo.number("speed_m_s", min=0.0, doc="the body's swimming speed (prescribed)")
    elif motion == "surge":
        speed = mo.number("initial_speed_m_s", 0.2, min=0.0, doc="initial guess of the surge speed (surge)")
        if robot.body is None:
            raise mo.error(f"body surge needs the robot's body block (mass, drag, added mass) in {robot.file}",
                           "kind")
    mo.finish()

    ob = node.child("objective", doc="what the stroke optimises")
    objective = ob.string("kind", choices=OBJECTIVES, doc="max_thrust: the mean force along direction; "
                          "cost_of_transport: the least electrical energy per distance; match_force: the mean "
                          "force equal to force_N with the least electrical power")
    d = np.array(ob.vector("direction", 3, (1.0, 0.0, 0.0), doc="thrust direction d, body frame (normalised)"))
    if np.linalg.norm(d) < 1e-9:
        raise ob.error("expected a non-zero direction", "direction")
    d = d / np.linalg.norm(d)
    if motion == "surge" and not np.allclose(d, (1.0, 0.0, 0.0)):
        raise ob.error("with body surge the thrust direction is the body's x axis, [1, 0, 0]", "direction")
    budget = ob.number("power_budget_W", positive=True, doc="bound on the mean electrical power"
                       ) if ob.has("power_budget_W") else None
    req = mean_speed = target = None
    components = (0, 1, 2)
    if objective == "cost_of_transport":
        if motion == "surge":
            mean_speed = ob.number("mean_speed_m_s", positive=True, doc="mean surge speed to reach "
                                   "(cost_of_transport with surge)")
        elif motion == "prescribed":
            if speed <= 0:
                raise mo.error("cost_of_transport needs a positive swimming speed", "speed_m_s")
            if ob.has("required_thrust_N"):
                req = ob.number("required_thrust_N", positive=True, doc="mean thrust the legs must give "
                                "(cost_of_transport, prescribed; default: the body's drag at the speed)")
            elif robot.body is None:
                raise ob.error("expected required_thrust_N (the robot has no body block to take the drag from)",
                               "required_thrust_N")
        else:
            raise ob.error("cost_of_transport needs the body to move (motion: prescribed or surge)", "kind")
    elif objective == "match_force":
        comps = ob.raw("components", ["x", "y", "z"], form="list of x, y, z", doc="the force components to match "
                       "(match_force)")
        if (not isinstance(comps, list) or not comps or any(c not in ("x", "y", "z") for c in comps)
                or len(set(comps)) != len(comps)):
            raise ob.error("expected a list of distinct axes among x, y, z", "components")
        components = tuple("xyz".index(c) for c in comps)
        if ob.has("force_N"):
            target = ob.vector("force_N", 3, doc="mean force to match, body frame (match_force; default: the "
                               "body's drag and weight in water)")
        elif robot.body is None:
            raise ob.error("expected force_N (no body block to derive drag and weight in water from)", "force_N")
    elif objective == "max_thrust" and ob.has("mean_speed_m_s"):
        raise ob.error("mean_speed_m_s applies to cost_of_transport", "mean_speed_m_s")
    ob.finish()

    jb = parse_bounds(node, tuple(sl.leg for sl in legs), overrides=False, speed_margin=True)
    vel, tq = {k: b.velocity for k, b in jb.items()}, {k: b.torque for k, b in jb.items()}
    qb = {k: (b.lower, b.upper) for k, b in jb.items()}
    margin, speed_margin = jb[legs[0].name].torque_margin, jb[legs[0].name].speed_margin

    seabed_z, clearance, band, vmax = None, 0.0, None, None
    cn = node.child("constraints", None, doc="path constraints")
    body_clearance = parse_body_clearance(cn, robot)
    if cn is not None:
        seabed = parse_seabed(cn, near_bed=True)
        if seabed is not None:
            seabed_z, clearance, band, vmax = seabed.z, seabed.clearance, seabed.band, seabed.max_normal_speed
        cn.finish()
    require_seabed(node, environment, seabed_z, "constraints.seabed.z_m")

    eps, quad, ipopt = parse_solver(node)

    guess = _guess(node, legs)
    vf = parse_verify(node, drift=False)
    ltol, spi = vf.limit_tol, vf.samples_per_interval
    rt = node.child("retime", None, doc="retiming of the stroke for the actuators (TOPP-RA)")
    grid = 600
    if rt is not None:
        grid = rt.integer("gridpoints", grid, min=10, max=MAX_GRIDPOINTS, why="TOPP-RA's time grows with it",
                          doc="TOPP-RA grid points")
        rt.finish()
    node.finish()
    return StrokeProblem(
        file=str(path), file_sha256=hashlib.sha256(raw_text).hexdigest(), name=name, robot=robot, legs=legs,
        environment=environment, period=period, period_bounds=bounds, motion=motion, speed=speed, objective=objective,
        direction=tuple(float(v) for v in d), power_budget=budget, required_thrust=req, mean_speed=mean_speed,
        target_force=target, force_components=components, torque_margin=margin, velocity_bounds=vel,
        torque_bounds=tq, q_bounds=qb,
        seabed_z=seabed_z, clearance=clearance, near_seabed_band=band, near_seabed_speed=vmax, scheme=scheme,
        intervals=intervals, eps=eps, quadrature=quad, guess=guess, ipopt=ipopt, limit_tol=ltol,
        samples_per_interval=spi, gridpoints=grid, body_clearance=body_clearance,
        speed_margin=speed_margin)


def _legs(node: Node, robot: Robot) -> tuple[StrokeLeg, ...]:
    out: list[StrokeLeg] = []
    entries = node.children("legs", doc="the legs that paddle")
    names = [e.string("name", doc="a leg of the robot file") for e in entries]
    for i, e in enumerate(entries):
        try:
            leg = robot.leg(names[i])
        except InputError as exc:
            raise e.error(exc.expected, "name") from None
        if names[i] in names[:i]:
            raise e.error(f"leg {names[i]!r} is listed twice", "name")
        follows, phase, signs = None, 0.0, None
        if e.has("follows"):
            follows = e.string("follows", choices=[n for n in names if n != names[i]], form="another listed leg",
                               doc="the reference leg this one copies: q = diag(signs) q_ref(t + phase T)")
            phase = e.number("phase", 0.0, min=0.0, doc="phase shift, a fraction of the period in [0, 1) and a "
                             "multiple of 1/intervals")
            if phase >= 1.0:
                raise e.error(f"expected a fraction of the period in [0, 1), got {phase:g}", "phase")
            ref = robot.leg(follows)
            if ref.dof != leg.dof:
                raise e.error(f"leg {follows!r} has {ref.dof} joints, this one {leg.dof}", "follows")
            signs = e.vector("signs", leg.dof, (1.0,) * leg.dof, per="joint", default_doc="all 1",
                             doc="1 or -1 per joint (-1: the joint turns the other way)")
            if any(s not in (-1.0, 1.0) for s in signs):
                raise e.error("expected each sign to be 1 or -1", "signs")
        elif e.has("phase") or e.has("signs"):
            raise e.error("phase and signs need follows (the reference leg)", "phase" if e.has("phase") else "signs")
        e.finish()
        out.append(StrokeLeg(leg, follows, phase, signs))
    for i, sl in enumerate(out):
        if sl.follows is not None and next(o for o in out if o.name == sl.follows).follows is not None:
            raise InputError(node.file, f"legs[{i}].follows", f"leg {sl.follows!r} follows another leg itself; "
                             "name a reference leg (one without follows)")
    return tuple(out)


def _guess(node: Node, legs: tuple[StrokeLeg, ...]) -> Guess:
    """``guess: {<leg>: {centre_deg, amplitude_deg, phase_deg}}`` for reference legs; default: the joint range
    centres, 20 deg amplitude on the first joint, none on the others."""
    centre, amp, phase = {}, {}, {}
    gn = node.child("guess", None, doc="the initial guess, per reference leg")
    for sl in legs:
        if sl.follows is not None:
            continue
        leg, n = sl.leg, sl.leg.dof
        sc = _angles(leg)
        lo = np.array([j.limits.lower if j.limits.lower is not None else 0.0 for j in leg.joints])
        hi = np.array([j.limits.upper if j.limits.upper is not None else 0.0 for j in leg.joints])
        c = (lo + hi) / 2
        a = np.zeros(n)
        a[0] = 20 * DEG
        p = np.zeros(n)
        if gn is not None and gn.has(leg.name, name="<leg name>"):
            g = gn.child(leg.name, name="<leg name>", doc="a sinusoid per joint: centre + amplitude sin(2 pi t/T "
                         "+ phase)")
            c = np.array(g.vector("centre_deg", n, tuple(c / sc), per="joint", default_doc="the joint range "
                                  "centres", doc="centre of the sinusoid")) * sc
            a = np.array(g.vector("amplitude_deg", n, tuple(a / sc), min=0.0, per="joint", default_doc="20 deg "
                                  "on the first joint, 0 on the others", doc="amplitude")) * sc
            p = np.array(g.vector("phase_deg", n, tuple(p), per="joint", default_doc="all 0", doc="phase")) * DEG
            g.finish()
        centre[leg.name], amp[leg.name], phase[leg.name] = c, a, p
    if gn is not None:
        gn.finish()
    return Guess(centre, amp, phase)


def describe_stroke(p: StrokeProblem) -> str:
    """One line for ``crabster-plan validate``."""
    per = f"{p.period:g} s" if p.period is not None else f"free in [{p.period_bounds[0]:g}, {p.period_bounds[1]:g}] s"
    legs = ", ".join(sl.name + (f" (follows {sl.follows} at {sl.phase:g} T)" if sl.follows else "") for sl in p.legs)
    mot = {"still": "still water", "prescribed": f"swimming at {p.speed:g} m/s", "surge": "free surge"}[p.motion]
    return (f"{p.file}: ok: {p.name}: robot {p.robot.name}, legs {legs}; period {per}; {mot}; objective "
            f"{p.objective}; {p.scheme} with {p.intervals} intervals")


def is_stroke_file(path: str | Path) -> bool:
    """True when the YAML file declares ``kind: stroke``."""
    try:
        data = load_yaml(path)
    except InputError:
        return False
    return isinstance(data, dict) and data.get("kind") == "stroke"


__all__ = ["StrokeLeg", "StrokeProblem", "load_stroke_problem", "describe_stroke", "is_stroke_file"]
