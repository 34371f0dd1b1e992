"""Walking-gait problems: YAML -> validated, frozen :class:`GaitProblem` (units converted here only).

A gait problem names a robot file (with a ``body:`` block) and the legs that walk (all by default), the contact
pattern (a named pattern of :mod:`crabster_plan.gait.schedule` or per leg a duty factor and phase offset), the
cycle period (fixed or free), the mean speed over the ground or the stride along a heading, the seabed (a flat
plane with friction), the current, the objective terms with weights, the constraints, the transcription and the
solver. Every key: ``docs/problem-files.md`` (``crabster-plan schema gait``).

Frames: the world frame has its origin on the seabed plane under the body's initial position, z up, x along
the body's x axis at zero yaw; ``heading`` is the direction of travel in the world's x-y plane (0 = the body's
forward direction, 90 = to its left: crabs walk sideways). The current comes FROM ``from_deg`` (0 = from ahead,
the water flows towards -x; 90 = from the left), as in stance problems.

Problem file (every key validated, unknown keys rejected with a near-miss hint; defaults in the reference)::

    kind, name, description  gait, strings (description optional)
    robot          a robot file with a ``body`` block, relative to this file
    legs           the walking legs by name (default all; at least 3)
    gait           {pattern: tripod | ripple | wave} or {legs: {<leg>: {duty, phase}}} for every walking leg,
                   duty in (0, 1) and phase in [0, 1) as numbers or fractions ``p/q``
    period_s       fixed period [s], or period: {min_s, max_s} free (as strokes)
    motion         {speed_m_s or stride_m, heading_deg}
    current        {speed_m_s, from_deg} (default still water)
    fluid          {density_kg_m3, profile} (the current's profile over the seabed; no current_m_s here)
    body           {height_bounds_m: [lo, hi], max_tilt_deg, max_yaw_deg}
    nominal        {height_m, reach_m}: the nominal stance (initial guess, baseline)
    seabed         {friction, min_normal_force_N}
    constraints    {swing: {clearance_m, near_bed_speed: {band_m, max_normal_speed_m_s}}, leg_clearance_m,
                   body: {clearance_m}, foot_distance_m}
    bounds         {torque_margin, speed_margin}
    objective      {<term>: weight} over :data:`OBJECTIVE_TERMS` (default cost_of_transport 1)
    baseline       true | false;  endurance: {max_speed_m_s, tolerance_m_s} (optional)
    transcription, solver, verify   as the other kinds (no radau)

Every touchdown and lift-off must fall on an interval boundary: the valid interval counts are the multiples of
:func:`~crabster_plan.gait.schedule.grid_step` (tripod 2; ripple and wave on six legs 6), and the default is the
least of them from :data:`DEFAULT_INTERVALS` on (40 for the tripod, 42 for ripple and wave). At every instant at
least :data:`MIN_SUPPORT` feet are on the seabed (checked exactly, :func:`~crabster_plan.gait.schedule.least_support`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from crabster_plan.gait.schedule import PATTERNS, LegPhase, check_grid, grid_step, least_support, pattern_phases
from crabster_plan.io.errors import InputError
from crabster_plan.io.schema import MAX_INTERVALS, MAX_WEIGHT, Node, _describe, _suggest, check_number, load_yaml
from crabster_plan.model.constants import DEG, G0
from crabster_plan.model.environment import IDENTITY, Environment, bearing_from, current_from, parse_fluid
from crabster_plan.model.hydrodynamics import Quadrature
from crabster_plan.model.robot import Fluid, Leg, Robot
from crabster_plan.model.robot_file import problem_robot
from crabster_plan.ocp.blocks import (
    parse_body_clearance,
    parse_bounds,
    parse_horizon,
    parse_near_bed,
    parse_solver,
    parse_transcription,
    parse_verify,
)
from crabster_plan.ocp.collocation import SCHEMES

# objective terms of a gait (weights >= 0; the objective is their weighted sum of period means, each scaled by
# its reference so that weights of 1 are comparable)
OBJECTIVE_TERMS = ("cost_of_transport", "drag_power", "friction", "effort")
OBJECTIVE_DOCS = {
    "cost_of_transport": "weight of the cost of transport: the motors' electrical energy per metre travelled",
    "drag_power": "weight of the mean power the water takes from the legs and the body",
    "friction": "weight of the stance feet's friction usage |f_xy| / (mu f_z)",
    "effort": "weight of the mean squared joint torques over their limits",
}


@dataclass(frozen=True)
class GaitProblem:
    """A validated gait problem; SI units and radians throughout."""

    file: str
    file_sha256: str
    name: str
    description: str
    robot: Robot
    legs: tuple[Leg, ...]  # the walking legs, in the robot file's order
    pattern: str | None  # named pattern, or None for per-leg duty / phase
    phases: tuple[LegPhase, ...]  # per walking leg
    environment: Environment  # density, current (world frame, at the profile's reference height), gravity
    period: float | None  # fixed cycle period [s]
    period_bounds: tuple[float, float] | None  # free period [s]
    speed: float | None  # mean speed over the ground [m/s] (exactly one of speed, stride)
    stride: float | None  # advance per cycle [m]
    heading: float  # direction of travel [rad], world x-y plane, from the body's x axis
    body_height: float  # nominal height of the body origin above the seabed [m] (guess and nominal stance)
    height_bounds: tuple[float, float]  # body origin's height above the seabed [m]
    attitude_bound: float  # largest |roll|, |pitch| [rad]
    yaw_bound: float  # largest |yaw| [rad]
    reach: float  # nominal horizontal distance foot - hip [m] (guess and baseline)
    friction: float  # mu, foot-seabed
    min_normal_force: float  # f_z >= this on a stance foot [N]
    clearance: float  # swing foot's least apex height above the seabed [m]
    leg_clearance: float  # every other leg point above the seabed by this [m]
    near_bed_band: float | None  # [m] the band above the seabed where the feet's vertical speed is bounded
    near_bed_speed: float | None  # [m/s]
    body_clearance: float | None  # leg points (from the second link on) outside the body's box by this [m]
    foot_distance: float | None  # least distance between the feet of neighbouring legs [m]
    torque_margin: float
    speed_margin: float
    q_bounds: dict  # leg name -> ((n,), (n,)) [rad]
    velocity_bounds: dict  # leg name -> (n,) [rad/s]
    torque_bounds: dict  # leg name -> (n,) [N m]
    objective: dict  # term -> weight (OBJECTIVE_TERMS)
    scheme: str
    intervals: int
    eps: float  # [m/s] speed smoothing in the NLP
    quadrature: Quadrature  # the NLP's strip quadrature
    ipopt: dict = field(default_factory=dict)
    limit_tol: float = 1e-3
    samples_per_interval: int = 8
    baseline: bool = True  # evaluate the textbook tripod at the same speed and period
    endurance: tuple[float, float] | None = None  # (max head current [m/s], tolerance [m/s]) for the bisection

    @property
    def direction(self) -> np.ndarray:
        """(3,) unit direction of travel, world frame."""
        return np.array([np.cos(self.heading), np.sin(self.heading), 0.0])

    @property
    def free_period(self) -> bool:
        return self.period is None

    @property
    def leg_names(self) -> list[str]:
        return [leg.name for leg in self.legs]


DEFAULT_INTERVALS = 40
"""Collocation intervals when neither the file nor ``--intervals`` gives them; a pattern whose touchdowns and
lift-offs need a multiple of ``k`` intervals (:func:`~crabster_plan.gait.schedule.grid_step`) gets the least
multiple of ``k`` from 40 on (the wave and ripple patterns on six legs: 42)."""
MIN_SUPPORT = 3  # feet on the seabed at every instant: fewer cannot hold a body statically (no support polygon)


def load_gait_problem(path: str | Path, intervals: int | None = None) -> GaitProblem:
    """Read and validate a ``kind: gait`` file; errors name the file, the key path and what was expected.
    ``intervals`` overrides ``transcription.intervals`` (``--intervals``) and goes through the same checks,
    among them that every touchdown and lift-off falls on an interval boundary."""
    path = Path(path)
    node = Node(load_yaml(path), str(path))
    raw_text = path.read_bytes()
    node.string("kind", choices=("gait",), doc="the problem kind")
    name = node.string("name", doc="the problem's name (output folder and titles)")
    description = node.string("description", "", doc="free text")
    robot = problem_robot(node, path, "robot file with a body block, relative to this file")
    if robot.body is None:
        raise node.error(f"{robot.file} has no body block; a gait needs the body's mass, buoyancy, drag and added "
                         "mass", "robot")
    legs = _walking_legs(node, robot)

    pattern, phases = _schedule(node, robot, legs)
    step = grid_step(phases, MAX_INTERVALS)
    if step is None:
        raise node.error(f"expected touchdowns and lift-offs (phase and phase + duty) at multiples of 1/N of the "
                         f"cycle for some N <= {MAX_INTERVALS}, so that they fall on the collocation grid", "gait")
    horizon = parse_horizon(node, "period")
    period, period_bounds = horizon.fixed, horizon.bounds
    speed, stride, heading = _motion(node)
    robot, environment = _environment(node, robot)

    bd = node.child("body", None, doc="the body's height and attitude bounds over the cycle")
    height_bounds, tilt, yaw = (0.6, 1.4), 10.0, 10.0
    if bd is not None:
        height_bounds = bd.vector("height_bounds_m", 2, height_bounds, positive=True,
                                  doc="[lower, upper] height of the body origin above the seabed")
        if height_bounds[0] >= height_bounds[1]:
            raise bd.error(f"expected [lower, upper] with lower < upper, got {list(height_bounds)}",
                           "height_bounds_m")
        tilt = bd.number("max_tilt_deg", tilt, min=0.0, max=45.0, doc="largest |roll| and |pitch| of the body")
        yaw = bd.number("max_yaw_deg", yaw, min=0.0, max=180.0, doc="largest |yaw| of the body")
        bd.finish()
    height, reach = 1.0, 1.05
    nn = node.child("nominal", None, doc="the nominal stance: the initial guess and the baseline gait's")
    if nn is not None:
        height = nn.number("height_m", height, positive=True, doc="height of the body origin above the seabed")
        reach = nn.number("reach_m", reach, positive=True, doc="horizontal distance of the feet from the hips")
        nn.finish()
    if not height_bounds[0] <= height <= height_bounds[1]:
        raise node.error(f"expected the nominal height within body.height_bounds_m {list(height_bounds)}, got "
                         f"{height:g}", "nominal.height_m")

    friction, min_normal = 0.5, 10.0
    sb = node.child("seabed", None, doc="the flat seabed (the world's z = 0 plane) the feet stand on")
    if sb is not None:
        friction = sb.number("friction", friction, positive=True, doc="friction coefficient mu foot-seabed")
        min_normal = sb.number("min_normal_force_N", min_normal, min=0.0, doc="least normal force of a stance "
                               "foot (f_z >= it)")
        sb.finish()

    clearance, leg_clearance, band, vmax, foot_distance = 0.1, 0.0, None, None, None
    cn = node.child("constraints", None, doc="path constraints")
    body_clearance = parse_body_clearance(cn, robot)
    if cn is not None:
        sw = cn.child("swing", None, doc="the swing feet")
        if sw is not None:
            clearance = sw.number("clearance_m", clearance, min=0.0, doc="least apex height of a swing foot "
                                  "above the seabed")
            band, vmax = parse_near_bed(sw)
            sw.finish()
        leg_clearance = cn.number("leg_clearance_m", leg_clearance, min=0.0, doc="least height above the seabed "
                                  "of every leg point but the stance feet")
        if cn.has("foot_distance_m"):
            foot_distance = cn.number("foot_distance_m", positive=True, doc="least distance between the feet "
                                      "of neighbouring legs")
        cn.finish()

    jb = parse_bounds(node, legs, overrides=False, speed_margin=True)
    first = jb[legs[0].name]

    objective = {"cost_of_transport": 1.0}
    ob = node.child("objective", None, doc="weights of the objective terms (the objective is their weighted "
                    "sum, each term scaled by its reference); default cost_of_transport 1")
    if ob is not None:
        weights = {t: ob.number(t, 0.0, min=0.0, max=MAX_WEIGHT, why="weights are relative: scale the other "
                                "terms down instead", doc=OBJECTIVE_DOCS[t]) for t in OBJECTIVE_TERMS}
        ob.finish()
        if not any(w > 0 for w in weights.values()):
            raise ob.error(f"expected at least one term of {', '.join(OBJECTIVE_TERMS)} with a positive weight")
        objective = {t: w for t, w in weights.items() if w > 0}

    baseline = node.boolean("baseline", True, doc="also evaluate the textbook tripod at the same speed and period "
                            "(nominal stance, constant height, cycloid swings)")
    endurance = None
    en = node.child("endurance", None, doc="the strongest head current the baseline and the optimised gait walk "
                    "in, by bisection")
    if en is not None:
        endurance = (en.number("max_speed_m_s", 1.5, positive=True, doc="highest current tried"),
                     en.number("tolerance_m_s", 0.02, positive=True, doc="bisection tolerance"))
        en.finish()
        if endurance[1] >= endurance[0]:
            raise en.error(f"expected a tolerance below max_speed_m_s ({endurance[0]:g}), got {endurance[1]:g}",
                           "tolerance_m_s")

    what = f"the {pattern} pattern" if pattern else "these duty factors and phases"
    default = -(-DEFAULT_INTERVALS // step) * step
    scheme, _degree, intervals, ikey = parse_transcription(
        node, intervals=default, min_intervals=4, schemes=tuple(s for s in SCHEMES if s != "radau"),
        override=intervals, joints=sum(leg.dof for leg in legs), what="legs",
        intervals_doc=f"{DEFAULT_INTERVALS}, or the least multiple from {DEFAULT_INTERVALS} on that puts the "
        "contact switches on the grid (wave, ripple on six legs: 42)")
    off = check_grid(phases, intervals)
    if off:
        i, which = off[0]
        lower = intervals // step * step
        near = [n for n in (lower, lower + step, lower + 2 * step) if 4 <= n <= MAX_INTERVALS][:2]
        raise InputError(str(path), ikey, f"expected a multiple of {step} for {what} ({legs[i].name}'s {which} "
                         f"falls between the boundaries of {intervals} intervals; the nearest valid counts are "
                         f"{' and '.join(map(str, near))}), got {intervals}")

    eps, quad, ipopt = parse_solver(node)
    vf = parse_verify(node, drift=False)
    node.finish()
    return GaitProblem(
        file=str(path), file_sha256=hashlib.sha256(raw_text).hexdigest(), name=name, description=description,
        robot=robot, legs=legs, pattern=pattern, phases=phases, environment=environment, period=period,
        period_bounds=period_bounds, speed=speed, stride=stride, heading=heading, body_height=height,
        height_bounds=height_bounds, attitude_bound=tilt * DEG, yaw_bound=yaw * DEG, reach=reach,
        friction=friction, min_normal_force=min_normal, clearance=clearance, leg_clearance=leg_clearance,
        near_bed_band=band, near_bed_speed=vmax, body_clearance=body_clearance, foot_distance=foot_distance,
        torque_margin=first.torque_margin, speed_margin=first.speed_margin,
        q_bounds={k: (b.lower, b.upper) for k, b in jb.items()}, velocity_bounds={k: b.velocity for k, b in jb.items()},
        torque_bounds={k: b.torque for k, b in jb.items()}, objective=objective, scheme=scheme, intervals=intervals,
        eps=eps, quadrature=quad, ipopt=ipopt, limit_tol=vf.limit_tol, samples_per_interval=vf.samples_per_interval,
        baseline=baseline, endurance=endurance)


def _walking_legs(node: Node, robot: Robot) -> tuple[Leg, ...]:
    """The legs that walk (``legs``: names of the robot's legs, default all), in the robot file's order."""
    names = [leg.name for leg in robot.legs]
    given = node.raw("legs", names, form="list of the robot's leg names", default_doc="all the robot's legs",
                     doc="the legs that walk (at least 3)")
    if not isinstance(given, list):
        raise node.error(f"expected a list of leg names, got {_describe(given)}", "legs")
    for i, g in enumerate(given):
        if not isinstance(g, str) or g not in names:
            hint = _suggest(g, names) if isinstance(g, str) else ""
            raise InputError(node.file, f"legs[{i}]", f"no leg called {g!r}{hint}; the legs of {robot.file} are "
                             f"{', '.join(names)}")
        if g in given[:i]:
            raise InputError(node.file, f"legs[{i}]", f"leg {g!r} is listed twice")
    if len(given) < MIN_SUPPORT:
        raise node.error(f"expected at least {MIN_SUPPORT} walking legs (the feet on the seabed must span a support "
                         f"polygon), got {len(given)}", "legs")
    return tuple(leg for leg in robot.legs if leg.name in given)


def _schedule(node: Node, robot: Robot, legs: tuple[Leg, ...]) -> tuple[str | None, tuple[LegPhase, ...]]:
    """The ``gait`` block: a named ``pattern`` or per leg ``{duty, phase}`` (``legs``); checked to keep at least
    :data:`MIN_SUPPORT` feet on the seabed at every instant."""
    gn = node.child("gait", doc="the contact schedule: a named pattern or per leg a duty factor and a phase")
    if gn.has("pattern") == gn.has("legs"):
        raise gn.error("expected exactly one of pattern (tripod, ripple, wave) or legs (per leg duty and phase)")
    pattern = None
    if gn.has("pattern"):
        pattern = gn.string("pattern", choices=PATTERNS, doc="tripod (duty 1/2, alternating tripods), ripple "
                            "(duty 2/3, each side a back-to-front wave, the sides half a cycle apart), wave (duty "
                            "1 - 1/legs, one leg in swing at a time)")
        phases = tuple(pattern_phases(pattern, [leg.base_xyz[:2] for leg in legs]))
    else:
        pl = gn.child("legs", doc="per walking leg its duty factor and phase (every walking leg, no other)")
        walking = [leg.name for leg in legs]
        idle = [k for k in pl.data if k not in walking and k in [leg.name for leg in robot.legs]]
        if idle:
            raise pl.error(f"leg {idle[0]!r} does not walk (the walking legs, key legs, are {', '.join(walking)})",
                           idle[0])
        out = []
        for leg in legs:
            ln = pl.child(leg.name, name="<leg name>", doc="one walking leg's share of the cycle")
            duty = _fraction(ln, "duty", "stance fraction of the cycle")
            if not 0.0 < duty < 1.0:
                raise ln.error(f"expected a number in (0, 1) (a leg that never lifts does not walk, one that "
                               f"never stands does not carry), got {duty:g}", "duty")
            phase = _fraction(ln, "phase", "touchdown, a fraction of the cycle from its start", 0.0)
            if not 0.0 <= phase < 1.0:
                raise ln.error(f"expected a fraction of the cycle in [0, 1), got {phase:g}", "phase")
            ln.finish()
            out.append(LegPhase(duty, phase))
        pl.finish()
        phases = tuple(out)
    gn.finish()
    fewest, at = least_support(list(phases))
    if fewest < MIN_SUPPORT:
        down = [leg.name for leg, p in zip(legs, phases, strict=True) if p.in_stance(at)]
        raise gn.error(f"expected at least {MIN_SUPPORT} feet on the seabed at every instant, got {fewest} at "
                       f"{at:.4g} of the cycle ({', '.join(down) or 'none'})", "pattern" if pattern else "legs")
    return pattern, phases


_FRACTION = re.compile(r"^\s*(\d+)\s*/\s*([1-9]\d*)\s*$")


def _fraction(node: Node, key: str, doc: str, default: float | None = None) -> float:
    """A fraction of the cycle: a number, or ``p/q`` as a string (``2/3``: thirds and sixths, the named patterns'
    own fractions, have no exact decimal, and the contact switches must fall exactly on the grid)."""
    form, doc = "number or fraction p/q", doc + " (a number, or p/q such as 2/3)"
    value = node.raw(key, form=form, doc=doc) if default is None else node.raw(key, default, form=form, doc=doc)
    if isinstance(value, str):
        m = _FRACTION.match(value)
        if not m:
            raise node.error(f"expected a number or a fraction p/q such as 2/3, got {value!r}", key)
        return int(m.group(1)) / int(m.group(2))
    return check_number(value, node.file, node.key_path(key))


def _motion(node: Node) -> tuple[float | None, float | None, float]:
    """The ``motion`` block: ``(speed [m/s] or None, stride [m] or None, heading [rad])``."""
    mo = node.child("motion", doc="the body's mean motion over the ground")
    if mo.has("speed_m_s") == mo.has("stride_m"):
        raise mo.error("expected exactly one of speed_m_s (mean speed) or stride_m (advance per cycle)")
    speed = stride = None
    if mo.has("speed_m_s"):
        speed = mo.number("speed_m_s", positive=True, doc="mean speed over the ground; give speed_m_s or stride_m")
    else:
        stride = mo.number("stride_m", positive=True, doc="advance per cycle; give speed_m_s or stride_m")
    heading = mo.number("heading_deg", 0.0, doc="direction of travel in the world's x-y plane: 0 the body's "
                        "forward direction, 90 to its left")
    mo.finish()
    return speed, stride, heading * DEG


def _environment(node: Node, robot: Robot) -> tuple[Robot, Environment]:
    """The water: ``current: {speed_m_s, from_deg}`` (default still water) and the ``fluid`` block's density and
    profile (:func:`~crabster_plan.model.environment.parse_fluid`). The world frame is the body's nominal frame, so
    the rotation is the identity. Not :func:`~crabster_plan.model.environment.parse_environment`: its ``body``
    block (a fixed attitude) means something else here, where the body moves."""
    vc = np.zeros(3)
    cu = node.child("current", None, doc="the current at the profile's reference height (default still water)")
    if cu is not None:
        vc = current_from(cu.number("speed_m_s", min=0.0, doc="current speed"),
                          cu.number("from_deg", 0.0, doc="bearing the water comes from, world x-y plane: 0 from "
                                    "ahead (it flows towards -x), 90 from the left"))
        cu.finish()
    robot, profile = parse_fluid(node, robot, current=False)
    current = tuple(float(v) for v in vc)
    robot = dataclasses.replace(robot, fluid=Fluid(robot.fluid.density, current))
    return robot, Environment(robot.fluid.density, current, IDENTITY, G0, profile)


def describe_gait(p: GaitProblem) -> str:
    """One line for ``crabster-plan validate``: the robot and legs, the schedule, period, motion, water, the
    body's bounds, seabed, objective and grid."""
    per = (f"period {p.period:g} s" if p.period is not None
           else f"period free in [{p.period_bounds[0]:g}, {p.period_bounds[1]:g}] s")
    if p.pattern:
        sched = f"{p.pattern} pattern (duty {p.phases[0].duty:.3g})"
    else:
        sched = "per-leg duty @ phase " + ", ".join(f"{leg.name} {ph.duty:.3g} @ {ph.phase:.3g}"
                                                    for leg, ph in zip(p.legs, p.phases, strict=True))
    mot = f"{p.speed:g} m/s" if p.speed is not None else f"stride {p.stride:g} m"
    if p.speed is not None and p.period is not None:
        mot += f" (stride {p.speed * p.period:.3g} m)"
    elif p.stride is not None and p.period is not None:
        mot += f" ({p.stride / p.period:.3g} m/s)"
    vc = np.asarray(p.environment.current_world, float)
    u = float(np.linalg.norm(vc))
    water = "still water"
    if u > 0:
        water = f"current {u:g} m/s from {bearing_from(math.degrees(math.atan2(vc[1], vc[0]))):g} deg"
    if not p.environment.profile.uniform:
        water += f" ({p.environment.profile.kind} profile)"
    obj = " + ".join(f"{w:g}*{t}" for t, w in p.objective.items())
    extra = (", baseline" if p.baseline else "") + (f", endurance to {p.endurance[0]:g} m/s" if p.endurance else "")
    return (f"{p.file}: ok: {p.name}: robot {p.robot.name}, {len(p.legs)} walking legs ({', '.join(p.leg_names)}); "
            f"{sched}; {per}; {mot} at heading {math.degrees(p.heading):g} deg; {water}; body height "
            f"{p.body_height:g} m in [{p.height_bounds[0]:g}, {p.height_bounds[1]:g}] m; mu {p.friction:g}; objective "
            f"{obj}{extra}; {p.scheme} with {p.intervals} intervals")


def is_gait_file(path: str | Path) -> bool:
    """True when the YAML file declares ``kind: gait``."""
    try:
        data = load_yaml(path)
    except InputError:
        return False
    return isinstance(data, dict) and data.get("kind") == "gait"


__all__ = ["GaitProblem", "OBJECTIVE_TERMS", "load_gait_problem", "describe_gait", "is_gait_file"]
