"""Command line: argparse subcommands over the public API, with clear one-line errors and exit codes.

Exit codes: 0 success, 2 bad input (file, key, expectation on one line), 3 a solver failure (with IPOPT's
status and the binding constraints), a trajectory that fails verification, or ``ik`` finding no posture (out of
reach, or only outside the joint limits).

The commands live in :mod:`crabster_plan.commands`; each is imported only when it runs (``set_defaults(run=...)``
names its module and function), so a quick command such as ``torque`` starts without the planner, the posture
studies or the benchmarks.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import importlib
import os
import sys
import threading
from collections.abc import Sequence
from typing import NoReturn

from crabster_plan.io.atomic import note_interrupts
from crabster_plan.io.errors import CrabsterError


def _run(target: str, args: argparse.Namespace) -> int:
    """Import the command's module and run it: ``target`` is ``module:function``."""
    module, func = target.split(":")
    return getattr(importlib.import_module(module), func)(args)


def _format_arg(p: argparse.ArgumentParser) -> None:
    """``--format``: the export formats of the trajectories a command writes (checked by the command)."""
    p.add_argument("--format", metavar="LIST",
                   help="comma-separated export formats of the trajectories: csv, npz, json (metadata), ros2 "
                        "(trajectory_msgs/JointTrajectory YAML for ros2 topic pub), mcap (that message in an MCAP "
                        "file); default csv,npz,json")


def _stroke_parser(sub) -> None:
    st = sub.add_parser("stroke", help="swimming strokes: periodic collocation for thrust, verified, retimed, "
                        "compared with a sinusoidal baseline")
    st.add_argument("problems", nargs="+", help="stroke problem YAML files (kind: stroke)")
    st.add_argument("-o", "--output", required=True, help="output folder (one subfolder per problem, summary.md)")
    st.add_argument("--intervals", type=int, help="override the number of collocation intervals")
    st.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    st.add_argument("--no-retime", action="store_true", help="do not retime the strokes for the actuators")
    _format_arg(st)
    st.add_argument("--quiet", action="store_true", help="no progress lines")
    st.set_defaults(run="crabster_plan.commands.stroke:cmd_stroke")


def _gait_parser(sub) -> None:
    ga = sub.add_parser("gait", help="walking gaits in a current: periodic whole-robot collocation with contacts, "
                        "verified with the exact model, compared with the textbook tripod")
    ga.add_argument("problems", nargs="+", help="gait problem YAML files (kind: gait)")
    ga.add_argument("-o", "--output", required=True, help="output folder (with several problems: one subfolder "
                    "each and summary.md)")
    ga.add_argument("--intervals", type=int, help="override the number of collocation intervals")
    ga.add_argument("--no-plots", action="store_true", help="skip the PNG figures and the animation")
    ga.add_argument("--no-baseline", action="store_true", help="do not evaluate the textbook tripod")
    ga.add_argument("--no-endurance", action="store_true", help="skip the strongest-current study (bisection)")
    ga.add_argument("--verbose", action="store_true", help="IPOPT's own output")
    _format_arg(ga)
    ga.add_argument("--quiet", action="store_true", help="no progress lines")
    ga.set_defaults(run="crabster_plan.commands.gait:cmd_gait")


def _leg_args(p: argparse.ArgumentParser) -> None:
    """The arguments that pick a leg and its joints' units (torque, dynamics, fk, ik)."""
    p.add_argument("robot", help="robot YAML file")
    p.add_argument("--leg", help="leg name (required when the robot has several legs)")
    p.add_argument("--rad", action="store_true", help="angles in radians")


def _model_args(p: argparse.ArgumentParser) -> None:
    """The arguments that pick a leg model and its state units (torque, dynamics)."""
    _leg_args(p)
    p.add_argument("--flow", help="water velocity relative to the body, body frame, vx,vy,vz [m/s] "
                   "(default: the robot file's current_m_s, world frame, seen by a level, still body)")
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
    t.set_defaults(run="crabster_plan.commands.model:cmd_torque")

    d = sub.add_parser("dynamics", help="inverse dynamics tau = M qdd + C qd + D + G of one leg and its terms")
    _model_args(d)
    d.add_argument("--q", required=True, help="joint positions (deg, or rad with --rad)")
    d.add_argument("--qd", required=True, help="joint velocities (deg/s, or rad/s with --rad)")
    d.add_argument("--qdd", required=True, help="joint accelerations (deg/s^2, or rad/s^2 with --rad)")
    d.add_argument("--gravity", help="gravity in the body frame gx,gy,gz [m/s^2] (default 0,0,-9.80665)")
    d.add_argument("--json", action="store_true", help="print JSON (with M and the power flows)")
    d.set_defaults(run="crabster_plan.commands.model:cmd_dynamics")

    fk = sub.add_parser("fk", help="forward kinematics: the frame origins, segment end points and foot of a posture, "
                        "body frame")
    _leg_args(fk)
    fk.add_argument("--q", required=True, help="joint positions, comma-separated (deg, or rad with --rad; m for "
                    "prismatic)")
    fk.add_argument("--json", action="store_true", help="print JSON")
    fk.set_defaults(run="crabster_plan.commands.model:cmd_fk")

    ik = sub.add_parser("ik", help="inverse kinematics: a posture within the joint limits with the foot at a point, "
                        "or why there is none (exit 3)")
    _leg_args(ik)
    ik.add_argument("--foot", required=True, help="foot position x,y,z [m], body frame")
    ik.add_argument("--seed", help="the posture to stay nearest to (deg, or rad with --rad; default: the middle of "
                    "the joint ranges, as a plan's foot_m)")
    ik.add_argument("--json", action="store_true", help="print JSON (also when there is no posture)")
    ik.set_defaults(run="crabster_plan.commands.model:cmd_ik")

    mj = sub.add_parser("mjcf", help="export a robot (or one leg) as MJCF for MuJoCo")
    mj.add_argument("robot", help="robot YAML file")
    mj.add_argument("--leg", help="export only this leg")
    mj.add_argument("-o", "--output", required=True, help="output .xml file")
    mj.set_defaults(run="crabster_plan.commands.model:cmd_mjcf")

    ur = sub.add_parser("urdf", help="export a robot (or one leg) as URDF plus its hydrodynamic sidecar YAML")
    ur.add_argument("robot", help="robot YAML file (or a URDF with its sidecar)")
    ur.add_argument("--leg", help="export only this leg")
    ur.add_argument("-o", "--output", required=True, help="output .urdf file (FILE.hydro.yaml is written next to it)")
    ur.set_defaults(run="crabster_plan.commands.model:cmd_urdf")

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
    _format_arg(so)
    so.set_defaults(run="crabster_plan.commands.plan:cmd_solve")

    rt = sub.add_parser("retime", help="retime a joint path for the actuators: TOPP-RA with the exact model")
    rt.add_argument("source", help="solve output folder, trajectory NPZ, or CSV of waypoints (a header of the leg's "
                    "joint names or q1..qn, any order; one waypoint per line)")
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
    _format_arg(rt)
    rt.set_defaults(run="crabster_plan.commands.plan:cmd_retime")

    va = sub.add_parser("validate", help="check problem files of any kind (planning, stroke, gait, postures) and "
                        "summarise them")
    va.add_argument("problems", nargs="+", help="problem YAML files")
    va.set_defaults(run="crabster_plan.commands.validate:cmd_validate")

    sc = sub.add_parser("schema", help="the problem-file reference: every key of a kind with its type, unit, "
                        "default and meaning, generated from the readers that validate the files")
    sc.add_argument("kinds", nargs="*", help="kinds to print (default: all): plan, stroke, postures, leg_postures, "
                    "stance, gait, campaign, robot")
    sc.add_argument("--markdown", metavar="FILE", help="write the Markdown reference (docs/problem-files.md) to FILE "
                    "(- for standard output) instead")
    sc.set_defaults(run="crabster_plan.commands.schema:cmd_schema")

    pl = sub.add_parser("plot", help="redraw the figures of an output folder (solve, stroke, gait, postures)")
    pl.add_argument("folder", help="output folder of crabster-plan solve, stroke or gait (or of several strokes or "
                    "gaits), or a leg_postures folder")
    pl.add_argument("--problem", help="redraw with this problem file (default: the one the folder was solved from, "
                    "found from the folder and refused if it has changed)")
    pl.set_defaults(run="crabster_plan.commands.plan:cmd_plot")

    co = sub.add_parser("compare", help="drag-optimal vs minimum effort vs quintic interpolation")
    co.add_argument("problems", nargs="+", help="problem YAML files (fixed duration)")
    co.add_argument("-o", "--output", required=True, help="output folder")
    co.add_argument("--quiet", action="store_true", help="no progress line")
    co.add_argument("--workers", type=int, default=None,
                    help="processes for the independent plans (default: one per core; 1: this process only); the "
                         "results do not depend on it")
    co.set_defaults(run="crabster_plan.commands.plan:cmd_compare")

    po = sub.add_parser("postures", help="drag-optimal posture benchmark from a YAML problem (kind: postures, "
                        "leg_postures or stance)")
    po.add_argument("problem", help="posture problem YAML file")
    po.add_argument("-o", "--output", required=True, help="output folder")
    po.add_argument("--workers", type=int, default=None,
                    help="processes for the independent parts of a study (default: one per core; 1: this process "
                         "only); the results do not depend on it")
    po.set_defaults(run="crabster_plan.commands.postures:cmd_postures")

    _stroke_parser(sub)
    _gait_parser(sub)

    an = sub.add_parser("animate", help="a 3-D stick animation (GIF, or MP4 where ffmpeg is installed) of a solve, "
                        "stroke or gait output folder: legs, body, seabed, current and the legs' fluid forces")
    an.add_argument("folder", help="output folder of crabster-plan solve, or one problem's folder of crabster-plan "
                    "stroke or gait")
    an.add_argument("-o", "--output", required=True, help="output file: .gif, or .mp4 (needs ffmpeg)")
    an.add_argument("--fps", type=int, default=10, help="frames per second (default 10)")
    an.add_argument("--frames", type=int, help="number of frames (default: one every 1/fps s of the motion, "
                    "at most 200)")
    an.add_argument("--problem", help="the problem file (default: the one the folder was solved from, found from "
                    "the folder and refused if it has changed)")
    an.add_argument("--quiet", action="store_true", help="no progress")
    an.set_defaults(run="crabster_plan.commands.animate:cmd_animate")

    ca = sub.add_parser("campaign", help="many cases of one problem (a parameter study) on Dask: resumable, one "
                        "results table, summary figures")
    ca.add_argument("campaign", help="campaign YAML file (kind: campaign)")
    ca.add_argument("-o", "--output", required=True, help="campaign folder (re-running the command resumes it)")
    ca.add_argument("--workers", type=int, default=None,
                    help="worker processes of the local Dask cluster (default: one per core)")
    ca.add_argument("--scheduler", help="run on an existing Dask cluster at tcp://HOST:PORT instead")
    ca.add_argument("--quiet", action="store_true", help="no progress")
    ca.set_defaults(run="crabster_plan.commands.campaign:cmd_campaign")

    b = sub.add_parser("bench", help="speed benchmarks, written to results/")
    b.add_argument("what", choices=["torque", "solve", "retime", "stroke", "cli", "campaign", "gait"],
                   help="which benchmark (cli: README's commands as whole processes, warm and from an empty cache; "
                   "campaign: cases per minute on 1 and 2 Dask workers; gait: the six-leg tripod's solve, cold build "
                   "and scaling)")
    b.add_argument("-o", "--output", default="results", help="output folder (default results/)")
    b.add_argument("--repeats", type=int, default=7, help="timed runs per case (median reported)")
    b.add_argument("--quick", action="store_true", help="smaller batches, for a smoke run")
    b.set_defaults(run="crabster_plan.commands.bench:cmd_bench")
    return p


_VECTOR_OPTIONS = ("--q", "--qd", "--qdd", "--flow", "--gravity", "--foot", "--seed")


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

    from crabster_plan.model.compiled import announce_compiles

    # commands with progress lines say when they compile (first run on a machine); --quiet ones do not
    was = announce_compiles(hasattr(args, "quiet") and not args.quiet)
    try:
        with note_interrupts():
            return _run(args.run, args)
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
    finally:
        announce_compiles(was)


def entry() -> NoReturn:
    """The ``crabster-plan`` command (and ``python -m crabster_plan``): :func:`main`, then the end of the process
    without the interpreter's teardown.

    Why: once a command has written its outputs and printed its report, Python's teardown frees every module's
    objects one by one (CasADi's expression graphs and functions, matplotlib, scipy), which took 0.2-0.25 s of
    the rear-leg swing's 3 s here, after the last line and with nothing left to do. What the teardown does that
    matters is done first, in the interpreter's order: ``threading``'s exit hooks (which stop idle thread-pool
    workers) and the join of the non-daemon threads, then the ``atexit`` handlers (multiprocessing's children,
    ``tempfile``'s folders, coverage), then both streams are flushed. Where these cannot be run by hand (not
    CPython, or not the main thread), the normal exit is taken. An uncaught exception leaves through the normal
    path (its traceback)."""
    code = main()
    join_threads = getattr(threading, "_shutdown", None)
    run_exit_handlers = getattr(atexit, "_run_exitfuncs", None)
    if join_threads is None or run_exit_handlers is None or threading.current_thread() is not threading.main_thread():
        raise SystemExit(code)
    join_threads()
    run_exit_handlers()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(BrokenPipeError, ValueError):  # the reader went away, or the stream is closed
            stream.flush()
    os._exit(0 if code is None else int(code))
