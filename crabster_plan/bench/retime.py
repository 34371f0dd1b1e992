"""Speed benchmark of the retiming (:mod:`crabster_plan.motion.retime`): writes ``<output>/bench_retime.md``.

Everything is measured in one run, on one machine, on one path, against toppra's stock approach.

Methodology
-----------
Robot ``problems/robots/cr6000_forward_leg.yaml`` (6 DOF), still water, ``eps = 0``, gravity
``(0, 0, -9.80665)`` m/s^2. Path: :data:`KNOTS` knots of a minimum-jerk interpolation ``p(s) = 10 s^3 - 15 s^4 +
6 s^5`` from the start to the goal posture of ``problems/forward_leg_swing.yaml``, plus a smooth detour
``bump sin(pi p)`` (:data:`BUMP_DEG`) so that the path is curved in joint space (a straight line would make
the torque rows trivial); every knot lies inside the joint limits. Grid: ``N`` uniform intervals of ``s``
(1,000; 300 quick), the same grid for every method.

=========================  =================================================================================
ours                       ``retime(model, knots, gridpoints=N, envelope=False)``: the whole call (spline,
                           coefficient arrays by one batched native call, toppra's controllable sets, our
                           forward pass, trajectory and its fine-grid check with the exact model)
ours, envelope             the same with the torque-speed envelope (iterated tangent linearisation)
ours: coefficients         ``canonical_coefficients`` alone (one batched ``inverse_dynamics`` call, 3 (N+1)
                           states)
stock toppra               what a user writes: ``JointVelocityConstraint`` + ``JointTorqueConstraint`` with a
                           Python callback ``inv_dyn(q, qd, qdd)`` calling ``model.compiled("inverse_dynamics")``
                           with numpy arguments (toppra calls it 3 (N+1) times), discretization
                           ``Interpolation`` (the one ours uses; toppra's default is collocation), ``TOPPRA``
                           with the same grid and the ``seidel`` solver, ``compute_parameterization(0, 0)``;
                           then its default output, ``ParametrizeSpline`` (what ``compute_trajectory`` does
                           after the parameterization), timed apart
stock: callback            ``JointTorqueConstraint.compute_constraint_params`` alone (the 3 (N+1) callbacks)
stock, fast callback       the stock case with the fastest single-state callback this package has: the
                           compiled function's zero-copy buffer (:class:`~crabster_plan.model.compiled.
                           Batched` on one state), so the gap left is toppra's per-point Python loop
toppra, vectorised rows    stock ``TOPPRA`` + ``compute_parameterization`` + ``ParametrizeSpline`` on the same
                           rows as ours, computed by one batched call (``canonical_coefficients``) and handed
                           to toppra as a precomputed constraint (:class:`~crabster_plan.motion.retime.
                           ArrayConstraint`): the fairest stock baseline, on par with ours in speed; what
                           it lacks is the fine-grid check (its spline output exceeds the torque limit)
reference                  toppra with ``JointVelocityConstraint`` and ``JointAccelerationConstraint``
                           (:data:`REF_ACCELERATION` rad/s^2 on every joint, representative) only, same path
                           and grid, parameterization and spline timed like the stock case
=========================  =================================================================================

Every timing uses :func:`time.perf_counter` after an untimed warm-up of each case (compilation, caches); the
cases take turns within each of ``repeats`` timed runs (so a slow spell of the shared machine hits all of
them alike) and the medians are reported; the speed-up is the median of the per-run ratios. Durations: ours
``RetimeResult.duration``; toppra's from its grid profile, ``sum 2 Delta_i / (sd_i + sd_{i+1})``, and its
spline's ``duration``. Overshoot: toppra's spline output and our trajectory sampled at ``20 N + 1`` uniform
times, ``inverse_dynamics`` evaluated there, worst ``|tau| / limit``; ours also as ``RetimeResult.torque_ratio``
(its own check grid). BLAS threads cannot be set after numpy is imported; the load average at start and end is
reported instead.
"""

from __future__ import annotations

import importlib.metadata
import logging
import math
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

from crabster_plan.bench.harness import (  # one machine reading and one markdown style for all
    _cpu_name,
    _table,
    _verdict,
)
from crabster_plan.io.atomic import write_text_atomic
from crabster_plan.model.compiled import Batched, version_info
from crabster_plan.model.constants import GRAVITY
from crabster_plan.model.hydrodynamics import RECOMMENDED
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.robot_file import load_robot
from crabster_plan.motion.trajectory import quintic_guess
from crabster_plan.plan.problem import load_problem

ROOT = Path(__file__).resolve().parents[2]
ROBOT_FILE = "cr6000_forward_leg.yaml"
PROBLEM_FILE = "forward_leg_swing.yaml"
KNOTS = 30
BUMP_DEG = (0.0, 20.0, -20.0, 0.0, 15.0, 0.0)  # detour added at mid-path [deg]
REF_ACCELERATION = 10.0  # [rad/s^2] reference case only
GRIDPOINTS, GRIDPOINTS_QUICK = 1000, 300
SAMPLES_PER_INTERVAL = 20  # overshoot sampling

TARGET_MS = 100.0  # ours, 1,000 grid points, 6 DOF
TARGET_SPEEDUP = 5.0
TARGET_AGREEMENT = 1e-3


def _progress(msg: str) -> None:
    print(f"bench retime: {msg}", file=sys.stderr, flush=True)


def _file(folder: str, name: str) -> Path:
    for base in (ROOT / "problems", Path.cwd() / "problems"):
        if (base / folder / name).exists():
            return base / folder / name
    raise FileNotFoundError(f"{folder}/{name} not found in {ROOT / 'problems'} or ./problems")


def bench_path(leg, knots: int = KNOTS):
    """The benchmark's joint path (n x knots) [rad]: minimum-jerk start -> goal of the forward-leg problem plus
    a smooth detour; raises if a knot leaves the joint limits."""


    problem = load_problem(_file("", PROBLEM_FILE))
    q0, q1 = np.array(problem.start.q), np.array(problem.goal.q)
    s = np.linspace(0.0, 1.0, knots)
    p = quintic_guess([(0.0, np.zeros(1)), (1.0, np.ones(1))], s)[0][0]
    Q = q0[:, None] + (q1 - q0)[:, None] * p + np.radians(BUMP_DEG)[:, None] * np.sin(np.pi * p)
    for j, joint in enumerate(leg.joints):
        lo, hi = joint.limits.lower, joint.limits.upper
        if (lo is not None and Q[j].min() < lo) or (hi is not None and Q[j].max() > hi):
            raise ValueError(f"benchmark path leaves the limits of joint {joint.name}")
    return Q


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def _num(x: float) -> str:
    """Four significant digits, plain notation in the usual range (parseable by ``float``)."""
    if x == 0 or not math.isfinite(x):
        return f"{x:g}"
    if 1e-3 <= abs(x) < 1e6:
        return f"{x:.4g}"
    return f"{x:.3e}"


def _worst_ratio(model, q, qd, qdd, limits) -> tuple[float, Any]:
    """Worst ``|tau| / limit`` over samples (per joint and overall), still water."""

    tau = model.batched("inverse_dynamics")(q, qd, qdd, np.zeros(3), np.array(GRAVITY), 0.0)[0]
    per_joint = np.max(np.abs(tau), axis=1) / limits
    return float(np.max(per_joint)), per_joint


def bench_retime(output_dir: Path, s) -> Path:
    """Measure as described in the module docstring; ``s`` has ``repeats`` and ``quick``. Writes
    ``output_dir/bench_retime.md`` and returns its path."""
    toppra_log = logging.getLogger("toppra")
    log_level = toppra_log.level
    toppra_log.setLevel(logging.ERROR)  # its per-solve info/warning lines would flood stderr
    try:
        return _bench(output_dir, s)
    finally:
        toppra_log.setLevel(log_level)


def _bench(output_dir: Path, s) -> Path:
    import toppra.algorithm as ta
    import toppra.constraint as tc

    from crabster_plan.motion.retime import (
        ArrayConstraint,
        RetimeLimits,
        canonical_coefficients,
        joint_path,
        retime,
        torque_rows,
    )

    started = datetime.now().astimezone()
    load_start = os.getloadavg()
    quick = bool(s.quick)
    repeats = 1 if quick else int(s.repeats)
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats}")
    N = GRIDPOINTS_QUICK if quick else GRIDPOINTS
    robot = load_robot(_file("robots", ROBOT_FILE))
    model = LegModel(robot, None, RECOMMENDED)
    n = model.n
    knots = bench_path(model.leg)
    gravity = np.array(GRAVITY)
    zero3 = np.zeros(3)
    torque_lim = np.array([j.torque_limit for j in model.leg.joints], float)
    vel_lim = np.array([j.velocity_limit for j in model.leg.joints], float)
    path = joint_path(knots)
    ss = np.linspace(0.0, 1.0, N + 1)
    f_id = model.compiled("inverse_dynamics")  # compiled (or loaded) here, outside every timing
    model.batched("inverse_dynamics")
    _progress(f"{model.leg.name} ({n} DOF), {knots.shape[1]} knots, {N} grid points, {repeats} timed runs")

    def inv_dyn(q, qd, qdd):  # the per-grid-point callback a toppra user writes
        return np.asarray(f_id(q, qd, qdd, zero3, gravity, 0.0)).ravel()

    one_state = Batched(f_id)

    def inv_dyn_fast(q, qd, qdd):  # the same values through the zero-copy buffer (no DM conversion)
        return one_state(q, qd, qdd, zero3, gravity, 0.0)[0][:, 0]

    def torque_constraint(callback=inv_dyn):
        return tc.JointTorqueConstraint(callback, np.vstack([-torque_lim, torque_lim]).T, np.zeros(n),
                                        discretization_scheme=tc.DiscretizationType.Interpolation)

    def vectorised_rows():  # our own torque rows (retime's torque_rows), from one batched call
        return ArrayConstraint(*torque_rows(*canonical_coefficients(model, path, ss, gravity),
                                            RetimeLimits.of(model)))

    last: dict[str, Any] = {}

    def ours():
        last["ours"] = retime(model, knots, gravity=GRAVITY, gridpoints=N, envelope=False)

    def ours_env():
        last["ours_env"] = retime(model, knots, gravity=GRAVITY, gridpoints=N, envelope=True)

    def ours_coef():
        canonical_coefficients(model, path, ss, gravity)

    def toppra_run(key: str, constraints: Callable[[], list]):
        def param():
            algo = ta.TOPPRA(constraints(), path, gridpoints=ss, solver_wrapper="seidel")
            _, sd, _ = algo.compute_parameterization(0.0, 0.0)
            last[key] = (algo, sd)

        def spline():
            algo, sd = last[key]
            last[key + "_traj"] = algo.parametrizer(path, ss, sd) if sd is not None else None

        return param, spline

    stock_param, stock_spline = toppra_run(
        "stock", lambda: [tc.JointVelocityConstraint(vel_lim), torque_constraint()])
    fast_param, fast_spline = toppra_run(
        "fast", lambda: [tc.JointVelocityConstraint(vel_lim), torque_constraint(inv_dyn_fast)])
    vec_param, vec_spline = toppra_run("vec", lambda: [tc.JointVelocityConstraint(vel_lim), vectorised_rows()])
    ref_param, ref_spline = toppra_run(
        "ref", lambda: [tc.JointVelocityConstraint(vel_lim),
                        tc.JointAccelerationConstraint(np.full(n, REF_ACCELERATION))])

    def stock_callback():
        torque_constraint().compute_constraint_params(path, ss)

    cases: list[tuple[str, Callable[[], None]]] = [
        ("ours", ours), ("ours_env", ours_env), ("ours_coef", ours_coef), ("stock", stock_param),
        ("stock_spline", stock_spline), ("stock_callback", stock_callback), ("fast", fast_param),
        ("fast_spline", fast_spline), ("vec", vec_param), ("vec_spline", vec_spline), ("ref", ref_param),
        ("ref_spline", ref_spline)]
    for _, fn in cases:  # warm-up
        fn()
    _progress("warm-up done")
    samples: dict[str, list[float]] = {name: [] for name, _ in cases}
    for r in range(repeats):
        for name, fn in cases:
            t0 = time.perf_counter()
            fn()
            samples[name].append(time.perf_counter() - t0)
        _progress(f"run {r + 1}/{repeats}: ours {1e3 * samples['ours'][-1]:.1f} ms, stock toppra "
                  f"{1e3 * samples['stock'][-1]:.1f} ms, reference {1e3 * samples['ref'][-1]:.1f} ms")
    med = {k: 1e3 * statistics.median(v) for k, v in samples.items()}  # [ms]

    def ratio(num: Sequence[str], den: str) -> float:
        """Median over runs of (sum of the ``num`` cases) / ``den``."""
        return statistics.median(sum(samples[k][r] for k in num) / samples[den][r] for r in range(repeats))

    speedup = ratio(("stock",), "ours")
    speedup_full = ratio(("stock", "stock_spline"), "ours")
    speedups = {  # every baseline's whole parameterization + spline output against ours, both envelope cases
        f"speedup_{base}_vs_{case}": ratio((base, base + "_spline"), case)
        for base in ("stock", "fast", "vec") for case in ("ours", "ours_env")}

    # durations and limits
    res, res_env = last["ours"], last["ours_env"]
    deltas = np.diff(ss)

    def grid_duration(sd) -> float:
        return float(np.sum(2 * deltas / (sd[1:] + sd[:-1]))) if sd is not None else math.nan

    T_ours, T_env = res.duration, res_env.duration
    T_stock = grid_duration(last["stock"][1])
    stock_traj = last["stock_traj"]
    T_stock_spline = float(stock_traj.duration) if stock_traj is not None else math.nan
    T_ref = grid_duration(last["ref"][1])
    T_fast, T_vec = grid_duration(last["fast"][1]), grid_duration(last["vec"][1])
    agreement = abs(T_stock - T_ours) / T_ours
    agreement_spline = abs(T_stock_spline - T_ours) / T_ours

    M = SAMPLES_PER_INTERVAL * N + 1

    def spline_limits(traj) -> tuple[float, Any, float]:
        """Worst torque ratio (overall, per joint) and speed ratio of a toppra spline output on M times."""
        if traj is None:
            return math.nan, np.full(n, math.nan), math.nan
        ts = np.linspace(0.0, float(traj.duration), M)
        ratio, per_joint = _worst_ratio(model, traj(ts).T, traj(ts, 1).T, traj(ts, 2).T, torque_lim)
        return ratio, per_joint, float(np.max(np.abs(traj(ts, 1).T) / vel_lim[:, None]))

    stock_ratio, stock_joint, stock_speed = spline_limits(stock_traj)
    vec_ratio = spline_limits(last["vec_traj"])[0]
    to = np.linspace(0.0, T_ours, M)
    qo, qdo, qddo = res.trajectory.sample(to)
    ours_fine, ours_fine_joint = _worst_ratio(model, qo, qdo, qddo, torque_lim)
    ours_speed = float(np.max(np.abs(qdo) / vel_lim[:, None]))
    ours_check = float(np.nanmax(res.torque_ratio))

    info = {"date": started.isoformat(timespec="seconds"), "cpu count": str(os.cpu_count()),
            "processor": _cpu_name(), "platform": platform.platform(), **version_info(),
            "toppra": _version("toppra"), "scipy": _version("scipy"),
            "batched threads": str(Batched(f_id).threads),
            "OPENBLAS_NUM_THREADS / OMP_NUM_THREADS": f"{os.environ.get('OPENBLAS_NUM_THREADS', 'unset')} / "
                                                       f"{os.environ.get('OMP_NUM_THREADS', 'unset')}",
            "load average (1 min) at start / end": f"{load_start[0]:.2f} / {os.getloadavg()[0]:.2f}",
            "wall time of the benchmark": f"{(datetime.now().astimezone() - started).total_seconds():.1f} s"}
    summary = {
        "gridpoints": N, "dof": n, "knots": knots.shape[1], "repeats": repeats,
        "ours_ms": med["ours"], "ours_envelope_ms": med["ours_env"], "ours_coefficients_ms": med["ours_coef"],
        "stock_parameterization_ms": med["stock"], "stock_spline_ms": med["stock_spline"],
        "stock_callback_ms": med["stock_callback"], "reference_vel_acc_ms": med["ref"],
        "reference_vel_acc_spline_ms": med["ref_spline"],
        "fast_callback_parameterization_ms": med["fast"], "fast_callback_spline_ms": med["fast_spline"],
        "vectorised_parameterization_ms": med["vec"], "vectorised_spline_ms": med["vec_spline"],
        "speedup_vs_stock_parameterization": speedup, "speedup_vs_stock_with_spline": speedup_full,
        **speedups,
        "duration_ours_s": T_ours, "duration_ours_envelope_s": T_env, "duration_stock_s": T_stock,
        "duration_stock_spline_s": T_stock_spline, "duration_reference_s": T_ref,
        "duration_fast_callback_s": T_fast, "duration_vectorised_s": T_vec,
        "duration_rel_diff_vectorised": abs(T_vec - T_ours) / T_ours,
        "torque_ratio_vectorised_spline": vec_ratio,
        "duration_rel_diff": agreement, "duration_rel_diff_spline": agreement_spline,
        "torque_ratio_stock_spline": stock_ratio, "torque_ratio_ours_fine": ours_fine,
        "torque_ratio_ours_check": ours_check,
        "torque_ratio_ours_envelope_check": float(np.nanmax(res_env.torque_ratio)),
        "envelope_ratio_ours_envelope_check": float(np.nanmax(res_env.envelope_ratio)),
        "speed_ratio_stock_spline": stock_speed, "speed_ratio_ours_fine": ours_speed,
        "ours_valid": int(res.valid), "ours_envelope_valid": int(res_env.valid),
        "ours_refinements": res.refinements, "ours_envelope_iterations": res_env.iterations,
    }
    md = _render(info, quick, summary, samples, model.leg.joint_names, stock_joint, ours_fine_joint)
    out = write_text_atomic(Path(output_dir) / "bench_retime.md", md)
    _progress(f"ours {med['ours']:.1f} ms, stock {med['stock']:.1f} ms ({speedup:.2f} x), durations agree to "
              f"{agreement:.1e}; wrote {out}")
    return out


def _render(info: dict[str, str], quick: bool, m: dict[str, Any], samples: dict[str, list[float]],
            names: Sequence[str], stock_joint, ours_joint) -> str:
    N = m["gridpoints"]
    full = N == GRIDPOINTS
    lines = ["# Benchmark: retiming with TOPP-RA and the exact underwater torque model", "",
             f"`bench_retime`{' (quick)' if quick else ''}: `{ROBOT_FILE}` ({m['dof']} DOF), a {m['knots']}-knot "
             f"minimum-jerk path with a detour between the postures of `{PROBLEM_FILE}`, {N} grid points, still "
             f"water, {m['repeats']} timed runs (medians, cases in turns). Methodology: docstring of "
             "`crabster_plan/bench/retime.py`.", "",
             "## Machine", "", *_table(("item", "value"), list(info.items())), "",
             "The machine is shared and BLAS threads are not pinned (numpy is imported before the benchmark "
             "runs): a load average near or above the cpu count means other work competed for the cores.", "",
             "## Targets", "",
             f"- {_verdict(m['ours_ms'] < TARGET_MS) if full else '**n/a** (quick)'} ours at {N} grid points, "
             "coefficients included: "
             f"{_num(m['ours_ms'])} ms median (target < {TARGET_MS:g} ms at {GRIDPOINTS} grid points"
             + ("" if full else "; quick run, not the target grid") + ")",
             f"- {_verdict(m['speedup_vs_stock_parameterization'] >= TARGET_SPEEDUP)} speed-up against toppra's "
             f"stock `JointTorqueConstraint` with a Python callback: {_num(m['speedup_vs_stock_parameterization'])}"
             f" x (its parameterization only; {_num(m['speedup_vs_stock_with_spline'])} x with its spline "
             f"output; target >= {TARGET_SPEEDUP:g} x)",
             f"- {_verdict(m['duration_rel_diff'] <= TARGET_AGREEMENT)} durations agree: ours (no envelope) "
             f"{m['duration_ours_s']:.6f} s, stock {m['duration_stock_s']:.6f} s, relative difference "
             f"{m['duration_rel_diff']:.2e} (target <= {TARGET_AGREEMENT:g})",
             f"- {_verdict(bool(m['ours_valid']) and m['torque_ratio_ours_fine'] <= 1 + 1e-3)} ours satisfies "
             f"the torque limits: worst |tau|/limit {m['torque_ratio_ours_fine']:.6f} on {SAMPLES_PER_INTERVAL} "
             f"samples per grid interval ({m['torque_ratio_ours_check']:.6f} on its own check grid); toppra's "
             f"spline output reaches {m['torque_ratio_stock_spline']:.6f}",
             f"- fair baselines (no target): toppra with the fastest single-state callback is "
             f"{_num(m['speedup_fast_vs_ours'])} x our time, toppra fed our rows by one batched call "
             f"{_num(m['speedup_vec_vs_ours'])} x; against ours with the envelope (the CLI default) "
             f"{_num(m['speedup_fast_vs_ours_env'])} x and {_num(m['speedup_vec_vs_ours_env'])} x. The gain over "
             "them is exactness (below), not speed", ""]
    rows = [
        ("ours, `retime(envelope=False)`", "ours_ms", "ours"),
        ("ours, `retime(envelope=True)`", "ours_envelope_ms", "ours_env"),
        ("ours: `canonical_coefficients` alone", "ours_coefficients_ms", "ours_coef"),
        ("stock toppra: `TOPPRA` + `compute_parameterization`", "stock_parameterization_ms", "stock"),
        ("stock toppra: `ParametrizeSpline` output", "stock_spline_ms", "stock_spline"),
        ("stock toppra: callback coefficients alone", "stock_callback_ms", "stock_callback"),
        ("toppra, fast single-state callback: parameterization", "fast_callback_parameterization_ms", "fast"),
        ("toppra, fast single-state callback: spline output", "fast_callback_spline_ms", "fast_spline"),
        ("toppra, vectorised rows: coefficients + parameterization", "vectorised_parameterization_ms", "vec"),
        ("toppra, vectorised rows: spline output", "vectorised_spline_ms", "vec_spline"),
        ("reference (velocity + acceleration only): parameterization", "reference_vel_acc_ms", "ref"),
        ("reference: `ParametrizeSpline` output", "reference_vel_acc_spline_ms", "ref_spline"),
    ]
    lines += ["## Timings", "",
              *_table(("case", "median [ms]", "min [ms]", "max [ms]"),
                      [(label, _num(m[key]), _num(1e3 * min(samples[k])), _num(1e3 * max(samples[k])))
                       for label, key, k in rows]), "",
              f"Speed-up: median over runs of stock / ours; stock parameterization only "
              f"{_num(m['speedup_vs_stock_parameterization'])} x, with its spline output "
              f"{_num(m['speedup_vs_stock_with_spline'])} x. The stock case calls the compiled inverse dynamics "
              f"3 x {N + 1} times from Python.", "",
              "### What the gain is, against each baseline", "",
              "Each baseline's parameterization plus its spline output, divided by our whole `retime` call (which "
              "also builds the trajectory and checks it with the exact model on a fine grid); median over runs. "
              "The CLI runs with the torque-speed envelope by default, which no toppra constraint has.", "",
              *_table(("baseline", "vs ours, no envelope", "vs ours, envelope (CLI default)"),
                      [(label, f"{_num(m[f'speedup_{b}_vs_ours'])} x", f"{_num(m[f'speedup_{b}_vs_ours_env'])} x")
                       for label, b in (("stock toppra, CasADi callback (what a user writes)", "stock"),
                                        ("toppra, fast single-state callback", "fast"),
                                        ("toppra, vectorised rows (the same rows as ours)", "vec"))]), "",
              "Against toppra fed the same rows by one batched call, the speed is on par: the gain is not speed "
              "but exactness. Our trajectory holds the torque limit on the fine grid "
              f"({m['torque_ratio_ours_fine']:.6f} x), where toppra's spline output through the same grid "
              f"reaches {m['torque_ratio_vectorised_spline']:.6f} x (vectorised rows) and "
              f"{m['torque_ratio_stock_spline']:.6f} x (stock), and ours adds the envelope and the current.", ""]
    lines += ["## Durations", "",
              *_table(("method", "duration [s]"),
                      [("ours, no envelope", f"{m['duration_ours_s']:.6f}"),
                       ("ours, with the torque-speed envelope", f"{m['duration_ours_envelope_s']:.6f}"),
                       ("stock toppra, grid profile", f"{m['duration_stock_s']:.6f}"),
                       ("stock toppra, spline output", f"{m['duration_stock_spline_s']:.6f}"),
                       ("toppra, fast single-state callback, grid profile", f"{m['duration_fast_callback_s']:.6f}"),
                       ("toppra, vectorised rows, grid profile", f"{m['duration_vectorised_s']:.6f}"),
                       (f"reference (velocity, {REF_ACCELERATION:g} rad/s^2 acceleration)",
                        f"{m['duration_reference_s']:.6f}")]), "",
              f"Relative difference ours / stock: {m['duration_rel_diff']:.2e} (grid profile), "
              f"{m['duration_rel_diff_spline']:.2e} (spline). The stock constraint has no torque-speed envelope, "
              "so it is compared with ours without it; with the envelope ours is slower "
              f"({m['duration_ours_envelope_s']:.6f} s, {m['ours_envelope_iterations']} solves), and its check "
              f"gives torque {m['torque_ratio_ours_envelope_check']:.6f} and envelope "
              f"{m['envelope_ratio_ours_envelope_check']:.6f} x their limits.", ""]
    lines += ["## Limits on the output (exact model, still water)", "",
              f"Worst |tau| / torque limit on {SAMPLES_PER_INTERVAL * N + 1} uniform times.", "",
              *_table(("joint", "toppra spline output", "ours"),
                      [(nm, f"{a:.6f}", f"{b:.6f}") for nm, a, b in zip(names, stock_joint, ours_joint, strict=True)]),
              "", f"Worst speed / limit: toppra spline {m['speed_ratio_stock_spline']:.6f}, ours "
              f"{m['speed_ratio_ours_fine']:.6f}. Ours: valid = {bool(m['ours_valid'])}, {m['ours_refinements']} "
              "refinements.", ""]
    lines += ["## Summary (machine-readable)", "", *_table(("key", "value"),
                                                          [(k, f"{float(v):.10g}") for k, v in m.items()]), ""]
    return "\n".join(lines)
