"""``solve``, ``retime``, ``plot``, ``compare``: planning problems, their verification, retiming and figures."""

from __future__ import annotations

import csv
import io
import json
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
    workers_of,
)
from crabster_plan.io.atomic import OutputFolder, phase
from crabster_plan.io.errors import InputError, VerificationError
from crabster_plan.io.schema import MAX_GRIDPOINTS, read_text
from crabster_plan.model.constants import DEG, GRAVITY
from crabster_plan.model.environment import Environment
from crabster_plan.model.hydrodynamics import RECOMMENDED
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.robot import load_robot
from crabster_plan.motion.trajectory import Trajectory
from crabster_plan.plan.export import load_warm_start
from crabster_plan.plan.problem import load_problem
from crabster_plan.plan.run import RETIME_FILES, _path_knots, compare, retime_path, run_solve, write_plots
from crabster_plan.plan.verify import verify


def cmd_solve(args) -> int:
    if args.dt is not None and not (args.dt > 0 and math.isfinite(args.dt)):
        raise InputError(None, "--dt", f"expected a positive time step in seconds, got {args.dt}")
    check_count(args.gridpoints, "--gridpoints", 10, MAX_GRIDPOINTS, "TOPP-RA's time grows with it")
    problem = load_problem(args.problem)  # every input checked before any work
    if args.warm:
        _check_warm(args.warm, problem.leg)
    check_output_dir(args.output)
    run_solve(args.problem, args.output, dt=args.dt, verbose=args.verbose, warm=args.warm,
              plots=not args.no_plots, progress=not args.quiet, retime=not args.no_retime,
              gridpoints=args.gridpoints)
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


def _read_path(source: str, leg, rad: bool) -> np.ndarray:
    """Joint-space waypoints (n x K) [rad] from a solve folder / NPZ, an exported CSV (``q_<joint>_rad``
    columns) or a waypoint CSV (columns ``q1..qn``, degrees unless ``--rad``)."""

    p = Path(source)
    if p.is_dir() or p.suffix == ".npz":
        return load_warm_start(p)["q"]
    header, rows = csv_rows(source, "path file")
    if len(rows) < 2:
        raise InputError(source, None, "expected a header and at least two waypoints")
    names = [f"q_{nm}_rad" for nm in leg.joint_names]
    if all(nm in header for nm in names):
        cols, scale = [header.index(nm) for nm in names], np.ones(leg.dof)
    else:
        want = [f"q{i}" for i in range(1, leg.dof + 1)]
        missing = [w for w in want if w not in header]
        if missing:
            raise InputError(source, "header", f"expected columns {', '.join(names)} or {', '.join(want)}; "
                             f"missing {', '.join(missing)}")
        cols, scale = [header.index(w) for w in want], angle_scale(leg, rad)
    data = csv_numbers(source, header, rows, cols).T
    return data * scale[:, None]


def _data_lines(path: str) -> list[int]:
    """Line numbers (from 1) of the data rows :func:`csv_rows` returns (comments, blank lines and the header
    skipped)."""

    reader = csv.reader(io.StringIO(read_text(path)))
    lines = []
    for r in reader:
        if r and not r[0].lstrip().startswith("#"):
            lines.append(reader.line_num)
    return lines[1:]


def _check_path_limits(source: str, leg, q: np.ndarray) -> None:
    """Every waypoint inside its joints' position limits (a path outside them cannot be retimed into a valid
    motion); the error names the joint and the waypoint (its CSV line)."""
    csv_file = not (Path(source).is_dir() or Path(source).suffix == ".npz")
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
        lines = _data_lines(source) if csv_file else []
        where = f"line {lines[k]}" if k < len(lines) else f"waypoint {k + 1}"
        raise InputError(source, where, f"joint {joint.name} at {q[j, k] / f:g} {unit} is outside its limits "
                         f"[{lo / f:g}, {hi / f:g}] {unit} (waypoint {k + 1}); expected a path within the joint "
                         "limits")


def cmd_retime(args) -> int:
    robot = load_robot(args.robot)
    leg = choose_leg(robot, args.leg)

    check_count(args.gridpoints, "--gridpoints", 10, MAX_GRIDPOINTS, "TOPP-RA's time grows with it")
    if args.duration is not None and not (args.duration > 0 and math.isfinite(args.duration)):
        raise InputError(None, "--duration", f"expected a positive duration in seconds, got {args.duration}")
    if args.dt is not None and not (args.dt > 0 and math.isfinite(args.dt)):
        raise InputError(None, "--dt", f"expected a positive time step in seconds, got {args.dt}")
    check_output_dir(args.output)
    folder = OutputFolder(args.output, files=RETIME_FILES, markers=("retimed.json",), command="retime")
    q = _read_path(args.source, leg, args.rad)
    if q.shape[0] != leg.dof:
        raise InputError(args.source, None, f"expected a path of leg {leg.name} ({leg.dof} joints), got "
                         f"{q.shape[0]} joints")
    _check_path_limits(args.source, leg, q)
    knots = _path_knots(Trajectory(np.arange(q.shape[1], dtype=float), q, q * 0, q * 0, leg.joint_names))
    flow = parse_vector(args.flow, "--flow", 3) if args.flow else Environment.of_robot(robot).flow
    gravity = parse_vector(args.gravity, "--gravity", 3) if args.gravity else np.array(GRAVITY)
    if knots.shape[1] < 2:
        raise InputError(args.source, None, "expected at least two distinct waypoints")
    model = LegModel(robot, leg, RECOMMENDED)
    with folder as tmp:
        res = retime_path(model, knots, flow, gravity, tmp, args.duration, args.gridpoints, args.dt,
                          envelope=not args.no_envelope, meta={"source": args.source})
    print(f"wrote {args.output}/")
    if not res.valid:
        raise VerificationError(f"{args.source}: the retimed trajectory breaks a limit: {'; '.join(res.reasons)}")
    return 0


def cmd_plot(args) -> int:
    folder = Path(args.folder)
    meta_path = folder / "solution.json"
    try:
        meta = json.loads(meta_path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(str(meta_path), None, f"expected the solution.json of a crabster-plan solve ({exc})") from None
    problem = load_problem(find_problem_file(folder, meta if isinstance(meta, dict) else {}, meta_path, args.problem))
    knots = load_warm_start(folder)
    traj = Trajectory(knots["t"], knots["q"], knots["qd"], knots["qdd"], problem.leg.joint_names)
    phase(f"{problem.name}: evaluating the exact model on the fine grid")
    ver = verify(problem, traj, simulate_drift=False)
    phase(f"{problem.name}: plotting")
    # the redraw is a transaction of its own: the folder's files linked into a temporary sibling, the figures
    # drawn there, then the folder replaced in one step (Ctrl-C or an error leaves it byte-identical)
    with OutputFolder(folder, files=("*",), folders=("*",), command="plot") as tmp:
        for entry in folder.iterdir():
            if entry.is_dir():
                shutil.copytree(entry, tmp / entry.name, copy_function=_link_or_copy)
            elif not entry.name.startswith("."):
                _link_or_copy(entry, tmp / entry.name)
        written = write_plots(problem, traj, ver, tmp)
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
