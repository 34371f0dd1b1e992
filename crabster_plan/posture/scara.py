"""Drag-optimal posture study: generalized fluid torque against posture (paper Sec. 4, Figs. 6-8).

The paper checks its drag model on a 3-link SCARA (Fig. 6): one joint sweeps a full turn while each joint in
turn moves at unit velocity, and the torques of all joints are plotted (Fig. 7: q3 swept; Fig. 8: q2 swept).
It reads off where the torque on joint 3 reverses and where ``|tau_1|``, ``|tau_2|`` are least, "a kind of
drag optimal posture". This module runs such studies from a YAML problem file, finds those features to
sub-grid accuracy, checks the paper's statements and writes CSV tables, PNG figures and ``summary.md``.

Every torque comes from :meth:`~crabster_plan.model.leg_model.LegModel.evaluate_fluid` (MODEL.md §5,
eq. (10)-(20)); nothing here re-derives the physics. Each sweep, 1-D or 2-D, is one batched call.

=============  ===============================================================================================
symbol         meaning
=============  ===============================================================================================
``q``          joint positions [rad] in the leg's DH convention (MODEL.md §1); YAML and outputs use degrees
``qd``         joint velocities [rad/s]; a velocity case sets some joints, the others are 0
``tau``        the swept quantity, by default ``tau_fluid``: the torque the water exerts on each joint [N m];
               ``D = -tau_fluid`` (eq. (20)). With the paper's normalisation ``rho C_D d = 1`` the values are
               torques per unit ``rho C_D d``
``flow``       water velocity relative to the body, body frame [m/s] (MODEL.md §1); 0 in the paper
=============  ===============================================================================================

Problem file (every key validated, unknown keys rejected with a near-miss hint)::

    kind                     ``postures`` (optional; tells this file from other problem kinds)
    name, description        strings (description optional)
    robot, leg               robot file, relative to the problem file; leg name (optional for one leg)
    quantity                 tau_fluid (default) | tau_drag | tau_lift | D
    flow_m_s                 [vx, vy, vz] [m/s]; default: the robot file's current
    model                    quadrature {method, n} (default exact/10), eps_m_s (default 0),
                             compare_quadratures: list of {method, n} to re-check the paper's features with
    velocities               list of {name, label, qd_rad_s: {joint: value}}
    sweeps                   list of {name, title, axes: 1 or 2 of {joint, from_deg, to_deg, step_deg},
                             posture_deg: {joint: angle} for every joint not swept, velocities: [names],
                             plot (2-D): {velocity, joints, zero_of}, save_npz (2-D): bool,
                             timing_repeats: extra timed calls of the batch (default 0)}
    paper                    list of {statement, sweep, velocity, feature, joints, at_deg, tolerance_deg
                             (angle features) | value, tolerance (constant), note}

Features of a 1-D sweep, per velocity case and joint: ``sign_change`` (angle where ``tau`` changes sign,
linear interpolation), ``min_abs`` (local minima of ``|tau|``, parabolic vertex, or the sign change when the
minimum is a zero), ``max_abs`` (global maxima of ``|tau|``) and ``constant``. Each is then refined by
evaluating the model on a 1/1000-step grid around it, which separates the model's answer from the grid's.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from crabster_plan.io.atomic import write_atomic, write_text_atomic
from crabster_plan.io.errors import InputError
from crabster_plan.io.jobs import run_jobs
from crabster_plan.io.progress import ProgressBar
from crabster_plan.io.schema import Node, _suggest
from crabster_plan.model.constants import DEG
from crabster_plan.model.hydrodynamics import QUADRATURES, RECOMMENDED, Quadrature
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.robot import Robot
from crabster_plan.posture.common import (
    check_run_args,
    csv_text,
    leg_model,
    phase,
    posture_folder,
    problem_header,
    problem_leg,
)
from crabster_plan.posture.sweep import NAME, Sweep, SweepResult, VelocityCase, joint_ref, read_axes, read_velocity_case

QUANTITIES = ("tau_fluid", "tau_drag", "tau_lift", "D")
FEATURES = ("sign_change", "min_abs", "max_abs", "constant")
ANGLE_FEATURES = ("sign_change", "min_abs", "max_abs")
MAX_STATES = 2_000_000  # ~400 B of buffers per state, so ~0.8 GB; split bigger maps into several sweeps
FLAT = 0.01  # a minimum's "flat" range: |tau| within 1 % of its least value
REFINE_POINTS = 2001  # per feature, over +-1 grid step: resolution step/1000


# --------------------------------------------------------------------------------------------------------
# problem description
# --------------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class MapPlot:
    """What a 2-D map's figure shows: ``|tau|`` of ``joints`` for case ``velocity``, and the zero line of
    ``tau`` of joint ``zero_of`` (optional)."""

    velocity: str
    joints: tuple[str, ...]
    zero_of: str | None = None


@dataclass(frozen=True)
class Claim:
    """One statement of the paper, checked against the features of a 1-D sweep. Angle features compare
    ``at_deg`` within ``tolerance_deg`` (modulo 360); ``constant`` compares the spread and, when given,
    ``value`` within ``tolerance`` [units of tau]."""

    statement: str
    sweep: str
    velocity: str
    feature: str
    joints: tuple[str, ...]
    at_deg: float | None = None
    tolerance_deg: float | None = None
    value: float | None = None
    tolerance: float = 1e-9
    note: str = ""


@dataclass(frozen=True)
class PostureProblem:
    """A validated posture study. ``flow`` [m/s] is the water velocity relative to the body (body frame)."""

    name: str
    description: str
    file: str
    robot: Robot
    leg: str
    joint_names: tuple[str, ...]
    quantity: str
    flow: tuple[float, float, float]
    quadrature: Quadrature
    eps: float
    compare_quadratures: tuple[Quadrature, ...]
    sweeps: tuple[Sweep, ...]
    claims: tuple[Claim, ...]

    def sweep(self, name: str) -> Sweep:
        for s in self.sweeps:
            if s.name == name:
                return s
        raise KeyError(name)


def _name_list(node: Node, key: str, choices: tuple[str, ...], what: str, doc: str = "") -> tuple[str, ...]:
    raw = node.raw(key, form=f"list of {what} names", doc=doc)
    if not isinstance(raw, list) or not raw:
        raise node.error(f"expected a non-empty list of {what} names", key)
    for i, v in enumerate(raw):
        if not isinstance(v, str) or v not in choices:
            hint = _suggest(v, choices) if isinstance(v, str) else ""
            raise InputError(node.file, f"{node.key_path(key)}[{i}]",
                             f"expected one of {', '.join(choices)}, got {v!r}{hint}")
    if len(set(raw)) != len(raw):
        raise node.error(f"{what} names must not repeat", key)
    return tuple(raw)


def _parse_quadrature(node: Node) -> Quadrature:
    method = node.string("method", choices=QUADRATURES, doc="quadrature along each segment")
    n = node.integer("n", 10, min=1, doc="points (strips) per segment")
    node.finish()
    return Quadrature(method, n)


def load_problem(path: str | Path) -> PostureProblem:
    """Read and validate a posture problem file (schema in the module docstring).

    Raises :class:`~crabster_plan.io.errors.InputError` naming the file, the key path and the expectation;
    errors inside the robot file name the robot file.
    """
    # kind may be left out: it lets a reader of problems/*.yaml dispatch
    path, node, name, description, robot = problem_header(path, "postures", default_kind="postures")
    leg = problem_leg(node, robot)
    leg_obj = robot.leg(leg)
    joints = leg_obj.joint_names
    quantity = node.string("quantity", "tau_fluid", choices=QUANTITIES, doc="the swept quantity: the water's "
                           "torque on the joints (total, drag or lift part) or D = -tau_fluid")
    flow = node.vector("flow_m_s", 3, tuple(robot.fluid.current), default_doc="the robot file's current",
                       doc="water velocity relative to the body, body frame")

    quadrature, eps, compare = RECOMMENDED, 0.0, ()
    model = node.child("model", None, doc="the fluid model's numerics")
    if model is not None:
        if model.has("quadrature"):
            quadrature = _parse_quadrature(model.child("quadrature", doc="strip quadrature (default exact, 10)"))
        eps = model.number("eps_m_s", 0.0, min=0.0, doc="speed smoothing (0: the exact |v|)")
        if model.has("compare_quadratures"):
            compare = tuple(_parse_quadrature(q) for q in model.children(
                "compare_quadratures", doc="other quadratures to re-check the paper's features with"))
        model.finish()

    velocities: dict[str, VelocityCase] = {}
    taken: list[str] = []
    for vn in node.children("velocities", doc="joint-velocity cases"):
        case = read_velocity_case(vn, leg_obj, taken)
        velocities[case.name] = case

    sweeps: list[Sweep] = []
    for sn in node.children("sweeps", doc="the sweeps (1 axis) and maps (2 axes)"):
        sweeps.append(_parse_sweep(sn, leg_obj, quantity, velocities, [s.name for s in sweeps]))

    claims = tuple(_parse_claim(cn, {s.name: s for s in sweeps}, joints)
                   for cn in (node.children("paper", min_len=0, doc="the paper's statements to check")
                              if node.has("paper") else []))
    node.finish()
    return PostureProblem(name=name, description=description, file=str(path), robot=robot, leg=leg,
                          joint_names=joints, quantity=quantity, flow=flow, quadrature=quadrature, eps=eps,
                          compare_quadratures=compare, sweeps=tuple(sweeps), claims=claims)


def _parse_sweep(sn: Node, leg, quantity: str, velocities: dict[str, VelocityCase], taken: list[str]) -> Sweep:
    joints = leg.joint_names
    name = sn.string("name", doc="the sweep's name (output files; letters, digits, _ or -)")
    if not NAME.match(name):
        raise sn.error("expected letters, digits, '_' or '-' (it names the output files)", "name")
    if name in taken or name == "summary":
        raise sn.error(f"sweep names must be unique and not 'summary', got {name!r}", "name")
    title = sn.string("title", name, default_doc="the name", doc="figure title")
    revolute = tuple(j.name for j in leg.joints if j.type == "revolute")
    axes = read_axes(sn, joints, allowed=revolute)
    swept = {ax.index for ax in axes}
    pn = sn.child("posture_deg", doc="the angle of every joint not swept, by joint name"
                  ) if sn.has("posture_deg") else Node({}, sn.file, sn.key_path("posture_deg"))
    posture = [0.0] * len(joints)
    for jname in list(pn.data):
        i = joint_ref(pn, str(jname), jname, joints)
        if i in swept:
            raise pn.error(f"{jname} is swept by axes; remove it here", str(jname))
        posture[i] = pn.number(jname, name="<joint name>", unit="deg", doc="the joint's angle") * DEG
    missing = [joints[i] for i in range(len(joints)) if i not in swept and joints[i] not in pn.data]
    if missing:
        raise sn.error(f"expected an angle for every joint that is not swept; missing {', '.join(missing)}",
                       "posture_deg")
    pn.finish()
    cases = tuple(velocities[v] for v in _name_list(sn, "velocities", tuple(velocities), "velocity",
                                                     doc="the velocity cases evaluated"))
    plot = None
    save_npz = False
    if len(axes) == 2:
        plot = _parse_map_plot(sn.child("plot", None, doc="the map's figure (2 axes only)"), cases, joints)
        save_npz = sn.boolean("save_npz", False, doc="also write the map as .npz (2 axes only)")
    else:
        for key in ("plot", "save_npz"):
            if sn.has(key):
                raise sn.error("applies to 2-D maps only (two axes); a 1-D sweep always writes its CSV", key)
    repeats = sn.integer("timing_repeats", 0, min=0, doc="extra timed calls of the batch (timing figures)")
    sweep = Sweep(name, axes, tuple(posture), quantity, cases, title=title, plot=plot, save_npz=save_npz,
                  timing_repeats=repeats)
    if sweep.states > MAX_STATES:
        raise sn.error(f"{sweep.states:,} states exceed the limit of {MAX_STATES:,} per sweep; use a coarser "
                       "step or split the sweep", "axes")
    sn.finish()
    return sweep


def _parse_map_plot(pn: Node | None, cases: tuple[VelocityCase, ...], joints: tuple[str, ...]) -> MapPlot:
    names = tuple(c.name for c in cases)
    if pn is None:
        return MapPlot(names[0], joints[:2])
    velocity = pn.string("velocity", names[0], choices=names, form="a velocity case's name",
                         default_doc="the sweep's first", doc="the velocity case drawn")
    sel = _name_list(pn, "joints", joints, "joint", doc="the joints drawn (default the first two)"
                     ) if pn.has("joints") else joints[:2]
    zero_of = pn.string("zero_of", choices=joints, form="a joint name", doc="draw the zero line of this "
                        "joint's torque") if pn.has("zero_of") else None
    pn.finish()
    return MapPlot(velocity, sel, zero_of)


def _parse_claim(cn: Node, sweeps: dict[str, Sweep], joints: tuple[str, ...]) -> Claim:
    statement = cn.string("statement", doc="the paper's words")
    sname = cn.string("sweep", choices=tuple(sweeps), form="a 1-D sweep's name", doc="the sweep checked")
    sweep = sweeps[sname]
    if len(sweep.axes) != 1:
        raise cn.error(f"sweep {sname!r} is a 2-D map; paper statements are checked on 1-D sweeps", "sweep")
    velocity = cn.string("velocity", choices=tuple(c.name for c in sweep.cases), form="a velocity case's name",
                         doc="the velocity case checked")
    feature = cn.string("feature", choices=FEATURES, doc="sign_change, min_abs, max_abs: an angle; constant: "
                        "the torque does not depend on the angle")
    sel = _name_list(cn, "joints", joints, "joint", doc="the joints whose torque is checked")
    note = " ".join(cn.string("note", "", doc="free text for the summary").split())
    if feature == "constant":
        value = cn.number("value", doc="the constant's value (constant; default: any)") if cn.has("value") \
            else None
        tol = cn.number("tolerance", 1e-9, positive=True, doc="tolerance on the constant (constant)")
        cn.finish()
        return Claim(statement, sname, velocity, feature, sel, value=value, tolerance=tol, note=note)
    at = cn.number("at_deg", doc="the paper's angle of the feature")
    tol_deg = cn.number("tolerance_deg", positive=True, doc="tolerance on that angle")
    cn.finish()
    return Claim(statement, sname, velocity, feature, sel, at_deg=at, tolerance_deg=tol_deg, note=note)


# --------------------------------------------------------------------------------------------------------
# features of a sampled torque curve
# --------------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Feature:
    """A feature of ``tau`` of ``joint`` for velocity case ``velocity``. ``angles_deg`` locate it (one angle
    per axis; 1-D: grid-interpolated), ``value`` is ``tau`` (constant) or ``|tau|`` there [N m]; 1-D features
    also carry the model-refined ``refined_deg`` and ``refined_value``."""

    velocity: str
    joint: str
    kind: str
    angles_deg: tuple[float, ...]
    value: float
    note: str = ""
    refined_deg: float | None = None
    refined_value: float | None = None

    @property
    def angle(self) -> float:
        """The best 1-D estimate [deg]: refined when available."""
        return self.refined_deg if self.refined_deg is not None else self.angles_deg[0]

    @property
    def is_global(self) -> bool:
        """A global (not merely local) extreme; :func:`curve_features` puts this first in ``note``."""
        return self.note.startswith("global")

    @property
    def at_zero(self) -> bool:
        """A least ``|tau|`` that is a sign change (``|tau| = 0``)."""
        return "sign change" in self.note


def _crossing(t0: float, t1: float, y0: float, y1: float) -> float:
    return t0 + (t1 - t0) * y0 / (y0 - y1)


def _vertex(t: float, h: float, am: float, a0: float, ap: float) -> tuple[float, float]:
    """Vertex of the parabola through (t-h, am), (t, a0), (t+h, ap)."""
    den = am - 2.0 * a0 + ap
    if den == 0.0:
        return t, a0
    d = 0.5 * (am - ap) / den
    return t + d * h, a0 - 0.25 * (am - ap) * d


def curve_features(theta_deg: np.ndarray, y: np.ndarray,
                   wrap: str = "") -> list[tuple[str, float, float, str]]:
    """Features ``(kind, angle_deg, value, note)`` of ``y`` sampled on the uniform grid ``theta_deg``.

    ``wrap`` as :attr:`~crabster_plan.posture.sweep.Axis.wrap`: with ``"closed"`` the last sample repeats the
    first and is dropped; a periodic curve has neighbours across the ends. Values within ``1e-12 max|y|`` of
    zero count as zero, so round-off never creates a sign change.
    """
    theta = np.asarray(theta_deg, float)
    y = np.asarray(y, float)
    scale = float(np.max(np.abs(y))) if y.size else 0.0
    if np.ptp(y) <= 1e-9 * scale + 1e-15:
        return [("constant", math.nan, float(np.mean(y)), f"spread {np.ptp(y):.3g}")]
    if wrap == "closed":
        theta, y = theta[:-1], y[:-1]
    periodic = wrap in ("closed", "open")
    h = float(theta[1] - theta[0])
    period = h * len(theta)
    y = np.where(np.abs(y) <= 1e-12 * scale, 0.0, y)
    a = np.abs(y)
    M = len(y)
    out: list[tuple[str, float, float, str]] = []

    def nb(i: int) -> tuple[int | None, int | None, float]:
        """Neighbour indices (None past an open end) and the angle of i's right neighbour."""
        if periodic:
            return (i - 1) % M, (i + 1) % M, theta[i] + h
        return (i - 1 if i > 0 else None), (i + 1 if i < M - 1 else None), theta[i] + h

    def norm(t: float) -> float:
        return float(theta[0] + (t - theta[0]) % period) if periodic else float(t)

    for i in range(M):
        p, n, tn = nb(i)
        if n is not None and y[i] * y[n] < 0:
            out.append(("sign_change", norm(_crossing(theta[i], tn, y[i], y[n])), 0.0,
                        "+ to -" if y[i] > 0 else "- to +"))
        elif y[i] == 0 and p is not None and n is not None and y[p] * y[n] < 0:
            out.append(("sign_change", norm(theta[i]), 0.0, "+ to -" if y[p] > 0 else "- to +"))
    amin, amax = float(a.min()), float(a.max())
    for i in range(M):
        p, n, _ = nb(i)
        left = a[p] if p is not None else math.inf
        right = a[n] if n is not None else math.inf
        if a[i] < left and a[i] <= right:
            where = "global" if a[i] <= amin + 1e-9 * scale else "local"
            if p is None or n is None:
                out.append(("min_abs", float(theta[i]), float(a[i]), f"{where}, at the end of the sweep"))
            elif y[i] == 0 or y[p] * y[n] < 0:
                j, k, t0 = (i, n, theta[i]) if y[i] * y[n] <= 0 and y[i] != 0 else (p, i, theta[i] - h)
                t = theta[i] if y[i] == 0 else _crossing(t0, t0 + h, y[j], y[k])
                out.append(("min_abs", norm(t), 0.0, f"{where}, at a sign change"))
            else:
                t, v = _vertex(theta[i], h, a[p], a[i], a[n])
                out.append(("min_abs", norm(t), v, where))
        left = a[p] if p is not None else -math.inf
        right = a[n] if n is not None else -math.inf
        if a[i] >= amax - 1e-9 * scale and a[i] > left and a[i] >= right:
            if p is None or n is None:
                out.append(("max_abs", float(theta[i]), float(a[i]), "global, at the end of the sweep"))
            else:
                t, v = _vertex(theta[i], h, a[p], a[i], a[n])
                out.append(("max_abs", norm(t), v, "global"))
    return out


def angle_diff(a: float, b: float) -> float:
    """``a - b`` [deg] wrapped into [-180, 180)."""
    return (a - b + 180.0) % 360.0 - 180.0


# --------------------------------------------------------------------------------------------------------
# evaluation
# --------------------------------------------------------------------------------------------------------

def _evaluate(problem: PostureProblem, model: LegModel, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    return model.evaluate_fluid(q, qd, problem.flow, problem.eps)[problem.quantity]


def solve_sweep(problem: PostureProblem, sweep: Sweep, quadrature: Quadrature | None = None,
                refine: bool = True) -> SweepResult:
    """Evaluate ``sweep`` in one batched model call and find its features.

    The grid's postures ``q`` [rad] (first axis slowest) are tiled once per velocity case, so all
    ``cases x grid`` states go to :meth:`LegModel.evaluate_fluid` together. 1-D features are refined with a
    second batched call on a 1/1000-step grid around each (``refine=False`` skips it).
    """
    start = time.perf_counter()
    quadrature = quadrature or problem.quadrature
    model = leg_model(problem.robot, problem.leg, quadrature)
    n, cases, shape = len(problem.joint_names), sweep.cases, sweep.shape
    q = sweep.points()
    G = q.shape[1]
    qd = np.repeat(np.array([c.qd for c in cases], float).T, G, axis=1)
    Q = np.tile(q, (1, len(cases)))
    t0 = time.perf_counter()
    out = _evaluate(problem, model, Q, qd)
    eval_seconds = time.perf_counter() - t0
    # The first call of a batch size also allocates its buffers; repeats time the evaluation alone.
    warm = []
    for _ in range(sweep.timing_repeats):
        t0 = time.perf_counter()
        _evaluate(problem, model, Q, qd)
        warm.append(time.perf_counter() - t0)
    tau = out.reshape(n, len(cases), *shape).swapaxes(0, 1)
    if len(sweep.axes) == 1:
        features = _features_1d(problem, sweep, model, tau, refine)
    else:
        features = _features_map(problem, sweep, tau)
    return SweepResult(sweep.names, sweep.grids, tau, time.perf_counter() - start, sweep=sweep,
                       base=np.asarray(sweep.base, float), index=tuple(ax.index for ax in sweep.axes),
                       joints=problem.joint_names, features=tuple(features), quadrature=quadrature,
                       eval_seconds=eval_seconds, warm_eval_seconds=min(warm) if warm else None)


def _features_1d(problem: PostureProblem, sweep: Sweep, model: LegModel, tau: np.ndarray,
                 refine: bool) -> list[Feature]:
    ax = sweep.axes[0]
    theta = ax.values
    found = [Feature(c.name, jn, kind, (t,), v, note)
             for ci, c in enumerate(sweep.cases) for j, jn in enumerate(problem.joint_names)
             for kind, t, v, note in curve_features(theta, tau[ci, j], ax.wrap)]
    todo = [f for f in found if f.kind != "constant"]
    if not refine or not todo:
        return found
    # All refinement grids go into one batched call: +-1 step around each estimate, clipped to an open sweep.
    lo_lim, hi_lim = (-math.inf, math.inf) if ax.wrap else (ax.start, ax.stop)
    offs = np.linspace(-ax.step, ax.step, REFINE_POINTS)
    dense = np.clip(np.array([f.angles_deg[0] for f in todo])[:, None] + offs, lo_lim, hi_lim)
    q = np.repeat(np.asarray(sweep.base, float)[:, None], dense.size, axis=1)
    q[ax.index] = dense.ravel() * DEG
    case_of = {c.name: c for c in sweep.cases}
    qd = np.repeat(np.array([case_of[f.velocity].qd for f in todo], float).T, REFINE_POINTS, axis=1)
    ys = _evaluate(problem, model, q, qd)
    refined = {}
    for k, f in enumerate(todo):
        j = problem.joint_names.index(f.joint)
        y = ys[j, k * REFINE_POINTS:(k + 1) * REFINE_POINTS]
        cands = [(t, v) for kind, t, v, _ in curve_features(dense[k], y) if kind == f.kind]
        if f.kind == "max_abs" and not cands:
            # At a clipped end the maximum is the end itself.
            i = int(np.argmax(np.abs(y)))
            cands = [(float(dense[k, i]), float(abs(y[i])))]
        if cands:
            t, v = min(cands, key=lambda c: abs(angle_diff(c[0], f.angles_deg[0])))
            refined[id(f)] = (float(ax.start + (t - ax.start) % 360.0) if ax.wrap else t, v)
    return [Feature(f.velocity, f.joint, f.kind, f.angles_deg, f.value, f.note, *refined[id(f)])
            if id(f) in refined else f for f in found]


def _features_map(problem: PostureProblem, sweep: Sweep, tau: np.ndarray) -> list[Feature]:
    """Global extremes of ``|tau|`` on the grid (no refinement: the map is for overview)."""
    feats = []
    for ci, c in enumerate(sweep.cases):
        for j, jn in enumerate(problem.joint_names):
            y = tau[ci, j]
            scale = float(np.max(np.abs(y)))
            if np.ptp(y) <= 1e-9 * scale + 1e-15:
                feats.append(Feature(c.name, jn, "constant", (math.nan,) * 2, float(np.mean(y))))
                continue
            for kind, idx in (("min_abs", np.argmin(np.abs(y))), ("max_abs", np.argmax(np.abs(y)))):
                ij = np.unravel_index(idx, y.shape)
                angles = tuple(float(ax.values[i]) for ax, i in zip(sweep.axes, ij, strict=True))
                count = int(np.sum(np.abs(np.abs(y) - abs(y[ij])) <= 1e-9 * scale))
                feats.append(Feature(c.name, jn, kind, angles, float(abs(y[ij])),
                                     f"global; {count} grid point(s) within 1e-9 relative" if count > 1
                                     else "global"))
    return feats


def _solve_job(problem: PostureProblem, index: int) -> SweepResult:
    return solve_sweep(problem, problem.sweeps[index])


def solve_all(problem: PostureProblem, workers: int = 1, progress: bool = True) -> list[SweepResult]:
    """Solve every sweep; ``workers > 1`` runs sweeps in that many processes
    (:func:`~crabster_plan.io.jobs.run_jobs`). Progress goes to stderr when there are several sweeps."""
    total = len(problem.sweeps)
    with ProgressBar(total, "postures", "sweep", progress and total > 1) as bar:
        return run_jobs(_solve_job, [(problem, i) for i in range(total)], workers,
                        lambda _k, _i, r: bar.update(f"{r.sweep.name}: {r.sweep.states:,} states, model "
                                                     f"{r.eval_seconds:.3f} s, sweep {r.seconds:.2f} s"))


# --------------------------------------------------------------------------------------------------------
# checks against the paper
# --------------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ClaimCheck:
    """The outcome of one claim for one joint. ``ours_deg`` [deg] is the matched feature (grid-interpolated),
    ``refined_deg`` the model-refined one, ``diff_deg = refined - paper`` (mod 360)."""

    claim: Claim
    joint: str
    ok: bool
    ours_deg: float | None = None
    refined_deg: float | None = None
    diff_deg: float | None = None
    value: float | None = None
    detail: str = ""
    elsewhere: str = ""
    elsewhere_at: tuple[str, str, float] | None = None  # (sweep, velocity case, angle) of that match
    sensitivity: tuple[tuple[str, float | None], ...] = ()


def _nearest(feats: list[Feature], at: float) -> Feature | None:
    return min(feats, key=lambda f: abs(angle_diff(f.angle, at))) if feats else None


def check_claims(problem: PostureProblem, results: list[SweepResult], sensitivity: bool = True,
                 progress: bool = False) -> list[ClaimCheck]:
    """Check each of the paper's statements against the computed features.

    A claim that fails also reports the nearest feature of the same kind and joint in every other 1-D sweep
    and velocity case (where the paper's statement would hold instead). With ``sensitivity``, angle claims
    are re-computed with each of the problem's ``compare_quadratures`` (the paper's s-strip rule).
    """
    by_name = {r.sweep.name: r for r in results}
    one_d = [r for r in results if len(r.sweep.axes) == 1]
    alt: dict[tuple[str, Quadrature], SweepResult] = {}
    if sensitivity and problem.compare_quadratures:
        needed = sorted({c.sweep for c in problem.claims if c.feature in ANGLE_FEATURES})
        for k, (qu, sname) in enumerate([(qu, s) for qu in problem.compare_quadratures for s in needed], 1):
            alt[(sname, qu)] = solve_sweep(problem, problem.sweep(sname), qu, refine=False)
            if progress:
                print(f"postures: quadrature check [{k}/{len(problem.compare_quadratures) * len(needed)}] "
                      f"{sname} with {qu.label}", file=sys.stderr, flush=True)
    checks = []
    for c in problem.claims:
        res = by_name[c.sweep]
        for jn in c.joints:
            if c.feature == "constant":
                checks.append(_check_constant(c, jn, res))
                continue
            feats = res.find(c.velocity, jn, c.feature)
            f = _nearest(feats, c.at_deg)
            if f is None:
                const = res.find(c.velocity, jn, "constant")
                i, j = res.case(c.velocity), res.joints.index(jn)
                y = res.value[i, j]
                why = (f"tau_{jn} is constant ({const[0].value:.6g})" if const else
                       f"tau_{jn} keeps one sign over the whole sweep ({y.min():.6g} to {y.max():.6g})"
                       if c.feature == "sign_change" else f"no {c.feature} of tau_{jn} in this sweep")
                check = ClaimCheck(c, jn, False, detail=why)
            else:
                d = angle_diff(f.angle, c.at_deg)
                at = f"at {f.angle:.2f} deg"
                detail = {"sign_change": f"sign {f.note} {at}",
                          "min_abs": f"{f.note} minimum of abs(tau) {_best_value(f):.4g} {at}",
                          "max_abs": f"{f.note} maximum of abs(tau) {_best_value(f):.4g} {at}"}[c.feature]
                if c.feature == "min_abs" and _best_value(f) > 0:
                    y = res.value[res.case(c.velocity), res.joints.index(jn)]
                    lo, hi = _flat_range(res.sweep.axes[0].values, np.abs(y), f.angle, _best_value(f))
                    detail += f", within {100 * FLAT:g} % of it from {lo:.0f} to {hi:.0f} deg"
                check = ClaimCheck(c, jn, abs(d) <= c.tolerance_deg, f.angles_deg[0], f.refined_deg, d,
                                   f.refined_value if f.refined_value is not None else f.value, detail)
            if not check.ok:
                others = [(r.sweep.name, v.name, g) for r in one_d for v in r.sweep.cases
                          if (r.sweep.name, v.name) != (c.sweep, c.velocity)
                          for g in r.find(v.name, jn, c.feature)]
                if others:
                    sname, vname, g = min(others, key=lambda o: abs(angle_diff(o[2].angle, c.at_deg)))
                    check = replace(check, elsewhere_at=(sname, vname, g.angle),
                                    elsewhere=f"{sname} / {vname}: {g.angle:.2f} deg "
                                                     f"({angle_diff(g.angle, c.at_deg):+.2f}; {g.note})")
            sens = []
            for qu in problem.compare_quadratures:
                r = alt.get((c.sweep, qu))
                if r is not None:
                    g = _nearest(r.find(c.velocity, jn, c.feature), c.at_deg)
                    sens.append((qu.label, None if g is None else g.angle))
            checks.append(replace(check, sensitivity=tuple(sens)))
    return checks


def _flat_range(theta: np.ndarray, a: np.ndarray, at: float, least: float) -> tuple[float, float]:
    """The grid interval around ``at`` where ``a <= (1 + FLAT) least``: how sharply a minimum is defined,
    hence how well it can be read off a plot."""
    k = int(np.argmin(np.abs(theta - at)))
    inside = a <= (1 + FLAT) * least
    lo = hi = k
    while lo > 0 and inside[lo - 1]:
        lo -= 1
    while hi < len(a) - 1 and inside[hi + 1]:
        hi += 1
    return float(theta[lo]), float(theta[hi])


def _check_constant(c: Claim, jn: str, res: SweepResult) -> ClaimCheck:
    y = res.value[res.case(c.velocity), res.joints.index(jn)]
    spread, mean = float(np.ptp(y)), float(np.mean(y))
    ok = spread <= c.tolerance and (c.value is None or abs(mean - c.value) <= c.tolerance)
    detail = f"value {mean:.12g}, spread {spread:.3g} over the sweep"
    if c.value is not None:
        detail += f"; expected {c.value:g}"
    return ClaimCheck(c, jn, ok, value=mean, detail=detail)


# --------------------------------------------------------------------------------------------------------
# 2-D maps against the 1-D sweeps that lie in them
# --------------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class SliceCheck:
    """1-D sweep ``line`` lies in map ``map``: along map axis ``varying`` (0 or 1) at ``fixed_deg`` of the
    other axis. ``max_abs_diff`` [N m] compares the common velocity cases at ``points`` common angles."""

    line: str
    map: str
    varying: int
    fixed_joint: str
    fixed_deg: float
    points: int
    cases: tuple[str, ...]
    max_abs_diff: float


def _grid_index(grid_deg: np.ndarray, value_deg: float) -> int | None:
    d = np.abs((grid_deg - value_deg + 180.0) % 360.0 - 180.0)
    i = int(np.argmin(d))
    return i if d[i] < 1e-9 else None


def map_slices(results: list[SweepResult]) -> list[SliceCheck]:
    """Every (1-D sweep, 2-D map) pair where the sweep is a line of the map; angles match modulo 360."""
    out = []
    for m in results:
        if len(m.sweep.axes) != 2:
            continue
        on_map = [a.index for a in m.sweep.axes]
        for r in results:
            if len(r.sweep.axes) != 1 or r.sweep.axes[0].index not in on_map:
                continue
            ax = r.sweep.axes[0]
            varying = on_map.index(ax.index)
            other = m.sweep.axes[1 - varying]
            held = [i for i in range(len(r.joints)) if i not in on_map]
            if any(abs(angle_diff(r.sweep.base[i] / DEG, m.sweep.base[i] / DEG)) > 1e-9 for i in held):
                continue
            ko = _grid_index(other.values, r.sweep.base[other.index] / DEG)
            if ko is None:
                continue
            idx = [_grid_index(m.sweep.axes[varying].values, t) for t in ax.values]
            keep = [i for i, x in enumerate(idx) if x is not None]
            if not keep:
                continue
            along = [idx[i] for i in keep]
            diffs, cases = [], []
            for ci, c in enumerate(r.sweep.cases):
                mc = [k for k, v in enumerate(m.sweep.cases) if v.qd == c.qd]
                if not mc:
                    continue
                grid = m.value[mc[0]]
                sl = grid[:, along, ko] if varying == 0 else grid[:, ko, along]
                diffs.append(float(np.max(np.abs(sl - r.value[ci][:, keep]))))
                cases.append(c.name)
            if cases:
                out.append(SliceCheck(r.sweep.name, m.sweep.name, varying, other.name,
                                      float(other.values[ko]), len(keep), tuple(cases), max(diffs)))
    return out


# --------------------------------------------------------------------------------------------------------
# outputs
# --------------------------------------------------------------------------------------------------------

def _g(x: float, digits: int = 10) -> str:
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x + 0.0:.{digits}g}"


def sweep_table(result: SweepResult, quantity: str) -> str:
    """CSV of a 1-D sweep: ``angle_deg`` [deg] of the swept joint, then ``<quantity>_<joint>__<case>`` [N m]
    for each velocity case and joint."""
    theta = result.sweep.axes[0].values
    header = ["angle_deg"] + [f"{quantity}_{j}__{c.name}"
                              for c in result.sweep.cases for j in result.joints]
    rows = [header]
    for k, t in enumerate(theta):
        rows.append([_g(t, 8)] + [_g(result.value[ci, j, k]) for ci in range(len(result.sweep.cases))
                                  for j in range(len(result.joints))])
    return csv_text(rows)


def feature_table(result: SweepResult) -> str:
    """CSV of the features: 1-D sweeps ``angle_deg`` (grid) and ``refined_angle_deg``; maps one angle column
    per axis. ``value`` is ``|tau|`` (``tau`` for ``constant``) [N m]."""
    axes = result.sweep.axes
    if len(axes) == 1:
        rows = [["velocity", "joint", "feature", "angle_deg", "refined_angle_deg", "value", "refined_value",
                 "note"]]
        rows += [[f.velocity, f.joint, f.kind, _g(f.angles_deg[0], 8), _g(f.refined_deg, 8), _g(f.value),
                  _g(f.refined_value), f.note] for f in result.features]
    else:
        rows = [["velocity", "joint", "feature"] + [f"{a.name}_deg" for a in axes] + ["value", "note"]]
        rows += [[f.velocity, f.joint, f.kind] + [_g(a, 8) for a in f.angles_deg] + [_g(f.value), f.note]
                 for f in result.features]
    return csv_text(rows)


def _write_npz(path: Path, result: SweepResult, quantity: str) -> Path:
    arrays = {f"{a.name}_deg": a.values for a in result.sweep.axes}
    arrays[quantity] = result.value
    arrays["velocity_cases"] = np.array([c.name for c in result.sweep.cases])
    arrays["joints"] = np.array(result.joints)
    return write_atomic(path, lambda p: np.savez_compressed(p, **arrays))


def _normalisation(problem: PostureProblem) -> str:
    ks = set()
    for j in problem.robot.leg(problem.leg).joints:
        for s in j.segments:
            d = s.section.drag
            ks.add(round(problem.robot.fluid.density * d.value * s.section.drag_width, 12)
                   if d.model == "constant" else None)
    if len(ks) == 1 and None not in ks:
        k = ks.pop()
        return f"rho C_D d = {k:g} kg/m^2 for every segment" + (
            ", so the torques are per unit rho C_D d" if k == 1 else "")
    return "per-segment rho C_D d from the robot file"


def _fmt_angle(x: float | None, digits: int = 2) -> str:
    return "—" if x is None else f"{x:.{digits}f}"


def summary_markdown(problem: PostureProblem, results: list[SweepResult], checks: list[ClaimCheck],
                     slices: list[SliceCheck], files: list[str]) -> str:
    """The report: the paper's statements against our features, their sensitivity to the strip rule, every
    sweep's features, timings and the map's consistency with the 1-D sweeps."""
    L: list[str] = []
    L.append(f"# Posture study `{problem.name}`\n")
    if problem.description:
        L.append(" ".join(problem.description.split()) + "\n")
    qlabel = {"tau_fluid": "the torque the water exerts on each joint (`D = -tau_fluid`, eq. (20))",
              "tau_drag": "the drag part of the fluid torque",
              "tau_lift": "the lift part of the fluid torque",
              "D": "the hydrodynamic term of eq. (1), `D = -tau_fluid`"}[problem.quantity]
    L.append(f"- Problem `{problem.file}`, robot `{problem.robot.name}` (`{problem.robot.file}`), leg "
             f"`{problem.leg}`.")
    L.append(f"- Quantity `{problem.quantity}`: {qlabel} [N m]; {_normalisation(problem)}. Velocity cases "
             "are unit joint velocities [rad/s]: " + "; ".join(
                 f"`{c.name}` = {c.label}" for c in _all_cases(problem)) + ".")
    L.append(f"- Water velocity relative to the body (body frame) {tuple(problem.flow)} m/s; quadrature "
             f"`{problem.quadrature.label}`, eps = {problem.eps:g} m/s. Angles in degrees.")
    L.append("- \"ours (grid)\" interpolates the sweep's grid; \"ours (refined)\" re-evaluates the model on "
             "a grid 1000 times finer around each feature.\n")

    L.append("## The paper's statements\n")
    L.append("| # | paper (Sec. 4) | joint | feature | paper [deg] | ours (grid) | ours (refined) | diff | "
             "holds? |")
    L.append("|---|---|---|---|---|---|---|---|---|")
    claim_no = {id(c): i + 1 for i, c in enumerate(problem.claims)}
    for ch in checks:
        c = ch.claim
        if c.feature == "constant":
            paper = "constant" + (f" = {c.value:g}" if c.value is not None else "")
            ours = f"{ch.value:.6g}" if ch.value is not None else "—"
            cells = [paper, ours, ours, "—"]
        else:
            cells = [f"{c.at_deg:g} ± {c.tolerance_deg:g}", _fmt_angle(ch.ours_deg),
                     _fmt_angle(ch.refined_deg), "—" if ch.diff_deg is None else f"{ch.diff_deg:+.2f}"]
        statement = c.statement.replace("|", "\\|")  # a bare | would end the table cell
        L.append(f"| {claim_no[id(c)]} | {statement} | {ch.joint} | `{c.feature}` | " + " | ".join(cells)
                 + f" | {'yes' if ch.ok else '**no**'} |")
    L.append("")
    held = sum(ch.ok for ch in checks)
    missed = [ch for ch in checks if not ch.ok]
    verdict = f"{held} of {len(checks)} checks hold within the stated tolerance."
    if missed:
        verdict += " Not reproduced: " + "; ".join(
            f"#{claim_no[id(ch.claim)]} {ch.joint} ("
            + (f"ours {ch.refined_deg if ch.refined_deg is not None else ch.ours_deg:.2f} deg"
               if ch.ours_deg is not None else "no such feature in this sweep")
            + (f", but {ch.elsewhere.split(' (')[0]}" if ch.elsewhere else "") + ")" for ch in missed) + "."
    L.append(verdict + "\n")
    L.append("Notes:\n")
    for i, c in enumerate(problem.claims, start=1):
        parts = []
        for ch in (x for x in checks if x.claim is c):
            s = f"{ch.joint}: {ch.detail}" if ch.detail else ch.joint
            if ch.elsewhere:
                s += (f"; nearest `{c.feature}` of tau_{ch.joint} in the other sweeps and cases: "
                      f"{ch.elsewhere}")
            parts.append(s)
        line = f"{i}. `{c.sweep}` / `{c.velocity}`. " + "; ".join(parts) + "."
        if c.note:
            line += f" {c.note}"
        L.append(line)
    L.append("")
    L += _optimal_posture_lines(checks, results)
    L += _sensitivity_lines(problem, checks)

    L.append("## Features of the sweeps\n")
    for r in results:
        if len(r.sweep.axes) != 1:
            continue
        ax = r.sweep.axes[0]
        L.append(f"### `{r.sweep.name}`: {r.sweep.title}\n")
        held = ", ".join(f"{j} = {r.sweep.base[i] / DEG:g}"
                         for i, j in enumerate(r.joints) if i != ax.index)
        L.append(f"{ax.name} from {ax.start:g} to {ax.stop:g} deg in steps of {ax.step:g}; {held}. "
                 "Angles refined; `|tau|` in brackets.\n")
        L.append("| velocity | joint | sign changes [deg] | least abs(tau) [deg] | greatest abs(tau) [deg] |")
        L.append("|---|---|---|---|---|")
        for c in r.sweep.cases:
            for j in r.joints:
                const = r.find(c.name, j, "constant")
                if const:
                    L.append(f"| {c.name} | {j} | constant {const[0].value:.6g} | | |")
                    continue
                sc = ", ".join(f"{f.angle:.2f}" for f in r.find(c.name, j, "sign_change")) or "none"
                mins = [f for f in r.find(c.name, j, "min_abs") if f.is_global]
                maxs = r.find(c.name, j, "max_abs")
                L.append(f"| {c.name} | {j} | {sc} | {_angles_and_value(mins)} | {_angles_and_value(maxs)} |")
        L.append("")
    grid_err = [abs(angle_diff(f.refined_deg, f.angles_deg[0])) for r in results if len(r.sweep.axes) == 1
                for f in r.features if f.refined_deg is not None and f.kind != "max_abs"]
    if grid_err:
        L.append(f"Largest difference between the grid estimate and the refined angle over all sign changes "
                 f"and minima: {max(grid_err):.4f} deg, so the grid step does not limit these numbers.\n")

    L.append("## Sweeps and timing\n")
    L.append("Wall-clock times of this run (they vary with the machine and its load). The first call of a "
             "batch size also allocates its buffers; a repeated call (when `timing_repeats` > 0) times the "
             "evaluation alone.\n")
    L.append("| sweep | axes | velocity cases | states | one batched model call [s] | per state [us] | "
             "repeated call [s] | whole sweep [s] |")
    L.append("|---|---|---|---|---|---|---|---|")
    for r in results:
        axes = " × ".join(f"{a.name} {a.start:g}..{a.stop:g} step {a.step:g} ({a.count})"
                          for a in r.sweep.axes)
        warm = "—" if r.warm_eval_seconds is None else f"{r.warm_eval_seconds:.3f}"
        L.append(f"| `{r.sweep.name}` | {axes} | {len(r.sweep.cases)} | {r.sweep.states:,} | "
                 f"{r.eval_seconds:.3f} | {1e6 * r.eval_seconds / r.sweep.states:.2f} | {warm} | "
                 f"{r.seconds:.2f} |")
    L.append("")
    maps = [r for r in results if len(r.sweep.axes) == 2]
    if maps:
        L.append("## 2-D maps\n")
        for m in maps:
            a0, a1 = m.sweep.axes
            warm = "" if m.warm_eval_seconds is None else (
                f"; a repeated call takes {m.warm_eval_seconds:.3f} s "
                f"({1e6 * m.warm_eval_seconds / m.sweep.states:.2f} us per state)")
            L.append(f"`{m.sweep.name}`: {a0.count} × {a1.count} postures × {len(m.sweep.cases)} "
                     f"velocity cases = {m.sweep.states:,} states in one batched call: "
                     f"{m.eval_seconds:.3f} s ({1e6 * m.eval_seconds / m.sweep.states:.2f} us per state, "
                     f"first call{warm}).\n")
            for s in (x for x in slices if x.map == m.sweep.name):
                L.append(f"- `{s.line}` is the line {s.fixed_joint} = {s.fixed_deg:g} of the map: "
                         f"{s.points} angles × {len(s.cases)} cases agree to max abs difference "
                         f"{s.max_abs_diff:.3g} N m.")
            for f in m.features:
                if f.kind == "min_abs" and m.sweep.plot and f.velocity == m.sweep.plot.velocity \
                        and f.joint in m.sweep.plot.joints:
                    at = ", ".join(f"{a.name} = {v:g}"
                                   for a, v in zip(m.sweep.axes, f.angles_deg, strict=True))
                    L.append(f"- least abs(tau_{f.joint}) for `{f.velocity}` over the whole map: "
                             f"{f.value:.4g} at {at} ({f.note}).")
            L.append("")
    L.append("## Files\n")
    L += [f"- `{f}`" for f in files]
    L.append("")
    return "\n".join(L)


def _best_value(f: Feature) -> float:
    return f.refined_value if f.refined_value is not None else f.value


def _angles_and_value(feats: list[Feature]) -> str:
    if not feats:
        return ""
    return ", ".join(f"{f.angle:.2f}" for f in feats) + f" ({_best_value(feats[0]):.4g})"


def _all_cases(problem: PostureProblem) -> list[VelocityCase]:
    seen: dict[str, VelocityCase] = {}
    for s in problem.sweeps:
        for c in s.cases:
            seen.setdefault(c.name, c)
    return list(seen.values())


def _optimal_posture_lines(checks: list[ClaimCheck], results: list[SweepResult]) -> list[str]:
    """Does the reversal of one torque coincide with the minima of the others (the paper's "drag optimal
    posture")? Groups claims of one sweep, case and paper angle. When the reversal is missing from the claimed
    sweep but found in another sweep or case, the minima there are compared with it as well."""
    by_name = {r.sweep.name: r for r in results}
    L = []
    groups: dict[tuple, list[ClaimCheck]] = {}
    for ch in checks:
        if ch.claim.feature in ("sign_change", "min_abs"):
            groups.setdefault((ch.claim.sweep, ch.claim.velocity, ch.claim.at_deg), []).append(ch)
    for (sweep, vel, at), chs in groups.items():
        rev = [c for c in chs if c.claim.feature == "sign_change" and c.refined_deg is not None]
        mins = [c for c in chs if c.claim.feature == "min_abs" and c.refined_deg is not None]
        if not mins:
            continue
        if not L:
            L.append("## Drag-optimal posture: do the reversal and the minima coincide?\n")
        s = f"- `{sweep}` / `{vel}` (paper: about {at:g} deg): "
        if rev:
            r = rev[0]
            s += f"tau_{r.joint} reverses at {r.refined_deg:.2f}; " + "; ".join(
                f"abs(tau_{m.joint}) is least at {m.refined_deg:.2f} "
                f"({angle_diff(m.refined_deg, r.refined_deg):+.2f} from the reversal)" for m in mins) + "."
        else:
            s += "no reversal of the claimed torque; " + "; ".join(
                f"abs(tau_{m.joint}) is least at {m.refined_deg:.2f}" for m in mins) + "."
            moved = [c for c in chs if c.claim.feature == "sign_change" and c.elsewhere_at is not None]
            if moved:
                sname, vname, t = moved[0].elsewhere_at
                other = by_name[sname]
                parts = []
                for m in mins:
                    g = _nearest([f for f in other.find(vname, m.joint, "min_abs")
                                  if f.is_global], t)
                    if g is not None:
                        parts.append(f"abs(tau_{m.joint}) is least at {g.angle:.2f} "
                                     f"({angle_diff(g.angle, t):+.2f})")
                s += (f" Where tau_{moved[0].joint} does reverse near {at:g} deg, in `{sname}` / `{vname}` "
                      f"at {t:.2f}: " + ("; ".join(parts) or "no minima of the other torques") + ".")
        L.append(s)
    if L:
        L.append("")
    return L


def _sensitivity_lines(problem: PostureProblem, checks: list[ClaimCheck]) -> list[str]:
    rows = [ch for ch in checks if ch.sensitivity]
    if not rows:
        return []
    labels = [lab for lab, _ in rows[0].sensitivity]
    L = ["## Sensitivity to the paper's strip rule (eq. (11)-(12))\n",
         "The paper sums s equal strips, one point at each strip's outer end, and does not state s. The same "
         "features (grid estimate) with that rule, next to the closed-form integral:\n",
         f"| # | joint | feature | paper | {problem.quadrature.label} | " + " | ".join(labels) + " |",
         "|---|---|---|---|---|" + "---|" * len(labels)]
    claim_no = {id(c): i + 1 for i, c in enumerate(problem.claims)}
    for ch in rows:
        cells = [_fmt_angle(ch.refined_deg, 1)] + [_fmt_angle(v, 1) for _, v in ch.sensitivity]
        L.append(f"| {claim_no[id(ch.claim)]} | {ch.joint} | `{ch.claim.feature}` | {ch.claim.at_deg:g} | "
                 + " | ".join(cells) + " |")
    L.append("")
    for ch in rows:
        tol = ch.claim.tolerance_deg
        closer = [(lab, v) for lab, v in ch.sensitivity if v is not None
                  and abs(angle_diff(v, ch.claim.at_deg)) < (abs(ch.diff_deg) if ch.diff_deg is not None
                                                             else math.inf) - 1e-6]
        if not closer:
            continue
        lab, v = min(closer, key=lambda lv: abs(angle_diff(lv[1], ch.claim.at_deg)))
        held = "within" if abs(angle_diff(v, ch.claim.at_deg)) <= tol else "outside"
        L.append(f"- #{claim_no[id(ch.claim)]} {ch.joint}: the strip rule moves the `{ch.claim.feature}` "
                 f"toward the paper's {ch.claim.at_deg:g} deg; closest with {lab}: {v:.1f} deg ({held} the "
                 f"±{tol:g} tolerance).")
    if L[-1] != "":
        L.append("")
    return L


@dataclass(frozen=True, eq=False)
class PostureReport:
    """What :func:`run` computed and wrote."""

    problem: PostureProblem
    results: tuple[SweepResult, ...]
    checks: tuple[ClaimCheck, ...]
    slices: tuple[SliceCheck, ...]
    files: tuple[Path, ...]


def run(problem_path: str | Path, output_dir: str | Path, workers: int = 1,
                 progress: bool = True) -> PostureReport:
    """Run a posture study and write its outputs (all atomically) to ``output_dir``.

    Per 1-D sweep ``<name>.csv`` (:func:`sweep_table`), ``<name>_features.csv`` and ``<name>.png`` (one
    panel per velocity case, like the paper's Figs. 7-8); per 2-D map ``<name>_features.csv``, a heat map
    ``<name>.png`` and, with ``save_npz``, ``<name>.npz``; and ``summary.md``. ``workers > 1`` solves sweeps
    in parallel processes.
    """
    out = check_run_args(workers, output_dir)
    folder = posture_folder(out)
    problem = load_problem(problem_path)
    results = solve_all(problem, workers, progress)
    checks = check_claims(problem, results, progress=progress and len(problem.sweeps) > 1)
    slices = map_slices(results)

    # matplotlib (an optional heavy dependency) is imported only here, where the figures are drawn
    from crabster_plan.posture import plots

    phase("postures: writing the tables and figures", progress)
    with folder as tmp:
        by_name = {r.sweep.name: r for r in results}
        files: list[Path] = []
        for r in results:
            name = r.sweep.name
            if len(r.sweep.axes) == 1:
                files.append(write_text_atomic(tmp / f"{name}.csv", sweep_table(r, problem.quantity)))
                marks = [(c.velocity, c.at_deg, f"paper {c.at_deg:g}°") for c in problem.claims
                         if c.sweep == name and c.at_deg is not None and c.feature != "max_abs"]
                files.append(plots.plot_sweep(tmp / f"{name}.png", r, problem.quantity, marks))
            else:
                lines = [(s, by_name[s.line]) for s in slices if s.map == name]
                files.append(plots.plot_map(tmp / f"{name}.png", r, problem.quantity, lines))
                if r.sweep.save_npz:
                    files.append(_write_npz(tmp / f"{name}.npz", r, problem.quantity))
            files.append(write_text_atomic(tmp / f"{name}_features.csv", feature_table(r)))
        names = [f.name for f in files] + ["summary.md"]
        text = summary_markdown(problem, results, checks, slices, names)
        files.append(write_text_atomic(tmp / "summary.md", text))
    files = [out / f.name for f in files]
    if progress:
        print(f"postures: wrote {len(files)} files to {out}", file=sys.stderr, flush=True)
    return PostureReport(problem, tuple(results), tuple(checks), tuple(slices), tuple(files))
