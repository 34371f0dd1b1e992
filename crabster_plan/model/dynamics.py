"""The underwater manipulator equation ``M(q) qdd + C(q, qd) qd + D(q, qd) + G(q) = tau`` (eq. (1), MODEL.md §6-7).

Inertial terms come from a recursive Newton-Euler pass (RNEA) over the links' total spatial inertias
``S_j = S_RB + S_A`` (:mod:`.inertia`). With body-frame twist ``xi = [v; w]`` and momentum ``h = S xi = [p; L]``,
each link obeys Kirchhoff's equations

    F = dp/dt + w x p,      M_o = dL/dt + w x L + v x p        (body-frame derivatives)

which are the Euler-Lagrange equations of ``T = 1/2 xi^T S xi`` for any symmetric S. Hence ``C(q, qd) qd`` from
this pass is exactly the Christoffel-symbol term of the total ``M(q)``: it holds the rigid-body and the
added-mass Coriolis and centrifugal terms (the paper's statement under eq. (1)). ``M`` itself is assembled
independently as ``sum_j J_j^T S_j J_j`` (the tests compare the two routes).

``G(q)``: gravity ``m_j g`` at each centre of mass and buoyancy ``-rho V_j g`` at each centre of buoyancy, mapped
by the Jacobian transpose, with the sign of the manipulator equation (``G = dV/dq``). ``g`` [m/s^2] is an
input, expressed in the body frame, so a tilted body just changes its direction.

``D = -tau_fluid`` is the drag and lift of :mod:`.hydrodynamics`.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from crabster_plan.model.robot import Leg

from .inertia import LinkInertia
from .kinematics import Frames, link_twists, wrenches_to_torques


def rnea_inertial(leg: Leg, inertias: list[LinkInertia], fr: Frames, qd, qdd):
    """``M(q) qdd + C(q, qd) qd`` [N m] by recursive Newton-Euler with general 6x6 spatial inertias.

    Velocities and accelerations are propagated in the leg base frame (which does not move), link wrenches
    are formed in each link's frame and mapped back by :func:`.kinematics.wrenches_to_torques`.
    """
    n = leg.dof
    z3 = ca.SX.zeros(3)
    w, al, v, a = z3, z3, z3, z3  # base: at rest
    forces, moments = [z3], [z3]
    for j in range(1, n + 1):
        z = fr.z(j - 1)
        r = fr.o[j] - fr.o[j - 1]
        if leg.joints[j - 1].type == "revolute":
            al = al + z * qdd[j - 1] + ca.cross(w, z * qd[j - 1])
            w = w + z * qd[j - 1]
            v = v + ca.cross(w, r)
            a = a + ca.cross(al, r) + ca.cross(w, ca.cross(w, r))
            # (v, a of o_{j-1} were carried in v, a; r is fixed in link j)
        else:
            v = v + ca.cross(w, r) + z * qd[j - 1]
            a = a + ca.cross(al, r) + ca.cross(w, ca.cross(w, r)) + 2 * ca.cross(w, z * qd[j - 1]) \
                + z * qdd[j - 1]
        Rt = fr.R[j].T
        vb, wb = ca.mtimes(Rt, v), ca.mtimes(Rt, w)
        dvb = ca.mtimes(Rt, a - ca.cross(w, v))
        dwb = ca.mtimes(Rt, al)
        S = ca.DM(inertias[j - 1].S)
        h = ca.mtimes(S, ca.vertcat(vb, wb))
        dh = ca.mtimes(S, ca.vertcat(dvb, dwb))
        p, L = h[:3], h[3:]
        Fb = dh[:3] + ca.cross(wb, p)
        Mb = dh[3:] + ca.cross(wb, L) + ca.cross(vb, p)
        forces.append(ca.mtimes(fr.R[j], Fb))
        moments.append(ca.mtimes(fr.R[j], Mb))
    return wrenches_to_torques(leg, fr, forces, moments)


def link_jacobians(leg: Leg, fr: Frames) -> list:
    """Geometric Jacobians ``J_j`` (6 x n) of each link's frame origin, rows ``[v; w]`` in the link frame."""
    n = leg.dof
    out = []
    for j in range(1, n + 1):
        cols = []
        for i in range(1, n + 1):
            if i > j:
                cols.append(ca.SX.zeros(6))
                continue
            z = fr.z(i - 1)
            if leg.joints[i - 1].type == "revolute":
                cols.append(ca.vertcat(ca.cross(z, fr.o[j] - fr.o[i - 1]), z))
            else:
                cols.append(ca.vertcat(z, ca.SX.zeros(3)))
        J = ca.horzcat(*cols)
        Rt = fr.R[j].T
        out.append(ca.vertcat(ca.mtimes(Rt, J[:3, :]), ca.mtimes(Rt, J[3:, :])))
    return out


def mass_matrix(leg: Leg, inertias: list[LinkInertia], fr: Frames, part: str = "total"):
    """``M(q) = sum_j J_j^T S_j J_j`` [kg m^2]; ``part`` selects ``total``, ``rigid`` or ``added``."""
    M = 0
    for J, li in zip(link_jacobians(leg, fr), inertias, strict=True):
        S = {"total": li.S, "rigid": li.S_rigid, "added": li.S_added}[part]
        M = M + ca.mtimes([J.T, ca.DM(S), J])
    return M


def gravity_buoyancy(leg: Leg, inertias: list[LinkInertia], fr: Frames, rho: float, g_base):
    """``G(q)`` [N m]: minus the generalized force of gravity at the centres of mass and buoyancy at the
    centres of buoyancy (``g_base`` [m/s^2] in the leg base frame)."""
    n = leg.dof
    z3 = ca.SX.zeros(3)
    forces, moments = [z3], [z3]
    for j in range(1, n + 1):
        li = inertias[j - 1]
        R = fr.R[j]
        c = ca.mtimes(R, ca.DM(li.com))
        b = ca.mtimes(R, ca.DM(li.cob))
        Fg = li.mass * g_base
        Fb = -rho * li.volume * g_base
        forces.append(Fg + Fb)
        moments.append(ca.cross(c, Fg) + ca.cross(b, Fb))
    return -wrenches_to_torques(leg, fr, forces, moments)


def potential_energy(leg: Leg, inertias: list[LinkInertia], fr: Frames, rho: float, g_base):
    """``V(q)`` [J] of gravity and buoyancy, zero with every centre at the base origin; ``G = dV/dq``."""
    V = 0
    for j in range(1, leg.dof + 1):
        li = inertias[j - 1]
        pc = fr.o[j] + ca.mtimes(fr.R[j], ca.DM(li.com))
        pb = fr.o[j] + ca.mtimes(fr.R[j], ca.DM(li.cob))
        V = V - li.mass * ca.dot(g_base, pc) + rho * li.volume * ca.dot(g_base, pb)
    return V


def kinetic_energy(leg: Leg, inertias: list[LinkInertia], fr: Frames, qd):
    """``T = 1/2 sum_j xi_j^T S_j xi_j`` [J], link and entrained water."""
    v, w = link_twists(leg, fr, qd)
    T = 0
    for j in range(1, leg.dof + 1):
        Rt = fr.R[j].T
        xi = ca.vertcat(ca.mtimes(Rt, v[j]), ca.mtimes(Rt, w[j]))
        T = T + 0.5 * ca.mtimes([xi.T, ca.DM(inertias[j - 1].S), xi])
    return T


def base_gravity(leg: Leg, g_body) -> ca.SX:
    """Gravity in the leg base frame from gravity in the body frame."""
    return ca.mtimes(ca.DM(np.array(leg.base_rotation)).T, g_body)
