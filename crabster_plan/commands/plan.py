"""``solve``, ``retime``, ``plot``, ``compare``: planning problems, their verification, retiming and figures."""

from __future__ import annotations

import math
import os
import shutil
from pathlib import Path

import numpy as np

from crabster_plan.commands.common import (
    angle_scale,
    check_count,
    check_output_dir,
    choose_leg,
    csv_numbers,
    csv_rows,
    find_problem_file,
    parse_vector,
    solved_intervals,
    workers_of,
)
from crabster_plan.io.atomic import OutputFolder
from crabster_plan.io.errors import InputError, VerificationError
from crabster_plan.io.schema import MAX_GRIDPOINTS, _suggest, read_record
from crabster_plan.model.constants import DEG, GRAVITY
from crabster_plan.model.environment import Environment
from crabster_plan.model.hydrodynamics import RECOMMENDED
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.robot_file import load_robot
from crabster_plan.motion.export import export_formats
from crabster_plan.motion.trajectory import Trajectory
from crabster_plan.plan.export import load_warm_start
from crabster_plan.plan.problem import load_problem
from crabster_plan.plan.run import (
    RETIME_FILES,
    RETIME_MARKERS,
    _path_knots,
    compare,
    redraw_plan,
    retime_path,
    run_solve,
)


def cmd_solve(args) -> int:
    formats = export_formats(args.format)
    if args.dt is not None and not (args.dt > 0 and math.isfinite(args.dt)):
        raise InputError(None, "--dt", f"expected a positive time step in seconds, got {args.dt}")
    check_count(args.gridpoints, "--gridpoints", 10, MAX_GRIDPOINTS, "TOPP-RA's time grows with it")
    problem = load_problem(args.problem)  # every input checked before any work
    if args.warm:
        _check_warm(args.warm, problem.leg)
    check_output_dir(args.output)
    run_solve(args.problem, args.output, dt=args.dt, verbose=args.verbose, warm=args.warm,
              plots=not args.no_plots, progress=not args.quiet, retime=not args.no_retime,
              gridpoints=args.gridpoints, formats=formats)
    return 0


def _check_warm(source: str, leg) -> None:
    """A warm start must come from this leg: as many joints (and the same names, where the NPZ has them) and
    consistent, finite arrays."""

    ws = load_warm_start(source)
    q = np.asarray(ws["q"])
    t = np.asarray(ws["t"])
    names = None
    p = Path(source)
    npz = next((c for c in (p / "trajectory.npz", p / "trajectory_UNVERIFIED.npz") if c.exists()), p) \
        if p.is_dir() else p
    try:
        with np.load(npz) as z:
            names = [str(v) for v in z["joint_names"]] if "joint_names" in z.files else None
    except (OSError, ValueError):
        names = None
    want = f"a warm start of leg {leg.name} ({leg.dof} joints: {', '.join(leg.joint_names)})"
    if q.ndim != 2 or q.shape[0] != leg.dof:
        got = f"{q.shape[0]} joints" if q.ndim == 2 else f"arrays of shape {q.shape}"
        raise InputError(None, f"--warm {source}", f"expected {want}, got {got}"
                         + (f" ({', '.join(names)})" if names else ""))
    if names is not None and list(names) != list(leg.joint_names):
        raise InputError(None, f"--warm {source}", f"expected {want}, got joints {', '.join(names)}")
    shapes_ok = all(np.asarray(ws[k]).shape == q.shape for k in ("qd", "qdd")) and t.shape == (q.shape[1],)
    if not shapes_ok or q.shape[1] < 2 or not all(np.all(np.isfinite(ws[k])) for k in ("t", "q", "qd", "qdd")) \
            or np.any(np.diff(t) <= 0):
        raise InputError(None, f"--warm {source}", "expected finite knot arrays t (increasing), q, qd, qdd of "
                         "matching sizes, as crabster-plan solve writes them")


TIME_COLUMNS = ("t", "time_s")


def _read_path(source: str, leg, rad: bool) -> tuple[np.ndarray, list[int] | None]:
    """Joint-space waypoints (n x K) [rad] and, for a CSV, each waypoint's line in the file.

    The source is a solve folder or its NPZ, an exported trajectory CSV (every ``q_<joint>_rad`` column, in
    radians; its other columns ignored) or a waypoint CSV (:func:`_waypoint_columns`: the joints by name or as
    ``q1..qn``, degrees unless ``--rad``, metres for prismatic joints)."""

    p = Path(source)
    if p.is_dir() or p.suffix == ".npz":
        return load_warm_start(p)["q"], None
    header, rows, lines = csv_rows(source, "path file")
    if len(rows) < 2:
        raise InputError(source, None, "expected a header and at least two waypoints")
    exported = [f"q_{nm}_rad" for nm in leg.joint_names]
    if all(nm in header for nm in exported):
        cols, scale = [header.index(nm) for nm in exported], np.ones(leg.dof)
    else:
        cols, scale = _waypoint_columns(source, header, leg), angle_scale(leg, rad)
    return csv_numbers(source, header, rows, cols, lines).T * scale[:, None], lines


def _waypoint_columns(source: str, header: list[str], leg) -> list[int]:
    """The column of each joint of ``leg`` in a waypoint CSV's header: every joint once, by its name or as
    ``q<i>`` (i from 1, in the leg's joint order), in any column order, not both kinds; a time column (``t`` or
    ``time_s``) is allowed and ignored (retime finds the timing). Anything else is an error naming the column."""

    n = leg.dof
    by_index = {f"q{i}": i - 1 for i in range(1, n + 1)}
    by_name = {nm: i for i, nm in enumerate(leg.joint_names)}
    expected = (f"the joint names of leg {leg.name} ({', '.join(leg.joint_names)}) or q1..q{n}, in any order, "
                f"and optionally a time column {' or '.join(TIME_COLUMNS)}")
    cols: list[int | None] = [None] * n
    kinds = set()
    for c, h in enumerate(header):
        where = f"header, column {c + 1} ({h!r})"
        if h in TIME_COLUMNS:
            continue
        if h not in by_index and h not in by_name:
            raise InputError(source, where, f"unknown column{_suggest(h, [*by_name, *by_index])}; expected {expected}")
        kinds.add("name" if h in by_name else "index")
        k = by_name[h] if h in by_name else by_index[h]
        if cols[k] is not None:
            raise InputError(source, where, f"joint {leg.joint_names[k]} is already in column {cols[k] + 1} "
                             f"({header[cols[k]]!r}); expected each joint once")
        cols[k] = c
    if len(kinds) > 1:
        raise InputError(source, "header", f"expected either the joint names or q1..q{n}, not both; got "
                         f"{', '.join(h for h in header if h not in TIME_COLUMNS)}")
    missing = [k for k in range(n) if cols[k] is None]
    if missing:
        label = (lambda k: leg.joint_names[k]) if kinds == {"name"} else (lambda k: f"q{k + 1} ({leg.joint_names[k]})")
        raise InputError(source, "header", f"missing {', '.join(label(k) for k in missing)}; expected {expected}")
    return [c for c in cols if c is not None]


def _check_path_limits(source: str, leg, q: np.ndarray, lines: list[int] | None) -> None:
    """Every waypoint inside its joints' position limits (a path outside them cannot be retimed into a valid
    motion); the error names the joint and the waypoint (its CSV line)."""
    for j, joint in enumerate(leg.joints):
        lo = joint.limits.lower if joint.limits.lower is not None else -np.inf
        hi = joint.limits.upper if joint.limits.upper is not None else np.inf
        tol = 1e-6 * max(1.0, abs(lo) if np.isfinite(lo) else 1.0, abs(hi) if np.isfinite(hi) else 1.0)
        bad = np.where((q[j] < lo - tol) | (q[j] > hi + tol))[0]
        if bad.size == 0:
            continue
        k = int(bad[0])
        f = 1.0 if joint.type == "prismatic" else DEG
        unit = "m" if joint.type == "prismatic" else "deg"
        where = f"line {lines[k]}" if lines else f"waypoint {k + 1}"
        raise InputError(source, where, f"joint {joint.name} at {q[j, k] / f:g} {unit} is outside its limits "
                         f"[{lo / f:g}, {hi / f:g}] {unit} (waypoint {k + 1}); expected a path within the joint "
                         "limits")


def cmd_retime(args) -> int:
    formats = export_formats(args.format)
    robot = load_robot(args.robot)
    leg = choose_leg(robot, args.leg)

    check_count(args.gridpoints, "--gridpoints", 10, MAX_GRIDPOINTS, "TOPP-RA's time grows with it")
    if args.duration is not None and not (args.duration > 0 and math.isfinite(args.duration)):
        raise InputError(None, "--duration", f"expected a positive duration in seconds, got {args.duration}")
    if args.dt is not None and not (args.dt > 0 and math.isfinite(args.dt)):
        raise InputError(None, "--dt", f"expected a positive time step in seconds, got {args.dt}")
    check_output_dir(args.output)
    folder = OutputFolder(args.output, files=RETIME_FILES, markers=RETIME_MARKERS, command="retime")
    q, lines = _read_path(args.source, leg, args.rad)
    if q.shape[0] != leg.dof:
        raise InputError(args.source, None, f"expected a path of leg {leg.name} ({leg.dof} joints), got "
                         f"{q.shape[0]} joints")
    _check_path_limits(args.source, leg, q, lines)
    knots = _path_knots(Trajectory(np.arange(q.shape[1], dtype=float), q, q * 0, q * 0, leg.joint_names))
    flow = parse_vector(args.flow, "--flow", 3) if args.flow else Environment.of_robot(robot).flow
    gravity = parse_vector(args.gravity, "--gravity", 3) if args.gravity else np.array(GRAVITY)
    if knots.shape[1] < 2:
        raise InputError(args.source, None, "expected at least two distinct waypoints")
    model = LegModel(robot, leg, RECOMMENDED)
    with folder as tmp:
        res = retime_path(model, knots, flow, gravity, tmp, args.duration, args.gridpoints, args.dt,
                          envelope=not args.no_envelope, meta={"source": args.source}, formats=formats)
    print(f"wrote {args.output}/")
    if not res.valid:
        raise VerificationError(f"{args.source}: the retimed trajectory breaks a limit: {'; '.join(res.reasons)}")
    return 0


RECORDS = {"solution.json": "solve", "stroke.json": "stroke", "gait.json": "gait"}
"""The record each output folder ``plot`` redraws holds, by the command that wrote it."""


def _record_of(folder: Path) -> str | None:
    return next((name for name in RECORDS if (folder / name).is_file()), None)


def cmd_plot(args) -> int:
    """Redraw the figures of an output folder through the functions its command drew them with: every figure of a
    solve folder (``solution.json``: :func:`~crabster_plan.plan.run.redraw_plan`), a stroke folder
    (``stroke.json``: :func:`~crabster_plan.stroke.run.redraw_stroke`) or a gait folder (``gait.json``:
    :func:`~crabster_plan.gait.run.redraw_gait`); a folder of several strokes or gaits (their subfolders) redraws
    each; a leg_postures folder (``searches.csv``, with ``--problem``) its best postures."""
    folder = Path(args.folder)
    if (folder / "searches.csv").is_file() and not (folder / "solution.json").exists():
        return _plot_leg_postures(folder, args.problem)
    own = _record_of(folder)
    subs = {folder: own} if own else {}
    if not subs and folder.is_dir():
        subs = {p: r for p in sorted(folder.iterdir()) if p.is_dir() and (r := _record_of(p)) in ("stroke.json",
                                                                                                 "gait.json")}
    if not subs:
        raise InputError(str(folder), None, "expected an output folder of crabster-plan solve, stroke or gait (its "
                         "solution.json, stroke.json or gait.json), or a folder of strokes or gaits (subfolders "
                         "holding them); found none")
    metas = {sub: (sub / record, read_record(sub / record, f"the {record} of a crabster-plan {RECORDS[record]}"))
             for sub, record in subs.items()}
    if folder not in subs and args.problem:
        raise InputError(None, "--problem", "expected no --problem for a folder of several strokes or gaits (each "
                         "subfolder names its own)")
    problems = {sub: find_problem_file(sub, meta, path, args.problem) for sub, (path, meta) in metas.items()}
    # the redraw is a transaction of its own: the folder's files linked into a temporary sibling, the figures
    # drawn there, then the folder replaced in one step (Ctrl-C or an error leaves it byte-identical)
    with OutputFolder(folder, files=("*",), folders=("*",), command="plot") as tmp:
        for entry in folder.iterdir():
            if entry.is_dir():
                shutil.copytree(entry, tmp / entry.name, copy_function=_link_or_copy)
            elif not entry.name.startswith("."):
                _link_or_copy(entry, tmp / entry.name)
        written = []
        for sub, problem_file in problems.items():
            target = tmp / sub.relative_to(folder)
            intervals = solved_intervals(metas[sub][1])
            kind = RECORDS[subs[sub]]
            if kind == "solve":
                written += redraw_plan(load_problem(problem_file), sub, target)
            elif kind == "stroke":
                from crabster_plan.stroke.problem import load_stroke_problem
                from crabster_plan.stroke.run import redraw_stroke

                written += redraw_stroke(load_stroke_problem(problem_file, intervals=intervals), sub, target)
            else:
                from crabster_plan.gait.problem import load_gait_problem
                from crabster_plan.gait.run import redraw_gait

                written += redraw_gait(load_gait_problem(problem_file, intervals=intervals), sub, target)
    for p in written:
        print(f"wrote {folder / p.relative_to(tmp)}")
    return 0


def _plot_leg_postures(folder: Path, problem: str | None) -> int:
    """A leg_postures folder: its ``best_postures.png`` redrawn from ``searches.csv`` (the folder does not name its
    problem file: ``--problem`` is needed)."""
    from crabster_plan.posture.leg import redraw

    if problem is None:
        raise InputError(None, "--problem", f"expected the leg_postures problem file of {folder} (a postures folder "
                         "does not record it)")
    with OutputFolder(folder, files=("*",), folders=("*",), command="plot") as tmp:
        for entry in folder.iterdir():
            if not entry.name.startswith(".") and entry.is_file():
                _link_or_copy(entry, tmp / entry.name)
        written = redraw(problem, folder, tmp)
    for p in written:
        print(f"wrote {folder / p.name}")
    return 0


def _link_or_copy(src, dst) -> None:
    try:
        os.link(src, dst)  # the new figures replace their links by rename: the old files stay as they were
    except OSError:
        shutil.copy2(src, dst)


def cmd_compare(args) -> int:
    for path in args.problems:
        if load_problem(path).free_time:
            raise InputError(path, "task.duration", "compare needs a fixed duration (task.duration_s)")
    workers = workers_of(args)
    check_output_dir(args.output)
    compare(args.problems, args.output, progress=not args.quiet, workers=workers)
    return 0
