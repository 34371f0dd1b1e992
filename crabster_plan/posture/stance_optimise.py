"""Constrained multi-start optimisation of the whole robot's stance in a current, and current sweeps (issue 7).

The physics and the report of a stance are :mod:`crabster_plan.posture.stance`; this module builds one NLP per
objective over the stance and the foot forces, reuses it across seeds and conditions (the conditions are
NLP parameters or constraint bounds) and reports every run.

The NLP (IPOPT from CasADi), section by section:

- **variables** ``x = [q (n), roll, pitch, h, f / f_s (3 L), t?]``: all joints [rad], the attitude [rad], the
  height [m], the foot forces (world, scaled by ``f_s`` = the robot's weight in water / L) and, for the
  min-max objectives, an epigraph variable ``t``. Foot forces are decision variables, so equilibrium, the
  cones and the actuator limits are smooth constraints;
- **objective** by name (:data:`OBJECTIVES`): ``drag_force`` ``|F_h,xy|^2``, ``overturning_moment``
  ``|M_h,xy about (0, 0, -h)|^2``, ``friction_usage`` ``|F_R,xy|^2 / (mu F_R,z)^2`` (each scaled by its value
  at the first seed), ``tipover_margin`` ``max t`` with ``t <= d_k`` (the CoP's signed distance from the
  support polygon's edge k), ``holding_ratio`` ``min t`` with ``-t <= tau_i / limit_i <= t``;
- **constraints** equilibrium ``sum f = F_R``, ``sum p x f = M_R`` (6); every foot on the seabed ``p_z + h = 0``
  (L); the cones ``f_x^2 + f_y^2 <= mu^2 f_z^2`` (L) and ``f_z >= f_min`` (bounds); the holding torques
  ``|tau_i| <= torque_margin * limit_i``; the feet's fixed cyclic order around the body
  (:attr:`~crabster_plan.posture.stance.StanceModel.order`, from the hips' base angles) a convex counter-clockwise
  polygon (L cross products >= 0), and optionally the tip-over margin ``d_k >= m_min`` and the friction usage
  ``<= u_max``; every other leg point above the seabed and the body's bottom corners ``body_clearance`` above it;
  joint limits, height and attitude bounds;
- **initial guess** each seed stance with its least-squares foot forces; across conditions, the previous best;
- **post-processing** the result re-evaluated with the exact model (eps = 0) by
  :func:`~crabster_plan.posture.stance.evaluate_stance` with the NLP's foot forces (projected onto exact equilibrium);
  runs that fail or violate a constraint are reported, never dropped silently.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from crabster_plan.model.constants import DEG
from crabster_plan.model.environment import current_vector
from crabster_plan.ocp.search import largest_admissible
from crabster_plan.posture.stance import (
    Stance,
    StanceConditions,
    StanceModel,
    StanceReport,
    evaluate_stance,
    nominal_stance,
)

OBJECTIVES = ("drag_force", "overturning_moment", "tipover_margin", "friction_usage", "holding_ratio")
UNITS = {"drag_force": "N", "overturning_moment": "N m", "tipover_margin": "m", "friction_usage": "",
         "holding_ratio": ""}
_EPIGRAPH = ("tipover_margin", "holding_ratio")
NPAR = 7  # current (3), mu, objective scale, eps, u_max^2
IPOPT = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.max_iter": 300, "ipopt.tol": 1e-8,
         "ipopt.constr_viol_tol": 1e-9, "ipopt.acceptable_tol": 1e-6, "ipopt.acceptable_iter": 5}


@dataclass
class StanceOptimum:
    """A local optimum: the stance, its objective ``value`` (exact model), the full ``report``, the number of
    runs that converged to it (``hits``) and the best run's IPOPT ``status``."""

    stance: Stance
    value: float
    report: StanceReport
    hits: int
    status: str


@dataclass
class StanceOptimisation:
    """Local optima, distinct, best first; ``runs`` per seed (seed index, status, success, feasible, value,
    iterations, seconds, violation); ``seconds`` in all."""

    objective: str
    conditions: StanceConditions
    optima: list[StanceOptimum]
    runs: list[dict] = field(default_factory=list)
    seconds: float = 0.0

    @property
    def best(self) -> StanceOptimum:
        if not self.optima:
            raise RuntimeError(f"no run converged to a feasible stance: {[r['status'] for r in self.runs]}")
        return self.optima[0]


class StanceNLP:
    """The NLP of one objective for ``model`` (module docstring), built once; :meth:`solve` per seed/condition."""

    def __init__(self, model: StanceModel, objective: str) -> None:
        if objective not in OBJECTIVES:
            raise ValueError(f"unknown objective {objective!r}; choose one of {', '.join(OBJECTIVES)}")
        self.model, self.objective = model, objective
        n, L = model.n, model.L
        w0 = model.loads(np.zeros(n), 0.0, 0.0, 1.0, np.zeros(3), 0.0)
        self.W = max(float(np.linalg.norm(np.asarray(w0[2]))), 1.0)  # weight in water [N]
        self.fs = self.W / L
        q, rp, h = ca.SX.sym("q", n), ca.SX.sym("rp", 2), ca.SX.sym("h")
        fsc = ca.SX.sym("f", 3 * L)
        self.epi = objective in _EPIGRAPH
        t = ca.SX.sym("t") if self.epi else ca.SX(0, 1)
        p = ca.SX.sym("p", NPAR)
        cur, mu, scale, eps, umax2 = p[0:3], p[3], p[4], p[5], p[6]
        f = ca.reshape(fsc, 3, L) * self.fs
        s = model.symbolic(q, rp[0], rp[1], h, cur, eps)
        FR, MR = -(s["hydro_force"] + s["weight_force"]), -(s["hydro_moment"] + s["weight_moment"])
        P = s["feet"]
        blocks: dict[str, ca.SX] = {}
        blocks["force"] = (ca.sum2(f) - FR) / self.W
        blocks["moment"] = (sum((ca.cross(P[:, i], f[:, i]) for i in range(L)), ca.SX.zeros(3)) - MR) / self.W
        blocks["gaps"] = s["gaps"]
        blocks["cone"] = ca.vertcat(*[(f[0, i] ** 2 + f[1, i] ** 2 - mu**2 * f[2, i] ** 2) / self.fs**2
                                      for i in range(L)])
        tau = model.symbolic_holding(q, rp[0], rp[1], cur, f, eps, h)
        self.finite = np.flatnonzero(np.isfinite(model.torque_limit))
        ratio = ca.vertcat(*[tau[i] / model.torque_limit[i] for i in self.finite])
        blocks["ratio"] = ratio
        cop = ca.vertcat(-(MR[1] + h * FR[0]) / FR[2], (MR[0] - h * FR[1]) / FR[2])
        ring = [P[:2, i] for i in model.order]
        d, cx = [], []
        for k in range(L):
            a, b, c = ring[k], ring[(k + 1) % L], ring[(k + 2) % L]
            e, e2 = b - a, c - b
            d.append((e[0] * (cop[1] - a[1]) - e[1] * (cop[0] - a[0])) / ca.sqrt(ca.sumsqr(e)))
            cx.append(e[0] * e2[1] - e[1] * e2[0])
        d = ca.vertcat(*d)
        blocks["tipover"] = d
        blocks["convex"] = ca.vertcat(*cx)
        blocks["usage"] = (FR[0] ** 2 + FR[1] ** 2 - umax2 * mu**2 * FR[2] ** 2) / self.W**2
        legs_z, body_z = model.symbolic_clearance(q, rp[0], rp[1], h)
        blocks["leg_clearance"], blocks["body_clearance"] = legs_z, body_z
        Fh, Mh = s["hydro_force"], s["hydro_moment"]
        Mo = Mh - ca.cross(ca.vertcat(0, 0, -h), Fh)
        raw = {"drag_force": Fh[0] ** 2 + Fh[1] ** 2, "overturning_moment": Mo[0] ** 2 + Mo[1] ** 2,
               "friction_usage": (FR[0] ** 2 + FR[1] ** 2) / (mu**2 * FR[2] ** 2),
               "tipover_margin": ca.mmin(d), "holding_ratio": ca.mmax(ca.fabs(ratio))}[objective]
        if objective == "tipover_margin":
            blocks["epigraph"] = d - t
            obj = -t
        elif objective == "holding_ratio":
            blocks["epigraph"] = ca.vertcat(t - ratio, t + ratio)
            obj = t
        else:
            obj = raw * scale
        self.names = list(blocks)
        sizes = [blocks[k].shape[0] for k in self.names]
        off = np.cumsum([0] + sizes)
        self.index = {k: slice(int(a), int(b)) for k, a, b in zip(self.names, off[:-1], off[1:], strict=True)}
        x = ca.vertcat(q, rp, h, fsc, t)
        g = ca.vertcat(*[blocks[k] for k in self.names])
        self.nx, self.ng = x.shape[0], g.shape[0]
        self._nlp = {"x": x, "p": p, "f": obj, "g": g}
        self.solver = ca.nlpsol(f"stance_{objective}_{model.tag}", "ipopt", self._nlp, IPOPT)
        self._solvers = {IPOPT["ipopt.max_iter"]: self.solver}
        self.raw = ca.Function("raw", [x, p], [raw])
        self.n, self.L = n, L

    def solver_for(self, max_iter: int | None = None) -> ca.Function:
        """The IPOPT solver with at most ``max_iter`` iterations (None: :data:`IPOPT`'s). Another limit gets a solver
        of its own (IPOPT's options are fixed when it is built) that takes the first one's derivative functions
        instead of deriving them again (the Hessian is most of the build: 0.04 s instead of 0.7 s): the same
        functions, so a run that converges within both limits gives the same bits."""
        max_iter = IPOPT["ipopt.max_iter"] if max_iter is None else int(max_iter)
        if max_iter not in self._solvers:
            first = self.solver
            opts = {**IPOPT, "ipopt.max_iter": max_iter, "grad_f": first.get_function("nlp_grad_f"),
                    "jac_g": first.get_function("nlp_jac_g"), "hess_lag": first.get_function("nlp_hess_l")}
            self._solvers[max_iter] = ca.nlpsol(f"{first.name()}_{max_iter}", "ipopt", self._nlp, opts)
        return self._solvers[max_iter]

    def pack(self, stance: Stance, forces: np.ndarray, t: float = 0.0) -> np.ndarray:
        x = np.concatenate([stance.q, [stance.roll, stance.pitch, stance.height], forces.T.ravel() / self.fs])
        return np.append(x, t) if self.epi else x

    def unpack(self, x) -> tuple[Stance, np.ndarray]:
        x = np.asarray(x, float).ravel()
        n, L = self.n, self.L
        st = Stance(x[:n].copy(), float(x[n]), float(x[n + 1]), float(x[n + 2]))
        return st, x[n + 3:n + 3 + 3 * L].reshape(L, 3).T * self.fs

    def bounds(self, c: StanceConditions, height_bounds, attitude_bounds_deg, body_clearance, leg_clearance):
        m = self.model
        ra, pa = (a * DEG for a in attitude_bounds_deg)
        lbx = np.concatenate([m.lower, [-ra, -pa, height_bounds[0]], np.tile([-np.inf, -np.inf,
                              c.min_normal_force / self.fs], self.L)])
        ubx = np.concatenate([m.upper, [ra, pa, height_bounds[1]], np.full(3 * self.L, np.inf)])
        if self.epi:
            lbx, ubx = np.append(lbx, -np.inf), np.append(ubx, np.inf)
        lbg, ubg = np.full(self.ng, -np.inf), np.full(self.ng, np.inf)
        ix = self.index
        for k in ("force", "moment", "gaps"):
            lbg[ix[k]] = ubg[ix[k]] = 0.0
        ubg[ix["cone"]] = 0.0
        lbg[ix["ratio"]], ubg[ix["ratio"]] = -c.torque_margin, c.torque_margin
        if c.min_tipover_margin is not None:
            lbg[ix["tipover"]] = c.min_tipover_margin
        lbg[ix["convex"]] = 0.0
        if c.max_friction_usage is not None:
            ubg[ix["usage"]] = 0.0
        lbg[ix["leg_clearance"]] = leg_clearance
        lbg[ix["body_clearance"]] = body_clearance
        if self.epi:
            lbg[ix["epigraph"]] = 0.0
        return lbx, ubx, lbg, ubg

    def params(self, c: StanceConditions, scale: float = 1.0) -> np.ndarray:
        u = c.max_friction_usage if c.max_friction_usage is not None else 1.0
        return np.concatenate([np.asarray(c.current, float), [c.friction, scale, c.eps, u * u]])

    def solve(self, x0, p, bounds, max_iter: int | None = None) -> tuple[np.ndarray, dict]:
        lbx, ubx, lbg, ubg = bounds
        t0 = time.perf_counter()
        solver = self.solver_for(max_iter)
        r = solver(x0=np.clip(x0, lbx, ubx), p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        st = solver.stats()
        g = np.asarray(r["g"]).ravel()
        viol = float(np.max(np.concatenate([[0.0], lbg - g, g - ubg])))
        return np.asarray(r["x"]).ravel(), {"status": st["return_status"], "success": bool(st["success"]),
                                            "iterations": int(st.get("iter_count", -1)), "violation": viol,
                                            "seconds": time.perf_counter() - t0}


def stance_nlp(model: StanceModel, objective: str) -> StanceNLP:
    """The cached :class:`StanceNLP` of ``objective`` for ``model`` (built once per model and objective)."""
    cache = model.__dict__.setdefault("_stance_nlps", {})
    if objective not in cache:
        cache[objective] = StanceNLP(model, objective)
    return cache[objective]


def default_seeds(model: StanceModel) -> list[Stance]:
    """Nominal stances at three heights and reaches: (1.0, 1.05), (0.8, 1.3), (1.2, 0.85) [m]."""
    return [nominal_stance(model, h, r) for h, r in ((1.0, 1.05), (0.8, 1.3), (1.2, 0.85))]


def _seed_x(nlp: StanceNLP, seed, c: StanceConditions) -> np.ndarray:
    if isinstance(seed, np.ndarray):
        return seed
    rep = evaluate_stance(nlp.model, seed, c)
    f = rep.foot_forces.copy()
    f[2] = np.maximum(f[2], c.min_normal_force)
    t = rep.objective(nlp.objective) if nlp.epi else 0.0
    return nlp.pack(seed, f, t if np.isfinite(t) else 0.0)


def _exact_forces(model: StanceModel, report: StanceReport, f: np.ndarray) -> np.ndarray:
    """``f`` moved by the least-norm correction onto the exact (eps = 0) equilibrium of ``report``."""
    L = model.L
    A = np.zeros((6, 3 * L))
    for i in range(L):
        p = report.feet[:, i]
        A[0:3, 3 * i:3 * i + 3] = np.eye(3)
        A[3:6, 3 * i:3 * i + 3] = [[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]]
    b = np.concatenate([report.reaction_force, report.reaction_moment])
    fv = f.T.ravel()
    return (fv + np.linalg.lstsq(A, b - A @ fv, rcond=None)[0]).reshape(L, 3).T


def check_stance(model: StanceModel, report: StanceReport, c: StanceConditions, tol: float = 1e-6) -> list[str]:
    """The constraints of the optimiser that ``report`` violates (empty when it satisfies them all to ``tol``)."""
    bad = []
    q = np.asarray(report.stance.q)
    if np.any(q < model.lower - tol) or np.any(q > model.upper + tol):
        bad.append("joint limits")
    if np.abs(report.gaps).max() > tol:
        bad.append(f"feet off the seabed by {np.abs(report.gaps).max():.2e} m")
    f = report.foot_forces
    sc = max(abs(report.reaction_force[2]) / model.L, 1.0)
    if np.any(np.hypot(f[0], f[1]) > c.friction * f[2] + tol * sc):
        bad.append("friction cone")
    if np.any(f[2] < c.min_normal_force - tol * sc):
        bad.append("normal force below the minimum")
    if report.worst_ratio > c.torque_margin + tol:
        bad.append(f"holding ratio {report.worst_ratio:.4f} > {c.torque_margin}")
    if c.min_tipover_margin is not None and report.tipover_margin < c.min_tipover_margin - tol:
        bad.append("tip-over margin")
    if c.max_friction_usage is not None and report.friction_usage > c.max_friction_usage + tol:
        bad.append("friction usage")
    if not report.order_convex:
        bad.append("support polygon not convex in the legs' order")
    return bad


def optimise_stance(model: StanceModel, conditions: StanceConditions | None = None,
                    objective: str = "drag_force", *, seeds=None, height_bounds=(0.6, 1.6),
                    attitude_bounds_deg=(15.0, 15.0), body_clearance: float = 0.1, leg_clearance: float = 0.0,
                    dedup_tol: float = 1e-3, max_iter: int | None = None) -> StanceOptimisation:
    """Local optima of ``objective`` over stances and foot forces in ``conditions``, IPOPT from each seed.

    ``seeds``: stances (:class:`~crabster_plan.posture.stance.Stance`) or packed NLP vectors (warm starts); default
    :func:`default_seeds`. Bounds: joint limits from the robot, ``height_bounds`` [m], ``attitude_bounds_deg``
    (|roll|, |pitch|) [deg]; the body's bottom ``body_clearance`` [m] and every leg point ``leg_clearance``
    [m] above the seabed. Every run is re-evaluated with the exact model and kept in ``runs``; the runs that
    converged and satisfy the constraints (:func:`check_stance`, 1e-6) are grouped into optima, stances within
    ``dedup_tol`` (max-abs over joints [rad], attitude [rad] and height [m]) of a better one being the same.
    ``max_iter``: IPOPT's iteration limit per run (None: :data:`IPOPT`'s 300).
    """
    t_start = time.perf_counter()
    nlp = stance_nlp(model, objective)
    c = StanceConditions() if conditions is None else conditions
    seeds = default_seeds(model) if seeds is None else list(seeds)
    xs = [_seed_x(nlp, s, c) for s in seeds]
    scale = 1.0
    if not nlp.epi:
        ref = {"drag_force": (1e-3 * nlp.W) ** 2, "overturning_moment": (1e-3 * nlp.W) ** 2,
               "friction_usage": 1e-6}[objective]
        scale = 1.0 / max(float(nlp.raw(xs[0], nlp.params(c))), ref)
    p = nlp.params(c, scale)
    bounds = nlp.bounds(c, height_bounds, attitude_bounds_deg, body_clearance, leg_clearance)
    runs, good = [], []
    for k, x0 in enumerate(xs):
        x, info = nlp.solve(x0, p, bounds, max_iter)
        st, f = nlp.unpack(x)
        # the projection needs the feet and the reaction only, not a foot-force distribution (an IPOPT solve)
        rep = evaluate_stance(model, st, c, forces=False)
        rep = evaluate_stance(model, st, c, foot_forces=_exact_forces(model, rep, f))
        bad = check_stance(model, rep, c)
        val = rep.objective(objective)
        ok = info["success"] and not bad
        runs.append({"seed": k, **info, "feasible": not bad, "violated": bad, "value": val, "x": x, "report": rep})
        if ok:
            good.append(runs[-1])
    sign = -1.0 if objective == "tipover_margin" else 1.0
    optima: list[StanceOptimum] = []
    for r in sorted(good, key=lambda r: sign * r["value"]):
        z = _stance_vec(r["report"].stance)
        for o in optima:
            if np.max(np.abs(z - _stance_vec(o.stance))) <= dedup_tol:
                o.hits += 1
                break
        else:
            optima.append(StanceOptimum(r["report"].stance, r["value"], r["report"], 1, r["status"]))
    return StanceOptimisation(objective, c, optima, runs, time.perf_counter() - t_start)


def _stance_vec(s: Stance) -> np.ndarray:
    return np.concatenate([s.q, [s.roll, s.pitch, s.height]])


# --------------------------------------------------------------------------------------------------------
# current sweeps
# --------------------------------------------------------------------------------------------------------
@dataclass
class SweepRow:
    """One condition of :func:`stance_current_sweep`: ``speed`` [m/s], ``direction_deg`` (the heading the
    water flows towards, :func:`~crabster_plan.model.environment.current_vector`), the best optimum (None when no run
    succeeded), the nominal stance's report, ``gain`` = (nominal - best) for minimised objectives and
    (best - nominal) for the tip-over margin, ``saving`` = gain / |nominal| (nan when nominal is 0) and
    ``runs`` (as :class:`StanceOptimisation`)."""

    speed: float
    direction_deg: float
    current: np.ndarray
    best: StanceOptimum | None
    nominal: StanceReport
    value: float
    nominal_value: float
    gain: float
    saving: float
    runs: list[dict]
    seconds: float


def stance_current_sweep(model: StanceModel, speeds, directions_deg, nominal: Stance | None = None,
                         objective: str = "drag_force", *, conditions: StanceConditions | None = None,
                         seeds=None, progress=None, **options) -> list[SweepRow]:
    """For each (speed, direction_deg): the best stance for ``objective`` against the ``nominal`` stance
    (default :func:`~crabster_plan.posture.stance.nominal_stance` at 1 m). The first condition starts from ``seeds``
    (default: nominal and :func:`default_seeds`); every later one from the previous condition's best (warm
    start) and the nominal stance. ``conditions`` gives the rest of the conditions (its current is replaced);
    ``options`` go to :func:`optimise_stance`; ``progress(done, total, row)`` is called after each condition."""
    nominal = nominal_stance(model) if nominal is None else nominal
    conditions = StanceConditions() if conditions is None else conditions
    cases = [(float(v), float(d)) for v in speeds for d in directions_deg]
    rows: list[SweepRow] = []
    prev = None
    first = [nominal] + default_seeds(model)[1:] if seeds is None else list(seeds)
    for k, (v, d) in enumerate(cases):
        t0 = time.perf_counter()
        c = replace(conditions, current=tuple(current_vector(v, d)))
        nom = evaluate_stance(model, nominal, c)
        res = optimise_stance(model, c, objective, seeds=first if prev is None else [prev, nominal], **options)
        best = res.optima[0] if res.optima else None
        nv = nom.objective(objective)
        if best is not None:
            prev = next(r["x"] for r in res.runs if r["report"] is best.report)
        val = best.value if best is not None else math.nan
        gain = (val - nv) if objective == "tipover_margin" else (nv - val)
        saving = gain / abs(nv) if np.isfinite(nv) and nv != 0 else math.nan
        row = SweepRow(v, d, np.asarray(c.current), best, nom, val, nv, gain, saving, res.runs,
                       time.perf_counter() - t0)
        rows.append(row)
        if progress is not None:
            progress(k + 1, len(cases), row)
    return rows


# --------------------------------------------------------------------------------------------------------
# the strongest current a stance endures
# --------------------------------------------------------------------------------------------------------
# IPOPT's iteration limit for a bisection step's runs. A step only asks whether a feasible stance exists; past the
# limit a run counts as failed. Every run of the shipped stance study that converged took at most 45 iterations
# (warm-started endurance steps 17-40, sweeps 16-45, cases 19-37), while the failing runs near the limit went on
# to the 300 of the other solves without converging (or were found infeasible after up to 208): with 300 they
# were over half of the endurance study's time, and at 100 its speeds and stances are the same bits
ENDURANCE_MAX_ITER = 100


@dataclass
class Endurance:
    """The strongest current from one direction that the robot stands in (``direction_deg``: the heading the
    water flows towards). ``nominal_speed`` [m/s]: the nominal stance holds (a foot-force distribution inside
    the friction cones with every normal force >= 0, and the holding torques within the margin) up to it;
    ``nominal_limit`` what gives way beyond it. ``best_speed``: the optimiser still finds a feasible stance
    (all of :func:`optimise_stance`'s constraints) up to it; ``best`` that stance, ``binding`` the constraints
    active there (within 1e-3): they are what limits the robot. Both are found by bisection to ``tolerance``
    [m/s]; a speed equal to ``max_speed`` means "at least"."""

    direction_deg: float
    nominal_speed: float
    nominal_limit: str
    best_speed: float
    best: StanceOptimum | None
    binding: list[str]
    slack: dict[str, float]
    limit: str
    solves: int
    seconds: float


def stance_slack(report: StanceReport, c: StanceConditions) -> dict[str, float]:
    """How far a stance is from each way of failing, as fractions (0 = at the limit): ``sliding``
    ``1 - friction usage``; ``lifting a foot`` least normal force / mean normal force; ``torque``
    ``1 - worst holding ratio / torque margin``."""
    fn = report.foot_normal
    return {"sliding": 1.0 - report.friction_usage,
            "lifting a foot": float(fn.min() / fn.mean()) if fn.mean() > 0 else 0.0,
            "torque": 1.0 - report.worst_ratio / c.torque_margin}


def _nominal_holds(model: StanceModel, nominal: Stance, c: StanceConditions) -> tuple[bool, str]:
    rep = evaluate_stance(model, nominal, c)
    if rep.floats:
        return False, "the robot floats (hydrodynamic lift exceeds the weight in water)"
    if rep.friction_usage > 1.0:
        return False, f"it slides (friction usage {rep.friction_usage:.3f})"
    if rep.tipover_margin < 0.0:
        return False, f"it tips (centre of pressure {-rep.tipover_margin:.3f} m outside the support polygon)"
    if not rep.distribution_feasible:
        return False, f"no foot-force distribution inside the friction cones ({rep.distribution_status})"
    if rep.worst_ratio > c.torque_margin:
        return False, f"{rep.worst_joint} cannot hold it (torque ratio {rep.worst_ratio:.3f})"
    return True, ""


def binding_constraints(model: StanceModel, report: StanceReport, c: StanceConditions, height_bounds,
                        attitude_bounds_deg, tol: float = 1e-3) -> list[str]:
    """The optimiser's constraints that are active (within ``tol``, relative where it has a scale) at a
    stance: friction cones at ``mu``, normal forces at their floor (the foot is about to lift: tipping), torque
    limits, and the height and attitude bounds."""
    out = []
    f = report.foot_forces
    for i, leg in enumerate(model.leg_names):
        if f[2, i] > 0 and np.hypot(f[0, i], f[1, i]) >= (1 - tol) * c.friction * f[2, i]:
            out.append(f"friction cone of {leg}")
        if f[2, i] <= c.min_normal_force * (1 + tol) + tol:
            out.append(f"normal force floor of {leg} (the foot is about to lift)")
    for k in np.flatnonzero(report.holding_ratio >= c.torque_margin - tol):
        leg = next(j for j, s in enumerate(model.slices) if s.start <= k < s.stop)
        out.append(f"torque limit of {model.leg_names[leg]}."
                   f"{model.legs[leg].leg.joint_names[k - model.slices[leg].start]}")
    s = report.stance
    if s.height <= height_bounds[0] + tol or s.height >= height_bounds[1] - tol:
        out.append(f"height bound ({s.height:.3f} m)")
    for name, v, b in (("roll", s.roll, attitude_bounds_deg[0]), ("pitch", s.pitch, attitude_bounds_deg[1])):
        if abs(v) >= b * DEG - tol:
            out.append(f"{name} bound ({v / DEG:.1f} deg)")
    return out


def endurance(model: StanceModel, direction_deg: float, nominal: Stance, *, conditions: StanceConditions | None = None,
              max_speed: float = 3.0, tolerance: float = 0.01, objective: str = "friction_usage",
              max_iter: int = ENDURANCE_MAX_ITER, **options) -> Endurance:
    """The strongest current flowing towards ``direction_deg`` that the nominal stance and the best stance
    endure (:class:`Endurance`). The optimised side solves ``objective`` (default: the least friction usage,
    which keeps the stance away from sliding) at each bisection speed, warm-started from the last feasible
    stance (and, until the first bisection step succeeds, from the nominal stance too: past that step the
    nominal seed only repeated the failing runs near the limit, and the shipped study's speeds came out the
    same without it), each run given up after ``max_iter`` IPOPT iterations (:data:`ENDURANCE_MAX_ITER`);
    ``options`` go to :func:`optimise_stance`."""
    t0 = time.perf_counter()
    base = StanceConditions() if conditions is None else conditions

    def cond(v: float) -> StanceConditions:
        return replace(base, current=tuple(current_vector(v, direction_deg)))

    v_nom, limit = largest_admissible(lambda v: _nominal_holds(model, nominal, cond(v)), 0.0, max_speed, tolerance)

    solves = 0
    best, seeds = None, None

    def attempt(v: float):
        nonlocal solves
        res = optimise_stance(model, cond(v), objective, seeds=seeds or [nominal], max_iter=max_iter, **options)
        solves += len(res.runs)
        return res.optima[0] if res.optima else None, res

    lo = v_nom  # the nominal stance is feasible for the optimiser's constraints up to about v_nom
    found, res = attempt(lo)
    if found is not None:
        best, seeds = found, [next(r["x"] for r in res.runs if r["report"] is found.report), nominal]
    else:
        lo = 0.0
    hi = max_speed
    found, res = attempt(hi)
    if found is not None:
        best, lo = found, hi
    while hi - lo > tolerance:
        mid = 0.5 * (lo + hi)
        found, res = attempt(mid)
        if found is not None:
            best, lo = found, mid
            seeds = [next(r["x"] for r in res.runs if r["report"] is found.report)]
        else:
            hi = mid
    hb = options.get("height_bounds", (0.6, 1.6))
    ab = options.get("attitude_bounds_deg", (15.0, 15.0))
    binding = binding_constraints(model, best.report, cond(lo), hb, ab) if best is not None else []
    slack = stance_slack(best.report, cond(lo)) if best is not None else {}
    first = min(slack, key=slack.get) if slack else "no feasible stance even in still water"
    return Endurance(float(direction_deg), v_nom, limit or f"holds at {max_speed:g} m/s", lo, best, binding,
                     slack, first, solves, time.perf_counter() - t0)


__all__ = ["ENDURANCE_MAX_ITER", "OBJECTIVES", "Endurance", "StanceNLP", "StanceOptimum", "StanceOptimisation",
           "SweepRow", "binding_constraints", "check_stance", "default_seeds", "endurance", "optimise_stance",
           "stance_slack", "stance_current_sweep", "stance_nlp"]
