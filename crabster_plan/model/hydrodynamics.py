"""Strip-theory drag and lift on slender segments, integrated into generalized fluid torques.

MODEL.md §3-5; the paper's eq. (2)-(4), (10)-(20). Per unit length of a segment with unit axis ``e``,
major axis ``m`` and ``n = e x m``, at relative velocity ``v`` (point velocity minus water velocity):

====================  =================================================================================
``v_n``               ``(I - e e^T) v``, the normal velocity (eq. (3)-(4))
``|v_n|_eps``         ``sqrt(v_n . v_n + eps^2)``, the smooth speed used by the optimiser (exact at 0)
``cos, sin sigma``    ``m . v_n / |v_n|``, ``n . v_n / |v_n|`` (MODEL.md §4; replaces the garbled eq. (22))
``f_D``               ``-1/2 rho d_D C_D(sigma) |v_n| v_n``                           (eq. (2))
``f_L``               ``-1/2 rho d_L C_L(sigma) |v_n| (e x v_n)``                     (eq. (18))
``m_e``               ``-rho C_D(90 deg) w_e |w_e| c^4 / 64 e``, the section's rotational damping about its
                      own axis (non-circular sections, chord ``c = d_m``, ``w_e = w . e``; MODEL.md §6)
``m_CP``              ``-1/2 rho d_M^2 C_M(sigma) |v_n|^2 e``, the centre-of-pressure moment of an optional
                      ``moment:`` coefficient (MODEL.md §6); positive ``C_M`` turns the section broadside
====================  =================================================================================

Strip theory puts ``f_D`` and ``f_L`` on the centre line, so a section turning about its own axis would feel
nothing from them: a roll joint would feather its paddle for free. ``m_e`` is the moment of a flat plate of
chord ``c`` turning about its mid-chord, from the same quadratic drag across the chord,
``2 int_0^{c/2} 1/2 rho C_D (w r)|w r| r dr = rho C_D w|w| c^4 / 64`` per unit length, with ``C_D`` the
section's drag coefficient broadside (``C_N`` for ``flat_plate``; the table at 90 deg); for an ellipse it is
the thin-plate approximation. Circular sections get none (skin friction is not modelled).

``m_CP`` is the moment of the normal force about the axis when the centre of pressure is off mid-chord, from a
section's optional ``moment:`` coefficient (a ``table`` in degrees, or ``flat_plate``: ``C_M = C_N/4 sin cos``,
the centre of pressure ``c/4 cos sigma`` ahead of mid-chord, quarter chord edge-on, mid-chord broadside). The
inviscid part of this moment is already the Munk moment of the relative-flow added mass
(:func:`crabster_plan.model.dynamics.added_mass_flow`; for attached flow at small incidence the two are the
same, ``pi/4 rho c^2 U^2 sigma``), so a ``moment:`` coefficient should hold what measured data add to it;
none is given by default. The 2-D Munk moment
``(m_22 - m_11) v_1 v_2`` of a section in cross flow is *not* added here: for the leg's own motion through
still water it is already in ``C(q, qd) qd``, which comes from the added-mass kinetic energy (Kirchhoff's
equations, :mod:`.inertia`, :mod:`.dynamics`); its share from a current belongs with the relative-velocity
added-mass terms.

Along a rigid segment ``v_n(x) = a + x b`` is affine in the arc length x, with ``a, b`` normal to e. The
segment's force ``F = int f dx`` and moment about the link origin ``M = r0 x F + e x int x f dx`` are what
the Jacobian transpose maps to joint torques (eq. (10)-(17)).

Quadratures (chosen by name, :data:`QUADRATURES`):

``strips``       the paper's s equal strips, one point at each strip's end (eq. (11)-(12)); first order
``midpoint``     s equal strips sampled at their centres; second order
``gauss``        n-point Gauss-Legendre over the segment
``gauss_split``  n-point Gauss-Legendre on each side of the point of least normal speed, where ``|v_n|`` has
                 its kink; the integrand is smooth on each piece
``exact``        circular sections: the closed form of ``int x^k |a + x b| (a + x b) dx`` (k = 0, 1) in
                 terms of ``asinh``; non-circular sections: Gauss-Legendre on a mesh graded towards the point
                 of least normal speed (:func:`_graded_split`; 0.6 n, 0.6 n, 0.8 n points on three pieces
                 per side, 40 points for n = 10)

Accuracy of :data:`RECOMMENDED` (``exact``, n = 10), the max over 10,000 random states per shipped leg in
still water and 10,000 in a current (the sample of ``crabster-plan bench torque``) of ``|tau - ref| / |ref|``
per part against a converged independent integration
(:func:`crabster_plan.model.reference.fluid_torque_converged`): ``tau_drag`` 5e-8, ``tau_lift`` 4.5e-7 (at a
state whose lift is 1/800 of its drag), ``tau_fluid`` 5e-9; 99.9th percentiles 7e-9, 5e-8, 1e-9. Before the
graded rule (``gauss_split`` on these sections) 1-4 % of the rear leg's states exceeded 1e-6 (worst 4e-5 on
the drag, 2.5e-4 on the lift, 4e-6 on ``tau_fluid``). n = 14 gives 4e-8 on the lift.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from crabster_plan.model.environment import WaterColumn
from crabster_plan.model.robot import Leg, Segment

from .kinematics import forward_kinematics, link_twists, wrenches_to_torques
from .sections import coefficient

QUADRATURES = ("strips", "midpoint", "gauss", "gauss_split", "exact")


@dataclass(frozen=True)
class Quadrature:
    """How each segment's strip integral is computed: ``method`` in :data:`QUADRATURES`, ``n`` strips or
    Gauss points (per piece for ``gauss_split``; for ``exact``, the points used on non-circular sections)."""

    method: str = "exact"
    n: int = 10

    def __post_init__(self) -> None:
        if self.method not in QUADRATURES:
            raise ValueError(f"unknown quadrature {self.method!r}; expected one of {', '.join(QUADRATURES)}")
        if self.n < 1:
            raise ValueError("quadrature needs n >= 1")

    @property
    def label(self) -> str:
        return f"{self.method}-{self.n}"


RECOMMENDED = Quadrature("exact", 10)


def _rule(method: str, n: int, L) -> tuple[list, list]:
    """Nodes and weights on [0, L]."""
    if method == "strips":
        return [L * i / n for i in range(n)], [L / n] * n
    if method == "midpoint":
        return [L * (i + 0.5) / n for i in range(n)], [L / n] * n
    t, w = np.polynomial.legendre.leggauss(n)
    return [L * (ti + 1) / 2 for ti in t], [L * wi / 2 for wi in w]


def smooth_speed(vn, eps):
    """``sqrt(v_n . v_n + eps^2)`` [m/s]. The floor of 1e-300 under the root changes no value but gives the
    exact (``eps = 0``) model a finite derivative at rest, which implicit integrators and IPOPT need."""
    return ca.sqrt(ca.fmax(ca.dot(vn, vn) + eps**2, 1e-300))


@dataclass
class SegmentLoad:
    """Hydrodynamic load of one segment in the leg base frame: ``F`` [N] and ``M`` [N m] about the link
    origin, split into drag and lift."""

    F_drag: ca.SX
    M_drag: ca.SX
    F_lift: ca.SX
    M_lift: ca.SX


def _strip_forces(seg: Segment, rho: float, E, m, a, b, x, eps, shear=None):
    """Drag and lift per unit length [N/m] at arc length x (eq. (2), (18)); ``shear(x)`` [m/s] is what a current
    profile adds to the water's velocity there (base frame), None for a uniform current."""
    vn = a + x * b
    if shear is not None:
        u = shear(x)
        vn = vn - (u - E * ca.dot(E, u))
    speed = smooth_speed(vn, eps)
    sec = seg.section
    if sec.circular:
        fd = -0.5 * rho * sec.drag_width * sec.drag.value * speed * vn
        return fd, ca.SX.zeros(3), 0
    # cos/sin of the angle of attack; a strip at rest gets 0/1 instead of 0/0 (its force is zero anyway).
    safe = ca.if_else(speed > 0, speed, 1)
    c = ca.dot(m, vn) / safe
    s = ca.dot(ca.cross(E, m), vn) / safe
    fd = -0.5 * rho * sec.drag_width * coefficient(sec.drag, c, s, "drag") * speed * vn
    if sec.moment is not None:  # centre-of-pressure moment about the axis: positive C_M turns it broadside
        fd_m = -0.5 * rho * sec.moment_width**2 * coefficient(sec.moment, c, s, "moment") * speed * speed
    else:
        fd_m = 0
    if sec.lift is None:
        return fd, ca.SX.zeros(3), fd_m
    fl = -0.5 * rho * sec.lift_width * coefficient(sec.lift, c, s, "lift") * speed * ca.cross(E, vn)
    return fd, fl, fd_m


def _quadrature_sums(seg, rho, E, m, a, b, eps, nodes, weights, shear=None):
    """``(int f_D, int x f_D, int f_L, int x f_L, int m_CP)`` from a rule (``m_CP`` the centre-of-pressure moment
    about the axis, a scalar along ``E``)."""
    FD = XD = FL = XL = ca.SX.zeros(3)
    MZ = 0
    for x, w in zip(nodes, weights, strict=True):
        fd, fl, mz = _strip_forces(seg, rho, E, m, a, b, x, eps, shear)
        FD, XD = FD + w * fd, XD + (w * x) * fd
        FL, XL = FL + w * fl, XL + (w * x) * fl
        MZ = MZ + w * mz
    return FD, XD, FL, XL, MZ


def _split_point(a, b, L):
    """Arc length of least normal speed, clamped to [0, L] (0 for a segment that does not turn)."""
    bb = ca.dot(b, b)
    xs = ca.if_else(bb > 1e-300, -ca.dot(a, b) / ca.if_else(bb > 1e-300, bb, 1), 0)
    return ca.fmin(ca.fmax(xs, 0), L)


def _gauss_split(seg, rho, E, m, a, b, eps, L, n):
    """n-point Gauss-Legendre on ``[0, x*]`` and ``[x*, L]`` (``x*`` from :func:`_split_point`)."""
    xs = _split_point(a, b, L)
    sums = None
    for lo, hi in ((0, xs), (xs, L)):
        nodes, weights = _gauss_on(lo, hi, n)
        part = _quadrature_sums(seg, rho, E, m, a, b, eps, nodes, weights)
        sums = part if sums is None else tuple(p + q for p, q in zip(sums, part, strict=True))
    return sums


GRADING = (0.04, 0.2)
"""Break points of the graded rule, as fractions of the distance from ``x*`` to the segment's end."""


def graded_points(n: int) -> tuple[int, int, int]:
    """Gauss points on the pieces ``[0, 0.04]``, ``[0.04, 0.2]``, ``[0.2, 1]`` of one side: ``0.6 n``,
    ``0.6 n`` and ``0.8 n`` (6, 6, 8 for the recommended n = 10: 40 points per segment)."""
    return max(2, round(0.6 * n)), max(2, round(0.6 * n)), max(2, round(0.8 * n))


def _gauss_on(lo, hi, n: int) -> tuple[list, list]:
    t, w = np.polynomial.legendre.leggauss(n)
    h = hi - lo
    return [lo + h * (ti + 1) / 2 for ti in t], [h * wi / 2 for wi in w]


def _graded_split(seg, rho, E, m, a, b, eps, L, n, shear=None, split=None):
    """Gauss-Legendre on a geometric mesh graded towards ``x*``, the point of least normal speed.

    Near ``x*`` the speed is ``|b| sqrt((x - x*)^2 + h^2)`` with ``h = |a x b| / |b|^2`` (plus the smoothing):
    the integrand has complex singularities at ``x* +- i h``. When ``h`` is a small fraction of the segment
    but not zero (a flat or elliptic segment whose normal velocity nearly vanishes part-way along it), a
    plain n-point rule on ``[x*, L]`` sees a near-singularity at its end and loses digits (up to 5e-5
    relative on the drag and lift of the shipped legs with ``gauss_split``). On each side of ``x*`` the graded
    rule cuts the side of length ``l`` at ``x* +- 0.04 l`` and ``x* +- 0.2 l`` (:data:`GRADING`): every piece
    but the innermost is at least a quarter of its own length away from the singularity (its Bernstein
    ellipse radius is >= 2.6 whatever h), and the innermost, which may touch it, carries only ~0.04^3 of the
    side's load when h is small (the integrand grows like ``(x - x*)^2`` away from a near-kink). Points
    per piece: :func:`graded_points`. Measured on 20,000 random states per shipped leg, half of them in a
    current, against :func:`crabster_plan.model.reference.fluid_torque_converged`: worst 4.5e-7 relative on
    ``tau_lift``, 5e-8 on ``tau_drag`` (module docstring; ``tests/test_quadrature_accuracy.py``). The break points move
    smoothly with ``x*``, so the rule stays differentiable for the NLPs (``eps > 0``).
    """
    xs = _split_point(*(split or (a, b)), L)
    r = (0.0, *GRADING, 1.0)
    pts = graded_points(n)
    sums = None
    for k in range(len(r) - 1):
        for lo, hi in ((xs * (1 - r[k + 1]), xs * (1 - r[k])), (xs + (L - xs) * r[k], xs + (L - xs) * r[k + 1])):
            nodes, weights = _gauss_on(lo, hi, pts[k])
            part = _quadrature_sums(seg, rho, E, m, a, b, eps, nodes, weights, shear)
            sums = part if sums is None else tuple(p + q for p, q in zip(sums, part, strict=True))
    return sums


def speed_moments(a, b, L, eps):
    """Closed form of ``I_k = int_0^L x^k sqrt(|a + x b|^2 + eps^2) dx`` for k = 0, 1, 2.

    With ``A = |b|^2``, the shift ``u = x - x*``, ``x* = -a.b / A`` and ``h^2 = |a x b|^2 / A^2 + eps^2 / A``,
    the speed is ``sqrt(A) sqrt(u^2 + h^2)`` and
    ``int S = (u S + h^2 asinh(u/h)) / 2``, ``int u S = S^3 / 3``, ``int u^2 S = u S^3 / 4 - h^2 int S / 4``.
    These lose digits when the segment barely turns (x* or h far beyond the segment): the terms grow like
    ``(x*/L)^2``. There the integrand's complex singularities ``x* +- i h`` lie more than 3 L from [0, L], so
    6-point Gauss-Legendre is exact to rounding (Bernstein-ellipse radius > 12, error < 1e-13), and that
    regime uses it; within it, the closed form loses at most ~20x rounding.
    """
    A = ca.dot(b, b)
    As = ca.if_else(A > 1e-300, A, 1)
    xs = -ca.dot(a, b) / As
    axb = ca.cross(a, b)
    h2 = ca.fmax(ca.dot(axb, axb) / As**2 + eps**2 / As, 1e-300)
    h = ca.sqrt(h2)
    sA = ca.sqrt(As)

    def K(u):
        S = ca.sqrt(u * u + h2)
        k0 = 0.5 * (u * S + h2 * ca.asinh(u / h))
        k1 = S**3 / 3
        k2 = u * S**3 / 4 - h2 * k0 / 4
        return k0, k1, k2

    u0, u1 = -xs, L - xs
    a0, a1, a2 = K(u0)
    b0, b1, b2 = K(u1)
    J0, J1, J2 = b0 - a0, b1 - a1, b2 - a2
    closed = (sA * J0, sA * (J1 + xs * J0), sA * (J2 + 2 * xs * J1 + xs * xs * J0))

    t, w = np.polynomial.legendre.leggauss(6)
    g = [0, 0, 0]
    for ti, wi in zip(t, w, strict=True):
        x = L * (ti + 1) / 2
        sp = smooth_speed(a + x * b, eps)
        for k in range(3):
            g[k] = g[k] + (L * wi / 2) * x**k * sp
    far = ca.logic_or(ca.logic_or(A <= 1e-300, h > 3 * L), ca.fabs(xs - L / 2) > 4 * L)
    return tuple(ca.if_else(far, gk, ck) for gk, ck in zip(g, closed, strict=True))


def segment_load(seg: Segment, rho: float, R, v_origin, w, v_water, eps, quad: Quadrature,
                 o=None, excess=None) -> SegmentLoad:
    """Hydrodynamic force and moment (about its link's origin) of one segment, leg base frame.

    ``R`` rotation base <- link frame, ``v_origin`` [m/s] and ``w`` [rad/s] the link frame's twist, ``v_water``
    [m/s] the water velocity (base frame), ``eps`` [m/s] the speed smoothing. With a current profile,
    ``excess(p)`` [m/s] is what it adds to ``v_water`` at a base-frame point ``p`` and ``o`` the link origin
    [m, base frame]: ``v_n`` is then no longer affine in x, and every section takes the graded rule (centred on
    the least normal speed of the affine part) with the water evaluated at each Gauss point.
    """
    p0 = ca.mtimes(R, ca.DM(seg.start))
    E = ca.mtimes(R, ca.DM(seg.axis))
    m = ca.mtimes(R, ca.DM(seg.section.major_axis))
    L = seg.length
    # v_n(x) = a + x b: projection of the start point's relative velocity, and the normal part of w x e.
    v0 = v_origin + ca.cross(w, p0) - v_water
    a = v0 - E * ca.dot(E, v0)
    b = ca.cross(w, E)
    if excess is not None:
        start = o + p0

        def shear(x):
            return excess(start + x * E)

        def normal(u):
            return u - E * ca.dot(E, u)

        # the kink of |v_n| sits where the normal speed is least; the profile moves it, so locate it on the
        # affine interpolation of v_n between the segment's ends
        e0, e1 = normal(shear(0)), normal(shear(L))
        split = (a - e0, b - (e1 - e0) / L)
        n = quad.n if quad.method in ("exact", "gauss_split") else max(quad.n // 2, 2)
        FD, XD, FL, XL, MZ = _graded_split(seg, rho, E, m, a, b, eps, L, n, shear, split)
    elif quad.method == "exact" and seg.section.circular:
        I0, I1, I2 = speed_moments(a, b, L, eps)
        k = -0.5 * rho * seg.section.drag_width * seg.section.drag.value
        FD, XD = k * (a * I0 + b * I1), k * (a * I1 + b * I2)
        FL = XL = ca.SX.zeros(3)
        MZ = 0
    elif quad.method == "exact":
        FD, XD, FL, XL, MZ = _graded_split(seg, rho, E, m, a, b, eps, L, quad.n)
    elif quad.method == "gauss_split":
        FD, XD, FL, XL, MZ = _gauss_split(seg, rho, E, m, a, b, eps, L, quad.n)
    else:
        nodes, weights = _rule(quad.method, quad.n, L)
        FD, XD, FL, XL, MZ = _quadrature_sums(seg, rho, E, m, a, b, eps, nodes, weights)
    M_axis = axial_damping_moment(seg, rho, E, w, eps)
    if seg.section.moment is not None:
        M_axis = M_axis + MZ * E
    return SegmentLoad(FD, ca.cross(p0, FD) + ca.cross(E, XD) + M_axis, FL, ca.cross(p0, FL) + ca.cross(E, XL))


def axial_damping_moment(seg: Segment, rho: float, E, w, eps):
    """Rotational damping [N m] of a non-circular segment turning about its own axis ``E`` at the link rate
    ``w`` [rad/s] (base frame; the water does not rotate): ``-rho C_D(90 deg) c^4 / 64 w_e |w_e| L E`` with
    ``w_e = w . E``, ``c`` the major axis (module docstring). ``|w_e|`` is smoothed like the strip speeds, at the
    section's tip: ``sqrt((w_e c/2)^2 + eps^2) / (c/2)``, exact at ``eps = 0``. Zero for circular sections."""
    sec = seg.section
    if sec.circular:
        return ca.SX.zeros(3)
    c = sec.major
    we = ca.dot(w, E)
    tip = ca.sqrt(ca.fmax((0.5 * c * we) ** 2 + eps**2, 1e-300))
    cd90 = coefficient(sec.drag, 0.0, 1.0, "drag")
    return (-rho * cd90 * c**4 / 64 * seg.length / (0.5 * c)) * we * tip * E


@dataclass
class LegHydrodynamics:
    """Symbolic result for one leg: torques the water exerts on the joints [N m], and the net wrench the
    leg's segments take from the water, expressed in the body frame (moment about the body origin)."""

    tau_drag: ca.SX
    tau_lift: ca.SX
    force_body: ca.SX
    moment_body: ca.SX

    @property
    def tau_fluid(self) -> ca.SX:
        return self.tau_drag + self.tau_lift


def base_excess(leg: Leg, water: WaterColumn | None):
    """``excess(p)`` [m/s]: what the current profile adds to the flow at a leg-base-frame point ``p``, in the
    leg base frame (None for a uniform current)."""
    if water is None:
        return None
    Rb = ca.DM(np.array(leg.base_rotation))
    pb = ca.DM(np.array(leg.base_xyz))

    def excess(p):
        return ca.mtimes(Rb.T, water.excess(pb + ca.mtimes(Rb, p)))

    return excess


def leg_hydrodynamics(leg: Leg, rho: float, q, qd, flow_body, eps, quad: Quadrature = RECOMMENDED,
                      frames=None, water: WaterColumn | None = None) -> LegHydrodynamics:
    """Generalized hydrodynamic torques of ``leg`` (eq. (17), (19), (20): ``D = -tau_fluid``).

    ``flow_body`` [m/s] is the water velocity relative to the body, in the body frame: the current minus the
    body's velocity, ``v_c - U`` (MODEL.md §1), at the profile's reference height when ``water`` gives a current
    profile (:class:`~crabster_plan.model.environment.WaterColumn`). ``eps`` [m/s] smooths ``|v_n|``.
    """
    Rb = ca.DM(np.array(leg.base_rotation))
    pb = ca.DM(np.array(leg.base_xyz))
    v_water = ca.mtimes(Rb.T, flow_body)
    excess = base_excess(leg, water)
    fr = frames if frames is not None else forward_kinematics(leg, q)
    v, w = link_twists(leg, fr, qd)
    n = leg.dof
    zero = ca.SX.zeros(3)
    FD, MD, FL, ML = ([zero] * (n + 1) for _ in range(4))
    for j, joint in enumerate(leg.joints, start=1):
        for seg in joint.segments:
            ld = segment_load(seg, rho, fr.R[j], v[j], w[j], v_water, eps, quad, fr.o[j], excess)
            FD[j], MD[j] = FD[j] + ld.F_drag, MD[j] + ld.M_drag
            FL[j], ML[j] = FL[j] + ld.F_lift, ML[j] + ld.M_lift
    tau_d = wrenches_to_torques(leg, fr, FD, MD)
    tau_l = wrenches_to_torques(leg, fr, FL, ML)
    F = zero
    M = zero  # about the base origin
    for j in range(1, n + 1):
        Fj = FD[j] + FL[j]
        F = F + Fj
        M = M + MD[j] + ML[j] + ca.cross(fr.o[j], Fj)
    F_body = ca.mtimes(Rb, F)
    M_body = ca.mtimes(Rb, M) + ca.cross(pb, F_body)
    return LegHydrodynamics(tau_d, tau_l, F_body, M_body)
