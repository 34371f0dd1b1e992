"""The planning chain as the command line runs it: problem -> solve -> verify -> export -> plots.

One run, one output folder (:class:`crabster_plan.atomic.OutputFolder`): everything is computed, written into a
hidden temporary sibling of the folder and moved into place in one step, replacing the previous folder only
then. A solver failure, an error or Ctrl-C leaves an existing output folder byte-identical; a trajectory that
fails verification is a complete run of its own: the folder then holds only its files (``trajectory_UNVERIFIED.*``,
``solution.json`` with ``"verified": false``) and the command exits with code 3.
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path

import casadi as ca
import numpy as np

from crabster_plan.io.atomic import OutputFolder, phase, write_text_atomic
from crabster_plan.io.drawing import Drawing, import_early
from crabster_plan.io.errors import CrabsterError, InputError, SolveError, VerificationError
from crabster_plan.io.frames import ANIMATION_FILES, Frames
from crabster_plan.io.jobs import run_jobs
from crabster_plan.model.actuators import envelope_ratio
from crabster_plan.model.hydrodynamics import RECOMMENDED
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.points import leg_points_body
from crabster_plan.motion.export import DEFAULT_FORMATS, trajectory_files, unverified_file
from crabster_plan.motion.frames import leg_frames, scene
from crabster_plan.motion.simulate import prefetch_dynamics
from crabster_plan.motion.trajectory import Trajectory, quintic_rest_to_rest
from crabster_plan.plan.export import export, export_retimed, load_warm_start, verification_outputs
from crabster_plan.plan.problem import ObjectiveTerm, PlanProblem, load_problem
from crabster_plan.plan.transcription import Solution, Transcription, collocation_points, end_postures
from crabster_plan.plan.verify import Verification, verify


def trajectory_of(sol: Solution) -> Trajectory:
    return Trajectory(sol.t, sol.q, sol.qd, sol.qdd, sol.problem.leg.joint_names)


def leg_postures(problem: PlanProblem, traj: Trajectory, count: int = 9) -> tuple[np.ndarray, np.ndarray]:
    """Frame origins (count, 3, n+1) [m, body frame] of the leg at ``count`` evenly spaced times."""
    model = LegModel(problem.robot, problem.leg, RECOMMENDED, water=problem.water)
    q = ca.SX.sym("q", model.n)
    f = ca.Function("origins", [q], [leg_points_body(model, q, "frames")])
    times = np.linspace(traj.t[0], traj.t[-1], count)
    qs, _, _ = traj.sample(times)
    return np.array([np.asarray(f(qs[:, k])) for k in range(count)]), times


def animation_frames(problem: PlanProblem, traj: Trajectory, count: int) -> Frames:
    """The plan at ``count`` evenly spaced times from start to end, for :mod:`crabster_plan.io.animation`: the
    leg's stick and its net hydrodynamic force (``force_body`` of the exact model's ``fluid_torque``, the flow
    of the still body), the body at rest at the world origin with the problem's attitude, the seabed plane
    ``z = seabed_z`` of the body frame."""
    model = LegModel(problem.robot, problem.leg, RECOMMENDED, water=problem.water)
    times = np.linspace(traj.t[0], traj.t[-1], count)
    q, qd, _ = traj.sample(times)
    force = model.evaluate_fluid(q, qd, problem.environment.flow)["force_body"]
    R = np.asarray(problem.environment.rotation, float)
    return Frames(title=problem.name, subtitle=f"plan of leg {problem.leg.name}, {traj.t[-1] - traj.t[0]:.3g} s",
                  t=times - times[0], duration=float(traj.t[-1] - traj.t[0]), legs=(leg_frames(model, q, force),),
                  body_position=np.zeros((count, 3)), body_rotation=np.repeat(R[None], count, axis=0),
                  body_velocity=np.zeros((count, 3)), **scene(problem.robot, problem.environment, problem.seabed_z))


# the plan's figures in two groups of about equal drawing time, each drawn in its own child process
PLAN_FIGURE_GROUPS = {"motion": ("joints", "water_power"), "breakdown": ("torque_breakdown", "postures")}


def write_plots(problem: PlanProblem, traj: Trajectory, verification: Verification, out_dir: Path,
                group: str | None = None) -> list[Path]:
    """The plan's figures (``group`` one of :data:`PLAN_FIGURE_GROUPS`, or None for all) into ``out_dir``."""
    from crabster_plan.io.figures import plot_stick_strip
    from crabster_plan.plan.plots import plot_trajectory

    names = [f for g in PLAN_FIGURE_GROUPS.values() for f in g] if group is None else PLAN_FIGURE_GROUPS[group]
    arrays = dict(verification_outputs(problem, verification))
    if has_actuators(problem):
        arrays["envelope_ratio"] = envelope_ratio(problem.leg, arrays["tau"], arrays["qd"])
    paths = plot_trajectory(out_dir, arrays, traj.joint_names, problem.name, knot_t=traj.t,
                            limits={"torque": problem.torque_bounds, "velocity": problem.velocity_bounds},
                            only=names)
    if "postures" in names:
        pts, times = leg_postures(problem, traj)
        paths.append(plot_stick_strip(out_dir / "postures.png", pts, times, problem.name, problem.seabed_z))
    return paths


def has_actuators(problem: PlanProblem) -> bool:
    return all(j.actuator is not None for j in problem.leg.joints)


def retime_path(model: LegModel, knots_q: np.ndarray, flow, gravity, out_dir: Path, duration: float | None,
                gridpoints: int, dt: float | None, envelope: bool = True, plots: bool = True,
                meta: dict | None = None, torque_limits=None, velocity_limits=None, draw: Drawing | None = None,
                formats: Sequence[str] = DEFAULT_FORMATS, export: bool = True):
    """Retime the path through ``knots_q`` (n x K) with TOPP-RA and the exact model; export it in ``formats``
    and plot it. ``torque_limits`` [N m] and ``velocity_limits`` [rad/s] (n,) tighten the actuators' limits (a
    problem's ``bounds``; ``inf`` where the problem sets none). ``draw``: where the figures are drawn (default:
    here). ``export`` False: only the figures (``plot`` redrawing a solve folder)."""
    from crabster_plan.motion.retime import retime

    res = retime(model, knots_q, flow=flow, gravity=gravity, duration=duration, gridpoints=gridpoints,
                 envelope=envelope, torque_limits=torque_limits, velocity_limits=velocity_limits)
    if export:
        export_retimed(model, res, flow, gravity, out_dir, dt=dt, meta=meta, formats=formats)
    if plots:
        draw = draw or Drawing(parallel=False)
        meta = meta or {}
        title = meta.get("problem_name") or Path(str(meta.get("source", ""))).name
        for figure in RETIME_FIGURES:  # one child each: they are drawn after the retiming
            draw.submit(f"the retimed path's figure {figure}", _plot_retime, out_dir, res, model.leg.joint_names,
                        title, (figure,))
    s = res.summary()
    print(f"  retimed ({gridpoints} grid points): {res.duration:.4g} s (fastest {res.minimum_duration:.4g} s); "
          f"worst ratios torque {_ratio(s['worst_torque_ratio'])}, speed {_ratio(s['worst_speed_ratio'])}"
          + (f", envelope {s['worst_envelope_ratio']:.4f}" if s["worst_envelope_ratio"] is not None else "")
          + ("" if res.valid else f"; FAILED: {'; '.join(res.reasons)}"))
    return res


def _plot_retime(out_dir: Path, res, names, title: str, only: tuple[str, ...]) -> None:
    from crabster_plan.io.figures import plot_retime  # matplotlib: imported where the figure is drawn

    plot_retime(out_dir, res, names, title, only)


def _ratio(value: float | None) -> str:
    """A worst limit ratio for the progress line; None: no joint has that limit (no limit is +inf)."""
    return "n/a (no limit)" if value is None else f"{value:.4f}"


def _path_knots(traj: Trajectory) -> np.ndarray:
    """Distinct postures along a trajectory (a path must not repeat a point)."""
    q = traj.q
    keep = [0] + [k for k in range(1, q.shape[1]) if np.max(np.abs(q[:, k] - q[:, k - 1])) > 1e-9]
    return q[:, keep]


# the names a solve writes into its folder, in any of the export formats; an earlier output holds one of the
# markers (its JSON, or a trajectory file when the JSON was not asked for)
SOLVE_MARKERS = ("solution.json", *trajectory_files("trajectory"))
SOLVE_FILES = (*SOLVE_MARKERS, *trajectory_files("retimed"), "retimed.json", "*.png", *ANIMATION_FILES)
RETIME_FIGURES = ("retimed_limits", "phase_plane")  # as io.figures.RETIME_FIGURES (imported only to draw)
RETIME_MARKERS = ("retimed.json", *trajectory_files("retimed"))
RETIME_FILES = (*RETIME_MARKERS, "phase_plane.png", "retimed_limits.png")


EARLY_IMPORTS_NX = 2000  # NLP variables from which the figure imports overlap the solve (run_solve)


def solve_folder(out_dir: str | Path) -> OutputFolder:
    return OutputFolder(out_dir, files=SOLVE_FILES, markers=SOLVE_MARKERS, command="solve")


def run_solve(problem_path: str, out_dir: str, dt: float | None = None, verbose: bool = False,
              warm: str | None = None, plots: bool = True, progress: bool = True, retime: bool = True,
              gridpoints: int = 1000, formats: Sequence[str] = DEFAULT_FORMATS) -> tuple[Solution, Verification]:
    """Solve, verify and export one problem file (in ``formats``, see :mod:`crabster_plan.plan.export`);
    raises :class:`SolveError` or :class:`VerificationError` (the latter after committing the UNVERIFIED
    export). When every joint has an actuator model, the planned path is also retimed for the actuators
    (TOPP-RA, same duration) into ``retimed.*`` in the same folder.

    ``out_dir`` is one transaction (:class:`~crabster_plan.atomic.OutputFolder`): checked before any work,
    written into a temporary sibling, and replacing the previous folder only when the run completes (verified or
    not); a solver failure, an error or Ctrl-C leaves the previous folder byte-identical."""
    problem = load_problem(problem_path)
    out = Path(out_dir)
    folder = solve_folder(out)
    retiming = retime and has_actuators(problem)
    figure_modules = ("crabster_plan.plan.plots", "crabster_plan.io.figures",
                      *(("crabster_plan.motion.retime",) if retiming else ()))
    ws = load_warm_start(warm) if warm else None
    # the exact model of the verification and the retiming: its functions compile on the other core while the
    # NLP is built and solved
    model = LegModel(problem.robot, problem.leg, RECOMMENDED, water=problem.water)
    model.prefetch("dynamics_terms", "inverse_dynamics", *(("fluid_torque",) if retime and has_actuators(problem)
                                                            else ()))
    prefetch_dynamics(model)
    phase(f"{problem.name}: building the NLP", progress)
    tr = Transcription(problem)
    phase(f"{problem.name}: solving ({problem.intervals} intervals)", progress)
    # while IPOPT runs (it releases the GIL); started earlier they compete with the set-up, and under a short
    # solve with the verification (measured A/B: forward swing, 3,619 variables, 0.8 s sooner; rear swing, 1,212
    # variables, 0.15 s later)
    if plots and tr.x.shape[0] > EARLY_IMPORTS_NX:
        import_early(*figure_modules)
    sol = tr.solve(warm=ws, verbose=verbose, progress=progress)
    traj = trajectory_of(sol)
    phase(f"{problem.name}: verifying (re-simulating with the exact model)", progress)
    ver = verify(problem, traj, max_defect=sol.max_defect, model=model)
    res = None
    # the figures are drawn in child processes while the retiming runs (io/drawing.py); the folder is
    # committed only after every figure is written
    with folder as tmp, Drawing() as draw:
        if plots:
            # the figure modules (and toppra, which imports pyplot) imported once, inherited by the children
            draw.preload(*figure_modules)
            phase(f"{problem.name}: plotting", progress)
            for group in PLAN_FIGURE_GROUPS:
                draw.submit(f"the plan's figures ({group})", write_plots, problem, traj, ver, tmp, group)
        phase(f"{problem.name}: exporting", progress)
        export(problem, traj, ver, tmp, dt=dt, solution=sol, extra=_problem_link(problem, out), formats=formats)
        _report(problem, sol, ver, out)
        if retiming:
            phase(f"{problem.name}: retiming for the actuators (TOPP-RA)", progress)
            res = retime_plan(problem, model, traj, tmp, sol.duration, gridpoints,
                              dt if dt is not None else problem.dt, plots, draw,
                              meta={"problem_file": problem.file, "problem_sha256": problem.file_sha256,
                                    "problem_name": problem.name, "verified_plan": ver.passed},
                              formats=formats)
    print(f"  wrote {out}/")
    if res is not None and not res.valid:
        raise VerificationError(f"{problem.file}: the retimed trajectory breaks a limit: "
                                f"{'; '.join(res.reasons)}; exported as "
                                f"{out / unverified_file('retimed', formats, 'retimed.json')}")
    if not ver.passed:
        raise VerificationError(f"{problem.file}: the solution fails verification: {'; '.join(ver.reasons)}; "
                                 f"exported as {out / unverified_file('trajectory', formats, 'solution.json')}")
    return sol, ver


def retime_plan(problem: PlanProblem, model: LegModel, traj: Trajectory, out_dir: Path, duration: float,
                gridpoints: int, dt: float | None, plots: bool, draw: Drawing | None, meta: dict | None = None,
                export: bool = True, formats: Sequence[str] = DEFAULT_FORMATS):
    """The plan's path retimed for the actuators within the problem's bounds (:func:`retime_path`): the solve's
    retiming, and ``plot``'s (``export`` False) to redraw its figures."""
    return retime_path(model, _path_knots(traj), problem.environment.flow, problem.environment.gravity, out_dir,
                       duration=duration, gridpoints=gridpoints, dt=dt, plots=plots,
                       meta=meta if meta is not None else {"problem_name": problem.name},
                       torque_limits=problem.torque_bounds, velocity_limits=problem.velocity_bounds, draw=draw,
                       export=export, formats=formats)


def redraw_plan(problem: PlanProblem, folder: Path, out_dir: Path) -> list[Path]:
    """Every figure a solve drew into ``folder``, drawn again into ``out_dir`` by the solve's own functions: the
    plan's (:func:`write_plots`: joints, water_power, torque_breakdown, postures) from the collocation points of
    ``trajectory.npz`` re-evaluated with the exact model, and, where the folder holds ``retimed.json``, the
    retimed path's (phase_plane, retimed_limits) from that path retimed again as the solve did (same duration and
    grid; TOPP-RA is deterministic; refused if the duration differs from ``retimed.json``). Nothing but the PNGs
    is written."""
    knots = load_warm_start(folder)
    traj = Trajectory(knots["t"], knots["q"], knots["qd"], knots["qdd"], problem.leg.joint_names)
    phase(f"{problem.name}: evaluating the exact model on the fine grid")
    ver = verify(problem, traj, simulate_drift=False)
    stored = _retimed_summary(folder)
    phase(f"{problem.name}: plotting")
    paths = write_plots(problem, traj, ver, out_dir)
    if stored is not None and has_actuators(problem):
        phase(f"{problem.name}: retiming the path again for its figures (TOPP-RA)")
        model = LegModel(problem.robot, problem.leg, RECOMMENDED, water=problem.water)
        res = retime_plan(problem, model, traj, out_dir, float(traj.t[-1]), int(stored["gridpoints"]) - 1, None,
                          True, None, export=False)
        if not np.isclose(res.duration, stored["duration_s"], rtol=1e-9, atol=0.0):
            raise InputError(str(folder / "retimed.json"), "retime.duration_s", f"the retimed duration "
                             f"{stored['duration_s']:.12g} s; retiming again gives {res.duration:.12g} s (the code or "
                             "the robot changed since the solve; solve again)")
        paths += [out_dir / f"{f}.png" for f in RETIME_FIGURES]
    return paths


def _retimed_summary(folder: Path) -> dict | None:
    path = folder / "retimed.json"
    if not path.exists():
        return None
    try:
        s = json.loads(path.read_text(encoding="utf-8"))["retime"]
        return {"gridpoints": int(s["gridpoints"]), "duration_s": float(s["duration_s"])}
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InputError(str(path), "retime", f"expected the retimed.json of a crabster-plan solve ({exc})") from None


def _problem_link(problem: PlanProblem, out: Path) -> dict:
    """Where the problem file is, seen from the output folder (``plot`` finds it from any working directory)."""

    try:
        rel = os.path.relpath(Path(problem.file).absolute(), out.absolute())
    except ValueError:  # another drive (Windows)
        rel = None
    return {"problem_file_from_output": rel}


def _report(problem: PlanProblem, sol: Solution, ver: Verification, out: Path) -> None:
    s = ver.summary()
    print(f"{problem.name}: {sol.status} in {sol.iterations} iterations, {sol.solve_time:.3f} s "
          f"(build {sol.build_time:.2f} s); objective {sol.objective:.6g}")
    print(f"  exact model: drag energy {ver.drag_energy:.4g} J, electrical energy {ver.electrical_energy:.4g} J, "
          f"peak torque {', '.join(f'{v:.4g}' for v in ver.peak_torque)} N m")
    print(f"  verification: {'passed' if ver.passed else 'FAILED'}; worst torque ratio "
          f"{s['worst_torque_ratio']:.4f}, speed ratio {s['worst_speed_ratio']:.4f}, state drift "
          f"{np.degrees(ver.state_drift):.3g} deg within {problem.drift_horizon:g} s (whole horizon open loop "
          f"{np.degrees(ver.open_loop_drift):.3g} deg), max defect {sol.max_defect:.2e}")


# ---- comparison against the naive baseline and minimum effort -------------------------------------------
COMPARE_PLANS = (("drag", "drag-optimal (as in the file)"), ("effort", "minimum effort"),
                 ("baseline", "quintic joint interpolation (baseline)"))


def compare_job(problem: PlanProblem, plan: str) -> dict:
    """One row of :func:`compare`: the problem's own plan (``plan`` "drag"), the minimum-effort plan ("effort")
    or the quintic baseline ("baseline"), verified with the exact model. A module-level function of picklable
    arguments, so that it runs in a worker process (:func:`~crabster_plan.io.jobs.run_jobs`)."""
    label = dict(COMPARE_PLANS)[plan]
    # the table does not show the open-loop drift: its simulation is left out (verify(open_loop=False))
    exact = LegModel(problem.robot, problem.leg, RECOMMENDED, water=problem.water)
    if plan == "baseline":
        # knots as many as the plans' collocation points: the exported interpolant (quintic Hermite) reproduces
        # the quintic exactly, and the baseline is then sampled and restarted as densely as the plans
        q0, q1 = end_postures(problem, exact)
        base = quintic_rest_to_rest(q0, q1, problem.duration, collocation_points(problem), problem.leg.joint_names)
        return _row(problem, label, verify(problem, base, model=exact, open_loop=False), None, None)
    pb = problem if plan == "drag" else dataclasses.replace(problem, objective=(ObjectiveTerm("effort", 1.0),))
    sol = Transcription(pb).solve(progress=False)
    ver = verify(pb, trajectory_of(sol), max_defect=sol.max_defect, model=exact, open_loop=False)
    return _row(problem, label, ver, sol.solve_time, sol.iterations)


def compare(problem_paths: list[str], out_dir: str, progress: bool = True, workers: int | None = None) -> Path:
    """For each problem: its own objective (drag-optimal), minimum effort, and the quintic joint
    interpolation a user would otherwise run, with the same start, goal and time; all verified with the
    exact model. Writes ``comparison.md``, ``comparison.csv`` and ``comparison.png`` into ``out_dir``, one
    transaction like :func:`run_solve` (the previous folder replaced only when every plan is done). The plans
    are independent jobs, run in ``workers`` processes (default: one per core); the numbers do not depend on
    it."""
    from crabster_plan.plan.plots import plot_comparison

    folder = OutputFolder(out_dir, files=("comparison.md", "comparison.csv", "comparison.png"),
                          markers=("comparison.md",), command="compare")
    problems = [load_problem(path) for path in problem_paths]
    for path, problem in zip(problem_paths, problems, strict=True):
        if problem.free_time:
            raise CrabsterError(f"{path}: comparison needs a fixed duration")
    jobs = [(problem, plan) for problem in problems for plan, _ in COMPARE_PLANS]
    # the biggest NLPs first (the minimum-effort plans take the most iterations), so no worker idles at the end
    order = sorted(range(len(jobs)), key=lambda i: (-jobs[i][0].n * jobs[i][0].intervals,
                                                    ("effort", "drag", "baseline").index(jobs[i][1])))
    workers = workers or os.cpu_count() or 1
    phase(f"compare: {len(jobs)} plans of {len(problems)} problems, solved and verified in "
          f"{min(workers, len(jobs))} process(es)", progress)

    def done(k: int, i: int, row: dict) -> None:
        phase(f"compare: [{k}/{len(jobs)}] {row['problem']}, {row['plan']}: verified {row['verified']}", progress)

    values = run_jobs(compare_job, [jobs[i] for i in order], workers,
                      done=lambda k, j, row: done(k, order[j], row))
    rows = [None] * len(jobs)
    for j, i in enumerate(order):
        rows[i] = values[j]
    lines = ["# Drag-optimal planning against the naive baseline and minimum effort", "",
             "Same start, goal and duration per problem; every plan evaluated with the exact model (eps = 0, "
             f"{RECOMMENDED.label} quadrature) on a fine grid. Regenerate with `crabster-plan compare "
             + " ".join(problem_paths) + f" -o {out_dir}`.", "",
             "| problem | plan | drag energy [J] | saving vs baseline | electrical energy [J] | peak torque [N m] "
             "| peak / limit | verified | solve [s] | iterations |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        base = next(b for b in rows if b["problem"] == r["problem"] and "baseline" in b["plan"])
        saving = 1 - r["drag_energy_J"] / base["drag_energy_J"]
        lines.append(f"| {r['problem']} | {r['plan']} | {r['drag_energy_J']:.4g} | {100 * saving:.1f} % | "
                     f"{r['electrical_energy_J']:.4g} | {', '.join(f'{v:.4g}' for v in r['peak_torque'])} | "
                     f"{r['peak_torque_ratio']:.3f} | {'yes' if r['verified'] else 'NO: ' + r['why']} | "
                     f"{_fmt(r['solve_s'], '.3f')} | "
                     f"{'' if r['iterations'] is None else r['iterations']} |")
    out = Path(out_dir)
    csv_lines = ["problem,plan,drag_energy_J,electrical_energy_J,peak_torque_ratio,verified"]
    csv_lines += [f"{r['problem']},{r['plan']},{r['drag_energy_J']:.10g},{r['electrical_energy_J']:.10g},"
                  f"{r['peak_torque_ratio']:.10g},{r['verified']}" for r in rows]
    phase("compare: writing the table and the figure", progress)
    with folder as tmp:
        write_text_atomic(tmp / "comparison.md", "\n".join(lines) + "\n")
        write_text_atomic(tmp / "comparison.csv", "\n".join(csv_lines) + "\n")
        plot_comparison(tmp / "comparison.png", rows, "drag-optimal vs minimum effort vs quintic baseline")
    if progress:
        print(f"wrote {out}/comparison.md", file=sys.stderr)
    return out / "comparison.md"


def _fmt(v, spec: str) -> str:
    return "" if v is None else format(v, spec)


def _row(problem: PlanProblem, plan: str, ver: Verification, solve_s, iterations) -> dict:
    tb = problem.torque_bounds
    ratio = float(np.nanmax(np.where(np.isfinite(tb), ver.peak_torque / tb, np.nan)))
    return {"problem": problem.name, "plan": plan, "drag_energy_J": ver.drag_energy,
            "electrical_energy_J": ver.electrical_energy, "peak_torque": ver.peak_torque.tolist(),
            "peak_torque_ratio": ratio, "verified": ver.passed, "why": "; ".join(ver.reasons),
            "solve_s": solve_s, "iterations": iterations}


__all__ = ["SolveError", "VerificationError", "compare", "run_solve", "leg_points_body"]
