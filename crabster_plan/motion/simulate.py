"""Forward simulation of a leg under a joint-torque history (MODEL.md §7): the check for planned motions.

The torque history is piecewise linear between samples. Each sample interval is integrated with one
CasADi integrator, chosen by name (:data:`METHODS`), on the scaled time ``s in [0, 1]`` so a single
integrator object serves intervals of any length. Two quadratures ride along: the actuator work
``int tau . qd dt`` and the work the water takes ``int qd . (D + tau_A) dt`` [J] (drag and lift, and the added
mass of the relative flow, whose share is ``-Delta L2``: zero over a closed path), for energy-balance checks.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from crabster_plan.io.atomic import raise_if_interrupt
from crabster_plan.io.errors import SimulationError
from crabster_plan.model.compiled import cached_by_source, compile_by_source, prefetch, shared
from crabster_plan.model.constants import GRAVITY
from crabster_plan.model.leg_model import LegModel

METHODS = {
    # name: (CasADi plugin, options, description)
    "cvodes": ("cvodes", {}, "SUNDIALS CVODES, variable-order BDF: stiff problems"),
    "rk4": ("rk", {"number_of_finite_elements": 20}, "explicit Runge-Kutta 4, 20 steps per interval: non-stiff"),
    "collocation": ("collocation", {"number_of_finite_elements": 8, "interpolation_order": 4,
                                    "collocation_scheme": "radau"},
                    "implicit Radau IIA collocation, 8 elements of order 4 per interval: stiff"),
}


@dataclass(frozen=True)
class SimulationResult:
    """States at the sample times: ``t`` (K,) [s], ``q``, ``qd`` (n x K), ``tau`` (n x K) [N m], cumulative
    ``work_actuator`` and ``work_water`` (K,) [J]."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    work_actuator: np.ndarray
    work_water: np.ndarray
    method: str


def ode_function(model: LegModel, eps: float = 0.0) -> ca.Function:
    """The simulation's right-hand side in CasADi's integrator signature (``t, x, z, p, u -> ode, ...``) on the
    scaled time ``t = s in [0, 1]``: ``x = [q; qd; W_act; W_water]``, ``p = [tau0; tau1; h; flow; gravity]``,
    ``ode = h [qd; qdd; tau . qd; qd . (D + tau_A)]`` with ``qdd`` from the forward dynamics (eq. (1))."""
    n = model.n
    x = ca.SX.sym("x", 2 * n + 2)
    p = ca.SX.sym("p", 2 * n + 1 + 6)  # tau0, tau1, h, flow, gravity
    s = ca.SX.sym("s")
    tau0, tau1, h = p[:n], p[n:2 * n], p[2 * n]
    flow, g = p[2 * n + 1:2 * n + 4], p[2 * n + 4:2 * n + 7]
    q, qd = x[:n], x[n:2 * n]
    tau = tau0 + s * (tau1 - tau0)
    qdd = model.forward_dynamics(q, qd, tau, flow, g, eps)
    D = model.fluid_torque(q, qd, flow, eps)[3] + model.added_flow(q, qd, flow)
    ode = h * ca.vertcat(qd, qdd, ca.dot(tau, qd), ca.dot(qd, D))
    empty = ca.SX(0, 1)
    name = f"ode_{model.tag}" + (f"_eps{eps:.3e}".replace(".", "p").replace("-", "m").replace("+", "")
                                 if eps else "")
    return ca.Function(name, [s, x, empty, p, empty], [ode, *[empty] * (len(ca.dyn_out()) - 1)], ca.dyn_in(),
                       ca.dyn_out())


def _ode_key(model: LegModel, eps: float) -> str:
    return model.source_key(f"ode eps={eps!r}")


def prefetch_dynamics(model: LegModel, eps: float = 0.0) -> None:
    """Start compiling the compiled right-hand side of the ``rk4`` simulation now, on a spare core
    (:func:`~crabster_plan.model.compiled.prefetch`), unless the cache has it."""
    if not cached_by_source(_ode_key(model, eps)):
        prefetch([shared(ode_function(model, eps))], f"the dynamics of {model.tag}")


def _integrator(model: LegModel, method: str, rtol: float, atol: float, eps: float,
                steps: int | None = None) -> ca.Function:
    plugin, opts, _ = METHODS[method]
    opts = dict(opts)
    if plugin == "cvodes":
        opts.update({"reltol": rtol, "abstol": atol, "max_num_steps": 100000})
    elif steps is not None:
        opts["number_of_finite_elements"] = steps
    if plugin == "rk":
        # the explicit scheme only evaluates the right-hand side: compiled, the verification's re-simulations
        # run natively instead of in CasADi's virtual machine (the same bits, see compiled.CFLAGS)
        # shared: the forward dynamics and the drag power's fluid torque computed once (half the instructions)
        rhs = compile_by_source(_ode_key(model, eps), lambda: shared(ode_function(model, eps)),
                                f"the dynamics of {model.tag}")
    else:
        rhs = ode_function(model, eps)
    return ca.integrator(f"sim_{model.tag}_{method}", plugin, rhs, 0.0, 1.0, opts)


def step_function(model: LegModel, method: str = "rk4", steps: int | None = None, rtol: float = 1e-10,
                  atol: float = 1e-10, eps: float = 0.0) -> ca.Function:
    """``step(x, p) -> x+``: one interval of the simulation, ``x = [q; qd; W_act; W_water]``,
    ``p = [tau0; tau1; h; flow; gravity]``; for building batched checks (``mapaccum``, ``map``)."""
    F = _integrator(model, method, rtol, atol, eps, steps)
    xsym, psym = F.mx_in("x0"), F.mx_in("p")
    return ca.Function("step", [xsym, psym], [F(x0=xsym, p=psym)["xf"]], ["x", "p"], ["xf"])


def simulate(model: LegModel, t, tau, q0, qd0, flow=(0.0, 0.0, 0.0), gravity=GRAVITY, method: str = "cvodes",
             rtol: float = 1e-10, atol: float = 1e-10, eps: float = 0.0, steps: int | None = None
             ) -> SimulationResult:
    """Integrate ``M qdd + C qd + D + G = tau`` from ``(q0, qd0)`` under the torques ``tau`` (n x K) sampled at
    times ``t`` (K,), linear in between. ``flow`` [m/s] and ``gravity`` [m/s^2] in the body frame. ``rtol``,
    ``atol`` apply to ``cvodes``; ``steps`` overrides the fixed steps per interval of ``rk4``/``collocation``."""
    if method not in METHODS:
        raise ValueError(f"unknown simulation method {method!r}; expected one of {', '.join(METHODS)}")
    t = np.asarray(t, float)
    tau = np.asarray(tau, float).reshape(model.n, -1)
    if tau.shape[1] != t.size or t.size < 2 or np.any(np.diff(t) <= 0):
        raise ValueError("need increasing times t (K >= 2) and torques tau of shape (n, K)")
    step = step_function(model, method, steps, rtol, atol, eps)
    n = model.n
    x0 = np.concatenate([np.asarray(q0, float), np.asarray(qd0, float), [0.0, 0.0]])
    extra = np.concatenate([np.asarray(flow, float), np.asarray(gravity, float)])
    K = t.size - 1
    P = np.vstack([tau[:, :-1], tau[:, 1:], np.diff(t)[None, :], np.repeat(extra[:, None], K, axis=1)])
    # all intervals in one call: CasADi loops in C++ instead of one Python call per interval
    try:
        X = np.asarray(step.mapaccum("sim", K)(x0, P))
    except RuntimeError as exc:
        raise_if_interrupt(exc)  # Ctrl-C inside CasADi: an interrupt, not a failed simulation
        raise SimulationError(f"simulation with {method} failed: {str(exc).splitlines()[-1][:200]}") from None
    bad = np.where(~np.all(np.isfinite(X), axis=0))[0]
    if bad.size:
        k = int(bad[0])
        raise SimulationError(f"simulation with {method} diverged in [{t[k]:g}, {t[k + 1]:g}] s")
    xs = [x0, *X.T]
    X = np.array(xs).T
    return SimulationResult(t=t, q=X[:n], qd=X[n:2 * n], tau=tau, work_actuator=X[2 * n],
                            work_water=X[2 * n + 1], method=method)
