"""``animate``: a 3-D stick animation (GIF, or MP4 where ffmpeg is installed) of a solve, stroke or gait folder.

The folder's kind is told by its record (``solution.json``: a solve; ``stroke.json``: a stroke; ``gait.json``: a
gait); its problem file is found as ``plot`` finds it (:func:`~crabster_plan.commands.common.find_problem_file`:
refused if it changed, unless ``--problem``). The task computes the frames with the model
(``plan.run.animation_frames``, ``stroke.run.animation_frames``, ``gait.frames.gait_frames`` of the exported gait
through the exact model); :mod:`crabster_plan.io.animation` draws them.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from crabster_plan.commands.common import check_count, check_output_file, find_problem_file, solved_intervals
from crabster_plan.io.atomic import phase
from crabster_plan.io.errors import InputError
from crabster_plan.io.frames import Frames
from crabster_plan.io.progress import ProgressBar
from crabster_plan.io.schema import read_record
from crabster_plan.motion.trajectory import Trajectory
from crabster_plan.plan.export import load_warm_start
from crabster_plan.plan.problem import load_problem
from crabster_plan.plan.run import animation_frames as plan_frames
from crabster_plan.stroke.problem import load_stroke_problem
from crabster_plan.stroke.run import animation_frames as stroke_frames
from crabster_plan.stroke.run import load_stroke_motion, stroke_period_of

MAX_FRAMES = 2000
DEFAULT_MAX_FRAMES = 200  # frames of a default run: a long horizon plays faster than real time instead
FPS_RANGE = (1, 50)  # a GIF's frame times are hundredths of a second


def cmd_animate(args) -> int:
    from crabster_plan.io.animation import FORMATS, ffmpeg_available  # matplotlib: only for this command

    out = Path(args.output)
    suffix = out.suffix.lower()
    if suffix not in FORMATS:
        raise InputError(None, f"-o {args.output}", f"expected a .gif file (or .mp4 where ffmpeg is installed), "
                         f"got {suffix or 'no suffix'!r}")
    if suffix == ".mp4" and not ffmpeg_available():
        raise InputError(None, f"-o {args.output}", "no MP4 encoder is installed (ffmpeg not found); write a .gif "
                         "instead, which works everywhere")
    check_count(args.fps, "--fps", *FPS_RANGE, "a GIF's frame times are hundredths of a second")
    if args.frames is not None:
        check_count(args.frames, "--frames", 2, MAX_FRAMES, "each frame is drawn by matplotlib (~0.1 s)")
    check_output_file(args.output)
    frames = folder_frames(args.folder, args.problem, args.fps, args.frames, progress=not args.quiet)

    from crabster_plan.io.animation import write_animation

    # when piped, a line at each quarter: a line per frame would flood a log
    with ProgressBar(frames.count, f"{frames.title}: drawing", unit="frame", show=not args.quiet,
                     piped_lines=4) as bar:
        write_animation(frames, out, fps=args.fps, progress=lambda k: bar.update(f"frame {k + 1}"))
    print(f"wrote {out}")
    return 0


def folder_frames(folder: str, problem_file: str | None, fps: int, count: int | None,
                  progress: bool = True) -> Frames:
    """The frames of an output folder of ``solve``, ``stroke`` or ``gait`` (see the module docstring): ``count`` frames,
    or by default one every ``1/fps`` seconds of the motion (at most :data:`DEFAULT_MAX_FRAMES`); a plan from its
    start to its end, a periodic stroke over one period without its repeated end."""
    path = Path(folder)
    if (path / "solution.json").is_file():
        meta_path = path / "solution.json"
        problem = load_problem(find_problem_file(path, read_record(meta_path), meta_path, problem_file))
        knots = load_warm_start(path)
        traj = Trajectory(knots["t"], knots["q"], knots["qd"], knots["qdd"], problem.leg.joint_names)
        if traj.q.shape[0] != problem.leg.dof:
            raise InputError(str(path), None, f"holds a trajectory of {traj.q.shape[0]} joints; {problem.file} "
                             f"plans leg {problem.leg.name} ({problem.leg.dof} joints)")
        duration = float(traj.t[-1] - traj.t[0])
        k = count or min(DEFAULT_MAX_FRAMES, max(2, round(duration * fps) + 1))
        phase(f"{problem.name}: evaluating the exact model at {k} frames", progress)
        return plan_frames(problem, traj, k)
    if (path / "stroke.json").is_file():
        meta_path = path / "stroke.json"
        problem = load_stroke_problem(find_problem_file(path, read_record(meta_path), meta_path, problem_file))
        period = stroke_period_of(path)
        if not (math.isfinite(period) and period > 0):
            raise InputError(str(meta_path), "period_s", f"expected a positive period, got {period}")
        k = count or min(DEFAULT_MAX_FRAMES, max(2, round(period * fps)))
        # one period without its end, which repeats the start: the GIF loops seamlessly
        times = np.arange(k) * (period / k)
        motion = load_stroke_motion(path, problem, times)
        phase(f"{problem.name}: evaluating the exact model at {k} frames", progress)
        return stroke_frames(problem, motion, period)
    if (path / "gait.json").is_file():
        return _gait_frames(path, problem_file, fps, count, progress)
    inner = sorted(p.parent.name for rec in ("stroke.json", "gait.json") for p in path.glob(f"*/{rec}")) \
        if path.is_dir() else []
    hint = f"; it holds the folders {', '.join(inner)}: animate one of them" if inner else ""
    what = "is not a folder" if not path.is_dir() else "has no solution.json, stroke.json or gait.json"
    raise InputError(folder, None, f"expected an output folder of crabster-plan solve, stroke or gait; it "
                     f"{what}{hint}")


def _gait_frames(path: Path, problem_file: str | None, fps: int, count: int | None, progress: bool) -> Frames:
    """One cycle of an exported gait (``gait.npz`` or ``gait_UNVERIFIED.npz``) without its end, which repeats the
    start, through the exact model as ``plot`` redraws it."""
    from crabster_plan.gait.evaluate import ExactGait
    from crabster_plan.gait.frames import gait_frames
    from crabster_plan.gait.problem import load_gait_problem
    from crabster_plan.gait.run import exported_evaluation, load_exported_gait
    from crabster_plan.model.leg_model import LegModel

    meta_path = path / "gait.json"
    record = read_record(meta_path)
    problem = load_gait_problem(find_problem_file(path, record, meta_path, problem_file),
                                intervals=solved_intervals(record))
    meta, arrays = load_exported_gait(problem, path)
    period = float(meta["period_s"])
    samples = arrays["t"].size - 1  # distinct instants of the cycle
    k = min(count or min(DEFAULT_MAX_FRAMES, max(2, round(period * fps))), samples)
    phase(f"{problem.name}: evaluating the exported gait with the exact model at {arrays['t'].size} samples",
          progress)
    ev = exported_evaluation(ExactGait(problem), meta, arrays)
    legs = {leg.name: LegModel(problem.robot, leg) for leg in problem.legs}
    return gait_frames(problem.robot, legs, ev, frames=k, title=problem.name)
