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

**Added mass in a relative flow** (:func:`added_mass_flow`, MODEL.md §6). The pass above is the added mass of the
leg's own motion through water at rest in the body frame. With a current, or a body swimming at ``U``, the water
moves past the body at ``u`` (``v_c - U``, per point with a current profile), and the water's kinetic energy is
that of the strips' velocity *relative to the water*,
``T_A = 1/2 sum int (v - u)^T M_x (v - u) dx = L0 - L1 + L2`` with ``v = J_p qd`` the point velocity,
``M_x = mu_m m m^T + mu_n n n^T`` the section's added-mass tensor (turning with its link), ``L0 = 1/2 qd^T M_A qd``
(already in the pass), ``L1 = sum int v^T M_x u dx = qd^T b(q)`` and ``L2 = 1/2 sum int u^T M_x u dx``. The
water is steady in the body frame (a uniform current past a body at rest or in uniform motion: the body frame is
then inertial), so Lagrange's equations hold in it with ``T_A(q, qd)``, and the extra generalized force needed
at the joints is

    tau_A = d/dt(dT/dqd) - dT/dq  (minus the L0 part)  =  (B^T - B) qd - dL2/dq,      B = db/dq

the gyroscopic term ``(B^T - B) qd`` (skew: it does no work) and the Munk term ``-dL2/dq`` (the water turns a
slender link or a paddle broadside to the flow; for a section turning about its own axis in cross flow it is
the 2-D Munk moment ``(m_22 - m_11) v_1 v_2`` per unit length). For one rigid body this is Fossen's
``M_A dnu_r/dt + C_A(nu_r) nu_r``. It is Galilean invariant by construction: a still body in a current ``c``
and a body moving at ``-c`` through still water have the same ``u``. Over a closed path it does no net work
(``qd . tau_A = -dL2/dt``). The integrals are two-point Gauss per segment (exact for a uniform current: the
integrands are quadratic in x), six with a current profile.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from crabster_plan.model.robot import Leg

from .inertia import LinkInertia, section_added_mass
from .kinematics import Frames, link_twists, wrenches_to_torques


def added_mass_flow(leg: Leg, rho: float, fr: Frames, q, qd, u_base, excess=None):
    """``tau_A = (B^T - B) qd - dL2/dq`` [N m] (module docstring): the added-mass loads of the relative flow.

    ``u_base`` [m/s] the water's velocity relative to the body in the leg base frame (at the profile's
    reference height), ``excess(p)`` what a current profile adds at a base-frame point (None: uniform);
    ``fr`` must be the frames of the symbol ``q`` (the terms are differentiated with respect to it).
    """
    v, w = link_twists(leg, fr, qd)
    gauss = (np.polynomial.legendre.leggauss(2) if excess is None else np.polynomial.legendre.leggauss(6))
    L1 = L2 = 0
    for j, joint in enumerate(leg.joints, start=1):
        R, o = fr.R[j], fr.o[j]
        for seg in joint.segments:
            mu_m, mu_n, _ = section_added_mass(seg, rho)
            if mu_m == 0 and mu_n == 0:
                continue
            E = ca.mtimes(R, ca.DM(seg.axis))
            m = ca.mtimes(R, ca.DM(seg.section.major_axis))
            n = ca.cross(E, m)
            p0 = ca.mtimes(R, ca.DM(seg.start))
            for t, wt in zip(*gauss, strict=True):
                x = seg.length * (t + 1) / 2
                r = p0 + x * E
                vp = v[j] + ca.cross(w[j], r)
                up = u_base if excess is None else u_base + excess(o + r)
                dx = seg.length * wt / 2
                um, un = ca.dot(m, up), ca.dot(n, up)
                L1 = L1 + dx * (mu_m * ca.dot(m, vp) * um + mu_n * ca.dot(n, vp) * un)
                L2 = L2 + 0.5 * dx * (mu_m * um * um + mu_n * un * un)
    if isinstance(L1, int):
        return ca.SX.zeros(leg.dof)
    b = ca.gradient(L1, qd)
    return ca.gradient(L1, q) - ca.jtimes(b, q, qd) - ca.gradient(L2, q)


def rnea_inertial(leg: Leg, inertias: list[LinkInertia], fr: Frames, qd, qdd, base=None):
    """``M(q) qdd + C(q, qd) qd`` [N m] by recursive Newton-Euler with general 6x6 spatial inertias.

    Velocities and accelerations are propagated in the leg base frame (which does not move), link wrenches
    are formed in each link's frame and mapped back by :func:`.kinematics.wrenches_to_torques`. ``base``: the
    base frame's motion (:func:`rnea_wrenches`).
    """
    forces, moments = rnea_wrenches(leg, inertias, fr, qd, qdd, base)
    return wrenches_to_torques(leg, fr, forces, moments)


def base_wrench(fr: Frames, forces, moments):
    """The total of link wrenches (leg base frame, each about its link's origin) about the base origin:
    ``(sum F_j, sum M_j + o_j x F_j)``; of :func:`rnea_wrenches` it is the rate of the leg's momentum (links and
    the water they entrain), the wrench the base must supply beyond the leg's external loads."""
    F, M = ca.SX.zeros(3), ca.SX.zeros(3)
    for j, (Fj, Mj) in enumerate(zip(forces, moments, strict=True)):
        F = F + Fj
        M = M + Mj + ca.cross(fr.o[j], Fj)
    return F, M


def rnea_wrenches(leg: Leg, inertias: list[LinkInertia], fr: Frames, qd, qdd, base=None):
    """The links' inertial wrenches (leg base frame, each about its link frame's origin; index 0 the base's,
    zero) of the forward Newton-Euler pass: ``F_j = dp/dt + w x p``, ``M_j = dL/dt + w x L + v x p``.

    ``base = (a0, w0, al0)``: the base frame's linear acceleration [m/s^2], angular velocity [rad/s] and angular
    acceleration [rad/s^2], in the base frame (a walking robot's body); None: at rest. The base's translational
    velocity is left out on purpose: the water moves past the base at the relative flow, which the
    hydrodynamics and :func:`added_mass_flow` take, and a uniform velocity changes no inertial load (Galilean
    invariance). Accelerations are relative to the water (steady), so the entrained water's share ``S_A`` of a
    base acceleration is included.
    """
    n = leg.dof
    z3 = ca.SX.zeros(3)
    w, al, v, a = z3, z3, z3, z3  # base: at rest
    if base is not None:
        a, w, al = base
    forces, moments = [z3], [z3]
    for j in range(1, n + 1):
        z = fr.axes[j - 1]
        if not leg.joints[j - 1].is_dh:
            # carry v, a from o_{j-1} to the joint's axis point p_j, a point of link j-1 (a DH row's p_j is o_{j-1})
            dp = fr.points[j - 1] - fr.o[j - 1]
            v = v + ca.cross(w, dp)
            a = a + ca.cross(al, dp) + ca.cross(w, ca.cross(w, dp))
        r = fr.o[j] - fr.points[j - 1]
        if leg.joints[j - 1].type == "revolute":
            al = al + z * qdd[j - 1] + ca.cross(w, z * qd[j - 1])
            w = w + z * qd[j - 1]
            v = v + ca.cross(w, r)
            a = a + ca.cross(al, r) + ca.cross(w, ca.cross(w, r))
            # (v, a of p_j were carried in v, a; r is fixed in link j)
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
    return forces, moments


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
            z = fr.axes[i - 1]
            if leg.joints[i - 1].type == "revolute":
                cols.append(ca.vertcat(ca.cross(z, fr.o[j] - fr.points[i - 1]), z))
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
