"""Direct-collocation planner: problem -> NLP (CasADi + IPOPT) -> :class:`Solution`.

The OCP, section by section (MODEL.md §7, the paper's eq. (1)):

- **variables** ``q, qd, qdd`` at every collocation point (:mod:`.collocation`), scaled per joint, and the
  duration T when it is free;
- **dynamics** implicit: ``tau = inverse_dynamics(q, qd, qdd)`` at every point (no ``M^-1``), and the scheme's
  linear defects tying ``q -> qd -> qdd``;
- **path constraints** joint, speed and torque bounds; every leg point above the seabed plus a clearance
  (segments are straight, so their end points are their lowest points: checking them is exact);
- **boundary conditions** start and goal postures (or foot positions), rest to rest, via points at knots;
- **objective** weighted terms by name (:mod:`crabster_plan.ocp.objectives`, :data:`STAGE_TERMS` and ``time``)
  integrated with the scheme's quadrature;
- **initial guess** minimum-jerk interpolation through the waypoints, or a previous solution (warm start);
- **solve** IPOPT as bundled with CasADi; **post-processing** into a :class:`Solution`.

The model enters only through the named CasADi functions of :class:`~crabster_plan.model.leg_model.LegModel`,
wrapped into one per-point function (the stage); the NLP around it (assembly, derivatives, IPOPT, failure
message) is the shared core :class:`~crabster_plan.ocp.nlp.CollocationNLP`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from crabster_plan.io.errors import SolveError  # noqa: F401 (raised by solve; importable from here)
from crabster_plan.model.actuators import electrical_power
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.points import distinct_point_columns, inverse_kinematics, leg_points_body, mid_range
from crabster_plan.motion.trajectory import quintic_guess
from crabster_plan.ocp import objectives
from crabster_plan.ocp.collocation import Scheme, lagrange_coefficients, make_scheme
from crabster_plan.ocp.nlp import (
    BIG,
    CollocationNLP,
    Horizon,
    PointRows,
    PointStage,
    Rows,
    Solved,
    SolverOutcome,
    Variables,
    chain_defects,
    midstep_rate,
    stage_derivatives,  # noqa: F401 (re-exported: the per-point derivatives)
)
from crabster_plan.plan.problem import PlanProblem, Waypoint

# Weight of int |qdd / a_s|^2 dt / T0 added to every objective: joints that the objective hardly sees (the roll
# joints, whose drag torque is zero) otherwise chatter between knots and midpoints; 1e-3 removes the chatter at
# a cost of < 1 % drag energy on the shipped swings (and made the forward-leg plan pass verification).
REGULARIZATION = 1e-3


@dataclass(frozen=True)
class Solution(SolverOutcome):
    """A collocation solution at its points: ``t`` (P,) [s]; ``q, qd, qdd, tau`` (n x P) [rad, rad/s,
    rad/s^2, N m]; ``terms`` the value of each objective term [J, N^2 m^2 s, s]; the solver's figures
    (:class:`~crabster_plan.ocp.nlp.SolverOutcome`)."""

    problem: PlanProblem
    scheme: Scheme
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    terms: dict

    @property
    def duration(self) -> float:
        return float(self.t[-1])


# ----------------------------------------------------------------------------------------------------------
# The objective terms a plan's stage offers (ocp.objectives), their weights in this order in its parameters;
# ``time`` is added by the transcription (w T)
STAGE_TERMS = ("drag_energy", "effort", "electrical_energy", "acceleration")
PAR_FIXED = 7 + len(STAGE_TERMS)  # flow (3), gravity (3), eps, the terms' weights


def stage_functions(model: LegModel, clearance_points: str) -> tuple[ca.Function, ca.Function]:
    """Per-point functions of the NLP, in scaled variables ``w = [q/q_s; qd/v_s; qdd/a_s]`` (3n).

    ``stage(w, par) -> y, l``: ``y = [tau / tau_ref (n); heights (m); foot (3)]`` (constraint candidates:
    torque ratio, z [m, body frame] of the leg points that must clear the seabed, foot position [m, body
    frame]) and ``l`` the weighted objective integrand of :data:`STAGE_TERMS`
    (:func:`~crabster_plan.ocp.objectives.integrand`: ``w_D qd.D + w_e |tau|^2 + w_el P_el + w_a |qdd/a_s|^2``).
    ``par = [flow (3), gravity (3), eps, w_D, w_e, w_el, w_a, 1/tau_ref (n), q_s (n), v_s (n), a_s (n)]``.
    ``report(w, par) -> tau, drag_power, effort, electrical, acceleration`` gives the physical integrands.
    The problem's numbers are inputs, so one compiled library serves every problem of a leg.
    """
    n = model.n
    w = ca.SX.sym("w", 3 * n)
    par = ca.SX.sym("par", PAR_FIXED + 4 * n)
    flow, g, eps = par[0:3], par[3:6], par[6]
    inv_ref = par[PAR_FIXED:PAR_FIXED + n]
    qs, vs, as_ = (par[PAR_FIXED + k * n:PAR_FIXED + (k + 1) * n] for k in (1, 2, 3))
    q, qd, qdd = w[:n] * qs, w[n:2 * n] * vs, w[2 * n:] * as_
    terms = model.dynamics_terms(q, qd, qdd, flow, g, eps)
    tau, D = terms[0], terms[3]
    quantities = {"qd": qd, "D": D, "tau": tau, "P_el": electrical_power(model.leg, tau, qd),
                  "acc": ca.sumsqr(w[2 * n:])}
    pts = leg_points_body(model, q, clearance_points)
    foot = leg_points_body(model, q, "foot")[:, 0]
    y = ca.vertcat(tau * inv_ref, pts[2, :].T, foot)
    l = objectives.integrand(STAGE_TERMS, quantities, [par[7 + k] for k in range(len(STAGE_TERMS))])
    stage = ca.Function(f"stage_{model.tag}_{clearance_points}", [w, par], [y, l], ["w", "par"], ["y", "l"])
    report = ca.Function("report_point", [w, par], [tau, *objectives.values(STAGE_TERMS, quantities)], ["w", "par"],
                         ["tau", "drag_power", "effort", "electrical", "acceleration"])
    return stage, report


def end_postures(problem: PlanProblem, model: LegModel) -> tuple[np.ndarray, np.ndarray]:
    """The task's start and goal postures [rad]: as given, or by inverse kinematics of a foot target (from the
    middle of the joint ranges, within them)."""
    lower, upper = problem.q_bounds
    q_mid = mid_range(lower, upper)

    def posture(w: Waypoint, where: str) -> np.ndarray:
        if w.q is not None:
            return np.array(w.q)
        return inverse_kinematics(model, w.foot, q_mid, lower, upper, where)

    return posture(problem.start, "task.start.foot_m"), posture(problem.goal, "task.goal.foot_m")


def collocation_points(problem: PlanProblem) -> int:
    """The number of collocation points of the problem's transcription (``intervals x m + 1``)."""
    return problem.intervals * make_scheme(problem.scheme, problem.degree).m + 1


class Transcription:
    """The NLP of one problem on the shared core (:mod:`crabster_plan.ocp.nlp`): this module gives it the stage,
    the variable layout ``w = [q/q_s; qd/v_s; qdd/a_s]``, the defects and point rows, bounds and initial guess;
    :meth:`solve` returns a :class:`Solution`."""

    def __init__(self, problem: PlanProblem, model: LegModel | None = None) -> None:
        t0 = time.perf_counter()
        self.problem = p = problem
        # in still water the relative-flow added mass vanishes: a smaller NLP (verification keeps the full model)
        self.model = model or LegModel(p.robot, p.leg, p.quadrature, water=p.water,
                                       still_water=not np.any(p.environment.flow))
        self.scheme = make_scheme(p.scheme, p.degree)
        n, N = p.n, p.intervals
        self.n, self.N = n, N
        self.P = collocation_points(p)
        self.q_start, self.q_goal = end_postures(p, self.model)
        self.horizon = Horizon(p.duration, p.duration_bounds, "duration")
        self.T0 = self.horizon.T0
        dq = np.maximum(np.abs(self.q_goal - self.q_start), 0.2)
        self.q_s = np.ones(n)
        self.v_s = 2 * dq / self.T0
        self.a_s = 6 * dq / self.T0**2
        self.stage, self.report_point = stage_functions(self.model, p.clearance_points)
        self.point_stage = PointStage(self.stage, f"the NLP for {p.robot.name} ({p.leg.name})")
        tb = p.torque_bounds * p.torque_margin
        self.tau_ref = np.where(np.isfinite(tb), tb, 1.0)
        w = {t.name: t.weight for t in p.objective}
        self.w_time = w.pop("time", 0.0)
        w["acceleration"] = w.get("acceleration", 0.0) + REGULARIZATION / self.T0
        self.par = np.concatenate([p.environment.flow, p.environment.gravity, [p.eps],
                                   objectives.weights(STAGE_TERMS, w),
                                   1.0 / self.tau_ref, self.q_s, self.v_s, self.a_s])
        self._build()
        self.build_time = time.perf_counter() - t0

    # -- NLP -----------------------------------------------------------------------------------------------
    def _point_rows(self) -> PointRows:
        """Which entries (row of y, point) of the per-point outputs are constraints, with their bounds."""
        p, n, P = self.problem, self.n, self.P
        ny = self.point_stage.ny
        m = ny - n - 3
        rows = PointRows(ny)
        self.torque_rows = [i for i in range(n) if np.isfinite(p.torque_bounds[i])]
        if self.torque_rows:
            rows.add("torque", self.torque_rows, range(P), -1.0, 1.0)
        if p.seabed_z is not None:
            # one row per distinct point: a repeated row adds nothing but work (forward leg: 3,618 -> 1,407 rows)
            rows.add("seabed", [n + c for c in distinct_point_columns(self.model, p.clearance_points)], range(P),
                     p.seabed_z + p.clearance, np.inf, binding="seabed clearance")
        for label, wpt, idx in (("start_foot", p.start, 0), ("goal_foot", p.goal, P - 1)):
            if wpt.foot is not None:
                target = np.zeros(ny)
                target[n + m:] = wpt.foot
                rows.add(label, list(range(n + m, n + m + 3)), [idx], target, target)
        return rows

    def _build(self) -> None:
        """The variables, the linear rows (defects, mid-step speeds) and the point rows, handed to
        :class:`~crabster_plan.ocp.nlp.CollocationNLP`."""
        p, n, N, P = self.problem, self.n, self.N, self.P
        self.var = var = Variables(3 * n, P, self.horizon)
        W, T = var.W, var.T
        h = T / N
        qs, vs, as_ = (ca.DM(v) for v in (self.q_s, self.v_s, self.a_s))
        Q = W[:n, :] * ca.repmat(qs, 1, P)
        V = W[n:2 * n, :] * ca.repmat(vs, 1, P)
        A = W[2 * n:, :] * ca.repmat(as_, 1, P)
        def_q = chain_defects(Q, V, qs, self.scheme, N, h)
        def_v = chain_defects(V, A, vs, self.scheme, N, h)
        if self.scheme.name.startswith("radau"):
            # Radau collocates at the interval ends only: tie the very first point's qdd to the derivative of
            # the first interval's qd polynomial, or it keeps its initial guess
            m = self.scheme.m
            C0 = lagrange_coefficients((*self.scheme.tau, 1.0))[0][:, 0]
            def_v = ca.horzcat(def_v, (ca.mtimes(V[:, :m + 1], ca.DM(C0)) - h * A[:, 0]) / vs)
        rows = Rows()
        rows.add("defect_q", def_q)
        rows.add("defect_qd", def_v)
        # Speed bounds between the points too: the exported quintic interpolant's rate at the middle of each
        # point-to-point step is linear in the variables (ocp.nlp.midstep_rate)
        vb = p.velocity_bounds
        vrows = [i for i in range(n) if np.isfinite(vb[i])]
        if vrows:
            vmid = midstep_rate(Q[vrows, :], V[vrows, :], A[vrows, :], self.scheme, N, T)
            vsc = ca.repmat(ca.DM(self.v_s[vrows]), 1, P - 1)
            bound = np.repeat((vb[vrows] / self.v_s[vrows])[:, None], P - 1, axis=1).ravel(order="F")
            rows.add("speed between points", vmid / vsc, -bound, bound)
        self.core = core = CollocationNLP(self.point_stage, var, self.par, self.scheme.weights(N), rows,
                                          self._point_rows(), objective="integral", time_weight=self.w_time)
        self.x, self.nlp, self.nlp_automatic, self.derivatives = core.x, core.nlp, core.nlp_automatic, \
            core.derivatives
        self.lbg, self.ubg = core.lbg, core.ubg
        self.g_labels = [*rows.labels, *core.point_rows.labels]
        tau, drag_p, effort, elec, _acc = self.report_point.map(P)(W, ca.repmat(ca.DM(self.par), 1, P))
        wT = ca.DM(self.scheme.weights(N)) * T
        self.report_fn = ca.Function("report", [var.x], [Q, V, A, tau, T, ca.mtimes(drag_p, wT),
                                                         ca.mtimes(effort, wT), ca.mtimes(elec, wT), core.f,
                                                         ca.vertcat(ca.vec(def_q), ca.vec(def_v))])
        self._bounds()

    def _bounds(self) -> None:
        p, n, N, P = self.problem, self.n, self.N, self.P
        lower, upper = p.q_bounds
        lq = np.repeat(np.where(np.isfinite(lower), lower, -BIG)[:, None], P, axis=1)
        uq = np.repeat(np.where(np.isfinite(upper), upper, BIG)[:, None], P, axis=1)
        vb = p.velocity_bounds
        lv = np.repeat(np.where(np.isfinite(vb), -vb, -BIG)[:, None], P, axis=1)
        uv = -lv
        la, ua = np.full((n, P), -BIG), np.full((n, P), BIG)
        fixed: list[tuple[int, np.ndarray]] = []
        if p.start.q is not None:
            fixed.append((0, self.q_start))
        if p.goal.q is not None:
            fixed.append((P - 1, self.q_goal))
        for v in p.via:  # load_problem checked that each lies on an interior knot
            frac = v.time / p.duration if v.time is not None else v.time_fraction
            idx = self.scheme.knot_index(round(frac * N))
            fixed.append((idx, np.array(v.q)))
        for idx, qv in fixed:
            lq[:, idx] = uq[:, idx] = qv
        if p.rest_to_rest:
            for idx in (0, P - 1):
                lv[:, idx] = uv[:, idx] = 0.0
        self.lbx, self.ubx = self.var.box(self._scaled(lq, lv, la), self._scaled(uq, uv, ua))

    def _scaled(self, Q: np.ndarray, V: np.ndarray, A: np.ndarray) -> np.ndarray:
        """Physical n x P arrays -> the scaled per-point variables (3n x P)."""
        return np.vstack([Q / self.q_s[:, None], V / self.v_s[:, None], A / self.a_s[:, None]])

    def _unstack(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = self.n
        W = self.var.unpack(x)
        return W[:n] * self.q_s[:, None], W[n:2 * n] * self.v_s[:, None], W[2 * n:] * self.a_s[:, None]

    def initial_guess(self, warm: dict | None = None) -> np.ndarray:
        """Scaled initial point: minimum-jerk through start, via points and goal, or a previous solution
        (``warm`` with arrays t, q, qd, qdd) stretched onto this problem's duration."""
        p = self.problem
        t = self.scheme.times(self.N, self.T0)
        if warm is not None:
            tw = np.asarray(warm["t"], float)
            tt = t / t[-1] * tw[-1]
            Q = np.array([np.interp(tt, tw, row) for row in np.asarray(warm["q"])])
            r = tw[-1] / t[-1]
            V = np.array([np.interp(tt, tw, row) for row in np.asarray(warm["qd"])]) * r
            A = np.array([np.interp(tt, tw, row) for row in np.asarray(warm["qdd"])]) * r * r
        else:
            wps = [(0.0, self.q_start)]
            for v in p.via:
                tv = v.time if v.time is not None else v.time_fraction * self.T0
                wps.append((tv, np.array(v.q)))
            wps.append((self.T0, self.q_goal))
            Q, V, A = quintic_guess(wps, t)
        return np.clip(self.var.pack(self._scaled(Q, V, A)), self.lbx, self.ubx)

    def solve(self, warm: dict | None = None, verbose: bool = False, progress: bool = True,
              derivatives: str = "compiled") -> Solution:
        """Solve with IPOPT. Raises :class:`SolveError` (status, binding constraints) on failure.
        ``derivatives="automatic"`` solves the same NLP with CasADi's own derivatives of the symbolic stage."""
        p = self.problem
        solved = self.core.solve(self.initial_guess(warm), self.lbx, self.ubx, p.ipopt, p.name, verbose, progress,
                                 derivatives, name="plan")
        sol = self._solution(solved)
        self.core.raise_on_failure(solved, p.file, sol, self._binding)
        return sol

    def _solution(self, solved: Solved) -> Solution:
        Q, V, A, tau, T, drag, eff, elec, J, defects = (np.asarray(v) for v in self.report_fn(solved.x))
        T, drag, eff, elec, J = (v.item() for v in (T, drag, eff, elec, J))
        t = self.scheme.times(self.N, T)
        return Solution.from_solved(solved, self.build_time, J, defects, problem=self.problem, scheme=self.scheme,
                                    t=t, q=Q, qd=V, qdd=A, tau=tau,
                                    terms={"drag_energy": drag, "effort": eff, "electrical_energy": elec, "time": T})

    def _binding(self, x: np.ndarray) -> list[str]:
        """The constraints that bind or are violated at ``x``: the core's groups, the torque limits joint by
        joint, and the joint and speed limits (box bounds)."""
        t = self.scheme.times(self.N, self.var.period(x))
        names = self.problem.leg.joint_names

        def torque(gg: np.ndarray) -> list[str]:
            out = []
            rows = self.torque_rows
            ratio = np.abs(gg.reshape(len(rows), -1, order="F"))
            for r, jrow in enumerate(rows):
                worst = int(np.argmax(ratio[r]))
                if ratio[r, worst] > 1 - 1e-4:
                    out.append(f"torque limit of {names[jrow]} ({ratio[r, worst]:.3g} x its bound of "
                               f"{self.tau_ref[jrow]:g} N m near t = {t[worst]:.3g} s)")
            return out

        extra = []
        xs_q, xs_v, _ = self._unstack(x)
        lower, upper = self.problem.q_bounds
        for i in range(self.n):
            at = np.isclose(xs_q[i], lower[i], atol=1e-6) | np.isclose(xs_q[i], upper[i], atol=1e-6)
            if np.any(at[1:-1]):
                extra.append(f"joint limit of {names[i]}")
        vb = self.problem.velocity_bounds
        for i in range(self.n):
            if np.isfinite(vb[i]) and np.any(np.abs(xs_v[i, 1:-1]) >= vb[i] * (1 - 1e-6)):
                extra.append(f"speed limit of {names[i]}")
        return self.core.binding(x, notes={"torque": torque}, extra=extra)


def solve(problem: PlanProblem, model: LegModel | None = None, warm: dict | None = None, verbose: bool = False,
          progress: bool = True) -> Solution:
    """Transcribe and solve ``problem``; see :class:`Transcription`."""
    return Transcription(problem, model).solve(warm=warm, verbose=verbose, progress=progress)
