"""Readers of the YAML blocks that every optimisation problem kind shares (one reader per block)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from crabster_plan.io.schema import (
    MAX_DURATION_S,
    MAX_INTERVALS,
    MAX_QUADRATURE_POINTS,
    MAX_RADAU_DEGREE,
    MAX_SAMPLES_PER_INTERVAL,
    Node,
    check_integer,
    check_nlp_size,
)
from crabster_plan.model.constants import DEG
from crabster_plan.model.hydrodynamics import QUADRATURES, Quadrature
from crabster_plan.model.robot import Leg, Robot
from crabster_plan.ocp.collocation import SCHEMES
from crabster_plan.ocp.ipopt import check_ipopt_options
from crabster_plan.ocp.nlp import Horizon

# The NLP's strip quadrature: with the speed smoothed (eps > 0) the integrand is smooth and 3 Gauss points per
# segment keep the Hessian small; every solution is then verified with the exact model (RECOMMENDED, eps = 0).
NLP_QUADRATURE = Quadrature("gauss", 3)


def parse_solver(node: Node) -> tuple[float, Quadrature, dict]:
    """The ``solver`` block of an optimisation problem file: speed smoothing ``eps`` [m/s] (default 0.01), the
    NLP's strip quadrature (default :data:`NLP_QUADRATURE`) and IPOPT options, checked against IPOPT's own list."""
    sv = node.child("solver", None, doc="NLP options")
    eps, quad, ipopt = 0.01, NLP_QUADRATURE, {}
    if sv is not None:
        eps = sv.number("smoothing_eps_m_s", eps, positive=True, doc="speed smoothing of |v| in the NLP's drag "
                        "(verification uses the exact model)")
        qn = sv.child("quadrature", None, doc="the NLP's strip quadrature along each segment")
        if qn is not None:
            quad = Quadrature(qn.string("method", NLP_QUADRATURE.method, choices=QUADRATURES,
                                        doc="quadrature rule along the segment"),
                              qn.integer("n", NLP_QUADRATURE.n, min=1, max=MAX_QUADRATURE_POINTS,
                                         why="points per segment", doc="points (or strips) per segment"))
            qn.finish()
        ipopt = check_ipopt_options(sv.raw("ipopt", {}, form="mapping of IPOPT options",
                                           doc="IPOPT options by name (checked against IPOPT's list), e.g. "
                                           "max_iter, tol"), sv.file, sv.key_path("ipopt"))
        sv.finish()
    return eps, quad, ipopt


def parse_horizon(node: Node, name: str) -> Horizon:
    """The horizon of a problem (``name``: ``duration`` for plans, ``period`` for strokes), in one spelling for
    every kind: ``<name>_s: T`` fixed, or ``<name>: {min_s, max_s}`` free [s], as keys of ``node`` (a plan's
    ``task``, a stroke's top level). ``<name>: {<name>_s: T}`` (the stroke files' fixed spelling) is read too."""
    fixed_key = f"{name}_s"
    if node.has(fixed_key) == node.has(name):
        raise node.error(f"expected exactly one of {fixed_key} (fixed) or {name}: {{min_s, max_s}} (free)")
    if node.has(fixed_key):
        return Horizon(node.number(fixed_key, positive=True, max=MAX_DURATION_S,
                                   doc=f"fixed {name}; give {fixed_key} or {name}"), None, name)
    b = node.child(name, doc=f"free {name}: the solver chooses it within [min_s, max_s]")
    if b.has(fixed_key) == (b.has("min_s") or b.has("max_s")):
        raise b.error(f"expected either {fixed_key} (fixed) or min_s and max_s (free)")
    if b.has(fixed_key):
        h = Horizon(b.number(fixed_key, positive=True, max=MAX_DURATION_S,
                             doc=f"fixed {name} (the same as {fixed_key} one level up)"), None, name)
    else:
        lo = b.number("min_s", positive=True, default_doc="required (free)", doc=f"shortest {name}")
        hi = b.number("max_s", positive=True, max=MAX_DURATION_S, default_doc="required (free)",
                      doc=f"longest {name}")
        if lo >= hi:
            raise b.error(f"expected min_s < max_s, got {lo:g} >= {hi:g}", "max_s")
        h = Horizon(None, (lo, hi), name)
    b.finish()
    return h


def parse_transcription(node: Node, intervals: int, min_intervals: int, schemes: tuple[str, ...] = tuple(SCHEMES),
                        override: int | None = None, joints: int = 0, what: str = "leg",
                        intervals_doc: str | None = None) -> tuple[str, int | None, int, str]:
    """The ``transcription`` block: ``scheme`` (default hermite_simpson, among ``schemes``), ``degree`` (radau
    only, default 3) and ``intervals`` (default ``intervals``, at least ``min_intervals``). ``override`` (the
    command line's ``--intervals``) replaces the file's intervals through the same checks (``intervals_doc``
    states a default that depends on other keys, for the reference); the NLP's size
    (``joints`` x intervals) is capped before anything is allocated. Returns ``(scheme, degree, intervals,
    key)`` with ``key`` the name of the intervals' source (``transcription.intervals`` or ``--intervals``) for
    later messages."""
    tr = node.child("transcription", None, doc="the collocation grid")
    scheme, degree = "hermite_simpson", None
    why = "larger grids need many GB of memory"
    if tr is not None:
        scheme = tr.string("scheme", scheme, choices=schemes, doc="collocation scheme")
        if tr.has("degree") and scheme != "radau":
            raise tr.error(f"degree applies to the radau scheme only, not {scheme}", "degree")
        degree = tr.integer("degree", 3, min=1, max=MAX_RADAU_DEGREE,
                            doc="collocation points per interval (radau only)") if scheme == "radau" else None
        intervals = tr.integer("intervals", intervals, min=min_intervals, max=MAX_INTERVALS, why=why,
                               doc="collocation intervals (--intervals overrides)", default_doc=intervals_doc)
        tr.finish()
    key = "transcription.intervals"
    if override is not None:
        key = "--intervals"
        intervals = check_integer(override, node.file, key, min=min_intervals, max=MAX_INTERVALS, why=why)
    check_nlp_size(node.file, key, joints, intervals, what)
    return scheme, degree, intervals, key


@dataclass(frozen=True)
class Verify:
    """The ``verify`` block: relative ``limit_tol``, ``samples_per_interval`` of the fine grid, and for plans the
    simulated drift ``state_drift_tol`` [rad] over restart windows of ``drift_horizon`` [s]."""

    limit_tol: float = 1e-3
    samples_per_interval: int = 8
    state_drift_tol: float = 0.5 * DEG
    drift_horizon: float = 0.1


def parse_verify(node: Node, drift: bool) -> Verify:
    """The ``verify`` block (:class:`Verify`); ``drift`` admits the drift keys (plans: ``state_drift_deg``,
    ``drift_horizon_s``)."""
    vf = node.child("verify", None, doc="tolerances of the verification against the exact model")
    v = Verify()
    if vf is None:
        return v
    kw = {}
    if drift:
        kw["state_drift_tol"] = vf.number("state_drift_deg", 0.5, positive=True, doc="largest drift of the "
                                          "simulated joint angles from the plan over a restart window") * DEG
        kw["drift_horizon"] = vf.number("drift_horizon_s", 0.1, positive=True,
                                        doc="restart window of the forward simulation")
    kw["limit_tol"] = vf.number("limit_tolerance", v.limit_tol, min=0.0,
                                doc="relative slack on the limits on the fine grid")
    kw["samples_per_interval"] = vf.integer("samples_per_interval", v.samples_per_interval, min=1,
                                            max=MAX_SAMPLES_PER_INTERVAL,
                                            doc="fine-grid samples per collocation interval")
    vf.finish()
    return Verify(**kw)


@dataclass(frozen=True)
class Seabed:
    """``constraints.seabed``: the plane ``z`` [m, body frame], every checked leg point ``clearance`` [m] above
    it; ``points`` which points (plans: all | foot); strokes may bound the normal speed ``max_normal_speed``
    [m/s] of the leg points within ``band`` [m] above the plane."""

    z: float
    clearance: float = 0.0
    points: str = "all"
    band: float | None = None
    max_normal_speed: float | None = None


def parse_seabed(constraints: Node | None, points: bool = False, near_bed: bool = False) -> Seabed | None:
    """The ``seabed`` block of a ``constraints`` node (None without one); ``points`` admits ``points: all|foot``,
    ``near_bed`` the ``near_bed_speed: {band_m, max_normal_speed_m_s}`` block."""
    sb = constraints.child("seabed", None, doc="a seabed plane the leg stays above") if constraints is not None \
        else None
    if sb is None:
        return None
    z = sb.number("z_m", doc="height of the seabed plane, body frame (negative: below the body)")
    clearance = sb.number("clearance_m", 0.0, min=0.0, doc="least height of the checked leg points above it")
    pts = sb.string("points", "all", choices=("all", "foot"),
                    doc="checked points: all segment ends, or the foot only") if points else "all"
    band, vmax = parse_near_bed(sb) if near_bed else (None, None)
    sb.finish()
    return Seabed(z, clearance, pts, band, vmax)


def parse_near_bed(node: Node) -> tuple[float | None, float | None]:
    """The ``near_bed_speed: {band_m, max_normal_speed_m_s}`` block of ``node`` (a stroke's seabed, a gait's
    swing): ``(band [m], largest normal speed [m/s])`` of the leg points within ``band`` above the bed, or
    ``(None, None)`` without one."""
    ns = node.child("near_bed_speed", None, doc="bound the speed towards the bed of leg points near it")
    if ns is None:
        return None, None
    band = ns.number("band_m", positive=True, doc="height above the bed where the bound applies")
    vmax = ns.number("max_normal_speed_m_s", positive=True, doc="largest speed normal to the bed")
    ns.finish()
    return band, vmax


def parse_body_clearance(constraints: Node | None, robot: Robot) -> float | None:
    """The ``body: {clearance_m}`` block of a ``constraints`` node: the least distance [m] of the leg points
    (from the second link on) from the body's box, or None without one; the robot needs a ``body`` block."""
    bc = constraints.child("body", None, doc="keep the legs out of the body's box") if constraints is not None \
        else None
    if bc is None:
        return None
    if robot.body is None:
        raise bc.error(f"{robot.file} has no body block (size_m, ...) to keep the legs out of", "clearance_m")
    clearance = bc.number("clearance_m", 0.0, min=0.0, doc="least distance of the leg points from the body's box")
    bc.finish()
    return clearance


@dataclass(frozen=True)
class JointBounds:
    """The bounds an NLP enforces on one leg's joints: ``lower``, ``upper`` [rad or m], ``velocity`` [rad/s or
    m/s], ``torque`` [N m or N], each (n,) with ±inf where there is no limit (the one meaning of "no limit"), and
    the fractions ``torque_margin``, ``speed_margin`` of them the NLP enforces at its points (verification uses
    the bounds themselves)."""

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    torque: np.ndarray
    torque_margin: float = 1.0
    speed_margin: float = 1.0


def leg_limits(leg: Leg) -> JointBounds:
    """A leg's joint, speed and torque limits from its robot file (±inf where none is given)."""
    return JointBounds(
        lower=np.array([j.limits.lower if j.limits.lower is not None else -np.inf for j in leg.joints]),
        upper=np.array([j.limits.upper if j.limits.upper is not None else np.inf for j in leg.joints]),
        velocity=np.array([j.velocity_limit if j.velocity_limit is not None else np.inf for j in leg.joints]),
        torque=np.array([j.torque_limit if j.torque_limit is not None else np.inf for j in leg.joints]))


def parse_bounds(node: Node, legs: tuple[Leg, ...], overrides: bool, speed_margin: bool) -> dict[str, JointBounds]:
    """The ``bounds`` block over the legs' own limits (:func:`leg_limits`), per leg name: ``torque_margin``
    (0, 1]; with ``speed_margin`` that key (0, 1]; with ``overrides`` (one leg: plans) ``joint_limits`` and
    ``actuator_limits`` (false drops them) and the tighter ``velocity_deg_s``, ``torque_N_m`` per joint (degrees
    for revolute joints, metres for prismatic ones)."""
    out = {leg.name: leg_limits(leg) for leg in legs}
    bn = node.child("bounds", None, doc="the joint, speed and torque bounds over the robot file's limits")
    if bn is None:
        return out
    tm = bn.number("torque_margin", 1.0, positive=True, max=1.0, doc="fraction of the torque limits the NLP "
                   "enforces at its points, and of the torque-speed envelope in gaits (verification uses the full "
                   "limits)")
    sm = bn.number("speed_margin", 1.0, positive=True, max=1.0, doc="fraction of the speed limits the NLP "
                   "enforces") if speed_margin else 1.0
    for leg in legs:
        b = out[leg.name]
        lower, upper, vel, tq, n = b.lower, b.upper, b.velocity, b.torque, leg.dof
        if overrides:
            if not bn.boolean("joint_limits", True, doc="enforce the robot file's joint position limits"):
                lower, upper = np.full(n, -np.inf), np.full(n, np.inf)
            if not bn.boolean("actuator_limits", True, doc="enforce the robot file's speed and torque limits"):
                vel, tq = np.full(n, np.inf), np.full(n, np.inf)
            if bn.has("velocity_deg_s"):
                sc = np.array([DEG if j.type == "revolute" else 1.0 for j in leg.joints])
                vel = np.minimum(vel, np.array(bn.vector("velocity_deg_s", n, positive=True, per="joint",
                                                         unit="deg/s (m/s: prismatic)",
                                                         doc="tighter joint speed bounds")) * sc)
            if bn.has("torque_N_m"):
                tq = np.minimum(tq, np.array(bn.vector("torque_N_m", n, positive=True, per="joint",
                                                       unit="N m (N: prismatic)", doc="tighter torque bounds")))
        out[leg.name] = JointBounds(lower, upper, vel, tq, tm, sm)
    bn.finish()
    return out
