"""A plain numpy strip loop: the straightforward implementation a user would write first.

It serves two purposes: the baseline that ``crabster-plan bench torque`` measures the compiled model
against, and an independent brute-force reference for the tests. It shares no code with the CasADi model
(:mod:`crabster_plan.model`) except the coefficient models: its own DH chain, a point Jacobian per strip
built column by column, the angle of attack from ``atan2`` as MODEL.md §4 defines it, and ``J_p^T f`` per
strip (eq. (10)-(17)) instead of per-link wrenches.
"""

from __future__ import annotations

import math

import numpy as np

from crabster_plan.model.robot import Leg
from crabster_plan.model.sections import coefficient


def _dh(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    ct, st, cal, sal = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([[ct, -st * cal, st * sal, a * ct], [st, ct * cal, -ct * sal, a * st],
                     [0.0, sal, cal, d], [0.0, 0.0, 0.0, 1.0]])


def fluid_torque_strips(leg: Leg, rho: float, q, qd, flow_body=(0.0, 0.0, 0.0), strips: int = 1000
                        ) -> dict[str, np.ndarray]:
    """Generalized fluid torques [N m] and body-frame wrench by ``strips`` midpoint strips per segment."""
    q = np.asarray(q, float)
    qd = np.asarray(qd, float)
    Rb = np.asarray(leg.base_rotation)
    pb = np.asarray(leg.base_xyz)
    vw = Rb.T @ np.asarray(flow_body, float)
    T = [np.eye(4)]
    for i, j in enumerate(leg.joints):
        if j.type == "revolute":
            T.append(T[-1] @ _dh(j.theta + q[i], j.d, j.a, j.alpha))
        else:
            T.append(T[-1] @ _dh(j.theta, j.d + q[i], j.a, j.alpha))
    n = leg.dof
    tau_d, tau_l = np.zeros(n), np.zeros(n)
    F, M = np.zeros(3), np.zeros(3)
    t = (np.arange(strips) + 0.5) / strips
    for jl, joint in enumerate(leg.joints, start=1):
        R, o = T[jl][:3, :3], T[jl][:3, 3]
        for seg in joint.segments:
            s0, s1 = np.asarray(seg.start), np.asarray(seg.end)
            L = seg.length
            e = R @ (s1 - s0) / L
            m = R @ np.asarray(seg.section.major_axis)
            pts = o + (R @ (s0[:, None] + np.outer(s1 - s0, t))).T  # strips x 3
            J = np.zeros((strips, 3, n))
            for i in range(1, jl + 1):
                z, oi = T[i - 1][:3, 2], T[i - 1][:3, 3]
                J[:, :, i - 1] = np.cross(z, pts - oi) if leg.joints[i - 1].type == "revolute" else z
            v = J @ qd - vw
            vn = v - np.outer(v @ e, e)
            speed = np.linalg.norm(vn, axis=1)
            sigma = np.arctan2(np.cross(m, vn) @ e, vn @ m)
            c, s = np.cos(sigma), np.sin(sigma)
            sec = seg.section
            CD = np.broadcast_to(coefficient(sec.drag, c, s, "drag"), speed.shape)
            fd = -0.5 * rho * sec.drag_width * (CD * speed)[:, None] * vn * (L / strips)
            if sec.lift is not None:
                CL = np.broadcast_to(coefficient(sec.lift, c, s, "lift"), speed.shape)
                fl = -0.5 * rho * sec.lift_width * (CL * speed)[:, None] * np.cross(e, vn) * (L / strips)
            else:
                fl = np.zeros_like(fd)
            tau_d += np.einsum("kij,ki->j", J, fd)
            tau_l += np.einsum("kij,ki->j", J, fl)
            F += (fd + fl).sum(axis=0)
            M += np.cross(pts, fd + fl).sum(axis=0)
    Fb = Rb @ F
    Mb = Rb @ M + np.cross(pb, Fb)
    tf = tau_d + tau_l
    return {"tau_drag": tau_d, "tau_lift": tau_l, "tau_fluid": tf, "D": -tf, "force_body": Fb,
            "moment_body": Mb}
