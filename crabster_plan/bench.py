"""Speed benchmarks: ``crabster-plan bench torque`` times the fluid-torque function ``D(q, qd)`` (eq. (20)).

Everything is measured in one run, on one machine, with the same random states, and written to
``<output>/bench_torque.md``.

Methodology
-----------
Robots ``scara_paper`` (3 DOF), ``cr6000_rear_leg`` (4 DOF) and ``cr6000_forward_leg`` (6 DOF); quadratures
``strips-10``, ``strips-50``, ``gauss-10`` and the recommended setting (``crabster_plan.RECOMMENDED``)
(:data:`crabster_plan.model.hydrodynamics.RECOMMENDED`). States are seeded random: ``q`` uniform within the
joint limits (+-pi rad or +-0.1 m without limits), ``qd`` uniform in +-(velocity limit or 1 rad/s | m/s);
no water flow (``flow = 0``), exact speed (``eps = 0``).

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
numpy baseline             :func:`crabster_plan.baseline.fluid_torque_strips`, a plain numpy strip loop
                           (midpoint strips), with 10 and 50 strips, timed over 200 states (20 quick)
accuracy                   max over 20 random states (5 quick) of ``|tau - tau_ref| / |tau_ref|`` (2-norm over
                           the joints) on ``tau_fluid``, ``tau_ref`` from the numpy loop with 40,000 strips;
                           the reference's own error is estimated from 20,000 strips (Richardson, order 2)
build time                 in a fresh Python process with ``CRABSTER_PLAN_CACHE`` set to an empty temporary
                           folder: time from ``LegModel(...)`` to the first ``evaluate_fluid`` result (SX
                           graph, C generation and compilation, loading, first call); then in a second fresh
                           process on the same (now filled) cache. A new process is needed because compiled
                           functions are also memoized per process.
=========================  =================================================================================

Speed-up is baseline time / our time, per state. The other timings use the configured disk cache
(:func:`crabster_plan.compiled.cache_dir`); compiling into it is not part of any timing.
"""

from __future__ import annotations

import json
import math
import os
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
from typing import TYPE_CHECKING, Any

from .atomic import write_text_atomic
from .model.hydrodynamics import RECOMMENDED

if TYPE_CHECKING:
    import numpy as np

    from .robot import Leg

ROBOTS_DIR = Path(__file__).resolve().parent.parent / "problems" / "robots"
ROBOT_FILES = ("scara_paper.yaml", "cr6000_rear_leg.yaml", "cr6000_forward_leg.yaml")
QUADRATURES = (("strips", 10), ("strips", 50), ("gauss", 10), (RECOMMENDED.method, RECOMMENDED.n))
RECOMMENDED_LABEL = RECOMMENDED.label
BASELINE_STRIPS = (10, 50)
REFERENCE_STRIPS = 40_000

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
    accuracy_states: int
    build_all: bool  # build times for every quadrature (else the recommended one only)
    quick: bool = False
    seed: int = 2024

    @classmethod
    def make(cls, repeats: int, quick: bool) -> Settings:
        if repeats < 1:
            raise ValueError(f"repeats must be >= 1, got {repeats}")
        if quick:
            return cls(repeats, 10_000, 300, 20, 5, build_all=False, quick=True)
        return cls(repeats, 100_000, 2000, 200, 20, build_all=True)


@dataclass(frozen=True)
class Case:
    """Timings [µs] and accuracy of one robot and quadrature."""

    robot: str
    dof: int
    quadrature: str
    error: float
    single_us: float
    raw_us: float
    raw_dm_us: float
    batched_us: float  # per state, the default batched path (``Batched.threads`` threads)
    batched_1t_us: float  # per state, one thread
    batched_best_us: float  # per state, the fastest run of the default path (context only)
    single_over_overhead: float  # median over runs of (single call / bare CasADi call in the same run)
    native: bool  # compiled to C (False: CasADi's virtual machine)


@dataclass(frozen=True)
class BaselineCase:
    robot: str
    dof: int
    strips: int
    error: float
    per_state_us: float


def run_bench(what: str, output_dir: Path, repeats: int = 7, quick: bool = False) -> Path:
    """Run the benchmark ``what`` (``"torque"``), write its markdown to ``output_dir`` and return the path."""
    benches: dict[str, Callable[[Path, Settings], Path]] = {"torque": bench_torque}
    if what not in benches:
        raise ValueError(f"unknown benchmark {what!r}; expected one of {', '.join(benches)}")
    return benches[what](Path(output_dir), Settings.make(repeats, quick))


def _progress(msg: str) -> None:
    print(f"bench torque: {msg}", file=sys.stderr, flush=True)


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
    import numpy as np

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
    import numpy as np

    return float(np.max(np.linalg.norm(tau - ref, axis=0) / np.linalg.norm(ref, axis=0)))


def _strips_tau(leg: Leg, rho: float, q: np.ndarray, qd: np.ndarray, strips: int) -> np.ndarray:
    import numpy as np

    from .baseline import fluid_torque_strips

    return np.column_stack([fluid_torque_strips(leg, rho, q[:, k], qd[:, k], strips=strips)["tau_fluid"]
                            for k in range(q.shape[1])])


def _baseline_per_state(leg: Leg, rho: float, q: np.ndarray, qd: np.ndarray, strips: int,
                        repeats: int) -> float:
    """Median seconds per state of the numpy strip loop over the columns of ``q, qd``."""
    from .baseline import fluid_torque_strips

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


# --------------------------------------------------------------------------------------------------------
# build time, measured in fresh processes
# --------------------------------------------------------------------------------------------------------

def _first_results(cases: list[list]) -> list[dict[str, float]]:
    """In this process: for each ``[robot file, method, n]``, seconds from ``LegModel(...)`` to the first
    ``evaluate_fluid`` result, split into SX graph, compile-or-load, and first call."""
    import numpy as np

    from .model.hydrodynamics import Quadrature
    from .model.leg_model import LegModel
    from .robot import load_robot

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


def _in_fresh_process(cases: list[list], cache: Path) -> list[dict[str, float]]:
    env = dict(os.environ, CRABSTER_PLAN_CACHE=str(cache))
    root = str(Path(__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH", "")) if p)
    code = "from crabster_plan.bench import _child_main; _child_main()"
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
    import casadi as ca
    import numpy as np

    from .compiled import Batched
    from .model.hydrodynamics import Quadrature
    from .model.leg_model import LegModel
    from .robot import load_robot

    robot = load_robot(_robot_path(file))
    leg, rho = robot.leg(), robot.fluid.density
    rng = np.random.default_rng(s.seed)
    Q, QD = _random_states(leg, s.batch_states, rng)
    qa, qda = _random_states(leg, s.accuracy_states, rng)
    zero3 = np.zeros(3)

    t0 = time.perf_counter()
    ref = _strips_tau(leg, rho, qa, qda, REFERENCE_STRIPS)
    ref_error = _rel_error(_strips_tau(leg, rho, qa, qda, REFERENCE_STRIPS // 2), ref) / 3
    _progress(f"{robot.name}: reference ({REFERENCE_STRIPS} strips, {s.accuracy_states} states) in "
              f"{time.perf_counter() - t0:.1f} s, estimated error {ref_error:.1e}")

    baselines = []
    for strips in BASELINE_STRIPS:
        err = _rel_error(_strips_tau(leg, rho, qa, qda, strips), ref)
        nb = s.baseline_states
        us = 1e6 * _baseline_per_state(leg, rho, Q[:, :nb], QD[:, :nb], strips, s.repeats)
        baselines.append(BaselineCase(robot.name, leg.dof, strips, err, us))
        _progress(f"{robot.name} numpy strips={strips}: {us:.1f} µs/state, error {err:.1e}")

    q1, qd1 = Q[:, 0].copy(), QD[:, 0].copy()
    q1_dm, qd1_dm, zero_dm = ca.DM(q1), ca.DM(qd1), ca.DM(zero3)
    med = statistics.median
    per_state = 1e6 / s.batch_states
    cases, overhead = [], []
    for method, n in QUADRATURES:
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
        err = _rel_error(model.evaluate_fluid(qa, qda)["tau_fluid"], ref)
        case = Case(robot.name, leg.dof, label, err, 1e6 * med(single), 1e6 * med(raw), 1e6 * med(raw_dm),
                    per_state * med(batch), per_state * med(batch_1t), per_state * min(batch), ratio, native)
        cases.append(case)
        _progress(f"{robot.name} {label}: single {case.single_us:.2f} µs ({ratio:.2f} x bare call "
                  f"{1e6 * med(over):.2f} µs), raw {case.raw_us:.2f} µs, "
                  f"batched {case.batched_us:.3f} µs/state ({case.batched_1t_us:.3f} on one thread), "
                  f"error {err:.1e}" + ("" if native else " (CasADi VM, not compiled)"))
    return cases, baselines, ref_error, overhead


def bench_torque(output_dir: Path, s: Settings) -> Path:
    """Measure ``D(q, qd)`` as described in the module docstring; write ``output_dir/bench_torque.md``."""
    import casadi as ca

    from .compiled import Batched, version_info
    from .robot import load_robot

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

    quads = [(m, n) for m, n in QUADRATURES if s.build_all or f"{m}-{n}" == RECOMMENDED_LABEL]
    build_cases = [[str(_robot_path(file)), m, n] for file in ROBOT_FILES for m, n in quads]
    names = {file: load_robot(_robot_path(file)).name for file in ROBOT_FILES}
    build_labels = [(names[file], f"{m}-{n}") for file in ROBOT_FILES for m, n in quads]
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


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


# --------------------------------------------------------------------------------------------------------
# markdown
# --------------------------------------------------------------------------------------------------------

def _num(x: float) -> str:
    """Three significant digits, without an exponent in the usual range."""
    if x == 0 or not math.isfinite(x):
        return f"{x:g}"
    if 100 <= abs(x) < 1e6:
        return f"{x:.0f}"
    if 1e-3 <= abs(x) < 100:
        return f"{x:.3g}"
    return f"{x:.2e}"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|",
            *("| " + " | ".join(r) + " |" for r in rows)]


def _verdict(ok: bool) -> str:
    return "**PASS**" if ok else "**FAIL**"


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
             f"per run of the numpy baseline, accuracy on {s.accuracy_states} states against "
             f"{REFERENCE_STRIPS:,} numpy strips. Methodology: docstring of `crabster_plan/bench.py`.", "",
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
             f"relative error {worst_err.error:.1e} (worst robot `{worst_err.robot}`; target <= "
             f"{TARGET_ACCURACY:g})", ""]
    if not all(c.native for c in cases):
        lines += ["Some functions were not compiled (CasADi virtual machine): "
                  + ", ".join(f"{c.robot} {c.quadrature}" for c in cases if not c.native), ""]
    header = ("robot", "DOF", "quadrature", "max rel. error", "single call [µs]", "single / bare call",
              "raw ca.Function, numpy args [µs]", "raw ca.Function, DM args [µs]", "batched [µs/state]",
              "batched, 1 thread [µs/state]", "speed-up single vs numpy-10", "speed-up batched vs numpy-10",
              "speed-up batched vs numpy-50")
    rows = []
    for c in cases:
        b10, b50 = base[(c.robot, 10)].per_state_us, base[(c.robot, 50)].per_state_us
        name = c.quadrature + (" (recommended)" if c.quadrature == RECOMMENDED_LABEL else "")
        rows.append((c.robot, str(c.dof), name, f"{c.error:.1e}", _num(c.single_us),
                     _num(c.single_over_overhead), _num(c.raw_us), _num(c.raw_dm_us), _num(c.batched_us),
                     _num(c.batched_1t_us), _num(b10 / c.single_us), _num(b10 / c.batched_us),
                     _num(b50 / c.batched_us)))
    lines += ["## D(q, qd): time per evaluation and accuracy", "",
              "Error: max over states of |tau_fluid - ref| / |ref|. Speed-up: numpy baseline time per state "
              "/ ours. `strips-n` is the paper's end-point rule, the numpy baseline uses midpoints.", "",
              *_table(header, rows), ""]
    lines += ["## Baseline: numpy strip loop (`crabster_plan.baseline.fluid_torque_strips`)", "",
              *_table(("robot", "DOF", "strips", "max rel. error", "per state [µs]"),
                      [(b.robot, str(b.dof), str(b.strips), f"{b.error:.1e}", _num(b.per_state_us))
                       for b in baselines]), "",
              "Estimated error of the 40,000-strip reference itself ((ref_20000 - ref_40000) / 3): "
              + ", ".join(f"`{k}` {v:.1e}" for k, v in ref_resolution.items())
              + "; errors below it measure the reference, not the quadrature.", "",
              "## CasADi call overhead", "",
              f"`Function('trivial', [x], [2 x])` (one SX scalar) called from Python with a float: "
              f"{_num(overhead_us)} µs per call, median of {len(ROBOT_FILES) * len(QUADRATURES) * s.repeats} "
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
    import numpy as np

    from .mjcf import to_mjcf
    from .model.hydrodynamics import Quadrature
    from .model.leg_model import GRAVITY, LegModel
    from .robot import load_robot

    robot = load_robot(_robot_path(DYNAMICS_ROBOT))
    rng = np.random.default_rng(7)
    n_states = s.batch_states
    rows = []
    target = None
    for quad in (Quadrature("gauss", 10), RECOMMENDED):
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
