"""``crabster-plan gait PROBLEM.yaml -o DIR``: solve, verify, compare with the textbook tripod, find the strongest
head current, export and draw one walking gait (the only module of the gait task that draws).

Output folder (one run, written aside and moved into place):

- ``gait.csv`` / ``gait.npz`` / ``gait.ros2.yaml`` / ``gait.mcap`` (``--format``): every joint of every leg
  over one cycle on the fine grid, ``gait_UNVERIFIED.*`` when the gait fails verification;
- ``body.csv``: time, body pose, rates, the Newton-Euler residual; ``legs/<leg>.csv``: time, joints, speeds,
  accelerations, torques, the foot's force [N, world] and contact state;
- ``gait.json``: the problem, the verification and its figures, the exact model's cost of transport, peaks and
  margins, the baseline's, the endurance study, the solver's statistics;
- the figures of :mod:`crabster_plan.gait.plots` and ``animation.gif`` (one cycle).
"""

from __future__ import annotations

import csv
import io
import math
import sys
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from crabster_plan.gait.baseline import GaitMotion, textbook_motion
from crabster_plan.gait.evaluate import ExactGait
from crabster_plan.gait.evaluation import GaitEvaluation
from crabster_plan.gait.problem import GaitProblem, load_gait_problem
from crabster_plan.gait.schedule import normal_force_floor, pattern_phases
from crabster_plan.gait.transcription import GaitSolution, GaitTranscription, weight_in_water
from crabster_plan.gait.verify import GaitVerification, verify_gait
from crabster_plan.io.atomic import OutputFolder, phase, run_several, write_text_atomic
from crabster_plan.io.drawing import Drawing
from crabster_plan.io.errors import InputError, SolveError
from crabster_plan.io.frames import ANIMATION_FILES
from crabster_plan.io.schema import read_record
from crabster_plan.model.compiled import version_info
from crabster_plan.model.environment import current_from
from crabster_plan.model.leg_model import LegModel
from crabster_plan.motion.export import DEFAULT_FORMATS, finish_run, trajectory_files, write_trajectory
from crabster_plan.motion.ros import JointTrajectoryMessage, topic_of
from crabster_plan.motion.trajectory import Trajectory
from crabster_plan.ocp.search import largest_admissible

GAIT_MARKERS = ("gait.json", *trajectory_files("gait"))
GAIT_FILES = (*GAIT_MARKERS, "body.csv", "*.png", *ANIMATION_FILES)


# ---- from the collocation points to a fine grid ---------------------------------------------------------------
def sample_solution(sol: GaitSolution, samples_per_interval: int) -> tuple[GaitMotion, np.ndarray]:
    """The solution's interpolant on a uniform grid, and the foot forces there (3, L, K) [N, world]: quintic
    Hermite in the body's pose and the joints (the exported interpolant), the forces linear between the points,
    the contact state of the schedule."""
    p = sol.problem
    K = p.intervals * samples_per_interval + 1
    t = np.linspace(0.0, sol.period, K)
    bt = Trajectory(sol.t, sol.pose, sol.pose_rate, sol.pose_acc, tuple(f"b{i}" for i in range(6)))
    body = np.vstack(bt.sample(t))
    q, qd, qdd = {}, {}, {}
    for leg in p.legs:
        tr = Trajectory(sol.t, sol.q[leg.name], sol.qd[leg.name], sol.qdd[leg.name], leg.joint_names)
        q[leg.name], qd[leg.name], qdd[leg.name] = tr.sample(t)
    stance = np.array([ph.in_stance(t / sol.period) for ph in p.phases])
    feet = np.zeros((3, len(p.legs), K))
    return GaitMotion(t, body, q, qd, qdd, feet, stance, sol.stride), _forces_on(sol, t, stance)


def force_floor(problem: GaitProblem, s: np.ndarray) -> np.ndarray:
    """(L, K) the stance feet's least normal force as a fraction of ``f_min`` at cycle fractions ``s``."""
    return np.array([normal_force_floor(ph, s, problem.intervals) for ph in problem.phases])


def _forces_on(sol: GaitSolution, t: np.ndarray, stance: np.ndarray) -> np.ndarray:
    f = np.zeros((3, sol.forces.shape[1], t.size))
    for i in range(sol.forces.shape[1]):
        for c in range(3):
            f[c, i] = np.interp(t, sol.t, sol.forces[c, i])
    return np.where(stance[None], f, 0.0)


# ---- the pieces of a run ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GaitRun:
    problem: GaitProblem
    solution: GaitSolution
    evaluation: GaitEvaluation
    verification: GaitVerification
    baseline: GaitEvaluation | None
    endurance: dict | None
    fastest: dict | None = None


def baseline_phases(problem: GaitProblem):
    """The textbook tripod's schedule on the problem's legs (the baseline is a tripod whatever the problem's
    pattern: the gait people would program first)."""
    return pattern_phases("tripod", [leg.base_xyz[:2] for leg in problem.legs])


def evaluate_textbook(problem: GaitProblem, ex: ExactGait, phases, period: float, stride: float,
                      samples: int) -> GaitEvaluation:
    """The textbook gait with ``phases`` through the exact model on ``samples`` points of a cycle: foot forces by
    least squares, corrected into the friction cones where that is possible."""
    t = np.linspace(0.0, period, samples)
    mo = textbook_motion(problem, list(phases), t, period, stride)
    f = ex.balance_forces(mo.body, mo.q, mo.qd, mo.qdd, mo.stance)
    # the least-squares distribution, moved into the friction cones where it leaves them and they allow it: the
    # textbook gait with the best forces its motion admits
    f = ex.admissible_forces(mo.body, mo.q, mo.qd, mo.qdd, mo.stance, f, np.where(mo.stance, 1.0, 0.0))
    return ex.evaluate(t, mo.body, mo.q, mo.qd, mo.qdd, f, mo.stance, stride)


def initial_guess(tr: GaitTranscription, ex: ExactGait) -> np.ndarray:
    """The textbook gait with the problem's own schedule at the transcription's points."""
    p = tr.problem
    T = tr.T0
    stride = p.stride if p.stride is not None else p.speed * T
    t = tr.scheme.times(tr.N, T)
    mo = textbook_motion(p, list(p.phases), t, T, stride)
    f = ex.balance_forces(mo.body, mo.q, mo.qd, mo.qdd, mo.stance)
    f[2] = np.where(mo.stance, np.maximum(f[2], p.min_normal_force), 0.0)
    feet = ex.evaluate(t, mo.body, mo.q, mo.qd, mo.qdd, f, mo.stance, stride).feet
    return tr.pack_guess(mo.body[0:6], mo.body[6:12], mo.body[12:18], mo.q, mo.qd, mo.qdd, f, feet, T)


def solution_guess(tr: GaitTranscription, sol: GaitSolution) -> np.ndarray:
    """A previous solution of the same grid as the initial point (the endurance bisection's warm start)."""
    return tr.pack_guess(sol.pose, sol.pose_rate, sol.pose_acc, sol.q, sol.qd, sol.qdd, sol.forces, sol.feet,
                         sol.period)


def solve_gait(problem: GaitProblem, ex: ExactGait, warm: GaitSolution | None = None, verbose: bool = False,
               progress: bool = True) -> tuple[GaitSolution, GaitEvaluation, GaitVerification]:
    """Build, solve (from the textbook gait or ``warm``), evaluate and verify one gait problem. Raises
    :class:`~crabster_plan.io.errors.SolveError` when IPOPT fails."""
    tr = GaitTranscription(problem)
    x0 = initial_guess(tr, ex) if warm is None else solution_guess(tr, warm)
    sol = tr.solve(x0, verbose=verbose, progress=progress)
    mo, f = sample_solution(sol, problem.samples_per_interval)
    # the collocation's forces hold the body at the points; between them the interpolated motion needs their
    # least correction (the forces jump at the contact switches, the motion is smooth), inside the cones where
    # one exists
    fb = ex.admissible_forces(mo.body, mo.q, mo.qd, mo.qdd, mo.stance, f, force_floor(problem, mo.t / sol.period))
    ev = ex.evaluate(mo.t, mo.body, mo.q, mo.qd, mo.qdd, fb, mo.stance, sol.stride)
    correction = float(np.max(np.linalg.norm(fb - f, axis=0)))
    return sol, ev, verify_gait(problem, ev, weight_in_water(problem.robot), force_correction=correction,
                                force_floor=force_floor(problem, mo.t / sol.period))


def with_head_current(problem: GaitProblem, speed: float) -> GaitProblem:
    """The problem in a current of ``speed`` [m/s] from ahead of the heading."""
    bearing = math.degrees(problem.heading)
    env = replace(problem.environment, current_world=tuple(float(v) for v in current_from(speed, bearing)))
    return replace(problem, environment=env)


def _holds(ev: GaitEvaluation, problem: GaitProblem, floor: np.ndarray) -> tuple[bool, str]:
    """A gait walks in its current when no foot slides or lets go (a loaded foot, ``floor`` > 0, keeps a positive
    normal force), no joint saturates and it does not tip over."""
    use = float(np.max(np.where(ev.stance, ev.friction_usage, 0.0)))
    tq = max(float(np.max(v)) for v in ev.torque_ratio.values())
    env = max(float(np.max(v)) for v in ev.envelope_ratio.values())
    tol = problem.limit_tol  # as the verification: an optimised gait uses its friction budget to the bound
    if use > 1.0 + tol:
        return False, f"a foot slides (friction usage {use:.3f})"
    if tq > 1.0 + tol or env > 1.0 + tol:
        return False, f"a joint saturates (torque {tq:.2f}, envelope {env:.2f} of the limits)"
    loaded = ev.stance & (floor > 0)
    if np.any(ev.normal_force[loaded] <= 0):
        return False, "a stance foot lifts off"
    if np.nanmin(ev.tipover_margin) < 0:
        return False, "it tips over"
    return True, ""


def rebalanced(problem: GaitProblem, ex: ExactGait, ev: GaitEvaluation, floor: np.ndarray, k: float = 1.0
               ) -> GaitEvaluation:
    """The cycle of ``ev`` through the exact model of ``ex`` (its current may differ from the one ``ev`` was
    planned in) and run ``k`` times faster (period ``T / k``, speed ``k v``: one path of the body and all joints
    with a common time scaling, so the stance feet stay on their places), with the admissible foot forces that
    balance it nearest to those of ``ev`` (:meth:`~crabster_plan.gait.evaluate.ExactGait.admissible_forces`;
    ``floor`` (L, K) the least normal forces as a fraction of ``f_min``)."""
    t = ev.t / k
    body = np.vstack([ev.pose, ev.pose_rate * k, ev.pose_acc * k * k])
    qd = {n: v * k for n, v in ev.qd.items()}
    qdd = {n: v * k * k for n, v in ev.qdd.items()}
    f = ex.admissible_forces(body, ev.q, qd, qdd, ev.stance, ev.forces, floor)
    return ex.evaluate(t, body, ev.q, qd, qdd, f, ev.stance, ev.stride)


ENDURANCE_MAX_ITER = 100  # IPOPT iterations per trial current of the optimised gait's bisection
# a trial's wall time, in multiples of what ENDURANCE_MAX_ITER iterations of the gait's own solve took: a re-plan
# in a current it cannot walk in can reach near-singular KKT systems whose factorisations slow a hundredfold (a
# wave's trial took 10 min for 58 iterations); such a trial is reported as no gait found, not waited for. A trial
# that ends by itself within the budget is unaffected, so the bisection's answer depends on the machine's speed only
# through trials that would have stalled
ENDURANCE_TIME_FACTOR = 4.0


def endurance(problem: GaitProblem, ex_of, sol: GaitSolution, base: GaitEvaluation | None,
              progress: bool = True) -> dict:
    """The strongest current from ahead [m/s] each gait walks in, by bisection up to ``problem.endurance``'s
    speed and tolerance, until a foot slides or lets go, a joint saturates or the robot tips over:

    - the optimised gait is re-planned at each trial current (warm-started from the last gait that held, at
      most :data:`ENDURANCE_MAX_ITER` IPOPT iterations, and :data:`ENDURANCE_TIME_FACTOR` times the wall time
      as many of the gait's own solve took) and must pass the verification: the strongest current
      the planner finds a gait for, from the problem's own current (where it was just verified) up;
    - the textbook tripod is the same motion in each current, its foot forces re-balanced admissibly
      (:func:`rebalanced`)."""
    vmax, tol = problem.endurance
    out: dict = {"tolerance_m_s": tol}

    def step_of(name: str):
        def step(v: float, ok: bool, msg: str) -> None:
            if progress:
                print(f"  endurance ({name}): {v:.3f} m/s {'walks' if ok else 'fails: ' + msg}", file=sys.stderr,
                      flush=True)
        return step

    warm = {"sol": sol}

    budget = max(60.0, ENDURANCE_TIME_FACTOR * ENDURANCE_MAX_ITER * sol.solve_time / max(sol.iterations, 1))

    def opt_holds(v: float):
        pv = replace(with_head_current(problem, v), ipopt={**problem.ipopt, "max_iter": ENDURANCE_MAX_ITER,
                                                           "max_wall_time": budget})
        try:
            s, _ev, ver = solve_gait(pv, ex_of(pv), warm=warm["sol"], progress=False)
        except SolveError as exc:
            return False, f"no gait found ({exc.status})"
        if not ver.passed:
            return False, "; ".join(ver.reasons)
        warm["sol"] = s
        return True, ""

    v0 = float(np.linalg.norm(problem.environment.current_world))
    v, why = largest_admissible(opt_holds, v0, vmax, tol, step_of("optimised"))
    out["optimised_m_s"], out["optimised_limit"] = v, why or f"holds up to the study's {vmax:g} m/s"
    if base is not None:
        floor = np.where(base.stance, 1.0, 0.0)

        def base_holds(v: float):
            pv = with_head_current(problem, v)
            return _holds(rebalanced(pv, ex_of(pv), base, floor), pv, floor)

        v, why = largest_admissible(base_holds, 0.0, vmax, tol, step_of("textbook tripod"))
        out["baseline_m_s"], out["baseline_limit"] = v, why or f"holds up to the study's {vmax:g} m/s"
    return out


def fastest_cycle(problem: GaitProblem, ex: ExactGait, ev: GaitEvaluation, floor: np.ndarray, k_max: float = 4.0,
                  tol: float = 0.01) -> dict:
    """The largest time scaling ``k <= k_max`` (bisection to ``tol``) at which the cycle still walks (no foot
    slides or lifts, no joint beyond its torque, speed or torque-speed limits, no tip-over): how much faster the
    actuators and the seabed let this gait's path be walked. TOPP-RA is not used here: a gait's contact forces
    are not a function of the path's speed alone (they are distributed among the stance feet), so every trial
    scaling is re-balanced and checked with the exact model instead."""

    def holds(k: float) -> tuple[bool, str]:
        evk = rebalanced(problem, ex, ev, floor, k)
        ok, why = _holds(evk, problem, floor)
        if ok:
            sp = max(float(np.max(np.abs(evk.qd[leg.name]) / problem.velocity_bounds[leg.name][:, None]))
                     for leg in problem.legs)
            if sp > 1.0 + problem.limit_tol:
                return False, f"a joint reaches its speed limit ({sp:.2f})"
        return ok, why

    ok, msg = holds(1.0)
    if not ok:
        return {"scale": float("nan"), "limit": f"the cycle itself does not walk: {msg}"}
    lo, why = largest_admissible(holds, 1.0, k_max, tol)
    why = why or f"still walks at {k_max:g} x"
    T = ev.period
    return {"scale": lo, "period_s": T / lo, "speed_m_s": ev.stride * lo / T, "limit": why}


# ---- export ---------------------------------------------------------------------------------------------------------
def _csv(header: list[str], rows: np.ndarray) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows.T:
        w.writerow([f"{v:.10g}" for v in r])
    return buf.getvalue()


def summary(ev: GaitEvaluation) -> dict:
    """The key figures of an evaluated cycle (JSON-ready)."""
    return {"cost_of_transport_J_m": ev.cost_of_transport, "mean_electrical_power_W": ev.mean(ev.electrical_power),
            "mean_drag_power_W": ev.mean(ev.drag_power), "speed_m_s": ev.speed, "stride_m": ev.stride,
            "period_s": ev.period,
            "peak_torque_ratio": max(float(np.max(v)) for v in ev.torque_ratio.values()),
            "peak_envelope_ratio": max(float(np.max(v)) for v in ev.envelope_ratio.values()),
            "peak_friction_usage": float(np.max(np.where(ev.stance, ev.friction_usage, 0.0))),
            "min_tipover_margin_m": float(np.nanmin(ev.tipover_margin)),
            "peak_normal_force_N": float(np.max(ev.normal_force)),
            "mean_body_height_m": ev.mean(ev.pose[2])}


def export_gait(problem: GaitProblem, sol: GaitSolution, ev: GaitEvaluation, ver: GaitVerification, out: Path,
                base: GaitEvaluation | None, endur: dict | None, formats: Sequence[str],
                fastest: dict | None = None) -> None:
    p = problem
    names = [jn for leg in p.legs for jn in p.robot.joint_ids(leg.name)]
    Q = np.vstack([ev.q[leg.name] for leg in p.legs])
    V = np.vstack([ev.qd[leg.name] for leg in p.legs])
    A = np.vstack([ev.qdd[leg.name] for leg in p.legs])
    TAU = np.vstack([ev.tau[leg.name] for leg in p.legs])
    header = ["t"] + [f"{kind}.{n}" for kind in ("q", "qd", "qdd", "tau") for n in names]
    table = _csv(header, np.vstack([ev.t, Q, V, A, TAU]))
    arrays = {"t": ev.t, "pose": ev.pose, "pose_rate": ev.pose_rate, "pose_acc": ev.pose_acc, "feet": ev.feet,
              "forces": ev.forces, "stance": ev.stance, "body_residual": ev.body_residual, "joint_names": names,
              "q": Q, "qd": V, "qdd": A, "tau": TAU, "knot_t": sol.t, "knot_pose": sol.pose,
              "knot_pose_rate": sol.pose_rate, "knot_pose_acc": sol.pose_acc, "knot_forces": sol.forces}
    for leg in p.legs:
        arrays.update({f"knot_q.{leg.name}": sol.q[leg.name], f"knot_qd.{leg.name}": sol.qd[leg.name],
                       f"knot_qdd.{leg.name}": sol.qdd[leg.name]})
    meta = {"problem": p.name, "problem_file": p.file, "problem_sha256": p.file_sha256, "robot": p.robot.name,
            "legs": p.leg_names, "pattern": p.pattern,
            "phases": {leg.name: {"duty": ph.duty, "phase": ph.phase} for leg, ph in zip(p.legs, p.phases,
                                                                                          strict=True)},
            "current_m_s": list(map(float, p.environment.current_world)), "verified": ver.passed,
            "verification": {"reasons": list(ver.reasons), **ver.figures}, "period_s": sol.period,
            "stride_m": sol.stride, "exact": summary(ev), "versions": version_info(),
            "solver": {"status": sol.status, "iterations": sol.iterations, "objective": sol.objective,
                       "solve_time_s": sol.solve_time, "build_time_s": sol.build_time, "scheme": sol.scheme.name,
                       "intervals": p.intervals, "nlp_quadrature": p.quadrature.label, "smoothing_eps_m_s": p.eps,
                       "nlp_mean_power_W": sol.mean_power, "max_defect": sol.max_defect}}
    if base is not None:
        meta["baseline"] = summary(base)
        s_opt, s_base = summary(ev), summary(base)
        meta["saving"] = {k: 1 - s_opt[k] / s_base[k] for k in ("cost_of_transport_J_m", "peak_torque_ratio")}
    if endur is not None:
        meta["endurance"] = endur
    if fastest is not None:
        meta["fastest_cycle"] = fastest
    msg = JointTrajectoryMessage(ev.t, tuple(names), Q, V, A, TAU)
    write_trajectory(out, "gait", ver.passed, formats, table=table, arrays=arrays, message=msg,
                     topic=topic_of(p.robot.name), metadata={"problem": p.name, "trajectory": "gait, one cycle"},
                     json_file=("gait.json", meta))
    write_text_atomic(out / "body.csv", _csv(
        ["t", "x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad", "vx_m_s", "vy_m_s", "vz_m_s", "droll_rad_s",
         "dpitch_rad_s", "dyaw_rad_s", "residual_Fx_N", "residual_Fy_N", "residual_Fz_N", "residual_Mx_N_m",
         "residual_My_N_m", "residual_Mz_N_m"], np.vstack([ev.t, ev.pose, ev.pose_rate, ev.body_residual])))
    for i, leg in enumerate(p.legs):
        jn = leg.joint_names
        head = ["t", *(f"{k}.{n}" for k in ("q", "qd", "qdd", "tau") for n in jn),
                "f_x_N", "f_y_N", "f_z_N", "foot_x_m", "foot_y_m", "foot_z_m", "stance"]
        write_text_atomic(out / "legs" / f"{leg.name}.csv", _csv(head, np.vstack([
            ev.t, ev.q[leg.name], ev.qd[leg.name], ev.qdd[leg.name], ev.tau[leg.name], ev.forces[:, i],
            ev.feet[:, i], ev.stance[i].astype(float)])))


GAIT_DRAWINGS = ("curves", "postures", "animation")
"""The groups of a gait's figures, each drawn by one call of :func:`_draw` (in a child process of its own)."""


def draw_gait(draw: Drawing, out: Path, problem: GaitProblem, ev: GaitEvaluation, base: GaitEvaluation | None
              ) -> list[Path]:
    """Every figure of a gait into ``out`` (the figures of :data:`~crabster_plan.gait.plots.GAIT_FIGURES`, the
    textbook tripod's curves where ``base`` is given, and ``animation.gif`` of one cycle), submitted to ``draw``
    (they are written when it joins): the one drawing path of ``crabster-plan gait`` and of ``crabster-plan plot``.
    Returns the paths they write."""
    from crabster_plan.gait.plots import GAIT_FIGURES

    for which in GAIT_DRAWINGS:
        draw.submit(f"the gait's {which}", _draw, out, problem, ev, base, which)
    return [*(out / f"{nm}.png" for nm in GAIT_FIGURES), out / "animation.gif"]


def _draw(out: Path, problem: GaitProblem, ev: GaitEvaluation, base: GaitEvaluation | None, which: str) -> None:
    from crabster_plan.gait.frames import gait_frames, posture_frames
    from crabster_plan.gait.plots import GAIT_FIGURES, gait_figures

    legs = {leg.name: LegModel(problem.robot, leg) for leg in problem.legs}
    if which == "animation":
        from crabster_plan.io.animation import write_animation
        write_animation(gait_frames(problem.robot, legs, ev, frames=min(60, ev.t.size - 1),
                                    title=problem.name), out / "animation.gif", fps=10.0)
        return
    names = {leg.name: leg.joint_names for leg in problem.legs}
    post = posture_frames(problem.robot, legs, ev, title=problem.name) if which == "postures" else None
    only = ("postures",) if which == "postures" else tuple(nm for nm in GAIT_FIGURES if nm != "postures")
    gait_figures(out, ev, base, title=problem.name, postures=post, joint_names=names, only=only)


# ---- the figures again, from an output folder ------------------------------------------------------------------
def load_exported_gait(problem: GaitProblem, folder: Path) -> tuple[dict, dict[str, np.ndarray]]:
    """``gait.json`` and the fine-grid arrays of ``gait.npz`` (or ``gait_UNVERIFIED.npz``) a gait run of
    ``problem`` exported into ``folder`` (:func:`export_gait`), checked against the problem's legs and joints; a
    missing, corrupt or foreign one is an :class:`~crabster_plan.io.errors.InputError` naming the file."""
    record = folder / "gait.json"
    meta = read_record(record, f"the gait.json of a crabster-plan gait run of {problem.name}")
    npz = next((folder / f"{s}.npz" for s in ("gait", "gait_UNVERIFIED") if (folder / f"{s}.npz").exists()),
               folder / "gait.npz")
    expected = f"expected the gait.npz of a crabster-plan gait run of {problem.name}"
    names = [jn for leg in problem.legs for jn in problem.robot.joint_ids(leg.name)]
    try:
        with np.load(npz) as z:
            arrays = {k: z[k] for k in ("t", "pose", "pose_rate", "pose_acc", "forces", "stance", "q", "qd", "qdd",
                                        "tau", "joint_names")}
    except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile) as exc:
        # a run whose --format left out npz exported no arrays to redraw from
        raise InputError(str(npz), None, f"{expected} ({exc})") from None
    K, L = arrays["t"].shape[0] if arrays["t"].ndim == 1 else 0, len(problem.legs)
    shapes = {"t": (K,), "pose": (6, K), "pose_rate": (6, K), "pose_acc": (6, K), "forces": (3, L, K),
              "stance": (L, K), "q": (len(names), K), "qd": (len(names), K), "qdd": (len(names), K),
              "tau": (len(names), K)}
    bad = next((k for k, sh in shapes.items() if arrays[k].shape != sh), None)
    if bad is not None or K < 2 or list(map(str, arrays["joint_names"])) != names:
        what = f"{bad} of shape {shapes[bad]}" if bad is not None else \
            f"the joints {', '.join(names)} on 2 samples or more"
        raise InputError(str(npz), bad, f"{expected}: {what} (the legs {', '.join(problem.leg_names)} of "
                         f"{problem.file})")
    for key, what in (("stride_m", "stride [m]"), ("period_s", "period [s]")):
        v = meta.get(key)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise InputError(str(record), key, f"expected the gait's {what}, a positive number")
    return meta, arrays


def exported_evaluation(ex: ExactGait, meta: dict, arrays: dict[str, np.ndarray]) -> GaitEvaluation:
    """The gait a run exported (:func:`load_exported_gait`) through the exact model of ``ex`` again:
    ``gait.npz``'s fine grid (times [s], the body's pose, rates and accelerations, every joint's q, qd, qdd, the
    admissible foot forces [N, world] and the contact states) and ``gait.json``'s stride [m] into
    :meth:`~crabster_plan.gait.evaluate.ExactGait.evaluate`, as the run evaluated them: the torques, powers,
    margins and clearances the figures draw and the export holds only in part (its ``tau`` is the same numbers)."""
    rows, q, qd, qdd = 0, {}, {}, {}
    for leg in ex.problem.legs:
        sl = slice(rows, rows + leg.dof)
        q[leg.name], qd[leg.name], qdd[leg.name] = arrays["q"][sl], arrays["qd"][sl], arrays["qdd"][sl]
        rows += leg.dof
    body = np.vstack([arrays["pose"], arrays["pose_rate"], arrays["pose_acc"]])
    return ex.evaluate(arrays["t"], body, q, qd, qdd, arrays["forces"], arrays["stance"].astype(bool),
                       float(meta["stride_m"]))


def redraw_gait(problem: GaitProblem, folder: Path, out_dir: Path, progress: bool = True) -> list[Path]:
    """Every figure a gait run drew into ``folder`` (:func:`draw_gait`), drawn again into ``out_dir`` by the same
    function from the exported gait (:func:`load_exported_gait`, :func:`exported_evaluation`), with the textbook
    tripod where the run had one (``gait.json`` ``baseline``). The tripod's motion and forces are not exported:
    they follow from the run's period, stride and samples, evaluated again as the run did
    (:func:`evaluate_textbook`). Returns the paths."""
    meta, arrays = load_exported_gait(problem, folder)  # bad input found before any work
    phase(f"{problem.name}: evaluating the exported gait with the exact model", progress)
    ex = ExactGait(problem)
    ev = exported_evaluation(ex, meta, arrays)
    base = None
    if "baseline" in meta:
        phase(f"{problem.name}: evaluating the textbook tripod", progress)
        base = evaluate_textbook(problem, ex, baseline_phases(problem), float(meta["period_s"]),
                                 float(meta["stride_m"]), ev.t.size)
    phase(f"{problem.name}: plotting", progress)
    with Drawing() as draw:
        return draw_gait(draw, out_dir, problem, ev, base)


def report_text(run: GaitRun) -> str:
    s = summary(run.evaluation)
    lines = [f"{run.problem.name}: {'verified' if run.verification.passed else 'NOT verified'}; cost of transport "
             f"{s['cost_of_transport_J_m']:.4g} J/m ({s['mean_electrical_power_W']:.4g} W at {s['speed_m_s']:.3g} "
             f"m/s), peak torque {s['peak_torque_ratio']:.3f} of the limits, friction usage "
             f"{s['peak_friction_usage']:.3f}, tip-over margin {s['min_tipover_margin_m']:.3f} m; IPOPT "
             f"{run.solution.iterations} iterations, {run.solution.solve_time:.1f} s"]
    if run.baseline is not None:
        b = summary(run.baseline)
        lines.append(f"  textbook tripod: {b['cost_of_transport_J_m']:.4g} J/m, peak torque "
                     f"{b['peak_torque_ratio']:.3f}, friction usage {b['peak_friction_usage']:.3f}")
    if run.fastest is not None and math.isfinite(run.fastest.get("scale", float("nan"))):
        f = run.fastest
        lines.append(f"  the same path walks up to {f['scale']:.2f} x faster ({f['speed_m_s']:.3g} m/s, period "
                     f"{f['period_s']:.2f} s) before {f['limit']}")
    if run.endurance is not None:
        e = run.endurance
        lines.append("  strongest head current (optimised: re-planned; textbook: as it is): " + ", ".join(
            f"{label} {e[k + '_m_s']:.3f} m/s ({e[k + '_limit']})"
            for k, label in (("optimised", "optimised"), ("baseline", "textbook")) if k + "_m_s" in e))
    return "\n".join(lines)


def run_gait(problem_path: str, out_dir: str | None, plots: bool = True, baseline: bool = True,
             endurance_study: bool = True, verbose: bool = False, progress: bool = True,
             intervals: int | None = None, shown_dir: str | None = None,
             formats: Sequence[str] = DEFAULT_FORMATS) -> GaitRun:
    """Solve, verify, compare, export and draw one gait problem (module docstring). Raises
    :class:`~crabster_plan.io.errors.SolveError`, or :class:`~crabster_plan.io.errors.VerificationError` after
    writing the UNVERIFIED export."""
    problem = load_gait_problem(problem_path, intervals=intervals)
    folder = None if out_dir is None else OutputFolder(out_dir, files=GAIT_FILES, folders=("legs",),
                                                       markers=GAIT_MARKERS, command="gait")
    shown = shown_dir or out_dir
    cache: dict = {}

    def ex_of(p: GaitProblem) -> ExactGait:
        key = tuple(p.environment.current_world)
        if key not in cache:
            cache[key] = ExactGait(p)
        return cache[key]

    ex = ex_of(problem)
    phase(f"{problem.name}: building the NLP and the textbook guess, solving ({problem.intervals} intervals)",
          progress)
    sol, ev, ver = solve_gait(problem, ex, verbose=verbose, progress=progress)
    samples = ev.t.size
    base = None
    if baseline and problem.baseline:
        phase(f"{problem.name}: evaluating the textbook tripod", progress)
        base = evaluate_textbook(problem, ex, baseline_phases(problem), sol.period, sol.stride, samples)
    floor = force_floor(problem, ev.t / ev.period)
    phase(f"{problem.name}: the fastest walk of this cycle's path (common time scaling)", progress)
    fastest = fastest_cycle(problem, ex, ev, floor)
    endur = None
    if endurance_study and problem.endurance is not None:
        phase(f"{problem.name}: the strongest head current each gait walks in (bisection)", progress)
        endur = endurance(problem, ex_of, sol, base, progress)
    run = GaitRun(problem, sol, ev, ver, base, endur, fastest)
    if folder is not None:
        with folder as out, Drawing() as draw:
            if plots:
                phase(f"{problem.name}: plotting", progress)
                draw_gait(draw, out, problem, ev, base)
            phase(f"{problem.name}: exporting", progress)
            export_gait(problem, sol, ev, ver, out, base, endur, formats, fastest)
    finish_run("gait", problem.file, report_text(run) if progress else None,
               [] if ver.passed else ver.reasons, shown if out_dir else None, formats)
    return run



def run_gaits(problem_paths: list[str], out_dir: str, plots: bool = True, baseline: bool = True,
              endurance_study: bool = True, verbose: bool = False, progress: bool = True,
              intervals: int | None = None, formats: Sequence[str] = DEFAULT_FORMATS) -> Path:
    """:func:`run_gait` for each problem into ``out_dir/<problem name>/``, then ``out_dir/summary.md`` and
    ``summary.csv``: per problem the optimised gait and the textbook tripod through the exact model, the savings,
    the strongest head current and the fastest common time scaling. Every problem is attempted; the first failure
    is raised after the table of the others is written. ``out_dir`` as a whole is one transaction
    (:func:`~crabster_plan.io.atomic.run_several`), as ``crabster-plan stroke``'s."""
    names = [load_gait_problem(path, intervals=intervals).name for path in problem_paths]

    def run_one(path: str, out: str, shown: str) -> GaitRun:
        return run_gait(path, out, plots=plots, baseline=baseline, endurance_study=endurance_study, verbose=verbose,
                        progress=progress, intervals=intervals, shown_dir=shown, formats=formats)

    return run_several("gait", problem_paths, names, out_dir, run_one, write_gait_summary, intervals)


def write_gait_summary(runs: list[GaitRun], out: Path, command: str, failed: Sequence[str] = ()) -> Path:
    """``summary.md`` and ``summary.csv`` of several gait runs (:func:`run_gaits`)."""
    head = ["problem", "gait", "current_m_s", "from_deg", "verified", "cost_of_transport_J_m", "mean_power_W",
            "peak_torque_ratio", "peak_envelope_ratio", "peak_friction_usage", "min_tipover_margin_m",
            "strongest_head_current_m_s", "fastest_scale"]
    md = ["# Walking gaits in a current: optimised vs the textbook tripod", "",
          "Every figure from the exact model (recommended quadrature, exact speeds) on the fine grid of one cycle. "
          "Textbook tripod: constant height and speed, feet on cycloids, least-squares foot forces (moved into the "
          f"friction cones where its motion allows), the same speed and period. Regenerate with `{command}`.", "",
          "| problem | gait | verified | cost of transport [J/m] | mean electrical power [W] | peak torque / limit | "
          "peak friction usage | least tip-over margin [m] | strongest head current [m/s] | fastest (x) |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    rows = []
    for run in runs:
        p = run.problem
        cur = np.asarray(p.environment.current_world, float)
        speed = float(np.linalg.norm(cur))
        bearing = float(np.degrees(np.arctan2(-cur[1], -cur[0]))) % 360 if speed > 0 else 0.0
        for label, ev in ((p.pattern or "per leg", run.evaluation), ("textbook tripod", run.baseline)):
            if ev is None:
                continue
            s = summary(ev)
            opt = ev is run.evaluation
            e = run.endurance or {}
            strong = e.get("optimised_m_s" if opt else "baseline_m_s")
            fast = run.fastest.get("scale") if (opt and run.fastest) else None
            md.append(f"| {p.name} | {label} | {('yes' if run.verification.passed else 'NO') if opt else ''} | "
                      f"{s['cost_of_transport_J_m']:.4g} | {s['mean_electrical_power_W']:.4g} | "
                      f"{s['peak_torque_ratio']:.3f} | {s['peak_friction_usage']:.3f} | "
                      f"{s['min_tipover_margin_m']:.3f} | {'' if strong is None else f'{strong:.2f}'} | "
                      f"{'' if fast is None else f'{fast:.2f}'} |")
            rows.append([p.name, label, f"{speed:.10g}", f"{bearing:.10g}", str(run.verification.passed) if opt else "",
                         *(f"{s[k]:.10g}" for k in ("cost_of_transport_J_m", "mean_electrical_power_W",
                                                     "peak_torque_ratio", "peak_envelope_ratio",
                                                     "peak_friction_usage", "min_tipover_margin_m")),
                         "" if strong is None else f"{strong:.10g}", "" if fast is None else f"{fast:.10g}"])
    md += ["", "## Savings over the textbook tripod", ""]
    for run in runs:
        if run.baseline is None:
            continue
        o, b = summary(run.evaluation), summary(run.baseline)
        save = 1 - o["cost_of_transport_J_m"] / b["cost_of_transport_J_m"]
        md.append(f"- **{run.problem.name}**: cost of transport {o['cost_of_transport_J_m']:.4g} vs "
                  f"{b['cost_of_transport_J_m']:.4g} J/m ({save:.0%} less), peak torque {o['peak_torque_ratio']:.2f} "
                  f"vs {b['peak_torque_ratio']:.2f} of the limits, "
                  f"friction usage {o['peak_friction_usage']:.2f} vs {b['peak_friction_usage']:.2f}")
        if run.endurance and "baseline_m_s" in run.endurance:
            e = run.endurance
            md.append(f"  - strongest head current (the optimised gait re-planned, the textbook one as it is): "
                      f"{e['optimised_m_s']:.2f} m/s optimised "
                      f"({e['optimised_limit']}) vs {e['baseline_m_s']:.2f} m/s textbook ({e['baseline_limit']})")
    if failed:
        md += ["", "## Not in the table (this run)", "", *(f"- {m}" for m in failed)]
    write_text_atomic(out / "summary.csv", _csv_rows(head, rows))
    return write_text_atomic(out / "summary.md", "\n".join(md) + "\n")


def _csv_rows(header: list[str], rows: list[list[str]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()
