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
cold build               the 10-interval solve in a fresh process with an empty ``CRABSTER_PLAN_CACHE`` (gcc on
                         the leg and body parts, whose code does not depend on the intervals): the first run on a
                         machine, and its numbers against the warm solve's
virtual machine          the test hexapod's tripod (6 intervals) solved warm and in a fresh process with
                         ``CRABSTER_PLAN_NO_COMPILE=1`` (the CR6000's parts are too slow there for a benchmark)
whole command            ``crabster-plan gait PROBLEM -o DIR --no-endurance`` as a process, warm cache
=======================  =====================================================================================

Solves that do not converge are timed and reported with IPOPT's status. Equal numbers are judged by a digest of
every number of the solution (:func:`digest`), to the last bit.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from datetime import datetime
from pathlib import Path

import numpy as np

from crabster_plan.bench.harness import _cpu_name, _table, _verdict
from crabster_plan.gait.evaluate import ExactGait
from crabster_plan.gait.problem import load_gait_problem
from crabster_plan.gait.run import initial_guess
from crabster_plan.gait.transcription import GaitTranscription
from crabster_plan.io.atomic import write_text_atomic
from crabster_plan.io.errors import SolveError

PROBLEM = "gaits/tripod_head_current.yaml"
TARGET_S, MOONSHOT_S, COLD_TARGET_S = 20.0, 5.0, 60.0
SCALING = (10, 20, 40)
AUTO_WALL_S = 300.0  # IPOPT's wall-time cap on the reference solve with CasADi's own derivatives


def _progress(msg: str) -> None:
    print(f"bench gait: {msg}", file=sys.stderr, flush=True)


def _problems() -> Path:
    return Path(__file__).resolve().parents[2] / "problems"


def _attempt(problem, ex: ExactGait | None = None, derivatives: str = "compiled"
             ) -> tuple[GaitTranscription, object, str, float]:
    """A solve from the textbook guess that may fail: (transcription, solution or last iterate, IPOPT's status,
    seconds to build the transcription)."""
    t0 = time.perf_counter()
    tr = GaitTranscription(problem)
    build = time.perf_counter() - t0
    try:
        sol = tr.solve(initial_guess(tr, ex or ExactGait(problem)), progress=False, derivatives=derivatives)
        return tr, sol, sol.status, build
    except SolveError as exc:
        return tr, exc.solution, exc.status, build


def digest(sol) -> str:
    """The first 16 hex digits of the SHA-256 of a gait solution's numbers (the body's pose and rates, every
    leg's ``q, qd, qdd``, the feet and forces, the period) as float64: equal digests, bit-identical gaits."""
    parts = [sol.pose, sol.pose_rate, sol.pose_acc, sol.forces, sol.feet, np.array([sol.period, sol.objective])]
    for leg in sorted(sol.q):
        parts += [sol.q[leg], sol.qd[leg], sol.qdd[leg]]
    h = hashlib.sha256()
    for a in parts:
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()[:16]


_CHILD = """
import json, sys, time
t0 = time.perf_counter()
from crabster_plan.bench.gait import _attempt, digest
from crabster_plan.gait.problem import load_gait_problem
p = load_gait_problem(sys.argv[1], intervals=int(sys.argv[2]))
imports = time.perf_counter() - t0
_tr, sol, status, build = _attempt(p)
print(json.dumps({"build": imports + build, "iterations": sol.iterations, "digest": digest(sol),
                  "objective": sol.objective.hex(), "status": status}))
"""


def _in_child(path: Path, intervals: int, cold: bool = False, vm: bool = False) -> dict:
    """The solve of ``path`` at ``intervals`` in a fresh interpreter: with an empty compiled cache (``cold``,
    gcc on every part: the first run on a machine) or in CasADi's virtual machine (``vm``, no compiled code);
    its build time (imports included), iterations and :func:`digest`."""
    with tempfile.TemporaryDirectory(prefix="crabster-bench-gait-") as cache:
        env = {**os.environ}
        if cold:
            env["CRABSTER_PLAN_CACHE"] = cache
        if vm:
            env["CRABSTER_PLAN_NO_COMPILE"] = "1"
        r = subprocess.run([sys.executable, "-c", _CHILD, str(path), str(intervals)], env=env,
                           capture_output=True, text=True)
    if r.returncode != 0:
        return {"error": (r.stderr.strip().splitlines() or ["no output"])[-1]}
    return json.loads(r.stdout.strip().splitlines()[-1])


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
    t_start = time.perf_counter()
    path = _problems() / PROBLEM
    problem = load_gait_problem(path, intervals=40)
    ex = ExactGait(problem)
    _progress("warm-up build (compiles into the disk cache if needed)")
    GaitTranscription(problem)
    builds, solves, iters, status = [], [], None, ""
    for r in range(repeats):
        _progress(f"timed compiled solve at 40 intervals {r + 1}/{repeats}")
        tr, sol, status, build = _attempt(problem, ex)
        builds.append(build)
        solves.append(sol.solve_time)
        iters = sol.iterations
    med = statistics.median(solves)
    _progress("the same NLP with compiled and with CasADi's own derivatives (10 intervals)")
    p10 = load_gait_problem(path, intervals=10)
    ex10 = ExactGait(p10)
    _tr10, c10, c10_status, _ = _attempt(p10, ex10)
    # CasADi's own derivatives of the symbolic stage are slow per iteration: at most AUTO_WALL_S of IPOPT, then
    # compared per iteration
    _tra, auto, auto_status, _ = _attempt(replace(p10, ipopt={**p10.ipopt, "max_wall_time": AUTO_WALL_S}), ex10,
                                       "automatic")
    scaling = [(10, c10.iterations, c10.solve_time, c10.solve_time / max(c10.iterations, 1), c10_status)]
    for n in SCALING[1:-1]:
        _progress(f"scaling: {n} intervals")
        pn = load_gait_problem(path, intervals=n)
        _trn, sn, st, _ = _attempt(pn)
        scaling.append((n, sn.iterations, sn.solve_time, sn.solve_time / max(sn.iterations, 1), st))
    scaling.append((40, iters, med, med / max(iters or 1, 1), status))
    exponent = float(np.polyfit(np.log([r[0] for r in scaling]), np.log([r[3] for r in scaling]), 1)[0])
    _progress("cold: the 10-interval solve in a fresh process with an empty compiled cache")
    cold = _in_child(path, 10, cold=True)
    _progress("the test hexapod's tripod (6 intervals): warm, and in CasADi's virtual machine")
    hexapod = _problems().parent / "tests" / "gait" / "hexapod_tripod.yaml"
    hp = load_gait_problem(hexapod, intervals=6)
    _trh, hsol, hstatus, _ = _attempt(hp)
    hvm = _in_child(hexapod, 6, vm=True)
    _progress("the whole command, warm")
    whole = _whole_command(path)
    load1 = os.getloadavg()[0]
    cold_build = cold.get("build", float("nan"))
    lines = ["# Gait solver benchmark", "",
             f"Machine: {_cpu_name()}, {os.cpu_count()} cores, {platform.python_version()}; "
             f"{datetime.now().strftime('%Y-%m-%d %H:%M')}; load average {load0:.2f} at start, {load1:.2f} at end; "
             f"{time.perf_counter() - t_start:.0f} s in all. "
             f"`{PROBLEM}` at 40 intervals ({tr.x.shape[0]} variables, {tr.lbg.size} constraints); medians of "
             f"{repeats} timed solve(s); method in `crabster_plan/bench/gait.py`. Regenerate with "
             "`crabster-plan bench gait`.", ""]
    lines += _table(["what", "value", "target"], [
        ["IPOPT solve at 40 intervals, compiled derivatives (warm cache)",
         f"{med:.1f} s ({iters} iterations, {status}; {1e3 * med / max(iters or 1, 1):.0f} ms each; "
         f"{min(solves):.1f}-{max(solves):.1f} s)",
         f"< {TARGET_S:g} s: {_verdict(med < TARGET_S)} (moonshot {MOONSHOT_S:g} s: {_verdict(med < MOONSHOT_S)})"],
        ["10 intervals: compiled derivatives / CasADi's own derivatives",
         f"{c10.solve_time:.1f} s ({c10.iterations} iterations, {c10_status}) / {auto.solve_time:.1f} s "
         f"({auto.iterations} iterations, {auto_status})",
         f"per iteration {1e3 * c10.solve_time / max(c10.iterations, 1):.0f} / "
         f"{1e3 * auto.solve_time / max(auto.iterations, 1):.0f} ms: "
         f"{(auto.solve_time / max(auto.iterations, 1)) / (c10.solve_time / max(c10.iterations, 1)):.1f}x ours"],
        ["build at 40 intervals, warm cache", f"{statistics.median(builds):.1f} s", ""],
        ["build, empty cache (imports and gcc on the leg and body parts; a fresh process)", f"{cold_build:.0f} s",
         f"< {COLD_TARGET_S:g} s: {_verdict(cold_build < COLD_TARGET_S)}"],
        ["whole command `crabster-plan gait ... --no-endurance` (16 intervals), warm", f"{whole:.1f} s", ""]])
    lines += ["", "Time per iteration against intervals (compiled; the exponent of a power-law fit):", ""]
    lines += _table(["intervals", "IPOPT iterations", "status", "solve [s]", "per iteration [ms]"],
                    [[str(n), str(it), st, f"{t:.2f}", f"{1e3 * pi:.0f}"] for n, it, t, pi, st in scaling])
    lines += ["", f"Per-iteration time grows as N^{exponent:.2f} over {SCALING[0]}-{SCALING[-1]} intervals.", ""]
    same = digest(c10) == cold.get("digest")
    same_vm = digest(hsol) == hvm.get("digest")
    lines += ["Same problem, same numbers (a digest of every number of the solution, `digest` in the module):", ""]
    lines += _table(["case", "warm cache, in this process", "other run", "bit-identical"], [
        [f"`{PROBLEM}`, 10 intervals, empty compiled cache (freshly built libraries)",
         f"{digest(c10)} ({c10.iterations} iterations)",
         cold.get("digest", cold.get("error", "?")) + (f" ({cold['iterations']} iterations)" if "iterations" in cold
                                                       else ""), "yes" if same else "**no**"],
        ["`tests/gait/hexapod_tripod.yaml`, 6 intervals, CasADi's virtual machine (no compiled code)",
         f"{digest(hsol)} ({hsol.iterations} iterations, {hstatus})",
         hvm.get("digest", hvm.get("error", "?")) + (f" ({hvm['iterations']} iterations)" if "iterations" in hvm
                                                     else ""), "yes" if same_vm else "**no**"]])
    lines += [""]
    out = Path(output_dir) / "bench_gait.md"
    write_text_atomic(out, "\n".join(lines))
    _progress(f"wrote {out}")
    return out
