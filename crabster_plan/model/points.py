"""Points of a leg in the body frame: frame origins, segment end points, the foot; inverse kinematics of the foot.

Segments are straight, so a leg's lowest points are among its frame origins and segment end points: bounding
these bounds the whole leg (seabed clearance, keeping out of the body). Positions are in metres, body frame
(MODEL.md §1); ``q`` in radians (metres for prismatic joints).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from crabster_plan.io.errors import InputError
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
    q = ca.SX.sym("q", model.n)
    return ca.Function("foot", [q], [leg_points_body(model, q, "foot")[:, 0]], ["q"], ["foot"])


# ----------------------------------------------------------------------------------------------------------
def _ik_solver(model: LegModel) -> ca.Function:
    """The inverse-kinematics NLP of ``model``'s leg, built once per model (a stance study asks for thousands
    of postures): ``p = [target (3); q_ref (n)]``."""
    if "_ik_solver" not in model.__dict__:
        q = ca.MX.sym("q", model.n)
        p = ca.MX.sym("p", 3 + model.n)
        err = foot_position(model)(q) - p[:3]
        model.__dict__["_ik_solver"] = ca.nlpsol(
            "ik", "ipopt", {"x": q, "p": p, "f": ca.sumsqr(q - p[3:]), "g": err},
            {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes"})
    return model.__dict__["_ik_solver"]


def inverse_kinematics(model: LegModel, target, q_ref: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                       where: str) -> np.ndarray:
    """Posture [rad] closest to ``q_ref`` that puts the foot at ``target`` [m, body frame]."""
    S = _ik_solver(model)
    lb = np.where(np.isfinite(lower), lower, -1e20)
    ub = np.where(np.isfinite(upper), upper, 1e20)
    q_ref = np.asarray(q_ref, float)
    r = S(x0=np.clip(q_ref, lb, ub), p=np.concatenate([np.asarray(target, float), q_ref]), lbx=lb, ubx=ub,
          lbg=0, ubg=0)
    if not S.stats()["success"] or float(ca.norm_inf(r["g"])) > 1e-6:
        raise InputError(model.robot.file, where, f"the foot cannot reach {list(target)} m within the joint "
                         f"limits (IPOPT: {S.stats()['return_status']})")
    return np.asarray(r["x"]).ravel()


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
