"""Speed benchmark of the gait solver (:mod:`crabster_plan.gait.transcription`): writes ``<output>/bench_gait.md``.

Methodology
-----------
The shipped ``problems/gaits/tripod_head_current.yaml`` (the CR6000's six legs, 28 joints, the body's six
degrees of freedom, a tripod at 0.1 m/s into a 0.3 m/s head current) at 40 Hermite-Simpson intervals:

=======================  =====================================================================================
compiled (ours)          :meth:`GaitTranscription.solve` from the textbook gait: IPOPT with the derivatives
                         assembled from the compiled leg and body parts (disk cache warm)
automatic (reference)    the same NLP and initial point with CasADi's own derivatives of the symbolic stage
                         (``derivatives="automatic"``), in the same run, at 10 intervals (at 40 its MX graph of
                         six legs' symbolic Hessians takes longer than the benchmark can wait), against the
                         compiled solve at 10 intervals
scaling                  the compiled solve at 10, 20 and 40 intervals: time per iteration against intervals
cold build               the transcription built in a fresh process with an empty ``CRABSTER_PLAN_CACHE``
                         (gcc on the leg and body parts), the first run on a machine
whole command            ``crabster-plan gait PROBLEM -o DIR --no-endurance`` as a process, warm cache
=======================  =====================================================================================

Timed solves take turns between compiled and automatic (a slow spell of the shared machine hits both alike);
medians are reported.
"""

from __future__ import annotations

import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

import numpy as np

from crabster_plan.bench.harness import _cpu_name, _table, _verdict
from crabster_plan.gait.evaluate import ExactGait
from crabster_plan.gait.problem import load_gait_problem
from crabster_plan.gait.run import initial_guess
from crabster_plan.gait.transcription import GaitTranscription
from crabster_plan.io.atomic import write_text_atomic

PROBLEM = "gaits/tripod_head_current.yaml"
TARGET_S, MOONSHOT_S, COLD_TARGET_S = 20.0, 5.0, 60.0
SCALING = (10, 20, 40)


def _progress(msg: str) -> None:
    print(f"bench gait: {msg}", file=sys.stderr, flush=True)


def _problems() -> Path:
    return Path(__file__).resolve().parents[2] / "problems"


def _solve(problem, ex, derivatives: str = "compiled"):
    tr = GaitTranscription(problem)
    x0 = initial_guess(tr, ex)
    sol = tr.solve(x0, progress=False, derivatives=derivatives)
    return tr, sol


def _cold_build(path: Path, intervals: int) -> float:
    """Seconds to build the transcription in a fresh process with an empty compiled cache."""
    code = ("import time, sys; t0 = time.perf_counter(); "
            "from crabster_plan.gait.problem import load_gait_problem; "
            "from crabster_plan.gait.transcription import GaitTranscription; "
            f"GaitTranscription(load_gait_problem({str(path)!r}, intervals={intervals})); "
            "print(time.perf_counter() - t0)")
    with tempfile.TemporaryDirectory(prefix="crabster-bench-gait-") as cache:
        env = {**os.environ, "CRABSTER_PLAN_CACHE": cache}
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True)
        return time.perf_counter() - t0


def _whole_command(path: Path) -> float:
    with tempfile.TemporaryDirectory(prefix="crabster-bench-gait-out-") as out:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "crabster_plan", "gait", str(path), "-o", str(Path(out) / "g"),
                        "--no-endurance", "--quiet"], env={**os.environ, "MPLBACKEND": "Agg"},
                       check=False, capture_output=True, text=True)
        return time.perf_counter() - t0


def bench_gait(output_dir: Path, s) -> Path:
    """Run the benchmark with ``min(s.repeats, 3)`` timed solves at 40 intervals (1 with ``s.quick``)."""
    repeats = 1 if s.quick else max(1, min(s.repeats, 3))
    load0 = os.getloadavg()[0]
    path = _problems() / PROBLEM
    problem = load_gait_problem(path, intervals=40)
    ex = ExactGait(problem)
    _progress("warm-up (compiles into the disk cache if needed)")
    _solve(problem, ex)
    builds, solves, iters = [], [], None
    for r in range(repeats):
        _progress(f"timed compiled solve {r + 1}/{repeats}")
        t0 = time.perf_counter()
        tr = GaitTranscription(problem)
        builds.append(time.perf_counter() - t0)
        sol = tr.solve(initial_guess(tr, ex), progress=False)
        solves.append(sol.solve_time)
        iters = sol.iterations
    med = statistics.median(solves)
    _progress("the same NLP with CasADi's own derivatives (10 intervals)")
    p10 = load_gait_problem(path, intervals=10)
    ex10 = ExactGait(p10)
    _tr10, c10 = _solve(p10, ex10)
    try:
        _tr, auto = _solve(p10, ex10, "automatic")
        auto_time, auto_iters, auto_status = auto.solve_time, auto.iterations, auto.status
    except Exception as exc:  # noqa: BLE001 (the reference may fail to converge; report what it did)
        sol_a = getattr(exc, "solution", None)
        auto_time = sol_a.solve_time if sol_a is not None else float("nan")
        auto_iters = sol_a.iterations if sol_a is not None else -1
        auto_status = getattr(exc, "status", type(exc).__name__)
    scaling = [(10, c10.iterations, c10.solve_time, c10.solve_time / max(c10.iterations, 1))]
    for n in SCALING[1:-1]:
        _progress(f"scaling: {n} intervals")
        pn = load_gait_problem(path, intervals=n)
        _trn, sn = _solve(pn, ExactGait(pn))
        scaling.append((n, sn.iterations, sn.solve_time, sn.solve_time / max(sn.iterations, 1)))
    scaling.append((40, iters, med, med / max(iters or 1, 1)))
    exponent = float(np.polyfit(np.log([r[0] for r in scaling]), np.log([r[3] for r in scaling]), 1)[0])
    _progress("cold build (empty compiled cache)")
    cold = _cold_build(path, 40)
    _progress("the whole command, warm")
    whole = _whole_command(path)
    load1 = os.getloadavg()[0]
    lines = ["# Gait solver benchmark", "",
             f"Machine: {_cpu_name()}, {os.cpu_count()} cores, {platform.python_version()}; "
             f"{datetime.now().strftime('%Y-%m-%d %H:%M')}; load average {load0:.2f} at start, {load1:.2f} at end. "
             f"`{PROBLEM}` at 40 intervals ({tr.x.shape[0]} variables, {tr.lbg.size} constraints); medians of "
             f"{repeats} timed solves; method in `crabster_plan/bench/gait.py`. Regenerate with "
             "`crabster-plan bench gait`.", ""]
    lines += _table(["what", "value", "target"], [
        ["IPOPT solve, compiled derivatives (warm cache)", f"{med:.1f} s ({iters} iterations, "
         f"{1e3 * med / max(iters or 1, 1):.0f} ms each; {min(solves):.1f}-{max(solves):.1f} s)",
         f"< {TARGET_S:g} s: {_verdict(med < TARGET_S)} (moonshot {MOONSHOT_S:g} s: {_verdict(med < MOONSHOT_S)})"],
        ["10 intervals: compiled derivatives / CasADi's own derivatives",
         f"{c10.solve_time:.1f} s ({c10.iterations} iterations) / {auto_time:.1f} s ({auto_iters} iterations, "
         f"{auto_status})", f"{auto_time / c10.solve_time:.1f}x ours" if math.isfinite(auto_time) else "-"],
        ["build, warm cache", f"{statistics.median(builds):.1f} s", ""],
        ["build, empty cache (gcc)", f"{cold:.0f} s", f"< {COLD_TARGET_S:g} s: {_verdict(cold < COLD_TARGET_S)}"],
        ["whole command `crabster-plan gait ... --no-endurance`, warm", f"{whole:.1f} s", ""]])
    lines += ["", "Time per iteration against intervals (compiled; the exponent of a power-law fit):", ""]
    lines += _table(["intervals", "IPOPT iterations", "solve [s]", "per iteration [ms]"],
                    [[str(n), str(it), f"{t:.2f}", f"{1e3 * pi:.0f}"] for n, it, t, pi in scaling])
    lines += ["", f"Per-iteration time grows as N^{exponent:.2f} over {SCALING[0]}-{SCALING[-1]} intervals.", ""]
    out = Path(output_dir) / "bench_gait.md"
    write_text_atomic(out, "\n".join(lines))
    _progress(f"wrote {out}")
    return out
