"""Periodic direct collocation of swimming strokes: :class:`StrokeProblem` -> NLP (CasADi + IPOPT) -> solution.

The OCP, section by section (MODEL.md §1, §5, §7), on the shared core :mod:`crabster_plan.ocp.nlp` (this module
gives it the stage, the variable layout, the linear, point and mean rows, bounds and guess; no NLP code):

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
  between the points, on the exported quintic interpolant's mid-step value and rate,
  :func:`~crabster_plan.ocp.nlp.midstep_value`, :func:`~crabster_plan.ocp.nlp.midstep_rate`), every leg point
  above the seabed plane plus a clearance, optionally the vertical speed of the leg points within a
  band above the seabed (weighted by a smooth step in height);
- **period integrals** means over one period ``<x> = sum_k omega_k x_k`` (the scheme's quadrature on a unit
  horizon): the objective and the budget / target rows (:data:`~crabster_plan.stroke.problem.OBJECTIVES`);
- **objective** terms by name (:mod:`crabster_plan.ocp.objectives`, :data:`STAGE_TERMS`): the mean thrust
  (``max_thrust``) or the mean electrical power, plus the acceleration regularization;
- **derivatives** from the per-point stage, a :class:`~crabster_plan.ocp.nlp.CompositeStage` of one part per
  leg (:func:`leg_part_function`) and, with surge, the body's (:func:`body_part_function`; the surge equation is
  their shared row), each compiled with its gradient, Jacobians and Hessian, assembled block-diagonally over the
  points (plus the period's row) by :class:`~crabster_plan.ocp.nlp.CollocationNLP`.

Leg parts are built on each leg file's *canonical* leg (base at the body origin, unrotated), with the
base pose as a parameter: flow and gravity are rotated into the leg base frame, the wrench back into the body
frame. Legs of one file (the CR6000's four 4-DOF legs) thus share one part and its compiled library: the
four-leg stroke compiles one leg's Hessian instead of one of all four legs (gcc's time grows faster than the
code: 37 s instead of 61 s for the whole first run of the four-leg surge stroke here).

Stated simplifications (free surge): the legs' joint torques are computed with the body frame treated as
inertial (the body's surge acceleration is ~1e-2 g for the shipped strokes), and the legs' momentum relative
to the body is left out of the surge equation; it is periodic, so it changes ``U(t)`` within a period but not
the mean balance ``<F_legs,x> + <F_body,x> = 0``.

Symbols: ``P = N m + 1`` points, ``omega`` quadrature weights (sum 1), ``T`` period [s], ``U`` [m/s].
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from crabster_plan.model.actuators import electrical_power
from crabster_plan.model.body import BodyModel, body_gap, body_point_indices
from crabster_plan.model.floating import weight_in_water as robot_weight_in_water
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.points import leg_points_body
from crabster_plan.model.robot import Leg, canonical_leg
from crabster_plan.ocp import objectives
from crabster_plan.ocp.collocation import Scheme, make_scheme
from crabster_plan.ocp.nlp import (
    BIG,
    CollocationNLP,
    CompositeStage,
    Horizon,
    MeanRows,
    ParameterSlots,
    Part,
    PointRows,
    PointStage,
    Rows,
    Solved,
    SolverOutcome,
    Variables,
    add_midstep_limits,
    chain_defects,
)
from crabster_plan.ocp.objectives import F_REF, P_REF
from crabster_plan.stroke.problem import StrokeProblem

# The objective terms a stroke's stage offers (ocp.objectives), weights named w_<term> in its parameters
STAGE_TERMS = ("thrust", "electrical_power", "acceleration")
REGULARIZATION = 1e-3  # weight of <|qdd / a_s|^2>: stops joints that the objective barely sees from chattering


class StrokeModels:
    """One :class:`LegModel` per distinct leg file (joints), on the canonical leg, with a given quadrature; with a
    current profile one per leg, since each leg's base sits at its own height in the water column."""

    def __init__(self, problem: StrokeProblem, quadrature=None) -> None:
        self.problem = problem
        quad = quadrature or problem.quadrature
        self._models: list[tuple[tuple, LegModel]] = []
        self.of: dict[str, LegModel] = {}
        water = problem.water
        for sl in problem.legs:
            w = water.seen_from(*base_pose(sl.leg)) if water is not None else None
            key = (sl.leg.joints, w)
            m = next((mod for k, mod in self._models if k == key), None)
            if m is None:
                m = LegModel(problem.robot, canonical_leg(sl.leg), quad, water=w)
                self._models.append((key, m))
            self.of[sl.name] = m


def base_pose(leg: Leg) -> tuple[np.ndarray, np.ndarray]:
    """``R`` (body <- leg base) and ``p`` [m] of a leg."""
    return np.array(leg.base_rotation, float), np.array(leg.base_xyz, float)


def body_flow(problem: StrokeProblem, flow):
    """The flow [m/s, body frame] the body's drag sees: ``flow`` plus what a current profile adds at the body's
    centre of pressure."""
    if problem.water is None:
        return flow
    return problem.water.flow_at(flow, np.asarray(problem.robot.body.centre_of_pressure, float))


def surge_mass(problem: StrokeProblem) -> float:
    """``m_eff`` [kg]: body mass + the body's surge added mass + the rigid mass of all the robot's legs."""
    body = problem.robot.body
    legs = sum(li.mass for leg in problem.robot.legs for li in LegModel(problem.robot, leg).inertias)
    return float(body.mass + body.added_mass[0] + legs)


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


# the parameters every part of a stroke's stage reads (the environment, the scales, the objective's weights)
COMMON_PAR = (("current", 3), ("gravity", 3), ("eps", 1), ("speed", 1), ("m_eff", 1), ("u_s", 1), ("ud_s", 1),
              *((f"w_{t}", 1) for t in STAGE_TERMS), ("direction", 3), ("seabed_z", 1), ("band", 1), ("vmax", 1))
LEG_C = 5  # a leg part's integrands of the period means: F (3) [N, body frame], P_el [W], P_actuator [W]


def leg_par(n: int) -> ParameterSlots:
    """A leg part's parameters: :data:`COMMON_PAR`, then the leg's base pose ``R`` (body <- leg base), ``p`` [m],
    ``1 / tau_ref`` and the scales of its ``n`` joints."""
    return ParameterSlots((*COMMON_PAR, ("R", 9), ("p", 3), ("inv_ref", n), ("q_s", n), ("v_s", n), ("a_s", n)))


@dataclass(frozen=True)
class LegRows:
    """How many rows of each kind a leg part's own ``y`` holds, in this order: torques, point heights, near-bed
    speed ratios, body gaps."""

    tau: int
    heights: int
    nearbed: int
    gaps: int

    @property
    def size(self) -> int:
        return self.tau + self.heights + self.nearbed + self.gaps

    def span(self, kind: str) -> range:
        """The rows of ``kind`` (a field name) within the part's own ``y``."""
        first = 0
        for name in ("tau", "heights", "nearbed", "gaps"):
            if name == kind:
                return range(first, first + getattr(self, name))
            first += getattr(self, name)
        raise KeyError(kind)


def leg_part_function(problem: StrokeProblem, model: LegModel, leg: Leg) -> tuple[ca.Function, LegRows]:
    """One leg's part of the per-point stage, in scaled variables ``w = [q/q_s; qd/v_s; qdd/a_s; (U/U_s)]``
    (``U`` with ``motion: surge``) and the parameters :func:`leg_par`, on the leg file's canonical model (its base
    pose a parameter, so that every leg of one file shares the graph and its compiled library).

    ``y = [tau / tau_ref; z of the leg points [m, body]; near-bed speed ratio (v_z / v_max)^2 * step(h); body
    gaps [m]; (-F_x / F_REF)]``, the last row its share of the surge equation (a shared row of the
    :class:`~crabster_plan.ocp.nlp.CompositeStage`); ``l`` its objective integrand (scaled);
    ``c = [F (3) [N, body frame], P_el [W], P_actuator [W]]``."""
    p = problem
    surge = p.motion == "surge"
    n = leg.dof
    par = leg_par(n)
    w = ca.SX.sym("w", 3 * n + (1 if surge else 0))
    P = ca.SX.sym("par", par.size)
    g, eps, d = par.get(P, "gravity"), par.get(P, "eps"), par.get(P, "direction")
    vel = ca.vertcat(w[3 * n] * par.get(P, "u_s"), 0, 0) if surge else par.get(P, "speed") * d
    flow = par.get(P, "current") - vel  # water relative to the body, body frame (MODEL.md §1)
    R = ca.reshape(par.get(P, "R"), 3, 3)
    pb = par.get(P, "p")
    q = w[:n] * par.get(P, "q_s")
    qd = w[n:2 * n] * par.get(P, "v_s")
    qdd = w[2 * n:3 * n] * par.get(P, "a_s")
    flow_b, g_b = ca.mtimes(R.T, flow), ca.mtimes(R.T, g)
    tau = model.inverse_dynamics(q, qd, qdd, flow_b, g_b, eps)
    F = ca.mtimes(R, model.fluid_torque(q, qd, flow_b, eps)[4])
    P_el = electrical_power(leg, tau, qd)
    y = [tau * par.get(P, "inv_ref")]
    heights = nearbed = gaps = 0
    if p.seabed_z is not None:
        z, vz = _heights(model, R, pb, q, qd)
        y.append(z)
        heights = z.shape[0]
        if p.near_seabed_band is not None:
            band = par.get(P, "band")
            h = z - par.get(P, "seabed_z")
            # smooth step: 1 inside the band, 0 above it (width band/10), so the row is differentiable
            step = 0.5 * (1 - ca.tanh((h - band) / (0.1 * band)))
            y.append(vz * vz * step / par.get(P, "vmax") ** 2)
            nearbed = heights
    if p.body_clearance is not None:
        gap = _body_gaps(model, R, pb, q, p.robot.body, p.body_clearance)
        y.append(gap)
        gaps = gap.shape[0]
    if surge:
        y.append(-F[0] / F_REF)
    y = ca.vertcat(*y)
    l = objectives.integrand(STAGE_TERMS, {"direction": d, "F": F, "P_el": P_el, "acc": ca.sumsqr(w[2 * n:3 * n])},
                             [par.get(P, f"w_{t}") for t in STAGE_TERMS])
    c = ca.vertcat(F, P_el, ca.dot(tau, qd))
    y, l, c = ca.cse([y, l, c])
    shape = (f"{p.motion}_{p.seabed_z is not None}_{p.near_seabed_band is not None}"
             f"{'_body' if p.body_clearance is not None else ''}")
    fn = ca.Function(f"stroke_leg_{model.tag}_{shape}", [w, P], [y, l, c], ["w", "par"], ["y", "l", "c"])
    return fn, LegRows(n, heights, nearbed, gaps)


def body_part_function(problem: StrokeProblem) -> ca.Function:
    """The body's part with ``motion: surge``, in ``w = [U/U_s; Udot/Ud_s]`` and :data:`COMMON_PAR`:
    ``y = [(m_eff dU/dt - F_body,x) / F_REF]``, its share of the surge equation (the legs add ``-F_x / F_REF``),
    ``l = 0``, ``c = [U]`` [m/s]."""
    par = ParameterSlots(COMMON_PAR)
    w, P = ca.SX.sym("w", 2), ca.SX.sym("par", par.size)
    U, Ud = w[0] * par.get(P, "u_s"), w[1] * par.get(P, "ud_s")
    flow = par.get(P, "current") - ca.vertcat(U, 0, 0)
    Fb = BodyModel(problem.robot).hydro(body_flow(problem, flow), par.get(P, "eps"))[0]
    y = (par.get(P, "m_eff") * Ud - Fb[0]) / F_REF
    return ca.Function(f"stroke_body_{problem.robot.name}", [w, P], [y, ca.SX(1, 1), U], ["w", "par"],
                       ["y", "l", "c"])


def _body_gaps(model: LegModel, R, pb, q, body, margin: float):
    """:func:`~crabster_plan.model.body.body_gap` of the leg's points from the second link on (body frame)."""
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


@dataclass(frozen=True)
class StrokeSolution(SolverOutcome):
    """A periodic collocation solution: ``t`` (P,) [s] over one period; per leg ``q, qd, qdd`` (n x P) [rad,
    rad/s, rad/s^2]; ``U``, ``Ud`` (P,) [m/s, m/s^2] body speed and its rate (constant for a prescribed speed);
    means over the period from the NLP's model (smoothed, NLP quadrature): ``mean_force`` (3,) [N, body frame],
    ``mean_power`` [W] electrical, ``mean_speed`` [m/s]; ``periodicity_error`` [rad, rad/s] the largest mismatch
    of the joints' angles and speeds between the period's ends; the solver's figures
    (:class:`~crabster_plan.ocp.nlp.SolverOutcome`)."""

    problem: StrokeProblem
    scheme: Scheme
    t: np.ndarray
    q: dict
    qd: dict
    qdd: dict
    U: np.ndarray
    Ud: np.ndarray
    mean_force: np.ndarray
    mean_power: float
    mean_speed: float
    periodicity_error: float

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
        self.horizon = Horizon(p.period, p.period_bounds, "period")
        self.T0 = self.horizon.T0
        self._scales()
        self._stage()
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

    def _common(self) -> dict:
        """The values of :data:`COMMON_PAR`."""
        p = self.problem
        m_eff = surge_mass(p) if p.motion == "surge" else 0.0
        thrust = p.objective == "max_thrust"
        v = {"current": p.environment.flow, "gravity": p.environment.gravity, "eps": p.eps, "speed": p.speed,
             "m_eff": m_eff, "u_s": self.u_s, "ud_s": self.ud_s, "direction": p.direction,
             "seabed_z": p.seabed_z if p.seabed_z is not None else 0.0,
             "band": p.near_seabed_band or 1.0, "vmax": p.near_seabed_speed or 1.0}
        # max_thrust: the mean thrust; cost_of_transport and match_force: the mean electrical power
        given = {"thrust" if thrust else "electrical_power": 1.0, "acceleration": REGULARIZATION}
        v.update({f"w_{t}": wt for t, wt in zip(STAGE_TERMS, objectives.weights(STAGE_TERMS, given), strict=True)})
        return v

    def _stage(self) -> None:
        """The per-point stage, a :class:`~crabster_plan.ocp.nlp.CompositeStage`: one part per leg on its
        variables (and ``U``), legs of one model sharing one compiled part, and with ``motion: surge`` the
        body's part on ``[U, Udot]``; the surge equation is their one shared row. Sets ``y_offsets`` (leg ->
        where its own rows start in ``y``), ``leg_rows`` (leg -> :class:`LegRows`) and ``c_offsets``."""
        p, lay = self.problem, self.lay
        common = self._common()
        stages: dict[int, tuple[PointStage, LegRows]] = {}
        parts, self.y_offsets, self.leg_rows, self.c_offsets = [], {}, {}, {}
        oy = oc = 0
        for sl in p.legs:
            model = self.models.of[sl.name]
            if id(model) not in stages:
                fn, rows = leg_part_function(p, model, sl.leg)
                stages[id(model)] = (PointStage(fn, f"the stroke NLP's leg part for {p.robot.name} ({sl.name})"),
                                     rows)
            st, rows = stages[id(model)]
            o, n = lay.offsets[sl.name], sl.leg.dof
            idx = list(range(o, o + 3 * n)) + ([lay.surge] if lay.surge is not None else [])
            R, pb = base_pose(sl.leg)
            par = leg_par(n).pack({**common, "R": R.ravel(order="F"), "p": pb, "inv_ref": 1.0 / self.tau_ref[sl.name],
                                   "q_s": self.q_s[sl.name], "v_s": self.v_s[sl.name], "a_s": self.a_s[sl.name]})
            parts.append(Part(st, tuple(idx), tuple(par)))
            self.y_offsets[sl.name], self.leg_rows[sl.name], self.c_offsets[sl.name] = oy, rows, oc
            oy, oc = oy + rows.size, oc + LEG_C
        shared = 0
        if lay.surge is not None:
            body = PointStage(body_part_function(p), f"the stroke NLP's body part for {p.robot.name}")
            parts.append(Part(body, (lay.surge, lay.surge + 1), tuple(ParameterSlots(COMMON_PAR).pack(common))))
            self.c_offsets["U"] = oc
            shared = 1
        self.point_stage = CompositeStage(lay.nw, parts, name=f"stroke_{p.robot.name}", shared=shared)
        self.par = self.point_stage.par

    # -- the NLP -------------------------------------------------------------------------------------------
    def _point_rows(self) -> PointRows:
        """Selected entries (row of y, point) with bounds; labels for failure messages."""
        p, P, ny = self.problem, self.P, self.point_stage.ny
        rows = PointRows(ny)
        pts = range(P)

        def rows_of(kind: str) -> list[int]:
            return [self.y_offsets[sl.name] + i for sl in p.legs for i in self.leg_rows[sl.name].span(kind)]

        rows_tau = [self.y_offsets[sl.name] + i for sl in p.legs for i in range(sl.leg.dof)
                    if np.isfinite(p.torque_bounds[sl.name][i])]
        rows.add("torque", rows_tau, pts, -1.0, 1.0, binding="torque limits", atol=1e-4)
        if p.seabed_z is not None:
            rows.add("seabed", rows_of("heights"), pts, p.seabed_z + p.clearance, BIG, binding="seabed")
            if p.near_seabed_band is not None:
                rows.add("near-bed speed", rows_of("nearbed"), pts, -BIG, 1.0)
        if p.body_clearance is not None:
            rows.add("body clearance", rows_of("gaps"), pts, 0.0, BIG, binding="body clearance")
        if self.lay.surge is not None:
            rows.add("surge dynamics", [ny - 1], pts, 0.0, 0.0)
        return rows

    def _mean_rows(self) -> MeanRows:
        """Rows ``A <c>`` (scaled) with bounds: budgets and targets of the period means (sums over the legs'
        integrands)."""
        p = self.problem
        rows = MeanRows(self.point_stage.nc)
        d = np.array(p.direction)
        legs = [self.c_offsets[sl.name] for sl in p.legs]
        if p.power_budget is not None:
            rows.add("mean electrical power budget", {o + 3: 1 / P_REF for o in legs}, -BIG, p.power_budget / P_REF,
                     binding="mean electrical power budget")
        if p.objective == "cost_of_transport":
            if p.motion == "surge":
                rows.add("mean speed", {self.c_offsets["U"]: 1.0}, p.mean_speed, p.mean_speed)
            else:
                rows.add("required thrust", {o + i: d[i] / F_REF for o in legs for i in range(3)},
                         self.required_thrust() / F_REF, BIG)
        if p.objective == "match_force":
            tgt = self.target_force()
            # only the listed components: one that the coupling makes identically zero (the lateral force of
            # mirrored pairs) would give a zero Jacobian row, and IPOPT's steps degenerate
            for i in p.force_components:
                rows.add(f"mean force {'xyz'[i]}", {o + i: 1 / F_REF for o in legs}, tgt[i] / F_REF, tgt[i] / F_REF)
        return rows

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
        """The variables, the linear rows (defects, mid-step bounds, phase coupling, periodicity), the point rows
        and the mean rows, handed to :class:`~crabster_plan.ocp.nlp.CollocationNLP`."""
        p, N, P, lay = self.problem, self.N, self.P, self.lay
        self.var = var = Variables(lay.nw, P, self.horizon)
        W, T = var.W, var.T
        h = T / N
        lin = Rows()
        refs = {sl.name for sl in p.references}
        for sl in p.legs:
            o, n = lay.offsets[sl.name], sl.leg.dof
            if sl.name in refs:
                Q, V, A = W[o:o + n, :], W[o + n:o + 2 * n, :], W[o + 2 * n:o + 3 * n, :]
                qs, vs, as_ = (ca.DM(v[sl.name]) for v in (self.q_s, self.v_s, self.a_s))
                Qp, Vp, Ap = (M * ca.repmat(s, 1, P) for M, s in ((Q, qs), (V, vs), (A, as_)))
                lin.add(f"defect_q {sl.name}", chain_defects(Qp, Vp, qs, self.scheme, N, h))
                lin.add(f"defect_qd {sl.name}", chain_defects(Vp, Ap, vs, self.scheme, N, h))
                # speed and joint limits between the points too, on the exported quintic interpolant at mid-step
                # (followers are sign-mapped shifts: the same speeds)
                add_midstep_limits(lin, sl.name, Qp, Vp, Ap, *p.q_bounds[sl.name],
                                   p.velocity_bounds[sl.name] * p.speed_margin, self.v_s[sl.name], self.scheme, N, T)
            else:
                ro = lay.offsets[sl.follows]
                shift = round(sl.phase * N) * self.scheme.m
                S = ca.DM(np.tile(np.array(sl.signs), 3))
                idx = [(k + shift) % (P - 1) for k in range(P - 1)]
                Wr = ca.horzcat(*[W[ro:ro + 3 * n, k] for k in idx])
                lin.add(f"phase coupling {sl.name}", W[o:o + 3 * n, :P - 1] - ca.repmat(S, 1, P - 1) * Wr)
            lin.add(f"periodicity {sl.name}", W[o:o + 3 * n, P - 1] - W[o:o + 3 * n, 0])
        if lay.surge is not None:
            s = lay.surge
            Us, Uds = W[s, :] * self.u_s, W[s + 1, :] * self.ud_s
            lin.add("defect_U", chain_defects(Us, Uds, self.u_s, self.scheme, N, h))
            # U only: Udot(T) = Udot(0) follows from the surge equation at both ends once the legs and U are
            # periodic, and imposing it too makes the equality Jacobian rank-deficient (IPOPT stalls)
            lin.add("periodicity U", W[s, P - 1] - W[s, 0])
        means = self._mean_rows()
        self.int_labels = means.labels
        self.core = core = CollocationNLP(self.point_stage, var, self.par, self.scheme.weights(N), lin,
                                          self._point_rows(), means if means.labels else None, objective="mean")
        self.x, self.nlp, self.nlp_automatic, self.derivatives = core.x, core.nlp, core.nlp_automatic, \
            core.derivatives
        self.lbg, self.ubg = core.lbg, core.ubg
        self.n_lin, self.n_point, self.n_int = core.n_linear, core.n_point, core.n_mean
        self.lin_labels, self.point_labels = lin.labels, core.point_rows.labels
        lin_lo, lin_hi = lin.bounds
        eq = np.flatnonzero(lin_lo == lin_hi).tolist()
        self.report_fn = ca.Function("report", [var.x], [W, T, core.f, core.means, core.linear[eq]])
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
        self.lbx, self.ubx = self.var.box(lo, hi)

    # -- initial guess ---------------------------------------------------------------------------------------
    def initial_guess(self, warm: StrokeSolution | None = None) -> np.ndarray:
        """Scaled initial point: each reference leg's sinusoids (``guess``), followers shifted and sign-mapped,
        the body at its initial speed; or a previous solution (same grid) stretched onto this period."""
        p, P, lay = self.problem, self.P, self.lay
        t = self.scheme.times(self.N, self.T0)
        om = 2 * math.pi / self.T0
        X = np.zeros((lay.nw, P))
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
            o, n = lay.offsets[sl.name], sl.leg.dof
            X[o:o + n] = Q / self.q_s[sl.name][:, None]
            X[o + n:o + 2 * n] = V / self.v_s[sl.name][:, None]
            X[o + 2 * n:o + 3 * n] = A / self.a_s[sl.name][:, None]
        if lay.surge is not None:
            X[lay.surge] = (np.interp(t / t[-1], warm.t / warm.period, warm.U) if warm is not None
                            else p.speed) / self.u_s
        return np.clip(self.var.pack(X), self.lbx, self.ubx)

    # -- solve -----------------------------------------------------------------------------------------------
    def solve(self, warm: StrokeSolution | None = None, verbose: bool = False, progress: bool = True,
              derivatives: str = "compiled") -> StrokeSolution:
        """Solve with IPOPT. Raises :class:`~crabster_plan.io.errors.SolveError` (IPOPT's status, the binding
        constraints, the last iterate as a solution) on failure. ``derivatives="automatic"`` solves the same NLP
        with CasADi's own derivatives of the symbolic stage instead (no compiled per-point derivatives: the
        benchmark's reference)."""
        p = self.problem
        solved = self.core.solve(self.initial_guess(warm), self.lbx, self.ubx, p.ipopt, p.name, verbose, progress,
                                 derivatives, name="stroke")
        sol = self._solution(solved)
        self.core.raise_on_failure(solved, p.file, sol, self.core.binding)
        return sol

    def _solution(self, solved: Solved) -> StrokeSolution:
        p, lay = self.problem, self.lay
        W, T, f, means, linear = (np.asarray(v) for v in self.report_fn(solved.x))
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
        legs = [means[self.c_offsets[sl.name]:self.c_offsets[sl.name] + LEG_C] for sl in p.legs]
        per = max((np.max(np.abs(np.vstack([q[k][:, -1] - q[k][:, 0], qd[k][:, -1] - qd[k][:, 0]])))
                   for k in q), default=0.0)
        return StrokeSolution.from_solved(solved, self.build_time, f.item(), linear, problem=p, scheme=self.scheme,
                                          t=t, q=q, qd=qd, qdd=qdd, U=U, Ud=Ud,
                                          mean_force=np.sum([c[:3] for c in legs], axis=0),
                                          mean_power=float(sum(c[3] for c in legs)),
                                          mean_speed=float(means[self.c_offsets["U"]]) if lay.surge is not None
                                          else p.speed,
                                          periodicity_error=float(per))


# ---- the body's loads the objectives refer to ----------------------------------------------------------------
def body_drag(problem: StrokeProblem, speed: float) -> float:
    """[N] the body's drag along the thrust direction when it swims at ``speed`` [m/s] (exact, eps = 0)."""
    d = np.array(problem.direction)
    flow = body_flow(problem, problem.environment.relative_flow(speed * d))
    F = np.asarray(BodyModel(problem.robot).hydro(flow, 0.0)[0]).ravel()
    return float(-F @ d)


def weight_in_water(problem: StrokeProblem) -> np.ndarray:
    """[N, body frame] gravity + buoyancy of the body and all the robot's legs (the legs' net force does not
    depend on their posture)."""
    return robot_weight_in_water(problem.robot, problem.environment.gravity)
