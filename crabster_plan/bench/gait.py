"""Speed benchmark of the gait solver (:mod:`crabster_plan.gait.transcription`): writes ``<output>/bench_gait.md``.

Methodology
-----------
The shipped ``problems/gaits/tripod_head_current.yaml`` (the CR6000's six legs, 28 joints, the body's six
degrees of freedom, a tripod at 0.1 m/s into a 0.3 m/s head current), disk cache warm unless said:

=======================  =====================================================================================
solve at 40 intervals    :meth:`GaitTranscription.solve` from the textbook gait to convergence, with the gait's
                         default MUMPS ordering of the KKT systems, PORD (``GAIT_IPOPT``; at most ``SOLVE_WALL_S``
                         of IPOPT): the benchmark's headline. With MUMPS's automatic choice (AMF here) a
                         40-interval solve ran for more than 55 min, so it is timed per iteration only
per iteration            the first ``PER_ITER`` iterations of the same solve at 10, 20 and 40 intervals with both
                         orderings (capped, so every row does the same work): time per iteration against
                         intervals and the exponent of a power-law fit
automatic (reference)    the same NLP and initial point at 10 intervals with CasADi's own derivatives of the
                         symbolic stage (``derivatives="automatic"``), ``PER_ITER`` iterations (at most
                         ``AUTO_WALL_S``), against the compiled derivatives' same iterations: per iteration, and
                         the objectives after them (the same iterates up to rounding)
cold build               the capped 10-interval solve in a fresh process with an empty ``CRABSTER_PLAN_CACHE`` (gcc
                         on the leg and body parts, whose code does not depend on the intervals): the first run on
                         a machine; its numbers against the warm process's by a digest of every number
virtual machine          the test hexapod's tripod (6 intervals, ``PER_ITER`` iterations) warm and in a fresh
                         process with ``CRABSTER_PLAN_NO_COMPILE=1`` (the CR6000's parts are too slow there)
whole command            ``crabster-plan gait tests/gait/hexapod_tripod.yaml -o DIR --no-endurance`` as a process
                         (solve, verification, baseline, exports, plots and animation), warm cache
=======================  =====================================================================================

Solves that stop at a cap or fail are reported with IPOPT's status. Equal numbers are judged by a digest of every
number of the solution (:func:`digest`), to the last bit.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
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
PER_ITER = 20  # iterations of the capped solves that time an iteration
SOLVE_WALL_S = 900.0  # IPOPT's wall-time cap on the full 40-interval solve
AUTO_WALL_S = 300.0  # IPOPT's wall-time cap on the reference solve with CasADi's own derivatives
# the gait's default first (gait.transcription.GAIT_IPOPT), then MUMPS's automatic choice (AMF here)
ORDERINGS = (("PORD (default)", {}), ("automatic (AMF)", {"mumps_pivot_order": 7}))
HEXAPOD = "tests/gait/hexapod_tripod.yaml"


def _progress(msg: str) -> None:
    print(f"bench gait: {msg}", file=sys.stderr, flush=True)


def _problems() -> Path:
    return Path(__file__).resolve().parents[2] / "problems"


def _with(problem, **ipopt):
    """``problem`` with IPOPT options over its own."""
    return replace(problem, ipopt={**problem.ipopt, **ipopt})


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
from dataclasses import replace
t0 = time.perf_counter()
from crabster_plan.bench.gait import _attempt, digest
from crabster_plan.gait.problem import load_gait_problem
p = load_gait_problem(sys.argv[1], intervals=int(sys.argv[2]))
p = replace(p, ipopt={**p.ipopt, "max_iter": int(sys.argv[3])})
imports = time.perf_counter() - t0
_tr, sol, status, build = _attempt(p)
print(json.dumps({"build": imports + build, "iterations": sol.iterations, "digest": digest(sol),
                  "objective": sol.objective.hex(), "status": status}))
"""


def _in_child(path: Path, intervals: int, max_iter: int, cold: bool = False, vm: bool = False) -> dict:
    """The solve of ``path`` at ``intervals`` (at most ``max_iter`` iterations) in a fresh interpreter: with an
    empty compiled cache (``cold``, gcc on every part: the first run on a machine) or in CasADi's virtual machine
    (``vm``, no compiled code); its build time (imports included), iterations and :func:`digest`."""
    with tempfile.TemporaryDirectory(prefix="crabster-bench-gait-") as cache:
        env = {**os.environ}
        if cold:
            env["CRABSTER_PLAN_CACHE"] = cache
        if vm:
            env["CRABSTER_PLAN_NO_COMPILE"] = "1"
        r = subprocess.run([sys.executable, "-c", _CHILD, str(path), str(intervals), str(max_iter)], env=env,
                           capture_output=True, text=True)
    if r.returncode != 0:
        return {"error": (r.stderr.strip().splitlines() or ["no output"])[-1]}
    return json.loads(r.stdout.strip().splitlines()[-1])


def _whole_command(path: Path) -> tuple[float, int]:
    """Seconds and exit code of ``crabster-plan gait PATH -o DIR --no-endurance`` as a process."""
    with tempfile.TemporaryDirectory(prefix="crabster-bench-gait-out-") as out:
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "crabster_plan", "gait", str(path), "-o", str(Path(out) / "g"),
                            "--no-endurance", "--quiet"], env={**os.environ, "MPLBACKEND": "Agg"},
                           check=False, capture_output=True, text=True)
        return time.perf_counter() - t0, r.returncode


def _per_it(sol) -> float:
    return sol.solve_time / max(sol.iterations, 1)


def bench_gait(output_dir: Path, s) -> Path:
    """Run the benchmark (``s.quick``: the 40-interval rows at 20 intervals, for a look at the method)."""
    load0 = os.getloadavg()[0]
    t_start = time.perf_counter()
    path = _problems() / PROBLEM
    big = 20 if s.quick else SCALING[-1]
    scaling_n = tuple(n for n in SCALING if n <= big)
    problem = load_gait_problem(path, intervals=big)
    ex = ExactGait(problem)
    _progress("warm-up build (compiles into the disk cache if needed)")
    GaitTranscription(problem)
    _progress(f"solve at {big} intervals to convergence (PORD, at most {SOLVE_WALL_S:g} s)")
    tr, full, full_status, build = _attempt(_with(problem, max_wall_time=SOLVE_WALL_S), ex)
    rows, sols = [], {}
    for n in scaling_n:
        pn = load_gait_problem(path, intervals=n)
        exn = ex if n == big else ExactGait(pn)
        for name, opts in ORDERINGS:
            _progress(f"per iteration: {n} intervals, {name}, {PER_ITER} iterations")
            _t, sol, st, _b = _attempt(_with(pn, max_iter=PER_ITER, **opts), exn)
            sols[(n, name)] = sol
            rows.append((n, name, sol.iterations, sol.solve_time, _per_it(sol), st))
    exps = {}
    for name, _ in ORDERINGS:
        r = [x for x in rows if x[1] == name]
        exps[name] = float(np.polyfit(np.log([x[0] for x in r]), np.log([x[4] for x in r]), 1)[0])
    _progress(f"the same NLP with CasADi's own derivatives (10 intervals, {PER_ITER} iterations)")
    p10 = load_gait_problem(path, intervals=10)
    c10 = sols[(10, ORDERINGS[0][0])]
    _tra, auto, auto_status, _ = _attempt(_with(p10, max_iter=PER_ITER, max_wall_time=AUTO_WALL_S), None,
                                          "automatic")
    _progress("cold: the capped 10-interval solve in a fresh process with an empty compiled cache")
    cold = _in_child(path, 10, PER_ITER, cold=True)
    _progress("the test hexapod's tripod (6 intervals): warm, and in CasADi's virtual machine")
    hexapod = _problems().parent / HEXAPOD
    _trh, hsol, hstatus, _ = _attempt(_with(load_gait_problem(hexapod, intervals=6), max_iter=PER_ITER))
    hvm = _in_child(hexapod, 6, PER_ITER, vm=True)
    _progress("the whole command on the test hexapod, warm")
    whole, whole_rc = _whole_command(hexapod)
    load1 = os.getloadavg()[0]
    cold_build = cold.get("build", float("nan"))
    fit = full.solve_time
    converged = full_status == "Solve_Succeeded"
    lines = ["# Gait solver benchmark", "",
             f"Machine: {_cpu_name()}, {os.cpu_count()} cores, {platform.python_version()}; "
             f"{datetime.now().strftime('%Y-%m-%d %H:%M')}; load average {load0:.2f} at start, {load1:.2f} at end; "
             f"{time.perf_counter() - t_start:.0f} s in all. "
             f"`{PROBLEM}` at {big} intervals ({tr.var.x.shape[0]} variables, {tr.lbg.size} constraints); one timed "
             f"solve of each kind (each takes minutes); method in `crabster_plan/bench/gait.py`. Regenerate with "
             "`crabster-plan bench gait`.", ""]
    pord_big = sols[(big, ORDERINGS[0][0])]
    amf_big = sols[(big, ORDERINGS[1][0])]
    lines += _table(["what", "value", "target"], [
        [f"IPOPT solve at {big} intervals to convergence, compiled derivatives, PORD",
         f"{fit:.1f} s ({full.iterations} iterations, {full_status}; {1e3 * _per_it(full):.0f} ms each); "
         f"objective {full.objective:.6g}",
         f"< {TARGET_S:g} s: {_verdict(converged and fit < TARGET_S)} (moonshot {MOONSHOT_S:g} s: "
         f"{_verdict(converged and fit < MOONSHOT_S)})"],
        [f"per iteration at {big} intervals, automatic ordering (AMF) / PORD",
         f"{1e3 * _per_it(amf_big):.0f} / {1e3 * _per_it(pord_big):.0f} ms",
         f"PORD {_per_it(amf_big) / _per_it(pord_big):.2f}x faster"],
        [f"10 intervals, {PER_ITER} iterations: compiled derivatives / CasADi's own derivatives",
         f"{c10.solve_time:.1f} s ({c10.iterations} iterations) / {auto.solve_time:.1f} s "
         f"({auto.iterations} iterations, {auto_status})",
         f"per iteration {1e3 * _per_it(c10):.0f} / {1e3 * _per_it(auto):.0f} ms: "
         f"{_per_it(auto) / _per_it(c10):.1f}x ours; objectives after them differ by "
         f"{abs(auto.objective - c10.objective) / max(abs(c10.objective), 1e-300):.1e} (relative)"],
        [f"build at {big} intervals, warm cache", f"{build:.1f} s", ""],
        ["build, empty cache (imports and gcc on the leg and body parts; a fresh process)", f"{cold_build:.0f} s",
         f"< {COLD_TARGET_S:g} s: {_verdict(cold_build < COLD_TARGET_S)}"],
        [f"whole command `crabster-plan gait {HEXAPOD} -o DIR --no-endurance`, warm",
         f"{whole:.1f} s (exit {whole_rc})", ""]])
    lines += ["", f"Time per iteration against intervals (compiled derivatives, the first {PER_ITER} iterations of "
              "each solve):", ""]
    lines += _table(["intervals", "ordering", "iterations", "status", "solve [s]", "per iteration [ms]"],
                    [[str(n), nm, str(it), st, f"{t:.2f}", f"{1e3 * pi:.0f}"] for n, nm, it, t, pi, st in rows])
    lines += [""] + [f"Per-iteration time grows as N^{e:.2f} over {scaling_n[0]}-{scaling_n[-1]} intervals ({nm})."
                     for nm, e in exps.items()] + [""]
    same = digest(c10) == cold.get("digest")
    same_vm = digest(hsol) == hvm.get("digest")
    lines += [f"Same problem, same numbers (a digest of every number of the iterate after {PER_ITER} iterations, "
              "`digest` in the module):", ""]
    lines += _table(["case", "warm cache, in this process", "other run", "bit-identical"], [
        [f"`{PROBLEM}`, 10 intervals, empty compiled cache (freshly built libraries)",
         f"{digest(c10)} ({c10.iterations} iterations)",
         cold.get("digest", cold.get("error", "?")) + (f" ({cold['iterations']} iterations)" if "iterations" in cold
                                                       else ""), "yes" if same else "**no**"],
        [f"`{HEXAPOD}`, 6 intervals, CasADi's virtual machine (no compiled code)",
         f"{digest(hsol)} ({hsol.iterations} iterations, {hstatus})",
         hvm.get("digest", hvm.get("error", "?")) + (f" ({hvm['iterations']} iterations)" if "iterations" in hvm
                                                     else ""), "yes" if same_vm else "**no**"]])
    lines += [""]
    out = Path(output_dir) / "bench_gait.md"
    write_text_atomic(out, "\n".join(lines))
    _progress(f"wrote {out}")
    return out
