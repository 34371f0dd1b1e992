"""The NLP core of every collocation problem kind: point-major variables, one per-point stage with compiled
derivatives, block-diagonal assembly, IPOPT, solve-or-raise.

A problem kind (a *client*: :mod:`crabster_plan.plan.transcription`, :mod:`crabster_plan.stroke.transcription`)
provides

- a **stage** ``stage(w, par) -> y, l[, c]`` (:class:`PointStage`): at one collocation point, in the scaled
  variables ``w`` (nw) and the numeric parameters ``par``, the constraint candidates ``y`` (ny), the
  objective integrand ``l`` and, optionally, integrands ``c`` (nc) whose period means enter budget rows;
- the **variable layout** of ``w`` and the **horizon** (:class:`Horizon`, a fixed or free duration / period);
- its **linear rows** (:class:`Rows`): defects, mid-step bounds, couplings, periodicity, anything linear in the
  variables (bilinear with a free ``T``), built on :class:`Variables` ``W`` and ``T``;
- the **point rows** (:class:`PointRows`): which entries (row of ``y``, point) are constraints, with bounds;
- optionally the **mean rows** (:class:`MeanRows`): ``A <c>`` with bounds, ``<c> = sum_k omega_k c_k``;
- the box bounds and the initial guess of ``x``, and its result object (a :class:`SolverOutcome`).

:class:`CollocationNLP` assembles from these the NLP ``x = [w_0; ...; w_{P-1}; z_T]`` (``T = z_T T0`` when free),

    min  f = T sum_k omega_k l_k + w_T T     (objective="integral": an integral over the horizon)
    or   f = sum_k omega_k l_k               (objective="mean": a mean over one period)
    s.t. lo <= [linear rows; selected y_k; A <c>] <= hi,    lbx <= x <= ubx

with ``omega`` the scheme's quadrature weights on a unit horizon, and the exact derivatives IPOPT needs from
the compiled per-point functions: the gradient, the Jacobian (block-diagonal over the points, picked by a
selection matrix) and the Lagrangian's Hessian (block-diagonal over the points, plus the ``z_T`` row and column
from the bilinear rows and the objective), each per-point block mapped over the points on
:func:`~crabster_plan.model.compiled.thread_count` threads.
The same NLP on the symbolic stage (``nlp_automatic``) is CasADi's own-derivative reference.

Symbols: ``P`` points, ``nw`` variables per point, ``W`` (nw x P) the scaled variables, ``T`` [s].
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TypeVar

import casadi as ca
import numpy as np

from crabster_plan.io.atomic import check_ipopt_interrupt, watch_interrupts
from crabster_plan.io.errors import SolveError
from crabster_plan.model.compiled import compile_library_by_source, source_key, thread_count
from crabster_plan.model.quintic import quintic_basis
from crabster_plan.ocp.collocation import Scheme
from crabster_plan.ocp.ipopt import ipopt_options

BIG = 1e20  # IPOPT's infinity in bounds
TOL = 1e-6  # violation that a failure message reports


# ---- the per-point stage ------------------------------------------------------------------------------------
def stage_derivatives(stage: ca.Function, label: str | None = None) -> list[ca.Function]:
    """Compiled ``[stage, grad_l(w, par), jac_y(w, par), (jac_c(w, par),) hess]`` in one disk-cached library:
    ``hess(w, par, mu, c)`` the upper triangle of ``d2(mu.y + c l)/dw2`` for a stage ``(y, l)``,
    ``hess(w, par, mu, cl, nu)`` that of ``d2(mu.y + cl l + nu.c)/dw2`` for a stage ``(y, l, c)``. The Hessian is
    a long straight-line function: built at -O0 first (seconds), upgraded to -O1 (4x faster, tens of seconds of
    gcc) in the background for later runs (:func:`~crabster_plan.model.compiled.compile_library`). The names
    (``_jac`` for ``(y, l)``, ``_jy``/``_jc`` for ``(y, l, c)``) are those of the libraries already on disk."""
    # a warm cache loads them by the stage's own graph, without building the derivatives' (the Hessian's is
    # the biggest graph of a run)
    skey = source_key("stage derivatives", stage.serialize())
    return compile_library_by_source(skey, lambda: _derivative_functions(stage), optimize="-O0", upgrade="-O1",
                                     label=label or f"the NLP's per-point functions {stage.name()}"
                                     )[:stage.n_out() + 2]


def _derivative_functions(stage: ca.Function) -> list[ca.Function]:
    w, par = ca.SX.sym("w", stage.size1_in(0)), ca.SX.sym("par", stage.size1_in(1))
    out = stage(w, par)
    y, l = out[0], out[1]
    if len(out) == 2:
        mu, c = ca.SX.sym("mu", y.shape[0]), ca.SX.sym("c")
        name = stage.name()
        grad = ca.Function(f"{name}_grad", [w, par], [ca.gradient(l, w)], ["w", "par"], ["grad_l"])
        jac = ca.Function(f"{name}_jac", [w, par], [ca.jacobian(y, w)], ["w", "par"], ["jac_y"])
        H, _ = ca.hessian(ca.dot(mu, y) + c * l, w)
        hess = ca.Function(f"{name}_hess", [w, par, mu, c], [ca.triu(H)], ["w", "par", "mu", "c"], ["hess"])
        fs = [stage, grad, jac, hess]
    else:
        cc = out[2]
        mu, cl, nu = ca.SX.sym("mu", y.shape[0]), ca.SX.sym("cl"), ca.SX.sym("nu", cc.shape[0])
        name = stage.name()
        grad = ca.Function(f"{name}_grad", [w, par], [ca.gradient(l, w)], ["w", "par"], ["grad_l"])
        jy = ca.Function(f"{name}_jy", [w, par], [ca.jacobian(y, w)], ["w", "par"], ["jac_y"])
        jc = ca.Function(f"{name}_jc", [w, par], [ca.jacobian(cc, w)], ["w", "par"], ["jac_c"])
        H, _ = ca.hessian(ca.dot(mu, y) + cl * l + ca.dot(nu, cc), w)
        hess = ca.Function(f"{name}_hess", [w, par, mu, cl, nu], [ca.triu(H)], ["w", "par", "mu", "cl", "nu"],
                           ["hess"])
        fs = [stage, grad, jy, jc, hess]
    # jac_<stage> lets CasADi differentiate the compiled stage where it still wants to (nlp_grad, once per solve)
    return [*fs, stage.jacobian()]


class PointStage:
    """One per-point function ``stage(w, par) -> y, l[, c]`` (symbolic, ``fn``) with its compiled version and
    compiled derivatives (:func:`stage_derivatives`): ``compiled``, ``grad``, ``jac_y``, ``jac_c`` (None without
    ``c``), ``hess``."""

    def __init__(self, fn: ca.Function, label: str | None = None) -> None:
        self.fn = fn
        self.nw, self.ny = fn.size1_in(0), fn.size1_out(0)
        self.nc = fn.size1_out(2) if fn.n_out() > 2 else 0
        compiled = stage_derivatives(fn, label)
        self.compiled, self.grad, self.jac_y = compiled[:3]
        self.jac_c = compiled[3] if fn.n_out() > 2 else None
        self.hess = compiled[-1]

    @property
    def has_means(self) -> bool:
        return self.fn.n_out() > 2


@dataclass(frozen=True)
class Part:
    """One term of a :class:`CompositeStage`: the stage ``stage`` evaluated on the entries ``w_index`` (strictly
    increasing) of a point's variables with its own numeric parameters ``par``."""

    stage: PointStage
    w_index: tuple[int, ...]
    par: tuple[float, ...]


class CompositeStage:
    """A per-point stage that is a sum of parts, each on a subset of the point's variables (a robot's legs and
    its body): ``y = [y_1; ...; y_S]``, ``l = sum_s l_s``, ``c = [c_1; ...; c_S]``, so that the Hessian is
    ``sum_s E_s H_s E_s^T`` (``E_s`` the selection of part s's variables).

    Parts built on one :class:`PointStage` (legs of one leg file, their base poses in ``par``) share its compiled
    library: a six-legged robot compiles two leg stages instead of one Hessian of all six legs, which for the
    CR6000 is a quarter of the code (gcc's time grows faster than the code). It offers what
    :class:`CollocationNLP` uses of a :class:`PointStage` (``nw``, ``ny``, ``nc``, ``fn``, ``compiled``,
    ``grad``, ``jac_y``, ``jac_c``, ``hess``), as MX functions of ``(w, par)`` whose ``par`` is the parts'
    parameters concatenated (:attr:`par`).

    ``shared`` rows: the last ``shared`` entries of every part's ``y`` are its contributions to rows that are
    sums over the parts (a body's equation of motion, to which each leg adds its force), so that
    ``y = [y_1'; ...; y_S'; sum_s y_s'']`` (``'`` a part's own rows, ``''`` its shared ones); each part's Hessian
    then takes the shared rows' multipliers with its own."""

    def __init__(self, nw: int, parts: list[Part], name: str = "composite", shared: int = 0) -> None:
        self.parts = parts
        self.nw = nw
        self.shared = shared
        if any(p.stage.ny < shared for p in parts):
            raise ValueError(f"every part of a composite stage with {shared} shared rows must have them")
        means = {p.stage.has_means for p in parts}
        if len(means) != 1:
            raise ValueError("either every part of a composite stage has integrands c or none has")
        self._means = means.pop()
        for p in parts:
            idx = np.asarray(p.w_index)
            if idx.size != p.stage.nw or np.any(np.diff(idx) <= 0) or idx.min() < 0 or idx.max() >= nw:
                raise ValueError(f"part {p.stage.fn.name()}: w_index must be {p.stage.nw} increasing entries of "
                                 f"0..{nw - 1}")
        self.ny = sum(p.stage.ny - shared for p in parts) + shared
        self.nc = sum(p.stage.nc for p in parts)
        self.par = np.concatenate([np.asarray(p.par, float) for p in parts])
        self.name = name
        self.fn = self._stage("fn")
        self.compiled = self._stage("compiled")
        self.grad, self.jac_y, self.jac_c, self.hess = self._derivatives()

    @property
    def has_means(self) -> bool:
        return self._means

    def _split(self, w, par):
        """Per part: its variables, its parameters, and the selection ``E_s`` (nw x nw_s)."""
        out, o = [], 0
        for p in self.parts:
            n = len(p.par)
            E = ca.DM(ca.Sparsity.triplet(self.nw, len(p.w_index), list(p.w_index), list(range(len(p.w_index)))),
                      1.0)
            out.append((w[list(p.w_index)], par[o:o + n], E))
            o += n
        return out

    def _stage(self, which: str) -> ca.Function:
        # the symbolic stage of SX parts is one SX function (the parts inlined), as a client would write the
        # whole: CasADi's own derivatives of it (``nlp_automatic``, the benchmarks' reference) are then those of
        # one expression graph, not of MX calls through the parts
        sym = ca.SX if which == "fn" and all(p.stage.fn.is_a("SXFunction") for p in self.parts) else ca.MX
        w, par = sym.sym("w", self.nw), sym.sym("par", self.par.size)
        ys, ls, cs, k = [], [], [], self.shared
        summed = sym(k, 1)
        for p, (ws, ps, _E) in zip(self.parts, self._split(w, par), strict=True):
            out = getattr(p.stage, which)(ws, ps)
            own = p.stage.ny - k
            # 2-D slices: a 1 x 1 output sliced as a vector gives 1 x 0
            if own:  # a part may have only shared rows
                ys.append(out[0][:own, 0])
            summed = summed + out[0][own:, 0]
            ls.append(out[1])
            if self._means:
                cs.append(out[2])
        outs = [ca.vertcat(*ys, summed), sum(ls[1:], ls[0])] + ([ca.vertcat(*cs)] if self._means else [])
        names = ["y", "l", "c"][:len(outs)]
        return ca.Function(f"{self.name}_{which}", [w, par], outs, ["w", "par"], names)

    def _derivatives(self):
        w, par = ca.MX.sym("w", self.nw), ca.MX.sym("par", self.par.size)
        mu, cl = ca.MX.sym("mu", self.ny), ca.MX.sym("cl")
        nu = ca.MX.sym("nu", self.nc)
        grad, jy, jc, hess = ca.MX(self.nw, 1), [], [], ca.MX(self.nw, self.nw)
        k = self.shared
        mu_shared, j_shared = mu[self.ny - k:, 0], ca.MX(k, self.nw)
        oy = oc = 0
        for p, (ws, ps, E) in zip(self.parts, self._split(w, par), strict=True):
            st = p.stage
            own = st.ny - k
            grad = grad + ca.mtimes(E, st.grad(ws, ps))
            J = ca.mtimes(st.jac_y(ws, ps), E.T)
            if own:
                jy.append(J[:own, :])
            j_shared = j_shared + J[own:, :]
            mus = ca.vertcat(mu[oy:oy + own, 0], mu_shared)
            if self._means:
                jc.append(ca.mtimes(st.jac_c(ws, ps), E.T))
                Hs = st.hess(ws, ps, mus, cl, nu[oc:oc + st.nc])
            else:
                Hs = st.hess(ws, ps, mus, cl)
            hess = hess + ca.mtimes(ca.mtimes(E, Hs), E.T)
            oy, oc = oy + own, oc + st.nc
        fg = ca.Function(f"{self.name}_grad", [w, par], [grad], ["w", "par"], ["grad_l"])
        fj = ca.Function(f"{self.name}_jy", [w, par], [ca.vertcat(*jy, j_shared)], ["w", "par"], ["jac_y"])
        fc = ca.Function(f"{self.name}_jc", [w, par], [ca.vertcat(*jc)], ["w", "par"], ["jac_c"]) \
            if self._means else None
        hin = [w, par, mu, cl] + ([nu] if self._means else [])
        fh = ca.Function(f"{self.name}_hess", hin, [hess], ["w", "par", "mu", "c"] + (["nu"] if self._means else []),
                         ["hess"])
        return fg, fj, fc, fh


class ParameterSlots:
    """Named slices of a stage's numeric parameter vector: :meth:`add` them in order (or give ``spec``, pairs of
    name and length), :meth:`get` a slice of a symbolic vector, :meth:`pack` the numbers."""

    def __init__(self, spec=()) -> None:
        self.slots: dict[str, tuple[int, int]] = {}
        self.size = 0
        for name, n in spec:
            self.add(name, n)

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


# ---- horizon and variables ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Horizon:
    """The duration (a plan) or period (a stroke) ``T`` [s]: ``fixed``, or free within ``bounds``; ``name``
    says which in messages. A free ``T`` is the variable ``z_T = T / T0``, ``T0`` the bounds' geometric mean."""

    fixed: float | None
    bounds: tuple[float, float] | None = None
    name: str = "duration"

    @property
    def free(self) -> bool:
        return self.fixed is None

    @property
    def T0(self) -> float:
        return self.fixed if self.fixed is not None else math.sqrt(self.bounds[0] * self.bounds[1])


class Variables:
    """Point-major scaled variables ``x = [w_0; ...; w_{P-1}; z_T]``: ``W`` (nw x P, MX), ``T`` [s] (MX with a
    free horizon, else a float), so the Lagrangian's Hessian is block-diagonal over the points."""

    def __init__(self, nw: int, P: int, horizon: Horizon) -> None:
        self.nw, self.P, self.horizon = nw, P, horizon
        self.free, self.T0 = horizon.free, horizon.T0
        self.x = ca.MX.sym("x", nw * P + (1 if self.free else 0))
        self.W = ca.reshape(self.x[:nw * P], nw, P)
        self.T = self.x[nw * P] * self.T0 if self.free else self.T0

    def box(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``lbx, ubx`` from the scaled per-point bounds (nw x P) and the horizon's bounds."""
        lx, ux = [np.asarray(lo, float).ravel(order="F")], [np.asarray(hi, float).ravel(order="F")]
        if self.free:
            lx.append([self.horizon.bounds[0] / self.T0])
            ux.append([self.horizon.bounds[1] / self.T0])
        return np.concatenate(lx), np.concatenate(ux)

    def pack(self, W: np.ndarray, zT: float = 1.0) -> np.ndarray:
        """A point of x from the scaled per-point values (nw x P)."""
        x = [np.asarray(W, float).ravel(order="F")]
        if self.free:
            x.append([zT])
        return np.concatenate(x)

    def unpack(self, x: np.ndarray) -> np.ndarray:
        """The scaled per-point values (nw x P) of a point of x."""
        return np.asarray(x)[:self.nw * self.P].reshape(self.nw, self.P, order="F")

    def period(self, x: np.ndarray) -> float:
        """T [s] at a point of x."""
        return float(x[-1]) * self.T0 if self.free else self.T0


# ---- rows ---------------------------------------------------------------------------------------------------
class Rows:
    """Labelled groups of constraint rows that are expressions of the variables, with bounds (linear rows)."""

    def __init__(self) -> None:
        self.exprs: list = []
        self.lo: list[np.ndarray] = []
        self.hi: list[np.ndarray] = []
        self.labels: list[tuple[str, int]] = []

    def add(self, label: str, expr, lo=0.0, hi=0.0) -> None:
        """Rows ``lo <= vec(expr) <= hi`` (bounds scalar or per row)."""
        n = expr.numel()
        self.exprs.append(ca.vec(expr))
        self.labels.append((label, n))
        self.lo.append(np.broadcast_to(np.asarray(lo, float), (n,)))
        self.hi.append(np.broadcast_to(np.asarray(hi, float), (n,)))

    @property
    def expr(self):
        return ca.vertcat(*self.exprs) if self.exprs else ca.MX(0, 1)

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return (np.concatenate(self.lo) if self.lo else np.zeros(0),
                np.concatenate(self.hi) if self.hi else np.zeros(0))


class PointRows:
    """Entries (row of ``y``, point) of the per-point outputs that are constraints, with bounds and labelled
    groups; ``binding`` names a group in failure messages when it sits at a bound (within ``atol``)."""

    def __init__(self, ny: int) -> None:
        self.ny = ny
        self.picks: list[int] = []
        self.lo: list[float] = []
        self.hi: list[float] = []
        self.labels: list[tuple[str, int]] = []
        self.binding: dict[str, tuple[str, float]] = {}

    def add(self, label: str, rows, points, lo, hi, binding: str | None = None, atol: float = TOL) -> None:
        """Rows ``rows`` of ``y`` at ``points``; ``lo``, ``hi`` scalars or indexed by the row of ``y``."""
        cnt = 0
        for pt in points:
            for r in rows:
                self.picks.append(pt * self.ny + r)
                self.lo.append(lo[r] if np.ndim(lo) else lo)
                self.hi.append(hi[r] if np.ndim(hi) else hi)
                cnt += 1
        self.labels.append((label, cnt))
        if binding is not None:
            self.binding[label] = (binding, atol)

    @property
    def size(self) -> int:
        return len(self.picks)


class MeanRows:
    """Rows ``A <c>`` of the period means of the stage's ``c`` with bounds (budgets, targets); one label each."""

    def __init__(self, nc: int) -> None:
        self.nc = nc
        self.rows: list[np.ndarray] = []
        self.lo: list[float] = []
        self.hi: list[float] = []
        self.labels: list[str] = []
        self.binding: dict[str, tuple[str, float]] = {}

    def add(self, label: str, coef: dict, lo: float, hi: float, binding: str | None = None) -> None:
        """The row ``sum_i coef[i] <c_i>`` within ``[lo, hi]``."""
        r = np.zeros(self.nc)
        for i, v in coef.items():
            r[i] = v
        self.rows.append(r)
        self.lo.append(lo)
        self.hi.append(hi)
        self.labels.append(label)
        if binding is not None:
            self.binding[label] = (binding, TOL)

    @property
    def A(self) -> np.ndarray:
        return np.array(self.rows).reshape(len(self.rows), self.nc)


@dataclass(frozen=True)
class Solved:
    """IPOPT's answer: the last iterate ``x``, its ``stats`` and the wall time [s]."""

    x: np.ndarray
    stats: dict
    solve_time: float

    @property
    def success(self) -> bool:
        return bool(self.stats["success"])

    @property
    def status(self) -> str:
        return self.stats["return_status"]

    @property
    def iterations(self) -> int:
        return int(self.stats.get("iter_count", -1))

    @property
    def summary(self) -> dict:
        return {k: self.stats[k] for k in ("return_status", "iter_count", "success") if k in self.stats}


_Record = TypeVar("_Record", bound="SolverOutcome")


@dataclass(frozen=True, kw_only=True)
class SolverOutcome:
    """What the solver made of a problem, as every client's solution record carries it (the records derive from
    this, so their readers keep ``sol.status``, ``sol.iterations``, ...): IPOPT's ``status``, ``success`` and
    ``iterations``, the NLP's ``objective`` at the solution, ``max_defect`` the largest residual of the client's
    equality rows (the scheme's defects, and its couplings and periodicity; scaled), ``build_time`` [s] of the
    transcription, ``solve_time`` [s] of the IPOPT call, ``stats`` IPOPT's summary (:attr:`Solved.summary`).
    Keyword-only, so a record's own fields keep their order and need no defaults."""

    status: str
    success: bool
    iterations: int
    objective: float
    max_defect: float
    build_time: float
    solve_time: float
    stats: dict = field(default_factory=dict)

    @classmethod
    def from_solved(cls: type[_Record], solved: Solved, build_time: float, objective: float, defects: np.ndarray,
                    **record) -> _Record:
        """The record ``cls(**record)`` with its solver fields from ``solved``, the transcription's
        ``build_time`` [s], the ``objective`` and the equality rows' residuals ``defects`` at ``solved.x``."""
        return cls(status=solved.status, success=solved.success, iterations=solved.iterations, objective=objective,
                   max_defect=float(np.max(np.abs(defects))) if defects.size else 0.0,
                   build_time=build_time, solve_time=solved.solve_time, stats=solved.summary, **record)


# ---- the assembler ------------------------------------------------------------------------------------------
class CollocationNLP:
    """The NLP of one problem from its stage, variables, parameters and rows (module docstring): ``nlp`` (for
    IPOPT with ``derivatives``), ``nlp_automatic`` (the same on the symbolic stage), ``lbg``, ``ubg``, the
    expressions ``f``, ``g``, ``Y`` (ny x P), ``L`` (1 x P), ``means`` (nc x 1) and :meth:`solve`."""

    def __init__(self, stage: PointStage, var: Variables, par: np.ndarray, weights: np.ndarray, linear: Rows,
                 points: PointRows, means: MeanRows | None = None, objective: str = "integral",
                 time_weight: float = 0.0) -> None:
        if objective not in ("integral", "mean"):
            raise ValueError(f"unknown objective {objective!r}; expected integral or mean")
        if means is not None and not stage.has_means:
            raise ValueError("mean rows need a stage with integrands c")
        self.stage, self.var, self.linear_rows, self.point_rows, self.mean_rows = stage, var, linear, points, means
        x, W, T, P, nw = var.x, var.W, var.T, var.P, var.nw
        integral = objective == "integral"
        self.par = np.asarray(par, float)
        parm = ca.repmat(ca.DM(self.par), 1, P)
        omega = ca.DM(weights)  # P x 1, unit horizon
        linear_g = linear.expr
        nl = linear_g.shape[0]
        ny = stage.ny
        sel = np.array(points.picks, dtype=int)
        nsel = sel.size
        S = ca.DM(ca.Sparsity.triplet(ny * P, nsel, sel.tolist(), list(range(nsel))), 1.0)
        A = means.A if means is not None else np.zeros((0, stage.nc))
        ni = A.shape[0]

        def objective_constraints(fn):
            out = fn.map(P)(W, parm)
            Y, Lrow = out[0], out[1]
            mean_c = ca.mtimes(out[2], omega) if stage.has_means else None
            Lw = ca.mtimes(Lrow, omega)
            f = (T * Lw + time_weight * T) if integral else (Lw + time_weight * T if time_weight else Lw)
            parts = [linear_g, ca.mtimes(S.T, ca.vec(Y))]
            if ni:
                parts.append(ca.mtimes(ca.DM(A), mean_c))
            return f, ca.vertcat(*parts), Y, Lrow, mean_c

        f, g, self.Y, self.L, self.means = objective_constraints(stage.compiled)
        f_ad, g_ad, *_ = objective_constraints(stage.fn)
        self.f, self.g, self.linear = f, g, linear_g
        self.nlp = {"x": x, "f": f, "g": g}
        self.nlp_automatic = {"x": x, "f": f_ad, "g": g_ad}
        llo, lhi = linear.bounds
        self.lbg = np.concatenate([llo, np.array(points.lo, float), np.array(means.lo if ni else [], float)])
        self.ubg = np.concatenate([lhi, np.array(points.hi, float), np.array(means.hi if ni else [], float)])
        self.n_linear, self.n_point, self.n_mean = nl, nsel, ni

        # -- derivatives, assembled from the compiled per-point functions ---------------------------------
        pp = ca.MX.sym("p", 0, 1)
        lam_f = ca.MX.sym("lam_f")
        lam_g = ca.MX.sym("lam_g", g.shape[0])
        Gl = stage.grad.map(P)(W, parm)  # nw x P
        wq = T * omega.T if integral else omega.T  # d f / d l_k
        grad_W = ca.vec(Gl * ca.repmat(wq, nw, 1))
        if var.free:
            dT = var.T0 * (self.L @ omega + time_weight) if integral else (
                ca.MX(1, 1) if not time_weight else ca.MX(var.T0 * time_weight))
            grad = ca.vertcat(grad_W, dT)
        else:
            grad = grad_W
        # IPOPT reads the gradient as a dense vector: a structurally empty entry (the mean objective's period
        # row) is never written and IPOPT used whatever its buffer held, which made the hover stroke's result
        # change from run to run. Densify so that every entry is written.
        grad = ca.densify(grad)
        threads = thread_count()
        Jy = stage.jac_y.map(P, "thread", threads)(W, parm)  # ny x nw P
        J_point = ca.mtimes(S.T, ca.diagcat(*ca.horzsplit(Jy, nw)))
        blocks = [ca.jacobian(linear_g, x), J_point if not var.free else ca.horzcat(J_point, ca.MX(nsel, 1))]
        if ni:
            Jc = stage.jac_c.map(P)(W, parm)  # nc x nw P
            wrep = ca.DM(np.repeat(np.asarray(weights, float), nw)).T
            J_int = ca.mtimes(ca.DM(A), Jc) * ca.repmat(wrep, ni, 1)
            blocks.append(J_int if not var.free else ca.horzcat(J_int, ca.MX(ni, 1)))
        J = ca.vertcat(*blocks)
        MU = ca.reshape(ca.mtimes(S, lam_g[nl:nl + nsel]), ny, P)
        CL = lam_f * T * omega.T if integral else lam_f * omega.T
        hargs = [W, parm, MU, CL]
        if stage.has_means:
            NU = (ca.mtimes(ca.mtimes(ca.DM(A).T, lam_g[nl + nsel:]), omega.T) if ni
                  else ca.MX.zeros(stage.nc, P))
            hargs.append(NU)
        Hb = stage.hess.map(P, "thread", threads)(*hargs)  # nw x nw P (upper triangles)
        H = ca.diagcat(*ca.horzsplit(Hb, nw))
        if var.free:
            # the horizon's couplings: the bilinear rows (h = T / N) and, for an integral, T sum(omega l)
            # (upper triangle: column z_T; z_T is an element of x, not a symbol: differentiate with respect to x
            # and pick its row)
            gx = ca.gradient(ca.dot(lam_g[:nl], linear_g), x)
            Hz = ca.jacobian(gx[nw * P], x)
            cross = lam_f * var.T0 * grad_W / T + Hz[:, :nw * P].T if integral else Hz[:, :nw * P].T
            H = ca.vertcat(ca.horzcat(H, cross), ca.horzcat(ca.MX(1, nw * P), Hz[:, nw * P]))
        self.derivatives = {
            "grad_f": ca.Function("grad_f", [x, pp], [f, grad], ["x", "p"], ["f", "grad_f_x"]),
            "jac_g": ca.Function("jac_g", [x, pp], [g, J], ["x", "p"], ["g", "jac_g_x"]),
            "hess_lag": ca.Function("hess_lag", [x, pp, lam_f, lam_g], [ca.triu(H)],
                                    ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"]),
        }
        self._g_fn: ca.Function | None = None

    @property
    def x(self):
        return self.var.x

    # -- solve ------------------------------------------------------------------------------------------------
    def solve(self, x0: np.ndarray, lbx: np.ndarray, ubx: np.ndarray, ipopt: dict, label: str,
              verbose: bool = False, progress: bool = True, derivatives: str = "compiled",
              name: str = "nlp") -> Solved:
        """IPOPT from ``x0`` (options of :func:`~crabster_plan.ocp.ipopt.ipopt_options`, ``ipopt`` on top);
        ``derivatives="compiled"`` uses the assembled derivatives, ``"automatic"`` CasADi's own on the
        symbolic stage. Returns the last iterate whether or not IPOPT succeeded (see :meth:`raise_on_failure`)."""
        opts, cb = ipopt_options(ipopt, label, self.x.shape[0], self.lbg.size, verbose, progress)
        if derivatives == "compiled":
            opts.update(self.derivatives)
            nlp = self.nlp
        elif derivatives == "automatic":
            nlp = self.nlp_automatic
        else:
            raise ValueError(f"unknown derivatives {derivatives!r}; expected compiled or automatic")
        solver = ca.nlpsol(name, "ipopt", nlp, opts)
        t0 = time.perf_counter()
        try:
            with watch_interrupts():
                res = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=self.lbg, ubg=self.ubg)
        finally:
            if cb is not None and sys.stderr.isatty():
                sys.stderr.write("\n")
        stats = solver.stats()
        check_ipopt_interrupt(stats)  # Ctrl-C inside IPOPT comes back as a status, not as an exception
        return Solved(np.asarray(res["x"]).ravel(), stats, time.perf_counter() - t0)

    def constraints(self, x: np.ndarray) -> np.ndarray:
        """``g(x)``, numeric."""
        if self._g_fn is None:
            self._g_fn = ca.Function("g", [self.x], [self.g])
        return np.asarray(self._g_fn(x)).ravel()

    def groups(self):
        """``(label, slice of g)`` for every labelled group of rows, in the order of ``g``."""
        i0 = 0
        for label, size in (*self.linear_rows.labels, *self.point_rows.labels,
                            *((lb, 1) for lb in (self.mean_rows.labels if self.n_mean else ()))):
            yield label, slice(i0, i0 + size)
            i0 += size

    def binding(self, x: np.ndarray, notes: dict[str, Callable] | None = None, extra: list[str] = ()
                ) -> list[str]:
        """The groups of rows violated (by more than :data:`TOL`) or, for those named ``binding``, at a bound at
        ``x``; ``notes[label](g_segment)`` replaces the rule for a group with the client's own words; then
        ``extra`` (the client's notes on its box bounds) and a free horizon at its upper bound."""
        g = self.constraints(x)
        viol = np.maximum(self.lbg - g, 0) + np.maximum(g - self.ubg, 0)
        named = {**self.point_rows.binding, **(self.mean_rows.binding if self.mean_rows is not None else {})}
        parts = []
        for label, seg in self.groups():
            if notes and label in notes:
                parts += notes[label](g[seg])
                continue
            v, gg, lo, hi = viol[seg], g[seg], self.lbg[seg], self.ubg[seg]
            if v.size and np.max(v) > TOL:
                parts.append(f"{label} (violated by up to {np.max(v):.3g})")
            elif v.size and label in named:
                word, atol = named[label]
                if np.any((gg <= lo + atol) | (gg >= hi - atol)):
                    parts.append(word)
        parts += list(extra)
        if self.var.free:
            lo, hi = self.var.horizon.bounds
            if abs(self.var.period(x) - hi) < 1e-6 * hi:
                parts.append(f"maximum {self.var.horizon.name} {hi:g} s")
        return parts

    def raise_on_failure(self, solved: Solved, file: str, result, explain: Callable[[np.ndarray], list[str]]
                         ) -> None:
        """Raise :class:`SolveError` (IPOPT's status, ``explain(x)`` the binding constraints at the last iterate,
        ``result`` that iterate as the client's solution) unless IPOPT succeeded."""
        if solved.success:
            return
        parts = explain(solved.x)
        binding = "; ".join(parts) if parts else "no single constraint stands out"
        raise SolveError(f"{file}: IPOPT returned {solved.status} after {solved.stats.get('iter_count', '?')} "
                         f"iterations; binding or violated: {binding}", solved.status, result)


# ---- linear rows every collocation client uses ----------------------------------------------------------------
def chain_defects(Xp, Xdp, scale, scheme: Scheme, N: int, h):
    """The scheme's defects of ``x -> xdot`` (``Xp``, ``Xdp`` physical, rows x P), scaled by ``scale`` (rows)."""
    Am, Bm = (ca.DM(ca.sparsify(ca.DM(M))) for M in scheme.defect_matrices(N))
    return (ca.mtimes(Xp, Am) - h * ca.mtimes(Xdp, Bm)) / ca.repmat(scale, 1, Am.shape[1])


def midstep_rate(Qr, Vr, Ar, scheme: Scheme, N: int, T):
    """The exported quintic interpolant's rate at the middle of each point-to-point step,
    ``1.875 dq/dt - 0.4375 (qd0 + qd1) + dt/32 (qdd1 - qdd0)``: linear in the variables (rows x P-1)."""
    dt = ca.repmat(ca.DM(np.diff(scheme.times(N, 1.0))).T * T, Qr.shape[0], 1)
    return (1.875 * (Qr[:, 1:] - Qr[:, :-1]) / dt - 0.4375 * (Vr[:, 1:] + Vr[:, :-1])
            + dt / 32 * (Ar[:, 1:] - Ar[:, :-1]))


def add_midstep_limits(rows: Rows, name: str, Qp, Vp, Ap, lower: np.ndarray, upper: np.ndarray,
                       velocity: np.ndarray, v_s: np.ndarray, scheme: Scheme, N: int, T,
                       fractions: tuple[float, ...] = (0.5,)) -> None:
    """Joint speed and position limits between the points, on the exported quintic interpolant: its rate (scaled
    by ``v_s``) at the middle of every point-to-point step (:func:`midstep_rate`), its value at the ``fractions``
    of every step (the middle: :func:`midstep_value`; others: :func:`step_samples`). ``Qp, Vp, Ap`` physical
    (n x P), ``velocity`` the speed bounds (n,), ``lower, upper`` the position limits (±inf: none), labels ``speed
    between points <name>`` and ``joint limits between points <name>``. The rows are linear in the variables.

    The speed stays at the middle: with the rate bounded at the quarters too, a gait's re-plan in a stronger
    current (wave, 0.55 m/s) ran into near-singular KKT systems that MUMPS factorised ever more slowly (delayed
    pivots, its workspace doubled; 58 iterations in 10 min against 100 in 47 s with the positions alone), and the
    speed was never the limit the fine grid found broken between the points."""
    P = Qp.shape[1]
    rws = [i for i in range(len(velocity)) if np.isfinite(velocity[i])]
    if rws:
        vmid = midstep_rate(Qp[rws, :], Vp[rws, :], Ap[rws, :], scheme, N, T)
        bound = np.repeat((velocity[rws] / v_s[rws])[:, None], P - 1, axis=1).ravel(order="F")
        rows.add(f"speed between points {name}", vmid / ca.repmat(ca.DM(v_s[rws]), 1, P - 1), -bound, bound)
    qws = [i for i in range(len(lower)) if np.isfinite(lower[i]) or np.isfinite(upper[i])]
    if qws:
        vals = [midstep_value(Qp[qws, :], Vp[qws, :], Ap[qws, :], scheme, N, T) if th == 0.5
                else step_samples(Qp[qws, :], Vp[qws, :], Ap[qws, :], scheme, N, T, th)[0] for th in fractions]
        m = len(fractions)
        lo = np.repeat(np.where(np.isfinite(lower[qws]), lower[qws], -BIG)[:, None], m * (P - 1), axis=1)
        hi = np.repeat(np.where(np.isfinite(upper[qws]), upper[qws], BIG)[:, None], m * (P - 1), axis=1)
        rows.add(f"joint limits between points {name}", ca.horzcat(*vals), lo.ravel(order="F"), hi.ravel(order="F"))


def verified_fractions(scheme: Scheme, N: int, samples_per_interval: int) -> tuple[float, ...]:
    """The fractions in (0, 1) of the point-to-point steps at which a verification grid of
    ``samples_per_interval`` uniform samples per interval falls (the union over the steps): where
    :func:`add_midstep_limits` bounds the interpolant so that the verified grid holds the limits by
    construction, not by luck. Hermite-Simpson with 8 samples per interval: 1/4, 1/2, 3/4."""
    pts = scheme.times(N, 1.0)
    fine = np.linspace(0.0, 1.0, N * samples_per_interval + 1)
    out = set()
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        inside = fine[(fine > a + 1e-12) & (fine < b - 1e-12)]
        out.update(round(float(x), 9) for x in (inside - a) / (b - a))
    return tuple(sorted(out)) or (0.5,)


def step_samples(Qr, Vr, Ar, scheme: Scheme, N: int, T, theta: float):
    """The exported quintic interpolant's value and rate at the fraction ``theta`` in (0, 1) of each
    point-to-point step (:func:`~crabster_plan.model.quintic.quintic_basis`): two (rows x P-1), linear in the
    variables. At ``theta = 1/2`` they are :func:`midstep_value` and :func:`midstep_rate`."""
    dt = ca.repmat(ca.DM(np.diff(scheme.times(N, 1.0))).T * T, Qr.shape[0], 1)
    H, dH, _ = quintic_basis(float(theta))
    ends = (Qr[:, :-1], Vr[:, :-1] * dt, Ar[:, :-1] * dt * dt, Qr[:, 1:], Vr[:, 1:] * dt, Ar[:, 1:] * dt * dt)
    value = sum(c * b for c, b in zip(ends, H, strict=True) if b != 0.0)
    rate = sum(c * b for c, b in zip(ends, dH, strict=True) if b != 0.0) / dt
    return value, rate


def midstep_value(Qr, Vr, Ar, scheme: Scheme, N: int, T):
    """The quintic interpolant at the middle of each step,
    ``(q0 + q1)/2 + 5 dt/32 (qd0 - qd1) + dt^2/64 (qdd0 + qdd1)`` (rows x P-1)."""
    dt = ca.repmat(ca.DM(np.diff(scheme.times(N, 1.0))).T * T, Qr.shape[0], 1)
    return ((Qr[:, 1:] + Qr[:, :-1]) / 2 + 5 * dt / 32 * (Vr[:, :-1] - Vr[:, 1:])
            + dt * dt / 64 * (Ar[:, :-1] + Ar[:, 1:]))
