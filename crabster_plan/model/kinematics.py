"""Denavit-Hartenberg kinematics of one leg: frames, point velocities and the wrench-to-torque map.

MODEL.md §1, the paper's eq. (5)-(7). Written with CasADi operations only, so the same code builds SX graphs
(for the NLP and the compiled functions) and, wrapped in a ``ca.Function``, evaluates numbers.

Symbols (all in the leg base frame unless noted):

=========  =====================================================================================
``o[i]``   origin of frame i [m]; ``o[0]`` is the base origin
``R[i]``   rotation base <- frame i
``z[i]``   joint axis of joint i+1 (the z axis of frame i)
``w[j]``   angular velocity of link j [rad/s]
``v[j]``   velocity of the origin of frame j [m/s]
=========  =====================================================================================
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from crabster_plan.model.robot import Leg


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
    """Frames of a leg at a configuration: ``o[i]`` (3x1), ``R[i]`` (3x3), for i = 0..n, base frame."""

    o: list
    R: list

    def z(self, i: int):
        return self.R[i][:, 2]


def forward_kinematics(leg: Leg, q) -> Frames:
    """Frames 0..n of ``leg`` at joint positions ``q`` [rad or m], expressed in the leg base frame."""
    T = ca.SX.eye(4) if isinstance(q, ca.SX) else ca.MX.eye(4) if isinstance(q, ca.MX) else ca.DM.eye(4)
    o, R = [T[:3, 3]], [T[:3, :3]]
    for i, j in enumerate(leg.joints):
        if j.type == "revolute":
            A = dh_transform(j.theta + q[i], j.d, j.a, j.alpha)
        else:
            A = dh_transform(j.theta, j.d + q[i], j.a, j.alpha)
        T = ca.mtimes(T, A)
        o.append(T[:3, 3])
        R.append(T[:3, :3])
    return Frames(o, R)


def link_twists(leg: Leg, frames: Frames, qd) -> tuple[list, list]:
    """Velocity ``v[j]`` of each frame origin j and angular velocity ``w[j]`` of link j, j = 1..n.

    The geometric Jacobian (revolute: ``z_{i-1} x (o_j - o_{i-1})``, ``z_{i-1}``; prismatic: ``z_{i-1}``, 0),
    accumulated link by link. Index 0 holds the (fixed) base.
    """
    n = leg.dof
    zero = ca.SX.zeros(3) if isinstance(qd, ca.SX) else ca.MX.zeros(3) if isinstance(qd, ca.MX) \
        else ca.DM.zeros(3)
    v, w = [zero], [zero]
    for j in range(1, n + 1):
        wj, vj = zero, zero
        for i in range(1, j + 1):
            z = frames.z(i - 1)
            if leg.joints[i - 1].type == "revolute":
                wj = wj + z * qd[i - 1]
                vj = vj + ca.cross(z, frames.o[j] - frames.o[i - 1]) * qd[i - 1]
            else:
                vj = vj + z * qd[i - 1]
        v.append(vj)
        w.append(wj)
    return v, w


def wrenches_to_torques(leg: Leg, frames: Frames, forces: list, moments: list):
    """Generalized forces of wrenches applied to the links: ``tau = sum_j J_j^T [F_j; M_j]``.

    ``forces[j]`` [N] acts on link j with ``moments[j]`` [N m] taken about the origin of frame j (j = 1..n,
    index 0 unused). For a revolute joint i this is the paper's projection of the moment about ``o_{i-1}``
    on ``z_{i-1}`` (eq. (15), (17)); for a prismatic joint it is the force along ``z_{i-1}``.
    """
    # Backward pass as in recursive Newton-Euler: accumulate the distal links' wrench about o_{i-1}.
    n = leg.dof
    tau = [None] * n
    f_acc, m_acc = forces[n] * 0, moments[n] * 0  # wrench of links i..n, moment about o_i
    for i in range(n, 0, -1):
        r = frames.o[i] - frames.o[i - 1]
        f_acc = f_acc + forces[i]
        m_acc = m_acc + moments[i] + ca.cross(r, f_acc)  # now about o_{i-1}
        z = frames.z(i - 1)
        tau[i - 1] = ca.dot(z, m_acc) if leg.joints[i - 1].type == "revolute" else ca.dot(z, f_acc)
    return ca.vertcat(*tau)
