"""Periodic direct collocation of swimming strokes: :class:`StrokeProblem` -> NLP (CasADi + IPOPT) -> solution.

The OCP, section by section (MODEL.md §1, §5, §7; the planner's structure, :mod:`.planner`):

- **variables**, point-major: at every collocation point ``w = [per leg: q/q_s, qd/v_s, qdd/a_s; U/U_s,
  Udot/Ud_s]`` (the body's surge speed only with ``motion: surge``), and the period's scale ``T/T0`` when free;
- **dynamics** implicit at every point: ``tau = inverse_dynamics(q, qd, qdd, flow, gravity)`` of each leg (no
  ``M^-1``), the scheme's linear defects ``q -> qd -> qdd`` (and ``U -> Udot``), and with surge the body's
  equation of motion along body x::

      m_eff dU/dt = sum_legs F_x(q, qd, flow) + F_body,x(flow),      flow = current - (U, 0, 0)

  with ``m_eff`` = body mass + the body's added mass in surge + the rigid mass of every leg of the robot;
- **periodicity** ``q, qd, qdd`` (and ``U``; ``Udot`` then follows from the surge equation) at ``t = T`` equal
  those at ``t = 0``; the phase of the
  motion is pinned by ``qd_1(0) = 0`` of the first reference leg (the first joint at a turning point), which
  removes the time-shift symmetry of a periodic problem (otherwise a flat direction of the Lagrangian);
- **phase coupling** a follower ``j`` of reference ``r`` with shift ``s = phi_j N m`` points:
  ``w_j(k) = S_j w_r((k + s) mod (P - 1))`` (linear; followers carry no defects of their own: they would be
  linearly dependent on the reference's);
- **path constraints** torque bounds (``torque_margin`` x the actuator limits), joint and speed bounds (also
  between the points, on the exported quintic interpolant's mid-step rate, as in the planner), every
  leg point above the seabed plane plus a clearance, optionally the vertical speed of the leg points within a
  band above the seabed (weighted by a smooth step in height);
- **period integrals** means over one period ``<x> = sum_k omega_k x_k`` (the scheme's quadrature on a unit
  horizon): the objective and the budget / target rows (:data:`OBJECTIVES` of :mod:`.stroke_problem`);
- **derivatives** from one compiled per-point function and its gradient, Jacobians and Hessian
  (:func:`~crabster_plan.compiled.compile_library`); the Lagrangian's Hessian is block-diagonal over the points
  (plus the period's row), as in the planner.

Leg functions are built on each leg file's *canonical* leg (base at the body origin, unrotated), with the
base pose as a parameter: flow and gravity are rotated into the leg base frame, the wrench back into the body
frame. Legs of one file (the CR6000's four 4-DOF legs) thus share one model graph.

Stated simplifications (free surge): the legs' joint torques are computed with the body frame treated as
inertial (the body's surge acceleration is ~1e-2 g for the shipped strokes), and the legs' momentum relative
to the body is left out of the surge equation; it is periodic, so it changes ``U(t)`` within a period but not
the mean balance ``<F_legs,x> + <F_body,x> = 0``.

Symbols: ``P = N m + 1`` points, ``omega`` quadrature weights (sum 1), ``T`` period [s], ``U`` [m/s].
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .atomic import check_ipopt_interrupt, watch_interrupts
from .collocation import Scheme, make_scheme
from .compiled import compile_library
from .model.actuators import electrical_power
from .model.leg_model import LegModel
from .planner import THREADS, SolveError, ipopt_options, leg_points_body
from .robot import Leg
from .stroke_problem import StrokeProblem

F_REF = 100.0  # [N] scale of force rows and of the thrust objective
P_REF = 100.0  # [W] scale of power rows and of the energy objectives
REGULARIZATION = 1e-3  # weight of <|qdd / a_s|^2>: stops joints that the objective barely sees from chattering
BIG = 1e20


def canonical_leg(leg: Leg) -> Leg:
    """The leg with its base at the body origin, unrotated: its 'body frame' is the leg base frame."""
    return dataclasses.replace(leg, name=f"{leg.name}_canonical", base_xyz=(0.0, 0.0, 0.0),
                               base_rotation=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)))


class StrokeModels:
    """One :class:`LegModel` per distinct leg file (joints), on the canonical leg, with a given quadrature."""

    def __init__(self, problem: StrokeProblem, quadrature=None) -> None:
        self.problem = problem
        quad = quadrature or problem.quadrature
        self._models: list[tuple[tuple, LegModel]] = []
        self.of: dict[str, LegModel] = {}
        for sl in problem.legs:
            m = next((mod for joints, mod in self._models if joints == sl.leg.joints), None)
            if m is None:
                m = LegModel(problem.robot, canonical_leg(sl.leg), quad)
                self._models.append((sl.leg.joints, m))
            self.of[sl.name] = m


def base_pose(leg: Leg) -> tuple[np.ndarray, np.ndarray]:
    """``R`` (body <- leg base) and ``p`` [m] of a leg."""
    return np.array(leg.base_rotation, float), np.array(leg.base_xyz, float)


def surge_mass(problem: StrokeProblem) -> float:
    """``m_eff`` [kg]: body mass + the body's surge added mass + the rigid mass of all the robot's legs."""
    body = problem.robot.body
    legs = sum(li.mass for leg in problem.robot.legs for li in LegModel(problem.robot, leg).inertias)
    return float(body.mass + body.added_mass[0] + legs)


class _Par:
    """Named slices of the per-point parameter vector."""

    def __init__(self) -> None:
        self.slots: dict[str, tuple[int, int]] = {}
        self.size = 0

    def add(self, name: str, n: int) -> None:
        self.slots[name] = (self.size, n)
        self.size += n

    def get(self, par, name: str):
        o, n = self.slots[name]
        return par[o:o + n]

    def pack(self, values: dict) -> np.ndarray:
        out = np.zeros(self.size)
        for k, (o, n) in self.slots.items():
            out[o:o + n] = np.ravel(values[k])
        return out


@dataclass(frozen=True)
class Layout:
    """Where each leg's and the body's scaled variables sit in a point's block ``w``."""

    offsets: dict  # leg name -> offset of [q; qd; qdd]
    dofs: dict  # leg name -> n
    surge: int | None  # offset of [U; Udot]
    nw: int


def layout(problem: StrokeProblem) -> Layout:
    off, dofs, o = {}, {}, 0
    for sl in problem.legs:
        off[sl.name], dofs[sl.name] = o, sl.leg.dof
        o += 3 * sl.leg.dof
    surge = o if problem.motion == "surge" else None
    if surge is not None:
        o += 2
    return Layout(off, dofs, surge, o)


def point_functions(problem: StrokeProblem, models: StrokeModels) -> tuple[ca.Function, ca.Function, _Par]:
    """Per-point functions in scaled variables.

    ``stage(w, par) -> y, l, c``: ``y = [tau / tau_ref (all legs); z of the leg points [m, body]; near-bed
    speed ratio (v_z / v_max)^2 * step(h); surge residual / F_REF]``, ``l`` the objective integrand (scaled),
    ``c = [F_legs (3) [N, body frame], P_el [W], U [m/s], P_actuator [W]]`` the integrands of the period means.
    ``report(w, par) -> force (3 x legs), moment (3 x legs), tau (all legs)`` [N, N m, N m].
    """
    p = problem
    lay = layout(p)
    par = _Par()
    for k, n in (("current", 3), ("gravity", 3), ("eps", 1), ("speed", 1), ("m_eff", 1), ("u_s", 1),
                 ("ud_s", 1), ("w_thrust", 1), ("w_power", 1), ("w_acc", 1), ("direction", 3), ("seabed_z", 1),
                 ("band", 1), ("vmax", 1)):
        par.add(k, n)
    for sl in p.legs:
        n = sl.leg.dof
        for k, m in (("R", 9), ("p", 3), ("inv_ref", n), ("q_s", n), ("v_s", n), ("a_s", n)):
            par.add(f"{sl.name}.{k}", m)
    w = ca.SX.sym("w", lay.nw)
    P = ca.SX.sym("par", par.size)
    g = par.get(P, "gravity")
    eps = par.get(P, "eps")
    d = par.get(P, "direction")
    if lay.surge is not None:
        U = w[lay.surge] * par.get(P, "u_s")
        Ud = w[lay.surge + 1] * par.get(P, "ud_s")
        vel = ca.vertcat(U, 0, 0)
    else:
        U = par.get(P, "speed")
        vel = U * d
    flow = par.get(P, "current") - vel  # water relative to the body, body frame (MODEL.md §1)
    F_tot, taus, heights, nearbed, gaps, Fs, Ms = ca.SX.zeros(3), [], [], [], [], [], []
    P_el = P_act = acc = 0
    for sl in p.legs:
        model = models.of[sl.name]
        n, o = sl.leg.dof, lay.offsets[sl.name]
        R = ca.reshape(par.get(P, f"{sl.name}.R"), 3, 3)
        pb = par.get(P, f"{sl.name}.p")
        q = w[o:o + n] * par.get(P, f"{sl.name}.q_s")
        qd = w[o + n:o + 2 * n] * par.get(P, f"{sl.name}.v_s")
        qdd = w[o + 2 * n:o + 3 * n] * par.get(P, f"{sl.name}.a_s")
        flow_b, g_b = ca.mtimes(R.T, flow), ca.mtimes(R.T, g)
        tau = model.inverse_dynamics(q, qd, qdd, flow_b, g_b, eps)
        fl = model.fluid_torque(q, qd, flow_b, eps)
        F = ca.mtimes(R, fl[4])
        M = ca.mtimes(R, fl[5]) + ca.cross(pb, F)
        F_tot = F_tot + F
        Fs.append(F)
        Ms.append(M)
        taus.append(tau * par.get(P, f"{sl.name}.inv_ref"))
        P_el = P_el + electrical_power(sl.leg, tau, qd)
        P_act = P_act + ca.dot(tau, qd)
        acc = acc + ca.sumsqr(w[o + 2 * n:o + 3 * n])
        if p.body_clearance is not None:
            gaps.append(_body_gaps(model, R, pb, q, p.robot.body, p.body_clearance))
        if p.seabed_z is not None:
            z, vz = _heights(model, R, pb, q, qd)
            heights.append(z)
            if p.near_seabed_band is not None:
                band = par.get(P, "band")
                h = z - par.get(P, "seabed_z")
                # smooth step: 1 inside the band, 0 above it (width band/10), so the row is differentiable
                step = 0.5 * (1 - ca.tanh((h - band) / (0.1 * band)))
                nearbed.append(vz * vz * step / par.get(P, "vmax") ** 2)
    y = [*taus, *heights, *nearbed, *gaps]
    if lay.surge is not None:
        from .model.body import BodyModel

        Fb = BodyModel(p.robot).hydro(flow, eps)[0]
        y.append((par.get(P, "m_eff") * Ud - F_tot[0] - Fb[0]) / F_REF)
    y = ca.vertcat(*y)
    l = (-par.get(P, "w_thrust") * ca.dot(d, F_tot) / F_REF + par.get(P, "w_power") * P_el / P_REF
         + par.get(P, "w_acc") * acc)
    c = ca.vertcat(F_tot, P_el, U, P_act)
    y, l, c = ca.cse([y, l, c]) if hasattr(ca, "cse") else (y, l, c)
    tag = "_".join(sorted({m.tag for m in models.of.values()}))
    shape = (f"{len(p.legs)}legs_{p.motion}_{p.seabed_z is not None}_{p.near_seabed_band is not None}"
             f"{'_body' if p.body_clearance is not None else ''}")
    stage = ca.Function(f"stroke_stage_{tag}_{shape}", [w, P], [y, l, c], ["w", "par"], ["y", "l", "c"])
    report = ca.Function("stroke_report", [w, P], [ca.horzcat(*Fs), ca.horzcat(*Ms), ca.vertcat(*taus)],
                         ["w", "par"], ["force", "moment", "tau_ratio"])
    return stage, report, par


def body_point_indices(leg: Leg) -> list[int]:
    """Columns of ``leg_points_body(..., "all")`` that must keep out of the body: every frame origin and
    segment end from the second link on (the first link, the coxa, is mounted on the body)."""
    n = leg.dof
    idx = list(range(1, n))  # frame origins 2..n (column 0 is frame 1, the coxa's end)
    col = n
    for j, joint in enumerate(leg.joints, start=1):
        for _seg in joint.segments:
            if j >= 2:
                idx += [col, col + 1]
            col += 2
    return idx


def _body_gaps(model: LegModel, R, pb, q, body, margin: float):
    """:func:`~crabster_plan.model.body.body_gap` of the leg's points from the second link on (body frame)."""
    from .model.body import body_gap

    qq, Rs, ps = ca.SX.sym("q", model.n), ca.SX.sym("R", 3, 3), ca.SX.sym("p", 3)
    pts = leg_points_body(model, qq, "all")[:, body_point_indices(model.leg)]
    P = ca.mtimes(Rs, pts) + ca.repmat(ps, 1, pts.shape[1])
    f = ca.Function("body_gaps", [qq, Rs, ps], [body_gap(P, body, margin)])
    return f(q, R, pb)


def _heights(model: LegModel, R, pb, q, qd):
    """z [m, body frame] of every leg point (frame origins, segment ends) and its rate [m/s]."""
    qq, vv = ca.SX.sym("q", model.n), ca.SX.sym("qd", model.n)
    Rs, ps = ca.SX.sym("R", 3, 3), ca.SX.sym("p", 3)
    pts = leg_points_body(model, qq, "all")
    z = (ca.mtimes(Rs, pts) + ca.repmat(ps, 1, pts.shape[1]))[2, :].T
    f = ca.Function("heights", [qq, vv, Rs, ps], [z, ca.jtimes(z, qq, vv)])
    return f(q, qd, R, pb)


def stage_derivatives(stage: ca.Function) -> list[ca.Function]:
    """Compiled ``[stage, grad_l(w, par), jac_y(w, par), jac_c(w, par), hess(w, par, mu, cl, nu)]`` (the
    upper triangle of ``d2(mu.y + cl l + nu.c)/dw2``), in one disk-cached library (-O0, upgraded to -O1 in
    the background like the planner's)."""
    w, par = ca.SX.sym("w", stage.size1_in(0)), ca.SX.sym("par", stage.size1_in(1))
    y, l, c = stage(w, par)
    mu, cl, nu = ca.SX.sym("mu", y.shape[0]), ca.SX.sym("cl"), ca.SX.sym("nu", c.shape[0])
    name = stage.name()
    grad = ca.Function(f"{name}_grad", [w, par], [ca.gradient(l, w)], ["w", "par"], ["grad_l"])
    jy = ca.Function(f"{name}_jy", [w, par], [ca.jacobian(y, w)], ["w", "par"], ["jac_y"])
    jc = ca.Function(f"{name}_jc", [w, par], [ca.jacobian(c, w)], ["w", "par"], ["jac_c"])
    H, _ = ca.hessian(ca.dot(mu, y) + cl * l + ca.dot(nu, c), w)
    hess = ca.Function(f"{name}_hess", [w, par, mu, cl, nu], [ca.triu(H)], ["w", "par", "mu", "cl", "nu"],
                       ["hess"])
    return compile_library([stage, grad, jy, jc, hess, stage.jacobian()], optimize="-O0", upgrade="-O1")[:5]


@dataclass(frozen=True)
class StrokeSolution:
    """A periodic collocation solution: ``t`` (P,) [s] over one period; per leg ``q, qd, qdd`` (n x P) [rad,
    rad/s, rad/s^2]; ``U``, ``Ud`` (P,) [m/s, m/s^2] body speed and its rate (constant for a prescribed speed);
    means over the period from the NLP's model (smoothed, NLP quadrature): ``mean_force`` (3,) [N, body frame],
    ``mean_power`` [W] electrical, ``mean_speed`` [m/s]."""

    problem: StrokeProblem
    scheme: Scheme
    t: np.ndarray
    q: dict
    qd: dict
    qdd: dict
    U: np.ndarray
    Ud: np.ndarray
    status: str
    success: bool
    iterations: int
    objective: float
    mean_force: np.ndarray
    mean_power: float
    mean_speed: float
    max_defect: float
    periodicity_error: float
    build_time: float
    solve_time: float
    stats: dict = field(default_factory=dict)

    @property
    def period(self) -> float:
        return float(self.t[-1])


class StrokeTranscription:
    """The NLP of one stroke problem: variables, constraints, objective, bounds, initial guess; :meth:`solve`."""

    def __init__(self, problem: StrokeProblem, models: StrokeModels | None = None) -> None:
        t0 = time.perf_counter()
        self.problem = p = problem
        self.models = models or StrokeModels(p)
        self.scheme = make_scheme(p.scheme)
        self.N = p.intervals
        self.P = self.N * self.scheme.m + 1
        self.lay = layout(p)
        self.T0 = p.period if p.period is not None else math.sqrt(p.period_bounds[0] * p.period_bounds[1])
        self.stage, self.report_point, self.par_layout = point_functions(p, self.models)
        self.stage_c, self.grad_c, self.jy_c, self.jc_c, self.hess_c = stage_derivatives(self.stage)
        self._scales()
        self.par = self._par()
        self._build()
        self.build_time = time.perf_counter() - t0

    # -- scales and parameters ---------------------------------------------------------------------------
    def _scales(self) -> None:
        p, om = self.problem, 2 * math.pi / self.T0
        self.q_s, self.v_s, self.a_s, self.tau_ref = {}, {}, {}, {}
        for sl in p.legs:
            ref = sl.follows or sl.name  # a follower shares its reference's scales: the coupling stays S_j w
            amp = np.maximum(p.guess.amplitude[ref], 0.3)
            n = sl.leg.dof
            self.q_s[sl.name] = np.ones(n)
            self.v_s[sl.name] = amp * om
            self.a_s[sl.name] = amp * om * om
            tb = p.torque_bounds[sl.name] * p.torque_margin
            self.tau_ref[sl.name] = np.where(np.isfinite(tb), tb, 1.0)
        self.u_s, self.ud_s = max(p.speed, 0.2), 0.05

    def _par(self) -> np.ndarray:
        p = self.problem
        m_eff = surge_mass(p) if p.motion == "surge" else 0.0
        thrust = p.objective == "max_thrust"
        v = {"current": p.robot.fluid.current, "gravity": p.gravity_body, "eps": p.eps, "speed": p.speed,
             "m_eff": m_eff, "u_s": self.u_s, "ud_s": self.ud_s, "w_thrust": 1.0 if thrust else 0.0,
             "w_power": 0.0 if thrust else 1.0, "w_acc": REGULARIZATION, "direction": p.direction,
             "seabed_z": p.seabed_z if p.seabed_z is not None else 0.0,
             "band": p.near_seabed_band or 1.0, "vmax": p.near_seabed_speed or 1.0}
        for sl in p.legs:
            R, pb = base_pose(sl.leg)
            v.update({f"{sl.name}.R": R.ravel(order="F"), f"{sl.name}.p": pb,
                      f"{sl.name}.inv_ref": 1.0 / self.tau_ref[sl.name], f"{sl.name}.q_s": self.q_s[sl.name],
                      f"{sl.name}.v_s": self.v_s[sl.name], f"{sl.name}.a_s": self.a_s[sl.name]})
        return self.par_layout.pack(v)

    # -- the NLP -------------------------------------------------------------------------------------------
    def _point_rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Selected entries (row of y, point) with bounds; labels for failure messages."""
        p, P, ny = self.problem, self.P, self.stage.size1_out(0)
        picks, lo, hi = [], [], []
        self.point_labels: list[tuple[str, int]] = []
        rows_tau, row = [], 0
        for sl in p.legs:
            tb = p.torque_bounds[sl.name]
            rows_tau += [row + i for i in range(sl.leg.dof) if np.isfinite(tb[i])]
            row += sl.leg.dof
        n_tau = row
        n_gap = sum(len(body_point_indices(sl.leg)) for sl in p.legs) if p.body_clearance is not None else 0
        n_h = 0
        if p.seabed_z is not None:
            n_h = (ny - n_tau - n_gap - (1 if self.lay.surge is not None else 0))
            n_h = n_h // 2 if p.near_seabed_band is not None else n_h
        groups = [("torque", rows_tau, -1.0, 1.0)]
        if p.seabed_z is not None:
            groups.append(("seabed", list(range(n_tau, n_tau + n_h)), p.seabed_z + p.clearance, BIG))
            if p.near_seabed_band is not None:
                groups.append(("near-bed speed", list(range(n_tau + n_h, n_tau + 2 * n_h)), -BIG, 1.0))
        if p.body_clearance is not None:
            first = n_tau + n_h * (2 if p.near_seabed_band is not None else 1)
            groups.append(("body clearance", list(range(first, first + n_gap)), 0.0, BIG))
        if self.lay.surge is not None:
            groups.append(("surge dynamics", [ny - 1], 0.0, 0.0))
        for label, rows, lb, ub in groups:
            for pt in range(P):
                for r in rows:
                    picks.append(pt * ny + r)
                    lo.append(lb)
                    hi.append(ub)
            self.point_labels.append((label, len(rows) * P))
        self.n_tau_rows = n_tau
        return np.array(picks, int), np.array(lo, float), np.array(hi, float)

    def _integral_rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
        """Rows ``A <c>`` (scaled) with bounds: budgets and targets of the period means."""
        p = self.problem
        nc = self.stage.size1_out(2)
        rows, lo, hi, labels = [], [], [], []

        def row(coef, lb, ub, label):
            r = np.zeros(nc)
            for i, v in coef.items():
                r[i] = v
            rows.append(r)
            lo.append(lb)
            hi.append(ub)
            labels.append(label)

        d = np.array(p.direction)
        if p.power_budget is not None:
            row({3: 1 / P_REF}, -BIG, p.power_budget / P_REF, "mean electrical power budget")
        if p.objective == "cost_of_transport":
            if p.motion == "surge":
                row({4: 1.0}, p.mean_speed, p.mean_speed, "mean speed")
            else:
                row({i: d[i] / F_REF for i in range(3)}, self.required_thrust() / F_REF, BIG, "required thrust")
        if p.objective == "match_force":
            tgt = self.target_force()
            # only the listed components: one that the coupling makes identically zero (the lateral force of
            # mirrored pairs) would give a zero Jacobian row, and IPOPT's steps degenerate
            for i in p.force_components:
                row({i: 1 / F_REF}, tgt[i] / F_REF, tgt[i] / F_REF, f"mean force {'xyz'[i]}")
        A = np.array(rows).reshape(len(rows), nc)
        return A, np.array(lo, float), np.array(hi, float), labels

    def required_thrust(self) -> float:
        """[N] along the direction: the given value, or the body's drag at the prescribed speed."""
        p = self.problem
        if p.required_thrust is not None:
            return p.required_thrust
        return body_drag(p, p.speed)

    def target_force(self) -> np.ndarray:
        return self.target_force_of(self.problem)

    @staticmethod
    def target_force_of(p: StrokeProblem) -> np.ndarray:
        """[N, body frame] the given mean force, or the body's drag at the prescribed speed (along the
        direction) plus the robot's weight in water (vertical)."""
        if p.target_force is not None:
            return np.array(p.target_force)
        return body_drag(p, p.speed) * np.array(p.direction) - weight_in_water(p)

    def _build(self) -> None:
        p, N, P, lay = self.problem, self.N, self.P, self.lay
        nw = lay.nw
        free = p.free_period
        x = ca.MX.sym("x", nw * P + (1 if free else 0))
        W = ca.reshape(x[:nw * P], nw, P)
        zT = x[nw * P] if free else None
        T = zT * self.T0 if free else self.T0
        h = T / N
        Am, Bm = (ca.DM(ca.sparsify(ca.DM(M))) for M in self.scheme.defect_matrices(N))
        lin, lin_lo, lin_hi = [], [], []
        self.lin_labels: list[tuple[str, int]] = []

        def add(label, expr, lo=0.0, hi=0.0):
            lin.append(ca.vec(expr))
            self.lin_labels.append((label, expr.numel()))
            lin_lo.append(np.broadcast_to(np.asarray(lo, float), (expr.numel(),)))
            lin_hi.append(np.broadcast_to(np.asarray(hi, float), (expr.numel(),)))

        refs = {sl.name for sl in p.references}
        for sl in p.legs:
            o, n = lay.offsets[sl.name], sl.leg.dof
            if sl.name in refs:
                Q, V, A = W[o:o + n, :], W[o + n:o + 2 * n, :], W[o + 2 * n:o + 3 * n, :]
                qs, vs, as_ = (ca.DM(v[sl.name]) for v in (self.q_s, self.v_s, self.a_s))
                Qp, Vp, Ap = (M * ca.repmat(s, 1, P) for M, s in ((Q, qs), (V, vs), (A, as_)))
                add(f"defect_q {sl.name}", (ca.mtimes(Qp, Am) - h * ca.mtimes(Vp, Bm)) / ca.repmat(qs, 1, Am.shape[1]))
                add(f"defect_qd {sl.name}",
                    (ca.mtimes(Vp, Am) - h * ca.mtimes(Ap, Bm)) / ca.repmat(vs, 1, Am.shape[1]))
                # speed bounds between the points too: the exported quintic interpolant's rate at the middle of
                # each step, 1.875 dq/dt - 0.4375 (qd0 + qd1) + dt/32 (qdd1 - qdd0), linear in the variables
                # (followers are sign-mapped shifts: the same speeds)
                vb = p.velocity_bounds[sl.name] * p.speed_margin
                rows = [i for i in range(n) if np.isfinite(vb[i])]
                if rows:
                    dt = ca.repmat(ca.DM(np.diff(self.scheme.times(N, 1.0))).T * T, len(rows), 1)
                    Qr, Vr, Ar = Qp[rows, :], Vp[rows, :], Ap[rows, :]
                    vmid = (1.875 * (Qr[:, 1:] - Qr[:, :-1]) / dt - 0.4375 * (Vr[:, 1:] + Vr[:, :-1])
                            + dt / 32 * (Ar[:, 1:] - Ar[:, :-1]))
                    bound = np.repeat((vb[rows] / self.v_s[sl.name][rows])[:, None], P - 1, axis=1).ravel(order="F")
                    add(f"speed between points {sl.name}",
                        vmid / ca.repmat(ca.DM(self.v_s[sl.name][rows]), 1, P - 1), -bound, bound)
                # joint limits between the points: the interpolant at mid-step,
                # (q0 + q1)/2 + 5 dt/32 (qd0 - qd1) + dt^2/64 (qdd0 + qdd1)
                lq, uq = p.q_bounds[sl.name]
                rows = [i for i in range(n) if np.isfinite(lq[i]) or np.isfinite(uq[i])]
                if rows:
                    dt = ca.repmat(ca.DM(np.diff(self.scheme.times(N, 1.0))).T * T, len(rows), 1)
                    Qr, Vr, Ar = Qp[rows, :], Vp[rows, :], Ap[rows, :]
                    qmid = ((Qr[:, 1:] + Qr[:, :-1]) / 2 + 5 * dt / 32 * (Vr[:, :-1] - Vr[:, 1:])
                            + dt * dt / 64 * (Ar[:, :-1] + Ar[:, 1:]))
                    lo = np.repeat(np.where(np.isfinite(lq[rows]), lq[rows], -BIG)[:, None], P - 1, axis=1)
                    hi = np.repeat(np.where(np.isfinite(uq[rows]), uq[rows], BIG)[:, None], P - 1, axis=1)
                    add(f"joint limits between points {sl.name}", qmid, lo.ravel(order="F"), hi.ravel(order="F"))
            else:
                ro = lay.offsets[sl.follows]
                shift = round(sl.phase * N) * self.scheme.m
                S = ca.DM(np.tile(np.array(sl.signs), 3))
                idx = [(k + shift) % (P - 1) for k in range(P - 1)]
                Wr = ca.horzcat(*[W[ro:ro + 3 * n, k] for k in idx])
                add(f"phase coupling {sl.name}", W[o:o + 3 * n, :P - 1] - ca.repmat(S, 1, P - 1) * Wr)
            add(f"periodicity {sl.name}", W[o:o + 3 * n, P - 1] - W[o:o + 3 * n, 0])
        if lay.surge is not None:
            s = lay.surge
            Us, Uds = W[s, :] * self.u_s, W[s + 1, :] * self.ud_s
            add("defect_U", (ca.mtimes(Us, Am) - h * ca.mtimes(Uds, Bm)) / self.u_s)
            # U only: Udot(T) = Udot(0) follows from the surge equation at both ends once the legs and U are
            # periodic, and imposing it too makes the equality Jacobian rank-deficient (IPOPT stalls)
            add("periodicity U", W[s, P - 1] - W[s, 0])
        linear = ca.vertcat(*lin)
        nl = linear.shape[0]

        par = ca.repmat(ca.DM(self.par), 1, P)
        omega = ca.DM(self.scheme.weights(N))  # P x 1, sums to 1: period means
        sel, plo, phi = self._point_rows()
        ny = self.stage.size1_out(0)
        nsel = sel.size
        Ssel = ca.DM(ca.Sparsity.triplet(ny * P, nsel, sel.tolist(), list(range(nsel))), 1.0)
        Aint, ilo, ihi, self.int_labels = self._integral_rows()
        ni = Aint.shape[0]

        def objective_constraints(stage):
            Y, Lrow, C = stage.map(P)(W, par)
            means = ca.mtimes(C, omega)  # nc x 1
            g_int = ca.mtimes(ca.DM(Aint), means) if ni else ca.MX(0, 1)
            return ca.mtimes(Lrow, omega), ca.vertcat(linear, ca.mtimes(Ssel.T, ca.vec(Y)), g_int), means

        f, g, means = objective_constraints(self.stage_c)
        # the same NLP on the symbolic stage, for CasADi's own derivatives (the benchmark's reference)
        f_ad, g_ad, _ = objective_constraints(self.stage)
        self.nlp_automatic = {"x": x, "f": f_ad, "g": g_ad}
        self.lbg = np.concatenate([*lin_lo, plo, ilo])
        self.ubg = np.concatenate([*lin_hi, phi, ihi])
        self.n_lin, self.n_point, self.n_int = nl, nsel, ni

        # -- derivatives from the compiled per-point functions -----------------------------------------------
        pp = ca.MX.sym("p", 0, 1)
        lam_f = ca.MX.sym("lam_f")
        lam_g = ca.MX.sym("lam_g", g.shape[0])
        Gl = self.grad_c.map(P)(W, par)
        grad_W = ca.vec(Gl * ca.repmat(omega.T, nw, 1))
        grad = ca.vertcat(grad_W, ca.MX(1, 1)) if free else grad_W
        Jy = self.jy_c.map(P, "thread", THREADS)(W, par)
        J_point = ca.mtimes(Ssel.T, ca.diagcat(*ca.horzsplit(Jy, nw)))
        blocks = [ca.jacobian(linear, x), J_point if not free else ca.horzcat(J_point, ca.MX(nsel, 1))]
        if ni:
            Jc = self.jc_c.map(P)(W, par)  # nc x nw P
            wrep = ca.DM(np.repeat(self.scheme.weights(N), nw)).T
            J_int = ca.mtimes(ca.DM(Aint), Jc) * ca.repmat(wrep, ni, 1)
            blocks.append(J_int if not free else ca.horzcat(J_int, ca.MX(ni, 1)))
        J = ca.vertcat(*blocks)
        MU = ca.reshape(ca.mtimes(Ssel, lam_g[nl:nl + nsel]), ny, P)
        CL = lam_f * omega.T
        nc = self.stage.size1_out(2)
        NU = ca.mtimes(ca.mtimes(ca.DM(Aint).T, lam_g[nl + nsel:]), omega.T) if ni else ca.MX.zeros(nc, P)
        Hb = self.hess_c.map(P, "thread", THREADS)(W, par, MU, CL, NU)
        H = ca.diagcat(*ca.horzsplit(Hb, nw))
        if free:
            # the period enters only the defects (h = T / N, bilinear): their second derivatives in (W, zT)
            gx = ca.gradient(ca.dot(lam_g[:nl], linear), x)
            Hz = ca.jacobian(gx[nw * P], x)
            H = ca.vertcat(ca.horzcat(H, Hz[:, :nw * P].T), ca.horzcat(ca.MX(1, nw * P), Hz[:, nw * P]))
        self.x = x
        self.nlp = {"x": x, "f": f, "g": g}
        self.derivatives = {
            "grad_f": ca.Function("grad_f", [x, pp], [f, grad], ["x", "p"], ["f", "grad_f_x"]),
            "jac_g": ca.Function("jac_g", [x, pp], [g, J], ["x", "p"], ["g", "jac_g_x"]),
            "hess_lag": ca.Function("hess_lag", [x, pp, lam_f, lam_g], [ca.triu(H)],
                                    ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"]),
        }
        eq = np.concatenate(lin_lo) == np.concatenate(lin_hi)
        self.report_fn = ca.Function("report", [x], [W, T, f, means, linear[np.flatnonzero(eq).tolist()], g])
        self._bounds()

    def _bounds(self) -> None:
        p, P, lay = self.problem, self.P, self.lay
        lo = np.full((lay.nw, P), -BIG)
        hi = np.full((lay.nw, P), BIG)
        for sl in p.legs:
            o, n = lay.offsets[sl.name], sl.leg.dof
            lq, uq = p.q_bounds[sl.name]
            vb = p.velocity_bounds[sl.name] * p.speed_margin
            lo[o:o + n] = np.where(np.isfinite(lq), lq / self.q_s[sl.name], -BIG)[:, None]
            hi[o:o + n] = np.where(np.isfinite(uq), uq / self.q_s[sl.name], BIG)[:, None]
            lo[o + n:o + 2 * n] = np.where(np.isfinite(vb), -vb / self.v_s[sl.name], -BIG)[:, None]
            hi[o + n:o + 2 * n] = -lo[o + n:o + 2 * n]
        ref0 = p.references[0]
        o = lay.offsets[ref0.name]
        lo[o + ref0.leg.dof, 0] = hi[o + ref0.leg.dof, 0] = 0.0  # phase pin: qd_1(0) = 0
        if lay.surge is not None:
            lo[lay.surge] = -5.0 / self.u_s  # |U| < 5 m/s: a generous box that keeps IPOPT's steps sane
            hi[lay.surge] = 5.0 / self.u_s
        lx, ux = [lo.ravel(order="F")], [hi.ravel(order="F")]
        if p.free_period:
            lx.append([p.period_bounds[0] / self.T0])
            ux.append([p.period_bounds[1] / self.T0])
        self.lbx, self.ubx = np.concatenate(lx), np.concatenate(ux)

    # -- initial guess ---------------------------------------------------------------------------------------
    def initial_guess(self, warm: StrokeSolution | None = None) -> np.ndarray:
        """Scaled initial point: each reference leg's sinusoids (``guess``), followers shifted and sign-mapped,
        the body at its initial speed; or a previous solution (same grid) stretched onto this period."""
        p, P, lay = self.problem, self.P, self.lay
        t = self.scheme.times(self.N, self.T0)
        om = 2 * math.pi / self.T0
        X = np.zeros((lay.nw, P))
        traj = {}
        for sl in p.legs:
            ref = sl.follows or sl.name
            if warm is not None:
                r = warm.period / self.T0
                Q, V, A = warm.q[ref], warm.qd[ref] * r, warm.qdd[ref] * r * r
            else:
                c, a, ph = (np.asarray(v[ref])[:, None] for v in (p.guess.centre, p.guess.amplitude, p.guess.phase))
                arg = om * t[None, :] + ph - math.pi / 2  # the first joint starts at a turning point (qd = 0)
                Q, V, A = c + a * np.sin(arg), a * om * np.cos(arg), -a * om * om * np.sin(arg)
            if sl.follows is not None:
                shift = round(sl.phase * self.N) * self.scheme.m
                idx = [(k + shift) % (P - 1) for k in range(P)]
                S = np.array(sl.signs)[:, None]
                Q, V, A = S * Q[:, idx], S * V[:, idx], S * A[:, idx]
            traj[sl.name] = (Q, V, A)
            o, n = lay.offsets[sl.name], sl.leg.dof
            X[o:o + n] = Q / self.q_s[sl.name][:, None]
            X[o + n:o + 2 * n] = V / self.v_s[sl.name][:, None]
            X[o + 2 * n:o + 3 * n] = A / self.a_s[sl.name][:, None]
        if lay.surge is not None:
            X[lay.surge] = (np.interp(t / t[-1], warm.t / warm.period, warm.U) if warm is not None
                            else p.speed) / self.u_s
        x0 = [X.ravel(order="F")]
        if p.free_period:
            x0.append([1.0])
        return np.clip(np.concatenate(x0), self.lbx, self.ubx)

    # -- solve -----------------------------------------------------------------------------------------------
    def solve(self, warm: StrokeSolution | None = None, verbose: bool = False, progress: bool = True,
              derivatives: str = "compiled") -> StrokeSolution:
        """Solve with IPOPT. Raises :class:`~crabster_plan.planner.SolveError` (IPOPT's status, the binding
        constraints, the last iterate as a solution) on failure. ``derivatives="automatic"`` solves the same NLP
        with CasADi's own derivatives of the symbolic stage instead (no compiled per-point derivatives: the
        benchmark's reference)."""
        p = self.problem
        x0 = self.initial_guess(warm)
        opts, cb = ipopt_options(p.ipopt, p.name, self.x.shape[0], self.lbg.size, verbose, progress)
        if derivatives == "compiled":
            opts.update(self.derivatives)
            nlp = self.nlp
        elif derivatives == "automatic":
            nlp = self.nlp_automatic
        else:
            raise ValueError(f"unknown derivatives {derivatives!r}; expected compiled or automatic")
        solver = ca.nlpsol("stroke", "ipopt", nlp, opts)
        t0 = time.perf_counter()
        try:
            with watch_interrupts():
                res = solver(x0=x0, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
        finally:
            if cb is not None and sys.stderr.isatty():
                sys.stderr.write("\n")
        solve_time = time.perf_counter() - t0
        stats = solver.stats()
        check_ipopt_interrupt(stats)
        xs = np.asarray(res["x"]).ravel()
        sol = self._solution(xs, stats, solve_time)
        if not stats["success"]:
            raise SolveError(self._failure_message(xs, stats), stats["return_status"], sol)
        return sol

    def _solution(self, x: np.ndarray, stats: dict, solve_time: float) -> StrokeSolution:
        p, lay = self.problem, self.lay
        W, T, f, means, linear, _g = (np.asarray(v) for v in self.report_fn(x))
        T = T.item()
        t = self.scheme.times(self.N, T)
        q, qd, qdd = {}, {}, {}
        for sl in p.legs:
            o, n = lay.offsets[sl.name], sl.leg.dof
            q[sl.name] = W[o:o + n] * self.q_s[sl.name][:, None]
            qd[sl.name] = W[o + n:o + 2 * n] * self.v_s[sl.name][:, None]
            qdd[sl.name] = W[o + 2 * n:o + 3 * n] * self.a_s[sl.name][:, None]
        U = W[lay.surge] * self.u_s if lay.surge is not None else np.full(t.size, p.speed)
        Ud = W[lay.surge + 1] * self.ud_s if lay.surge is not None else np.zeros(t.size)
        means = means.ravel()
        per = max((np.max(np.abs(np.vstack([q[k][:, -1] - q[k][:, 0], qd[k][:, -1] - qd[k][:, 0]])))
                   for k in q), default=0.0)
        return StrokeSolution(problem=p, scheme=self.scheme, t=t, q=q, qd=qd, qdd=qdd, U=U, Ud=Ud,
                              status=stats["return_status"], success=bool(stats["success"]),
                              iterations=int(stats.get("iter_count", -1)), objective=f.item(),
                              mean_force=means[:3], mean_power=float(means[3]), mean_speed=float(means[4]),
                              max_defect=float(np.max(np.abs(linear))) if linear.size else 0.0,
                              periodicity_error=float(per), build_time=self.build_time, solve_time=solve_time,
                              stats={k: stats[k] for k in ("return_status", "iter_count", "success") if k in stats})

    def _failure_message(self, x: np.ndarray, stats: dict) -> str:
        """IPOPT's status plus the constraint groups that are violated or bind at the last iterate."""
        g = np.asarray(self.report_fn(x)[5]).ravel()
        viol = np.maximum(self.lbg - g, 0) + np.maximum(g - self.ubg, 0)
        parts, i0 = [], 0
        for label, size in (*self.lin_labels, *self.point_labels, *((lb, 1) for lb in self.int_labels)):
            seg = slice(i0, i0 + size)
            i0 += size
            if size and np.max(viol[seg]) > 1e-6:
                parts.append(f"{label} (violated by up to {np.max(viol[seg]):.3g})")
            elif size and label == "torque" and np.any(np.abs(g[seg]) > 1 - 1e-4):
                parts.append("torque limits")
            elif size and label in ("seabed", "body clearance", "mean electrical power budget") and \
                    np.any(np.isclose(g[seg], self.lbg[seg], atol=1e-6) | np.isclose(g[seg], self.ubg[seg], atol=1e-6)):
                parts.append(label)
        binding = "; ".join(parts) if parts else "no single constraint stands out"
        return (f"{self.problem.file}: IPOPT returned {stats['return_status']} after "
                f"{stats.get('iter_count', '?')} iterations; binding or violated: {binding}")


# ---- the body's loads the objectives refer to ----------------------------------------------------------------
def body_drag(problem: StrokeProblem, speed: float) -> float:
    """[N] the body's drag along the thrust direction when it swims at ``speed`` [m/s] (exact, eps = 0)."""
    from .model.body import BodyModel

    d = np.array(problem.direction)
    flow = np.asarray(problem.robot.fluid.current, float) - speed * d
    F = np.asarray(BodyModel(problem.robot).hydro(flow, 0.0)[0]).ravel()
    return float(-F @ d)


def weight_in_water(problem: StrokeProblem) -> np.ndarray:
    """[N, body frame] gravity + buoyancy of the body and all the robot's legs (the legs' net force does not
    depend on their posture)."""
    from .model.body import BodyModel

    g = np.array(problem.gravity_body)
    F = np.asarray(BodyModel(problem.robot).weight(g)[0]).ravel()
    for leg in problem.robot.legs:
        m = LegModel(problem.robot, leg)
        F = F + np.asarray(m.weight_wrench(np.zeros(leg.dof), g)[0]).ravel()
    return F


def solve_stroke(problem: StrokeProblem, warm: StrokeSolution | None = None, verbose: bool = False,
                 progress: bool = True) -> StrokeSolution:
    """Transcribe and solve ``problem``; see :class:`StrokeTranscription`."""
    return StrokeTranscription(problem).solve(warm=warm, verbose=verbose, progress=progress)
