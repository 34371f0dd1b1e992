"""Command line: argparse subcommands over the public API, with clear one-line errors and exit codes.

Exit codes: 0 success, 2 bad input (file, key, expectation on one line), 3 a solver failure (with IPOPT's
status and the binding constraints) or a trajectory that fails verification.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import io
import json
import math
import os
import shutil
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from crabster_plan.bench.core import run_bench
from crabster_plan.io.atomic import OutputFolder, note_interrupts, phase
from crabster_plan.io.errors import CrabsterError, InputError, VerificationError
from crabster_plan.io.schema import MAX_GRIDPOINTS, MAX_QUADRATURE_POINTS, check_integer, load_yaml, read_text
from crabster_plan.model.constants import DEG, GRAVITY
from crabster_plan.model.environment import Environment
from crabster_plan.model.hydrodynamics import QUADRATURES, RECOMMENDED, Quadrature
from crabster_plan.model.leg_model import FLUID_OUTPUTS, POWER_OUTPUTS, TERM_OUTPUTS, LegModel
from crabster_plan.model.mjcf import export_mjcf
from crabster_plan.model.robot import load_robot
from crabster_plan.motion.trajectory import Trajectory
from crabster_plan.plan.export import load_warm_start
from crabster_plan.plan.problem import describe, load_problem
from crabster_plan.plan.run import RETIME_FILES, _path_knots, compare, retime_path, run_solve, write_plots
from crabster_plan.plan.verify import verify
from crabster_plan.posture import leg, scara, stance_problem
from crabster_plan.posture import scara as postures
from crabster_plan.stroke.problem import describe_stroke, load_stroke_problem
from crabster_plan.stroke.run import run_strokes


def _parse_vector(text: str, option: str, n: int | None) -> np.ndarray:
    parts = [p for p in text.replace(" ", "").split(",") if p != ""]
    try:
        vals = np.array([float(p) for p in parts])
    except ValueError:
        raise InputError(None, option, f"expected comma-separated numbers, got {text!r}") from None
    if n is not None and len(vals) != n:
        raise InputError(None, option, f"expected {n} comma-separated numbers, got {len(vals)} ({text!r})")
    if not np.all(np.isfinite(vals)):
        raise InputError(None, option, f"expected finite numbers, got {text!r}")
    return vals


def _angle_scale(leg, rad: bool) -> np.ndarray:
    """Per-joint factor from command-line units to SI: degrees for revolute joints unless --rad."""
    return np.array([1.0 if (rad or j.type == "prismatic") else DEG for j in leg.joints])


def _csv_rows(path: str, what: str) -> tuple[list[str], list[list[str]]]:
    """Header and data rows of a CSV file (lines starting with '#' skipped)."""

    text = read_text(path, what)
    rows = [r for r in csv.reader(io.StringIO(text)) if r and not r[0].lstrip().startswith("#")]
    if not rows:
        return [], []
    return [h.strip() for h in rows[0]], rows[1:]


def _csv_numbers(path: str, header: list[str], rows: list[list[str]], cols: list[int]) -> np.ndarray:
    """The finite numbers in columns ``cols`` (len(rows) x len(cols)); errors name line and column."""
    data = np.zeros((len(rows), len(cols)))
    for r, row in enumerate(rows, start=2):
        for c, k in enumerate(cols):
            try:
                data[r - 2, c] = float(row[k])
            except (ValueError, IndexError):
                cell = row[k] if k < len(row) else ""
                raise InputError(path, f"line {r}, column {header[k]}", f"expected a number, got {cell!r}") from None
            if not math.isfinite(data[r - 2, c]):
                raise InputError(path, f"line {r}, column {header[k]}", "expected a finite number")
    return data


def _read_states(path: str, n: int) -> tuple[np.ndarray, np.ndarray]:
    header, rows = _csv_rows(path, "states file")
    if not header:
        raise InputError(path, None, "expected a header row q1..qn, qd1..qdn and at least one state")
    want = [f"q{i}" for i in range(1, n + 1)] + [f"qd{i}" for i in range(1, n + 1)]
    missing = [w for w in want if w not in header]
    if missing:
        raise InputError(path, "header", f"expected columns {', '.join(want)}; missing {', '.join(missing)}")
    if not rows:
        raise InputError(path, None, "expected at least one state row after the header")
    data = _csv_numbers(path, header, rows, [header.index(w) for w in want])
    return data[:, :n].T, data[:, n:].T


def _check_output_dir(out: str, option: str = "-o") -> Path:
    """Refuse, before any work, an output folder that names an existing file or a place that cannot be written
    (the nearest existing ancestor is tried with a temporary folder, removed at once)."""

    p = Path(out)
    key = f"{option} {out}"
    if p.exists() and not p.is_dir():
        raise InputError(None, key, "expected an output folder, got an existing file")
    probe = p
    while not probe.exists() and not probe.is_symlink() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        raise InputError(None, key, f"expected an output folder, but {probe} is a file (cannot make a folder in it)")
    try:
        tempfile.TemporaryDirectory(prefix=".crabster-plan-check-", dir=probe).cleanup()
    except OSError as exc:
        raise InputError(None, key, f"expected a writable output place, cannot write into {probe} "
                         f"({exc.strerror})") from None
    return p


def _check_count(value: int, option: str, low: int, high: int, why: str) -> int:
    return check_integer(value, None, option, min=low, max=high, why=why)


def _choose_leg(robot, name: str | None):
    if name is None and len(robot.legs) > 1:
        names = ", ".join(lg.name for lg in robot.legs)
        raise InputError(robot.file, "legs", f"the robot has several legs ({names}); choose one with --leg")
    return robot.leg(name)


def _load_model(args):
    robot = load_robot(args.robot)
    leg = _choose_leg(robot, args.leg)
    if args.quadrature not in QUADRATURES:
        raise InputError(None, "--quadrature", f"expected one of {', '.join(QUADRATURES)}")

    _check_count(args.n, "-n", 1, MAX_QUADRATURE_POINTS, "strips or Gauss points per segment")
    return robot, leg, LegModel(robot, leg, Quadrature(args.quadrature, args.n))


def cmd_torque(args) -> int:
    robot, leg, model = _load_model(args)
    n = leg.dof
    scale = _angle_scale(leg, args.rad)
    if args.states:
        if args.q or args.qd:
            raise InputError(None, "--states", "give either --states or --q/--qd, not both")
        q, qd = _read_states(args.states, n)
    else:
        if args.q is None or args.qd is None:
            raise InputError(None, "--q/--qd", f"expected --q and --qd with {n} values each (or --states FILE)")
        q = _parse_vector(args.q, "--q", n)[:, None]
        qd = _parse_vector(args.qd, "--qd", n)[:, None]
    q = q * scale[:, None]
    qd = qd * scale[:, None]
    flow = _parse_vector(args.flow, "--flow", 3) if args.flow else Environment.of_robot(robot).flow
    out = model.evaluate_fluid(q, qd, flow, 0.0)
    N = q.shape[1]
    # + 0.0 turns IEEE negative zeros into zeros for printing
    records = [{k: (out[k][:, i] + 0.0).tolist() for k in FLUID_OUTPUTS} for i in range(N)]
    if args.json:
        print(json.dumps(records if args.states else records[0], indent=None if args.states else 2))
        return 0
    if args.states:
        w = csv.writer(sys.stdout, lineterminator="\n")
        names = leg.joint_names
        header = [f"{k}_{nm}" for k in ("tau_drag", "tau_lift", "tau_fluid", "D") for nm in names]
        header += [f"force_body_{a}" for a in "xyz"] + [f"moment_body_{a}" for a in "xyz"]
        w.writerow(header)
        for rec in records:
            w.writerow([f"{v:.10g}" for k in FLUID_OUTPUTS for v in rec[k]])
        return 0
    rec = records[0]
    print(f"{robot.name} / {leg.name}: fluid torques [N m] (torque the water exerts; D = -tau_fluid)")
    print(f"  flow relative to the body (body frame) [m/s]: {', '.join(f'{c:g}' for c in flow)}")
    print(f"  {'joint':<16}{'tau_drag':>14}{'tau_lift':>14}{'tau_fluid':>14}{'D':>14}")
    for i, nm in enumerate(leg.joint_names):
        print(f"  {nm:<16}" + "".join(f"{rec[k][i]:>14.6g}" for k in ("tau_drag", "tau_lift", "tau_fluid", "D")))
    print("  net hydrodynamic force on the leg, body frame [N]:   "
          + ", ".join(f"{v:.6g}" for v in rec["force_body"]))
    print("  net hydrodynamic moment about the body origin [N m]: "
          + ", ".join(f"{v:.6g}" for v in rec["moment_body"]))
    return 0


def cmd_dynamics(args) -> int:
    robot, leg, model = _load_model(args)
    n = leg.dof
    scale = _angle_scale(leg, args.rad)
    q = _parse_vector(args.q, "--q", n) * scale
    qd = _parse_vector(args.qd, "--qd", n) * scale
    qdd = _parse_vector(args.qdd, "--qdd", n) * scale
    flow = _parse_vector(args.flow, "--flow", 3) if args.flow else Environment.of_robot(robot).flow
    gravity = _parse_vector(args.gravity, "--gravity", 3) if args.gravity else np.array(GRAVITY)
    out = model.evaluate_terms(q, qd, qdd, flow, gravity, 0.0)
    M = np.array(model.mass_matrix(q)[0])
    power = [float(v) + 0.0 for v in model.power(q, qd, qdd, flow, gravity, 0.0)]
    rec = {k: (out[k] + 0.0).tolist() for k in TERM_OUTPUTS}
    rec["M"] = M.tolist()
    rec["power"] = dict(zip(POWER_OUTPUTS, power, strict=True))
    if args.json:
        print(json.dumps(rec, indent=2))
        return 0
    print(f"{robot.name} / {leg.name}: tau = M qdd + C qd + A + D + G [N m] (A: added mass in the relative flow)")
    cols = ("tau", "inertial", "coriolis", "added_flow", "D", "G")
    print(f"  {'joint':<16}" + "".join(f"{c:>13}" for c in cols))
    for i, nm in enumerate(leg.joint_names):
        print(f"  {nm:<16}" + "".join(f"{rec[c][i]:>13.6g}" for c in cols))
    print("  power [W]: actuator {actuator:.6g}, water {water:.6g}, dT/dt {kinetic_rate:.6g}, "
          "dV/dt {potential_rate:.6g}, added mass in the flow {added_flow:.6g}".format(**rec["power"]))
    return 0


def cmd_mjcf(args) -> int:
    robot = load_robot(args.robot)
    legs = [robot.leg(args.leg).name] if args.leg else None
    try:
        path = export_mjcf(robot, args.output, legs)
    except ValueError as exc:
        raise InputError(args.robot, None, str(exc)) from None
    except OSError as exc:
        raise InputError(args.output, None, f"cannot write the MJCF file ({exc.strerror})") from None
    print(f"wrote {path}")
    return 0


def cmd_solve(args) -> int:
    if args.dt is not None and not (args.dt > 0 and math.isfinite(args.dt)):
        raise InputError(None, "--dt", f"expected a positive time step in seconds, got {args.dt}")
    _check_count(args.gridpoints, "--gridpoints", 10, MAX_GRIDPOINTS, "TOPP-RA's time grows with it")
    problem = load_problem(args.problem)  # every input checked before any work
    if args.warm:
        _check_warm(args.warm, problem.leg)
    _check_output_dir(args.output)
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
    header, rows = _csv_rows(source, "path file")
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
        cols, scale = [header.index(w) for w in want], _angle_scale(leg, rad)
    data = _csv_numbers(source, header, rows, cols).T
    return data * scale[:, None]


def _data_lines(path: str) -> list[int]:
    """Line numbers (from 1) of the data rows :func:`_csv_rows` returns (comments, blank lines and the header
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
    leg = _choose_leg(robot, args.leg)

    _check_count(args.gridpoints, "--gridpoints", 10, MAX_GRIDPOINTS, "TOPP-RA's time grows with it")
    if args.duration is not None and not (args.duration > 0 and math.isfinite(args.duration)):
        raise InputError(None, "--duration", f"expected a positive duration in seconds, got {args.duration}")
    if args.dt is not None and not (args.dt > 0 and math.isfinite(args.dt)):
        raise InputError(None, "--dt", f"expected a positive time step in seconds, got {args.dt}")
    _check_output_dir(args.output)
    folder = OutputFolder(args.output, files=RETIME_FILES, markers=("retimed.json",), command="retime")
    q = _read_path(args.source, leg, args.rad)
    if q.shape[0] != leg.dof:
        raise InputError(args.source, None, f"expected a path of leg {leg.name} ({leg.dof} joints), got "
                         f"{q.shape[0]} joints")
    _check_path_limits(args.source, leg, q)
    knots = _path_knots(Trajectory(np.arange(q.shape[1], dtype=float), q, q * 0, q * 0, leg.joint_names))
    flow = _parse_vector(args.flow, "--flow", 3) if args.flow else Environment.of_robot(robot).flow
    gravity = _parse_vector(args.gravity, "--gravity", 3) if args.gravity else np.array(GRAVITY)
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


def cmd_validate(args) -> int:
    failed = 0
    for path in args.problems:  # every file checked and reported, a bad one does not stop the others
        try:
            data = load_yaml(path)
            kind = data.get("kind") if isinstance(data, dict) else None
            if kind == "postures":
                pp = postures.load_problem(path)
                print(f"{path}: ok: posture study {pp.name} ({len(pp.sweeps)} sweeps)")
            elif kind == "stroke":

                print(describe_stroke(load_stroke_problem(path)))
            elif kind in POSTURE_KINDS:
                print(f"{path}: ok: {_posture_module(kind).describe(_posture_module(kind).load_problem(path))}")
            else:
                print(describe(load_problem(path)))
        except CrabsterError as exc:
            failed += 1
            print(f"crabster-plan: error: {exc}", file=sys.stderr)
    if failed and len(args.problems) > 1:
        print(f"{failed} of {len(args.problems)} files failed validation")
    return 2 if failed else 0


def _plot_problem(folder: Path, meta: dict, meta_path: Path, given: str | None) -> str:
    """The problem file of a solve folder: ``--problem`` if given, else found from the folder (the path stored
    relative to it, then the stored path relative to the working directory and to the folder's ancestors) and
    refused when its SHA-256 differs from the one the run stored."""

    if given is not None:
        return given
    stored = meta.get("problem_file")
    if not isinstance(stored, str):
        raise InputError(str(meta_path), "problem_file", "expected the problem file's path; give --problem FILE")
    cands = []
    if isinstance(meta.get("problem_file_from_output"), str):
        cands.append(folder / meta["problem_file_from_output"])
    cands.append(Path(stored))
    if not Path(stored).is_absolute():
        cands += [anc / stored for anc in folder.absolute().parents]
    found = next((c for c in cands if c.is_file()), None)
    if found is None:
        raise InputError(str(meta_path), "problem_file", f"the problem file {stored} is not found from the working "
                         f"directory or from {folder}; give --problem FILE")
    want = meta.get("problem_sha256")
    if want and hashlib.sha256(found.read_bytes()).hexdigest() != want:
        raise InputError(str(found), None, f"changed since it was solved into {folder} (SHA-256 differs from "
                         "solution.json); redraw with --problem FILE to use it as it is now")
    return str(found)


def cmd_plot(args) -> int:
    folder = Path(args.folder)
    meta_path = folder / "solution.json"
    try:
        meta = json.loads(meta_path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(str(meta_path), None, f"expected the solution.json of a crabster-plan solve ({exc})") from None
    problem = load_problem(_plot_problem(folder, meta if isinstance(meta, dict) else {}, meta_path, args.problem))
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
    _check_output_dir(args.output)
    compare(args.problems, args.output, progress=not args.quiet)
    return 0


POSTURE_KINDS = ("postures", "leg_postures", "stance")


def _posture_module(kind: str):
    return {"postures": scara, "leg_postures": leg, "stance": stance_problem}[kind]


def cmd_postures(args) -> int:
    data = load_yaml(args.problem)
    kind = data.get("kind", "postures") if isinstance(data, dict) else "postures"
    if args.workers < 1 or args.workers > 256:
        raise InputError(None, "--workers", f"expected a number of processes from 1 to 256, got {args.workers}")
    _check_output_dir(args.output)
    # an unknown kind is reported by the postures study's own reader, which names the key and the choices
    _posture_module(kind if kind in POSTURE_KINDS else "postures").run(args.problem, args.output,
                                                                        workers=args.workers)
    return 0


def cmd_stroke(args) -> int:
    for path in args.problems:  # every file, with the --intervals override, checked before any work
        load_stroke_problem(path, intervals=args.intervals)
    _check_output_dir(args.output)
    run_strokes(args.problems, args.output, plots=not args.no_plots, retime=not args.no_retime,
                progress=not args.quiet, intervals=args.intervals)
    return 0


def _stroke_parser(sub) -> None:
    st = sub.add_parser("stroke", help="swimming strokes: periodic collocation for thrust, verified, retimed, "
                        "compared with a sinusoidal baseline")
    st.add_argument("problems", nargs="+", help="stroke problem YAML files (kind: stroke)")
    st.add_argument("-o", "--output", required=True, help="output folder (one subfolder per problem, summary.md)")
    st.add_argument("--intervals", type=int, help="override the number of collocation intervals")
    st.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    st.add_argument("--no-retime", action="store_true", help="do not retime the strokes for the actuators")
    st.add_argument("--quiet", action="store_true", help="no progress lines")
    st.set_defaults(func=cmd_stroke)


def cmd_bench(args) -> int:
    if args.repeats < 1 or args.repeats > 1000:
        raise InputError(None, "--repeats", f"expected a number of timed runs from 1 to 1000, got {args.repeats}")
    _check_output_dir(args.output)
    run_bench(args.what, Path(args.output), repeats=args.repeats, quick=args.quick)
    return 0


def _model_args(p: argparse.ArgumentParser) -> None:
    """The arguments that pick a leg model and its state units (torque, dynamics)."""
    p.add_argument("robot", help="robot YAML file")
    p.add_argument("--leg", help="leg name (required when the robot has several legs)")
    p.add_argument("--flow", help="water velocity relative to the body, body frame, vx,vy,vz [m/s] "
                   "(default: the robot file's current_m_s, world frame, seen by a level, still body)")
    p.add_argument("--rad", action="store_true", help="angles in radians")
    p.add_argument("--quadrature", default="exact", help="strips, midpoint, gauss, gauss_split or exact")
    p.add_argument("-n", type=int, default=10, help="strips or Gauss points per segment (default 10)")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="crabster-plan", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    t = sub.add_parser("torque", help="generalized hydrodynamic torques of one leg at one or many states")
    _model_args(t)
    t.add_argument("--q", help="joint positions, comma-separated (deg, or rad with --rad; m for prismatic)")
    t.add_argument("--qd", help="joint velocities, comma-separated (deg/s, or rad/s with --rad)")
    t.add_argument("--states", help="CSV with columns q1..qn, qd1..qdn (same units); one output row per state")
    t.add_argument("--json", action="store_true", help="print JSON")
    t.set_defaults(func=cmd_torque)

    d = sub.add_parser("dynamics", help="inverse dynamics tau = M qdd + C qd + D + G of one leg and its terms")
    _model_args(d)
    d.add_argument("--q", required=True, help="joint positions (deg, or rad with --rad)")
    d.add_argument("--qd", required=True, help="joint velocities (deg/s, or rad/s with --rad)")
    d.add_argument("--qdd", required=True, help="joint accelerations (deg/s^2, or rad/s^2 with --rad)")
    d.add_argument("--gravity", help="gravity in the body frame gx,gy,gz [m/s^2] (default 0,0,-9.80665)")
    d.add_argument("--json", action="store_true", help="print JSON (with M and the power flows)")
    d.set_defaults(func=cmd_dynamics)

    mj = sub.add_parser("mjcf", help="export a robot (or one leg) as MJCF for MuJoCo")
    mj.add_argument("robot", help="robot YAML file")
    mj.add_argument("--leg", help="export only this leg")
    mj.add_argument("-o", "--output", required=True, help="output .xml file")
    mj.set_defaults(func=cmd_mjcf)

    so = sub.add_parser("solve", help="plan a drag-optimal trajectory: solve, verify, export, plot")
    so.add_argument("problem", help="planning problem YAML file")
    so.add_argument("-o", "--output", required=True, help="output folder")
    so.add_argument("--dt", type=float, help="resample the export every DT seconds (controller rate)")
    so.add_argument("--warm", help="warm start from a previous output folder or its trajectory NPZ")
    so.add_argument("--verbose", action="store_true", help="show IPOPT's own log")
    so.add_argument("--quiet", action="store_true", help="no progress line")
    so.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    so.add_argument("--no-retime", action="store_true", help="do not retime the path for the actuators")
    so.add_argument("--gridpoints", type=int, default=1000, help="TOPP-RA grid points (default 1000)")
    so.set_defaults(func=cmd_solve)

    rt = sub.add_parser("retime", help="retime a joint path for the actuators: TOPP-RA with the exact model")
    rt.add_argument("source", help="solve output folder, trajectory NPZ, or CSV of waypoints")
    rt.add_argument("--robot", required=True, help="robot YAML file")
    rt.add_argument("--leg", help="leg name (required when the robot has several legs)")
    rt.add_argument("--duration", type=float, help="prescribed duration [s] (default: as fast as possible)")
    rt.add_argument("--gridpoints", type=int, default=1000, help="TOPP-RA grid points (default 1000)")
    rt.add_argument("--dt", type=float, help="resample the export every DT seconds")
    rt.add_argument("--flow", help="water velocity relative to the body, body frame, vx,vy,vz [m/s] "
                    "(default: the robot file's current, level body)")
    rt.add_argument("--gravity", help="gravity in the body frame gx,gy,gz [m/s^2]")
    rt.add_argument("--rad", action="store_true", help="waypoint CSV angles in radians")
    rt.add_argument("--no-envelope", action="store_true", help="no torque-speed envelope, only the limits")
    rt.add_argument("-o", "--output", required=True, help="output folder")
    rt.set_defaults(func=cmd_retime)

    va = sub.add_parser("validate", help="check problem files (planning, or kind: postures) and summarise them")
    va.add_argument("problems", nargs="+", help="problem YAML files")
    va.set_defaults(func=cmd_validate)

    pl = sub.add_parser("plot", help="redraw the figures of a solve output folder")
    pl.add_argument("folder", help="output folder of crabster-plan solve")
    pl.add_argument("--problem", help="redraw with this problem file (default: the one the folder was solved from, "
                    "found from the folder and refused if it has changed)")
    pl.set_defaults(func=cmd_plot)

    co = sub.add_parser("compare", help="drag-optimal vs minimum effort vs quintic interpolation")
    co.add_argument("problems", nargs="+", help="problem YAML files (fixed duration)")
    co.add_argument("-o", "--output", required=True, help="output folder")
    co.add_argument("--quiet", action="store_true", help="no progress line")
    co.set_defaults(func=cmd_compare)

    po = sub.add_parser("postures", help="drag-optimal posture benchmark from a YAML problem (kind: postures, "
                        "leg_postures or stance)")
    po.add_argument("problem", help="posture problem YAML file")
    po.add_argument("-o", "--output", required=True, help="output folder")
    po.add_argument("--workers", type=int, default=1, help="processes for long sweeps")
    po.set_defaults(func=cmd_postures)

    _stroke_parser(sub)

    b = sub.add_parser("bench", help="speed benchmarks, written to results/")
    b.add_argument("what", choices=["torque", "solve", "retime", "stroke"], help="which benchmark")
    b.add_argument("-o", "--output", default="results", help="output folder (default results/)")
    b.add_argument("--repeats", type=int, default=7, help="timed runs per case (median reported)")
    b.add_argument("--quick", action="store_true", help="smaller batches, for a smoke run")
    b.set_defaults(func=cmd_bench)
    return p


_VECTOR_OPTIONS = ("--q", "--qd", "--qdd", "--flow", "--gravity")


def _join_negative_vectors(argv: list[str]) -> list[str]:
    """``--q -10,0,0`` -> ``--q=-10,0,0``: argparse would take a value starting with '-' for an option."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        nxt = argv[i + 1] if i + 1 < len(argv) else ""
        if a in _VECTOR_OPTIONS and len(nxt) > 1 and nxt[0] == "-" and (nxt[1].isdigit() or nxt[1] == "."):
            out.append(f"{a}={nxt}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(_join_negative_vectors(list(sys.argv[1:] if argv is None else argv)))

    try:
        with note_interrupts():
            return args.func(args)
    except CrabsterError as exc:
        print(f"crabster-plan: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("crabster-plan: interrupted", file=sys.stderr)
        return 130
    except RuntimeError as exc:  # Ctrl-C inside CasADi's C++ code arrives as RuntimeError("... KeyboardInterrupt")
        if "KeyboardInterrupt" not in str(exc):
            raise
        print("crabster-plan: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader of our output went away (e.g. `| head`): stop quietly, as Unix tools do
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 (keeps the interpreter's final flush quiet)
        return 141
