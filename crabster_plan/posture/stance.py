"""The whole robot standing in a current: net loads, foot forces, friction and tip-over margins (issue 7).

The robot stands at rest on a level seabed in a uniform current. Every load comes from the model functions
(:class:`~crabster_plan.model.leg_model.LegModel` ``fluid_torque``, ``weight_wrench``, ``inverse_dynamics``;
:class:`~crabster_plan.model.body.BodyModel` ``hydro``, ``weight``; MODEL.md §5-6); this module only places
them in the world and balances them against the seabed. The constrained multi-start posture optimisation
built on it is :mod:`crabster_plan.posture.stance_optimise`.

Frames and symbols
==================

===============  ======================================================================================
``q``            all legs' postures [rad], concatenated in ``robot.legs`` order (``StanceModel.slices``)
``roll, pitch``  body attitude [rad]: ``R = Ry(pitch) Rx(roll)`` (world <- body); no yaw, the current's
                 direction carries the heading
``h``            body height [m]: the world frame has its origin at the body origin, z up; the seabed is
                 the plane ``z = -h``
``v_c``          current [m/s], world frame (:func:`~crabster_plan.model.environment.current_from`); the
                 body is at rest, so the flow seen in the body frame is ``R^T v_c`` and gravity there
                 ``R^T (0, 0, -9.80665)``
``F_h, M_h``     hydrodynamic force [N] and moment [N m] about the body origin, world frame:
                 ``R (body.hydro(R^T v_c) + sum_l fluid_torque(q_l, 0, R^T v_c).force/moment_body)``
``F_w, M_w``     gravity plus buoyancy, the same way: ``R (body.weight + sum_l weight_wrench(q_l, R^T g))``
``p_l``          foot of leg l (origin of its last frame) [m], world: ``R foot_body(q_l)``; its gap to the
                 seabed is ``p_l,z + h``
``F_R, M_R``     ground reaction (about the body origin, world): ``F_R = -(F_h + F_w)``,
                 ``M_R = -(M_h + M_w)``
``f_l``          reaction on foot l [N], world; ``sum f_l = F_R``, ``sum p_l x f_l = M_R``
``mu``           friction coefficient foot-seabed
===============  ======================================================================================

Quantities of a stance (:func:`evaluate_stance`)
================================================

- **drag force** ``|F_h,xy|`` [N] and **overturning moment** ``|(M_h - c0 x F_h)_xy|`` [N m], the horizontal
  moment of the hydrodynamic load about the seabed point ``c0 = (0, 0, -h)`` below the body origin.
- **friction usage** ``u = |F_R,xy| / (mu F_R,z)`` of the whole robot sliding as one (``u < 1`` stands),
  **friction margin** ``1 - u``. ``F_R,z <= 0`` means the robot floats (``floats``; usage is then inf).
- **centre of pressure** ``c`` on the seabed, where the reaction's moment has no horizontal part:
  ``c_x = -(M_R,y + h F_R,x) / F_R,z``, ``c_y = (M_R,x - h F_R,y) / F_R,z``. A horizontal force ``F`` acting
  at height ``z`` above the seabed on a robot of weight ``W`` in water moves it by ``F z / W`` downstream.
- **tip-over margin**: signed distance [m] from ``c`` to the nearest edge of the support polygon (the convex
  hull of the feet in world x-y), positive inside.
- **foot forces**: the least-squares distribution ``min sum |f_l|^2`` subject to equilibrium, ``f_z >= 0``
  and the friction cone in its smooth squared form ``f_x^2 + f_y^2 <= mu^2 f_z^2``: a small NLP solved by
  IPOPT (it is convex in ``f`` up to the squared cone; :meth:`StanceModel.distribute`). When no such
  distribution exists (the centre of pressure outside the polygon, or friction exceeded) the status says
  so and the minimum-norm equilibrium forces without the inequalities are reported instead.
- **holding torques** with the feet loaded: ``tau_l = inverse_dynamics(q_l, 0, 0, R^T v_c, R^T g, 0) -
  J_l^T (R^T f_l)``, ``J_l`` the body-frame foot Jacobian (``ca.jacobian`` of
  :func:`~crabster_plan.plan.transcription.leg_points_body`); **holding ratio** ``max_i |tau_i| / torque_limit_i``.

Quadrature: at rest (``qd = 0``) in a uniform flow the strip's normal velocity is the same at every point of a
straight segment, so the force per unit length is constant and the moments and torques are affine in the
position along the segment. Any rule that integrates affine functions exactly (midpoint, Gauss, the exact
form; not the left-point ``strips`` rule) then gives the exact integral, and :data:`AT_REST` (one Gauss point)
is what :class:`StanceModel` uses by default. The tests compare it with ``gauss-2`` and ``exact-10``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from functools import cached_property

import casadi as ca
import numpy as np

from crabster_plan.model.body import BodyModel
from crabster_plan.model.constants import G0
from crabster_plan.model.environment import UNIFORM, CurrentProfile, WaterColumn
from crabster_plan.model.hydrodynamics import RECOMMENDED, Quadrature
from crabster_plan.model.kinematics import forward_kinematics
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.points import inverse_kinematics, leg_points_body, nominal_foot
from crabster_plan.model.robot import Robot
from crabster_plan.model.support import convex_hull, is_convex_ccw, polygon_margin
from crabster_plan.posture.search import search_box, torque_limits

AT_REST = Quadrature("gauss", 1)  # exact at rest in a uniform flow (module docstring)
LOAD_OUTPUTS = ("hydro_force", "hydro_moment", "weight_force", "weight_moment", "feet", "gaps")


def attitude(roll, pitch):
    """``R = Ry(pitch) Rx(roll)`` (world <- body) for numbers (numpy) or CasADi symbols."""
    if isinstance(roll, (ca.SX, ca.MX)) or isinstance(pitch, (ca.SX, ca.MX)):
        cr, sr, cp, sp = ca.cos(roll), ca.sin(roll), ca.cos(pitch), ca.sin(pitch)
        return ca.vertcat(ca.horzcat(cp, sp * sr, sp * cr), ca.horzcat(0, cr, -sr), ca.horzcat(-sp, cp * sr, cp * cr))
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    return np.array([[cp, sp * sr, sp * cr], [0.0, cr, -sr], [-sp, cp * sr, cp * cr]])


@dataclass(frozen=True)
class Stance:
    """All legs' postures ``q`` [rad] (robot.legs order), body ``roll``, ``pitch`` [rad] and ``height`` [m]."""

    q: np.ndarray
    roll: float = 0.0
    pitch: float = 0.0
    height: float = 1.0

    def leg(self, model: StanceModel, name: str) -> np.ndarray:
        """The posture [rad] of the leg called ``name``."""
        return np.asarray(self.q)[model.slices[model.leg_names.index(name)]]


@dataclass(frozen=True)
class StanceConditions:
    """What a stance stands in: ``current`` [m/s, world]; ``friction`` mu; ``torque_margin`` the admissible
    holding ratio ``|tau| / torque_limit``; ``min_normal_force`` [N] per foot (optimiser); optional
    ``min_tipover_margin`` [m] and ``max_friction_usage`` (optimiser constraints, None = off); ``eps`` [m/s]
    the speed smoothing of the optimiser's model (reports use the exact model, eps = 0)."""

    current: tuple[float, float, float] = (0.0, 0.0, 0.0)
    friction: float = 0.5
    torque_margin: float = 1.0
    min_normal_force: float = 10.0
    min_tipover_margin: float | None = None
    max_friction_usage: float | None = None
    eps: float = 1e-4


class StanceModel:
    """The whole robot's model for stances: one :class:`LegModel` per leg and the :class:`BodyModel`.

    ``n`` joints in all, ``slices[i]`` the joints of leg i in ``q``, ``order`` the legs' cyclic order around
    the body (counter-clockwise from above, by the angle of each hip's base position), ``mirror_leg[i]`` the
    leg that is leg i's mirror image about the body x-z plane and ``mirror_sign[i]`` the joint signs that map
    a posture to its mirror image. CasADi functions :attr:`loads` and :attr:`holding`; the same as expressions
    (:meth:`symbolic`, :meth:`symbolic_holding`, :meth:`symbolic_clearance`) for bigger graphs such as the NLP;
    :meth:`distribute` the foot forces. ``quadrature`` defaults to :data:`AT_REST` (exact at rest).
    """

    def __init__(self, robot: Robot, quadrature: Quadrature = AT_REST, profile: CurrentProfile = UNIFORM) -> None:
        self.robot = robot
        self.profile = profile
        if not profile.uniform and quadrature == AT_REST:
            quadrature = RECOMMENDED  # the flow varies along each segment: one point is no longer exact
        self.quadrature = quadrature
        self.legs = [LegModel(robot, leg, quadrature) for leg in robot.legs]
        self.body = BodyModel(robot)
        self.rho = self.body.rho
        self.leg_names = [leg.name for leg in robot.legs]
        self.L = len(self.legs)
        sizes = [m.n for m in self.legs]
        starts = np.cumsum([0] + sizes)
        self.slices = [slice(int(a), int(b)) for a, b in zip(starts[:-1], starts[1:], strict=True)]
        self.n = int(starts[-1])
        angles = [math.atan2(leg.base_xyz[1], leg.base_xyz[0]) % (2 * math.pi) for leg in robot.legs]
        self.order = [int(i) for i in np.argsort(angles, kind="stable")]
        lo, hi = zip(*(m.leg.position_limits() for m in self.legs), strict=True)  # +-inf: no limit
        self.lower, self.upper = np.concatenate(lo), np.concatenate(hi)
        self.torque_limit = np.concatenate([torque_limits(m) for m in self.legs])
        self.mirror_leg, self.mirror_sign = self._mirror_maps()

    # ---- symbolic loads -----------------------------------------------------------------------------------
    def _split(self, q):
        return [q[s] for s in self.slices]

    def symbolic(self, q, roll, pitch, h, current, eps) -> dict:
        """The stance's loads as CasADi expressions (see :data:`LOAD_OUTPUTS`; also ``R``, ``flow``,
        ``gravity`` in the body frame and ``feet_body``)."""
        R = attitude(roll, pitch)
        flow = ca.mtimes(R.T, current)
        g = ca.mtimes(R.T, ca.DM([0.0, 0.0, -G0]))
        water = self._water(R, flow, h)
        body_flow = flow if water is None else self._column(water).flow_at(
            flow, ca.DM(self.robot.body.centre_of_pressure))
        Fh, Mh = self.body.hydro(body_flow, eps)
        Fw, Mw = self.body.weight(g)
        feet = []
        for m, ql in zip(self.legs, self._split(q), strict=True):
            z = ca.DM.zeros(m.n)
            out = (m.fluid_torque(ql, z, flow, eps) if water is None
                   else m.profiled("fluid_torque", self.profile)(ql, z, flow, eps, water))
            Fh, Mh = Fh + out[4], Mh + out[5]
            fw, mw = m.weight_wrench(ql, g)
            Fw, Mw = Fw + fw, Mw + mw
            feet.append(leg_points_body(m, ql, "foot")[:, 0])
        Pb = ca.horzcat(*feet)
        P = ca.mtimes(R, Pb)
        return {"hydro_force": ca.mtimes(R, Fh), "hydro_moment": ca.mtimes(R, Mh), "weight_force": ca.mtimes(R, Fw),
                "weight_moment": ca.mtimes(R, Mw), "feet": P, "gaps": (P[2, :] + h).T, "R": R, "flow": flow,
                "gravity": g, "feet_body": Pb}

    @cached_property
    def loads(self) -> ca.Function:
        """``loads(q[n], roll, pitch, h, current[3], eps) -> hydro_force, hydro_moment, weight_force,
        weight_moment [N, N m; world, about the body origin], feet (3 x L) [m, world], gaps (L) [m]``."""
        q, r, p, h, c, e = (ca.SX.sym("q", self.n), ca.SX.sym("roll"), ca.SX.sym("pitch"), ca.SX.sym("h"),
                            ca.SX.sym("current", 3), ca.SX.sym("eps"))
        s = self.symbolic(q, r, p, h, c, e)
        return ca.Function(f"stance_loads_{self.tag}", [q, r, p, h, c, e], [s[k] for k in LOAD_OUTPUTS],
                           ["q", "roll", "pitch", "h", "current", "eps"], list(LOAD_OUTPUTS))

    def _water(self, R, flow, h):
        """``water[7]`` of :meth:`LegModel.profiled`: the current at the reference height, the seabed's normal
        (world z) and the body origin's height, body frame; None for a uniform current."""
        if self.profile.uniform:
            return None
        return ca.vertcat(flow, ca.mtimes(R.T, ca.DM([0.0, 0.0, 1.0])), h)

    def _column(self, water) -> WaterColumn:
        return WaterColumn(self.profile, water[0:3], water[3:6], water[6])

    def symbolic_holding(self, q, roll, pitch, current, forces, eps, h=1.0):
        """Holding torques (n) with the feet loaded by ``forces`` (3 x L, world) [N m]; ``h`` [m] the body height
        (it matters with a current profile)."""
        R = attitude(roll, pitch)
        flow = ca.mtimes(R.T, current)
        g = ca.mtimes(R.T, ca.DM([0.0, 0.0, -G0]))
        water = self._water(R, flow, h)
        taus = []
        for i, (m, ql) in enumerate(zip(self.legs, self._split(q), strict=True)):
            z = ca.DM.zeros(m.n)
            J = ca.jacobian(leg_points_body(m, ql, "foot")[:, 0], ql)
            inv = (m.inverse_dynamics(ql, z, z, flow, g, eps) if water is None
                   else m.profiled("inverse_dynamics", self.profile)(ql, z, z, flow, g, eps, water))
            taus.append(inv - ca.mtimes(J.T, ca.mtimes(R.T, forces[:, i])))
        return ca.vertcat(*taus)

    @cached_property
    def holding(self) -> ca.Function:
        """``holding(q, roll, pitch, current, forces[3 x L], eps, h) -> tau[n]`` [N m] (module docstring)."""
        q, r, p, c, f, e, h = (ca.SX.sym("q", self.n), ca.SX.sym("roll"), ca.SX.sym("pitch"),
                               ca.SX.sym("current", 3), ca.SX.sym("forces", 3, self.L), ca.SX.sym("eps"),
                               ca.SX.sym("h"))
        return ca.Function(f"stance_holding_{self.tag}", [q, r, p, c, f, e, h],
                           [self.symbolic_holding(q, r, p, c, f, e, h)],
                           ["q", "roll", "pitch", "current", "forces", "eps", "h"], ["tau"])

    def symbolic_clearance(self, q, roll, pitch, h):
        """Heights [m] above the seabed of every leg point but the foot (frame origins, segment ends; those
        that coincide with the foot are left out) and of the body box's bottom corners."""
        R = attitude(roll, pitch)
        pts = []
        for m, ql, keep in zip(self.legs, self._split(q), self._clear_index, strict=True):
            P = leg_points_body(m, ql, "all")
            pts += [P[:, k] for k in keep]
        pts_leg = ca.horzcat(*pts)
        sx, sy, sz = (0.5 * v for v in self.body.body.size)
        corners = ca.DM([[a * sx, b * sy, -sz] for a in (-1, 1) for b in (-1, 1)]).T
        return (ca.mtimes(R, pts_leg)[2, :] + h).T, (ca.mtimes(R, corners)[2, :] + h).T

    @cached_property
    def _clear_index(self) -> list[list[int]]:
        rng = np.random.default_rng(1)
        out = []
        for m in self.legs:
            ql = ca.SX.sym("q", m.n)
            f = ca.Function("pts", [ql], [leg_points_body(m, ql, "all"), leg_points_body(m, ql, "foot")])
            lo, hi = search_box(m)  # random postures need a finite box
            keep = set(range(f.size2_out(0)))
            for _ in range(3):
                P, p = (np.asarray(v) for v in f(lo + rng.random(m.n) * (hi - lo)))
                keep -= {k for k in range(P.shape[1]) if np.linalg.norm(P[:, k] - p[:, 0]) < 1e-9}
            out.append(sorted(keep))
        return out

    @property
    def tag(self) -> str:
        return "".join(c if c.isalnum() else "_" for c in self.robot.name)

    # ---- mirror symmetry ----------------------------------------------------------------------------------
    def _mirror_maps(self) -> tuple[list[int], list[np.ndarray]]:
        """For each leg, the leg at its mirror position (base y -> -y, yaw -> -yaw) and the joint signs s with
        ``frames'(s q) = M frames(q)`` (M = diag(1, -1, 1); frame origins, axes up to sign), found numerically."""
        Mm = np.diag([1.0, -1.0, 1.0])
        legs = self.robot.legs
        partner = []
        for leg in legs:
            want_p, want_R = Mm @ np.array(leg.base_xyz), Mm @ np.array(leg.base_rotation) @ Mm
            k = [j for j, o in enumerate(legs) if np.allclose(o.base_xyz, want_p, atol=1e-9)
                 and np.allclose(o.base_rotation, want_R, atol=1e-9) and o.dof == leg.dof]
            partner.append(k[0] if k else -1)
        signs = []
        rng = np.random.default_rng(2)
        for i, j in enumerate(partner):
            if j < 0:
                signs.append(np.full(legs[i].dof, np.nan))
                continue
            fa, fb = _frames_function(legs[i]), _frames_function(legs[j])
            qs = [rng.uniform(-1.0, 1.0, legs[i].dof) for _ in range(3)]
            found = None
            for s in itertools.product((1.0, -1.0), repeat=legs[i].dof):
                s = np.array(s)
                if all(_mirrored(fa(q), fb(s * q), Mm) for q in qs):
                    found = s
                    break
            signs.append(found if found is not None else np.full(legs[i].dof, np.nan))
        return partner, signs

    @property
    def symmetric(self) -> bool:
        """Every leg has a mirror partner with a joint-sign map."""
        return all(j >= 0 for j in self.mirror_leg) and all(np.all(np.isfinite(s)) for s in self.mirror_sign)

    # ---- foot force distribution --------------------------------------------------------------------------
    @cached_property
    def _distributor(self) -> ca.Function:
        L = self.L
        f = ca.SX.sym("f", 3, L)
        par = ca.SX.sym("par", 3 * L + 8)  # feet, F_R, M_R, mu, scale
        P = ca.reshape(par[: 3 * L], 3, L)
        FR, MR, mu, sc = par[3 * L:3 * L + 3], par[3 * L + 3:3 * L + 6], par[3 * L + 6], par[3 * L + 7]
        mom = sum((ca.cross(P[:, i], f[:, i]) for i in range(L)), ca.SX.zeros(3))
        g = [(ca.sum2(f) - FR) / sc, (mom - MR) / sc]
        g += [(f[0, i] ** 2 + f[1, i] ** 2 - mu**2 * f[2, i] ** 2) / sc**2 for i in range(L)]
        nlp = {"x": ca.vec(f), "p": par, "f": ca.sumsqr(f) / sc**2, "g": ca.vertcat(*g)}
        return ca.nlpsol(f"foot_forces_{self.tag}", "ipopt", nlp, _IPOPT_QUIET)

    def distribute(self, feet, reaction_force, reaction_moment, mu: float) -> tuple[np.ndarray, str, bool]:
        """Least-squares foot forces (3 x L) [N, world] for feet ``feet`` (3 x L, world, about the body origin),
        or the minimum-norm equilibrium forces when the constrained problem fails: ``(f, status, feasible)``."""
        L = self.L
        P = np.asarray(feet, float)
        FR, MR = np.asarray(reaction_force, float), np.asarray(reaction_moment, float)
        A = np.zeros((6, 3 * L))
        for i in range(L):
            A[0:3, 3 * i:3 * i + 3] = np.eye(3)
            A[3:6, 3 * i:3 * i + 3] = _skew(P[:, i])
        b = np.concatenate([FR, MR])
        f_ls = np.linalg.lstsq(A, b, rcond=None)[0]
        if FR[2] <= 0:
            return f_ls.reshape(L, 3).T, "floats", False
        sc = max(abs(FR[2]) / L, 1e-9)
        f0 = f_ls.copy()
        f0[2::3] = np.maximum(f0[2::3], 1e-3 * sc)
        lbx = np.tile([-np.inf, -np.inf, 0.0], L)
        S = self._distributor
        r = S(x0=f0, p=np.concatenate([P.T.ravel(), FR, MR, [mu, sc]]), lbx=lbx, ubx=np.inf,
              lbg=np.concatenate([np.zeros(6), np.full(L, -np.inf)]), ubg=np.zeros(6 + L))
        st = S.stats()
        f = np.asarray(r["x"]).reshape(L, 3).T
        ok = bool(st["success"]) and np.abs(A @ f.T.ravel() - b).max() <= 1e-8 * max(1.0, np.abs(b).max())
        if not ok:
            return f_ls.reshape(L, 3).T, st["return_status"], False
        return f, st["return_status"], True


_IPOPT_QUIET = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.tol": 1e-12,
                "ipopt.constr_viol_tol": 1e-10, "ipopt.max_iter": 200}


def _skew(p) -> np.ndarray:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def _frames_function(leg) -> ca.Function:
    q = ca.SX.sym("q", leg.dof)
    fr = forward_kinematics(leg, q)
    Rb, pb = ca.DM(np.array(leg.base_rotation)), ca.DM(np.array(leg.base_xyz))
    o = ca.horzcat(*[pb + ca.mtimes(Rb, x) for x in fr.o])
    R = ca.horzcat(*[ca.mtimes(Rb, x) for x in fr.R])
    return ca.Function("frames", [q], [o, R])


def _mirrored(a, b, Mm) -> bool:
    oa, Ra = (np.asarray(v) for v in a)
    ob, Rb = (np.asarray(v) for v in b)
    if not np.allclose(Mm @ oa, ob, atol=1e-9):
        return False
    return bool(np.allclose(np.abs(Mm @ Ra), np.abs(Rb), atol=1e-9))


# --------------------------------------------------------------------------------------------------------
# evaluation
# --------------------------------------------------------------------------------------------------------
@dataclass
class StanceReport:
    """The numbers of one stance in its conditions (module docstring; world frame, SI). ``foot_forces`` (3 x L)
    [N]; ``foot_normal``, ``foot_tangential`` (L) [N]; ``unloaded`` feet with ``f_z`` below 1e-6 of the mean;
    ``holding_torque`` (n) [N m]; ``holding_ratio`` (n); ``worst_ratio`` and its joint ``worst_joint``."""

    stance: Stance
    hydro_force: np.ndarray
    hydro_moment: np.ndarray
    weight_force: np.ndarray
    weight_moment: np.ndarray
    reaction_force: np.ndarray
    reaction_moment: np.ndarray
    drag_force: float
    overturning_moment: float
    floats: bool
    friction_usage: float
    friction_margin: float
    centre_of_pressure: np.ndarray
    support_polygon: np.ndarray
    order_convex: bool
    tipover_margin: float
    feet: np.ndarray
    gaps: np.ndarray
    foot_forces: np.ndarray
    foot_normal: np.ndarray
    foot_tangential: np.ndarray
    unloaded: list[str]
    distribution_status: str
    distribution_feasible: bool
    holding_torque: np.ndarray
    holding_ratio: np.ndarray
    worst_ratio: float
    worst_joint: str
    extras: dict = field(default_factory=dict)

    def objective(self, name: str) -> float:
        """The value of a named objective (:data:`~crabster_plan.posture.stance_optimise.OBJECTIVES`) at this stance."""
        return {"drag_force": self.drag_force, "overturning_moment": self.overturning_moment,
                "tipover_margin": self.tipover_margin, "friction_usage": self.friction_usage,
                "holding_ratio": self.worst_ratio}[name]


def reaction_numbers(F_R, M_R, h, mu):
    """``(floats, friction_usage, centre_of_pressure (2,))`` of a ground reaction (module docstring)."""
    F_R, M_R = np.asarray(F_R, float), np.asarray(M_R, float)
    horiz = float(np.hypot(F_R[0], F_R[1]))
    if F_R[2] <= 0.0:
        return True, math.inf, np.array([math.nan, math.nan])
    cop = np.array([-(M_R[1] + h * F_R[0]) / F_R[2], (M_R[0] - h * F_R[1]) / F_R[2]])
    return False, float(horiz / (mu * F_R[2])), cop


def evaluate_stance(model: StanceModel, stance: Stance, conditions: StanceConditions = StanceConditions(),
                    foot_forces=None, forces: bool = True) -> StanceReport:
    """All the numbers of ``stance`` in ``conditions`` with the exact model (eps = 0). The foot forces are the
    least-squares distribution (:meth:`StanceModel.distribute`) unless ``foot_forces`` (3 x L) [N, world] are
    given (status ``"given"``; feasible when they satisfy ``f_z >= 0`` and the cones to 1e-9 relative).
    ``forces=False`` skips the foot forces and the holding torques (NaN, status ``"not computed"``): the loads,
    margins and usage do not need them, and sweeps over many stances are then much cheaper."""
    q = np.asarray(stance.q, float)
    cur = np.asarray(conditions.current, float)
    out = model.loads(q, stance.roll, stance.pitch, stance.height, cur, 0.0)
    Fh, Mh, Fw, Mw, P, gaps = (np.asarray(v, float) for v in out)
    Fh, Mh, Fw, Mw, gaps = Fh.ravel(), Mh.ravel(), Fw.ravel(), Mw.ravel(), gaps.ravel()
    FR, MR = -(Fh + Fw), -(Mh + Mw)
    h, mu = stance.height, conditions.friction
    c0 = np.array([0.0, 0.0, -h])
    Mo = Mh - np.cross(c0, Fh)
    floats, usage, cop = reaction_numbers(FR, MR, h, mu)
    hull = convex_hull(P[:2])
    ring = P[:2, model.order]
    margin = polygon_margin(hull, cop) if not floats else -math.inf
    if not forces:
        f, status, feasible = np.full((3, model.L), math.nan), "not computed", False
    elif foot_forces is None:
        f, status, feasible = model.distribute(P, FR, MR, mu)
    else:
        f = np.asarray(foot_forces, float).reshape(3, model.L)
        tol = 1e-9 * max(abs(FR[2]) / model.L, 1.0)
        status, feasible = "given", bool(np.all(f[2] >= -tol) and np.all(np.hypot(f[0], f[1]) <= mu * f[2] + tol))
    tau = np.asarray(model.holding(q, stance.roll, stance.pitch, cur, f, 0.0, stance.height)).ravel() if forces else \
        np.full(model.n, math.nan)
    ratio = np.abs(tau) / model.torque_limit
    k = int(np.argmax(ratio)) if forces else 0
    leg = next(i for i, s in enumerate(model.slices) if s.start <= k < s.stop)
    jname = f"{model.leg_names[leg]}.{model.legs[leg].leg.joint_names[k - model.slices[leg].start]}"
    fn, ft = f[2], np.hypot(f[0], f[1])
    unloaded = [model.leg_names[i] for i in range(model.L) if fn[i] <= 1e-6 * max(abs(FR[2]) / model.L, 1e-9)]
    return StanceReport(stance, Fh, Mh, Fw, Mw, FR, MR, float(np.hypot(Fh[0], Fh[1])), float(np.hypot(Mo[0], Mo[1])),
                        floats, usage, 1.0 - usage, cop, hull, is_convex_ccw(ring), margin, P, gaps, f, fn, ft,
                        unloaded, status, feasible, tau, ratio, float(ratio[k]), jname)


# --------------------------------------------------------------------------------------------------------
# nominal and mirrored stances
# --------------------------------------------------------------------------------------------------------
def nominal_stance(model: StanceModel, height: float = 1.0, reach: float = 1.05, roll: float = 0.0,
                   pitch: float = 0.0, q_ref: np.ndarray | None = None) -> Stance:
    """A standing stance: each foot at ``reach`` [m] from its hip, horizontally along the hip's outward axis
    (the leg base x axis), on the seabed ``height`` [m] below the body origin (for the given attitude),
    found by inverse kinematics (:func:`~crabster_plan.plan.transcription.inverse_kinematics`, the posture closest to
    ``q_ref``, default all joints zero: coxa and femur out, tibia down)."""
    R = attitude(roll, pitch)
    qs = []
    q_ref = np.zeros(model.n) if q_ref is None else np.asarray(q_ref, float)
    for i, m in enumerate(model.legs):
        target = nominal_foot(m.leg, height, reach, np.asarray(R, float))
        qs.append(inverse_kinematics(m, target, q_ref[model.slices[i]], *m.leg.position_limits(),
                                     where=f"legs[{i}] ({m.leg.name}) nominal stance"))
    return Stance(np.concatenate(qs), float(roll), float(pitch), float(height))


def mirror_stance(model: StanceModel, stance: Stance) -> Stance:
    """The mirror image of ``stance`` about the body x-z plane: each leg takes its partner's posture with the
    joint signs of :attr:`StanceModel.mirror_sign`; roll changes sign, pitch and height stay."""
    if not model.symmetric:
        raise ValueError(f"robot {model.robot.name!r} is not left/right symmetric (no mirror map)")
    q = np.asarray(stance.q, float)
    out = np.empty_like(q)
    for i, j in enumerate(model.mirror_leg):
        out[model.slices[j]] = model.mirror_sign[i] * q[model.slices[i]]
    return Stance(out, -stance.roll, stance.pitch, stance.height)


def mirror_vector(v) -> np.ndarray:
    """A world vector's mirror image about the x-z plane (y -> -y)."""
    v = np.array(v, dtype=float)
    v[..., 1] *= -1.0
    return v
