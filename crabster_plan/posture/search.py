"""Drag-optimal postures of one leg: quantities, grid sweeps, multi-start optimisation, current sweeps (issue 7).

The leg-level core of the posture benchmark, as a library API (the YAML problem, command line and whole-robot
stability margins are built on top of it elsewhere). Every number comes from the leg's model functions
(:class:`~crabster_plan.model.leg_model.LegModel`): the batched compiled evaluators for sweeps and samples,
the SX functions for the optimiser. Nothing re-derives the physics.

Quantities (:data:`QUANTITIES`), each a function of a posture batch ``q`` (n x N) [rad] and of the
conditions (:class:`Conditions`); each returns the scalar ``value`` (N,) that sweeps map and the optimiser
minimises, and the parts it came from:

==================  =========================================================================================
``drag_torque``     ``|D(q, qd_dir)|`` [N m], ``D = -tau_fluid`` (eq. (20)) for the joint velocity ``qd_dir``
                    [rad/s] in the conditions' flow (default still water). Parts: ``D`` (n x N)
``worst_drag``      ``max_{|u| = 1} |D(q, s * u)|`` [N m] in still water: the largest generalized drag torque
                    over all unit joint-velocity directions ``u`` (``s`` an optional per-joint speed scale,
                    default 1 rad/s). See :func:`worst_drag`. Parts: ``u`` (n x N), ``D``
``holding_torque``  ``|tau|`` [N m] with ``tau = inverse_dynamics(q, 0, 0, flow, gravity, 0)``: the actuator
                    torque that holds the posture of the free leg (no ground reaction) in the current.
                    Parts: ``tau``, ``ratio = |tau_i| / torque_limit_i``, ``max_ratio``
``holding_ratio``   ``max_i |tau_i| / torque_limit_i``: the same torque against the joints' limits
``current_force``   ``|F|`` [N]: the leg's net hydrodynamic force in the body frame at rest in the current
                    (``force_body`` of ``fluid_torque(q, 0, flow, 0)``). Parts: ``force``, ``moment`` (3 x N,
                    moment about the body origin), ``moment_norm``
``current_moment``  ``|M|`` [N m] of the same wrench
==================  =========================================================================================

``flow`` is the water velocity relative to the body in the body frame [m/s] (the current, for a robot at
rest). Angles in the API are radians; :func:`posture` converts a degree posture.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from crabster_plan.model.compiled import Batched, compile_function
from crabster_plan.model.constants import DEG, GRAVITY
from crabster_plan.model.environment import current_vector
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.points import foot_position, leg_points_body
from crabster_plan.posture.sweep import SweepResult, grid_points

QUANTITIES = ("drag_torque", "worst_drag", "holding_torque", "holding_ratio", "current_force", "current_moment")
UNITS = {"drag_torque": "N m", "worst_drag": "N m", "holding_torque": "N m", "holding_ratio": "",
         "current_force": "N", "current_moment": "N m"}
MAX_BATCH = 1_000_000  # states per batched call in the worst-drag search
_FOOT: dict[int, Batched] = {}


@dataclass(frozen=True)
class Conditions:
    """What a quantity is evaluated in. ``flow`` [m/s] body frame; ``gravity`` [m/s^2] body frame;
    ``qd_dir`` [rad/s] the joint velocity of ``drag_torque`` (required there); ``speed_scale`` the per-joint
    scale ``s`` of ``worst_drag`` (default ones)."""

    flow: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gravity: tuple[float, float, float] = GRAVITY
    qd_dir: tuple[float, ...] | None = None
    speed_scale: tuple[float, ...] | None = None


@dataclass(frozen=True)
class WorstOptions:
    """Search of :func:`worst_drag`: ``samples`` directions on a half sphere, the best ``refine`` of them per
    posture that lie at least ``separation`` [rad] apart refined by up to ``iterations`` projected-gradient
    steps, stopped at a tangent angle ``tol``."""

    samples: int = 256
    refine: int = 4
    separation: float = 0.5
    iterations: int = 60
    tol: float = 1e-9
    seed: int = 0


def posture(model: LegModel, values, degrees: bool = True) -> np.ndarray:
    """A posture (n,) [rad] from a sequence of n angles or a ``{joint: angle}`` dict (others 0)."""
    if isinstance(values, dict):
        names = model.leg.joint_names
        q = np.zeros(model.n)
        for k, v in values.items():
            q[names.index(k)] = v
    else:
        q = np.array(values, dtype=float).reshape(model.n)
    return q * DEG if degrees else q


def search_box(model: LegModel) -> tuple[np.ndarray, np.ndarray]:
    """The box [rad] the multi-start search samples seeds in and bounds postures by: the joint limits
    (:meth:`~crabster_plan.model.robot.Leg.position_limits`), and one turn ``[-pi, pi]`` for a joint without
    a limit. Sampling needs a finite box; a revolute joint repeats itself after one turn, so the turn loses no
    posture, and such a joint counts as periodic when optima are told apart."""
    lo, hi = model.leg.position_limits()
    return np.where(np.isfinite(lo), lo, -math.pi), np.where(np.isfinite(hi), hi, math.pi)


def torque_limits(model: LegModel) -> np.ndarray:
    """Joint torque limits [N m] (inf where none)."""
    return np.array([j.torque_limit if j.torque_limit is not None else np.inf for j in model.leg.joints])


def _as_batch(model: LegModel, q) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    q = q.reshape(model.n, 1) if q.ndim == 1 else q
    if q.shape[0] != model.n:
        raise ValueError(f"postures need {model.n} rows, got shape {q.shape}")
    return q


# --------------------------------------------------------------------------------------------------------
# quantities
# --------------------------------------------------------------------------------------------------------
def drag_torque(model: LegModel, q, qd_dir, flow=(0.0, 0.0, 0.0)) -> dict[str, np.ndarray]:
    """``|D(q, qd_dir)|`` and ``D`` per joint (see the module table)."""
    q = _as_batch(model, q)
    out = model.evaluate_fluid(q, np.broadcast_to(np.asarray(qd_dir, float).reshape(-1, 1), q.shape), flow, 0.0)
    D = out["D"]
    return {"value": np.linalg.norm(D, axis=0), "D": D}


def holding_torque(model: LegModel, q, flow=(0.0, 0.0, 0.0), gravity=GRAVITY) -> dict[str, np.ndarray]:
    """Actuator torque to hold the posture at rest: ``inverse_dynamics(q, 0, 0, flow, gravity, 0)``."""
    q = _as_batch(model, q)
    z = np.zeros(model.n)
    tau = model.batched("inverse_dynamics")(q, z, z, np.asarray(flow, float), np.asarray(gravity, float), 0.0)[0]
    ratio = np.abs(tau) / torque_limits(model).reshape(-1, 1)
    return {"value": np.linalg.norm(tau, axis=0), "tau": tau, "ratio": ratio, "max_ratio": ratio.max(axis=0)}


def current_force(model: LegModel, q, flow) -> dict[str, np.ndarray]:
    """The leg's net hydrodynamic force and moment (body frame, about the body origin) at rest in ``flow``."""
    q = _as_batch(model, q)
    out = model.evaluate_fluid(q, np.zeros_like(q), flow, 0.0)
    F, M = out["force_body"], out["moment_body"]
    return {"value": np.linalg.norm(F, axis=0), "force": F, "moment": M, "moment_norm": np.linalg.norm(M, axis=0)}


class _DragGradient:
    """``f(q, u) = |D(q, s * u)|^2`` in still water and its gradient in ``u``, compiled and batched."""

    _cache: dict[tuple, _DragGradient] = {}

    def __init__(self, model: LegModel) -> None:
        n = model.n
        q, u, s = ca.SX.sym("q", n), ca.SX.sym("u", n), ca.SX.sym("s", n)
        D = model.fluid_torque(q, s * u, ca.DM.zeros(3), 0.0)[3]
        f = ca.dot(D, D)
        fn = ca.Function(f"worst_drag_grad_{model.tag}", [q, u, s], [f, ca.gradient(f, u)],
                         ["q", "u", "s"], ["f", "g"])
        self.batched = Batched(compile_function(fn))

    @classmethod
    def of(cls, model: LegModel) -> _DragGradient:
        key = (id(model),)
        if key not in cls._cache:
            cls._cache[key] = cls(model)
        return cls._cache[key]

    def __call__(self, q, u, s):
        f, g = self.batched(q, u, s)
        return f[0], g


def unit_directions(n: int, k: int, seed: int = 0) -> np.ndarray:
    """``k`` unit vectors (n x k) on the half sphere ``u_0 >= 0``: the n coordinate axes, then random."""
    rng = np.random.default_rng(seed)
    U = np.concatenate([np.eye(n), rng.standard_normal((n, max(k - n, 0)))], axis=1)[:, :k]
    U /= np.linalg.norm(U, axis=0)
    return U * np.where(U[0] < 0, -1.0, 1.0)


def _distinct_starts(f: np.ndarray, G: np.ndarray, r: int, separation: float) -> np.ndarray:
    """Per row of ``f`` (N x K): the best sample, then greedily the best ones at least ``separation`` [rad]
    from those taken (falling back to the next best when too few are that far apart)."""
    N, K = f.shape
    M = min(K, max(4 * r, 16))
    top = np.argsort(-f, axis=1)[:, :M]  # candidates, best first
    taken = np.zeros((N, r), dtype=int)
    taken[:, 0] = top[:, 0]
    free = np.ones((N, M), dtype=bool)
    free[:, 0] = False
    cmax = math.cos(separation)
    rows = np.arange(N)
    for k in range(1, r):
        near = np.zeros((N, M), dtype=bool)
        for j in range(k):
            near |= G[taken[:, j][:, None], top] > cmax
        ok = free & ~near
        pick = np.where(ok.any(axis=1), np.argmax(ok, axis=1), np.argmax(free, axis=1))
        taken[:, k] = top[rows, pick]
        free[rows, pick] = False
    return taken


def worst_drag(model: LegModel, q, speed_scale=None, options: WorstOptions = WorstOptions()
               ) -> dict[str, np.ndarray]:
    """``max_{|u|=1} |D(q, s * u)|`` per posture in still water, with the maximising ``u``.

    In still water ``D(q, c u) = c |c| D(q, u)`` (drag ~ ``v |v|``, the flat plate's normal force too), so
    ``|D|`` is homogeneous of degree 2 and even in ``u``: its maximum over all velocities of a given norm is
    that over the unit sphere, and a half sphere suffices. The search, per posture: ``options.samples``
    directions (the coordinate axes, then random, one batched call for all postures), the best
    ``options.refine`` refined by projected gradient ascent of ``f = |D|^2`` on the sphere. Each step moves along
    the great circle towards the tangent gradient ``g_t = g - (g.u) u``; the candidate angles are
    ``theta * (1, 1/2, 1/4, 1/10)`` with ``theta = atan2(|g_t|, g.u)`` (``theta`` itself is the step to
    ``g / |g|``, a power iteration, since ``u.g = 4 f`` for a degree-4 homogeneous ``f``); the best candidate
    is kept only if it improves ``f`` (so ``f`` never decreases), else the step shrinks. A posture stops when
    ``|g_t| / |g| < tol`` or no step improves. The result is a local maximum from the best sampled basins;
    the tests check it against 20,000 random directions.
    """
    q = _as_batch(model, q)
    n, N = q.shape
    s = np.ones(n) if speed_scale is None else np.asarray(speed_scale, float)
    U = unit_directions(n, options.samples, options.seed)
    K = U.shape[1]
    grad = _DragGradient.of(model)
    fluid = model.batched("fluid_torque")
    # 1. samples: f for every (posture, direction), in chunks of postures
    r = min(options.refine, K)
    start = np.empty((N, r), dtype=int)
    G = np.abs(U.T @ U)  # |cos| of the angle between samples (u and -u are the same direction)
    chunk = max(1, MAX_BATCH // K)
    for a in range(0, N, chunk):
        b = min(N, a + chunk)
        qq = np.repeat(q[:, a:b], K, axis=1)
        uu = np.tile(U, b - a) * s.reshape(-1, 1)
        D = fluid(qq, uu, np.zeros(3), 0.0)[3]
        f = np.einsum("ij,ij->j", D, D).reshape(b - a, K)
        start[a:b] = _distinct_starts(f, G, r, options.separation)
    # 2. refinement of N * r starts
    qr = np.repeat(q, r, axis=1)
    u = U[:, start.ravel()].copy()
    f, g = grad(qr, u, s)
    frac = np.ones(N * r)  # per-start step fraction
    active = np.ones(N * r, dtype=bool)
    cands = np.array([1.0, 0.5, 0.25, 0.1])
    for _ in range(options.iterations):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        ui, gi, fi = u[:, idx], g[:, idx], f[idx]
        gu = np.einsum("ij,ij->j", gi, ui)
        gt = gi - ui * gu
        gtn = np.linalg.norm(gt, axis=0)
        gn = np.linalg.norm(gi, axis=0)
        conv = gtn <= options.tol * np.maximum(gn, 1e-300)
        theta = np.arctan2(gtn, gu) * frac[idx]
        e = gt / np.maximum(gtn, 1e-300)
        m = idx.size
        T = (theta.reshape(1, -1) * cands.reshape(-1, 1)).ravel()  # candidate-major, (C*m,)
        uc = np.tile(ui, len(cands)) * np.cos(T) + np.tile(e, len(cands)) * np.sin(T)
        uc /= np.linalg.norm(uc, axis=0)
        fc, gc = grad(np.tile(qr[:, idx], len(cands)), uc, s)
        fc = fc.reshape(len(cands), m)
        best = np.argmax(fc, axis=0)
        fb = fc[best, np.arange(m)]
        better = (fb > fi) & ~conv
        sel = best * m + np.arange(m)
        take = idx[better]
        u[:, take] = uc[:, sel[better]]
        f[take] = fb[better]
        g[:, take] = gc[:, sel[better]]
        frac[idx[~better]] *= 0.1
        active[idx[conv | (frac[idx] < 1e-6)]] = False
    f = f.reshape(N, r)
    k = np.argmax(f, axis=1)
    cols = np.arange(N) * r + k
    ub = u[:, cols] * np.where(u[0, cols] < 0, -1.0, 1.0)
    D = fluid(q, ub * s.reshape(-1, 1), np.zeros(3), 0.0)[3]
    return {"value": np.linalg.norm(D, axis=0), "u": ub, "D": D}


def evaluate(model: LegModel, quantity: str, q, conditions: Conditions = Conditions(),
             worst: WorstOptions = WorstOptions()) -> dict[str, np.ndarray]:
    """The quantity ``quantity`` (:data:`QUANTITIES`) for postures ``q`` (n or n x N); ``value`` is (N,)."""
    c = conditions
    if quantity == "drag_torque":
        if c.qd_dir is None:
            raise ValueError("drag_torque needs conditions.qd_dir")
        return drag_torque(model, q, c.qd_dir, c.flow)
    if quantity == "worst_drag":
        return worst_drag(model, q, c.speed_scale, worst)
    if quantity in ("holding_torque", "holding_ratio"):
        out = holding_torque(model, q, c.flow, c.gravity)
        if quantity == "holding_ratio":
            out = {**out, "norm": out["value"], "value": out["max_ratio"]}
        return out
    if quantity in ("current_force", "current_moment"):
        out = current_force(model, q, c.flow)
        if quantity == "current_moment":
            out = {**out, "force_norm": out["value"], "value": out["moment_norm"]}
        return out
    raise ValueError(f"unknown quantity {quantity!r}; choose one of {', '.join(QUANTITIES)}")


def foot_height(model: LegModel, q) -> np.ndarray:
    """Body-frame z [m] of the last frame origin, per posture (batched)."""
    q = _as_batch(model, q)
    key = id(model)
    if key not in _FOOT:
        _FOOT[key] = Batched(compile_function(foot_position(model)))
    return _FOOT[key](q)[0][2]


# --------------------------------------------------------------------------------------------------------
# grid sweeps
# --------------------------------------------------------------------------------------------------------
def sweep(model: LegModel, quantity: str, axes: dict[str, np.ndarray], base, conditions: Conditions = Conditions(),
          worst: WorstOptions = WorstOptions()) -> SweepResult:
    """Sweep 1 or 2 joints (``axes``: joint name -> grid [rad]) with the others at ``base`` [rad]; one batch."""
    if not 1 <= len(axes) <= 2:
        raise ValueError("a sweep has 1 or 2 axes")
    names = model.leg.joint_names
    index = tuple(names.index(j) for j in axes)
    grids = tuple(np.asarray(g, float) for g in axes.values())
    shape = tuple(len(g) for g in grids)
    q = grid_points(np.asarray(base, float), index, grids)
    t0 = time.perf_counter()
    out = evaluate(model, quantity, q, conditions, worst)
    dt = time.perf_counter() - t0
    parts = {k: v.reshape(v.shape[:-1] + shape) for k, v in out.items() if k != "value"}
    return SweepResult(tuple(axes), grids, out["value"].reshape(shape), dt, parts, base=np.asarray(base, float),
                       index=index)


# --------------------------------------------------------------------------------------------------------
# constrained optimisation
# --------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FootConstraint:
    """Foot height: body-frame z [m] of the last frame origin ``>= height`` (``kind='min'``) or ``== height``
    (``kind='equal'``)."""

    height: float
    kind: str = "min"


@dataclass
class LocalOptimum:
    q: np.ndarray  # [rad]
    value: float  # the quantity at q, re-evaluated with the batched model (eps = 0)
    foot_z: float  # [m]
    hits: int  # seeds that converged here
    status: str


@dataclass
class OptimisationResult:
    quantity: str
    optima: list[LocalOptimum]  # deduplicated, best first
    runs: list[dict] = field(default_factory=list)  # per seed: seed, q, value, status, success
    seconds: float = 0.0

    @property
    def best(self) -> LocalOptimum:
        return self.optima[0]


def _sx_terms(model: LegModel, quantity: str, q, c: Conditions, eps: float):
    """The smooth objective in SX (a squared norm)."""
    flow = ca.DM(list(c.flow))
    if quantity == "drag_torque":
        D = model.fluid_torque(q, ca.DM(list(c.qd_dir)), flow, eps)[3]
        return ca.sumsqr(D)
    if quantity == "holding_torque":
        return ca.sumsqr(model.inverse_dynamics(q, ca.DM.zeros(model.n), ca.DM.zeros(model.n), flow,
                                                ca.DM(list(c.gravity)), eps))
    if quantity == "current_force":
        return ca.sumsqr(model.fluid_torque(q, ca.DM.zeros(model.n), flow, eps)[4])
    if quantity == "current_moment":
        return ca.sumsqr(model.fluid_torque(q, ca.DM.zeros(model.n), flow, eps)[5])
    raise ValueError(quantity)


def _wrap_diff(a: np.ndarray, b: np.ndarray, periodic: np.ndarray) -> np.ndarray:
    d = a - b
    return np.where(periodic, (d + math.pi) % (2 * math.pi) - math.pi, d)


class _Solver:
    """One NLP in ``x = [q, t]`` for a quantity, built once per optimisation. ``worst_drag`` and
    ``holding_ratio`` use an epigraph variable ``t``; ``worst_drag`` with a growing set of directions
    (exchange method, see :func:`optimise`)."""

    def __init__(self, model, quantity, c, foot, eps, directions=None):
        n = model.n
        q = ca.SX.sym("q", n)
        g, lbg, ubg = [], [], []
        self.epi = quantity in ("worst_drag", "holding_ratio")
        t = ca.SX.sym("t") if self.epi else None
        if quantity == "worst_drag":
            s = ca.DM(list(c.speed_scale) if c.speed_scale is not None else [1.0] * n)
            for u in directions.T:
                D = model.fluid_torque(q, s * ca.DM(u), ca.DM.zeros(3), eps)[3]
                g.append(ca.sumsqr(D) - t)
                lbg.append(-np.inf)
                ubg.append(0.0)
            f = t
        elif quantity == "holding_ratio":
            tau = model.inverse_dynamics(q, ca.DM.zeros(n), ca.DM.zeros(n), ca.DM(list(c.flow)),
                                         ca.DM(list(c.gravity)), eps)
            lim = torque_limits(model)
            for i in range(n):
                if np.isfinite(lim[i]):
                    g += [tau[i] / lim[i] - t, tau[i] / lim[i] + t]
                    lbg += [-np.inf, 0.0]
                    ubg += [0.0, np.inf]
            f = t
        else:
            f = _sx_terms(model, quantity, q, c, eps)
        if foot is not None:
            z = leg_points_body(model, q, "foot")[2, 0]
            g.append(z)
            lbg.append(foot.height)
            ubg.append(foot.height if foot.kind == "equal" else np.inf)
        x = ca.vertcat(q, t) if self.epi else q
        opts = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.max_iter": 300,
                "ipopt.tol": 1e-10, "ipopt.bound_relax_factor": 0.0, "ipopt.acceptable_tol": 1e-7}
        self.S = ca.nlpsol("posture", "ipopt", {"x": x, "f": f, "g": ca.vertcat(*g) if g else ca.SX(0, 1)}, opts)
        self.lbg, self.ubg = np.array(lbg, float), np.array(ubg, float)
        self.n = n

    def solve(self, q0, lb, ub, t0=None):
        x0, lbx, ubx = q0, lb, ub
        if self.epi:
            x0 = np.append(q0, t0)
            lbx = np.append(lb, -np.inf)
            ubx = np.append(ub, np.inf)
        r = self.S(x0=x0, lbx=lbx, ubx=ubx, lbg=self.lbg, ubg=self.ubg)
        st = self.S.stats()
        x = np.asarray(r["x"]).ravel()
        f = x[self.n] if self.epi else float(r["f"])
        return np.clip(x[: self.n], lb, ub), f, st["return_status"], bool(st["success"])


def _constraint_ok(model, q, lb, ub, foot, tol=1e-6) -> bool:
    if np.any(q < lb - tol) or np.any(q > ub + tol):
        return False
    if foot is not None:
        z = float(foot_height(model, q)[0])
        if z < foot.height - tol or (foot.kind == "equal" and abs(z - foot.height) > tol):
            return False
    return True


def optimise(model: LegModel, quantity: str, conditions: Conditions = Conditions(), *,
             foot: FootConstraint | None = None, fixed: dict[str, float] | None = None, seeds=None,
             n_random: int = 6, random_seed: int = 0, dedup_tol_deg: float = 0.5,
             worst: WorstOptions = WorstOptions(), max_exchange: int = 12, eps: float = 1e-4
             ) -> OptimisationResult:
    """Local minima of ``quantity`` over postures, with IPOPT from several seeds.

    Joint limits bound ``q``; ``fixed`` (joint -> rad) pins joints; ``foot`` adds the foot-height constraint.
    Seeds: ``seeds`` (n x S, e.g. :meth:`SweepResult.best`) then ``n_random`` uniform postures in
    :func:`search_box`.
    Smooth objectives are squared norms (``|D|^2``, ``|tau|^2``, ``|F|^2``, ``|M|^2``); ``holding_ratio`` is
    ``min t`` with ``-t <= tau_i / limit_i <= t``. ``worst_drag`` is a min-max, solved by the exchange method:
    ``min t`` s.t. ``|D(q, s u_k)|^2 <= t`` for a set of directions (the coordinate axes and the worst one
    at the seed); after each solve the true worst direction at the solution (:func:`worst_drag`) is added
    until it exceeds ``t`` by no more than ``1e-6`` relative (at most ``max_exchange`` rounds).
    Every converged point that satisfies the constraints (1e-6) is kept; points within ``dedup_tol_deg`` of
    each other (joint-wise, angles of joints with a full-turn range wrapped) are one optimum, represented
    by its best point. The NLP uses the speed smoothing ``eps`` [m/s] (the exact model, ``eps = 0``, has
    NaN second derivatives where a strip's relative velocity vanishes, e.g. on a joint axis); ``value`` is
    re-evaluated with the batched exact model.
    """
    if quantity not in QUANTITIES:
        raise ValueError(f"unknown quantity {quantity!r}; choose one of {', '.join(QUANTITIES)}")
    if quantity == "drag_torque" and conditions.qd_dir is None:
        raise ValueError("drag_torque needs conditions.qd_dir")
    t_start = time.perf_counter()
    n = model.n
    lb, ub = search_box(model)
    names = model.leg.joint_names
    for j, v in (fixed or {}).items():
        lb[names.index(j)] = ub[names.index(j)] = v
    periodic = (ub - lb) >= 2 * math.pi - 1e-9
    rng = np.random.default_rng(random_seed)
    S = [] if seeds is None else list(_as_batch(model, seeds).T)
    S += list((lb.reshape(-1, 1) + rng.random((n, n_random)) * (ub - lb).reshape(-1, 1)).T)
    S = [np.clip(s, lb, ub) for s in S]
    runs = []
    solver = None if quantity == "worst_drag" else _Solver(model, quantity, conditions, foot, eps)
    for s0 in S:
        if quantity == "worst_drag":
            qx, val, status, ok = _solve_worst(model, conditions, foot, worst, s0, lb, ub, max_exchange, eps)
        else:
            t0 = float(evaluate(model, quantity, s0, conditions)["value"][0]) if solver.epi else None
            qx, _f, status, ok = solver.solve(s0, lb, ub, t0)
            val = float(evaluate(model, quantity, qx, conditions, worst)["value"][0])
        ok = ok and _constraint_ok(model, qx, lb, ub, foot)
        runs.append({"seed": s0, "q": qx, "value": val, "status": status, "success": ok})
    optima: list[LocalOptimum] = []
    tol = dedup_tol_deg * DEG
    for r in sorted((r for r in runs if r["success"]), key=lambda r: r["value"]):
        for o in optima:
            if np.all(np.abs(_wrap_diff(r["q"], o.q, periodic)) <= tol):
                o.hits += 1
                break
        else:
            optima.append(LocalOptimum(r["q"], r["value"], float(foot_height(model, r["q"])[0]), 1, r["status"]))
    return OptimisationResult(quantity, optima, runs, time.perf_counter() - t_start)


def _solve_worst(model, c, foot, worst, s0, lb, ub, max_exchange, eps):
    n = model.n
    w0 = worst_drag(model, s0, c.speed_scale, worst)
    dirs = np.concatenate([np.eye(n), w0["u"]], axis=1)
    q, status, ok, val = s0, "", False, float(w0["value"][0])
    t = val**2
    for _ in range(max_exchange):
        solver = _Solver(model, "worst_drag", c, foot, eps, dirs)
        q, t, status, ok = solver.solve(q, lb, ub, t)
        w = worst_drag(model, q, c.speed_scale, worst)
        val = float(w["value"][0])
        if not ok or val**2 <= t * (1 + 2e-6) + 1e-9:
            break
        dirs = np.concatenate([dirs, w["u"]], axis=1)
    return q, val, status, ok


# --------------------------------------------------------------------------------------------------------
# current sweeps
# --------------------------------------------------------------------------------------------------------
@dataclass
class CurrentCase:
    """One current condition. ``direction_deg``: the azimuth (body x-y plane, from +x towards +y) the water
    flows towards, so a current from ahead is 180 deg; ``flow`` [m/s] body frame. ``saving = 1 - best /
    nominal`` (nan when the nominal value is 0)."""

    speed: float
    direction_deg: float
    flow: np.ndarray
    nominal_value: float
    best: LocalOptimum | None
    optima: list[LocalOptimum]
    saving: float
    seconds: float


def current_sweep(model: LegModel, speeds, directions_deg, nominal, quantity: str = "current_force", *,
                  foot: FootConstraint | str | None = "nominal", fixed: dict[str, float] | None = None,
                  gravity=GRAVITY, n_samples: int = 4096, n_best: int = 4, n_random: int = 2,
                  random_seed: int = 0) -> list[CurrentCase]:
    """For each (speed, direction): the best posture for ``quantity`` and its saving against ``nominal``.

    ``foot='nominal'`` keeps the foot at the nominal posture's height (a standing leg), ``None`` frees it.
    Seeds: the nominal posture, the ``n_best`` best of ``n_samples`` random postures (batched; with a foot
    constraint only those within 5 cm of it), and ``n_random`` random ones.
    """
    nominal = np.asarray(nominal, float)
    if foot == "nominal":
        foot = FootConstraint(float(foot_height(model, nominal)[0]), "equal")
    lb, ub = search_box(model)
    names = model.leg.joint_names
    for j, v in (fixed or {}).items():
        lb[names.index(j)] = ub[names.index(j)] = v
    rng = np.random.default_rng(random_seed)
    Q = lb.reshape(-1, 1) + rng.random((model.n, n_samples)) * (ub - lb).reshape(-1, 1)
    if foot is not None:
        z = foot_height(model, Q)
        keep = z >= foot.height - 0.05 if foot.kind == "min" else np.abs(z - foot.height) <= 0.05
        Q = Q[:, keep]
    cases = []
    for v in speeds:
        for d in directions_deg:
            t0 = time.perf_counter()
            c = Conditions(flow=tuple(current_vector(v, d)), gravity=tuple(gravity))
            nom = float(evaluate(model, quantity, nominal, c)["value"][0])
            seeds = [nominal.reshape(-1, 1)]
            if Q.shape[1]:
                vals = evaluate(model, quantity, Q, c)["value"]
                seeds.append(Q[:, np.argsort(vals, kind="stable")[:n_best]])
            res = optimise(model, quantity, c, foot=foot, fixed=fixed, seeds=np.concatenate(seeds, axis=1),
                           n_random=n_random, random_seed=random_seed)
            best = res.optima[0] if res.optima else None
            saving = (1.0 - best.value / nom) if best is not None and nom > 0 else float("nan")
            cases.append(CurrentCase(float(v), float(d), np.array(c.flow), nom, best, res.optima, saving,
                                     time.perf_counter() - t0))
    return cases
