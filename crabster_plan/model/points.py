"""Points of a leg in the body frame: frame origins, segment end points, the foot; inverse kinematics of the foot.

Segments are straight, so a leg's lowest points are among its frame origins and segment end points: bounding
these bounds the whole leg (seabed clearance, keeping out of the body). Positions are in metres, body frame
(MODEL.md §1); ``q`` in radians (metres for prismatic joints).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from crabster_plan.io.errors import InputError
from crabster_plan.model.constants import DEG
from crabster_plan.model.kinematics import forward_kinematics
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.robot import joint_parts


def leg_points_body(model: LegModel, q, which: str = "all"):
    """Body-frame positions (3 x m) of the foot (``which='foot'``: origin of the last frame), of the frame
    origins from the base to the foot (``'frames'``, n + 1 points), or of every frame origin after the base
    and every segment end point (``'all'``)."""
    fr = forward_kinematics(model.leg, q)
    Rb = ca.DM(np.array(model.leg.base_rotation))
    pb = ca.DM(np.array(model.leg.base_xyz))
    pts = [fr.o[-1]]
    if which == "frames":
        pts = list(fr.o)
    elif which == "all":
        pts = list(fr.o[1:])
        for j, joint in enumerate(model.leg.joints, start=1):
            for seg in joint.segments:
                for p in (seg.start, seg.end):
                    pts.append(fr.o[j] + ca.mtimes(fr.R[j], ca.DM(p)))
    P = ca.horzcat(*pts)
    return ca.mtimes(Rb, P) + ca.repmat(pb, 1, P.shape[1])


def point_labels(leg, which: str = "all") -> list[str]:
    """Names of the columns of :func:`leg_points_body` ``(model, q, which)``: ``base`` (frame 0), a joint's name
    for the origin of the frame it moves (frame j sits on the axis of joint j + 1; the last one is the foot),
    ``<joint> segment <k> start|end`` for the end points of the k-th segment (from 1) of that joint's link."""
    if which == "foot":
        return ["foot"]
    frames = ["base", *leg.joint_names]
    if which == "frames":
        return frames
    return frames[1:] + [f"{joint.name} segment {k} {end}" for joint in leg.joints
                         for k in range(1, len(joint.segments) + 1) for end in ("start", "end")]


def distinct_point_columns(model: LegModel, which: str = "all") -> list[int]:
    """Columns of :func:`leg_points_body` ``(model, q, which)`` that are not the same point as an earlier column.

    A segment often starts or ends at a frame origin (``o_{j-1}`` sits at the constant ``-Rx(-alpha)(a, 0, d)``
    in frame j whatever ``q``), so ``"all"`` lists most points two or three times; a row per column would
    repeat the same constraint (7 of the CR6000 leg's 12 points are repeats). Equal at four seeded random
    configurations to 1e-9 m means equal at every one: the coincidences are structural."""
    cache = model.__dict__.setdefault("_distinct_points", {})
    if which not in cache:
        q = ca.SX.sym("q", model.n)
        f = ca.Function("points", [q], [leg_points_body(model, q, which)])
        rng = np.random.default_rng(0)
        P = np.stack([np.asarray(f(rng.uniform(-3.0, 3.0, model.n))) for _ in range(4)])  # (4, 3, m)
        m = P.shape[2]
        cache[which] = [i for i in range(m)
                        if not any(np.max(np.abs(P[:, :, i] - P[:, :, j])) <= 1e-9 for j in range(i))]
    return list(cache[which])


def foot_position(model: LegModel) -> ca.Function:
    """``foot(q) -> foot [m, body frame]``, built once per model: every inverse-kinematics solve evaluates it, and
    building its graph took longer than the solve (a stance grid asks for over a thousand postures)."""

    def build() -> ca.Function:
        q = ca.SX.sym("q", model.n)
        return ca.Function("foot", [q], [leg_points_body(model, q, "foot")[:, 0]], ["q"], ["foot"])

    return _cached(model, "_foot_position", build)


# ----------------------------------------------------------------------------------------------------------
# inverse kinematics of the foot
# ----------------------------------------------------------------------------------------------------------
IK_TOLERANCE = 1e-6  # [m] largest foot error of a posture that "puts the foot at" a point
IK_STARTS = 8  # seeded starts tried when the first (from the reference posture) fails


@dataclass(frozen=True)
class FootIK:
    """The answer of :func:`solve_foot_ik`: a posture within the joint limits whose foot is at ``target``, or why
    there is none.

    ``q`` [rad | m] (None when there is none) and its ``residual``, the distance ``|foot(q) - target|`` [m];
    ``reason``: ``""`` (found), ``"out_of_reach"`` (no posture reaches the point, whatever the revolute joints'
    limits) or ``"outside_limits"`` (postures reach it, none within the limits: ``unlimited`` is one,
    ``joints_outside`` names the joints it takes outside); ``message`` says it in one sentence, ``status`` is
    IPOPT's status of the first solve. ``nearest`` is the posture within the limits whose foot comes nearest to
    the target, ``nearest_distance`` [m] away.
    ``distance`` [m] is the target's distance from the leg base origin, ``reach`` [m] the least and greatest
    distance of the foot from it over all postures (limits ignored)."""

    target: np.ndarray
    q: np.ndarray | None
    residual: float
    reason: str = ""
    message: str = ""
    status: str = ""
    nearest: np.ndarray | None = None
    nearest_distance: float = 0.0
    unlimited: np.ndarray | None = None
    joints_outside: tuple[str, ...] = ()
    distance: float = math.nan
    reach: tuple[float, float] = (math.nan, math.nan)

    @property
    def success(self) -> bool:
        return self.q is not None


def _cached(model: LegModel, key: str, build):
    if key not in model.__dict__:
        model.__dict__[key] = build()
    return model.__dict__[key]


_QUIET = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes"}


def _ik_solver(model: LegModel) -> ca.Function:
    """The inverse-kinematics NLP of ``model``'s leg, built once per model (a stance study asks for thousands
    of postures): the posture closest to ``q_ref`` with the foot at the target, ``p = [target (3); q_ref (n)]``."""

    def build():
        q = ca.MX.sym("q", model.n)
        p = ca.MX.sym("p", 3 + model.n)
        err = foot_position(model)(q) - p[:3]
        return ca.nlpsol("ik", "ipopt", {"x": q, "p": p, "f": ca.sumsqr(q - p[3:]), "g": err}, _QUIET)

    return _cached(model, "_ik_solver", build)


def _nearest_solver(model: LegModel) -> ca.Function:
    """``min |foot(q) - p|^2`` within bounds given at the call: always feasible, so it finds postures from any
    start (seeds for :func:`_ik_solver`) and the nearest the foot comes to a point it cannot reach."""

    def build():
        q = ca.MX.sym("q", model.n)
        p = ca.MX.sym("p", 3)
        return ca.nlpsol("ik_nearest", "ipopt", {"x": q, "p": p, "f": ca.sumsqr(foot_position(model)(q) - p)},
                         _QUIET)

    return _cached(model, "_nearest_solver", build)


def foot_reach(model: LegModel) -> tuple[float, float]:
    """Least and greatest distance [m] of the foot from the leg base origin over all postures, the joint limits
    ignored (prismatic joints within theirs, or their reach is unbounded): multi-start IPOPT on
    ``-+|foot(q) - o_0|^2``, cached per model."""

    def build():
        q = ca.MX.sym("q", model.n)
        s = ca.MX.sym("s")
        d2 = ca.sumsqr(foot_position(model)(q) - ca.DM(np.array(model.leg.base_xyz)))
        S = ca.nlpsol("ik_reach", "ipopt", {"x": q, "p": s, "f": s * d2}, _QUIET)
        lb, ub = _free_bounds(model)
        if any(j.type == "prismatic" and not (np.isfinite(lb[k]) and np.isfinite(ub[k]))
               for k, j in enumerate(model.leg.joints)):
            return 0.0, math.inf
        out = []
        for sign in (1.0, -1.0):
            vals = [float(sign * S(x0=x0, p=sign, lbx=_finite(lb), ubx=_finite(ub))["f"])
                    for x0 in _seeds(np.zeros(model.n), lb, ub, IK_STARTS)]
            out.append(math.sqrt(max(min(vals) if sign > 0 else max(vals), 0.0)))
        return out[0], out[1]

    return _cached(model, "_foot_reach", build)


def _free_bounds(model: LegModel) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of "whatever the limits": revolute joints free, prismatic joints within their limits (a slide
    cannot leave its rail)."""
    lo, hi = model.leg.position_limits()
    rev = np.array([j.type == "revolute" for j in model.leg.joints])
    return np.where(rev, -np.inf, lo), np.where(rev, np.inf, hi)


def _finite(b: np.ndarray) -> np.ndarray:
    return np.clip(np.asarray(b, float), -1e20, 1e20)


def _seeds(q_ref: np.ndarray, lower: np.ndarray, upper: np.ndarray, k: int) -> list[np.ndarray]:
    """``q_ref`` (clipped into the bounds) and ``k`` seeded postures uniform in the bounds (within pi of ``q_ref``
    where a joint has none): the same every run."""
    rng = np.random.default_rng(0)
    lo = np.where(np.isfinite(lower), lower, q_ref - math.pi)
    hi = np.where(np.isfinite(upper), upper, q_ref + math.pi)
    return [np.clip(q_ref, lower, upper)] + [rng.uniform(lo, hi) for _ in range(k)]


def _wrap_into(q: np.ndarray, model: LegModel, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """``q`` with each revolute joint turned by whole turns to its value nearest the middle of its limits."""
    out = np.array(q, float)
    for k, j in enumerate(model.leg.joints):
        if j.type == "revolute" and np.isfinite(lower[k]) and np.isfinite(upper[k]):
            mid = (lower[k] + upper[k]) / 2
            out[k] = mid + (out[k] - mid + math.pi) % (2 * math.pi) - math.pi
            for shifted in (out[k] - 2 * math.pi, out[k] + 2 * math.pi):  # a range wider than a turn
                if lower[k] <= shifted <= upper[k] and not lower[k] <= out[k] <= upper[k]:
                    out[k] = shifted
    return out


def _point(p) -> str:
    """``(x, y, z)`` to 4 digits, roundoff below 1e-9 m shown as 0."""
    return "(" + ", ".join(f"{(0.0 if abs(v) < 1e-9 else v) + 0.0:.4g}" for v in np.ravel(p)) + ")"


def mid_range(lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The middle of each joint's range (0 where a joint has no limit on a side): the reference posture of a
    plan's ``foot_m`` waypoints and of ``crabster-plan ik``."""
    bounded = np.isfinite(lower) & np.isfinite(upper)
    return np.where(bounded, (np.where(bounded, lower, 0) + np.where(bounded, upper, 0)) / 2, 0.0)


def solve_foot_ik(model: LegModel, target, q_ref, lower: np.ndarray, upper: np.ndarray,
                  starts: int = IK_STARTS) -> FootIK:
    """The posture [rad | m] within ``[lower, upper]`` closest to ``q_ref`` (least ``|q - q_ref|^2``) that puts
    the foot at ``target`` [m, body frame], or why there is none (:class:`FootIK`). Deterministic.

    IPOPT solves it from ``q_ref`` (clipped into the bounds). Should that fail, the nearest-point problem
    ``min |foot(q) - target|^2`` within the bounds is solved from ``q_ref`` and ``starts`` seeded postures (a
    local solve from the middle of the ranges misses 7 % of the rear leg's reachable points), and each one that
    reaches the target seeds the closest-posture problem again (and is kept as it is should that fail); the one
    closest to ``q_ref`` is returned. With none, the nearest-point problem without the revolute joints' limits
    (from the same starts) either finds postures whose whole-turn equivalents lie within the limits (then
    treated as above), or tells an unreachable point (``out_of_reach``) from one reachable only outside the
    limits (``outside_limits``, naming the joints of the posture that leaves them least)."""
    target = np.asarray(target, float)
    q_ref = np.asarray(q_ref, float)
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    lb, ub = _finite(lower), _finite(upper)
    foot = foot_position(model)

    def closest(x0: np.ndarray) -> tuple[np.ndarray | None, str]:
        S = _ik_solver(model)
        r = S(x0=np.clip(x0, lb, ub), p=np.concatenate([target, q_ref]), lbx=lb, ubx=ub, lbg=0, ubg=0)
        q = np.clip(np.asarray(r["x"]).ravel(), lower, upper)  # IPOPT may relax a bound by ~1e-8
        ok = S.stats()["success"] and _error(q) <= IK_TOLERANCE
        return (q if ok else None), S.stats()["return_status"]

    def _error(q: np.ndarray) -> float:
        return float(np.max(np.abs(np.asarray(foot(q)).ravel() - target)))

    def nearest(lo: np.ndarray, hi: np.ndarray) -> list[np.ndarray]:
        S = _nearest_solver(model)
        return [np.clip(np.asarray(S(x0=x0, p=target, lbx=_finite(lo), ubx=_finite(hi))["x"]).ravel(), lo, hi)
                for x0 in _seeds(q_ref, lo, hi, starts)]

    def found(q: np.ndarray) -> FootIK:
        return FootIK(target, q, float(np.linalg.norm(np.asarray(foot(q)).ravel() - target)))

    def refined(w: np.ndarray) -> np.ndarray:
        """A posture within the limits that reaches the target, moved to the closest to ``q_ref`` if IPOPT can."""
        s = closest(w)[0]
        return w if s is None else s

    q, status = closest(q_ref)
    if q is not None:
        return found(q)
    within = nearest(lower, upper)
    flo, fhi = _free_bounds(model)
    reaching: list[np.ndarray] = []
    candidates = [w for w in within if _error(w) <= IK_TOLERANCE]
    if not candidates:
        # whole-turn equivalents of postures found without the revolute joints' limits may lie within them
        reaching = [_wrap_into(f, model, lower, upper) for f in nearest(flo, fhi) if _error(f) <= IK_TOLERANCE]
        candidates = [w for w in reaching if np.all((w >= lower) & (w <= upper)) and _error(w) <= IK_TOLERANCE]
    if candidates:
        return found(min((refined(w) for w in candidates), key=lambda s: float(np.sum((s - q_ref) ** 2))))
    best = min(within, key=_error)
    near = np.asarray(foot(best)).ravel()
    dist = float(np.linalg.norm(near - target))
    base = np.array(model.leg.base_xyz)
    d0 = float(np.linalg.norm(target - base))
    rmin, rmax = foot_reach(model)
    common = dict(nearest=best, nearest_distance=dist, distance=d0, reach=(rmin, rmax), status=status)
    nearest_text = f"within the joint limits the foot comes no nearer than {dist:.4g} m, at {_point(near)} m"
    if not reaching:
        limits = "the revolute joints' limits" if any(j.type == "prismatic" for j in model.leg.joints) else \
            "the joint limits"
        return FootIK(target, None, math.nan, "out_of_reach",
                      f"out of reach: the point is {d0:.4g} m from the leg base (at {_point(base)} m, body frame) "
                      f"and no posture puts the foot there, whatever {limits} (the foot reaches "
                      f"{round(rmin, 6):.4g} to {round(rmax, 6):.4g} m from the base); {nearest_text}", **common)

    def excess(w: np.ndarray) -> float:
        return float(np.sum(np.maximum(lower - w, 0) + np.maximum(w - upper, 0)))

    w = min(reaching, key=excess)
    outside = [k for k in range(model.n) if not lower[k] <= w[k] <= upper[k]]
    parts = []
    for k in outside:
        j = model.leg.joints[k]
        f, unit = (1.0, "m") if j.type == "prismatic" else (1 / DEG, "deg")
        parts.append(f"{j.name} would be at {w[k] * f:.4g} {unit} (limits {lower[k] * f:g} to {upper[k] * f:g} "
                     f"{unit})")
    return FootIK(target, None, math.nan, "outside_limits",
                  f"reachable only outside the joint limits: {'; '.join(parts)}; {nearest_text}",
                  unlimited=w, joints_outside=tuple(model.leg.joints[k].name for k in outside), **common)


def nominal_foot(leg, height: float, reach: float, R: np.ndarray | None = None) -> np.ndarray:
    """[m, body frame] the nominal foot place of a standing robot: ``reach`` from the hip, horizontally along the
    hip's outward axis (the leg base x axis, levelled), on the seabed ``height`` below the body origin, for a body
    at attitude ``R`` (world <- body; default level)."""
    R = np.eye(3) if R is None else np.asarray(R, float)
    base = np.array(leg.base_xyz, float)
    out = np.array(leg.base_rotation, float)[:, 0]
    out = out - out[2] * np.array([0.0, 0.0, 1.0])
    out /= np.linalg.norm(out)
    target_world = R @ base + reach * out
    target_world[2] = -height
    return R.T @ target_world


def inverse_kinematics(model: LegModel, target, q_ref: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                       where: str) -> np.ndarray:
    """Posture [rad] closest to ``q_ref`` that puts the foot at ``target`` [m, body frame], within ``[lower,
    upper]`` (:func:`solve_foot_ik`); none raises :class:`InputError` at ``where``, saying why."""
    res = solve_foot_ik(model, target, q_ref, lower, upper)
    if res.q is None:
        raise InputError(model.robot.file, where, f"no posture puts the foot at "
                         f"({', '.join(f'{v:g}' for v in np.asarray(target, float))}) m: {res.message}")
    return res.q


def feathering_joints(leg) -> list[int]:
    """Indices of the joints that turn a non-circular segment about its own axis (the roll joints): joint j's
    axis z_{j-1} equals z_j (``alpha = 0``) and every segment of link j lies along z_j; for a general joint,
    every segment of link j lies along the joint's axis (seen in the link frame, ``P_R^T k``)."""
    out = []
    for j, joint in enumerate(leg.joints):
        if not joint.segments:
            continue
        if joint.is_dh:
            if abs(joint.alpha) > 1e-9 or abs(joint.a) > 1e-12:
                continue
            axis = np.array([0.0, 0.0, 1.0])
        else:
            _O, k, P = joint_parts(joint)
            axis = P[:3, :3].T @ k
        if all(not s.section.circular and abs(abs(float(np.asarray(s.axis) @ axis)) - 1) < 1e-9
               for s in joint.segments):
            out.append(j)
    return out
