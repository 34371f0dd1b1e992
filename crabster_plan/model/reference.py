"""A plain numpy strip loop: the straightforward implementation a user would write first.

It serves two purposes: the baseline that ``crabster-plan bench torque`` measures the compiled model
against, and an independent brute-force reference for the tests. It shares no code with the CasADi model
(:mod:`crabster_plan.model`) except the coefficient models: its own DH chain (general joints ``O Rot(k, q) P``
with the rotation from scipy's rotation vectors), a point Jacobian per strip
built column by column, the angle of attack from ``atan2`` as MODEL.md §4 defines it, and ``J_p^T f`` per
strip (eq. (10)-(17)) instead of per-link wrenches. A non-circular section turning about its own axis adds
its rotational damping ``-rho C_D(90 deg) w_e|w_e| c^4/64`` per unit length (:mod:`.hydrodynamics`), here
written as the closed form of the integral across the chord and applied as a pure moment about the axis.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from crabster_plan.model.robot import Leg, joint_parts
from crabster_plan.model.sections import coefficient


def _dh(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    ct, st, cal, sal = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([[ct, -st * cal, st * sal, a * ct], [st, ct * cal, -ct * sal, a * st],
                     [0.0, sal, cal, d], [0.0, 0.0, 0.0, 1.0]])


def _motion(k: np.ndarray, q, prismatic: bool) -> np.ndarray:
    """Motion of a general joint, (K, 4, 4) for K positions ``q``: rotation vector ``q k`` or translation."""
    q = np.atleast_1d(np.asarray(q, float))
    A = np.broadcast_to(np.eye(4), (q.size, 4, 4)).copy()
    if prismatic:
        A[:, :3, 3] = np.outer(q, k)
    else:
        A[:, :3, :3] = Rotation.from_rotvec(np.outer(q, k)).as_matrix()
    return A


def _frames(leg: Leg, q) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray]]:
    """Homogeneous transforms base <- frame i, i = 0..n (own DH chain, MODEL.md §1), and each joint's axis and
    a point on it in the base frame (a DH row: z and origin of the previous frame)."""
    T, axes, points = [np.eye(4)], [], []
    for i, j in enumerate(leg.joints):
        if j.is_dh:
            axes.append(T[-1][:3, 2])
            points.append(T[-1][:3, 3])
            th = j.theta + (q[i] if j.type == "revolute" else 0.0)
            d = j.d + (q[i] if j.type == "prismatic" else 0.0)
            T.append(T[-1] @ _dh(th, d, j.a, j.alpha))
        else:
            O, k, P = joint_parts(j)
            Tj = T[-1] @ O
            axes.append(Tj[:3, :3] @ k)
            points.append(Tj[:3, 3])
            T.append(Tj @ _motion(k, q[i], j.type == "prismatic")[0] @ P)
    return T, axes, points


def _segment_axes(seg, R: np.ndarray):
    """``start, end`` [m, link frame], length, and the unit axis and major axis in the base frame."""
    s0, s1 = np.asarray(seg.start), np.asarray(seg.end)
    L = seg.length
    return s0, s1, L, R @ (s1 - s0) / L, R @ np.asarray(seg.section.major_axis)


def fluid_torque_strips(leg: Leg, rho: float, q, qd, flow_body=(0.0, 0.0, 0.0), strips: int = 1000,
                        water=None) -> dict[str, np.ndarray]:
    """Generalized fluid torques [N m] and body-frame wrench by ``strips`` midpoint strips per segment.

    ``water(p)`` [m/s, body frame], when given, is the water's velocity relative to the body at the body-frame
    points ``p`` (strips x 3) and replaces the uniform ``flow_body`` (a current profile)."""
    q = np.asarray(q, float)
    qd = np.asarray(qd, float)
    Rb = np.asarray(leg.base_rotation)
    pb = np.asarray(leg.base_xyz)
    vw = Rb.T @ np.asarray(flow_body, float)
    T, axes, points = _frames(leg, q)
    n = leg.dof
    tau_d, tau_l = np.zeros(n), np.zeros(n)
    F, M = np.zeros(3), np.zeros(3)
    t = (np.arange(strips) + 0.5) / strips
    for jl, joint in enumerate(leg.joints, start=1):
        R, o = T[jl][:3, :3], T[jl][:3, 3]
        for seg in joint.segments:
            s0, s1, L, e, m = _segment_axes(seg, R)
            pts = o + (R @ (s0[:, None] + np.outer(s1 - s0, t))).T  # strips x 3
            J = np.zeros((strips, 3, n))
            for i in range(1, jl + 1):
                z, oi = axes[i - 1], points[i - 1]
                J[:, :, i - 1] = np.cross(z, pts - oi) if leg.joints[i - 1].type == "revolute" else z
            u = vw if water is None else np.asarray(water(pts @ Rb.T + pb), float) @ Rb
            v = J @ qd - u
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
            if not sec.circular:  # the section turning about its own axis (hydrodynamics module docstring)
                w = sum((qd[i - 1] * axes[i - 1] for i in range(1, jl + 1)
                         if leg.joints[i - 1].type == "revolute"), np.zeros(3))
                Me = _axial_moment(sec, rho, float(w @ e), L) * e
                if sec.moment is not None:  # centre-of-pressure moment, -1/2 rho d^2 C_M |v_n|^2 per length
                    CM = np.broadcast_to(coefficient(sec.moment, c, s, "moment"), speed.shape)
                    Me = Me - 0.5 * rho * sec.moment_width**2 * float(np.sum(CM * speed**2)) * (L / strips) * e
                M += Me
                for i in range(1, jl + 1):
                    if leg.joints[i - 1].type == "revolute":
                        tau_d[i - 1] += axes[i - 1] @ Me
    Fb = Rb @ F
    Mb = Rb @ M + np.cross(pb, Fb)
    tf = tau_d + tau_l
    return {"tau_drag": tau_d, "tau_lift": tau_l, "tau_fluid": tf, "D": -tf, "force_body": Fb,
            "moment_body": Mb}


def _axial_moment(sec, rho: float, we, L: float):
    """Moment about the segment axis [N m] of a section turning at ``we`` [rad/s] about it: the strips across
    the chord c, ``2 int_0^{c/2} 1/2 rho C_D(90 deg) (we r)|we r| r dr`` per unit length, times L."""
    c = sec.major
    cd90 = float(coefficient(sec.drag, 0.0, 1.0, "drag"))
    return -rho * cd90 * we * np.abs(we) * c**4 / 64 * L


def fluid_torque_converged(leg: Leg, rho: float, q, qd, flow_body=(0.0, 0.0, 0.0), strips: int = 1000,
                           chunk: int = 256) -> dict[str, np.ndarray]:
    """Converged fluid torques [N m] of many states at once (``q``, ``qd``: n x N; ``flow_body``: 3 or 3 x N).

    The same physics as :func:`fluid_torque_strips` (own DH chain, ``atan2`` angle of attack, joint torques
    from each strip's force and moment about the joint axes), vectorized over states, with Richardson
    extrapolation of the midpoint rule: ``(4 I_2s - I_s) / 3`` from ``s = strips`` and ``2 s`` strips per
    segment. The midpoint rule's error expands in even powers of the strip width where the integrand is smooth,
    so the extrapolation leaves ``O(s^-4)``; a strip holding the kink of ``|v_n|`` (or its smoothed corner)
    adds ``O(s^-3)`` of the segment's load. At ``s = 1000`` both are below 1e-9 relative on the shipped legs,
    which is what the accuracy tests and ``crabster-plan bench torque`` need: a reference 1000 times finer than
    their 1e-6 target, at ~1/50 of the cost of 40,000 plain strips.
    Returns ``tau_drag``, ``tau_lift``, ``tau_fluid`` (n x N).
    """
    q = np.atleast_2d(np.asarray(q, float).T).T
    qd = np.atleast_2d(np.asarray(qd, float).T).T
    N = q.shape[1]
    flow = np.asarray(flow_body, float)
    flow = np.broadcast_to(flow.reshape(3, -1), (3, N))
    out = {k: np.zeros((leg.dof, N)) for k in ("tau_drag", "tau_lift")}
    for lo in range(0, N, chunk):
        sl = slice(lo, min(N, lo + chunk))
        parts = [_strip_sums(leg, rho, q[:, sl], qd[:, sl], flow[:, sl], s) for s in (strips, 2 * strips)]
        for k, i in (("tau_drag", 0), ("tau_lift", 1)):
            out[k][:, sl] = (4 * parts[1][i] - parts[0][i]) / 3
    out["tau_fluid"] = out["tau_drag"] + out["tau_lift"]
    return out


def fluid_torque_strips_batched(leg: Leg, rho: float, q, qd, flow_body=(0.0, 0.0, 0.0), strips: int = 50
                                ) -> np.ndarray:
    """``tau_fluid`` [N m] (n x N) of many states (``q``, ``qd``: n x N; ``flow_body``: 3 or 3 x N [m/s]) by the
    midpoint rule with ``strips`` per segment, vectorised over states and strips: the numpy a user would write
    for speed, the fair baseline of ``crabster-plan bench torque`` (uniform flow, no ``moment:`` coefficients)."""
    q = np.atleast_2d(np.asarray(q, float).T).T
    qd = np.atleast_2d(np.asarray(qd, float).T).T
    flow = np.broadcast_to(np.asarray(flow_body, float).reshape(3, -1), (3, q.shape[1]))
    tau_d, tau_l = _strip_sums(leg, rho, q, qd, flow, strips)
    return tau_d + tau_l


def _cross(a, b):
    """Cross product over the first axis (components first: faster than ``np.cross`` on big arrays)."""
    return np.stack((a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]))


def _strip_sums(leg: Leg, rho: float, q: np.ndarray, qd: np.ndarray, flow: np.ndarray, strips: int
                ) -> tuple[np.ndarray, np.ndarray]:
    """Midpoint-rule drag and lift torques (n x K) of K states (columns). Vectors are stored components
    first: 3 x K (per state) or 3 x K x S (per state and strip)."""
    K, n = q.shape[1], leg.dof
    Rb = np.asarray(leg.base_rotation)
    vw = Rb.T @ flow  # 3 x K, leg base frame
    T = np.broadcast_to(np.eye(4), (K, 4, 4)).copy()
    frames, z, pa = [T], [], []  # z, pa: each joint's axis and a point on it, 3 x K
    for i, j in enumerate(leg.joints):
        if not j.is_dh:
            O, k, P = joint_parts(j)
            Tj = frames[-1] @ O
            z.append(Tj[:, :3, :3] @ k)
            z[-1] = z[-1].T
            pa.append(Tj[:, :3, 3].T)
            frames.append(Tj @ _motion(k, q[i], j.type == "prismatic") @ P)
            continue
        z.append(frames[-1][:, :3, 2].T)
        pa.append(frames[-1][:, :3, 3].T)
        th = j.theta + (q[i] if j.type == "revolute" else 0.0)
        d = j.d + (q[i] if j.type == "prismatic" else 0.0)
        ct, st, cal, sal = np.cos(th), np.sin(th), math.cos(j.alpha), math.sin(j.alpha)
        A = np.zeros((K, 4, 4))
        A[:, 0, 0], A[:, 0, 1], A[:, 0, 2], A[:, 0, 3] = ct, -st * cal, st * sal, j.a * ct
        A[:, 1, 0], A[:, 1, 1], A[:, 1, 2], A[:, 1, 3] = st, ct * cal, -ct * sal, j.a * st
        A[:, 2, 1], A[:, 2, 2], A[:, 2, 3] = sal, cal, d
        A[:, 3, 3] = 1.0
        frames.append(frames[-1] @ A)
    o = [f[:, :3, 3].T for f in frames]  # 3 x K
    tau_d, tau_l = np.zeros((n, K)), np.zeros((n, K))
    t = (np.arange(strips) + 0.5) / strips
    for jl, joint in enumerate(leg.joints, start=1):
        R, oj = frames[jl][:, :3, :3], o[jl]
        # the link's rigid velocity field: v(p) = v_o + w x (p - o_jl), from the joint columns
        w = np.zeros((3, K))
        v_o = -vw.copy()
        for i in range(1, jl + 1):
            if leg.joints[i - 1].type == "revolute":
                w += qd[i - 1] * z[i - 1]
                v_o += qd[i - 1] * _cross(z[i - 1], oj - pa[i - 1])
            else:
                v_o += qd[i - 1] * z[i - 1]
        for seg in joint.segments:
            s0, s1 = np.asarray(seg.start), np.asarray(seg.end)
            L = seg.length
            e = (R @ ((s1 - s0) / L)).T  # 3 x K
            m = (R @ np.asarray(seg.section.major_axis)).T
            r0 = (R @ s0).T  # start point relative to o_jl
            pts = (oj + r0)[:, :, None] + (L * t)[None, None, :] * e[:, :, None]  # 3 x K x S
            v = (v_o + _cross(w, r0))[:, :, None] + _cross(w[:, :, None], (L * t)[None, None, :] * e[:, :, None])
            ve = (v * e[:, :, None]).sum(axis=0)
            vn = v - ve * e[:, :, None]
            speed = np.sqrt((vn * vn).sum(axis=0))
            sigma = np.arctan2((_cross(m[:, :, None], vn) * e[:, :, None]).sum(axis=0),
                               (vn * m[:, :, None]).sum(axis=0))
            c, s = np.cos(sigma), np.sin(sigma)
            sec = seg.section
            dx = L / strips
            CD = np.broadcast_to(coefficient(sec.drag, c, s, "drag"), speed.shape)
            forces = [(tau_d, (-0.5 * rho * sec.drag_width * dx) * (CD * speed) * vn)]
            if sec.lift is not None:
                CL = np.broadcast_to(coefficient(sec.lift, c, s, "lift"), speed.shape)
                forces.append((tau_l, (-0.5 * rho * sec.lift_width * dx) * (CL * speed)
                               * _cross(e[:, :, None], vn)))
            for tau, f in forces:
                F = f.sum(axis=2)
                M = _cross(pts, f).sum(axis=2)  # about the base origin
                if tau is tau_d and not sec.circular:  # the section turning about its own axis
                    M = M + _axial_moment(sec, rho, (w * e).sum(axis=0), L) * e
                for i in range(1, jl + 1):
                    if leg.joints[i - 1].type == "revolute":
                        tau[i - 1] += (z[i - 1] * (M - _cross(pa[i - 1], F))).sum(axis=0)
                    else:
                        tau[i - 1] += (z[i - 1] * F).sum(axis=0)
    return tau_d, tau_l


def _section_added_mass(sec, rho: float) -> tuple[float, float]:
    """Added mass per unit length [kg/m] for motion along the section's major and minor axes: a circle
    ``C_a rho pi d^2 / 4`` both ways, an ellipse (and a flat section, the ellipse of its axes) with semi-axes
    ``a >= b``: ``C_a rho pi b^2`` along the major axis, ``C_a rho pi a^2`` across it (MODEL.md §6)."""
    ca_ = sec.added_mass_coefficient
    if sec.circular:
        mu = ca_ * rho * math.pi * sec.major**2 / 4
        return mu, mu
    a, b = sec.major / 2, sec.minor / 2
    return ca_ * rho * math.pi * b * b, ca_ * rho * math.pi * a * a


def added_mass_energy(leg: Leg, rho: float, q, qd, water, points: int = 24) -> float:
    """Kinetic energy [J] of the water the strips entrain, from their velocity relative to the water:
    ``1/2 sum int (v - u)^T M_x (v - u) dx`` (MODEL.md §6) with ``v`` the point's velocity (own DH chain, joint
    columns ``z x (p - o)``) and ``u = water(p)`` [m/s] the water's velocity at the body-frame point ``p``
    relative to the body. ``points`` Gauss points per segment. The rotational added inertia about a segment's
    own axis is left out: the water does not turn, so it has no cross term with the flow."""
    q, qd = np.asarray(q, float), np.asarray(qd, float)
    Rb, pb = np.asarray(leg.base_rotation), np.asarray(leg.base_xyz)
    T, axes, pts = _frames(leg, q)
    t, wt = np.polynomial.legendre.leggauss(points)
    energy = 0.0
    for jl, joint in enumerate(leg.joints, start=1):
        R, o = T[jl][:3, :3], T[jl][:3, 3]
        for seg in joint.segments:
            s0, s1, L, e, m = _segment_axes(seg, R)
            n = np.cross(e, m)
            mu_m, mu_n = _section_added_mass(seg.section, rho)
            for tk, wk in zip(t, wt, strict=True):
                p = o + R @ (s0 + (tk + 1) / 2 * (s1 - s0))
                v = np.zeros(3)
                for i in range(1, jl + 1):
                    z, oi = axes[i - 1], pts[i - 1]
                    v += qd[i - 1] * (np.cross(z, p - oi) if leg.joints[i - 1].type == "revolute" else z)
                u = Rb.T @ np.asarray(water(Rb @ p + pb), float)
                r = v - u
                energy += 0.5 * (L * wk / 2) * (mu_m * (m @ r) ** 2 + mu_n * (n @ r) ** 2)
    return energy


def added_mass_lagrange(leg: Leg, rho: float, q, qd, qdd, water, h: float = 1e-5) -> np.ndarray:
    """``d/dt(dT_A/dqd) - dT_A/dq`` [N m] of :func:`added_mass_energy` by central differences along the path
    ``q(t) = q + qd t + qdd t^2 / 2``: the generalized force the joints must add for the water's kinetic
    energy, with the water relative to the body given by ``water(p)``. The second method for
    :func:`crabster_plan.model.dynamics.added_mass_flow` (and, with ``water = 0``, for the added mass in ``M``
    and ``C``)."""
    q, qd, qdd = (np.asarray(x, float) for x in (q, qd, qdd))
    n = q.size

    def T(qq, vv):
        return added_mass_energy(leg, rho, qq, vv, water)

    def dT_dqd(qq, vv):
        g = np.zeros(n)
        for i in range(n):
            dv = np.zeros(n)
            dv[i] = 1.0
            g[i] = (T(qq, vv + dv) - T(qq, vv - dv)) / 2  # exact: T is quadratic in the rates
        return g

    def at(t):
        return q + qd * t + 0.5 * qdd * t * t, qd + qdd * t

    ddt = (dT_dqd(*at(h)) - dT_dqd(*at(-h))) / (2 * h)
    dq = np.zeros(n)
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        dq[i] = (T(q + e, qd) - T(q - e, qd)) / (2 * h)
    return ddt - dq
