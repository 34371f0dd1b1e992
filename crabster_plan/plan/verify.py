"""Verification of a planned trajectory against the exact model (``eps = 0``, the recommended quadrature).

Three checks, whatever produced the trajectory:

1. **limits on a fine time grid**: the trajectory's interpolant is sampled between the knots and
   ``tau = inverse_dynamics(q, qd, qdd)`` evaluated there; the worst ratios of torque, speed and joint range
   to their bounds, the torque-speed envelope of the actuators (reported), and the seabed clearance;
2. **re-simulation from every knot**: the exact forward dynamics, started from the plan's state at each
   collocation point and driven for ``drift_horizon`` seconds by the exact-model torques at the plan's points
   (piecewise linear, RK4); the largest drift from the plan at the end of each window. A whole-horizon
   open-loop simulation is reported too, but not judged: the legs amplify a perturbation about e-fold every
   0.2 s (measured), so after a few seconds it measures that amplification, not the plan;
3. **collocation defects** of the solver's solution (when there is one).

A trajectory passes when every enforced ratio is at most ``1 + limit_tol``, the clearance holds to the same
relative tolerance, and the windowed drift is below ``state_drift_tol``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from crabster_plan.io.atomic import raise_if_interrupt
from crabster_plan.io.errors import SimulationError
from crabster_plan.model.actuators import electrical_power, envelope_ratio, motor_current
from crabster_plan.model.hydrodynamics import RECOMMENDED
from crabster_plan.model.leg_model import TERM_OUTPUTS, LegModel
from crabster_plan.model.points import leg_points_body
from crabster_plan.motion.simulate import simulate, step_function
from crabster_plan.motion.trajectory import Trajectory
from crabster_plan.plan.problem import PlanProblem


@dataclass(frozen=True)
class Verification:
    """Figures of a verified trajectory (SI units; ratios are worst over the grid, per joint)."""

    passed: bool
    reasons: tuple[str, ...]
    t: np.ndarray  # fine grid [s]
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    terms: dict  # TERM_OUTPUTS arrays on the grid (n x K) [N m]
    torque_ratio: np.ndarray  # (n,)
    speed_ratio: np.ndarray
    range_ratio: np.ndarray  # > 1 outside the joint limits
    envelope_ratio: np.ndarray  # NaN without actuators (reported, enforced by the retiming work)
    min_clearance: float | None  # [m] lowest leg point minus (seabed + clearance)
    state_drift: float  # [rad] max |q_sim - q| at the end of the restart windows
    rate_drift: float  # [rad/s] the same for qd
    open_loop_drift: float  # [rad] whole-horizon open-loop re-simulation (diagnostic)
    max_defect: float | None
    drag_energy: float  # [J] energy the water takes, exact model
    electrical_energy: float  # [J]
    peak_torque: np.ndarray  # [N m] (n,)
    water_power: np.ndarray = field(default_factory=lambda: np.zeros(0))  # [W] on the grid
    current: np.ndarray | None = None  # [A] (n x K) where the actuators give a torque constant

    def summary(self) -> dict:
        return {"passed": self.passed, "reasons": list(self.reasons),
                "worst_torque_ratio": float(np.nanmax(self.torque_ratio, initial=0)),
                "worst_speed_ratio": float(np.nanmax(self.speed_ratio, initial=0)),
                "worst_range_ratio": float(np.nanmax(self.range_ratio, initial=0)),
                "worst_envelope_ratio": None if np.all(np.isnan(self.envelope_ratio))
                else float(np.nanmax(self.envelope_ratio)),
                "min_clearance_m": self.min_clearance, "state_drift_rad": self.state_drift,
                "rate_drift_rad_s": self.rate_drift, "open_loop_drift_rad": self.open_loop_drift,
                "max_collocation_defect": self.max_defect,
                "drag_energy_J": self.drag_energy, "electrical_energy_J": self.electrical_energy,
                "peak_torque_N_m": self.peak_torque.tolist()}


def _integrate(t: np.ndarray, y: np.ndarray) -> float:
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def _restart_drift(model: LegModel, traj: Trajectory, flow, g, horizon: float, steps: int = 4
                   ) -> tuple[float, float]:
    """Worst drift [rad, rad/s] of the exact dynamics restarted from the plan at each point and driven for
    ``horizon`` [s] by the exact-model torques at the plan's points, piecewise linear. All windows run in
    one batched CasADi call (``mapaccum`` over the window, ``map`` over the starts)."""


    t, K = traj.t, traj.t.size
    tau = model.batched("inverse_dynamics")(traj.q, traj.qd, traj.qdd, flow, g, 0.0)[0]
    L = int(min(K - 1, max(1, round(horizon / np.mean(np.diff(t))))))
    starts = np.arange(0, K - L)
    n = model.n
    P = np.zeros((2 * n + 7, L * starts.size))
    for b, i in enumerate(starts):
        sl = slice(b * L, (b + 1) * L)
        P[:n, sl] = tau[:, i:i + L]
        P[n:2 * n, sl] = tau[:, i + 1:i + L + 1]
        P[2 * n, sl] = np.diff(t[i:i + L + 1])
    P[2 * n + 1:2 * n + 4, :] = np.asarray(flow, float)[:, None]
    P[2 * n + 4:, :] = np.asarray(g, float)[:, None]
    X0 = np.vstack([traj.q[:, starts], traj.qd[:, starts], np.zeros((2, starts.size))])
    step = step_function(model, "rk4", steps)
    window = step.mapaccum("window", L)
    xs, ps = ca.MX.sym("x", X0.shape[0]), ca.MX.sym("p", P.shape[0], L)
    last = ca.Function("last", [xs, ps], [window(xs, ps)[:, -1]])
    try:
        Xe = np.asarray(last.map(starts.size)(X0, P))
    except RuntimeError as exc:
        raise_if_interrupt(exc)  # Ctrl-C inside CasADi: an interrupt, not a failed verification
        raise
    if not np.all(np.isfinite(Xe)):
        raise SimulationError("the restart windows diverged")
    dq = np.abs(Xe[:n] - traj.q[:, starts + L])
    dqd = np.abs(Xe[n:2 * n] - traj.qd[:, starts + L])
    return float(np.max(dq)), float(np.max(dqd))


def verify(problem: PlanProblem, traj: Trajectory, samples: int | None = None, max_defect: float | None = None,
           model: LegModel | None = None, simulate_drift: bool = True, open_loop: bool = True) -> Verification:
    """Check ``traj`` for ``problem`` with the exact model; see the module docstring. ``open_loop`` False skips
    the whole-horizon simulation, which judges nothing (``open_loop_drift`` is then NaN): a caller that does
    not show it saves its cost (the forward swing: 0.6 s of a 1.2 s verification)."""
    model = model or LegModel(problem.robot, problem.leg, RECOMMENDED, water=problem.water)
    per = samples or problem.samples_per_interval
    K = max(2, (traj.t.size - 1) * per + 1)
    t = np.linspace(traj.t[0], traj.t[-1], K)
    t = np.unique(np.concatenate([t, traj.t]))
    q, qd, qdd = traj.sample(t)
    flow = problem.environment.flow
    g = problem.environment.gravity
    out = model.batched("dynamics_terms")(q, qd, qdd, flow, g, 0.0)
    terms = dict(zip(TERM_OUTPUTS, out, strict=True))
    tau = terms["tau"]
    tb, vb = problem.torque_bounds, problem.velocity_bounds
    lower, upper = problem.q_bounds
    with np.errstate(divide="ignore", invalid="ignore"):
        torque_ratio = np.where(np.isfinite(tb), np.max(np.abs(tau), axis=1) / tb, np.nan)
        speed_ratio = np.where(np.isfinite(vb), np.max(np.abs(qd), axis=1) / vb, np.nan)
    bounded = np.isfinite(lower) & np.isfinite(upper)
    lo0, up0 = np.where(bounded, lower, 0.0), np.where(bounded, upper, 0.0)
    half = np.where(bounded, (up0 - lo0) / 2, np.nan)
    mid = (up0 + lo0) / 2
    range_ratio = np.max(np.abs(q - mid[:, None]), axis=1) / half
    env = envelope_ratio(problem.leg, tau, qd)
    env_worst = np.where(np.all(np.isnan(env), axis=1), np.nan, np.nanmax(np.where(np.isnan(env), -np.inf, env),
                                                                          axis=1))
    min_clear = None
    if problem.seabed_z is not None:


        qq = ca.SX.sym("q", model.n)
        zf = ca.Function("z", [qq], [leg_points_body(model, qq, problem.clearance_points)[2, :]])
        z = np.asarray(zf.map(t.size)(q))
        heights = z.reshape(-1, t.size, order="F") if z.ndim == 2 else z
        min_clear = float(np.min(heights) - (problem.seabed_z + problem.clearance))
    water = np.sum(qd * terms["D"], axis=0)
    elec = np.asarray(electrical_power(problem.leg, tau, qd), float)
    reasons = []
    tol = problem.limit_tol
    for label, r in (("torque", torque_ratio), ("speed", speed_ratio), ("joint range", range_ratio)):
        bad = np.where(np.nan_to_num(r, nan=0.0) > 1 + tol)[0]
        for i in bad:
            reasons.append(f"{label} of {problem.leg.joints[i].name} reaches {r[i]:.4f} x its limit")
    if min_clear is not None and min_clear < -tol * max(1.0, abs(problem.seabed_z)):
        reasons.append(f"a leg point comes {-min_clear * 1000:.1f} mm below the seabed clearance")
    drift = rdrift = open_drift = float("nan")
    if simulate_drift:
        try:
            drift, rdrift = _restart_drift(model, traj, flow, g, problem.drift_horizon)
            if open_loop:
                # diagnostic: the whole horizon open loop, torques from the interpolant on a 4x finer grid
                ts = np.unique(np.concatenate([np.linspace(t[0], t[-1], 4 * (t.size - 1) + 1), traj.t]))
                qs_, qds_, qdds_ = traj.sample(ts)
                tau_s = model.batched("inverse_dynamics")(qs_, qds_, qdds_, flow, g, 0.0)[0]
                sim = simulate(model, ts, tau_s, qs_[:, 0], qds_[:, 0], flow=flow, gravity=g, method="rk4",
                               steps=2)
                open_drift = float(np.max(np.abs(sim.q - qs_)))
        except SimulationError as exc:
            reasons.append(f"re-simulation failed: {exc}")
        if np.isfinite(drift) and drift > problem.state_drift_tol:
            reasons.append(f"re-simulated state drifts {np.degrees(drift):.3g} deg from the plan within "
                           f"{problem.drift_horizon:g} s (tolerance {np.degrees(problem.state_drift_tol):.3g} deg)")
    cur = motor_current(problem.leg, tau)
    return Verification(passed=not reasons, reasons=tuple(reasons), t=t, q=q, qd=qd, qdd=qdd, terms=terms,
                        torque_ratio=torque_ratio, speed_ratio=speed_ratio, range_ratio=range_ratio,
                        envelope_ratio=env_worst, min_clearance=min_clear, state_drift=drift, rate_drift=rdrift,
                        open_loop_drift=open_drift,
                        max_defect=max_defect, drag_energy=_integrate(t, water),
                        electrical_energy=_integrate(t, elec), peak_torque=np.max(np.abs(tau), axis=1),
                        water_power=water, current=None if np.all(np.isnan(cur)) else cur)
