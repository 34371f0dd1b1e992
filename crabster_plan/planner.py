"""Direct-collocation planner: problem -> NLP (CasADi + IPOPT) -> :class:`Solution`.

The OCP, section by section (MODEL.md §7, the paper's eq. (1)):

- **variables** ``q, qd, qdd`` at every collocation point (:mod:`.collocation`), scaled per joint, and the
  duration T when it is free;
- **dynamics** implicit: ``tau = inverse_dynamics(q, qd, qdd)`` at every point (no ``M^-1``), and the scheme's
  linear defects tying ``q -> qd -> qdd``;
- **path constraints** joint, speed and torque bounds; every leg point above the seabed plus a clearance
  (segments are straight, so their end points are their lowest points: checking them is exact);
- **boundary conditions** start and goal postures (or foot positions), rest to rest, via points at knots;
- **objective** weighted terms by name (:data:`OBJECTIVES`) integrated with the scheme's quadrature;
- **initial guess** minimum-jerk interpolation through the waypoints, or a previous solution (warm start);
- **solve** IPOPT as bundled with CasADi; **post-processing** into a :class:`Solution`.

The model enters only through the named CasADi functions of :class:`~crabster_plan.model.leg_model.LegModel`,
wrapped into one per-point function that is mapped over all points.
"""

from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .atomic import check_ipopt_interrupt, watch_interrupts
from .collocation import Scheme, lagrange_coefficients, make_scheme
from .compiled import compile_library
from .errors import CrabsterError, InputError
from .model.actuators import electrical_power
from .model.leg_model import LegModel
from .problem import PlanProblem, Waypoint
from .trajectory import quintic_guess

DEG = math.pi / 180.0
THREADS = min(2, os.cpu_count() or 1)  # per-point derivative maps run on both cores
# Weight of int |qdd / a_s|^2 dt / T0 added to every objective: joints that the objective hardly sees (the roll
# joints, whose drag torque is zero) otherwise chatter between knots and midpoints; 1e-3 removes the chatter at
# a cost of < 1 % drag energy on the shipped swings (and made the forward-leg plan pass verification).
REGULARIZATION = 1e-3


class SolveError(CrabsterError):
    """The solver did not converge; carries IPOPT's status and the binding constraints."""

    exit_code = 3

    def __init__(self, message: str, status: str, solution: Solution | None = None) -> None:
        super().__init__(message)
        self.status = status
        self.solution = solution


@dataclass(frozen=True)
class Solution:
    """A collocation solution at its points: ``t`` (P,) [s]; ``q, qd, qdd, tau`` (n x P) [rad, rad/s,
    rad/s^2, N m]; solver figures; ``terms`` the value of each objective term [J, N^2 m^2 s, s]."""

    problem: PlanProblem
    scheme: Scheme
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    status: str
    success: bool
    iterations: int
    objective: float
    terms: dict
    max_defect: float
    build_time: float
    solve_time: float
    stats: dict = field(default_factory=dict)

    @property
    def duration(self) -> float:
        return float(self.t[-1])


# ----------------------------------------------------------------------------------------------------------
PAR_FIXED = 11  # flow (3), gravity (3), eps, weights of drag, effort, electrical, acceleration


def stage_functions(model: LegModel, clearance_points: str) -> tuple[ca.Function, ca.Function]:
    """Per-point functions of the NLP, in scaled variables ``w = [q/q_s; qd/v_s; qdd/a_s]`` (3n).

    ``stage(w, par) -> y, l``: ``y = [tau / tau_ref (n); heights (m); foot (3)]`` (constraint candidates:
    torque ratio, z [m, body frame] of the leg points that must clear the seabed, foot position [m, body
    frame]) and ``l`` the weighted objective integrand ``w_D qd.D + w_e |tau|^2 + w_el P_el + w_a |qdd/a_s|^2``.
    ``par = [flow (3), gravity (3), eps, w_D, w_e, w_el, w_a, 1/tau_ref (n), q_s (n), v_s (n), a_s (n)]``.
    ``report(w, par) -> tau, drag_power, effort, electrical, acceleration`` gives the physical integrands.
    The problem's numbers are inputs, so one compiled library serves every problem of a leg.
    """
    n = model.n
    w = ca.SX.sym("w", 3 * n)
    par = ca.SX.sym("par", PAR_FIXED + 4 * n)
    flow, g, eps = par[0:3], par[3:6], par[6]
    wd, we, wel, wa = par[7], par[8], par[9], par[10]
    inv_ref = par[PAR_FIXED:PAR_FIXED + n]
    qs, vs, as_ = (par[PAR_FIXED + k * n:PAR_FIXED + (k + 1) * n] for k in (1, 2, 3))
    q, qd, qdd = w[:n] * qs, w[n:2 * n] * vs, w[2 * n:] * as_
    terms = model.dynamics_terms(q, qd, qdd, flow, g, eps)
    tau, D = terms[0], terms[3]
    drag = ca.dot(qd, D)
    effort = ca.sumsqr(tau)
    elec = electrical_power(model.leg, tau, qd)
    acc = ca.sumsqr(w[2 * n:])
    pts = leg_points_body(model, q, clearance_points)
    foot = leg_points_body(model, q, "foot")[:, 0]
    y = ca.vertcat(tau * inv_ref, pts[2, :].T, foot)
    l = wd * drag + we * effort + wel * elec + wa * acc
    stage = ca.Function(f"stage_{model.tag}_{clearance_points}", [w, par], [y, l], ["w", "par"], ["y", "l"])
    report = ca.Function("report_point", [w, par], [tau, drag, effort, elec, acc], ["w", "par"],
                         ["tau", "drag_power", "effort", "electrical", "acceleration"])
    return stage, report


def stage_derivatives(stage: ca.Function) -> list[ca.Function]:
    """Compiled ``[stage, stage_grad(w, par) -> dl/dw, stage_jac(w, par) -> dy/dw,
    stage_hess(w, par, mu, c) -> triu d2(mu.y + c l)/dw2]`` in one disk-cached library. The Hessian is a long
    straight-line function: built at -O0 first (seconds), upgraded to -O1 (4x faster, tens of seconds of gcc)
    in the background for later runs (:func:`~crabster_plan.compiled.compile_library`)."""
    w, par = ca.SX.sym("w", stage.size1_in(0)), ca.SX.sym("par", stage.size1_in(1))
    y, l = stage(w, par)
    mu, c = ca.SX.sym("mu", y.shape[0]), ca.SX.sym("c")
    name = stage.name()
    grad = ca.Function(f"{name}_grad", [w, par], [ca.gradient(l, w)], ["w", "par"], ["grad_l"])
    jac = ca.Function(f"{name}_jac", [w, par], [ca.jacobian(y, w)], ["w", "par"], ["jac_y"])
    H, _ = ca.hessian(ca.dot(mu, y) + c * l, w)
    hess = ca.Function(f"{name}_hess", [w, par, mu, c], [ca.triu(H)], ["w", "par", "mu", "c"], ["hess"])
    # jac_<stage> lets CasADi differentiate the compiled stage where it still wants to (nlp_grad, once per solve)
    compiled = compile_library([stage, grad, jac, hess, stage.jacobian()], optimize="-O0", upgrade="-O1")
    return compiled[:4]


def leg_points_body(model: LegModel, q, which: str = "all"):
    """Body-frame positions (3 x m) of the foot (``which='foot'``: origin of the last frame), of the frame
    origins from the base to the foot (``'frames'``, n + 1 points), or of every frame origin after the base
    and every segment end point (``'all'``)."""
    from .model.kinematics import forward_kinematics

    fr = forward_kinematics(model.leg, q)
    Rb = ca.DM(np.array(model.leg.base_rotation))
    pb = ca.DM(np.array(model.leg.base_xyz))
    pts = [fr.o[-1]]
    if which == "frames":
        pts = list(fr.o)
    elif which == "all":
        pts = list(fr.o[1:])
        for j, joint in enumerate(model.leg.joints, start=1):
            for seg in joint.segments:
                for p in (seg.start, seg.end):
                    pts.append(fr.o[j] + ca.mtimes(fr.R[j], ca.DM(p)))
    P = ca.horzcat(*pts)
    return ca.mtimes(Rb, P) + ca.repmat(pb, 1, P.shape[1])


def foot_position(model: LegModel) -> ca.Function:
    q = ca.SX.sym("q", model.n)
    return ca.Function("foot", [q], [leg_points_body(model, q, "foot")[:, 0]], ["q"], ["foot"])


# ----------------------------------------------------------------------------------------------------------
def inverse_kinematics(model: LegModel, target, q_ref: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                       where: str) -> np.ndarray:
    """Posture [rad] closest to ``q_ref`` that puts the foot at ``target`` [m, body frame]."""
    q = ca.MX.sym("q", model.n)
    err = foot_position(model)(q) - ca.DM(target)
    S = ca.nlpsol("ik", "ipopt", {"x": q, "f": ca.sumsqr(q - q_ref), "g": err},
                  {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes"})
    lb = np.where(np.isfinite(lower), lower, -1e20)
    ub = np.where(np.isfinite(upper), upper, 1e20)
    r = S(x0=np.clip(q_ref, lb, ub), lbx=lb, ubx=ub, lbg=0, ubg=0)
    if not S.stats()["success"] or float(ca.norm_inf(r["g"])) > 1e-6:
        raise InputError(model.robot.file, where, f"the foot cannot reach {list(target)} m within the joint "
                         f"limits (IPOPT: {S.stats()['return_status']})")
    return np.asarray(r["x"]).ravel()


# ----------------------------------------------------------------------------------------------------------
def ipopt_options(user: dict, label: str, nx: int, ng: int, verbose: bool, progress: bool
                  ) -> tuple[dict, ca.Callback | None]:
    """IPOPT options of the collocation NLPs (tolerance 1e-8, adaptive barrier, the problem file's options on
    top) and, for a quiet run with progress, the live-line iteration callback (keep it alive while solving)."""
    opts = {"print_time": False, "ipopt.print_level": 5 if verbose else 0, "ipopt.sb": "yes",
            "ipopt.tol": 1e-8, "ipopt.max_iter": 1000, "ipopt.mu_strategy": "adaptive"}
    for k, v in user.items():
        opts[f"ipopt.{k}"] = v
    cb = None
    if progress and not verbose:
        cb = _Progress(nx, ng, label)
        opts["iteration_callback"] = cb
    return opts, cb


class _Progress(ca.Callback):
    """IPOPT iterations summarised on one live line (stderr)."""

    def __init__(self, nx: int, ng: int, label: str, stream=sys.stderr) -> None:
        ca.Callback.__init__(self)
        self.nx, self.ng, self.label, self.stream, self.k = nx, ng, label, stream, 0
        self.construct("progress", {"enable_fd": False})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        name = ca.nlpsol_out(i)
        if name in ("f",):
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def eval(self, arg):
        self.k += 1
        # one live line on a terminal; in a log file only every 25th iteration
        if self.stream.isatty():
            self.stream.write(f"\r{self.label}: IPOPT iteration {self.k:4d}, objective {float(arg[1]):.6g}   ")
        elif self.k % 25 == 0:
            self.stream.write(f"{self.label}: IPOPT iteration {self.k:4d}, objective {float(arg[1]):.6g}\n")
        self.stream.flush()
        return [0]


class Transcription:
    """The NLP of one problem: variables, constraints, objective, bounds, initial guess; :meth:`solve`."""

    def __init__(self, problem: PlanProblem, model: LegModel | None = None) -> None:
        t0 = time.perf_counter()
        self.problem = p = problem
        self.model = model or LegModel(p.robot, p.leg, p.quadrature)
        self.scheme = make_scheme(p.scheme, p.degree)
        n, N = p.n, p.intervals
        self.n, self.N = n, N
        self.P = N * self.scheme.m + 1
        lower, upper = p.q_bounds
        bounded = np.isfinite(lower) & np.isfinite(upper)
        q_mid = np.where(bounded, (np.where(bounded, lower, 0) + np.where(bounded, upper, 0)) / 2, 0.0)
        self.q_start = self._posture(p.start, q_mid, "task.start.foot_m")
        self.q_goal = self._posture(p.goal, q_mid, "task.goal.foot_m")
        self.T0 = p.duration if p.duration is not None else math.sqrt(p.duration_bounds[0] * p.duration_bounds[1])
        dq = np.maximum(np.abs(self.q_goal - self.q_start), 0.2)
        self.q_s = np.ones(n)
        self.v_s = 2 * dq / self.T0
        self.a_s = 6 * dq / self.T0**2
        self.stage, self.report_point = stage_functions(self.model, p.clearance_points)
        self.stage_c, self.grad_c, self.jac_c, self.hess_c = stage_derivatives(self.stage)
        tb = p.torque_bounds * p.torque_margin
        self.tau_ref = np.where(np.isfinite(tb), tb, 1.0)
        w = {t.name: t.weight for t in p.objective}
        self.par = np.concatenate([p.robot.fluid.current, p.gravity_body, [p.eps],
                                   [w.get("drag_energy", 0.0), w.get("effort", 0.0),
                                    w.get("electrical_energy", 0.0), w.get("acceleration", 0.0)
                                    + REGULARIZATION / self.T0],
                                   1.0 / self.tau_ref, self.q_s, self.v_s, self.a_s])
        self.w_time = w.get("time", 0.0)
        self._build()
        self.build_time = time.perf_counter() - t0

    def _posture(self, w: Waypoint, q_ref, where: str) -> np.ndarray:
        if w.q is not None:
            return np.array(w.q)
        lower, upper = self.problem.q_bounds
        return inverse_kinematics(self.model, w.foot, q_ref, lower, upper, where)

    # -- NLP -----------------------------------------------------------------------------------------------
    def _selection(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Which entries (row of y, point) of the per-point outputs are constraints, with their bounds."""
        p, n, P = self.problem, self.n, self.P
        m = self.stage.size1_out(0) - n - 3
        picks, lo, hi = [], [], []
        self.g_labels_point = []

        def pick(rows, points, lb, ub, label):
            cnt = 0
            for pt in points:
                for r in rows:
                    picks.append(pt * self.ny + r)
                    lo.append(lb[r] if np.ndim(lb) else lb)
                    hi.append(ub[r] if np.ndim(ub) else ub)
                    cnt += 1
            self.g_labels_point.append((label, cnt))

        self.torque_rows = [i for i in range(n) if np.isfinite(p.torque_bounds[i])]
        if self.torque_rows:
            pick(self.torque_rows, range(P), -1.0, 1.0, "torque")
        if p.seabed_z is not None:
            pick(list(range(n, n + m)), range(P), p.seabed_z + p.clearance, np.inf, "seabed")
        for label, wpt, idx in (("start_foot", p.start, 0), ("goal_foot", p.goal, P - 1)):
            if wpt.foot is not None:
                target = np.zeros(self.ny)
                target[n + m:] = wpt.foot
                pick(list(range(n + m, n + m + 3)), [idx], target, target, label)
        return np.array(picks, dtype=int), np.array(lo, float), np.array(hi, float)

    def _build(self) -> None:
        """Variables point by point, ``x = [w_0; ...; w_{P-1}; zT]`` with ``w = [q/q_s; qd/v_s; qdd/a_s]``, so
        the Lagrangian's Hessian is block-diagonal over the points (plus the duration's row)."""
        p, n, N, P = self.problem, self.n, self.N, self.P
        self.ny = self.stage.size1_out(0)
        nw = 3 * n
        free = p.free_time
        x = ca.MX.sym("x", nw * P + (1 if free else 0))
        W = ca.reshape(x[:nw * P], nw, P)
        zT = x[nw * P] if free else None
        T = zT * self.T0 if free else self.T0
        h = T / N
        qs, vs, as_ = (ca.DM(v) for v in (self.q_s, self.v_s, self.a_s))
        Q = W[:n, :] * ca.repmat(qs, 1, P)
        V = W[n:2 * n, :] * ca.repmat(vs, 1, P)
        A = W[2 * n:, :] * ca.repmat(as_, 1, P)
        Am, Bm = (ca.DM(ca.sparsify(ca.DM(M))) for M in self.scheme.defect_matrices(N))
        def_q = (ca.mtimes(Q, Am) - h * ca.mtimes(V, Bm)) / ca.repmat(qs, 1, Am.shape[1])
        def_v = (ca.mtimes(V, Am) - h * ca.mtimes(A, Bm)) / ca.repmat(vs, 1, Am.shape[1])
        if self.scheme.name.startswith("radau"):
            # Radau collocates at the interval ends only: tie the very first point's qdd to the derivative of
            # the first interval's qd polynomial, or it keeps its initial guess
            m = self.scheme.m
            C0 = lagrange_coefficients((*self.scheme.tau, 1.0))[0][:, 0]
            def_v = ca.horzcat(def_v, (ca.mtimes(V[:, :m + 1], ca.DM(C0)) - h * A[:, 0]) / vs)
        # Speed bounds between the points too: the exported quintic interpolant's rate at the middle of each
        # point-to-point step, 1.875 dq/dt - 0.4375 (qd0 + qd1) + dt/32 (qdd1 - qdd0), is linear in the variables.
        vb = p.velocity_bounds
        vrows = [i for i in range(n) if np.isfinite(vb[i])]
        mid_lo = mid_hi = np.zeros(0)
        lin = [ca.vec(def_q), ca.vec(def_v)]
        if vrows:
            dt = ca.DM(np.diff(self.scheme.times(N, 1.0))).T * T  # 1 x (P-1)
            dtr = ca.repmat(dt, len(vrows), 1)
            Qr, Vr, Ar = Q[vrows, :], V[vrows, :], A[vrows, :]
            vmid = (1.875 * (Qr[:, 1:] - Qr[:, :-1]) / dtr - 0.4375 * (Vr[:, 1:] + Vr[:, :-1])
                    + dtr / 32 * (Ar[:, 1:] - Ar[:, :-1]))
            vsc = ca.repmat(ca.DM(self.v_s[vrows]), 1, P - 1)
            lin.append(ca.vec(vmid / vsc))
            bound = np.repeat((vb[vrows] / self.v_s[vrows])[:, None], P - 1, axis=1).ravel(order="F")
            mid_lo, mid_hi = -bound, bound
        defects = ca.vertcat(*lin)  # every constraint that is linear in W (bilinear with a free T)
        par = ca.repmat(ca.DM(self.par), 1, P)
        Y, Lrow = self.stage_c.map(P)(W, par)
        omega = ca.DM(self.scheme.weights(N))  # P x 1, unit horizon
        f = T * ca.mtimes(Lrow, omega) + self.w_time * T
        sel, glo, ghi = self._selection()
        nsel = sel.size
        S = ca.DM(ca.Sparsity.triplet(self.ny * P, nsel, sel.tolist(), list(range(nsel))), 1.0)
        g_point = ca.mtimes(S.T, ca.vec(Y))
        g = ca.vertcat(defects, g_point)
        nd = defects.shape[0]
        nzero = def_q.numel() + def_v.numel()
        self.lbg = np.concatenate([np.zeros(nzero), mid_lo, glo])
        self.ubg = np.concatenate([np.zeros(nzero), mid_hi, ghi])
        self.g_labels = [("defect_q", def_q.numel()), ("defect_qd", def_v.numel()),
                         ("speed between points", mid_lo.size), *self.g_labels_point]

        # -- derivatives, assembled from the compiled per-point functions ---------------------------------
        pp = ca.MX.sym("p", 0, 1)
        lam_f = ca.MX.sym("lam_f")
        lam_g = ca.MX.sym("lam_g", g.shape[0])
        Gl = self.grad_c.map(P)(W, par)  # nw x P
        Jy = self.jac_c.map(P, "thread", THREADS)(W, par)  # ny x nw P
        grad_W = ca.vec(Gl * ca.repmat(T * omega.T, nw, 1))
        grad = ca.vertcat(grad_W, self.T0 * (ca.mtimes(Lrow, omega) + self.w_time)) if free else grad_W
        blocks = ca.diagcat(*ca.horzsplit(Jy, nw))  # ny P x nw P
        J_point = ca.mtimes(S.T, blocks)
        if free:
            J_point = ca.horzcat(J_point, ca.MX(nsel, 1))
        J = ca.vertcat(ca.jacobian(defects, x), J_point)
        MU = ca.reshape(ca.mtimes(S, lam_g[nd:]), self.ny, P)
        c = lam_f * T * omega.T
        Hb = self.hess_c.map(P, "thread", THREADS)(W, par, MU, c)  # nw x nw P (upper triangles)
        H = ca.diagcat(*ca.horzsplit(Hb, nw))
        if free:
            # duration couplings: objective T * sum(omega l) and defects h = T / N (upper triangle: column zT)
            # (zT is an element of x, not a symbol: differentiate with respect to x and pick its row)
            gx = ca.gradient(ca.dot(lam_g[:nd], defects), x)
            Hz = ca.jacobian(gx[nw * P], x)
            cross = lam_f * self.T0 * grad_W / T + Hz[:, :nw * P].T
            H = ca.vertcat(ca.horzcat(H, cross), ca.horzcat(ca.MX(1, nw * P), Hz[:, nw * P]))
        self.x = x
        self.nlp = {"x": x, "f": f, "g": g}
        self.derivatives = {
            "grad_f": ca.Function("grad_f", [x, pp], [f, grad], ["x", "p"], ["f", "grad_f_x"]),
            "jac_g": ca.Function("jac_g", [x, pp], [g, J], ["x", "p"], ["g", "jac_g_x"]),
            "hess_lag": ca.Function("hess_lag", [x, pp, lam_f, lam_g], [ca.triu(H)],
                                    ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"]),
        }
        R = self.report_point.map(P)(W, par)
        tau, drag_p, effort, elec, acc = R
        wT = omega * T
        self.report_fn = ca.Function("report", [x], [Q, V, A, tau, T, ca.mtimes(drag_p, wT), ca.mtimes(effort, wT),
                                                     ca.mtimes(elec, wT), T, f,
                                                     ca.vertcat(ca.vec(def_q), ca.vec(def_v))])
        self._bounds()

    def _bounds(self) -> None:
        p, n, N, P = self.problem, self.n, self.N, self.P
        lower, upper = p.q_bounds
        big = 1e20
        lq = np.repeat(np.where(np.isfinite(lower), lower, -big)[:, None], P, axis=1)
        uq = np.repeat(np.where(np.isfinite(upper), upper, big)[:, None], P, axis=1)
        vb = p.velocity_bounds
        lv = np.repeat(np.where(np.isfinite(vb), -vb, -big)[:, None], P, axis=1)
        uv = -lv
        la, ua = np.full((n, P), -big), np.full((n, P), big)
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
        lx = [self._stack(lq, lv, la)]
        ux = [self._stack(uq, uv, ua)]
        if p.free_time:
            lx.append([p.duration_bounds[0] / self.T0])
            ux.append([p.duration_bounds[1] / self.T0])
        self.lbx, self.ubx = np.concatenate(lx), np.concatenate(ux)

    def _stack(self, Q: np.ndarray, V: np.ndarray, A: np.ndarray) -> np.ndarray:
        """Physical n x P arrays -> the scaled, point-major part of x."""
        W = np.vstack([Q / self.q_s[:, None], V / self.v_s[:, None], A / self.a_s[:, None]])
        return W.ravel(order="F")

    def _unstack(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = self.n
        W = x[:3 * n * self.P].reshape(3 * n, self.P, order="F")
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
        x0 = [self._stack(Q, V, A)]
        if p.free_time:
            x0.append([1.0])
        return np.clip(np.concatenate(x0), self.lbx, self.ubx)

    def solve(self, warm: dict | None = None, verbose: bool = False, progress: bool = True) -> Solution:
        """Solve with IPOPT. Raises :class:`SolveError` (status, binding constraints) on failure."""
        p = self.problem
        x0 = self.initial_guess(warm)
        opts, cb = ipopt_options(p.ipopt, p.name, self.x.shape[0], self.lbg.size, verbose, progress)
        opts.update(self.derivatives)
        solver = ca.nlpsol("plan", "ipopt", self.nlp, opts)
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
        sol = self._solution(np.asarray(res["x"]).ravel(), stats, solve_time)
        if not stats["success"]:
            raise SolveError(self._failure_message(np.asarray(res["x"]).ravel(), stats), stats["return_status"],
                             sol)
        return sol

    def _solution(self, x: np.ndarray, stats: dict, solve_time: float) -> Solution:
        Q, V, A, tau, T, drag, eff, elec, tt, J, defects = (np.asarray(v) for v in self.report_fn(x))
        T, drag, eff, elec, J = (v.item() for v in (T, drag, eff, elec, J))
        t = self.scheme.times(self.N, T)
        return Solution(problem=self.problem, scheme=self.scheme, t=t, q=Q, qd=V, qdd=A, tau=tau,
                        status=stats["return_status"], success=bool(stats["success"]),
                        iterations=int(stats.get("iter_count", -1)), objective=J,
                        terms={"drag_energy": drag, "effort": eff, "electrical_energy": elec, "time": T},
                        max_defect=float(np.max(np.abs(defects))) if defects.size else 0.0,
                        build_time=self.build_time, solve_time=solve_time,
                        stats={k: stats[k] for k in ("return_status", "iter_count", "success") if k in stats})

    def _failure_message(self, x: np.ndarray, stats: dict) -> str:
        """IPOPT's status plus the constraints that bind or are violated at the last iterate."""
        g = np.asarray(ca.Function("g", [self.x], [self.nlp["g"]])(x)).ravel()
        viol = np.maximum(self.lbg - g, 0) + np.maximum(g - self.ubg, 0)
        tol = 1e-6
        parts, i0 = [], 0
        t = self.scheme.times(self.N, np.asarray(self.report_fn(x)[4]).item())
        names = self.problem.leg.joint_names
        for label, size in self.g_labels:
            seg = slice(i0, i0 + size)
            v, gg = viol[seg], g[seg]
            i0 += size
            if label == "torque":
                rows = self.torque_rows
                ratio = np.abs(gg.reshape(len(rows), -1, order="F"))
                for r, jrow in enumerate(rows):
                    worst = int(np.argmax(ratio[r]))
                    if ratio[r, worst] > 1 - 1e-4:
                        parts.append(f"torque limit of {names[jrow]} ({ratio[r, worst]:.3g} x its bound of "
                                     f"{self.tau_ref[jrow]:g} N m near t = {t[worst]:.3g} s)")
            elif np.max(v, initial=0) > tol:
                parts.append(f"{label} (violated by up to {np.max(v):.3g})")
            elif label == "seabed" and np.any(gg <= self.lbg[seg] + 1e-6):
                parts.append("seabed clearance")
        xs_q, xs_v, _ = self._unstack(x)
        lower, upper = self.problem.q_bounds
        for i in range(self.n):
            at = np.isclose(xs_q[i], lower[i], atol=1e-6) | np.isclose(xs_q[i], upper[i], atol=1e-6)
            if np.any(at[1:-1]):
                parts.append(f"joint limit of {names[i]}")
        vb = self.problem.velocity_bounds
        for i in range(self.n):
            if np.isfinite(vb[i]) and np.any(np.abs(xs_v[i, 1:-1]) >= vb[i] * (1 - 1e-6)):
                parts.append(f"speed limit of {names[i]}")
        if self.problem.free_time:
            zT = x[-1] * self.T0
            lo, hi = self.problem.duration_bounds
            if abs(zT - hi) < 1e-6 * hi:
                parts.append(f"maximum duration {hi:g} s")
        binding = "; ".join(parts) if parts else "no single constraint stands out"
        return (f"{self.problem.file}: IPOPT returned {stats['return_status']} after "
                f"{stats.get('iter_count', '?')} iterations; binding or violated: {binding}")


def solve(problem: PlanProblem, model: LegModel | None = None, warm: dict | None = None, verbose: bool = False,
          progress: bool = True) -> Solution:
    """Transcribe and solve ``problem``; see :class:`Transcription`."""
    return Transcription(problem, model).solve(warm=warm, verbose=verbose, progress=progress)
