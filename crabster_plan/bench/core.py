"""Speed benchmarks: ``crabster-plan bench torque`` times the fluid-torque function ``D(q, qd)`` (eq. (20));
``crabster-plan bench solve`` times the planner (section "bench solve" at the end).

Everything is measured in one run, on one machine, with the same random states, and written to
``<output>/bench_torque.md``.

Methodology
-----------
Robots ``scara_paper`` (3 DOF), ``cr6000_rear_leg`` (4 DOF) and ``cr6000_forward_leg`` (6 DOF); quadratures
``strips-10``, ``strips-50``, ``gauss-10`` and the recommended setting (``crabster_plan.RECOMMENDED``)
(:data:`crabster_plan.model.hydrodynamics.RECOMMENDED`); quick runs time the recommended one only. States are
seeded random: ``q`` uniform within the
joint limits (+-pi rad or +-0.1 m without limits), ``qd`` uniform in +-(velocity limit or 1 rad/s | m/s);
no water flow (``flow = 0``) for the timings, half the accuracy states in a random current; exact speed
(``eps = 0``).

Every timing uses :func:`time.perf_counter`, warms the path up first (compilation, ``map`` plans, caches)
and reports the median over ``repeats`` timed runs; the machine is shared, so medians rather than means.

=========================  =================================================================================
single call                ``LegModel.evaluate_fluid(q, qd)`` with 1-D arrays: the public one-state path
                           (zero-copy buffer of the compiled function, outputs as a dict of arrays)
raw ca.Function            the compiled ``ca.Function`` called directly, with numpy arguments and with
                           prebuilt ``ca.DM`` arguments (CasADi converts every argument and result)
CasADi call overhead       ``Function("trivial", [x], [2 x])`` of one SX scalar called with a float: the
                           floor of any call from Python; timed in turns with each case's single calls, and
                           the ratio single / overhead is the median of the per-run ratios
batched                    ``LegModel.batched("fluid_torque")`` on n x N arrays, N = 100,000 (10,000 quick):
                           one call per timed run, reported per state; it maps over ``Batched.threads``
                           threads, so it is also timed (in turns) with one thread: the figure a loaded
                           machine gives
numpy baseline             :func:`crabster_plan.model.reference.fluid_torque_strips`, a plain numpy strip loop
                           (midpoint strips), with 10 and 50 strips, timed over 200 states (20 quick)
accuracy                   ``|tau - tau_ref| / |tau_ref|`` (2-norm over the joints, per state) on each of
                           ``tau_drag``, ``tau_lift`` and ``tau_fluid``, over 10,000 random states per robot
                           (500 quick) in still water and 10,000 more in a random current (uniform in
                           +-0.2 m/s per body axis); the worst and the 99.9th percentile are reported.
                           ``tau_ref``: :func:`crabster_plan.model.reference.fluid_torque_converged` (numpy
                           strips, vectorized over states, Richardson-extrapolated midpoint rule) with 240
                           strips, recomputed with 720 strips on the 20 states per flow and part where the
                           recommended quadrature differs most from it (and wherever it differs by more than
                           1e-7); the largest change there is reported as the reference's own error.
                           The numpy baselines' errors are measured on the first 200 still-water states
build time                 in a fresh Python process with ``CRABSTER_PLAN_CACHE`` set to an empty temporary
                           folder: time from ``LegModel(...)`` to the first ``evaluate_fluid`` result (SX
                           graph, C generation and compilation, loading, first call); then in a second fresh
                           process on the same (now filled) cache. A new process is needed because compiled
                           functions are also memoized per process.
=========================  =================================================================================

Speed-up is baseline time / our time, per state. The other timings use the configured disk cache
(:func:`crabster_plan.model.compiled.cache_dir`); compiling into it is not part of any timing.

bench solve
-----------
Writes ``<output>/bench_solve.md``. Problems ``problems/rear_leg_swing.yaml`` (4 DOF, 50 Hermite-Simpson
intervals, as shipped) and ``problems/forward_leg_swing.yaml`` (6 DOF, 100 intervals).

=========================  =================================================================================
solve time                 ``Transcription(problem)`` built once, one untimed warm-up ``solve(progress=False)``
                           (reported as "first solve"), then ``repeats`` timed calls of ``solve(progress=False)``
                           (the whole call: IPOPT set-up, initial guess, solve, post-processing); medians. The
                           IPOPT instance each call creates is captured (``casadi.nlpsol`` is wrapped for the
                           duration of the call) to read its iteration count and the wall time spent in each
                           NLP function; the rest of the IPOPT call is IPOPT itself (linear algebra, MUMPS)
model build                ``Transcription(problem)`` in a fresh Python process with ``CRABSTER_PLAN_CACHE`` set
                           to an empty temporary folder (SX graphs, C generation, gcc -O0, loading, MX
                           assembly; it starts the background gcc -O1 build of the NLP library, which is
                           waited for and timed), then in a second fresh process on the filled cache; each
                           process also times its first solve. One problem per pair of processes; medians over
                           min(repeats, 3) pairs (one rear-leg pair without background builds, quick). The
                           in-process timings start after the default cache holds the -O1 libraries
scaling                    the rear-leg problem with 25, 50, 100, 200, 400 intervals (25, 50 quick): solve time,
                           iterations and time per iteration per interval, the sizes taking turns within each
                           timed run; the 50-interval row is the rear-leg solve time
baseline                   the formulation a user writes first, on the same rear-leg problem: CasADi ``Opti``
                           with MX expressions, explicit dynamics ``qdd = M^-1 (...)`` by
                           ``LegModel.forward_dynamics`` called on MX symbols in a Python loop (no compiled
                           functions, no ``map``), states ``[q; qd]`` at the knots, torques at knots and
                           midpoints, Hermite-Simpson in its compressed (textbook) form, Simpson quadrature of
                           ``qd.D + w_e |tau|^2``; IPOPT with the same ``tol`` and ``mu_strategy``. Same
                           minimum-jerk initial guess as ours (torques by inverse dynamics). Each timed run builds
                           a new ``Opti`` (build timed apart) and solves it, right after one timed solve of ours:
                           the speed-up is the median of the per-run ratios
competent baseline         the same problem as someone who knows CasADi writes it (not in quick runs):
                           implicit dynamics (accelerations and torques are variables at knots and midpoints,
                           ``inverse_dynamics(q, qd, qdd) = tau`` a constraint; no ``M^-1``), one SX function
                           per knot and one per interval, ``map`` over the grid, the NLP expanded to one SX graph
                           (``expand``, faster here than MX with mapped SX functions), Hermite-Simpson in the
                           same compressed form, same objective, bounds, guess and IPOPT options. Built once
                           (timed), solved once (timed, "first"), then re-solved ``min(repeats, 3)`` times with
                           the solver kept, each right after one timed solve of ours
=========================  =================================================================================
"""

from __future__ import annotations

import base64
import json
import math
import os
import pickle
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from crabster_plan.bench.cli import bench_cli
from crabster_plan.bench.harness import _cpu_name, _num, _table, _verdict
from crabster_plan.bench.retime import bench_retime
from crabster_plan.bench.stroke import bench_stroke, strokes_section
from crabster_plan.io.atomic import raise_if_interrupt, write_text_atomic
from crabster_plan.io.errors import SolveError
from crabster_plan.model.compiled import Batched, cache_dir, pending_builds, thread_count, version_info
from crabster_plan.model.constants import GRAVITY
from crabster_plan.model.hydrodynamics import RECOMMENDED, Quadrature
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.mjcf import to_mjcf
from crabster_plan.model.points import leg_points_body
from crabster_plan.model.reference import fluid_torque_strips, fluid_torque_strips_batched
from crabster_plan.model.robot import Leg
from crabster_plan.model.robot_file import load_robot
from crabster_plan.motion.trajectory import quintic_guess
from crabster_plan.plan.problem import load_problem
from crabster_plan.plan.transcription import REGULARIZATION, Transcription

ROBOTS_DIR = Path(__file__).resolve().parents[2] / "problems" / "robots"
ROBOT_FILES = ("scara_paper.yaml", "cr6000_rear_leg.yaml", "cr6000_forward_leg.yaml")
QUADRATURES = (("strips", 10), ("strips", 50), ("gauss", 10), (RECOMMENDED.method, RECOMMENDED.n))
RECOMMENDED_LABEL = RECOMMENDED.label
BASELINE_STRIPS = (10, 50)
REFERENCE_STRIPS = 240  # per segment, fluid_torque_converged (Richardson: 240 and 480 midpoint strips)
ACCURACY_CURRENT = 0.2  # [m/s] per body axis, the random currents of the accuracy states
ACCURACY_PARTS = ("tau_drag", "tau_lift", "tau_fluid")
BASELINE_ERROR_STATES = 200

TARGET_ROBOT = "cr6000_rear_leg"
TARGET_BATCH_US = 1.0  # vectorized, per state, recommended quadrature
TARGET_SINGLE_OVER_OVERHEAD = 2.0  # single call / bare CasADi call
TARGET_ACCURACY = 1e-6  # recommended quadrature, every robot


@dataclass(frozen=True)
class Settings:
    """Sizes of one benchmark run."""

    repeats: int
    batch_states: int
    single_calls: int  # calls per timed run of a single-state path
    baseline_states: int  # states per timed run of the numpy loop
    accuracy_states: int  # per robot and flow condition (still water, current)
    build_all: bool  # build times for every quadrature (else the recommended one only)
    quick: bool = False
    seed: int = 2024
    # quick runs (a smoke test of the tables) time the recommended quadrature only: every other one is a gcc run
    # of seconds on a cold cache and measures nothing a smoke test needs
    quadratures: tuple[tuple[str, int], ...] = QUADRATURES

    @classmethod
    def make(cls, repeats: int, quick: bool) -> Settings:
        if repeats < 1:
            raise ValueError(f"repeats must be >= 1, got {repeats}")
        if quick:
            return cls(repeats, 10_000, 300, 20, 500, build_all=False, quick=True,
                       quadratures=((RECOMMENDED.method, RECOMMENDED.n),))
        return cls(repeats, 100_000, 2000, 200, 10_000, build_all=True)


@dataclass(frozen=True)
class Case:
    """Timings [µs] and accuracy of one robot and quadrature."""

    robot: str
    dof: int
    quadrature: str
    error: float  # worst relative error over the parts and both flow conditions
    single_us: float
    raw_us: float
    raw_dm_us: float
    batched_us: float  # per state, the default batched path (``Batched.threads`` threads)
    batched_1t_us: float  # per state, one thread
    batched_best_us: float  # per state, the fastest run of the default path (context only)
    single_over_overhead: float  # median over runs of (single call / bare CasADi call in the same run)
    native: bool  # compiled to C (False: CasADi's virtual machine)
    accuracy: tuple[tuple[str, str, float, float], ...] = ()  # (flow, part, worst, 99.9th percentile)


@dataclass(frozen=True)
class BaselineCase:
    robot: str
    dof: int
    strips: int
    error: float
    per_state_us: float  # the per-state loop (fluid_torque_strips)
    vectorised_error: float = float("nan")
    vectorised_us: float = float("nan")  # vectorised over states and strips (fluid_torque_strips_batched)


def run_bench(what: str, output_dir: Path, repeats: int = 7, quick: bool = False) -> Path:
    """Run the benchmark ``what`` (``"torque"``, ``"solve"``, ``"retime"``, ``"stroke"``, ``"cli"``,
    ``"campaign"``, ``"gait"``), write its
    markdown to ``output_dir`` and return the path."""

    from crabster_plan.bench.campaign import bench_campaign  # Dask and the campaign layer only where they run
    from crabster_plan.bench.gait import bench_gait

    benches: dict[str, Callable[[Path, Settings], Path]] = {"torque": bench_torque, "solve": bench_solve,
                                                             "retime": bench_retime, "stroke": bench_stroke,
                                                             "cli": bench_cli, "campaign": bench_campaign,
                                                             "gait": bench_gait}
    if what not in benches:
        raise ValueError(f"unknown benchmark {what!r}; expected one of {', '.join(benches)}")
    return benches[what](Path(output_dir), Settings.make(repeats, quick))


def _progress(msg: str, what: str = "torque") -> None:
    print(f"bench {what}: {msg}", file=sys.stderr, flush=True)


def _interleaved(fns: Sequence[tuple[Callable[..., Any], Sequence[Any]]], calls: int, repeats: int
                 ) -> list[list[float]]:
    """Seconds per call of each ``f(*args)`` in ``fns``, one sample per timed run of ``calls`` calls, after a
    warm-up. The functions take turns within each run, so a slow spell of the shared machine (it flips
    between speeds that differ by ~1.5x for a fraction of a second) hits all of them alike, and their
    per-run ratios stay meaningful."""
    for f, args in fns:
        for _ in range(max(1, calls // 5)):
            f(*args)
    samples: list[list[float]] = [[] for _ in fns]
    for _ in range(repeats):
        for i, (f, args) in enumerate(fns):
            t0 = time.perf_counter()
            for _ in range(calls):
                f(*args)
            samples[i].append((time.perf_counter() - t0) / calls)
    return samples


def _random_states(leg: Leg, count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``q, qd`` (n x count): positions within the joint limits, velocities within the velocity limits."""

    lo, hi, vmax = [], [], []
    for j in leg.joints:
        span = math.pi if j.type == "revolute" else 0.1
        lo.append(-span if j.limits.lower is None else j.limits.lower)
        hi.append(span if j.limits.upper is None else j.limits.upper)
        vmax.append(1.0 if j.limits.velocity is None else j.limits.velocity)
    lo_, hi_, v_ = (np.array(x)[:, None] for x in (lo, hi, vmax))
    q = lo_ + (hi_ - lo_) * rng.random((leg.dof, count))
    qd = v_ * (2 * rng.random((leg.dof, count)) - 1)
    return q, qd


def _rel_error(tau: np.ndarray, ref: np.ndarray) -> float:
    """Max over states (columns) of the 2-norm error relative to the reference's 2-norm."""

    return float(np.max(_rel_errors(tau, ref)))


def _rel_errors(tau: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Per state (column): 2-norm error relative to the reference's 2-norm."""
    import numpy as np

    return np.linalg.norm(tau - ref, axis=0) / np.linalg.norm(ref, axis=0)


def _accuracy_sets(leg: Leg, rho: float, count: int, rng: np.random.Generator) -> dict[str, tuple]:
    """``{"still" | "current": (q, qd, flow, reference)}``: seeded states, random currents and the converged
    reference torques (:func:`crabster_plan.model.reference.fluid_torque_converged`)."""
    import numpy as np

    from crabster_plan.model.reference import fluid_torque_converged

    sets = {}
    for name in ("still", "current"):
        q, qd = _random_states(leg, count, rng)
        flow = (rng.uniform(-ACCURACY_CURRENT, ACCURACY_CURRENT, (3, count)) if name == "current"
                else np.zeros((3, count)))
        sets[name] = (q, qd, flow, fluid_torque_converged(leg, rho, q, qd, flow, strips=REFERENCE_STRIPS))
    return sets


def _accuracy(model: Any, sets: dict[str, tuple]) -> tuple[float, tuple, dict[str, np.ndarray]]:
    """Worst error over parts and flows, the ``(flow, part, worst, p99.9)`` rows and the per-state error of
    ``tau_fluid`` per flow. Parts that vanish in the reference (no lift on circles) are skipped."""
    import numpy as np

    rows, per_state = [], {}
    for name, (q, qd, flow, ref) in sets.items():
        out = dict(zip(ACCURACY_PARTS, model.batched("fluid_torque")(q, qd, flow, 0.0)[:3], strict=True))
        for part in ACCURACY_PARTS:
            if not np.any(np.abs(ref[part]) > 1e-12):
                continue
            err = _rel_errors(out[part], ref[part])
            per_state[f"{name}.{part}"] = err
            rows.append((name, part, float(err.max()), float(np.quantile(err, 0.999))))
    return max(r[2] for r in rows), tuple(rows), per_state


def _refine_reference(leg: Leg, rho: float, sets: dict[str, tuple], hardest: dict[str, np.ndarray]) -> float:
    """Recompute the reference with 3x the strips on the 20 states per flow and part where the recommended
    quadrature differs most from it, and on every state where it differs by more than a tenth of the target,
    and put those values into ``sets`` (in place): the reported errors then measure the quadrature, not the
    reference. Returns the reference's estimated error: the largest change on those states."""
    import numpy as np

    from crabster_plan.model.reference import fluid_torque_converged

    worst = 0.0
    for name, (q, qd, flow, ref) in sets.items():
        errs = [e for key, e in hardest.items() if key.startswith(name + ".")]
        idx = sorted({int(k) for e in errs for k in np.argsort(e)[-20:]}
                     | {int(k) for e in errs for k in np.flatnonzero(e > 0.1 * TARGET_ACCURACY)})
        fine = fluid_torque_converged(leg, rho, q[:, idx], qd[:, idx], flow[:, idx], strips=3 * REFERENCE_STRIPS)
        for part in ACCURACY_PARTS:
            if np.any(np.abs(fine[part]) > 1e-12):
                worst = max(worst, _rel_error(ref[part][:, idx], fine[part]))
            ref[part][:, idx] = fine[part]
    return worst


def _strips_tau(leg: Leg, rho: float, q: np.ndarray, qd: np.ndarray, strips: int) -> np.ndarray:
    return np.column_stack([fluid_torque_strips(leg, rho, q[:, k], qd[:, k], strips=strips)["tau_fluid"]
                            for k in range(q.shape[1])])


def _baseline_per_state(leg: Leg, rho: float, q: np.ndarray, qd: np.ndarray, strips: int,
                        repeats: int) -> float:
    """Median seconds per state of the numpy strip loop over the columns of ``q, qd``."""

    cols = [(q[:, k].copy(), qd[:, k].copy()) for k in range(q.shape[1])]
    for qk, qdk in cols[:5]:
        fluid_torque_strips(leg, rho, qk, qdk, strips=strips)
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for qk, qdk in cols:
            fluid_torque_strips(leg, rho, qk, qdk, strips=strips)
        samples.append((time.perf_counter() - t0) / len(cols))
    return statistics.median(samples)


VECTORISED_STATES = 10_000  # states per timed run of the vectorised numpy baseline
VECTORISED_CHUNK = 1_000  # states per numpy call (the state x strip arrays stay in the caches)


def _vectorised_per_state(leg: Leg, rho: float, q: np.ndarray, qd: np.ndarray, strips: int,
                          repeats: int) -> float:
    """Median seconds per state of the numpy baseline vectorised over states and strips."""
    zero = np.zeros(3)
    fluid_torque_strips_batched(leg, rho, q[:, :10], qd[:, :10], zero, strips)
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for lo in range(0, q.shape[1], VECTORISED_CHUNK):
            fluid_torque_strips_batched(leg, rho, q[:, lo:lo + VECTORISED_CHUNK], qd[:, lo:lo + VECTORISED_CHUNK],
                                        zero, strips)
        samples.append((time.perf_counter() - t0) / q.shape[1])
    return statistics.median(samples)


# --------------------------------------------------------------------------------------------------------
# build time, measured in fresh processes
# --------------------------------------------------------------------------------------------------------

def _first_results(cases: list[list]) -> list[dict[str, float]]:
    """In this process: for each ``[robot file, method, n]``, seconds from ``LegModel(...)`` to the first
    ``evaluate_fluid`` result, split into SX graph, compile-or-load, and first call."""


    out = []
    for path, method, n in cases:
        robot = load_robot(path)
        t0 = time.perf_counter()
        model = LegModel(robot, None, Quadrature(method, n))
        model.fluid_torque  # noqa: B018 (builds the SX graph)
        t1 = time.perf_counter()
        model.compiled("fluid_torque")
        t2 = time.perf_counter()
        model.evaluate_fluid(np.zeros(model.n), np.ones(model.n))
        t3 = time.perf_counter()
        out.append({"graph": t1 - t0, "compile": t2 - t1, "first": t3 - t2, "total": t3 - t0})
    return out


def _child_main() -> None:
    """Entry point of the measuring subprocess: cases as JSON on stdin, timings as JSON on stdout."""
    print(json.dumps(_first_results(json.loads(sys.stdin.read()))))


def _in_fresh_process(cases: list, cache: Path, entry: str = "_child_main", env_extra: dict[str, str] | None = None
                      ) -> list[dict[str, Any]]:
    env = dict(os.environ, CRABSTER_PLAN_CACHE=str(cache), **(env_extra or {}))
    root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH", "")) if p)
    code = f"from crabster_plan.bench.core import {entry}; {entry}()"
    proc = subprocess.run([sys.executable, "-c", code], input=json.dumps(cases), capture_output=True,
                          text=True, env=env)
    if proc.returncode != 0:
        raise RuntimeError(f"build-time subprocess failed ({proc.returncode}): {proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _build_times(cases: list[list], repeats: int) -> list[dict[str, dict[str, float]]]:
    """Per case, medians over ``repeats`` of the cold (empty cache) and warm (disk cache) timings."""
    cold: list[list[dict]] = [[] for _ in cases]
    warm: list[list[dict]] = [[] for _ in cases]
    for r in range(repeats):
        with tempfile.TemporaryDirectory(prefix="crabster_bench_cache_") as tmp:
            for i, t in enumerate(_in_fresh_process(cases, Path(tmp))):
                cold[i].append(t)
            for i, t in enumerate(_in_fresh_process(cases, Path(tmp))):
                warm[i].append(t)
        _progress(f"build time, run {r + 1}/{repeats}: cold {sum(c[-1]['total'] for c in cold):.2f} s, "
                  f"disk cache {sum(w[-1]['total'] for w in warm):.2f} s for {len(cases)} functions")

    def med(samples: list[dict]) -> dict[str, float]:
        return {k: statistics.median(s[k] for s in samples) for k in samples[0]}

    return [{"cold": med(c), "warm": med(w)} for c, w in zip(cold, warm, strict=True)]


# --------------------------------------------------------------------------------------------------------
# the benchmark
# --------------------------------------------------------------------------------------------------------

def _robot_path(file: str) -> Path:
    for folder in (ROBOTS_DIR, Path.cwd() / "problems" / "robots"):
        if (folder / file).exists():
            return folder / file
    raise FileNotFoundError(f"robot file {file} not found in {ROBOTS_DIR} or ./problems/robots")


def _bench_robot(file: str, s: Settings, trivial: Any
                 ) -> tuple[list[Case], list[BaselineCase], float, list[float]]:
    """One robot: its cases, its numpy baselines, the estimated error of the reference and the bare-call
    samples [s]."""


    robot = load_robot(_robot_path(file))
    leg, rho = robot.leg(), robot.fluid.density
    rng = np.random.default_rng(s.seed)
    Q, QD = _random_states(leg, s.batch_states, rng)
    zero3 = np.zeros(3)

    t0 = time.perf_counter()
    sets = _accuracy_sets(leg, rho, s.accuracy_states, rng)
    _progress(f"{robot.name}: reference ({REFERENCE_STRIPS} strips, 2 x {s.accuracy_states} states) in "
              f"{time.perf_counter() - t0:.1f} s")
    qa, qda, _, ref_still = sets["still"]
    nb_err = min(BASELINE_ERROR_STATES, s.accuracy_states)
    qa, qda, ref = qa[:, :nb_err], qda[:, :nb_err], ref_still["tau_fluid"][:, :nb_err]

    baselines = []
    for strips in BASELINE_STRIPS:
        err = _rel_error(_strips_tau(leg, rho, qa, qda, strips), ref)
        nb = s.baseline_states
        us = 1e6 * _baseline_per_state(leg, rho, Q[:, :nb], QD[:, :nb], strips, s.repeats)
        verr = _rel_error(fluid_torque_strips_batched(leg, rho, qa, qda, strips=strips), ref)
        vus = 1e6 * _vectorised_per_state(leg, rho, Q[:, :VECTORISED_STATES], QD[:, :VECTORISED_STATES], strips,
                                          s.repeats)
        baselines.append(BaselineCase(robot.name, leg.dof, strips, err, us, verr, vus))
        _progress(f"{robot.name} numpy strips={strips}: {us:.1f} µs/state, error {err:.1e}; vectorised "
                  f"{vus:.2f} µs/state, error {verr:.1e}")

    q1, qd1 = Q[:, 0].copy(), QD[:, 0].copy()
    q1_dm, qd1_dm, zero_dm = ca.DM(q1), ca.DM(qd1), ca.DM(zero3)
    med = statistics.median
    per_state = 1e6 / s.batch_states
    cases, overhead = [], []
    ref_error = float("nan")
    for method, n in s.quadratures:
        label = f"{method}-{n}"
        model = LegModel(robot, leg, Quadrature(method, n))
        f = model.compiled("fluid_torque")  # compiled (or loaded) here, outside every timing
        native = f is not model.fluid_torque
        over, single, raw, raw_dm = _interleaved(
            [(trivial, (0.5,)), (model.evaluate_fluid, (q1, qd1)), (f, (q1, qd1, zero3, 0.0)),
             (f, (q1_dm, qd1_dm, zero_dm, 0.0))], s.single_calls, s.repeats)
        overhead += over
        ratio = med(a / b for a, b in zip(single, over, strict=True))
        args = (Q, QD, zero3, 0.0)
        batch, batch_1t = _interleaved([(model.batched("fluid_torque"), args), (Batched(f, 1), args)], 1,
                                       s.repeats)
        err, acc, per_state_err = _accuracy(model, sets)
        if label == RECOMMENDED_LABEL:
            ref_error = _refine_reference(leg, rho, sets, per_state_err)
            err, acc, _ = _accuracy(model, sets)
        case = Case(robot.name, leg.dof, label, err, 1e6 * med(single), 1e6 * med(raw), 1e6 * med(raw_dm),
                    per_state * med(batch), per_state * med(batch_1t), per_state * min(batch), ratio, native,
                    acc)
        cases.append(case)
        _progress(f"{robot.name} {label}: single {case.single_us:.2f} µs ({ratio:.2f} x bare call "
                  f"{1e6 * med(over):.2f} µs), raw {case.raw_us:.2f} µs, "
                  f"batched {case.batched_us:.3f} µs/state ({case.batched_1t_us:.3f} on one thread), "
                  f"error {err:.1e}" + ("" if native else " (CasADi VM, not compiled)"))
    return cases, baselines, ref_error, overhead


def bench_torque(output_dir: Path, s: Settings) -> Path:
    """Measure ``D(q, qd)`` as described in the module docstring; write ``output_dir/bench_torque.md``."""


    started = datetime.now().astimezone()
    load_start = os.getloadavg()
    x = ca.SX.sym("x")
    trivial = ca.Function("trivial", [x], [2 * x])
    overhead_samples: list[float] = []
    cases: list[Case] = []
    baselines: list[BaselineCase] = []
    ref_resolution: dict[str, float] = {}
    for file in ROBOT_FILES:
        c, b, ref_error, over = _bench_robot(file, s, trivial)
        cases += c
        baselines += b
        ref_resolution[c[0].robot] = ref_error
        overhead_samples += over
    overhead_us = 1e6 * statistics.median(overhead_samples)
    overhead_range = (1e6 * min(overhead_samples), 1e6 * max(overhead_samples))
    _progress(f"bare CasADi call: {overhead_us:.2f} µs")

    quads = [(m, n) for m, n in s.quadratures if s.build_all or f"{m}-{n}" == RECOMMENDED_LABEL]
    # a quick run times the cold build of the smallest robot only (each is a gcc run in an empty cache)
    build_files = ROBOT_FILES[:1] if s.quick else ROBOT_FILES
    build_cases = [[str(_robot_path(file)), m, n] for file in build_files for m, n in quads]
    names = {file: load_robot(_robot_path(file)).name for file in build_files}
    build_labels = [(names[file], f"{m}-{n}") for file in build_files for m, n in quads]
    builds = _build_times(build_cases, s.repeats)

    info = {"date": started.isoformat(timespec="seconds"), "cpu count": str(os.cpu_count()),
            "processor": _cpu_name(), "platform": platform.platform(), **version_info(),
            "batched threads": str(Batched(trivial).threads),
            "load average (1 min) at start / end": f"{load_start[0]:.2f} / {os.getloadavg()[0]:.2f}",
            "wall time of the benchmark": f"{(datetime.now().astimezone() - started).total_seconds():.0f} s"}
    md = _render(info, s, cases, baselines, (overhead_us, *overhead_range), ref_resolution,
                 list(zip(build_labels, builds, strict=True)))
    md += _bench_dynamics(s)
    path = write_text_atomic(Path(output_dir) / "bench_torque.md", md)
    _progress(f"wrote {path}")
    return path


def _render(info: dict[str, str], s: Settings, cases: list[Case], baselines: list[BaselineCase],
            overhead: tuple[float, float, float], ref_resolution: dict[str, float],
            builds: list[tuple[tuple[str, str], dict[str, dict[str, float]]]]) -> str:
    overhead_us, overhead_lo, overhead_hi = overhead
    base = {(b.robot, b.strips): b for b in baselines}
    rec = [c for c in cases if c.quadrature == RECOMMENDED_LABEL]
    target = next(c for c in rec if c.robot == TARGET_ROBOT)
    worst_err = max(rec, key=lambda c: c.error)
    lines = ["# Benchmark: fluid torque D(q, qd)", "",
             f"`crabster-plan bench torque`{' --quick' if s.quick else ''}: "
             f"{s.batch_states:,} random states for the batched path, {s.repeats} timed runs per case "
             f"(medians), {s.single_calls} calls per run of a single-state path, {s.baseline_states} states "
             f"per run of the numpy baseline, accuracy on {s.accuracy_states:,} states in still water and "
             f"{s.accuracy_states:,} in a current per robot against a converged numpy integration "
             f"({REFERENCE_STRIPS} Richardson strips). Methodology: docstring of `crabster_plan/bench/core.py`.",
             "",
             "## Machine", "", *_table(("item", "value"), list(info.items())), "",
             "## Targets", "",
             f"- {_verdict(target.batched_us <= TARGET_BATCH_US)} vectorized D(q, qd) of the 4-DOF "
             f"`{TARGET_ROBOT}` at {RECOMMENDED_LABEL}: {_num(target.batched_us)} µs per state "
             f"(median; target <= {TARGET_BATCH_US:g} µs). Fastest run {_num(target.batched_best_us)} µs; "
             f"one thread {_num(target.batched_1t_us)} µs (when it is close to the median, the second core "
             "was busy with other work: see the load average).",
             f"- {_verdict(target.single_over_overhead <= TARGET_SINGLE_OVER_OVERHEAD)} single call "
             f"(`evaluate_fluid`) of `{TARGET_ROBOT}` at {RECOMMENDED_LABEL}: {_num(target.single_us)} µs, "
             f"{target.single_over_overhead:.2f} x the bare CasADi call (median of per-run ratios; bare call "
             f"{_num(overhead_us)} µs; target <= {TARGET_SINGLE_OVER_OVERHEAD:g} x). All robots: "
             + ", ".join(f"`{c.robot}` {c.single_over_overhead:.2f} x" for c in rec),
             f"- {_verdict(worst_err.error <= TARGET_ACCURACY)} accuracy of {RECOMMENDED_LABEL}: max "
             f"relative error {worst_err.error:.1e} over every state, with and without current, and every part "
             f"(tau_drag, tau_lift, tau_fluid; worst robot `{worst_err.robot}`; target <= "
             f"{TARGET_ACCURACY:g}); 99.9th percentile "
             f"{max(a[3] for a in worst_err.accuracy):.1e}", ""]
    if not all(c.native for c in cases):
        lines += ["Some functions were not compiled (CasADi virtual machine): "
                  + ", ".join(f"{c.robot} {c.quadrature}" for c in cases if not c.native), ""]
    header = ("robot", "DOF", "quadrature", "max rel. error", "single call [µs]", "single / bare call",
              "raw ca.Function, numpy args [µs]", "raw ca.Function, DM args [µs]", "batched [µs/state]",
              "batched, 1 thread [µs/state]", "speed-up single vs numpy-10", "speed-up batched vs numpy-10",
              "speed-up batched vs numpy-50", "speed-up batched vs vectorised numpy-10",
              "speed-up batched vs vectorised numpy-50")
    rows = []
    for c in cases:
        b10, b50 = base[(c.robot, 10)], base[(c.robot, 50)]
        name = c.quadrature + (" (recommended)" if c.quadrature == RECOMMENDED_LABEL else "")
        rows.append((c.robot, str(c.dof), name, f"{c.error:.1e}", _num(c.single_us),
                     _num(c.single_over_overhead), _num(c.raw_us), _num(c.raw_dm_us), _num(c.batched_us),
                     _num(c.batched_1t_us), _num(b10.per_state_us / c.single_us),
                     _num(b10.per_state_us / c.batched_us), _num(b50.per_state_us / c.batched_us),
                     _num(b10.vectorised_us / c.batched_us), _num(b50.vectorised_us / c.batched_us)))
    lines += ["## D(q, qd): time per evaluation and accuracy", "",
              "Error: max over states (still water and current) and parts of |tau - ref| / |ref| (section "
              "Accuracy). Speed-up: numpy baseline time per state "
              "/ ours. `strips-n` is the paper's end-point rule, the numpy baseline uses midpoints.", "",
              *_table(header, rows), ""]
    arows = [(c.robot, c.quadrature + (" (recommended)" if c.quadrature == RECOMMENDED_LABEL else ""), flow, part,
              f"{worst:.1e}", f"{p999:.1e}") for c in cases for flow, part, worst, p999 in c.accuracy]
    lines += ["## Accuracy: worst and 99.9th percentile per part", "",
              f"Relative error |tau - ref| / |ref| (2-norm over the joints) per state, {s.accuracy_states:,} "
              "seeded random states "
              f"per robot in still water and as many in a random current (uniform in +-{ACCURACY_CURRENT:g} m/s "
              "per body axis); ref: `crabster_plan.model.reference.fluid_torque_converged`. Parts that vanish "
              "(no lift on circular sections) are left out.", "",
              *_table(("robot", "quadrature", "flow", "part", "worst", "99.9th percentile"), arows), ""]
    lines += ["## Baselines: numpy strips, a loop over states and vectorised", "",
              "The loop: `crabster_plan.model.reference.fluid_torque_strips`, one state per call (what a user "
              "writes first). Vectorised: `fluid_torque_strips_batched`, every state and strip of a chunk of "
              f"{VECTORISED_CHUNK:,} states in one set of numpy array operations ({VECTORISED_STATES:,} states "
              "per run): what a user writes for speed. Both use the same midpoint strips, so their errors "
              "agree; compare ours with them at matched accuracy (section Accuracy).", "",
              *_table(("robot", "DOF", "strips", "max rel. error", "loop: per state [µs]",
                       "vectorised: max rel. error", "vectorised: per state [µs]"),
                      [(b.robot, str(b.dof), str(b.strips), f"{b.error:.1e}", _num(b.per_state_us),
                        f"{b.vectorised_error:.1e}", _num(b.vectorised_us)) for b in baselines]), "",
              f"Baseline errors on the first {BASELINE_ERROR_STATES} still-water accuracy states (tau_fluid). "
              f"Estimated error of the {REFERENCE_STRIPS}-strip reference itself (its change when recomputed "
              f"with {3 * REFERENCE_STRIPS} strips on the 20 states per flow and part where {RECOMMENDED_LABEL} "
              "differs most from it, and wherever it differs by more than 1e-7; those states keep the finer "
              "reference): "
              + ", ".join(f"`{k}` {v:.1e}" for k, v in ref_resolution.items())
              + "; errors below it measure the reference, not the quadrature.", "",
              "## CasADi call overhead", "",
              f"`Function('trivial', [x], [2 x])` (one SX scalar) called from Python with a float: "
              f"{_num(overhead_us)} µs per call, median of {len(ROBOT_FILES) * len(s.quadratures) * s.repeats} "
              f"runs (range {_num(overhead_lo)} to {_num(overhead_hi)} µs), each taking turns with the "
              "single-call runs of a case; the column 'single / bare call' is the median of the per-run "
              "ratios.", ""]
    brows = [(robot, quad, _num(t["cold"]["graph"]), _num(t["cold"]["compile"]), _num(t["cold"]["first"]),
              _num(t["cold"]["total"]), _num(t["warm"]["total"]), _num(t["warm"]["graph"]))
             for (robot, quad), t in builds]
    lines += ["## Build time (time to first result, fresh process)", "",
              "Cold: empty `CRABSTER_PLAN_CACHE`. Disk cache: a second fresh process on the filled cache "
              "(the SX graph is rebuilt and hashed, the shared library loaded).", "",
              *_table(("robot", "quadrature", "cold: SX graph [s]", "cold: C generate + compile + load [s]",
                       "cold: first call [s]", "cold: total [s]", "disk cache: total [s]",
                       "disk cache: SX graph [s]"), brows), ""]
    return "\n".join(lines)


TARGET_ID_US = 3.0
DYNAMICS_ROBOT = "cr6000_forward_leg.yaml"


def _bench_dynamics(s: Settings) -> str:
    """``inverse_dynamics`` of the 6-DOF forward leg (rigid body, added mass, drag and lift, gravity and
    buoyancy) batched per state, against MuJoCo's ``mj_inverse`` on the exported MJCF in the same run."""


    robot = load_robot(_robot_path(DYNAMICS_ROBOT))
    rng = np.random.default_rng(7)
    n_states = s.batch_states
    rows = []
    target = None
    for quad in (Quadrature("gauss", 10),) if s.quick else (Quadrature("gauss", 10), RECOMMENDED):
        model = LegModel(robot, quadrature=quad)
        q, qd = _random_states(model.leg, n_states, rng)
        qdd = rng.uniform(-2, 2, (model.n, n_states))
        f = model.batched("inverse_dynamics")
        flow, g = np.array([0.1, 0.0, 0.0]), np.array(GRAVITY)
        f(q, qd, qdd, flow, g, 0.0)
        times = []
        for _ in range(s.repeats):
            t0 = time.perf_counter()
            f(q, qd, qdd, flow, g, 0.0)
            times.append((time.perf_counter() - t0) / n_states * 1e6)
        med = statistics.median(times)
        _progress(f"inverse_dynamics {robot.name} {quad.label}: {med:.3g} µs/state")
        rows.append((f"crabster_plan `inverse_dynamics`, {quad.label}", "rigid + added mass + drag/lift + "
                     "gravity/buoyancy", "batched", _num(med)))
        if quad == Quadrature("gauss", 10):
            target = med
    mj_us = None
    try:
        import mujoco
    except ImportError:  # MuJoCo is a test-only dependency
        mujoco = None
    if mujoco is not None:
        m = mujoco.MjModel.from_xml_string(to_mjcf(robot))
        d = mujoco.MjData(m)
        k = min(n_states, 20000)
        q, qd = _random_states(robot.leg(), k, rng)
        qdd = rng.uniform(-2, 2, (robot.leg().dof, k))
        times = []
        for _ in range(s.repeats):
            t0 = time.perf_counter()
            for i in range(k):
                d.qpos[:] = q[:, i]
                d.qvel[:] = qd[:, i]
                d.qacc[:] = qdd[:, i]
                mujoco.mj_inverse(m, d)
            times.append((time.perf_counter() - t0) / k * 1e6)
        mj_us = statistics.median(times)
        _progress(f"mj_inverse: {mj_us:.3g} µs/state")
        rows.append(("MuJoCo `mj_inverse` on the exported MJCF", "rigid body and gravity only (no water)",
                     "Python loop, one call per state", _num(mj_us)))
    lines = ["", "## Inverse dynamics of the 6-DOF forward leg", "",
             f"`LegModel.inverse_dynamics(q, qd, qdd, flow, gravity, eps = 0)` over {n_states:,} random states "
             f"(median of {s.repeats} runs), flow 0.1 m/s; MuJoCo {('' if mujoco is None else mujoco.__version__)} "
             "`mj_inverse` in the same run, which computes only the rigid-body part of our model.", "",
             f"- {_verdict(target <= TARGET_ID_US)} inverse dynamics including drag at 10 Gauss points per "
             f"segment: {_num(target)} µs per state (target <= {TARGET_ID_US:g} µs)", ""]
    if mj_us is not None:
        lines += [f"- ratio MuJoCo `mj_inverse` per call / ours per state: {mj_us / target:.2f}", ""]
    lines += _table(("function", "model", "path", "µs per state"), rows)
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------------------
# bench solve: the planner (methodology in the module docstring, section "bench solve")
# --------------------------------------------------------------------------------------------------------

PROBLEMS_DIR = ROBOTS_DIR.parent
REAR_PROBLEM = "rear_leg_swing.yaml"
FORWARD_PROBLEM = "forward_leg_swing.yaml"
SCALING_INTERVALS = (25, 50, 100, 200, 400)
SCALING_INTERVALS_QUICK = (25, 50)
BASELINE_REPEATS = 3  # the baseline takes seconds per solve
BASELINE_MAX_ITER = 3000
BUILD_REPEATS = 3  # a cold pair of processes takes a minute with the background -O1 build it waits for

TARGET_REAR_SOLVE_S = 0.3
TARGET_FORWARD_SOLVE_S = 1.5
TARGET_COLD_BUILD_S = 5.0
TARGET_WARM_BUILD_S = 0.5
TARGET_BASELINE_RATIO = 3.0
TARGET_DRAG_AGREEMENT = 0.01  # relative difference of the drag energies, ours vs baseline
EVAL_KEYS = ("nlp_hess_l", "nlp_jac_g", "nlp_grad_f", "nlp_f", "nlp_g")


@dataclass(frozen=True)
class SolveCase:
    """Medians over the timed runs of one problem's ``Transcription.solve``."""

    label: str
    dof: int
    intervals: int
    nx: int
    ng: int
    build_s: float  # Transcription(...) in this process (compiled libraries on disk or already loaded)
    first_s: float  # the untimed warm-up solve
    call_s: float  # median wall time of the whole solve() call
    call_lo: float
    call_hi: float
    ipopt_s: float  # median of Solution.solve_time (the IPOPT call alone)
    iterations: int
    status: str
    success: bool
    drag: float
    effort: float
    objective: float
    evals: dict[str, float]  # median wall time [s] per NLP function over the runs
    runs: int

    @property
    def per_iter_interval_us(self) -> float:
        return 1e6 * self.call_s / max(self.iterations, 1) / self.intervals


@dataclass(frozen=True)
class BaselineSolve:
    nx: int
    ng: int
    build_s: float
    call_s: float
    call_lo: float
    call_hi: float
    iterations: int
    status: str
    success: bool
    objective: float
    drag: float
    effort: float
    evals: dict[str, float]
    ours_s: list[float]  # our solve() timed right before each baseline run
    ratios: list[float]  # per-run baseline / ours
    lowest_z: float  # lowest leg point [m, body frame] of the baseline solution (knots)
    first_s: float = math.nan  # the competent baseline: the first solve of its solver (re-solves in call_s)


def _problem_path(file: str) -> Path:
    for folder in (PROBLEMS_DIR, Path.cwd() / "problems"):
        if (folder / file).exists():
            return folder / file
    raise FileNotFoundError(f"problem file {file} not found in {PROBLEMS_DIR} or ./problems")


class _NlpsolSpy:
    """Keeps the IPOPT instances ``casadi.nlpsol`` creates while active (the planner makes one per solve),
    so that their statistics can be read after the call; ``casadi.nlpsol`` is restored on exit."""

    def __enter__(self) -> _NlpsolSpy:
        self.made: list[Any] = []
        self._orig = orig = ca.nlpsol

        def spy(*args: Any, **kw: Any) -> Any:
            solver = orig(*args, **kw)
            self.made.append(solver)
            return solver

        ca.nlpsol = spy
        return self

    def __exit__(self, *exc: object) -> None:
        ca.nlpsol = self._orig

    def stats(self) -> dict[str, Any]:
        return dict(self.made[-1].stats()) if self.made else {}


def _solve_once(tr: Any) -> tuple[float, Any, dict[str, Any]]:
    """Wall time of one ``tr.solve(progress=False)``, its Solution and the IPOPT statistics."""

    with _NlpsolSpy() as spy:
        t0 = time.perf_counter()
        try:
            sol = tr.solve(progress=False)
        except SolveError as exc:  # measured all the same; the table shows the status
            if exc.solution is None:
                raise
            sol = exc.solution
        wall = time.perf_counter() - t0
    return wall, sol, spy.stats()


def _weighted(problem: Any, terms: dict[str, float]) -> float:
    return sum(t.weight * terms.get(t.name, 0.0) for t in problem.objective)


def _time_solves(items: list[tuple[Any, str]], repeats: int) -> list[tuple[SolveCase, Any]]:
    """Timings of each ``(problem, label)`` and its last Solution. The problems take turns within each timed
    run, so a slow spell of the shared machine hits all of them alike (their ratios are what the scaling
    verdict compares)."""

    trs, firsts, sols = [], [], []
    for problem, label in items:
        tr = Transcription(problem)
        first, sol, _ = _solve_once(tr)
        trs.append(tr)
        firsts.append(first)
        sols.append(sol)
        _progress(f"{label}: built in {tr.build_time:.2f} s, first solve {first:.3f} s", "solve")
    walls: list[list[float]] = [[] for _ in items]
    ipopt: list[list[float]] = [[] for _ in items]
    evals: list[dict[str, list[float]]] = [{k: [] for k in EVAL_KEYS} for _ in items]
    for r in range(repeats):
        for i, tr in enumerate(trs):
            wall, sols[i], stats = _solve_once(tr)
            walls[i].append(wall)
            ipopt[i].append(sols[i].solve_time)
            for k in EVAL_KEYS:
                evals[i][k].append(float(stats.get(f"t_wall_{k}", float("nan"))))
        if len(items) > 1:
            _progress(f"run {r + 1}/{repeats}: " + ", ".join(f"{w[-1]:.3f}" for w in walls) + " s", "solve")
    med = statistics.median
    out = []
    for i, ((problem, label), tr, sol) in enumerate(zip(items, trs, sols, strict=True)):
        w = walls[i]
        case = SolveCase(label, problem.n, problem.intervals, int(tr.x.shape[0]), int(tr.lbg.size),
                         tr.build_time, firsts[i], med(w), min(w), max(w), med(ipopt[i]), sol.iterations,
                         sol.status, sol.success, sol.terms["drag_energy"], sol.terms["effort"],
                         _weighted(problem, sol.terms), {k: med(v) for k, v in evals[i].items()}, repeats)
        _progress(f"{label}: solve {case.call_s:.3f} s (median of {repeats}, range {case.call_lo:.3f} to "
                  f"{case.call_hi:.3f} s), {case.iterations} iterations, {case.status}, drag energy "
                  f"{case.drag:.6g} J", "solve")
        out.append((case, sol))
    return out


def _lowest_point(problem: Any, q: np.ndarray) -> float:
    """Lowest z [m, body frame] over the leg points the seabed constraint checks, at the columns of ``q``."""


    model = LegModel(problem.robot, problem.leg, problem.quadrature, water=problem.water)
    qs = ca.SX.sym("q", problem.n)
    f = ca.Function("z", [qs], [leg_points_body(model, qs, problem.clearance_points)[2, :]])
    return float(np.min(np.asarray(f.map(q.shape[1])(q))))


# -- the straightforward formulation ---------------------------------------------------------------------

def _keep_evals(stats: dict, evals: dict[str, list[float]]) -> dict:
    """Append a solve's wall time per NLP function (IPOPT's statistics) to ``evals``; returns ``stats``."""
    for k in EVAL_KEYS:
        evals[k].append(float(stats.get(f"t_wall_{k}", float("nan"))))
    return stats


def _check_baseline_problem(p: Any) -> None:
    """What both baselines transcribe: fixed-duration, rest-to-rest Hermite-Simpson problems between two postures,
    objective drag energy and effort."""
    if p.duration is None or p.scheme != "hermite_simpson" or p.via or not p.rest_to_rest \
            or p.start.q is None or p.goal.q is None:
        raise ValueError("the baseline handles fixed-duration, rest-to-rest Hermite-Simpson problems between "
                         "two postures only")
    known = {"drag_energy", "effort"}
    if any(t.name not in known and t.weight for t in p.objective):
        raise ValueError(f"the baseline handles the objective terms {', '.join(sorted(known))} only")


def _opti_baseline(problem: Any) -> dict[str, Any]:
    """The rear-leg OCP as a user writes it first with ``casadi.Opti`` (see the module docstring)."""


    p = problem
    _check_baseline_problem(p)
    n, N, T = p.n, p.intervals, p.duration
    model = LegModel(p.robot, p.leg, p.quadrature, water=p.water, still_water=not np.any(p.environment.flow))
    fd, ft = model.forward_dynamics, model.fluid_torque  # SX functions, called on MX symbols
    flow, g, eps = ca.DM(p.environment.flow), ca.DM(p.environment.gravity), p.eps
    w = {t.name: t.weight for t in p.objective}
    h = T / N
    opti = ca.Opti()
    X = opti.variable(2 * n, N + 1)  # [q; qd] at the knots
    U = opti.variable(n, N + 1)  # torque at the knots
    Um = opti.variable(n, N)  # torque at the midpoints

    def f(x: Any, u: Any) -> Any:
        return ca.vertcat(x[n:], fd(x[:n], x[n:], u, flow, g, eps))

    def drag_power(x: Any) -> Any:
        return ca.dot(x[n:], ft(x[:n], x[n:], flow, eps)[3])

    fk = [f(X[:, k], U[:, k]) for k in range(N + 1)]
    drag = effort = 0
    for k in range(N):
        xm = (X[:, k] + X[:, k + 1]) / 2 + h / 8 * (fk[k] - fk[k + 1])
        opti.subject_to(X[:, k + 1] - X[:, k] == h / 6 * (fk[k] + 4 * f(xm, Um[:, k]) + fk[k + 1]))
        drag += h / 6 * (drag_power(X[:, k]) + 4 * drag_power(xm) + drag_power(X[:, k + 1]))
        effort += h / 6 * (ca.sumsqr(U[:, k]) + 4 * ca.sumsqr(Um[:, k]) + ca.sumsqr(U[:, k + 1]))
    objective = w.get("drag_energy", 0.0) * drag + w.get("effort", 0.0) * effort
    opti.minimize(objective)
    lower, upper = p.q_bounds
    vb = p.velocity_bounds
    tb = p.torque_bounds * p.torque_margin
    for k in range(N + 1):
        opti.subject_to(opti.bounded(lower, X[:n, k], upper))
        opti.subject_to(opti.bounded(-vb, X[n:, k], vb))
        opti.subject_to(opti.bounded(-tb, U[:, k], tb))
    for k in range(N):
        opti.subject_to(opti.bounded(-tb, Um[:, k], tb))
    q0, q1 = np.array(p.start.q), np.array(p.goal.q)
    opti.subject_to(X[:, 0] == np.concatenate([q0, np.zeros(n)]))
    opti.subject_to(X[:, N] == np.concatenate([q1, np.zeros(n)]))
    # the same minimum-jerk guess as the planner's, torques by inverse dynamics
    tk = np.linspace(0.0, T, N + 1)
    Qk, Vk, Ak = quintic_guess([(0.0, q0), (T, q1)], tk)
    Qm, Vm, Am = quintic_guess([(0.0, q0), (T, q1)], (tk[:-1] + tk[1:]) / 2)
    inv = model.inverse_dynamics
    opti.set_initial(X, np.vstack([Qk, Vk]))
    opti.set_initial(U, np.asarray(inv(Qk, Vk, Ak, flow, g, eps)))
    opti.set_initial(Um, np.asarray(inv(Qm, Vm, Am, flow, g, eps)))
    opti.solver("ipopt", {"print_time": False},
                {"tol": 1e-8, "mu_strategy": "adaptive", "max_iter": BASELINE_MAX_ITER, "print_level": 0,
                 "sb": "yes"})
    return {"opti": opti, "X": X, "objective": objective, "drag": drag, "effort": effort}


def _bench_baseline(problem: Any, repeats: int) -> BaselineSolve:
    """Each run: one timed solve of ours, then a new ``Opti`` built (timed) and solved (timed)."""

    tr = Transcription(problem)
    _solve_once(tr)
    builds, walls, ours, evals = [], [], [], {k: [] for k in EVAL_KEYS}
    for r in range(repeats):
        ours.append(_solve_once(tr)[0])
        t0 = time.perf_counter()
        b = _opti_baseline(problem)
        builds.append(time.perf_counter() - t0)
        opti = b["opti"]
        t0 = time.perf_counter()
        try:
            sol = opti.solve()
            value = sol.value
        except RuntimeError as exc:  # not converged: report the last iterate and its status
            raise_if_interrupt(exc)
            value = opti.debug.value
        walls.append(time.perf_counter() - t0)
        stats = _keep_evals(opti.stats(), evals)
        _progress(f"baseline run {r + 1}/{repeats}: build {builds[-1]:.2f} s, solve {walls[-1]:.2f} s, "
                  f"{stats.get('iter_count')} iterations, {stats.get('return_status')}; ours {ours[-1]:.3f} s "
                  f"in the same turn", "solve")
    med = statistics.median
    X = value(b["X"])
    return BaselineSolve(int(opti.nx), int(opti.ng), med(builds), med(walls), min(walls), max(walls),
                         int(stats.get("iter_count", -1)), str(stats.get("return_status")),
                         bool(stats.get("success")), float(value(b["objective"])), float(value(b["drag"])),
                         float(value(b["effort"])), {k: med(v) for k, v in evals.items()}, ours,
                         [bw / o for bw, o in zip(walls, ours, strict=True)],
                         _lowest_point(problem, X[:problem.n, :]))


# -- a competent formulation ----------------------------------------------------------------------------

def _competent_baseline(problem: Any) -> dict[str, Any]:
    """The rear-leg OCP as someone who knows CasADi writes it (module docstring, "competent baseline").

    Implicit dynamics: accelerations are variables at knots and midpoints and the torques are the inverse
    dynamics' outputs, bounded as constraints (no ``M^-1``); per-knot and per-interval SX functions,
    ``map`` over the grid, the NLP expanded to one SX graph; Hermite-Simpson in the straightforward baseline's
    compressed form (midpoint states by Hermite interpolation, the midpoint accelerations variables)."""

    p = problem
    _check_baseline_problem(p)
    n, N, T = p.n, p.intervals, p.duration
    model = LegModel(p.robot, p.leg, p.quadrature, water=p.water, still_water=not np.any(p.environment.flow))
    flow, g, eps = ca.DM(p.environment.flow), ca.DM(p.environment.gravity), p.eps
    w = {t.name: t.weight for t in p.objective}
    h = T / N
    q, v, a = (ca.SX.sym(x, n) for x in "qva")
    tau = model.inverse_dynamics(q, v, a, flow, g, eps)
    power = ca.dot(v, model.fluid_torque(q, v, flow, eps)[3])
    point = ca.Function("point", [q, v, a], [tau, power])  # torque, drag power
    q1, v1, a1, am = (ca.SX.sym(x, n) for x in ("q1", "v1", "a1", "am"))
    qm = (q + q1) / 2 + h / 8 * (v - v1)
    vm = (v + v1) / 2 + h / 8 * (a - a1)
    defect = ca.vertcat(q1 - q - h / 6 * (v + 4 * vm + v1), v1 - v - h / 6 * (a + 4 * am + a1))
    interval = ca.Function("interval", [q, v, a, q1, v1, a1, am], [defect, qm, vm])

    sizes = (n * (N + 1),) * 3 + (n * N, n * (N + 1), n * N)
    x = ca.MX.sym("x", sum(sizes))
    Q, V, A, Am, U, Um = (ca.reshape(part, n, -1) for part in ca.vertsplit(x, list(np.cumsum((0, *sizes)))))
    D, Qm, Vm = interval.map(N)(Q[:, :-1], V[:, :-1], A[:, :-1], Q[:, 1:], V[:, 1:], A[:, 1:], Am)
    tau_k, pk = point.map(N + 1)(Q, V, A)
    tau_m, pm = point.map(N)(Qm, Vm, Am)
    ek, em = ca.sum1(U * U), ca.sum1(Um * Um)

    def simpson(knots: Any, mids: Any) -> Any:
        return h / 6 * (ca.sum2(knots[:, :-1]) + 4 * ca.sum2(mids) + ca.sum2(knots[:, 1:]))

    drag, effort = simpson(pk, pm), simpson(ek, em)
    objective = w.get("drag_energy", 0.0) * drag + w.get("effort", 0.0) * effort
    gvec = ca.vertcat(ca.vec(D), ca.vec(tau_k - U), ca.vec(tau_m - Um))  # implicit dynamics: ID(q, qd, qdd) = u
    tb = np.asarray(p.torque_bounds * p.torque_margin, float)
    lbg = np.zeros(gvec.size1())
    lower, upper = (np.asarray(b, float) for b in p.q_bounds)
    vb = np.asarray(p.velocity_bounds, float)
    q0, qN = np.array(p.start.q), np.array(p.goal.q)
    lb = [np.tile(lower, (N + 1, 1)).T, np.tile(-vb, (N + 1, 1)).T]
    ub = [np.tile(upper, (N + 1, 1)).T, np.tile(vb, (N + 1, 1)).T]
    for bounds in (lb, ub):  # rest to rest between the two postures
        bounds[0][:, 0], bounds[0][:, -1] = q0, qN
        bounds[1][:, [0, -1]] = 0.0
    free = np.full(n * (2 * N + 1), np.inf)
    torque = np.tile(tb, 2 * N + 1)
    lbx = np.concatenate([lb[0].ravel("F"), lb[1].ravel("F"), -free, -torque])
    ubx = np.concatenate([ub[0].ravel("F"), ub[1].ravel("F"), free, torque])
    tk = np.linspace(0.0, T, N + 1)
    Qk, Vk, Ak = quintic_guess([(0.0, q0), (T, qN)], tk)
    Qmid, Vmid, Amid = quintic_guess([(0.0, q0), (T, qN)], (tk[:-1] + tk[1:]) / 2)
    inv = model.inverse_dynamics
    Uk, Umid = (np.asarray(inv(*z, flow, g, eps)) for z in ((Qk, Vk, Ak), (Qmid, Vmid, Amid)))
    x0 = np.concatenate([np.asarray(M, float).ravel("F") for M in (Qk, Vk, Ak, Amid, Uk, Umid)])
    solver = ca.nlpsol("competent", "ipopt", {"x": x, "f": objective, "g": gvec},
                       {"expand": True, "print_time": False,
                        "ipopt": {"tol": 1e-8, "mu_strategy": "adaptive", "max_iter": BASELINE_MAX_ITER,
                                  "print_level": 0, "sb": "yes"}})
    terms = ca.Function("terms", [x], [objective, drag, effort])
    return {"solver": solver, "args": {"x0": x0, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": lbg}, "terms": terms}


def _bench_competent(problem: Any, repeats: int) -> BaselineSolve:
    """Build the competent formulation once (timed), solve it once (timed, "first"), then ``repeats`` re-solves
    with the solver kept, each right after one timed solve of ours."""

    tr = Transcription(problem)
    _solve_once(tr)
    t0 = time.perf_counter()
    b = _competent_baseline(problem)
    build = time.perf_counter() - t0
    solver, args = b["solver"], b["args"]
    t0 = time.perf_counter()
    solver(**args)
    first = time.perf_counter() - t0
    walls, ours, evals = [], [], {k: [] for k in EVAL_KEYS}
    for r in range(repeats):
        ours.append(_solve_once(tr)[0])
        t0 = time.perf_counter()
        res = solver(**args)
        walls.append(time.perf_counter() - t0)
        stats = _keep_evals(solver.stats(), evals)
        _progress(f"competent baseline run {r + 1}/{repeats}: re-solve {walls[-1]:.3f} s, "
                  f"{stats.get('iter_count')} iterations, {stats.get('return_status')}; ours {ours[-1]:.3f} s in "
                  "the same turn", "solve")
    objective, drag, effort = (float(v) for v in b["terms"](res["x"]))
    n, N = problem.n, problem.intervals
    Q = np.asarray(res["x"]).ravel()[:n * (N + 1)].reshape(N + 1, n).T
    med = statistics.median
    return BaselineSolve(int(solver.size1_in("x0")), int(solver.size1_in("lbg")), build, med(walls), min(walls),
                         max(walls), int(stats.get("iter_count", -1)), str(stats.get("return_status")),
                         bool(stats.get("success")), objective, drag, effort, {k: med(v) for k, v in evals.items()},
                         ours, [c / o for c, o in zip(walls, ours, strict=True)], _lowest_point(problem, Q), first)


# -- model build in fresh processes ----------------------------------------------------------------------

def _solve_child_main() -> None:
    """Entry point of the build-time subprocess: problems (pickled, base64) as JSON on stdin; per problem the
    seconds of ``Transcription(problem)`` and of its first solve as JSON on stdout. The parent's problem
    objects are passed rather than file names, so the child builds exactly what the parent measured."""


    out = []
    for blob in json.loads(sys.stdin.read()):
        problem = pickle.loads(base64.b64decode(blob))  # trusted: written by the parent process
        t0 = time.perf_counter()
        tr = Transcription(problem)
        t1 = time.perf_counter()
        wall, sol, _ = _solve_once(tr)
        out.append({"build": t1 - t0, "first_solve": wall, "iterations": sol.iterations})
    print(json.dumps(out))


def _wait_for_builds(folder: Path, timeout: float) -> bool:
    """Wait until no background library build (lock file ``*.building``) is pending in ``folder``."""
    end = time.monotonic() + timeout
    while pending_builds(folder):
        if time.monotonic() > end:
            return False
        time.sleep(0.2)
    return True


def _solve_build_times(problems: list[Any], repeats: int, upgrades: bool) -> list[dict[str, dict[str, float]]]:
    """Per problem, medians over ``repeats`` of the cold (empty cache) and disk-cache timings.

    One problem per pair of processes, so a problem's background ``-O1`` build (spawned by the cold process)
    competes with nothing but that process' own first solve; it is waited for (and timed from the cold
    process' exit) before the disk-cache process starts, which then loads the upgraded library, as a user's
    second run does. ``upgrades=False`` disables the background builds (quick runs)."""

    blobs = [base64.b64encode(pickle.dumps(p)).decode("ascii") for p in problems]
    env = None if upgrades else {"CRABSTER_PLAN_NO_UPGRADE": "1"}
    cold: list[list[dict]] = [[] for _ in blobs]
    warm: list[list[dict]] = [[] for _ in blobs]
    for r in range(repeats):
        for i, blob in enumerate(blobs):
            with tempfile.TemporaryDirectory(prefix="crabster_bench_cache_") as tmp:
                c = _in_fresh_process([blob], Path(tmp), "_solve_child_main", env)[0]
                t0 = time.perf_counter()
                if not _wait_for_builds(Path(tmp), 900.0):
                    raise RuntimeError(f"background library build still running after 900 s in {tmp}")
                c["upgrade"] = time.perf_counter() - t0 if upgrades else float("nan")
                cold[i].append(c)
                warm[i].append(_in_fresh_process([blob], Path(tmp), "_solve_child_main", env)[0])
                _wait_for_builds(Path(tmp), 900.0)  # never delete the folder under a running build
            _progress(f"model build {problems[i].name}, run {r + 1}/{repeats}: cold {cold[i][-1]['build']:.2f} s"
                      + (f", background -O1 build {c['upgrade']:.1f} s more" if upgrades else "")
                      + f"; disk cache {warm[i][-1]['build']:.2f} s", "solve")

    def med(samples: list[dict], keys: tuple[str, ...]) -> dict[str, float]:
        return {k: statistics.median(s[k] for s in samples) for k in keys}

    return [{"cold": med(c, ("build", "first_solve", "upgrade")), "warm": med(w, ("build", "first_solve"))}
            for c, w in zip(cold, warm, strict=True)]


# -- the benchmark ---------------------------------------------------------------------------------------

def bench_solve(output_dir: Path, s: Settings) -> Path:
    """Time the planner as described in the module docstring; write ``output_dir/bench_solve.md``."""


    started = datetime.now().astimezone()
    load_start = os.getloadavg()
    repeats = min(s.repeats, 2) if s.quick else s.repeats
    base_repeats = 1 if s.quick else min(s.repeats, BASELINE_REPEATS)
    intervals = SCALING_INTERVALS_QUICK if s.quick else SCALING_INTERVALS
    rear_path, forward_path = _problem_path(REAR_PROBLEM), _problem_path(FORWARD_PROBLEM)
    rear, forward = load_problem(rear_path), load_problem(forward_path)
    _progress(f"{repeats} timed runs per case, baseline {base_repeats}, intervals "
              f"{', '.join(map(str, intervals))}", "solve")
    if not s.quick:
        # the NLP libraries are upgraded to -O1 by a background build on first use: let it finish (or find
        # it done) before timing, so that no gcc competes with the solves and the upgraded code is timed

        Transcription(rear), Transcription(forward)
        t0 = time.perf_counter()
        done = _wait_for_builds(cache_dir(), 600.0)
        waited = time.perf_counter() - t0
        if not done:
            _progress(f"background library builds in {cache_dir()} still pending after {waited:.0f} s; timing "
                      "anyway", "solve")
        elif waited > 0.5:
            _progress(f"waited {waited:.0f} s for the background -O1 library builds", "solve")

    # the shipped rear-leg problem is the scaling set's row at its own interval count, timed in turns with it
    sizes = sorted({*intervals, rear.intervals})
    # each size re-read through the file's checks (a via point off the new grid is an input error)
    scaled = _time_solves([(rear if rear.intervals == N else load_problem(rear_path, intervals=N),
                            f"{rear.name} ({N} intervals)") for N in sizes], repeats)
    rear_case, rear_sol = scaled[sizes.index(rear.intervals)]
    scaling = [c for (c, _), N in zip(scaled, sizes, strict=True) if N in intervals]
    # quick runs (the smoke test) leave out the forward leg: its NLP's gcc run is most of a quick run's time
    forward_case = None if s.quick else _time_solves([(forward, f"{forward.name} ({forward.intervals} intervals)")],
                                                     repeats)[0][0]
    rear_lowest = _lowest_point(rear, rear_sol.q)
    baseline = _bench_baseline(rear, base_repeats)
    competent = None if s.quick else _bench_competent(rear, base_repeats)

    build_problems = [rear] if s.quick else [rear, forward]
    build_repeats = 1 if s.quick else min(s.repeats, BUILD_REPEATS)
    builds = _solve_build_times(build_problems, build_repeats, upgrades=not s.quick)
    build_rows = list(zip(build_problems, builds, strict=True))

    info = {"date": started.isoformat(timespec="seconds"), "cpu count": str(os.cpu_count()),
            "processor": _cpu_name(), "platform": platform.platform(), **version_info(),
            "IPOPT": f"bundled with CasADi {ca.__version__}, linear solver "
                     f"{rear.ipopt.get('linear_solver', 'mumps (default)')}",
            "planner map threads": str(thread_count()),
            "load average (1 min) at start / end": f"{load_start[0]:.2f} / {os.getloadavg()[0]:.2f}",
            "wall time of the benchmark": f"{(datetime.now().astimezone() - started).total_seconds():.0f} s"}
    md = _render_solve(info, s, repeats, rear, rear_case, forward_case, scaling, baseline, rear_lowest,
                       build_rows, build_repeats, competent)

    path = Path(output_dir) / "bench_solve.md"
    kept = strokes_section(path)  # `bench stroke`'s section of the file: the two benchmarks stay consistent
    if kept is not None:
        md = md.rstrip("\n") + "\n\n" + kept + "\n"
    path = write_text_atomic(path, md)
    _progress(f"wrote {path}", "solve")
    return path


def _scaling_ratio(scaling: list[SolveCase]) -> float:
    return scaling[-1].per_iter_interval_us / scaling[0].per_iter_interval_us


def _scaling_slope(scaling: list[SolveCase]) -> float:
    """Least-squares exponent b of time per iteration ~ N^b."""
    xs = [math.log(c.intervals) for c in scaling]
    ys = [math.log(c.call_s / max(c.iterations, 1)) for c in scaling]
    mx, my = statistics.fmean(xs), statistics.fmean(ys)
    den = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True)) / den if den else float("nan")


def _evals_row(c_evals: dict[str, float], ipopt_s: float) -> list[str]:
    total = sum(v for v in c_evals.values() if math.isfinite(v))
    return [_num(c_evals[k]) for k in EVAL_KEYS] + [_num(max(ipopt_s - total, 0.0))]


def _render_solve(info: dict[str, str], s: Settings, repeats: int, rear: Any, rear_case: SolveCase,
                  forward_case: SolveCase | None, scaling: list[SolveCase], b: BaselineSolve, rear_lowest: float,
                  builds: list[tuple[Any, dict[str, dict[str, float]]]], build_repeats: int,
                  competent: BaselineSolve | None = None) -> str:
    med = statistics.median
    ratio = med(b.ratios)
    ratio_of_medians = b.call_s / rear_case.call_s
    agree = abs(b.drag - rear_case.drag) / abs(rear_case.drag)
    rear_build = builds[0][1]
    sc_ratio = _scaling_ratio(scaling)
    first, last = scaling[0], scaling[-1]
    seabed_bound = None if rear.seabed_z is None else rear.seabed_z + rear.clearance
    others = "; ".join(f"{p.name} ({p.n} DOF): cold {_num(t['cold']['build'])} s, disk cache "
                       f"{_num(t['warm']['build'])} s" for p, t in builds[1:])

    def runs(c: SolveCase) -> str:
        return f"median of {c.runs}, range {_num(c.call_lo)} to {_num(c.call_hi)} s"

    lines = ["# Benchmark: planner solve time", "",
             f"`crabster-plan bench solve`{' --quick' if s.quick else ''}: {repeats} timed run(s) per case "
             f"(medians) after one warm-up solve, baseline {len(b.ratios)} run(s), model build in "
             f"{build_repeats} pair(s) of fresh processes. Methodology: docstring of `crabster_plan/bench.py` "
             "(section \"bench solve\"). Times are wall-clock seconds of the whole `Transcription.solve(progress"
             "=False)` call.", "",
             "## Machine", "", *_table(("item", "value"), list(info.items())), "",
             "The machine is shared: a load average above the cpu count means other work competed for the "
             "cores during the run (the ranges show how much).", "",
             "## Targets", "",
             f"- {_verdict(rear_case.call_s < TARGET_REAR_SOLVE_S)} 4-DOF rear leg "
             f"(`{REAR_PROBLEM}`, {rear_case.intervals} Hermite-Simpson intervals): solve "
             f"{_num(rear_case.call_s)} s ({runs(rear_case)}), {rear_case.iterations} IPOPT iterations "
             f"(target < {TARGET_REAR_SOLVE_S:g} s)",
             (f"- {_verdict(forward_case.call_s < TARGET_FORWARD_SOLVE_S)} 6-DOF forward leg "
              f"(`{FORWARD_PROBLEM}`, {forward_case.intervals} intervals): solve {_num(forward_case.call_s)} s "
              f"({runs(forward_case)}), {forward_case.iterations} IPOPT iterations, "
              f"{_num(100 * forward_case.evals['nlp_hess_l'] / forward_case.ipopt_s)} % of it in the Lagrangian "
              f"Hessian (target < {TARGET_FORWARD_SOLVE_S:g} s)" if forward_case is not None else
              f"- **n/a** 6-DOF forward leg (`{FORWARD_PROBLEM}`): not solved in a quick run"),
             f"- {_verdict(rear_build['cold']['build'] < TARGET_COLD_BUILD_S)} model build of the rear leg, "
             f"empty compile cache (fresh process): {_num(rear_build['cold']['build'])} s "
             f"(median of {build_repeats}; target < {TARGET_COLD_BUILD_S:g} s)"
             + (f". Context, 6 DOF: {others}" if others else ""),
             f"- {_verdict(rear_build['warm']['build'] < TARGET_WARM_BUILD_S)} model build of the rear leg from "
             f"the compiled cache (second fresh process): {_num(rear_build['warm']['build'])} s "
             f"(target < {TARGET_WARM_BUILD_S:g} s)",
             f"- {_verdict(sc_ratio <= 1.0)} scaling no worse than linear: time per iteration per interval "
             f"{_num(last.per_iter_interval_us)} µs at {last.intervals} intervals vs "
             f"{_num(first.per_iter_interval_us)} µs at {first.intervals} (ratio {sc_ratio:.2f}, target <= 1; "
             f"fitted exponent of time per iteration ~ N^b: b = {_scaling_slope(scaling):.2f})",
             f"- {_verdict(ratio >= TARGET_BASELINE_RATIO)} speed-up over the straightforward `Opti` "
             f"formulation of the same rear-leg problem: {ratio:.1f} x (median of per-run ratios; baseline "
             f"{_num(b.call_s)} s, {b.iterations} iterations; ratio of medians {ratio_of_medians:.1f} x; "
             f"target >= {TARGET_BASELINE_RATIO:g} x)",
             f"- {_verdict(agree <= TARGET_DRAG_AGREEMENT and b.success and rear_case.success)} same optimum: "
             f"drag energy {rear_case.drag:.6g} J (ours) vs {b.drag:.6g} J (baseline), relative difference "
             f"{agree:.1e} (target <= {TARGET_DRAG_AGREEMENT:g}); objective drag + effort terms "
             f"{rear_case.objective:.6g} vs {b.objective:.6g}", ""]

    solved = [c for c in (rear_case, forward_case) if c is not None]
    srows = [(c.label, str(c.dof), str(c.intervals), str(c.nx), str(c.ng), _num(c.build_s), _num(c.first_s),
              _num(c.call_s), f"{_num(c.call_lo)} to {_num(c.call_hi)}", _num(c.ipopt_s), str(c.iterations),
              _num(1e3 * c.call_s / max(c.iterations, 1)), f"{c.drag:.6g}", f"{c.effort:.6g}", c.status)
             for c in solved]
    lines += ["## Solve time", "",
              "Build: `Transcription(problem)` in this process (compiled libraries from the disk cache). First "
              "solve: the untimed warm-up. solve(): median wall time of the whole call; IPOPT call: "
              "`Solution.solve_time`.", "",
              *_table(("problem", "DOF", "intervals", "variables", "constraints", "build [s]",
                       "first solve [s]", "solve() [s]", "range [s]", "IPOPT call [s]", "iterations",
                       "ms per iteration", "drag energy [J]", "effort [N^2 m^2 s]", "status"), srows), ""]
    erows = [(c.label, *_evals_row(c.evals, c.ipopt_s)) for c in solved]
    erows.append((f"baseline `Opti` ({rear.name})", *_evals_row(b.evals, b.call_s)))
    if competent is not None:
        erows.append((f"competent baseline, re-solve ({rear.name})", *_evals_row(competent.evals, competent.call_s)))
    lines += ["## Where the solve time goes", "",
              "Wall seconds per solve (medians) in each NLP function as IPOPT's statistics report them; the "
              "last column is the rest of the call (IPOPT's own work, MUMPS, and for the baseline the "
              "construction of the solver and its MX derivatives).", "",
              *_table(("problem", "Hessian of the Lagrangian [s]", "constraint Jacobian [s]",
                       "objective gradient [s]", "objective [s]", "constraints [s]", "rest [s]"), erows), ""]

    upgrades = all(math.isfinite(t["cold"]["upgrade"]) for _, t in builds)
    brows = [(p.name, str(p.n), str(p.intervals), _num(t["cold"]["build"]), _num(t["cold"]["first_solve"]),
              _num(t["cold"]["upgrade"]) if upgrades else "off",
              _num(t["warm"]["build"]), _num(t["warm"]["first_solve"]),
              _num(max(t["cold"]["build"] - t["warm"]["build"], 0.0))) for p, t in builds]
    lines += ["## Model build (fresh processes)", "",
              f"`Transcription(problem)` in a fresh Python process, one problem per process, median of "
              f"{build_repeats}: cold with an empty `CRABSTER_PLAN_CACHE` (SX graphs of the per-point function "
              "and its derivatives, C generation, gcc -O0, loading, MX assembly; it also starts the background "
              "gcc -O1 build of the same library), then, once that background build is done, in a second fresh "
              "process on the filled cache (which loads the -O1 library). First solve: the solve right after, "
              "in the same process (the cold one with the -O0 library, while gcc -O1 runs on the other core)."
              + ("" if upgrades else " Quick run: background builds disabled (`CRABSTER_PLAN_NO_UPGRADE=1`), "
                 "so the disk-cache process loads the -O0 library."), "",
              *_table(("problem", "DOF", "intervals", "cold: build [s]", "cold: first solve [s]",
                       "background -O1 build, after the cold process ended [s]", "disk cache: build [s]",
                       "disk cache: first solve [s]", "compile (cold - cached) [s]"), brows), ""]

    def split_us(c: SolveCase) -> tuple[str, str]:
        """NLP functions and the rest of the IPOPT call, µs per iteration per interval."""
        funcs = sum(v for v in c.evals.values() if math.isfinite(v))
        per = 1e6 / max(c.iterations, 1) / c.intervals
        return _num(per * funcs), _num(per * max(c.ipopt_s - funcs, 0.0))

    crows = [(str(c.intervals), str(c.nx), str(c.ng), _num(c.call_s), f"{_num(c.call_lo)} to {_num(c.call_hi)}",
              str(c.iterations), _num(1e3 * c.call_s / max(c.iterations, 1)), _num(c.per_iter_interval_us),
              *split_us(c), f"{c.drag:.6g}", c.status) for c in scaling]
    verdict = "no worse than linear" if sc_ratio <= 1.0 else "worse than linear"
    lines += ["## Scaling with the number of intervals (rear leg)", "",
              f"`{REAR_PROBLEM}` with `intervals` replaced; all sizes take turns within each timed run, and the "
              f"{rear.intervals}-interval row is the solve-time measurement above. The last two time columns "
              "split the IPOPT call into the NLP functions (derivatives, compiled and mapped over the points) and "
              "the rest (IPOPT itself and the MUMPS factorizations).", "",
              *_table(("intervals", "variables", "constraints", "solve() [s]", "range [s]", "iterations",
                       "ms per iteration", "µs per iteration per interval",
                       "of which NLP functions [µs / iteration / interval]",
                       "of which IPOPT and MUMPS [µs / iteration / interval]", "drag energy [J]", "status"),
                      crows),
              "",
              f"Time per iteration per interval at {last.intervals} intervals / at {first.intervals}: "
              f"{sc_ratio:.2f}, so the growth is {verdict} over this range (fitted exponent "
              f"b = {_scaling_slope(scaling):.2f} for time per iteration ~ N^b; the smallest problems carry a "
              "fixed per-call overhead).", ""]

    bench_rows = [("ours: `Transcription` (implicit dynamics, compiled per-point functions and derivatives, "
                   "`map`)", str(rear_case.nx), str(rear_case.ng), _num(rear_case.build_s), _num(rear_case.call_s),
                   str(rear_case.iterations), f"{rear_case.objective:.6g}", f"{rear_case.drag:.6g}",
                   f"{rear_case.effort:.6g}", _num(rear_lowest), rear_case.status),
                  ("baseline: `Opti`, MX, explicit M^-1 dynamics", str(b.nx), str(b.ng), _num(b.build_s),
                   _num(b.call_s), str(b.iterations), f"{b.objective:.6g}", f"{b.drag:.6g}", f"{b.effort:.6g}",
                   _num(b.lowest_z), b.status)]
    c = competent
    if c is not None:
        bench_rows.append(("competent: implicit dynamics, SX per point and interval, `map`, expanded to SX, "
                           "re-solved with the solver kept", str(c.nx), str(c.ng), _num(c.build_s), _num(c.call_s),
                           str(c.iterations), f"{c.objective:.6g}", f"{c.drag:.6g}", f"{c.effort:.6g}",
                           _num(c.lowest_z), c.status))
    bound = "none" if seabed_bound is None else f"{_num(seabed_bound)} m"
    lines += ["## Baseline: the straightforward formulation (rear leg)", "",
              f"The same problem as `{REAR_PROBLEM}`: start, goal, {rear.duration:g} s, rest to rest, joint limits "
              "and speed limits at the knots, torque bounds (actuator limits x the problem's torque margin "
              f"{rear.torque_margin:g}) at knots and midpoints, objective drag energy + "
              f"{dict((t.name, t.weight) for t in rear.objective).get('effort', 0.0):g} x effort with the speed "
              f"smoothing eps = {rear.eps:g} m/s and the NLP quadrature {rear.quadrature.label}, "
              f"{rear.intervals} Hermite-Simpson intervals (compressed form: states [q; qd] at the knots, "
              "midpoint states by Hermite interpolation, torques at knots and midpoints). CasADi `Opti` with MX "
              "expressions; `LegModel.forward_dynamics` (`M^-1 (tau - C qd - D - G)`) and "
              "`LegModel.fluid_torque` (drag power `qd . D`) called on MX symbols in a Python loop; IPOPT "
              f"tol 1e-8, mu_strategy adaptive, max_iter {BASELINE_MAX_ITER}; the planner's minimum-jerk "
              "guess. The seabed clearance is not part of the baseline: the table's lowest leg point shows "
              f"it does not bind at either optimum (bound {bound}). Our NLP also adds a regularization "
              f"{_regularization_label()} x |qdd / a_s|^2 (scaled accelerations) to its objective, which the "
              "baseline does not have: it accounts for small differences between the two optima.", "",
              *_table(("formulation", "variables", "constraints", "build [s]", "solve [s]", "iterations",
                       "drag + effort objective", "drag energy [J]", "effort [N^2 m^2 s]",
                       "lowest leg point [m]", "status"), bench_rows), "",
              "Per-run times, ours then baseline (s): "
              + "; ".join(f"{_num(o)} / {_num(r * o)} ({r:.1f} x)" for o, r in zip(b.ours_s, b.ratios, strict=True))
              + f". Speed-up, median of per-run ratios: {ratio:.1f} x; ratio of medians (baseline / ours in the "
              f"solve-time section): {ratio_of_medians:.1f} x. Drag energies differ by {agree:.1e} (relative).", ""]
    if c is not None:
        c_agree = abs(c.drag - b.drag) / abs(b.drag)
        lines += [f"The competent formulation (module docstring) is built once in {_num(c.build_s)} s (most of it "
                  f"CasADi expanding the NLP and its Hessian to SX), solved first in {_num(c.first_s)} s, then "
                  f"re-solved with the solver kept: {_num(c.call_s)} s median ({_num(c.call_lo)} to "
                  f"{_num(c.call_hi)} s), {c.iterations} iterations. Ours is {med(c.ratios):.1f} x faster than "
                  "its re-solve (median of per-run ratios; per run, ours / competent: "
                  + "; ".join(f"{_num(o)} / {_num(r * o)}" for o, r in zip(c.ours_s, c.ratios, strict=True))
                  + f") and {(c.build_s + c.first_s) / rear_case.call_s:.0f} x faster than its build and first "
                  f"solve. Its drag energy equals the straightforward baseline's to {c_agree:.1e} (relative): the "
                  "same discrete problem. What is left of the gap is compiled code: the VM evaluates the "
                  "expanded Hessian (the strip quadrature's second derivatives), ours calls compiled "
                  "per-point derivatives.", ""]
    return "\n".join(lines)


def _regularization_label() -> str:
    return f"{REGULARIZATION:g} / T"
