"""Time-parameterization of a joint path with TOPP-RA and the exact underwater torque model (MODEL.md §8-9).

A geometric path ``q(s)``, ``s in [0, 1]``, is a C2 cubic spline (``toppra.SplineInterpolator``) through the
knots at their normalised chord length. Along it ``qd = q' sd`` and ``qdd = q' sdd + q'' sd^2``; with
``u = sdd`` and ``x = sd^2`` the inverse dynamics of eq. (1) is, in still water and for ``sd >= 0``,

    tau(s) = a(s) u + b(s) x + c(s),   a = M q',   b = M q'' + C(q, q') q' + D(q, q'),   c = G(q)   (MODEL.md §8)

exactly, because drag and lift are quadratic in the speed (``D(q, q' sd) = sd^2 D(q, q')``). The three
coefficient arrays come from the one inverse-dynamics function of :class:`~crabster_plan.LegModel` at
``eps = 0`` and zero flow, for all grid points in one batched native call::

    c = ID(q, 0, 0),   a = ID(q, 0, q') - c,   b = ID(q, q', q'') - c

Constraints handed to toppra (its canonical linear form ``a u + b x + c = v``, ``F v <= g``):

==================  ============================================================================================
joint speed         ``toppra.constraint.JointVelocityConstraint``: ``|q'_j| sd <= qd_max_j``
joint acceleration  ``toppra.constraint.JointAccelerationConstraint`` where limits are given
joint torque        :class:`ArrayConstraint`: ``+-tau_j <= tau_max_j``, coefficient arrays precomputed
envelope            ``+-tau_j + stall_j |q'_j| sd / qd_nl_j <= stall_j`` (MODEL.md §9) with ``sd = sqrt(x)``
                    replaced by its tangent at the previous profile's ``x0``: ``sqrt(x) <= (x + x0) / (2 sqrt(x0))``.
                    The tangent lies above the concave root, so the linear row is an inner (safe) approximation;
                    the previous profile satisfies the new row, so the profiles rise monotonically
==================  ============================================================================================

Both torque rows use toppra's *interpolation* discretization: the rows of grid point ``i + 1`` are imposed with
``x_{i+1} = x_i + 2 Delta_i u_i``, so a constant path acceleration on each grid interval satisfies them at both
ends of the interval (the collocation scheme only checks the left end).

**Current.** With a current the drag is not homogeneous in ``sd``. The retiming iterates: the current's excess
torque ``e(s) = D(q, q' sd, flow) - D(q, q' sd, 0) + tau_A(q, q' sd, flow)`` (drag, lift and the added mass of the
relative flow) along the last profile (first: the profile at rest) is
added to ``c`` and the problem re-solved, until the duration changes by less than ``rtol`` (1e-4) relative.
The final trajectory is always checked with the exact model, current included.

**Output.** toppra's default spline parametrizer overshoots the torque limits, and so does its greedy forward
pass, which lowers each next ``x`` by 0.01 % (a jump in the implied ``sdd`` of about ``5e-5 x / Delta``). Here
the solver wrapper toppra's TOPPRA builds (``seidel``) computes the controllable sets with TOPPRA's stage LPs
(its backward reachability pass, looped here); the forward pass is redone on the same stage constraints with
the grid's own kinematics: constant ``sdd = u_i`` on ``[s_i, s_{i+1}]``,
``x_{i+1} = x_i + 2 Delta_i u_i`` exactly and ``t_{i+1} - t_i = 2 Delta_i / (sd_i + sd_{i+1})``. The trajectory
:class:`RetimedTrajectory` evaluates ``q(s(t))`` exactly; it is checked with the exact model on a fine time grid
(both sides of every grid point) and the worst ratios of torque, speed, acceleration and envelope to their
limits are reported. A result with any ratio above ``1 + tol`` has ``valid = False``.

**Prescribed duration.** ``toppra.algorithm.TOPPRAsd`` interpolates between the fastest profile and the slowest;
when the rest state is admissible the slowest is ``x = 0`` and its combination is ``alpha x*``. This module takes
that combination in closed form on the consistent fastest profile: ``(u, x) = alpha (u*, x*)`` with
``alpha = (T* / T)^2`` gives exactly the duration ``T``. Linear rows hold for it when they hold at rest; the
envelope (nonlinear in ``x``) and the current (excess evaluated along the scaled profile) are re-iterated and
checked like the fastest case.

Symbols: ``s`` path position [-], ``sd`` [1/s], ``u = sdd`` [1/s^2], ``x = sd^2`` [1/s^2], ``q' = dq/ds`` [rad],
``tau`` [N m], ``stall`` [N m], ``qd_nl`` no-load speed [rad/s].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import toppra
import toppra.constraint as tc
from toppra.solverwrapper.cy_seidel_solverwrapper import seidelWrapper

from crabster_plan.io.errors import RetimeError
from crabster_plan.model.actuators import actuator_arrays, envelope_ratio
from crabster_plan.model.leg_model import LegModel
from crabster_plan.motion.trajectory import Trajectory

_TINY_A = 1e-12  # |row coefficient of u| below which a row bounds x only (the controllable sets hold it)


# ---- path --------------------------------------------------------------------------------------------------
def joint_path(knots, bc_type: str = "not-a-knot") -> toppra.SplineInterpolator:
    """C2 cubic spline ``q(s)``, ``s in [0, 1]``, through ``knots`` (n x K) [rad|m] at normalised chord length.

    Two knots give the straight line; ``bc_type`` is scipy's boundary condition."""
    Q = np.asarray(knots, float)
    Q = Q.reshape(1, -1) if Q.ndim == 1 else Q
    if Q.shape[1] < 2:
        raise RetimeError(f"a path needs at least two knots, got {Q.shape[1]}")
    if not np.all(np.isfinite(Q)):
        raise RetimeError("the path knots must be finite numbers")
    step = np.linalg.norm(np.diff(Q, axis=1), axis=0)
    if np.any(step <= 1e-12):
        k = int(np.argmax(step <= 1e-12))
        raise RetimeError(f"path knots {k} and {k + 1} coincide; remove the repeated knot")
    s = np.concatenate([[0.0], np.cumsum(step)])
    s /= s[-1]
    s[-1] = 1.0
    return toppra.SplineInterpolator(s, Q.T, bc_type=bc_type)


# ---- coefficients ------------------------------------------------------------------------------------------
def canonical_coefficients(model: LegModel, path, ss, gravity) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Still-water coefficients ``a, b, c`` (each (len(ss), n)) [N m] of ``tau = a u + b x + c`` (MODEL.md §8).

    One batched native call of ``inverse_dynamics`` (``eps = 0``, zero flow) over the 3 x len(ss) states."""
    ss = np.asarray(ss, float)
    N1, n = ss.size, model.n
    q, qs, qss = path(ss).reshape(N1, n).T, path(ss, 1).reshape(N1, n).T, path(ss, 2).reshape(N1, n).T
    z = np.zeros_like(q)
    tau = model.batched("inverse_dynamics")(np.hstack([q, q, q]), np.hstack([z, z, qs]), np.hstack([z, qs, qss]),
                                            np.zeros(3), np.asarray(gravity, float), 0.0)[0]
    c = tau[:, :N1]
    return (tau[:, N1:2 * N1] - c).T, (tau[:, 2 * N1:] - c).T, c.T.copy()


def current_excess(model: LegModel, path, ss, sd, flow) -> np.ndarray:
    """``D(q, q' sd, flow) - D(q, q' sd, 0) + tau_A(q, q' sd, flow)`` (len(ss), n) [N m]: what the current adds to
    the still-water torque (drag and lift, and the added mass of the relative flow, which does not depend on
    ``sdd``)."""
    ss = np.asarray(ss, float)
    N1, n = ss.size, model.n
    q = path(ss).reshape(N1, n).T
    qd = path(ss, 1).reshape(N1, n).T * np.asarray(sd, float)[None, :]
    F = np.zeros((3, 2 * N1))
    F[:, :N1] = np.asarray(flow, float)[:, None]
    D = model.batched("fluid_torque")(np.hstack([q, q]), np.hstack([qd, qd]), F, 0.0)[3]
    A = model.batched("added_flow")(q, qd, np.asarray(flow, float))[0]
    return (D[:, :N1] - D[:, N1:] + A).T


class ArrayConstraint(tc.LinearConstraint):
    """toppra constraint from precomputed rows ``a u + b x + c <= g`` (arrays (N+1, m), ``g`` (m,)).

    The arrays must belong to the gridpoints the algorithm uses; ``F = I`` is identical at every grid point.
    Discretized by interpolation (rows of point i+1 imposed at stage i)."""

    def __init__(self, a, b, c, g) -> None:
        super().__init__()
        self.a, self.b, self.c = (np.ascontiguousarray(v, float) for v in (a, b, c))
        self.g = np.asarray(g, float)
        self.dof = None
        self.identical = True
        self.set_discretization_type(tc.DiscretizationType.Interpolation)
        self._format_string = f"    Precomputed rows: {self.g.size}\n"

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        if len(gridpoints) != self.a.shape[0]:
            raise ValueError(f"rows for {self.a.shape[0]} grid points, the algorithm has {len(gridpoints)}")
        F = np.eye(self.g.size)
        return tc.canlinear_colloc_to_interpolate(self.a, self.b, self.c, F, self.g, None, None,
                                                  np.asarray(gridpoints), identical=True)


# ---- limits ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RetimeLimits:
    """Per joint (n,), ``inf``/NaN where absent: torque [N m], speed [rad/s], acceleration [rad/s^2], envelope
    stall torque [N m] and no-load speed [rad/s]."""

    torque: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    stall: np.ndarray
    no_load: np.ndarray

    @classmethod
    def of(cls, model: LegModel, torque=None, velocity=None, acceleration=None) -> RetimeLimits:
        """The leg's actuator and joint limits, each optionally tightened by a given (n,) vector."""
        act = actuator_arrays(model.leg)
        n = model.n

        def vec(base, extra):
            v = np.where(np.isfinite(base), base, np.inf)
            if extra is not None:
                e = np.broadcast_to(np.asarray(extra, float), (n,))
                if np.any(e <= 0):
                    raise RetimeError(f"limits must be positive, got {e}")
                v = np.minimum(v, e)
            return v

        return cls(torque=vec(act["torque_limit"], torque), velocity=vec(act["velocity_limit"], velocity),
                   acceleration=vec(np.full(n, np.inf), acceleration), stall=act["stall"], no_load=act["no_load"])

    @property
    def has_envelope(self) -> bool:
        return bool(np.any(np.isfinite(self.stall) & np.isfinite(self.no_load)))


def torque_rows(a, b, c, lim: RetimeLimits, x_lin=None, qs=None):
    """Rows ``A u + B x + C <= g`` for ``|tau| <= tau_max`` and, with a linearisation profile ``x_lin``
    ((N+1,) [1/s^2]) and the path tangents ``qs`` ((N+1, n)), the tangent-linearised envelope."""
    A, B, C, g = [], [], [], []
    for j in np.where(np.isfinite(lim.torque))[0]:
        for sign in (1.0, -1.0):
            A.append(sign * a[:, j])
            B.append(sign * b[:, j])
            C.append(sign * c[:, j])
            g.append(lim.torque[j])
    if x_lin is not None:
        x0 = np.maximum(np.asarray(x_lin, float), 1e-9 * max(1.0, float(np.max(x_lin))))
        r0 = np.sqrt(x0)
        for j in np.where(np.isfinite(lim.stall) & np.isfinite(lim.no_load))[0]:
            k = lim.stall[j] * np.abs(qs[:, j]) / lim.no_load[j]  # envelope slope per unit sd
            for sign in (1.0, -1.0):
                A.append(sign * a[:, j])
                B.append(sign * b[:, j] + k / (2 * r0))
                C.append(sign * c[:, j] + k * r0 / 2)
                g.append(lim.stall[j])
    if not A:
        return None
    return np.array(A).T, np.array(B).T, np.array(C).T, np.array(g)


# ---- the solver --------------------------------------------------------------------------------------------
def _stage_rows(params, N1: int):
    """All stage constraints of toppra's solver wrapper as rows ``A u + B x + C <= G`` ((N+1, M) arrays)."""
    A, B, C, G = [], [], [], []
    for a, b, c, F, g, _ub, _xb in params:
        if a is None:
            continue
        if F.ndim == 2:  # identical at every grid point (einsum: no BLAS threads for these small products)
            A.append(np.einsum("km,im->ik", F, a))
            B.append(np.einsum("km,im->ik", F, b))
            C.append(np.einsum("km,im->ik", F, c))
            G.append(np.broadcast_to(g, (N1, g.size)))
        else:
            A.append(np.einsum("ikm,im->ik", F, a))
            B.append(np.einsum("ikm,im->ik", F, b))
            C.append(np.einsum("ikm,im->ik", F, c))
            G.append(g)
    if not A:
        return np.zeros((N1, 0)), np.zeros((N1, 0)), np.zeros((N1, 0)), np.zeros((N1, 0))
    return np.hstack(A), np.hstack(B), np.hstack(C), np.hstack(G)


def _controllable_sets(solver, rows, params, N1: int) -> np.ndarray:
    """toppra's backward reachability pass (``ReachabilityAlgorithm.compute_controllable_sets(0, 0)``) on its
    seidel solver, the same two stage LPs per grid point, without its per-stage Python overhead. The lower LP is
    skipped where its answer is known: when ``K_{i+1}`` reaches down to rest and the rest state ``u = x = 0``
    satisfies every row of stage ``i`` (then the lowest controllable ``x`` is 0, the value toppra clips to).
    A stage that cannot be computed is NaN and ends the pass (the rows below it stay 0, as in toppra)."""
    A, B, C, G = rows
    rest = np.all(C <= G, axis=1)
    for _a, _b, _c, _F, _g, ub, xb in params:
        if ub is not None:
            rest &= (ub[:, 0] <= 0.0) & (ub[:, 1] >= 0.0)
        if xb is not None:
            rest &= (xb[:, 0] <= 0.0) & (xb[:, 1] >= 0.0)
    rest = rest.tolist()
    solve = solver.solve_stagewise_optim
    g_up, g_lo = np.array([1e-9, -1.0]), np.array([-1e-9, 1.0])
    K = np.zeros((N1, 2))
    lo_next = hi_next = 0.0
    nan = float("nan")
    for i in range(N1 - 2, -1, -1):
        hi = solve(i, None, g_up, nan, nan, lo_next, hi_next)[1]
        lo = 0.0 if lo_next == 0.0 and rest[i] else solve(i, None, g_lo, nan, nan, lo_next, hi_next)[1]
        if hi != hi or lo != lo:  # NaN
            K[i] = nan
            return K
        lo_next = lo if lo > 0.0 else 0.0
        hi_next = hi
        K[i, 0], K[i, 1] = lo_next, hi_next
    return K


def _forward_pass(rows, K: np.ndarray, deltas: np.ndarray, solver=None) -> tuple[np.ndarray, np.ndarray]:
    """Greedy fastest profile inside the controllable sets ``K``: at each stage the largest ``u`` that satisfies
    the stage rows (both interval ends) and keeps ``x_{i+1} = x_i + 2 Delta_i u`` in ``K_{i+1}``.

    With toppra's seidel ``solver`` (holding the same stage rows) each stage is first its 1-D LP at ``x = x_i``
    (no trimming of ``x_{i+1}``, unlike toppra's own forward pass); where that LP reports infeasibility (round-off
    at the edge of ``K_{i+1}``), and without a solver, the stage is solved here from the rows, accepting a
    violation of up to 1e-9 relative."""
    A, B, C, G = rows
    N = deltas.size
    pos, neg = A > _TINY_A, A < -_TINY_A
    safe = np.where(pos | neg, A, 1.0)
    alpha, beta = (G - C) / safe, B / safe  # row r: u <= alpha - beta x (A > 0) or u >= alpha - beta x (A < 0)
    hi_a, hi_b = np.where(pos, alpha, np.inf)[:N], np.where(pos, beta, 0.0)[:N]
    lo_a, lo_b = np.where(neg, alpha, -np.inf)[:N], np.where(neg, beta, 0.0)[:N]
    two_d = (2 * deltas).tolist()
    k_lo, k_hi = K[:, 0].tolist(), K[:, 1].tolist()
    solve = solver.solve_stagewise_optim if solver is not None else None
    g_fwd = np.array([-1.0, 0.0])  # maximise u
    x = [0.0] * (N + 1)
    u = [0.0] * N
    xi = 0.0
    for i in range(N):
        ui = solve(i, None, g_fwd, xi, xi, k_lo[i + 1], k_hi[i + 1])[0] if solve is not None else float("nan")
        if ui != ui:  # NaN: no solver, or its LP is infeasible by round-off
            hi = min((hi_a[i] - hi_b[i] * xi).min(initial=np.inf), (k_hi[i + 1] - xi) / two_d[i])
            lo = max((lo_a[i] - lo_b[i] * xi).max(initial=-np.inf), (k_lo[i + 1] - xi) / two_d[i])
            ui = hi if hi >= lo or lo - hi > 1e-9 * max(1.0, abs(hi)) else lo
        ui = max(ui, -xi / two_d[i])
        u[i] = ui
        xi = max(xi + two_d[i] * ui, 0.0)
        x[i + 1] = xi
    x[N] = max(min(x[N], k_hi[N]), 0.0)
    return np.array(x), np.array(u)


def _duration(x: np.ndarray, deltas: np.ndarray) -> float:
    sd = np.sqrt(x)
    den = sd[1:] + sd[:-1]
    if np.any(den <= 0):
        return np.inf
    return float(np.sum(2 * deltas / den))


def _diagnose(model: LegModel, ss, q, c, lim: RetimeLimits, index: int | None) -> RetimeError:
    """The clearest reason why no motion along the path exists."""
    names = model.leg.joint_names
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.isfinite(lim.torque)[None, :], np.abs(c) / lim.torque[None, :], 0.0)
    if np.max(ratio) > 1:
        i, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
        bad = np.where(np.max(ratio, axis=1) > 1)[0]
        span = f"s in [{ss[bad[0]]:.3f}, {ss[bad[-1]]:.3f}]" if bad.size > 1 else f"s = {ss[i]:.3f}"
        qdeg = ", ".join(f"{v:.1f}" for v in np.degrees(q[i]))
        return RetimeError(
            f"joint {names[j]} cannot hold the path at s = {ss[i]:.3f} (q = [{qdeg}] deg): the static torque "
            f"{c[i, j]:.1f} N m (gravity, buoyancy, current) exceeds its limit {lim.torque[j]:.1f} N m "
            f"(the holding torque is exceeded on {span}; the path runs over s in [0, 1])")
    where = f" at s = {ss[index]:.3f} (grid point {index} of {ss.size - 1})" if index is not None else ""
    j = int(np.argmax(ratio[index])) if index is not None else int(np.argmax(np.max(ratio, axis=0)))
    return RetimeError(f"the path cannot be followed: no admissible path speed{where}; the most loaded joint "
                       f"there is {names[j]} at {ratio[index if index is not None else 0, j]:.2f} x its torque "
                       "limit at rest")


@dataclass(frozen=True, eq=False)
class RetimedTrajectory(Trajectory):
    """A time-parameterized path: ``q(s(t))`` with constant ``sdd`` on each grid interval, exact between knots.

    ``t`` are the grid times; ``qdd`` at a knot is the value on its right (the interval it starts). Use
    :meth:`sample` / :meth:`resample` (inherited) for any other times."""

    path: object = None
    s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sd: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sdd: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (N,) per interval

    def sample_at(self, k: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``q, qd, qdd`` at time ``tau`` [s] after the start of grid interval ``k`` (arrays of one shape)."""
        u = self.sdd[k]
        sd = np.maximum(self.sd[k] + u * tau, 0.0)
        s = np.clip(self.s[k] + self.sd[k] * tau + 0.5 * u * tau * tau, self.s[k], self.s[k + 1])
        n = len(self.joint_names)
        q = self.path(s).reshape(-1, n).T
        qs = self.path(s, 1).reshape(-1, n).T
        qss = self.path(s, 2).reshape(-1, n).T
        return q, qs * sd, qs * u + qss * sd * sd

    def sample(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.clip(np.atleast_1d(np.asarray(times, float)), self.t[0], self.t[-1])
        k = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.t.size - 2)
        return self.sample_at(k, t - self.t[k])

    def plain(self) -> Trajectory:
        """The knots as a plain :class:`~crabster_plan.motion.trajectory.Trajectory` (quintic Hermite in between: use
        :meth:`resample` at the controller rate instead when exporting)."""
        return Trajectory(self.t, self.q, self.qd, self.qdd, self.joint_names)


@dataclass(frozen=True)
class RetimeResult:
    """The retimed trajectory and its check with the exact model (SI units; ratios worst per joint, (n,)).

    ``valid`` is False when a ratio exceeds ``1 + tol`` (the envelope counts only when enforced)."""

    valid: bool
    reasons: tuple[str, ...]
    trajectory: RetimedTrajectory
    duration: float  # [s]
    minimum_duration: float  # [s] the fastest admissible motion on this grid
    s: np.ndarray  # (N+1,) grid
    sd: np.ndarray  # (N+1,) [1/s]
    sdd: np.ndarray  # (N,) [1/s^2], constant on each interval
    torque_ratio: np.ndarray
    speed_ratio: np.ndarray
    acceleration_ratio: np.ndarray
    envelope_ratio: np.ndarray
    iterations: int
    durations: tuple[float, ...]  # duration after each solve (convergence of the current / envelope iteration)
    check: dict  # the fine check grid: t, q, qd, qdd, tau (n x K)
    coefficients: tuple[np.ndarray, np.ndarray, np.ndarray]  # still-water a, b, c (N+1, n)
    excess: np.ndarray  # (N+1, n) current's excess torque used in the last solve [N m]
    refinements: int = 0  # re-solves with limits tightened by the check's ratios
    torque_margin: np.ndarray = field(default_factory=lambda: np.zeros(0))  # applied / nominal torque limit (n,)
    fastest_sd: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (N+1,) time-optimal path speed [1/s]
    controllable_sd: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (N+1,) upper bound that can still stop
    limits: RetimeLimits | None = None  # the limits the check judged against (actuators, tightened)

    def summary(self) -> dict:
        def worst(r):
            return None if np.all(np.isnan(r)) else float(np.nanmax(r))

        return {"valid": self.valid, "reasons": list(self.reasons), "duration_s": self.duration,
                "minimum_duration_s": self.minimum_duration, "gridpoints": int(self.s.size),
                "iterations": self.iterations, "refinements": self.refinements,
                "worst_torque_ratio": worst(self.torque_ratio), "worst_speed_ratio": worst(self.speed_ratio),
                "worst_acceleration_ratio": worst(self.acceleration_ratio),
                "worst_envelope_ratio": worst(self.envelope_ratio)}


def _solve(path, ss, stage_constraints, rows, index_hint):
    cons = list(stage_constraints)
    if rows is not None:
        cons.append(ArrayConstraint(*rows))
    # the solver wrapper toppra.algorithm.TOPPRA(cons, path, ss, solver_wrapper="seidel") builds, built directly
    solver = seidelWrapper(cons, path, ss, solve_lp1d=True)
    stage = _stage_rows(solver.params, ss.size)
    K = _controllable_sets(solver, stage, solver.params, ss.size)
    bad = np.where(np.isnan(K).any(axis=1))[0]
    if bad.size or K[0, 0] > 1e-9:
        raise index_hint(int(bad[-1]) if bad.size else 0)
    x, u = _forward_pass(stage, K, np.diff(ss), solver)
    return x, u, K


def _iterate(model, path, ss, q, qs, coef, stage, lim, flow, gravity, duration, use_env, rtol, max_iterations,
             excess, x_lin):
    """Solve, re-evaluating the current's excess and re-linearising the envelope, until the duration settles."""
    a, b, c = coef
    deltas = np.diff(ss)
    has_flow = bool(np.any(flow != 0))
    durations: list[float] = []
    it = 0
    for it in range(1, max_iterations + 1):  # noqa: B007 (the count is reported)
        c_tot = c + excess
        rows = torque_rows(a, b, c_tot, lim, x_lin if use_env else None, qs)

        def failure(index, c_tot=c_tot):
            return _diagnose(model, ss, q, c_tot, lim, index)

        x_fast, u_fast, K = _solve(path, ss, stage, rows, failure)
        T_fast = _duration(x_fast, deltas)
        if not np.isfinite(T_fast):
            raise failure(int(np.argmin(x_fast[1:-1])) + 1)
        if duration is None:
            x, u, T = x_fast, u_fast, T_fast
        else:
            if duration < T_fast * (1 - 1e-9):
                raise RetimeError(f"the prescribed duration {duration:g} s is shorter than the fastest admissible "
                                  f"motion along the path, {T_fast:.6g} s")
            alpha = (T_fast / duration) ** 2
            x, u, T = alpha * x_fast, alpha * u_fast, float(duration)
        durations.append(T_fast)
        settled = len(durations) > 1 and abs(durations[-1] - durations[-2]) <= rtol * durations[-1]
        linearised = not use_env or x_lin is not None
        if (not has_flow and not use_env) or (settled and linearised):
            break
        if use_env:
            x_lin = x_fast
        if has_flow:
            excess = current_excess(model, path, ss, np.sqrt(x), flow)
    converged = len(durations) == 1 and not has_flow and not use_env or (
        len(durations) > 1 and abs(durations[-1] - durations[-2]) <= rtol * durations[-1])
    return x, u, T, T_fast, it, durations, excess, x_lin, converged, x_fast, K


def retime(model: LegModel, path_knots_q, flow=(0.0, 0.0, 0.0), gravity=(0.0, 0.0, -9.80665), *,
           duration: float | None = None, gridpoints: int = 1000, torque_limits=None, velocity_limits=None,
           acceleration_limits=None, envelope: bool = True, tol: float = 1e-3, rtol: float = 1e-4,
           max_iterations: int = 30, refine: int = 3, check_samples: int = 4, bc_type: str = "not-a-knot"
           ) -> RetimeResult:
    """Fastest (or ``duration`` [s]) rest-to-rest motion along the spline through ``path_knots_q`` (n x K).

    ``flow`` [m/s] and ``gravity`` [m/s^2] in the body frame (as for ``inverse_dynamics``); ``gridpoints`` is
    the number of grid intervals N; limits default to the leg's (``Joint.torque_limit``, ``velocity_limit``),
    optional vectors tighten them, ``acceleration_limits`` [rad/s^2] add a constraint. ``envelope`` enforces the
    actuators' torque-speed line. The iteration (current and envelope) stops when the duration changes by less
    than ``rtol`` relative. The final check samples ``check_samples`` interior points per grid interval and both
    ends; a ratio above ``1 + tol`` there (between grid points the constraints are not imposed) tightens that
    joint's limit by the ratio and solves again, at most ``refine`` times. Raises :class:`RetimeError` when no
    motion exists."""
    if gridpoints < 2:
        raise RetimeError(f"need at least 2 grid intervals, got {gridpoints}")
    if duration is not None and not duration > 0:
        raise RetimeError(f"the duration must be positive, got {duration!r}")
    path = joint_path(path_knots_q, bc_type)
    if path.dof != model.n:
        raise RetimeError(f"the path has {path.dof} joints, the leg {model.leg.name} has {model.n}")
    lim0 = RetimeLimits.of(model, torque_limits, velocity_limits, acceleration_limits)
    flow = np.asarray(flow, float)
    gravity = np.asarray(gravity, float)
    ss = np.linspace(0.0, 1.0, gridpoints + 1)
    N1, n = ss.size, model.n
    q = path(ss).reshape(N1, n)
    qs = path(ss, 1).reshape(N1, n)
    coef = canonical_coefficients(model, path, ss, gravity)
    use_env = envelope and lim0.has_envelope
    has_flow = bool(np.any(flow != 0))
    excess = current_excess(model, path, ss, np.zeros(N1), flow) if has_flow else np.zeros((N1, n))
    x_lin = None
    lim = lim0
    names = model.leg.joint_names
    total_iterations = 0
    all_durations: list[float] = []
    for attempt in range(refine + 1):
        stage = [tc.JointVelocityConstraint(np.where(np.isfinite(lim.velocity), lim.velocity, 1e8))]
        if np.any(np.isfinite(lim.acceleration)):
            stage.append(tc.JointAccelerationConstraint(np.where(np.isfinite(lim.acceleration), lim.acceleration,
                                                                 1e12)))
        x, u, T, T_fast, its, durations, excess, x_lin, converged, x_fast, K = _iterate(
            model, path, ss, q, qs, coef, stage, lim, flow, gravity, duration, use_env, rtol, max_iterations,
            excess, x_lin)
        total_iterations += its
        all_durations += durations
        traj, check, ratios = _check(model, path, ss, q, x, u, lim0, flow, gravity, check_samples, coef)
        torque_ratio, speed_ratio, acc_ratio, env_ratio = ratios
        reasons = []
        checks = [("torque", torque_ratio), ("speed", speed_ratio), ("acceleration", acc_ratio)]
        if use_env:
            checks.append(("torque-speed envelope", env_ratio))
        for label, r in checks:
            for j in np.where(np.nan_to_num(r, nan=0.0) > 1 + tol)[0]:
                reasons.append(f"{label} of {names[j]} reaches {r[j]:.4f} x its limit")
        if not converged:
            reasons.append(f"the current/envelope iteration did not settle to {rtol:g} in {max_iterations} solves")
        if not reasons or attempt == refine:
            break

        def tighten(base, r, applied):
            over = np.nan_to_num(r, nan=0.0) > 1 + tol
            return np.where(over, applied / (np.where(over, r, 1.0) * (1 + 0.1 * tol)), applied)

        lim = RetimeLimits(torque=tighten(lim0.torque, torque_ratio, lim.torque),
                           velocity=tighten(lim0.velocity, speed_ratio, lim.velocity),
                           acceleration=tighten(lim0.acceleration, acc_ratio, lim.acceleration),
                           stall=tighten(lim0.stall, env_ratio if use_env else np.full(n, np.nan), lim.stall),
                           no_load=lim.no_load)
    with np.errstate(divide="ignore", invalid="ignore"):
        margin = np.where(np.isfinite(lim0.torque), lim.torque / lim0.torque, 1.0)
    return RetimeResult(valid=not reasons, reasons=tuple(reasons), trajectory=traj, duration=float(T),
                        minimum_duration=float(T_fast), s=ss, sd=np.sqrt(x), sdd=u, torque_ratio=torque_ratio,
                        speed_ratio=speed_ratio, acceleration_ratio=acc_ratio, envelope_ratio=env_ratio,
                        iterations=total_iterations, durations=tuple(all_durations), check=check,
                        coefficients=coef, excess=excess, refinements=attempt, torque_margin=margin,
                        fastest_sd=np.sqrt(np.maximum(x_fast, 0.0)), controllable_sd=np.sqrt(np.maximum(K[:, 1], 0.0)),
                        limits=lim0)


def _check(model, path, ss, q, x, u, lim: RetimeLimits, flow, gravity, check_samples: int, coef=None):
    """The trajectory on the grid and its exact-model check on a fine time grid (both ends of each interval).

    ``coef``: the still-water coefficients ``a, b, c`` at ``ss`` (with ``gravity``); in still water they give the
    exact torques at the interval ends, so only the interior samples are evaluated natively."""
    N1, n = ss.size, model.n
    deltas = np.diff(ss)
    sd = np.sqrt(x)
    t = np.concatenate([[0.0], np.cumsum(2 * deltas / (sd[1:] + sd[:-1]))])
    qs_g = path(ss, 1).reshape(N1, n).T
    qss_g = path(ss, 2).reshape(N1, n).T
    u_right = np.append(u, u[-1])
    traj = RetimedTrajectory(t=t, q=q.T.copy(), qd=qs_g * sd, qdd=qs_g * u_right + qss_g * x,
                             joint_names=model.leg.joint_names, path=path, s=ss, sd=sd, sdd=u)
    m = max(1, check_samples) + 1
    frac = np.linspace(0.0, 1.0, m + 1)
    k = np.repeat(np.arange(N1 - 1), m + 1)
    tau_t = (np.diff(t)[:, None] * frac[None, :]).ravel()
    qf, qdf, qddf = traj.sample_at(k, tau_t)
    if coef is None or np.any(np.asarray(flow) != 0):
        tau = model.batched("inverse_dynamics")(qf, qdf, qddf, flow, gravity, 0.0)[0]
    else:
        # Still water: at the two ends of each interval the exact model is the canonical form at its grid point
        # (MODEL.md §8, exact for sd >= 0), evaluated with the sampled path speed; only the interior samples
        # need the native call.
        a, b, c = coef
        tau = np.empty_like(qf)
        blocks = tau.reshape(n, N1 - 1, m + 1)
        inner = np.zeros((N1 - 1, m + 1), bool)
        inner[:, 1:-1] = True
        inner = inner.ravel()
        blocks[:, :, 1:-1] = model.batched("inverse_dynamics")(
            qf[:, inner], qdf[:, inner], qddf[:, inner], flow, gravity, 0.0)[0].reshape(n, N1 - 1, m - 1)
        sd_end = np.maximum(sd[:-1] + u * np.diff(t), 0.0)  # the sampled speed at the right end (= sd[1:])
        blocks[:, :, 0] = (a[:-1] * u[:, None] + b[:-1] * x[:-1, None] + c[:-1]).T
        blocks[:, :, -1] = (a[1:] * u[:, None] + b[1:] * (sd_end * sd_end)[:, None] + c[1:]).T
    with np.errstate(divide="ignore", invalid="ignore"):
        torque_ratio = np.where(np.isfinite(lim.torque), np.max(np.abs(tau), axis=1) / lim.torque, np.nan)
        speed_ratio = np.where(np.isfinite(lim.velocity), np.max(np.abs(qdf), axis=1) / lim.velocity, np.nan)
        acc_ratio = np.where(np.isfinite(lim.acceleration), np.max(np.abs(qddf), axis=1) / lim.acceleration,
                             np.nan)
    env = envelope_ratio(model.leg, tau, qdf)
    env_ratio = np.array([np.nan if np.all(np.isnan(r)) else float(np.nanmax(r)) for r in env])
    check = {"t": t[k] + tau_t, "q": qf, "qd": qdf, "qdd": qddf, "tau": tau}
    return traj, check, (torque_ratio, speed_ratio, acc_ratio, env_ratio)
