"""Periodic direct collocation of walking gaits: :class:`GaitProblem` -> NLP (CasADi + IPOPT) -> :class:`GaitSolution`.

The OCP on the shared core :mod:`crabster_plan.ocp.nlp` (this module gives it the stage parts, the variable
layout, the linear and point rows, bounds and guess; no NLP code of its own), MODEL.md §1, §5-7:

- **variables**, point-major, at every collocation point ``w = [body: pose (6), pose rate (6), pose
  acceleration (6); per leg: q, qd, qdd (n each), foot force f (3, world), foot position p (3, world), the
  leg's wrench on the body W (6, body frame), foothold h (2, world)]``, and the period's scale when free;
- **the stage** is a :class:`~crabster_plan.ocp.nlp.CompositeStage` of one part per leg and one for the body,
  so that legs of one leg file share one compiled library (base pose in the part's parameters):

  * leg part: the joint torques ``tau = ID(q, qd, qdd, flow, g; base motion) - J^T R_l^T R^T f`` (the leg's
    full inverse dynamics on the accelerating, turning body in the flow relative to it, eq. (1),
    :attr:`~crabster_plan.model.leg_model.LegModel.moving_base_dynamics`), the foot position ``p = r + R (p_l +
    R_l foot(q))`` (a definition row), the leg's wrench on the body ``W = fluid + weight + contact - the leg's
    momentum rate`` (a definition row, from the same Newton-Euler pass), the friction
    cone ``f_x^2 + f_y^2 <= mu^2 f_z^2``, the foot's vertical speed near the bed, the heights of the leg's
    other points above the seabed and their gaps to the body's box;
  * body part: the Newton-Euler residual ``momentum rate - (body drag + body weight + sum_l W_l) = 0``
    (:func:`~crabster_plan.model.floating.body_momentum_rate`, :class:`~crabster_plan.model.body.BodyModel`) and
    the distances between neighbouring feet;

- **contact schedule** (:mod:`crabster_plan.gait.schedule`) by bounds and rows per point: a swing foot's force
  is zero, a stance foot's ``f_z >= f_min`` but over the first and last interval of its stance, where the floor
  ramps from zero at the switch (:func:`~crabster_plan.gait.schedule.normal_force_floor`); a stance foot sits
  on its foothold ``p = (h, 0)``, the foothold is
  constant but for one jump of a stride at touchdown; a swing foot is above the seabed, by ``clearance`` in the
  middle third of the swing;
- **periodicity**: everything at ``t = T`` equals ``t = 0`` but the body's and the footholds' advance of one
  stride along the heading; the body's acceleration at ``T`` follows from its equation of motion (imposing it
  too would repeat a row); the gait is pinned in the plane by ``x(0) = y(0) = 0``;
- **limits between the points**: the joints' positions and speeds on the exported quintic interpolant at every
  sample of the verification grid inside a step (:func:`~crabster_plan.ocp.nlp.verified_fractions`: linear rows),
  and the torque-speed envelope at the points moved in by ``torque_margin``, the torques between the points being
  the exact model's, not variables;
- **objective**: the period means of the named terms (cost of transport, drag power, friction, effort).

Symbols: ``P = N m + 1`` points, ``T`` period [s], ``r`` body origin [m, world], ``R`` world <- body,
``R_l, p_l`` a leg's base in the body.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from crabster_plan.gait.evaluation import GaitCycle
from crabster_plan.gait.problem import GaitProblem
from crabster_plan.gait.schedule import normal_force_floor, stance_table, touchdown_index
from crabster_plan.io.errors import InputError
from crabster_plan.model.actuators import actuator_arrays, electrical_power
from crabster_plan.model.body import BodyModel, body_gap, body_point_indices
from crabster_plan.model.constants import G0
from crabster_plan.model.environment import UNIFORM, CurrentProfile, WaterColumn
from crabster_plan.model.floating import body_momentum_rate, body_motion
from crabster_plan.model.floating import weight_in_water as robot_weight_in_water
from crabster_plan.model.hydrodynamics import Quadrature
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.points import distinct_point_columns, leg_points_body
from crabster_plan.model.robot import Leg, Robot, canonical_leg
from crabster_plan.ocp.collocation import Scheme, make_scheme
from crabster_plan.ocp.nlp import (
    BIG,
    CollocationNLP,
    CompositeStage,
    Horizon,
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
    verified_fractions,
)
from crabster_plan.ocp.objectives import P_REF

NB = 18  # body variables per point: pose, rate, acceleration
NA = 24  # the body-frame quantities the legs read, as variables: R (9), flow (3), gravity (3), a, omega, alpha (9)
NBA = NB + NA
LEG_BODY_INDEX = (*range(0, 3), *range(6, 9), *range(NB, NBA))  # what a leg part reads of the body block
COT_REF = 1000.0  # [J/m] scale of the cost-of-transport term (P_REF at 0.1 m/s)
# weight of <|qdd / a_s|^2>, of the body's <|acc / acc_s|^2> and of <|f / f_s|^2>: as the strokes'
# (stroke.transcription), it stops joints the objective barely sees from chattering and motions that exploit the
# quadrature between the points, and it makes the distribution of the foot forces among the stance feet unique at
# every point (otherwise it may jump from point to point, and the torques with it)
REGULARIZATION = 1e-3
# IPOPT options of every gait unless its problem file says otherwise: MUMPS's PORD ordering (a nested dissection)
# of the KKT systems. With MUMPS's automatic choice (AMF here) an iteration took 1.4-1.5 x as long at 10-40
# intervals (results/bench_gait.md), and the shipped tripods at 16 intervals took 256 / 257 iterations against 138 /
# 202 with PORD. The ordering changes the rounding of the factors, hence the path IPOPT takes and which local
# optimum it reaches: from ahead 727 J/m with PORD against 1,091, from the left 820 against 822 (both verified).
GAIT_IPOPT = {"mumps_pivot_order": 4}


def leg_block(n: int) -> dict[str, slice]:
    """Offsets of one leg's variables in its block of a point's ``w``."""
    names = (("q", n), ("qd", n), ("qdd", n), ("f", 3), ("p", 3), ("W", 6), ("h", 2))
    out, o = {}, 0
    for k, m in names:
        out[k] = slice(o, o + m)
        o += m
    out["size"] = slice(0, o)
    return out


@dataclass(frozen=True)
class Layout:
    """Where the body's and each leg's variables sit in a point's block ``w``."""

    offsets: dict  # leg name -> offset of its block
    dofs: dict  # leg name -> n
    nw: int

    def leg(self, name: str, key: str) -> slice:
        b = leg_block(self.dofs[name])[key]
        o = self.offsets[name]
        return slice(o + b.start, o + b.stop)


def layout(problem: GaitProblem) -> Layout:
    off, dofs, o = {}, {}, NBA
    for leg in problem.legs:
        off[leg.name], dofs[leg.name] = o, leg.dof
        o += leg_block(leg.dof)["size"].stop
    return Layout(off, dofs, o)


def weight_in_water(robot: Robot) -> float:
    """[N] the whole robot's weight minus its buoyancy, on level ground
    (:func:`~crabster_plan.model.floating.weight_in_water`)."""
    return float(-robot_weight_in_water(robot, (0.0, 0.0, -G0))[2])


# ---- the parts of the stage ----------------------------------------------------------------------------------
LEG_PAR = ("R", 9), ("p", 3), ("current", 3), ("gravity", 3), ("eps", 1), ("mu", 1), ("band", 1), ("vmax", 1), \
    ("f_s", 1), ("W_s", 1), ("pose_s", 18), ("aux_s", NA), ("w_cot", 1), ("w_drag", 1), ("w_friction", 1), \
    ("w_effort", 1)
BODY_PAR = ("current", 3), ("gravity", 3), ("eps", 1), ("W_s", 1), ("pose_s", 18), ("aux_s", NA), ("w_drag", 1), \
    ("d_min", 1)


def _body_vars(w, s):
    """Physical pose, rate, acceleration from the scaled body block and its scales (18)."""
    x = w[0:NB] * s
    return x[0:6], x[6:12], x[12:18]


def body_frame_quantities(pose, rate, acc, current, gravity):
    """The 24 body-frame quantities the leg parts read (:data:`NA`): ``R`` (world <- body, column-major), the flow
    relative to the body ``R^T (current - v)`` [m/s], gravity ``R^T g`` [m/s^2], the body origin's acceleration,
    angular velocity and angular acceleration (:func:`~crabster_plan.model.floating.body_motion`). The body part
    defines them (its rows ``aux = these``), so that the legs' functions see them as plain inputs and their
    Hessians stay free of the attitude's trigonometry."""
    mo = body_motion(pose, rate, acc)
    R = mo["R"]
    return ca.vertcat(ca.vec(R), ca.mtimes(R.T, current - rate[0:3]), ca.mtimes(R.T, gravity), mo["a"],
                      mo["omega"], mo["alpha"])


def aux_scales(pose_s: np.ndarray, flow_s: float) -> np.ndarray:
    """Scales of the 24 body-frame variables: 1 for R, ``flow_s`` [m/s], g, and the pose's acceleration and rate
    scales."""
    return np.concatenate([np.ones(9), np.full(3, flow_s), np.full(3, 9.80665), np.full(3, pose_s[12]),
                           np.full(3, pose_s[9]), np.full(3, pose_s[15])])


def _aux_vars(aux, s):
    x = aux * s
    return {"R": ca.reshape(x[0:9], 3, 3), "flow": x[9:12], "gravity": x[12:15], "a": x[15:18], "omega": x[18:21],
            "alpha": x[21:24]}


@dataclass(frozen=True)
class LegRows:
    """Rows of a leg part's ``y``: slices by name."""

    n_tau: int
    n_heights: int
    n_gaps: int
    envelope_joints: tuple[int, ...] = ()

    def slices(self) -> dict[str, slice]:
        out, o = {}, 0
        for k, m in (("tau", self.n_tau), ("foot", 3), ("wrench", 6), ("friction", 1), ("near_bed", 1),
                     ("heights", self.n_heights), ("gaps", self.n_gaps), ("envelope", 2 * len(self.envelope_joints))):
            out[k] = slice(o, o + m)
            o += m
        out["size"] = slice(0, o)
        return out


def leg_part_function(robot: Robot, leg: Leg, quadrature: Quadrature, body_clearance: float | None,
                      scales: dict, exact: bool = False, profile: CurrentProfile = UNIFORM
                      ) -> tuple[ca.Function, LegRows]:
    """The leg part ``(w_l, par) -> y, l, c`` (module docstring) on the leg file's canonical leg, in scaled
    variables ``w_l = [body position (3), velocity (3), body-frame quantities (24); q; qd; qdd; f; p; W]``
    (:data:`LEG_BODY_INDEX`, :func:`body_frame_quantities`) with the leg's scales ``scales`` (q_s, v_s, a_s, tau_ref:
    (n,) each, numeric: legs of one file share them) and the parameters :data:`LEG_PAR`. ``c = [P_el, P_water,
    P_actuator]`` [W]. ``exact`` builds it for evaluation: the exact positive part of the joint power (eps comes
    from the parameters: 0 there). With a current ``profile`` every strip of the leg sees the current at its own
    height above the seabed (:class:`~crabster_plan.model.environment.WaterColumn`, MODEL.md §1), the body's
    height and attitude being variables.
    """
    n = leg.dof
    model = LegModel(robot, canonical_leg(leg), quadrature)
    S = ParameterSlots(LEG_PAR)
    blk = leg_block(n)
    nb = len(LEG_BODY_INDEX)
    nwl = nb + blk["W"].stop
    w, par = ca.SX.sym("w", nwl), ca.SX.sym("par", S.size)
    ps = S.get(par, "pose_s")
    position, velocity = w[0:3] * ps[0:3], w[3:6] * ps[6:9]
    mo = _aux_vars(w[6:nb], S.get(par, "aux_s"))
    qs, vs, as_, tref = (ca.DM(np.asarray(scales[k], float)) for k in ("q_s", "v_s", "a_s", "tau_ref"))
    lw = w[nb:]
    q, qd, qdd = lw[blk["q"]] * qs, lw[blk["qd"]] * vs, lw[blk["qdd"]] * as_
    f_s, W_s = S.get(par, "f_s"), S.get(par, "W_s")
    f = lw[blk["f"]] * f_s
    p_var = lw[blk["p"]]
    W_var = lw[blk["W"]] * W_s
    Rl = ca.reshape(S.get(par, "R"), 3, 3)
    pl = S.get(par, "p")
    eps = S.get(par, "eps")
    R = mo["R"]
    flow_l, g_l = ca.mtimes(Rl.T, mo["flow"]), ca.mtimes(Rl.T, mo["gravity"])
    f_b = ca.mtimes(R.T, f)
    f_l = ca.mtimes(Rl.T, f_b)
    foot_l = leg_points_body(model, q, "foot")[:, 0]
    J = ca.jacobian(foot_l, q)
    # the leg base's motion: a point fixed in the body at p_l (the canonical leg's body frame is its base frame)
    a_pl = mo["a"] + ca.cross(mo["alpha"], pl) + ca.cross(mo["omega"], ca.cross(mo["omega"], pl))
    motion = (ca.mtimes(Rl.T, a_pl), ca.mtimes(Rl.T, mo["omega"]), ca.mtimes(Rl.T, mo["alpha"]))
    water = None
    if profile.uniform:
        tau, Fi, Mi = model.moving_base_dynamics(q, qd, qdd, flow_l, g_l, eps, *motion)
    else:
        # the water column in the leg's base frame: the current at the reference height, R^T c = flow + R^T v
        # (the flow variable is relative to the moving body), the seabed's normal R^T e_z and the base's height
        current_b = mo["flow"] + ca.mtimes(R.T, velocity)
        normal_b = R[2, :].T
        water = ca.vertcat(ca.mtimes(Rl.T, current_b), ca.mtimes(Rl.T, normal_b), position[2] + ca.dot(normal_b, pl))
        tau, Fi, Mi = model.profiled("moving_base_dynamics", profile)(q, qd, qdd, flow_l, g_l, eps, *motion, water)
    tau = tau - ca.mtimes(J.T, f_l)
    foot_b = pl + ca.mtimes(Rl, foot_l)
    foot_w = position + ca.mtimes(R, foot_b)
    # the leg's wrench on the body, body frame, about the body origin: its external loads less its momentum rate
    fl = (model.fluid_torque(q, qd, flow_l, eps) if water is None
          else model.profiled("fluid_torque", profile)(q, qd, flow_l, eps, water))
    ww = model.weight_wrench(q, g_l)
    F_l = fl[4] + ww[0] - Fi + f_l
    M_l = fl[5] + ww[1] - Mi + ca.cross(foot_l, f_l)
    F_b = ca.mtimes(Rl, F_l)
    M_b = ca.mtimes(Rl, M_l) + ca.cross(pl, F_b)
    wrench_row = (ca.vertcat(F_b, M_b) - W_var) / W_s
    mu = S.get(par, "mu")
    friction = (f[0] ** 2 + f[1] ** 2 - mu ** 2 * f[2] ** 2) / f_s ** 2
    # the foot's vertical speed [m/s, world] and the smooth step of the near-bed band (as strokes)
    foot_rate = velocity + ca.mtimes(R, ca.cross(mo["omega"], foot_b) + ca.mtimes(Rl, ca.mtimes(J, qd)))
    band, vmax = S.get(par, "band"), S.get(par, "vmax")
    step = 0.5 * (1 - ca.tanh((foot_w[2] - band) / (0.1 * band)))
    near_bed = foot_rate[2] ** 2 * step / vmax ** 2
    pts_cols = [c for c in distinct_point_columns(model, "all")]
    pts_l = leg_points_body(model, q, "all")
    foot_cols = _foot_columns(model)
    keep = [c for c in pts_cols if c not in foot_cols]
    pts_w = ca.repmat(position, 1, len(keep)) + ca.mtimes(R, ca.repmat(pl, 1, len(keep))
                                                           + ca.mtimes(Rl, pts_l[:, keep]))
    heights = pts_w[2, :].T
    gaps = ca.SX(0, 1)
    if body_clearance is not None:
        idx = body_point_indices(leg)
        gaps = body_gap(ca.repmat(pl, 1, len(idx)) + ca.mtimes(Rl, pts_l[:, idx]), robot.body, body_clearance)
    tau_ratio = tau * tref
    # the torque-speed envelope |tau| / stall + |qd| / no_load <= 1 (MODEL.md §9) as the two rows
    # tau / stall +- qd / no_load in [-1, 1], which are smooth
    act = actuator_arrays(leg)
    env = tuple(j for j in range(n) if np.isfinite(act["stall"][j]) and np.isfinite(act["no_load"][j]))
    envelope = ca.vertcat(*[tau[j] / act["stall"][j] + sg * qd[j] / act["no_load"][j] for j in env
                            for sg in (1.0, -1.0)]) if env else ca.SX(0, 1)
    y = ca.vertcat(tau_ratio, foot_w - p_var, wrench_row, friction, near_bed, heights, gaps, envelope)
    rows = LegRows(n, heights.shape[0], gaps.shape[0], env)
    P_el = electrical_power(leg, tau, qd, smoothing_W=0.0 if exact else None)
    P_water = -ca.dot(fl[2], qd)  # what drag and lift take from the leg's motion (>= 0 in still water)
    P_act = ca.dot(tau, qd)
    l = (S.get(par, "w_cot") * P_el + S.get(par, "w_drag") * P_water / P_REF
         + S.get(par, "w_effort") * ca.sumsqr(tau_ratio)
         + S.get(par, "w_friction") * (f[0] ** 2 + f[1] ** 2) / (mu * f_s) ** 2
         + REGULARIZATION * (ca.sumsqr(lw[blk["qdd"]]) + ca.sumsqr(lw[blk["f"]])))
    c = ca.vertcat(P_el, P_water, P_act)
    y, l, c = ca.cse([y, l, c])
    tag = model.tag.replace("_canonical", "")
    name = (f"gait_leg_{tag}_{quadrature.method}{quadrature.n}{'_body' if body_clearance is not None else ''}"
            f"{'' if profile.uniform else '_' + profile.kind}")
    return ca.Function(name + ("_exact" if exact else ""), [w, par], [y, l, c], ["w", "par"], ["y", "l", "c"]), rows


def _foot_columns(model: LegModel) -> list[int]:
    """Columns of ``leg_points_body(model, q, 'all')`` that are the foot (the same point at random postures)."""
    q = ca.SX.sym("q", model.n)
    f = ca.Function("pts", [q], [leg_points_body(model, q, "all"), leg_points_body(model, q, "foot")])
    rng = np.random.default_rng(3)
    cols = None
    for _ in range(3):
        P, p = (np.asarray(v) for v in f(rng.uniform(-2.0, 2.0, model.n)))
        here = {k for k in range(P.shape[1]) if np.linalg.norm(P[:, k] - p[:, 0]) < 1e-9}
        cols = here if cols is None else cols & here
    return sorted(cols or ())


def body_part_function(robot: Robot, n_legs: int, pairs: list[tuple[int, int]], profile: CurrentProfile = UNIFORM
                       ) -> ca.Function:
    """The body part ``(w_b, par) -> y, l, c``: ``w_b = [body (18); body frame (24); per leg: p (3), W (6)]``
    scaled, ``y = [Newton-Euler residual (6) / W_s; the body-frame variables' definitions (24,
    :func:`body_frame_quantities`); (|p_i - p_j|^2 - d^2) / d^2 per neighbouring pair]``, ``l`` the body's drag
    power term, ``c = [P_body]`` [W] the power the water takes from the body's motion through it."""
    S = ParameterSlots(BODY_PAR)
    w, par = ca.SX.sym("w", NBA + 9 * n_legs), ca.SX.sym("par", S.size)
    pose, rate, acc = _body_vars(w, S.get(par, "pose_s"))
    W_s = S.get(par, "W_s")
    aux_s = S.get(par, "aux_s")
    aux = body_frame_quantities(pose, rate, acc, S.get(par, "current"), S.get(par, "gravity"))
    aux_rows = w[NB:NBA] - aux / aux_s
    mo = _aux_vars(w[NB:NBA], aux_s)  # the body's own loads on the same variables as the legs'
    bm = BodyModel(robot)
    flow_b, g_b = mo["flow"], mo["gravity"]
    if not profile.uniform:
        R = mo["R"]
        column = WaterColumn(profile, ca.mtimes(R.T, S.get(par, "current")), R[2, :].T, pose[2])
        flow_b = column.flow_at(flow_b, ca.DM(robot.body.centre_of_pressure))
    Fh, Mh = bm.hydro(flow_b, S.get(par, "eps"))
    Fw, Mw = bm.weight(g_b)
    Fi, Mi = body_momentum_rate(robot.body, mo)
    F, M = Fh + Fw - Fi, Mh + Mw - Mi
    feet = []
    for i in range(n_legs):
        o = NBA + 9 * i
        feet.append(w[o:o + 3])
        Wl = w[o + 3:o + 9] * W_s
        F, M = F + Wl[0:3], M + Wl[3:6]
    d2 = S.get(par, "d_min") ** 2
    dist = [(ca.sumsqr(feet[i] - feet[j]) - d2) / d2 for i, j in pairs]
    y = ca.vertcat(F / W_s, M / W_s, aux_rows, *dist)
    P_body = ca.dot(Fh, flow_b)
    l = S.get(par, "w_drag") * P_body / P_REF + REGULARIZATION * ca.sumsqr(w[12:18])
    name = f"gait_body_{_tag(robot)}_{n_legs}legs_{len(pairs)}pairs{'' if profile.uniform else '_' + profile.kind}"
    return ca.Function(name, [w, par], [y, l, ca.vertcat(P_body)],
                       ["w", "par"], ["y", "l", "c"])


def body_aux(problem: GaitProblem, body: np.ndarray) -> np.ndarray:
    """(24, K) :func:`body_frame_quantities` of the body states ``body`` (18, K) in the problem's current."""
    x = ca.SX.sym("x", NB)
    env = problem.environment
    fn = ca.Function("body_aux", [x], [body_frame_quantities(x[0:6], x[6:12], x[12:18],
                                                             ca.DM(env.current_world), ca.DM([0.0, 0.0, -env.g]))])
    body = np.asarray(body, float)
    return np.asarray(fn.map(body.shape[1])(body))


def _tag(robot: Robot) -> str:
    return "".join(c if c.isalnum() else "_" for c in robot.name)


def neighbour_pairs(legs: tuple[Leg, ...]) -> list[tuple[int, int]]:
    """Pairs of legs whose feet may meet: consecutive legs along each side (by the hip's x) and the pairs facing
    each other across the body."""
    left = sorted((i for i, leg in enumerate(legs) if leg.base_xyz[1] > 0), key=lambda i: legs[i].base_xyz[0])
    right = sorted((i for i, leg in enumerate(legs) if leg.base_xyz[1] <= 0), key=lambda i: legs[i].base_xyz[0])
    pairs = [(a, b) for side in (left, right) for a, b in zip(side[:-1], side[1:], strict=True)]
    pairs += [tuple(sorted((a, b))) for a, b in zip(left, right, strict=False)]
    return sorted(set(pairs))




# ---- the solution ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GaitSolution(GaitCycle, SolverOutcome):
    """A periodic collocation solution: the cycle (:class:`~crabster_plan.gait.evaluation.GaitCycle`) on the
    collocation points ``t`` (P,) [s]; the NLP's mean ``mean_power`` [W] (electrical, all legs); the solver's figures
    (:class:`~crabster_plan.ocp.nlp.SolverOutcome`)."""

    problem: GaitProblem
    scheme: Scheme
    mean_power: float

    @property
    def period(self) -> float:
        return float(self.t[-1])


class GaitTranscription:
    """The NLP of one gait problem: variables, constraints, objective, bounds, initial guess; :meth:`solve`."""

    def __init__(self, problem: GaitProblem) -> None:
        t0 = time.perf_counter()
        self.problem = p = problem
        if p.free_period and p.speed is None and p.objective.get("cost_of_transport", 0.0) > 0:
            raise InputError(p.file, "motion.speed_m_s", "a speed with a free period and the cost of transport "
                             "(with a fixed stride the speed is not known before the solve)")
        self.scheme = make_scheme(p.scheme)
        self.N = p.intervals
        self.P = self.N * self.scheme.m + 1
        self.lay = layout(p)
        self.horizon = Horizon(p.period, p.period_bounds, "period")
        self.T0 = self.horizon.T0
        self.s = self.scheme.times(self.N, 1.0)  # cycle fraction of every point
        self.stance = stance_table(list(p.phases), self.s)
        self.force_floor = np.array([normal_force_floor(ph, self.s, self.N) for ph in p.phases])
        self.pairs = neighbour_pairs(p.legs) if p.foot_distance is not None else []
        self.step_fractions = verified_fractions(self.scheme, self.N, p.samples_per_interval)
        self._scales()
        self._parts()
        self._build()
        self.build_time = time.perf_counter() - t0

    # -- scales ------------------------------------------------------------------------------------------------
    def _scales(self) -> None:
        p = self.problem
        om = 2 * math.pi / self.T0
        self.Wg = weight_in_water(p.robot)
        self.f_s = max(abs(self.Wg), 100.0) / 3.0
        self.W_s = max(abs(self.Wg), 100.0)
        stride0 = p.stride if p.stride is not None else p.speed * self.T0
        ps = np.array([max(stride0, 0.1)] * 2 + [0.2, 0.05, 0.05, 0.05])
        self.pose_s = np.concatenate([ps, ps * om, ps * om * om])
        speed0 = stride0 / self.T0
        self.aux_s = aux_scales(self.pose_s, float(np.linalg.norm(p.environment.current_world)) + speed0 + 0.1)
        self.q_s, self.v_s, self.a_s, self.tau_ref = {}, {}, {}, {}
        for leg in p.legs:
            n = leg.dof
            self.q_s[leg.name] = np.ones(n)
            self.v_s[leg.name] = np.full(n, 0.5 * om)
            self.a_s[leg.name] = np.full(n, 0.5 * om * om)
            tb = p.torque_bounds[leg.name] * p.torque_margin
            self.tau_ref[leg.name] = 1.0 / np.where(np.isfinite(tb), tb, 1.0)

    def _common(self) -> dict:
        p = self.problem
        ob = p.objective
        speed = p.speed if p.speed is not None else p.stride / self.T0
        return {"current": p.environment.current_world, "gravity": (0.0, 0.0, -p.environment.g), "eps": p.eps,
                "mu": p.friction, "band": p.near_bed_band or 1.0, "vmax": p.near_bed_speed or 1.0,
                "f_s": self.f_s, "W_s": self.W_s, "pose_s": self.pose_s, "aux_s": self.aux_s,
                "w_cot": ob.get("cost_of_transport", 0.0) / (speed * COT_REF),
                "w_drag": ob.get("drag_power", 0.0), "w_friction": ob.get("friction", 0.0),
                "w_effort": ob.get("effort", 0.0), "d_min": p.foot_distance or 1.0}

    def leg_scales(self, leg: Leg) -> dict:
        return {"q_s": self.q_s[leg.name], "v_s": self.v_s[leg.name], "a_s": self.a_s[leg.name],
                "tau_ref": self.tau_ref[leg.name]}

    def _parts(self) -> None:
        p, lay = self.problem, self.lay
        common = self._common()
        stages: dict[tuple, tuple[PointStage, LegRows]] = {}
        parts, self.leg_rows, self.row_offsets = [], {}, {}
        oy = 0
        for leg in p.legs:
            key = (leg.joints, tuple(np.round(self.tau_ref[leg.name], 12)))
            if key not in stages:
                fn, rows = leg_part_function(p.robot, leg, p.quadrature, p.body_clearance, self.leg_scales(leg),
                                             profile=p.environment.profile)
                stages[key] = (PointStage(fn, f"the gait NLP's {leg.name.split('_')[0]} leg part for "
                                               f"{p.robot.name}"), rows)
            st, rows = stages[key]
            o = lay.offsets[leg.name]
            blk = leg_block(leg.dof)
            idx = list(LEG_BODY_INDEX) + list(range(o, o + blk["W"].stop))
            Rl, pl = np.array(leg.base_rotation, float), np.array(leg.base_xyz, float)
            par = ParameterSlots(LEG_PAR).pack({**common, "R": Rl.ravel(order="F"), "p": pl})
            parts.append(Part(st, tuple(idx), tuple(par)))
            self.leg_rows[leg.name] = rows
            self.row_offsets[leg.name] = oy
            oy += rows.slices()["size"].stop
        bfn = body_part_function(p.robot, len(p.legs), self.pairs, p.environment.profile)
        bidx = list(range(NBA))
        for leg in p.legs:
            bidx += list(range(lay.leg(leg.name, "p").start, lay.leg(leg.name, "W").stop))
        bpar = ParameterSlots(BODY_PAR).pack(common)
        parts.append(Part(PointStage(bfn, f"the gait NLP's body part for {p.robot.name}"), tuple(bidx), tuple(bpar)))
        self.row_offsets["body"] = oy
        self.stage = CompositeStage(lay.nw, parts, name=f"gait_{_tag(p.robot)}")

    # -- rows ----------------------------------------------------------------------------------------------------
    def _point_rows(self) -> PointRows:
        p, P = self.problem, self.P
        rows = PointRows(self.stage.ny)
        every = range(P)
        for i, leg in enumerate(p.legs):
            o = self.row_offsets[leg.name]
            rng = {k: list(range(o + v.start, o + v.stop)) for k, v in self.leg_rows[leg.name].slices().items()}
            tb = p.torque_bounds[leg.name]
            tau_rows = [o + j for j in range(leg.dof) if np.isfinite(tb[j])]
            rows.add(f"torque {leg.name}", tau_rows, every, -1.0, 1.0, binding=f"torque limits ({leg.name})",
                     atol=1e-4)
            rows.add(f"foot position {leg.name}", rng["foot"], every, 0.0, 0.0)
            rows.add(f"leg wrench {leg.name}", rng["wrench"], every, 0.0, 0.0)
            stance_pts = [k for k in range(P - 1) if self.stance[i, k] and self.force_floor[i, k] > 0]
            swing_pts = [k for k in range(P - 1) if not self.stance[i, k]]
            rows.add(f"friction cone {leg.name}", rng["friction"], stance_pts, -BIG, 0.0,
                     binding=f"friction ({leg.name})")
            if p.near_bed_band is not None and swing_pts:
                rows.add(f"near-bed speed {leg.name}", rng["near_bed"], swing_pts, -BIG, 1.0,
                         binding=f"near-bed speed ({leg.name})")
            rows.add(f"leg clearance {leg.name}", rng["heights"], every, p.leg_clearance, BIG,
                     binding=f"seabed clearance of the leg ({leg.name})")
            if p.body_clearance is not None:
                rows.add(f"body clearance {leg.name}", rng["gaps"], every, 0.0, BIG,
                         binding=f"body clearance ({leg.name})")
            if rng["envelope"]:
                # the envelope moved in by the torque margin (its stall torque and its no-load speed both scaled):
                # between the points, where no row holds the torque, the verified fine grid then stays inside the
                # true envelope, whose ratio |tau| / (stall (1 - |qd| / no_load)) grows without bound near the
                # no-load speed (a swing leg's joint there broke it by 1.6 x with the rows at the full envelope)
                em = p.torque_margin
                rows.add(f"torque-speed envelope {leg.name}", rng["envelope"], every, -em, em,
                         binding=f"torque-speed envelope ({leg.name})", atol=1e-4)
        ob = self.row_offsets["body"]
        rows.add("body dynamics", list(range(ob, ob + 6)), every, 0.0, 0.0)
        rows.add("body frame", list(range(ob + 6, ob + 6 + NA)), every, 0.0, 0.0)
        if self.pairs:
            d0 = ob + 6 + NA
            rows.add("foot distance", list(range(d0, d0 + len(self.pairs))), every, 0.0, BIG,
                     binding="foot distance")
        return rows

    def _build(self) -> None:
        p, N, P, lay = self.problem, self.N, self.P, self.lay
        self.var = var = Variables(lay.nw, P, self.horizon)
        W, T = var.W, var.T
        h = T / N
        lin = Rows()
        d = p.direction
        stride = p.stride if p.stride is not None else p.speed * T
        ps = ca.DM(self.pose_s)
        X = W[0:NB, :] * ca.repmat(ps, 1, P)
        pose, rate, acc = X[0:6, :], X[6:12, :], X[12:18, :]
        lin.add("defect pose", chain_defects(pose, rate, ps[0:6], self.scheme, N, h))
        lin.add("defect pose rate", chain_defects(rate, acc, ps[6:12], self.scheme, N, h))
        adv = ca.vertcat(stride * d[0], stride * d[1], 0, 0, 0, 0)
        lin.add("periodicity pose", (pose[:, P - 1] - pose[:, 0] - adv) / ps[0:6])
        lin.add("periodicity pose rate", (rate[:, P - 1] - rate[:, 0]) / ps[6:12])
        for i, leg in enumerate(p.legs):
            n = leg.dof
            qs, vs, as_ = (ca.DM(v[leg.name]) for v in (self.q_s, self.v_s, self.a_s))
            Q = W[lay.leg(leg.name, "q"), :] * ca.repmat(qs, 1, P)
            V = W[lay.leg(leg.name, "qd"), :] * ca.repmat(vs, 1, P)
            A = W[lay.leg(leg.name, "qdd"), :] * ca.repmat(as_, 1, P)
            lin.add(f"defect q {leg.name}", chain_defects(Q, V, qs, self.scheme, N, h))
            lin.add(f"defect qd {leg.name}", chain_defects(V, A, vs, self.scheme, N, h))
            add_midstep_limits(lin, leg.name, Q, V, A, *p.q_bounds[leg.name],
                               p.velocity_bounds[leg.name] * p.speed_margin, self.v_s[leg.name], self.scheme, N, T,
                               self.step_fractions)
            o = lay.offsets[leg.name]
            lin.add(f"periodicity {leg.name}", W[o:o + 3 * n, P - 1] - W[o:o + 3 * n, 0])
            if self.stance[i, 0] and self.force_floor[i, 0] > 0:
                fsl = lay.leg(leg.name, "f")
                lin.add(f"periodicity f {leg.name}", W[fsl, P - 1] - W[fsl, 0])
            # the foothold: held, but for one stride's jump at touchdown
            Hh = W[lay.leg(leg.name, "h"), :]
            td = touchdown_index(p.phases[i], self.s)
            jump = np.zeros((2, P - 1))
            jump[:, td - 1] = 1.0
            lin.add(f"foothold {leg.name}", Hh[:, 1:] - Hh[:, :-1] - ca.DM(jump) * ca.repmat(
                ca.vertcat(stride * d[0], stride * d[1]), 1, P - 1))
            Pf = W[lay.leg(leg.name, "p"), :]
            st = [k for k in range(P - 1) if self.stance[i, k]]
            if st:
                lin.add(f"stance foot {leg.name}", ca.horzcat(*[Pf[0:2, k] - Hh[:, k] for k in st]))
        self.core = core = CollocationNLP(self.stage, var, self.stage.par, self.scheme.weights(N), lin,
                                          self._point_rows(), None, objective="mean")
        self.lbg, self.ubg = core.lbg, core.ubg
        lin_lo, lin_hi = lin.bounds
        eq = np.flatnonzero(lin_lo == lin_hi).tolist()
        self.report_fn = ca.Function("report", [var.x], [W, T, core.f, core.means, core.linear[eq]])
        self._bounds()

    def _bounds(self) -> None:
        p, P, lay = self.problem, self.P, self.lay
        lo = np.full((lay.nw, P), -BIG)
        hi = np.full((lay.nw, P), BIG)
        ps = self.pose_s
        lo[2], hi[2] = p.height_bounds[0] / ps[2], p.height_bounds[1] / ps[2]
        for k in (3, 4):
            lo[k], hi[k] = -p.attitude_bound / ps[k], p.attitude_bound / ps[k]
        lo[5], hi[5] = -p.yaw_bound / ps[5], p.yaw_bound / ps[5]
        lo[0:2, 0] = hi[0:2, 0] = 0.0  # the gait's place in the plane
        for i, leg in enumerate(p.legs):
            n = leg.dof
            lq, uq = p.q_bounds[leg.name]
            vb = p.velocity_bounds[leg.name] * p.speed_margin
            sq, sv, sf, spf = (lay.leg(leg.name, k) for k in ("q", "qd", "f", "p"))
            lo[sq] = np.where(np.isfinite(lq), lq / self.q_s[leg.name], -BIG)[:, None]
            hi[sq] = np.where(np.isfinite(uq), uq / self.q_s[leg.name], BIG)[:, None]
            lo[sv] = np.where(np.isfinite(vb), -vb / self.v_s[leg.name], -BIG)[:, None]
            hi[sv] = -lo[sv]
            s_sw = self._swing_fraction(i)
            floor = self.force_floor[i]
            for k in range(P - 1):
                f0 = sf.start
                if self.stance[i, k]:
                    if floor[k] > 0:
                        lo[f0 + 2, k] = floor[k] * p.min_normal_force / self.f_s
                    else:  # touchdown or lift-off: the force is continuous, zero at the switch
                        lo[sf, k] = hi[sf, k] = 0.0
                    lo[spf.start + 2, k] = hi[spf.start + 2, k] = 0.0  # on the seabed plane z = 0
                else:
                    lo[sf, k] = hi[sf, k] = 0.0
                    apex = 1 / 3 <= s_sw[k] <= 2 / 3
                    lo[spf.start + 2, k] = p.clearance if apex else 0.0
            if not (self.stance[i, 0] and floor[0] > 0):
                lo[sf, P - 1] = hi[sf, P - 1] = 0.0
            del n
        self.lbx, self.ubx = self.var.box(lo, hi)

    def _swing_fraction(self, i: int) -> np.ndarray:
        """Per point: how far through its swing leg i is (0..1; nan in stance)."""
        ph = self.problem.phases[i]
        u = np.mod(self.s - ph.phase, 1.0)
        return np.where(u > ph.duty, (u - ph.duty) / (1 - ph.duty), np.nan)

    # -- initial guess -------------------------------------------------------------------------------------------
    def pack_guess(self, pose, rate, acc, q, qd, qdd, forces, feet, period: float | None = None) -> np.ndarray:
        """Scaled ``x`` from physical point values (the baseline gait, a previous solution): ``pose``, ``rate``,
        ``acc`` (6 x P); per leg ``q``, ``qd``, ``qdd`` (n x P); ``forces``, ``feet`` (3 x L x P) [world]. The
        legs' wrenches on the body and the footholds are filled consistently (wrench from the part functions)."""
        p, P, lay = self.problem, self.P, self.lay
        X = np.zeros((lay.nw, P))
        X[0:6], X[6:12], X[12:18] = (np.asarray(v) / self.pose_s[a:a + 6, None]
                                     for v, a in ((pose, 0), (rate, 6), (acc, 12)))
        X[NB:NBA] = self.aux_of(np.vstack([pose, rate, acc])) / self.aux_s[:, None]
        for i, leg in enumerate(p.legs):
            X[lay.leg(leg.name, "q")] = q[leg.name] / self.q_s[leg.name][:, None]
            X[lay.leg(leg.name, "qd")] = qd[leg.name] / self.v_s[leg.name][:, None]
            X[lay.leg(leg.name, "qdd")] = qdd[leg.name] / self.a_s[leg.name][:, None]
            X[lay.leg(leg.name, "f")] = forces[:, i, :] / self.f_s
            X[lay.leg(leg.name, "p")] = feet[:, i, :]
            # footholds: the stance foot's place, held through the swing
            hh = np.zeros((2, P))
            td = touchdown_index(p.phases[i], self.s)
            hh[:, td % P] = feet[0:2, i, td]
            for k in range(td + 1, td + P):
                kk = k % P
                prev = (k - 1) % P
                if kk == 0:
                    hh[:, 0] = hh[:, P - 1] - self._stride_of(period) * p.direction[0:2]
                    continue
                hh[:, kk] = feet[0:2, i, kk] if self.stance[i, kk] and kk < P - 1 else hh[:, prev]
            X[lay.leg(leg.name, "h")] = hh
        # the legs' wrenches from the part functions at this point (their definition rows then hold)
        Wfun = self.stage.fn.map(P)
        Y = np.asarray(Wfun(X, ca.repmat(ca.DM(self.stage.par), 1, P))[0])
        for leg in p.legs:
            o = self.row_offsets[leg.name] + self.leg_rows[leg.name].slices()["wrench"].start
            X[lay.leg(leg.name, "W")] += Y[o:o + 6]  # row = computed / W_s - W: zero W gives computed / W_s
        zT = (period / self.T0) if (period is not None and self.var.free) else 1.0
        return np.clip(self.var.pack(X, zT), self.lbx, self.ubx)

    def aux_of(self, body: np.ndarray) -> np.ndarray:
        """(24, K) the body-frame quantities (:func:`body_frame_quantities`) of body states (18, K)."""
        return body_aux(self.problem, body)

    def _stride_of(self, period: float | None) -> float:
        p = self.problem
        return p.stride if p.stride is not None else p.speed * (period or self.T0)

    # -- solve ---------------------------------------------------------------------------------------------------
    def solve(self, x0: np.ndarray, verbose: bool = False, progress: bool = True,
              derivatives: str = "compiled") -> GaitSolution:
        """Solve with IPOPT from ``x0`` (:meth:`pack_guess`). Raises :class:`~crabster_plan.io.errors.SolveError`
        (IPOPT's status, the binding constraints, the last iterate as a solution) on failure."""
        p = self.problem
        solved = self.core.solve(x0, self.lbx, self.ubx, {**GAIT_IPOPT, **p.ipopt}, p.name, verbose, progress,
                                 derivatives, name="gait")
        sol = self.solution(solved)
        self.core.raise_on_failure(solved, p.file, sol, self.core.binding)
        return sol

    def solution(self, solved: Solved) -> GaitSolution:
        p, lay, P = self.problem, self.lay, self.P
        W, T, f, _means, linear = (np.asarray(v) for v in self.report_fn(solved.x))
        T = T.item()
        t = self.scheme.times(self.N, T)
        X = W[0:NB] * self.pose_s[:, None]
        q, qd, qdd = {}, {}, {}
        forces, feet = np.zeros((3, len(p.legs), P)), np.zeros((3, len(p.legs), P))
        for i, leg in enumerate(p.legs):
            q[leg.name] = W[lay.leg(leg.name, "q")] * self.q_s[leg.name][:, None]
            qd[leg.name] = W[lay.leg(leg.name, "qd")] * self.v_s[leg.name][:, None]
            qdd[leg.name] = W[lay.leg(leg.name, "qdd")] * self.a_s[leg.name][:, None]
            forces[:, i] = W[lay.leg(leg.name, "f")] * self.f_s
            feet[:, i] = W[lay.leg(leg.name, "p")]
        # the mean electrical power from the legs' c (first entry of each leg part's c)
        C = np.asarray(self.stage.compiled.map(P)(W, ca.repmat(ca.DM(self.stage.par), 1, P))[2])
        omega = self.scheme.weights(self.N)
        mean_c = C @ omega
        P_el = float(sum(mean_c[3 * i] for i in range(len(p.legs))))
        return GaitSolution.from_solved(solved, self.build_time, f.item(), linear, problem=p, scheme=self.scheme, t=t,
                                        pose=X[0:6], pose_rate=X[6:12], pose_acc=X[12:18], q=q, qd=qd, qdd=qdd,
                                        forces=forces, feet=feet, stance=self.stance.copy(),
                                        stride=self._stride_of(T), mean_power=P_el)
