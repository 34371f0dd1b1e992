"""The stroke pipeline: solve -> evaluate with the exact model -> verify -> retime -> export -> plots, and the
naive sinusoidal baseline it is compared against.

**Exact evaluation.** A stroke (collocation solution or baseline) is sampled on a uniform grid over one period
and every load is recomputed with the exact model (``eps = 0``, the recommended quadrature) of
:class:`~crabster_plan.model.leg_model.LegModel`: per leg the hydrodynamic force and moment in the body frame
(``force_body``, ``moment_body``: the thrust and lift, MODEL.md §5), the joint torques of eq. (1), the electrical
power (MODEL.md §9). Period means use the trapezoidal rule on the periodic grid (spectrally accurate for a
smooth periodic integrand).

**Free surge.** The body's speed is re-integrated over one period from ``U(0)`` with the exact loads (RK4 on the
evaluation grid): the verification compares it with the collocation's ``U(t)``. The baseline's steady
periodic speed is found by shooting on ``U(0)`` (secant iterations on ``U(T) - U(0)``).

**Baseline** (:func:`baseline_stroke`): per joint a symmetric sinusoid ``c + A sin(2 pi t / T + phi)`` with
the optimised stroke's centre and half range (same amplitude) and the phase of its first harmonic, same period,
same phase coupling between legs; the feathering joints (:func:`feathering_joints`) held at their mean angle.

**Retiming** (:func:`retime_stroke`): a periodic path has no rest state, which TOPP-RA's rest-to-rest problem
needs. Each leg's path is repeated over three periods and retimed (fastest, exact model, torque-speed
envelope, the flow at the mean swimming speed); the middle period, far from the rests at the ends, is the
periodic execution: its duration is the shortest period at which the actuators can drive this stroke path,
and the mismatch of its path speed at both ends is reported. Legs are retimed separately (they share no
actuator); a common stroke period is the longest of the legs'.

**Outputs** (atomic): ``stroke.csv`` / ``stroke.npz`` (``stroke_UNVERIFIED.*`` when verification fails) with
the joints, torques, per-leg force history, body speed and electrical power over one period; ``stroke.ros2.yaml``
/ ``stroke.mcap``: one period of every leg's joints as one ROS 2 ``JointTrajectory`` (joints named
``<leg>__<joint>`` on a robot with several legs, as its URDF export names them:
:func:`~crabster_plan.motion.ros.controller_joint_names`);
``stroke.json``; ``retimed/<leg>/retimed.*``; the ``formats`` asked for (``--format``, default CSV, NPZ and
JSON); figures ``thrust.png``, ``angle_of_attack.png``, ``joints.png``, ``postures.png``.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import casadi as ca
import numpy as np

from crabster_plan.io.atomic import OutputFolder, phase, run_several, write_text_atomic
from crabster_plan.io.drawing import Drawing, import_early
from crabster_plan.io.errors import InputError, RetimeError, SolveError, VerificationError
from crabster_plan.io.frames import ANIMATION_FILES, Frames
from crabster_plan.io.schema import read_record
from crabster_plan.model.actuators import electrical_power
from crabster_plan.model.body import BodyModel, body_point_indices, box_depth
from crabster_plan.model.compiled import version_info
from crabster_plan.model.hydrodynamics import RECOMMENDED
from crabster_plan.model.kinematics import forward_kinematics, link_twists
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.points import feathering_joints, leg_points_body
from crabster_plan.motion.export import (
    DEFAULT_FORMATS,
    csv_text,
    finish_run,
    message_of,
    model_outputs,
    trajectory_files,
    write_trajectory,
)
from crabster_plan.motion.frames import leg_frames, scene
from crabster_plan.motion.ros import JointTrajectoryMessage, controller_joint_names, joined, topic_of
from crabster_plan.motion.trajectory import Trajectory, period_mean
from crabster_plan.ocp.collocation import make_scheme
from crabster_plan.stroke.problem import StrokeProblem, load_stroke_problem
from crabster_plan.stroke.transcription import (
    StrokeModels,
    StrokeSolution,
    StrokeTranscription,
    base_pose,
    body_flow,
    surge_mass,
)


@dataclass(frozen=True)
class StrokeMotion:
    """A periodic motion sampled over one period: ``t`` (K,) [s] from 0 to T; per leg ``q, qd, qdd`` (n x K);
    ``U`` (K,) [m/s] body speed along the thrust direction (prescribed) or body x (surge)."""

    t: np.ndarray
    q: dict
    qd: dict
    qdd: dict
    U: np.ndarray

    @property
    def period(self) -> float:
        return float(self.t[-1] - self.t[0])


def motion_of_solution(sol: StrokeSolution, samples_per_interval: int | None = None) -> StrokeMotion:
    """The collocation solution's quintic-Hermite interpolant (the exported trajectory) on a uniform grid;
    ``U`` by its cubic Hermite interpolant (``U``, ``Ud`` at the points)."""
    p = sol.problem
    spi = samples_per_interval or p.samples_per_interval
    K = p.intervals * spi + 1
    return sample_knots(p, sol.t, sol.q, sol.qd, sol.qdd, sol.U, sol.Ud, np.linspace(0.0, sol.period, K))


def sample_knots(problem: StrokeProblem, tk: np.ndarray, q: dict, qd: dict, qdd: dict, U: np.ndarray,
                 Ud: np.ndarray, times: np.ndarray) -> StrokeMotion:
    """The stroke through the knots ``tk`` (per leg ``q, qd, qdd`` n x P, body speed ``U, Ud``) at ``times``
    [s]: quintic Hermite in the joints (the exported interpolant), cubic Hermite in ``U``."""
    qs, qds, qdds = {}, {}, {}
    for sl in problem.legs:
        tr = Trajectory(tk, q[sl.name], qd[sl.name], qdd[sl.name], sl.leg.joint_names)
        qs[sl.name], qds[sl.name], qdds[sl.name] = tr.sample(times)
    return StrokeMotion(np.asarray(times, float), qs, qds, qdds, _hermite3(tk, U, Ud, times))


def load_stroke_motion(folder: str | Path, problem: StrokeProblem, times: np.ndarray) -> StrokeMotion:
    """The stroke of an output folder of ``crabster-plan stroke`` (its ``stroke.npz``, or ``stroke_UNVERIFIED.npz``)
    at ``times`` [s], from the collocation knots it stores."""
    folder = Path(folder)
    path = next((c for c in (folder / "stroke.npz", folder / "stroke_UNVERIFIED.npz") if c.is_file()),
                folder / "stroke.npz")
    try:
        with np.load(path) as z:
            tk, U, Ud = z["knot_t"], z["knot_U"], z["knot_Ud"]
            q = {sl.name: z[f"knot_q.{sl.name}"] for sl in problem.legs}
            qd = {sl.name: z[f"knot_qd.{sl.name}"] for sl in problem.legs}
            qdd = {sl.name: z[f"knot_qdd.{sl.name}"] for sl in problem.legs}
    except (OSError, KeyError, ValueError) as exc:
        raise InputError(str(path), None, f"expected the stroke NPZ crabster-plan stroke writes for {problem.file} "
                         f"({exc})") from None
    return sample_knots(problem, tk, q, qd, qdd, U, Ud, times)


def stroke_period_of(folder: str | Path) -> float:
    """[s] the period a stroke output folder's ``stroke.json`` records."""
    path = Path(folder) / "stroke.json"
    record = read_record(path, "the stroke.json of crabster-plan stroke")
    try:
        period = float(record["period_s"])
    except (ValueError, KeyError, TypeError) as exc:
        raise InputError(str(path), "period_s", f"expected the stroke.json of crabster-plan stroke ({exc})") from None
    return period


def _hermite3(tk, y, yd, t):
    k = np.clip(np.searchsorted(tk, t, side="right") - 1, 0, tk.size - 2)
    h = tk[k + 1] - tk[k]
    s = (t - tk[k]) / h
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    return h00 * y[k] + h10 * h * yd[k] + h01 * y[k + 1] + h11 * h * yd[k + 1]


# ---- exact evaluation ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StrokeEvaluation:
    """Loads of a stroke with the exact model over one period (SI, body frame). Per leg (dicts): ``force``,
    ``moment`` (3 x K) [N, N m about the body origin], ``tau`` (n x K) [N m], ``power`` (K,) electrical [W],
    ``incidence`` (K,) [rad] of the paddle (0 edge-on, pi/2 broadside; NaN without a flat segment),
    ``height`` (K,) [m] lowest leg point; totals and period means."""

    motion: StrokeMotion
    force: dict
    moment: dict
    tau: dict
    power: dict
    incidence: dict
    height: dict
    total_force: np.ndarray  # 3 x K
    total_power: np.ndarray  # K
    mean_force: np.ndarray  # 3
    mean_power: float  # [W]
    mean_speed: float  # [m/s]
    mean_thrust: float  # [N] along the thrust direction
    peak_torque: dict  # leg -> (n,)
    torque_ratio: dict  # leg -> (n,) peak |tau| / limit
    speed_ratio: dict
    body_force: np.ndarray  # 3 x K body drag [N] (zeros without a body)
    body_clearance: dict = field(default_factory=dict)  # leg -> (K,) [m] least max_i(|p_i| - h_i) of its points

    @property
    def cost_of_transport(self) -> float:
        """[J/m] electrical energy per metre travelled (inf when not swimming)."""
        return self.mean_power / self.mean_speed if self.mean_speed > 1e-9 else math.inf


class ExactModels:
    """The exact canonical models (shared by the legs of one file) and per-leg diagnostics."""

    def __init__(self, problem: StrokeProblem) -> None:
        self.problem = problem
        self.models = StrokeModels(problem, RECOMMENDED)
        self._incidence: dict[str, ca.Function | None] = {}
        self._lowest: dict[str, ca.Function] = {}
        self._body_points: dict[str, ca.Function] = {}

    @cached_property
    def m_eff(self) -> float:
        """[kg] the surge mass of :func:`~crabster_plan.stroke.transcription.surge_mass`."""
        return surge_mass(self.problem)

    @cached_property
    def body_hydro(self) -> ca.Function:
        return BodyModel(self.problem.robot).hydro

    def flow(self, U: np.ndarray) -> np.ndarray:
        """Water velocity relative to the body (3 x K) [m/s, body frame] for body speeds ``U``."""
        p = self.problem
        d = np.array([1.0, 0, 0]) if p.motion == "surge" else np.array(p.direction)
        return p.environment.relative_flow(d[:, None] * np.atleast_1d(U)[None, :])

    def surge_steps(self, steps: int) -> ca.Function:
        """``(U0, h, q_a, qd_a, q_b, qd_b, q_c, qd_c) -> U (1 x steps)``: ``steps`` RK4 steps of the surge speed
        (:func:`integrate_surge`), the legs' states stacked in the file's order at each step's start ``a``, middle
        ``b`` and end ``c`` (one column per step). A ``mapaccum`` of one step over the compiled fluid torques, so
        that a period costs one native call instead of ``16 steps`` Python calls."""
        cache = self.__dict__.setdefault("_surge_steps", {})
        if steps not in cache:
            p = self.problem
            sizes = [sl.leg.dof for sl in p.legs]
            d = ca.DM([1.0, 0, 0] if p.motion == "surge" else list(p.direction))
            U, h = ca.MX.sym("U"), ca.MX.sym("h")
            states = [ca.MX.sym(x, sum(sizes)) for x in ("q_a", "qd_a", "q_b", "qd_b", "q_c", "qd_c")]

            def rate(q: ca.MX, qd: ca.MX, u: ca.MX) -> ca.MX:
                flow = p.environment.relative_flow(d * u)  # as ExactModels.flow
                F, row = 0.0, 0
                for sl, k in zip(p.legs, sizes, strict=True):
                    R, _ = base_pose(sl.leg)
                    fl = self.models.of[sl.name].compiled("fluid_torque")(
                        q[row:row + k], qd[row:row + k], ca.mtimes(ca.DM(R.T), flow), 0.0)
                    F = F + ca.mtimes(ca.DM(R[0:1, :]), fl[4])
                    row += k
                return (F + self.body_hydro(flow, 0.0)[0][0]) / self.m_eff

            a, b, c = states[0:2], states[2:4], states[4:6]
            k1 = rate(*a, U)
            k2 = rate(*b, U + 0.5 * h * k1)
            k3 = rate(*b, U + 0.5 * h * k2)
            k4 = rate(*c, U + h * k3)
            step = ca.Function("surge_step", [U, h, *states], [U + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
            cache[steps] = step.mapaccum("surge_steps", steps, [0], [0])
        return cache[steps]

    def leg_loads(self, name: str, q, qd, qdd, U) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``force, moment`` (3 x K, body frame) and ``tau`` (n x K) of leg ``name``."""
        sl = self.problem.stroke_leg(name)
        model = self.models.of[name]
        R, pb = base_pose(sl.leg)
        flow = R.T @ self.flow(U)
        g = R.T @ self.problem.environment.gravity
        fl = model.batched("fluid_torque")(q, qd, flow, 0.0)
        F = R @ fl[4]
        M = R @ fl[5] + np.cross(pb, F.T).T
        tau = model.batched("inverse_dynamics")(q, qd, qdd, flow, g, 0.0)[0] if qdd is not None else None
        return F, M, tau

    def incidence(self, name: str) -> ca.Function | None:
        """``incidence(q, qd, flow_base) -> angle`` [rad] between the paddle's plane and its normal relative
        velocity at mid-length: ``atan2(|sin sigma|, |cos sigma|)`` with sigma of MODEL.md §4."""
        if name not in self._incidence:
            self._incidence[name] = paddle_incidence(self.models.of[name].leg)
        return self._incidence[name]

    def _placed_points(self, name: str, columns=None) -> tuple[ca.SX, ca.SX]:
        """``(q, P)``: the leg's points (``leg_points_body(..., "all")``, optionally some ``columns``) placed
        in the body frame by the leg's base pose, as an expression of the symbol ``q``."""
        model = self.models.of[name]
        R, pb = base_pose(self.problem.stroke_leg(name).leg)
        q = ca.SX.sym("q", model.n)
        pts = leg_points_body(model, q, "all")
        pts = pts if columns is None else pts[:, columns]
        return q, ca.mtimes(ca.DM(R), pts) + ca.repmat(ca.DM(pb), 1, pts.shape[1])

    def body_points(self, name: str) -> ca.Function:
        """``points(q) -> 3 x m`` [m, body frame]: the leg's points that must keep out of the body."""

        if name not in self._body_points:
            q, P = self._placed_points(name, body_point_indices(self.models.of[name].leg))
            self._body_points[name] = ca.Function("body_points", [q], [P])
        return self._body_points[name]

    def lowest(self, name: str) -> ca.Function:
        if name not in self._lowest:
            q, P = self._placed_points(name)
            self._lowest[name] = ca.Function("lowest", [q], [ca.mmin(P[2, :])])
        return self._lowest[name]


def paddle_incidence(leg) -> ca.Function | None:
    """The distal flat segment's incidence (see :meth:`ExactModels.incidence`), or None without one."""
    found = None
    for j, joint in enumerate(leg.joints, start=1):
        for seg in joint.segments:
            if not seg.section.circular:
                found = (j, seg)
    if found is None:
        return None
    j, seg = found
    q, qd, flow = ca.SX.sym("q", leg.dof), ca.SX.sym("qd", leg.dof), ca.SX.sym("flow", 3)
    fr = forward_kinematics(leg, q)
    v, w = link_twists(leg, fr, qd)
    R = fr.R[j]
    mid = ca.DM(np.asarray(seg.start) + 0.5 * seg.length * np.asarray(seg.axis))
    E = ca.mtimes(R, ca.DM(seg.axis))
    m = ca.mtimes(R, ca.DM(seg.section.major_axis))
    vr = v[j] + ca.cross(w[j], ca.mtimes(R, mid)) - flow
    vn = vr - E * ca.dot(E, vr)
    c, s = ca.dot(m, vn), ca.dot(ca.cross(m, vn), E)
    return ca.Function("paddle_incidence", [q, qd, flow], [ca.atan2(ca.fabs(s), ca.fabs(c))])


def evaluate(problem: StrokeProblem, motion: StrokeMotion, exact: ExactModels | None = None) -> StrokeEvaluation:
    """All loads of ``motion`` with the exact model (see the module docstring)."""
    p = problem
    ex = exact or ExactModels(p)
    t, U = motion.t, motion.U
    force, moment, tau, power, inc, height, peak, tr, sr, clear = {}, {}, {}, {}, {}, {}, {}, {}, {}, {}
    total = np.zeros((3, t.size))
    for sl in p.legs:
        k = sl.name
        q, qd, qdd = motion.q[k], motion.qd[k], motion.qdd[k]
        F, M, T = ex.leg_loads(k, q, qd, qdd, U)
        force[k], moment[k], tau[k] = F, M, T
        total = total + F
        power[k] = np.asarray(electrical_power(sl.leg, T, qd), float)
        fn = ex.incidence(k)
        R, _ = base_pose(sl.leg)
        flow_b = R.T @ ex.flow(U)
        inc[k] = (np.array([float(fn(q[:, i], qd[:, i], flow_b[:, i])) for i in range(t.size)]) if fn is not None
                  else np.full(t.size, np.nan))
        low = ex.lowest(k)
        height[k] = np.asarray(low.map(t.size)(q)).ravel()
        if p.body_clearance is not None:

            pts = ex.body_points(k)
            clear[k] = np.array([-float(np.max(box_depth(np.asarray(pts(q[:, i])), p.robot.body)))
                                 for i in range(t.size)])
        peak[k] = np.max(np.abs(T), axis=1)
        tb = p.torque_bounds[k]
        vb = p.velocity_bounds[k]
        tr[k] = np.where(np.isfinite(tb), peak[k] / tb, np.nan)
        sr[k] = np.where(np.isfinite(vb), np.max(np.abs(qd), axis=1) / vb, np.nan)
    total_power = sum(power.values())
    body_force = np.zeros((3, t.size))
    if p.robot.body is not None:

        body_force = np.asarray(BodyModel(p.robot).hydro.map(t.size)(body_flow(p, ex.flow(U)), 0.0)[0])
    mean_force = period_mean(t, total)
    d = np.array(p.direction)
    return StrokeEvaluation(motion=motion, force=force, moment=moment, tau=tau, power=power, incidence=inc,
                            height=height, total_force=total, total_power=total_power, mean_force=mean_force,
                            mean_power=float(period_mean(t, total_power)), mean_speed=float(period_mean(t, U)),
                            mean_thrust=float(mean_force @ d), peak_torque=peak, torque_ratio=tr, speed_ratio=sr,
                            body_force=body_force, body_clearance=clear)


def animation_frames(problem: StrokeProblem, motion: StrokeMotion, period: float, exact: ExactModels | None = None
                     ) -> Frames:
    """The stroke (of ``period`` [s]) for :mod:`crabster_plan.io.animation` at the motion's times: each leg's stick (its
    own model, base pose included) and net hydrodynamic force (``force_body`` of the exact models, the flow
    relative to the swimming body: :meth:`ExactModels.leg_loads`); the body swimming at ``U`` along the thrust
    direction (prescribed) or body x (surge) from the world origin, with the problem's attitude; the seabed
    plane ``z = seabed_z`` of the body frame, placed where the body starts (the body swims parallel to it)."""
    ex = exact or ExactModels(problem)
    t, U = motion.t, motion.U
    legs = []
    for sl in problem.legs:
        F, _, _ = ex.leg_loads(sl.name, motion.q[sl.name], motion.qd[sl.name], None, U)
        legs.append(leg_frames(LegModel(problem.robot, sl.leg), motion.q[sl.name], F))
    env = problem.environment
    R = np.asarray(env.rotation, float)
    d = np.array([1.0, 0, 0]) if problem.motion == "surge" else np.array(problem.direction, float)
    velocity = (R @ d)[None, :] * np.asarray(U, float)[:, None]  # [m/s, world]
    # travelled distance by the trapezoidal rule on the frames' times
    position = np.vstack([np.zeros(3), np.cumsum(0.5 * (velocity[1:] + velocity[:-1]) * np.diff(t)[:, None], 0)])
    motion_text = {"still": "body still", "prescribed": f"swimming at {problem.speed:g} m/s",
                   "surge": f"free surge, mean {float(np.mean(U)):.3g} m/s"}[problem.motion]
    return Frames(title=problem.name, subtitle=f"stroke of {len(problem.legs)} leg(s), period {period:.3g} s, "
                  f"{motion_text}", t=np.asarray(t, float), duration=float(period), legs=tuple(legs),
                  body_position=position, body_rotation=np.repeat(R[None], t.size, axis=0), body_velocity=velocity,
                  **scene(problem.robot, env, problem.seabed_z))


# ---- the body's surge, re-integrated ----------------------------------------------------------------------------
def surge_rate(problem: StrokeProblem, ex: ExactModels, q: dict, qd: dict, U: float) -> float:
    """``dU/dt`` [m/s^2] from the exact loads at one instant (legs at ``q, qd``, body at speed ``U``)."""
    F = 0.0
    for sl in problem.legs:
        Fl, _, _ = ex.leg_loads(sl.name, q[sl.name][:, None], qd[sl.name][:, None], None, np.array([U]))
        F += Fl[0, 0]
    Fb = float(np.asarray(ex.body_hydro(ex.flow(np.array([U]))[:, 0], 0.0)[0]).ravel()[0])
    return (F + Fb) / ex.m_eff


def integrate_surge(problem: StrokeProblem, sampler, period: float, U0: float, steps: int,
                    ex: ExactModels | None = None) -> tuple[np.ndarray, np.ndarray]:
    """RK4 of ``m_eff dU/dt = F_legs,x + F_body,x`` over one period from ``U0``; ``sampler(times) -> q, qd``
    (dicts of n x len(times)). Returns ``t`` (steps + 1,) and ``U``.

    The legs' states are sampled here; the steps run in one native call (:meth:`ExactModels.surge_steps`)."""
    ex = ex or ExactModels(problem)
    t = np.linspace(0.0, period, steps + 1)
    half = np.linspace(0.0, period, 2 * steps + 1)
    q, qd = sampler(half)
    names = [sl.name for sl in problem.legs]
    Q = np.vstack([q[k] for k in names])
    QD = np.vstack([qd[k] for k in names])
    h = period / steps
    ends = [Q[:, 0:-1:2], QD[:, 0:-1:2], Q[:, 1::2], QD[:, 1::2], Q[:, 2::2], QD[:, 2::2]]
    U = np.asarray(ex.surge_steps(steps)(U0, h, *ends)).ravel()
    return t, np.concatenate([[U0], U])


def periodic_surge(problem: StrokeProblem, sampler, period: float, U0: float, steps: int = 120,
                   ex: ExactModels | None = None, tol: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """The periodic body speed under a given leg motion: secant iterations on ``U(T) - U(0) = 0``."""
    ex = ex or ExactModels(problem)

    def gap(u0):
        t, U = integrate_surge(problem, sampler, period, u0, steps, ex)
        return U[-1] - u0, t, U

    a, (ga, t, U) = U0, gap(U0)
    b = U0 + 0.05
    gb, t, U = gap(b)
    for _ in range(20):
        if abs(gb) < tol or gb == ga:
            break
        a, b, ga = b, b - gb * (b - a) / (gb - ga), gb
        gb, t, U = gap(b)
    return t, U


# ---- verification ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StrokeVerification:
    passed: bool
    reasons: tuple[str, ...]
    figures: dict = field(default_factory=dict)


def verify_stroke(problem: StrokeProblem, sol: StrokeSolution, ev: StrokeEvaluation,
                  ex: ExactModels | None = None) -> StrokeVerification:
    """Check the exact-model evaluation of a solution: periodicity and defects (solver tolerance), torque and
    speed limits (``1 + limit_tol``), joint limits, seabed and body clearance (1 mm; the body's box tested
    exactly, not through the NLP's smooth norm), the power budget (1 %), and with
    free surge the body speed re-integrated over one period against the collocation's (within 2 % of the
    mean speed or 5 mm/s)."""
    p = problem
    reasons, fig = [], {}
    tol = p.limit_tol
    fig["periodicity_error"] = sol.periodicity_error
    fig["max_defect"] = sol.max_defect
    if sol.periodicity_error > 1e-6 or sol.max_defect > 1e-6:
        reasons.append(f"periodicity/defects hold only to {max(sol.periodicity_error, sol.max_defect):.2e}")
    worst_t = max(float(np.nanmax(np.append(r, 0))) for r in ev.torque_ratio.values())
    worst_v = max(float(np.nanmax(np.append(r, 0))) for r in ev.speed_ratio.values())
    fig["worst_torque_ratio"], fig["worst_speed_ratio"] = worst_t, worst_v
    if worst_t > 1 + tol:
        reasons.append(f"torque reaches {worst_t:.4f} x its limit")
    if worst_v > 1 + tol:
        reasons.append(f"joint speed reaches {worst_v:.4f} x its limit")
    for sl in p.legs:
        # as the planner's verification: the excursion from the range's centre over its half width
        lo, hi = p.q_bounds[sl.name]
        bounded = np.isfinite(lo) & np.isfinite(hi)
        if not np.any(bounded):
            continue
        q = ev.motion.q[sl.name][bounded]
        mid, half = ((hi + lo) / 2)[bounded], ((hi - lo) / 2)[bounded]
        ratio = float(np.max(np.abs(q - mid[:, None]) / half[:, None]))
        fig[f"range_ratio {sl.name}"] = ratio
        if ratio > 1 + tol:
            reasons.append(f"leg {sl.name} reaches {ratio:.4f} x its joint range")
    if p.seabed_z is not None:
        low = min(float(np.min(h)) for h in ev.height.values())
        fig["lowest_point_m"] = low
        if low < p.seabed_z + p.clearance - 1e-3:
            reasons.append(f"a leg point comes to {low - p.seabed_z:.4f} m above the seabed (clearance "
                           f"{p.clearance:g} m)")
    if p.body_clearance is not None and ev.body_clearance:
        near = min(float(np.min(c)) for c in ev.body_clearance.values())
        fig["body_clearance_m"] = near
        if near < p.body_clearance - 1e-3:
            reasons.append(f"a leg point comes to {near:.4f} m from the body's box (clearance {p.body_clearance:g} m"
                           + ("; inside it)" if near < 0 else ")"))
    if p.power_budget is not None:
        fig["mean_power_W"] = ev.mean_power
        if ev.mean_power > p.power_budget * 1.01:
            reasons.append(f"mean electrical power {ev.mean_power:.4g} W exceeds the budget {p.power_budget:g} W")
    if p.motion == "surge":
        def sampler(times):
            qs, qds = {}, {}
            for sl in p.legs:
                tr = Trajectory(sol.t, sol.q[sl.name], sol.qd[sl.name], sol.qdd[sl.name], sl.leg.joint_names)
                qs[sl.name], qds[sl.name], _ = tr.sample(times)
            return qs, qds

        steps = p.intervals * 2
        t, U = integrate_surge(p, sampler, sol.period, float(sol.U[0]), steps, ex)
        Uc = _hermite3(sol.t, sol.U, sol.Ud, t)
        dev = float(np.max(np.abs(U - Uc)))
        fig["surge_deviation_m_s"] = dev
        fig["surge_periodicity_gap_m_s"] = float(U[-1] - U[0])
        if dev > max(0.02 * abs(ev.mean_speed), 5e-3):
            reasons.append(f"the body speed re-integrated with the exact model departs from the plan by {dev:.3g} "
                           "m/s within one period")
    return StrokeVerification(not reasons, tuple(reasons), fig)


# ---- baseline ---------------------------------------------------------------------------------------------------
def baseline_stroke(problem: StrokeProblem, sol: StrokeSolution, samples_per_interval: int | None = None
                    ) -> StrokeMotion:
    """The naive stroke: symmetric sinusoids of the optimised stroke's amplitude, centre and first-harmonic
    phase per joint, the feathering joints held at their mean; same period and leg coupling; the body at the
    prescribed speed, or with surge at its periodic speed under this motion."""
    p = problem
    spi = samples_per_interval or p.samples_per_interval
    T = sol.period
    t = np.linspace(0.0, T, p.intervals * spi + 1)
    om = 2 * math.pi / T
    coef = {}
    for sl in p.references:
        Q = sol.q[sl.name][:, :-1]
        tk = sol.t[:-1]
        w = np.diff(sol.t)  # quadrature of the first harmonic on the (non-uniform) points
        c = (Q.max(axis=1) + Q.min(axis=1)) / 2
        A = (Q.max(axis=1) - Q.min(axis=1)) / 2
        a1 = (Q * np.cos(om * tk) * w).sum(axis=1)
        b1 = (Q * np.sin(om * tk) * w).sum(axis=1)
        phi = np.arctan2(a1, b1)
        for j in feathering_joints(sl.leg):
            c[j] = float(np.sum(Q[j] * w) / T)
            A[j] = 0.0
        coef[sl.name] = (c[:, None], A[:, None], phi[:, None])

    def sample(times):
        qs, qds, qdds = {}, {}, {}
        for sl in p.legs:
            ref = sl.follows or sl.name
            c, A, phi = coef[ref]
            tt = times + (sl.phase * T if sl.follows else 0.0)
            arg = om * tt[None, :] + phi
            S = np.array(sl.signs)[:, None] if sl.follows else 1.0
            qs[sl.name] = S * (c + A * np.sin(arg))
            qds[sl.name] = S * (A * om * np.cos(arg))
            qdds[sl.name] = S * (-A * om * om * np.sin(arg))
        return qs, qds, qdds

    q, qd, qdd = sample(t)
    if p.motion == "surge":
        _, U = periodic_surge(p, lambda tt: sample(tt)[:2], T, float(np.mean(sol.U)), steps=(t.size - 1) // 2 * 2)
        U = np.interp(t, np.linspace(0, T, U.size), U)
    else:
        U = np.full(t.size, p.speed)
    return StrokeMotion(t, q, qd, qdd, U)


# ---- retiming -------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RetimedPeriod:
    """The middle period of a leg's three-period path retimed with TOPP-RA (see the module docstring)."""

    leg: str
    valid: bool
    reasons: tuple[str, ...]
    period: float  # [s] the middle period's duration: the fastest admissible period of this path
    sd_mismatch: float  # relative difference of the path speed at the middle period's two ends
    trajectory: Trajectory | None
    summary: dict


def retime_stroke(problem: StrokeProblem, sol: StrokeSolution, exact: ExactModels | None = None,
                  gridpoints: int | None = None) -> list[RetimedPeriod]:
    from crabster_plan.motion.retime import retime

    ex = exact or ExactModels(problem)
    out = []
    Umean = float(np.mean(sol.U))
    for sl in problem.legs:
        model = ex.models.of[sl.name]
        R, _ = base_pose(sl.leg)
        flow = R.T @ ex.flow(np.array([Umean]))[:, 0]
        g = R.T @ problem.environment.gravity
        Q = sol.q[sl.name]
        knots = np.hstack([Q[:, :-1]] * 3 + [Q[:, -1:]])
        try:
            res = retime(model, knots, flow=flow, gravity=g, gridpoints=gridpoints or 3 * problem.gridpoints,
                         torque_limits=problem.torque_bounds[sl.name], velocity_limits=problem.velocity_bounds[sl.name])
        except RetimeError as exc:
            out.append(RetimedPeriod(sl.name, False, (str(exc),), math.nan, math.nan, None, {}))
            continue
        traj = res.trajectory
        P1 = Q.shape[1] - 1
        ssw = np.asarray(traj.path.ss_waypoints)
        sa, sb = ssw[P1], ssw[2 * P1]
        ta, tb = np.interp([sa, sb], res.s, traj.t)
        sda, sdb = np.interp([sa, sb], res.s, res.sd)
        times = np.linspace(ta, tb, problem.intervals * problem.samples_per_interval + 1)
        q, qd, qdd = traj.sample(times)
        mid = Trajectory(times - ta, q, qd, qdd, sl.leg.joint_names)
        mism = float(abs(sdb - sda) / max(sda, sdb, 1e-12))
        out.append(RetimedPeriod(sl.name, bool(res.valid), tuple(res.reasons), float(tb - ta), mism, mid,
                                 {**res.summary(), "three_period_duration_s": res.duration,
                                  "middle_period_s": float(tb - ta), "path_speed_mismatch": mism}))
    return out


# ---- export -------------------------------------------------------------------------------------------------
def stroke_arrays(problem: StrokeProblem, ev: StrokeEvaluation) -> tuple[list[str], np.ndarray]:
    m = ev.motion
    header, cols = ["time_s"], [m.t[None, :]]
    for sl in problem.legs:
        k = sl.name
        for key, arr, unit in (("q", m.q[k], "rad"), ("qd", m.qd[k], "rad_s"), ("qdd", m.qdd[k], "rad_s2"),
                               ("tau", ev.tau[k], "N_m")):
            header += [f"{k}.{key}_{j}_{unit}" for j in sl.leg.joint_names]
            cols.append(arr)
        header += [f"{k}.force_{a}_N" for a in "xyz"] + [f"{k}.moment_{a}_N_m" for a in "xyz"]
        header += [f"{k}.electrical_power_W", f"{k}.paddle_incidence_rad"]
        cols += [ev.force[k], ev.moment[k], ev.power[k][None, :], ev.incidence[k][None, :]]
    header += [f"total_force_{a}_N" for a in "xyz"] + ["body_speed_m_s", "electrical_power_W"]
    cols += [ev.total_force, m.U[None, :], ev.total_power[None, :]]
    return header, np.vstack(cols)


def summary(problem: StrokeProblem, ev: StrokeEvaluation) -> dict:
    return {"mean_thrust_N": ev.mean_thrust, "mean_force_N": ev.mean_force.tolist(),
            "mean_electrical_power_W": ev.mean_power, "mean_speed_m_s": ev.mean_speed,
            "cost_of_transport_J_m": ev.cost_of_transport if math.isfinite(ev.cost_of_transport) else None,
            "thrust_per_power_N_W": ev.mean_thrust / ev.mean_power if ev.mean_power > 0 else None,
            "peak_torque_N_m": {k: v.tolist() for k, v in ev.peak_torque.items()},
            "peak_torque_ratio": max(float(np.nanmax(v)) for v in ev.torque_ratio.values()),
            "mean_force_per_leg_N": {k: period_mean(ev.motion.t, v).tolist() for k, v in ev.force.items()}}


def stroke_message(problem: StrokeProblem, motion: StrokeMotion, tau: dict) -> JointTrajectoryMessage:
    """One period of every leg of ``motion`` as one ROS 2 message: the legs' joints in the file's order under
    their controller names, ``tau`` (leg -> n x K) [N m] as the effort."""
    return joined([JointTrajectoryMessage(motion.t, controller_joint_names(problem.robot, sl.name), motion.q[sl.name],
                                          motion.qd[sl.name], motion.qdd[sl.name], tau[sl.name])
                   for sl in problem.legs])


def _ros_metadata(problem: StrokeProblem, trajectory: str) -> dict:
    return {"problem": problem.name, "robot": problem.robot.name, "legs": ", ".join(sl.name for sl in problem.legs),
            "trajectory": trajectory}


def export_stroke(problem: StrokeProblem, sol: StrokeSolution, ev: StrokeEvaluation, ver: StrokeVerification,
                  out_dir: Path, baseline: StrokeEvaluation | None = None, retimed: list | None = None,
                  formats: Sequence[str] = DEFAULT_FORMATS) -> dict[str, Path]:
    header, data = stroke_arrays(problem, ev)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in data.T:
        w.writerow([f"{v:.10g}" for v in row])
    npz = {h: data[i] for i, h in enumerate(header)}
    npz.update({"knot_t": sol.t, "knot_U": sol.U, "knot_Ud": sol.Ud})
    for k in sol.q:
        npz.update({f"knot_q.{k}": sol.q[k], f"knot_qd.{k}": sol.qd[k], f"knot_qdd.{k}": sol.qdd[k]})
    meta = {"problem": problem.name, "problem_file": problem.file, "problem_sha256": problem.file_sha256,
            "robot": problem.robot.name, "legs": [sl.name for sl in problem.legs], "verified": ver.passed,
            "verification": {"reasons": list(ver.reasons), **ver.figures}, "period_s": sol.period,
            "versions": version_info(),
            "solver": {"status": sol.status, "iterations": sol.iterations, "objective": sol.objective,
                       "solve_time_s": sol.solve_time, "build_time_s": sol.build_time, "scheme": sol.scheme.name,
                       "intervals": problem.intervals, "nlp_quadrature": problem.quadrature.label,
                       "smoothing_eps_m_s": problem.eps, "nlp_mean_force_N": sol.mean_force.tolist(),
                       "nlp_mean_power_W": sol.mean_power},
            "exact": summary(problem, ev)}
    if baseline is not None:
        meta["baseline"] = summary(problem, baseline)
    if retimed:
        meta["retimed"] = {r.leg: {"valid": r.valid, "reasons": list(r.reasons), **r.summary} for r in retimed}
    return write_trajectory(out_dir, "stroke", ver.passed, formats, table=buf.getvalue(), arrays=npz,
                            message=stroke_message(problem, ev.motion, ev.tau), topic=topic_of(problem.robot.name),
                            metadata=_ros_metadata(problem, "stroke, one period"), json_file=("stroke.json", meta))


def export_retimed_periods(problem: StrokeProblem, retimed: list[RetimedPeriod], ex: ExactModels, U: float,
                           out_dir: Path, formats: Sequence[str] = DEFAULT_FORMATS) -> None:
    """Each leg's retimed middle period into ``retimed/<leg>/``: ``retimed.csv`` (``retimed_UNVERIFIED.*``
    when it breaks a limit), its ROS 2 message in ``formats``, and ``retimed.json``."""
    for r in retimed:
        if r.trajectory is None:
            continue
        sl = problem.stroke_leg(r.leg)
        R, _ = base_pose(sl.leg)
        model = ex.models.of[r.leg]
        arrays = model_outputs(model, r.trajectory, R.T @ ex.flow(np.array([U]))[:, 0],
                               R.T @ problem.environment.gravity)
        write_trajectory(out_dir / "retimed" / r.leg, "retimed", r.valid, formats,
                         table=csv_text(sl.leg.joint_names, arrays),
                         message=message_of(arrays, controller_joint_names(problem.robot, r.leg)),
                         topic=topic_of(problem.robot.name),
                         metadata={**_ros_metadata(problem, "stroke, retimed middle period"), "legs": r.leg},
                         json_file=("retimed.json", {"leg": r.leg, "valid": r.valid, "reasons": list(r.reasons),
                                                     **r.summary}))


# ---- the command ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StrokeRun:
    problem: StrokeProblem
    solution: StrokeSolution
    evaluation: StrokeEvaluation
    verification: StrokeVerification
    baseline: StrokeEvaluation | None
    retimed: list


STROKE_MARKERS = ("stroke.json", *trajectory_files("stroke"))  # its JSON, or a trajectory file without the JSON
STROKE_FILES = (*STROKE_MARKERS, "*.png", *ANIMATION_FILES)


def run_stroke(problem_path: str, out_dir: str | None, plots: bool = True, retime: bool = True,
               baseline: bool = True, verbose: bool = False, progress: bool = True, intervals: int | None = None,
               shown_dir: str | None = None, formats: Sequence[str] = DEFAULT_FORMATS) -> StrokeRun:
    """Solve, evaluate, verify, compare with the baseline, retime, export and plot one stroke problem. Raises
    :class:`~crabster_plan.io.errors.SolveError` or :class:`~crabster_plan.io.errors.VerificationError` (after
    committing the
    UNVERIFIED export). ``out_dir`` is one transaction (:class:`~crabster_plan.io.atomic.OutputFolder`): the
    previous folder is replaced only when the run completes; ``shown_dir`` is the folder named in messages
    (default ``out_dir``); ``formats`` the export formats (:data:`~crabster_plan.motion.export.EXPORT_FORMATS`)."""
    problem = load_stroke_problem(problem_path, intervals=intervals)
    folder = None if out_dir is None else OutputFolder(out_dir, files=STROKE_FILES, folders=("retimed",),
                                                       markers=STROKE_MARKERS, command="stroke")
    shown = shown_dir or out_dir
    retiming = retime and _has_actuators(problem)
    figure_modules = ("crabster_plan.stroke.plots", *(("crabster_plan.motion.retime",) if retiming else ()))
    # the exact models of the evaluation: their functions compile on a spare core while the NLP is built and
    # solved (a first run on a machine)
    ex = ExactModels(problem)
    for model in {id(m): m for m in ex.models.of.values()}.values():
        model.prefetch("fluid_torque", "inverse_dynamics", "dynamics_terms", "added_flow")
    phase(f"{problem.name}: building the NLP", progress)
    tr = StrokeTranscription(problem)
    phase(f"{problem.name}: solving ({problem.intervals} intervals)", progress)
    if plots and folder is not None:  # while IPOPT runs (it releases the GIL), not during the set-up
        import_early(*figure_modules)
    sol = tr.solve(verbose=verbose, progress=progress)
    phase(f"{problem.name}: evaluating and verifying with the exact model", progress)
    ev = evaluate(problem, motion_of_solution(sol), ex)
    ver = verify_stroke(problem, sol, ev, ex)
    if baseline:
        phase(f"{problem.name}: evaluating the sinusoidal baseline", progress)
    base = evaluate(problem, baseline_stroke(problem, sol), ex) if baseline else None
    def retimed_periods() -> list[RetimedPeriod]:
        if not retiming:
            return []
        phase(f"{problem.name}: retiming for the actuators (TOPP-RA)", progress)
        return retime_stroke(problem, sol, ex)

    if folder is None:
        retimed = retimed_periods()
    else:
        with folder as out, Drawing() as draw:
            if plots:
                # matplotlib (and toppra, which imports pyplot) imported once here, inherited by the children
                draw.preload(*figure_modules)
                phase(f"{problem.name}: plotting", progress)
                # two processes draw while this one retimes and exports (io/drawing.py); the figures do not
                # show the retimed periods
                for group in STROKE_FIGURE_GROUPS:
                    draw.submit(f"the stroke's {group}", _plot_stroke, out, problem, ev, base, ex, group)
            retimed = retimed_periods()
            phase(f"{problem.name}: exporting", progress)
            export_stroke(problem, sol, ev, ver, out, base, retimed, formats=formats)
            if retimed:
                export_retimed_periods(problem, retimed, ex, float(np.mean(sol.U)), out, formats=formats)
    run = StrokeRun(problem, sol, ev, ver, base, retimed)
    finish_run("stroke", problem.file, report_text(run) if progress else None,
               [] if ver.passed else ver.reasons, shown if out_dir else None, formats)
    return run


STROKE_FIGURE_GROUPS = ("postures", "curves")  # plot_stroke's groups, each drawn in its own process


def load_stroke_solution(problem: StrokeProblem, folder: Path) -> StrokeSolution:
    """The collocation solution a stroke run exported into ``folder`` (``stroke.npz``'s ``knot_*`` arrays and
    ``stroke.json``'s solver block), for redrawing its figures."""
    npz = next((folder / f"{s}.npz" for s in ("stroke", "stroke_UNVERIFIED") if (folder / f"{s}.npz").exists()),
               folder / "stroke.npz")
    meta = read_record(folder / "stroke.json", f"the stroke.json of a crabster-plan stroke run of {problem.name}")
    try:
        solver = meta["solver"]
        with np.load(npz) as z:
            q, qd, qdd = ({sl.name: z[f"{key}.{sl.name}"] for sl in problem.legs}
                          for key in ("knot_q", "knot_qd", "knot_qdd"))
            t, U, Ud = z["knot_t"], z["knot_U"], z["knot_Ud"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InputError(str(npz), None, f"expected the stroke.npz and stroke.json of a crabster-plan stroke run of "
                         f"{problem.name} ({exc})") from None
    return StrokeSolution(problem=problem, scheme=make_scheme(problem.scheme), t=t, q=q, qd=qd, qdd=qdd, U=U, Ud=Ud,
                          status=str(solver["status"]), success=True, iterations=int(solver["iterations"]),
                          objective=float(solver["objective"]), mean_force=np.array(solver["nlp_mean_force_N"]),
                          mean_power=float(solver["nlp_mean_power_W"]), mean_speed=float("nan"), max_defect=0.0,
                          periodicity_error=0.0, build_time=0.0, solve_time=0.0)


def redraw_stroke(problem: StrokeProblem, folder: Path, out_dir: Path) -> list[Path]:
    """Every figure a stroke run drew into ``folder`` (:func:`~crabster_plan.stroke.plots.plot_stroke`: thrust,
    angle_of_attack, joints, postures, posture_strip), drawn again into ``out_dir`` by the same function from the
    exported collocation solution, evaluated again with the exact model as the run did (with the sinusoidal
    baseline where the run had one, ``stroke.json`` ``baseline``)."""
    sol = load_stroke_solution(problem, folder)
    ex = ExactModels(problem)
    phase(f"{problem.name}: evaluating with the exact model")
    ev = evaluate(problem, motion_of_solution(sol), ex)
    meta = read_record(folder / "stroke.json")
    base = evaluate(problem, baseline_stroke(problem, sol), ex) if "baseline" in meta else None
    phase(f"{problem.name}: plotting")
    paths = []
    for group in STROKE_FIGURE_GROUPS:
        paths += _plot_stroke(out_dir, problem, ev, base, ex, group)
    return paths


def _plot_stroke(out: Path, problem: StrokeProblem, ev, base, ex, group: str) -> list[Path]:
    from crabster_plan.stroke.plots import plot_stroke  # matplotlib: imported where the figures are drawn

    return plot_stroke(out, problem, ev, base, ex, group=group)


def _has_actuators(problem: StrokeProblem) -> bool:
    return all(j.actuator is not None for sl in problem.legs for j in sl.leg.joints)


def report_text(run: StrokeRun) -> str:
    p, s, ev = run.problem, run.solution, run.evaluation
    force = ", ".join(f"{v:.4g}" for v in ev.mean_force)
    cot = f", cost of transport {ev.cost_of_transport:.4g} J/m" if math.isfinite(ev.cost_of_transport) else ""
    ver = "passed" if run.verification.passed else "FAILED: " + "; ".join(run.verification.reasons)
    lines = [f"{p.name}: {s.status} in {s.iterations} iterations, {s.solve_time:.3f} s (build {s.build_time:.2f} s); "
             f"period {s.period:.4g} s",
             f"  exact model: mean thrust {ev.mean_thrust:.4g} N, mean force [{force}] N, mean electrical power "
             f"{ev.mean_power:.4g} W, mean speed {ev.mean_speed:.4g} m/s{cot}",
             f"  verification: {ver}"]
    if run.baseline is not None:
        b = run.baseline
        lines.append(f"  baseline (sinusoids, no feathering): mean thrust {b.mean_thrust:.4g} N, power "
                     f"{b.mean_power:.4g} W, mean speed {b.mean_speed:.4g} m/s")
    for r in run.retimed:
        lines.append(f"  retimed {r.leg}: fastest admissible period {r.period:.4g} s (path-speed mismatch "
                     f"{r.sd_mismatch:.2e})" + ("" if r.valid else f"; FAILED: {'; '.join(r.reasons)}"))
    return "\n".join(lines)


# ---- several problems: the results table -------------------------------------------------------------------
def run_strokes(problem_paths: list[str], out_dir: str, plots: bool = True, retime: bool = True,
                progress: bool = True, intervals: int | None = None, formats: Sequence[str] = DEFAULT_FORMATS
                ) -> Path:
    """:func:`run_stroke` for each problem into ``out_dir/<problem name>/``, then ``out_dir/summary.md`` and
    ``summary.csv``: per problem the optimised stroke and the baseline with the exact model, and the gains.
    Every problem is attempted; the first failure is raised after the table of the others is written. ``out_dir``
    as a whole is one transaction (:func:`~crabster_plan.io.atomic.run_several`): the previous folder is replaced
    in one step, or stays byte-identical when no problem got as far as an export, or on an error or Ctrl-C."""
    # every file (with the --intervals override) checked before any work
    names = [load_stroke_problem(path, intervals=intervals).name for path in problem_paths]

    def run_one(path: str, out: str, shown: str) -> StrokeRun:
        return run_stroke(path, out, plots=plots, retime=retime, progress=progress, intervals=intervals,
                          shown_dir=shown, formats=formats)

    return run_several("stroke", problem_paths, names, out_dir, run_one, write_summary, intervals)


def _gain(a: float, b: float) -> str:
    if b > 0 and a > 0:
        return f"{a / b:.2f}x"
    return f"n/a (baseline {b:.3g})"


def write_summary(runs: list[StrokeRun], out: Path, command: str, failed: list[str] | tuple = ()) -> Path:
    lines = ["# Swimming strokes: optimised vs the naive sinusoidal baseline", "",
             "Every figure is recomputed with the exact model (eps = 0, recommended quadrature) over one period. "
             "Baseline: per joint a symmetric sinusoid with the optimised stroke's centre, half range and "
             "first-harmonic phase, same period and leg coupling, the feathering (roll) joints held at their mean "
             "angle; with free surge the body at the baseline's own periodic speed. "
             f"Regenerate with `{command}`.", "",
             "| problem | stroke | period [s] | mean thrust [N] | mean force x, y, z [N] | mean speed [m/s] | "
             "electrical power [W] | cost of transport [J/m] | thrust / power [N/kW] | peak torque / limit | "
             "verified | solve [s] | iterations |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    csv_rows = ["problem,stroke,period_s,mean_thrust_N,mean_fx_N,mean_fy_N,mean_fz_N,mean_speed_m_s,"
                "electrical_power_W,cost_of_transport_J_m,peak_torque_ratio,verified"]
    gains = []
    for run in runs:
        p = run.problem
        for label, ev in (("optimised", run.evaluation), ("baseline", run.baseline)):
            if ev is None:
                continue
            sm = summary(p, ev)
            cot = ev.cost_of_transport
            ver = ("yes" if run.verification.passed else "NO") if label == "optimised" else ""
            solve = f"{run.solution.solve_time:.2f}" if label == "optimised" else ""
            its = str(run.solution.iterations) if label == "optimised" else ""
            lines.append(f"| {p.name} | {label} | {run.solution.period:.3g} | {ev.mean_thrust:.4g} | "
                         f"{', '.join(f'{v:.3g}' for v in ev.mean_force)} | {ev.mean_speed:.4g} | "
                         f"{ev.mean_power:.4g} | {cot:.4g} | {1e3 * ev.mean_thrust / ev.mean_power:.3g} | "
                         f"{sm['peak_torque_ratio']:.3f} | {ver} | {solve} | {its} |")
            csv_rows.append(f"{p.name},{label},{run.solution.period:.10g},{ev.mean_thrust:.10g},"
                            + ",".join(f"{v:.10g}" for v in ev.mean_force)
                            + f",{ev.mean_speed:.10g},{ev.mean_power:.10g},{cot:.10g},{sm['peak_torque_ratio']:.10g},"
                            f"{run.verification.passed if label == 'optimised' else ''}")
        if run.baseline is not None:
            o, b = run.evaluation, run.baseline
            if p.objective == "match_force":
                tgt = StrokeTranscription.target_force_of(p)
                idx = list(p.force_components)
                miss_o = float(np.linalg.norm((o.mean_force - tgt)[idx]))
                miss_b = float(np.linalg.norm((b.mean_force - tgt)[idx]))
                gains.append(f"- **{p.name}**: target mean force [{', '.join(f'{v:.4g}' for v in tgt)}] N "
                             f"(components {', '.join('xyz'[i] for i in idx)}): the optimised stroke meets it to "
                             f"{miss_o:.3g} N with {o.mean_power:.4g} W; the baseline misses it by {miss_b:.4g} N "
                             f"(mean force [{', '.join(f'{v:.4g}' for v in b.mean_force)}] N)")
            elif p.motion == "surge":
                gains.append(f"- **{p.name}**: mean speed {o.mean_speed:.3g} vs {b.mean_speed:.3g} m/s "
                             f"({_gain(o.mean_speed, b.mean_speed)}); cost of transport {o.cost_of_transport:.4g} vs "
                             f"{b.cost_of_transport:.4g} J/m ({_gain(b.cost_of_transport, o.cost_of_transport)} "
                             "less energy per metre)")
            else:
                gains.append(f"- **{p.name}**: mean thrust {o.mean_thrust:.4g} vs {b.mean_thrust:.4g} N "
                             f"({_gain(o.mean_thrust, b.mean_thrust)}); thrust per electrical power "
                             f"{1e3 * o.mean_thrust / o.mean_power:.3g} vs {1e3 * b.mean_thrust / b.mean_power:.3g} "
                             f"N/kW ({_gain(o.mean_thrust / o.mean_power, b.mean_thrust / b.mean_power)})")
    lines += ["", "## Gain over the baseline", "", *gains, "",
              "A baseline whose peak torque / limit exceeds 1 would not even be executable by the actuators; "
              "its figures are shown all the same.", ""]
    retimed = [(run.problem.name, r) for run in runs for r in run.retimed]
    if retimed:
        lines += ["## Retimed through the actuators (TOPP-RA, middle of three periods, fastest)", "",
                  "| problem | leg | fastest admissible period [s] | planned period [s] | path-speed mismatch at the "
                  "period's ends | valid |", "|---|---|---|---|---|---|"]
        for name, r in retimed:
            run = next(x for x in runs if x.problem.name == name)
            lines.append(f"| {name} | {r.leg} | {r.period:.4g} | {run.solution.period:.4g} | {r.sd_mismatch:.1e} | "
                         f"{'yes' if r.valid else 'NO: ' + '; '.join(r.reasons)} |")
        lines.append("")
    if failed:
        lines += ["## Not in the table (this run)", "", *(f"- {msg}" for msg in failed), ""]
    write_text_atomic(out / "summary.csv", "\n".join(csv_rows) + "\n")
    return write_text_atomic(out / "summary.md", "\n".join(lines))


__all__ = ["SolveError", "VerificationError", "run_stroke", "run_strokes", "evaluate", "baseline_stroke",
           "verify_stroke", "retime_stroke", "feathering_joints", "period_mean"]
