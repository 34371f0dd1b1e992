"""Kinematics of one leg: frames, point velocities and the wrench-to-torque map.

MODEL.md §1, the paper's eq. (5)-(7). A joint is a DH row, ``A_i = Rz(theta_i + q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``,
or a general joint ``A_i = O_i Rot(k_i, q_i) P_i`` (a fixed origin, the motion about / along the unit axis
``k_i``, a fixed link offset; :mod:`crabster_plan.model.robot`). Everything after the frames uses each joint's
axis ``k[i]`` and a point ``p[i]`` on it in the base frame, never the DH convention: for a DH row these *are*
``z[i-1]`` and ``o[i-1]`` (the same CasADi expressions, so a DH leg's graphs are those of the DH-only code), for a
general joint ``R_{i-1} O_R k_i`` through ``o_{i-1} + R_{i-1} O_t``. Link j's segments, centre of mass and
inertia are in frame j either way. Written with CasADi operations only, so the same code builds SX graphs
(for the NLP and the compiled functions) and, wrapped in a ``ca.Function``, evaluates numbers.

Symbols (all in the leg base frame unless noted):

=========  =====================================================================================
``o[i]``   origin of frame i [m]; ``o[0]`` is the base origin
``R[i]``   rotation base <- frame i
``z[i]``   the z axis of frame i (the axis of joint i+1 when that is a DH row)
``k[i]``   unit axis of joint i+1 (``Frames.axes``; 0-based like the joints)
``p[i]``   a point on the axis of joint i+1 [m] (``Frames.points``)
``w[j]``   angular velocity of link j [rad/s]
``v[j]``   velocity of the origin of frame j [m/s]
=========  =====================================================================================
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from crabster_plan.model.robot import Leg, joint_parts


def dh_transform(theta, d, a, alpha) -> ca.SX:
    """``A = Rz(theta) Tz(d) Tx(a) Rx(alpha)`` as a 4x4 homogeneous matrix (standard DH, MODEL.md §1)."""
    ct, st, ca_, sa = ca.cos(theta), ca.sin(theta), ca.cos(alpha), ca.sin(alpha)
    return ca.vertcat(
        ca.horzcat(ct, -st * ca_, st * sa, a * ct),
        ca.horzcat(st, ct * ca_, -ct * sa, a * st),
        ca.horzcat(0, sa, ca_, d),
        ca.horzcat(0, 0, 0, 1),
    )


@dataclass
class Frames:
    """Frames of a leg at a configuration, base frame: ``o[i]`` (3x1), ``R[i]`` (3x3), for i = 0..n; the joint
    axes ``axes[i]`` (3x1, unit) and a point on each ``points[i]`` (3x1), for joints i = 0..n-1."""

    o: list
    R: list
    axes: list
    points: list

    def z(self, i: int):
        return self.R[i][:, 2]


def motion_transform(axis, q, prismatic: bool):
    """4x4 motion of a general joint: rotation by ``q`` [rad] about the unit ``axis`` (Rodrigues), or
    translation by ``q`` [m] along it."""
    k = ca.DM(np.asarray(axis, float))
    if prismatic:
        return ca.vertcat(ca.horzcat(ca.DM.eye(3), k * q), ca.DM([[0, 0, 0, 1]]))
    K = ca.skew(k)
    Rm = ca.DM.eye(3) + ca.sin(q) * K + (1 - ca.cos(q)) * ca.mtimes(K, K)
    return ca.vertcat(ca.horzcat(Rm, ca.DM.zeros(3)), ca.DM([[0, 0, 0, 1]]))


def forward_kinematics(leg: Leg, q) -> Frames:
    """Frames 0..n of ``leg`` at joint positions ``q`` [rad or m], expressed in the leg base frame."""
    T = ca.SX.eye(4) if isinstance(q, ca.SX) else ca.MX.eye(4) if isinstance(q, ca.MX) else ca.DM.eye(4)
    o, R, axes, points = [T[:3, 3]], [T[:3, :3]], [], []
    for i, j in enumerate(leg.joints):
        if j.is_dh:
            axes.append(R[-1][:, 2])
            points.append(o[-1])
            if j.type == "revolute":
                A = dh_transform(j.theta + q[i], j.d, j.a, j.alpha)
            else:
                A = dh_transform(j.theta, j.d + q[i], j.a, j.alpha)
            T = ca.mtimes(T, A)
        else:
            O, k, P = joint_parts(j)
            Tj = ca.mtimes(T, ca.DM(O))  # the joint frame, before the motion
            axes.append(ca.mtimes(Tj[:3, :3], ca.DM(k)))
            points.append(Tj[:3, 3])
            T = ca.mtimes([Tj, motion_transform(k, q[i], j.type == "prismatic"), ca.DM(P)])
        o.append(T[:3, 3])
        R.append(T[:3, :3])
    return Frames(o, R, axes, points)


def link_twists(leg: Leg, frames: Frames, qd) -> tuple[list, list]:
    """Velocity ``v[j]`` of each frame origin j and angular velocity ``w[j]`` of link j, j = 1..n.

    The geometric Jacobian (revolute: ``k_i x (o_j - p_i)``, ``k_i``; prismatic: ``k_i``, 0; for a DH row
    ``k_i = z_{i-1}``, ``p_i = o_{i-1}``), accumulated link by link. Index 0 holds the (fixed) base.
    """
    n = leg.dof
    zero = ca.SX.zeros(3) if isinstance(qd, ca.SX) else ca.MX.zeros(3) if isinstance(qd, ca.MX) \
        else ca.DM.zeros(3)
    v, w = [zero], [zero]
    for j in range(1, n + 1):
        wj, vj = zero, zero
        for i in range(1, j + 1):
            z = frames.axes[i - 1]
            if leg.joints[i - 1].type == "revolute":
                wj = wj + z * qd[i - 1]
                vj = vj + ca.cross(z, frames.o[j] - frames.points[i - 1]) * qd[i - 1]
            else:
                vj = vj + z * qd[i - 1]
        v.append(vj)
        w.append(wj)
    return v, w


def wrenches_to_torques(leg: Leg, frames: Frames, forces: list, moments: list):
    """Generalized forces of wrenches applied to the links: ``tau = sum_j J_j^T [F_j; M_j]``.

    ``forces[j]`` [N] acts on link j with ``moments[j]`` [N m] taken about the origin of frame j (j = 1..n,
    index 0 unused). For a revolute joint i this is the paper's projection of the moment about ``o_{i-1}``
    on ``z_{i-1}`` (eq. (15), (17)); for a prismatic joint it is the force along ``z_{i-1}``. A general joint
    takes the moment about its axis point ``p_i`` (``M_p = M_o + (o - p) x F``) on its axis ``k_i``.
    """
    # Backward pass as in recursive Newton-Euler: accumulate the distal links' wrench about o_{i-1}.
    n = leg.dof
    tau = [None] * n
    f_acc, m_acc = forces[n] * 0, moments[n] * 0  # wrench of links i..n, moment about o_i
    for i in range(n, 0, -1):
        r = frames.o[i] - frames.o[i - 1]
        f_acc = f_acc + forces[i]
        m_acc = m_acc + moments[i] + ca.cross(r, f_acc)  # now about o_{i-1}
        z = frames.axes[i - 1]
        m_axis = m_acc if leg.joints[i - 1].is_dh else m_acc + ca.cross(frames.o[i - 1] - frames.points[i - 1], f_acc)
        tau[i - 1] = ca.dot(z, m_axis) if leg.joints[i - 1].type == "revolute" else ca.dot(z, f_acc)
    return ca.vertcat(*tau)
