"""Speed benchmark of campaigns (:mod:`crabster_plan.campaign`): writes ``<output>/bench_campaign.md``.

Methodology
-----------
A campaign of 20 rear-leg swings (``problems/rear_leg_swing.yaml``, README's main job, with its task's duration
from 2.0 to 3.0 s; 6 cases with ``--quick``), each case as the shipped campaigns run it (verified, retimed, no
figures). Measured in one run, interleaved, median of the repeats, each a whole run into a fresh folder (a warm
compile cache: the cases' functions are built once before the timing):

==================  ==================================================================================
loop                ``run_solve`` of each resolved case, one after the other in this process (what a
                    user writes without a campaign), the same outputs, this process's threads (2)
loop, 1 thread      the same in a fresh process with a campaign worker's environment (one thread): the
                    baseline of the per-case overhead
1 worker            ``run_campaign`` on a Dask ``LocalCluster`` of one worker process: validation of
                    every case, the cluster's start, the cases, the table, summary and figures
2 workers           the same with two worker processes (this machine's cores)
first case, cold    ``crabster-plan campaign`` as a process with an empty compile cache and 2 workers:
                    the time from its start until the first case's record is written
==================  ==================================================================================

Each is timed for campaigns of 10 and 20 cases (3 and 6 with ``--quick``): the cost of one more case is the slope
between the two, the rest is fixed per run. Figures: cases per minute (one over the slope), the scaling (the
slope on 1 worker over the slope on 2) and the per-case overhead of a campaign against the loop (``slope on 1
worker / slope of the loop - 1``), and the fixed costs. The machine is shared: the load average is reported.
"""

from __future__ import annotations

import contextlib
import io
import os
import platform
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

import numpy as np
import yaml

from crabster_plan.bench.harness import _cpu_name, _num, _table, _verdict
from crabster_plan.campaign.run import run_campaign
from crabster_plan.campaign.spec import expand, load_campaign, write_case_inputs
from crabster_plan.io.atomic import write_text_atomic
from crabster_plan.io.errors import VerificationError
from crabster_plan.io.jobs import WORKER_ENV
from crabster_plan.model.compiled import version_info

ROOT = Path(__file__).resolve().parents[2]
SCALING_TARGET = 1.8
OVERHEAD_TARGET = 0.10


def _progress(msg: str) -> None:
    print(f"bench campaign: {msg}", file=sys.stderr, flush=True)


def _campaign_file(folder: Path, cases: int) -> Path:
    doc = {"kind": "campaign", "name": "bench_rear_swings", "base": str(ROOT / "problems" / "rear_leg_swing.yaml"),
           "parameters": {"duration_s": {"key": "task.duration_s",
                                         "values": [round(float(v), 4) for v in np.linspace(2.0, 3.0, cases)]}},
           "case_outputs": {"plots": False, "retime": True}}
    path = folder / "campaign.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def _loop(camp: Path, folder: Path) -> float:
    from crabster_plan.plan.run import run_solve

    cases = expand(load_campaign(camp))
    paths = [write_case_inputs(cs, folder / "inputs" / cs.id) for cs in cases]
    t0 = time.perf_counter()
    for cs, p in zip(cases, paths, strict=True):
        # a case that fails verification is exported as UNVERIFIED and costs the same: part of the work
        with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(VerificationError):
            run_solve(str(p), str(folder / "cases" / cs.id), plots=False, retime=True, progress=False)
    return time.perf_counter() - t0


def _loop_main() -> None:
    camp, folder = sys.argv[1], sys.argv[2]
    print(f"{_loop(Path(camp), Path(folder)):.6f}")


def _loop_single_threaded(camp: Path, folder: Path) -> float:
    """:func:`_loop` in a fresh process with a campaign worker's environment (one thread): the baseline of the
    per-case overhead, so that the comparison is of the machinery, not of the threads."""
    code = "import sys; from crabster_plan.bench.campaign import _loop_main; _loop_main()"
    out = subprocess.run([sys.executable, "-c", code, str(camp), str(folder)], env={**os.environ, **WORKER_ENV},
                         capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def _campaign(camp: Path, folder: Path, workers: int) -> float:
    t0 = time.perf_counter()
    res = run_campaign(camp, folder, workers=workers, progress=False)
    dt = time.perf_counter() - t0
    _STATUS.update(r["status"] for r in res.rows())
    if _STATUS - {"verified", "unverified"}:
        raise RuntimeError(f"bench campaign: a case failed: {[r['message'] for r in res.rows()][:1]}")
    _VERIFIED[0] = sum(r["verified"] for r in res.rows())
    return dt


_STATUS: set = set()
_VERIFIED = [0]


def _first_case_cold(camp: Path, folder: Path) -> float:
    cache = Path(tempfile.mkdtemp(prefix="crabster_bench_cache_"))
    env = {**os.environ, "CRABSTER_PLAN_CACHE": str(cache)}
    exe = shutil.which("crabster-plan")
    cmd = [exe] if exe else [sys.executable, "-m", "crabster_plan"]
    t0 = time.perf_counter()
    proc = subprocess.Popen([*cmd, "campaign", str(camp), "-o", str(folder), "--workers", "2", "--quiet"],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    dt = float("nan")
    try:
        while proc.poll() is None:
            if (folder / "records").is_dir() and any((folder / "records").glob("*.json")):
                dt = time.perf_counter() - t0
                break
            time.sleep(0.05)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(60)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        if shutil.which("pkill"):  # background -O1 upgrades into the throw-away cache
            subprocess.run(["pkill", "-f", str(cache)], check=False)
        shutil.rmtree(cache, ignore_errors=True)
    return dt


def bench_campaign(output_dir: Path, s) -> Path:
    started = datetime.now().astimezone()
    load0 = os.getloadavg()[0]
    n = 6 if s.quick else 20
    sizes = (n // 2, n)
    repeats = 1 if s.quick else min(s.repeats, 3)
    work = Path(tempfile.mkdtemp(prefix="crabster_bench_campaign_"))
    runs = ("loop", "loop, 1 thread", "1 worker", "2 workers")
    try:
        camps = {}
        for m in sizes:
            (work / f"c{m}").mkdir()
            camps[m] = _campaign_file(work / f"c{m}", m)
        _progress(f"{n} rear-leg swings; building the cases' functions once (warm cache)")
        warm = work / "warm"
        warm.mkdir()
        _loop(_campaign_file(warm, 1), warm / "run")
        times: dict[tuple[str, int], list[float]] = {(k, m): [] for k in runs for m in sizes}
        for r in range(repeats):
            for name in runs:
                for m in sizes:
                    _progress(f"repeat {r + 1}/{repeats}: {name}, {m} cases")
                    folder = work / f"{name.replace(' ', '_')}_{m}_{r}"
                    if name == "loop":
                        times[(name, m)].append(_loop(camps[m], folder))
                    elif name == "loop, 1 thread":
                        times[(name, m)].append(_loop_single_threaded(camps[m], folder))
                    else:
                        times[(name, m)].append(_campaign(camps[m], folder, int(name.split()[0])))
                    shutil.rmtree(folder, ignore_errors=True)
        _progress("first case from an empty compile cache")
        (work / "cold_c").mkdir()
        cold = _first_case_cold(_campaign_file(work / "cold_c", n), work / "cold")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    med = {k: statistics.median(v) for k, v in times.items()}
    # per case: the slope between the two campaign sizes (what one more case costs); the rest is fixed per run
    per_case = {k: (med[(k, n)] - med[(k, n // 2)]) / (n - n // 2) for k in runs}
    fixed = {k: med[(k, n)] - n * per_case[k] for k in runs}
    scaling = per_case["1 worker"] / per_case["2 workers"]
    overhead = per_case["1 worker"] / per_case["loop, 1 thread"] - 1.0
    info = {"date": started.isoformat(timespec="seconds"), "cpu count": str(os.cpu_count()),
            "processor": _cpu_name(), "platform": platform.platform(), **version_info(),
            "load average (1 min) at start / end": f"{load0:.2f} / {os.getloadavg()[0]:.2f}"}
    rows = [(k, *(f"{_num(med[(k, m)])} ({_num(min(times[(k, m)]))}-{_num(max(times[(k, m)]))})" for m in sizes),
             _num(per_case[k]), _num(60.0 / per_case[k]), _num(fixed[k])) for k in runs]
    lines = ["# Campaign throughput", "",
             f"`crabster-plan bench campaign`{' --quick' if s.quick else ''}: campaigns of {n // 2} and {n} rear-leg "
             "swings (README's main job, durations 2.0-3.0 s; verified and retimed, no figures; "
             f"{_VERIFIED[0]} of the {n} verify, the others are exported as UNVERIFIED at the same cost), "
             f"{repeats} repeat(s), medians. The cost of one more case is the slope between the two sizes; the "
             "rest is fixed per run (the cluster's start, reading and validating every case, the summary and its "
             "figures). Methodology: docstring of `crabster_plan/bench/campaign.py`.", "",
             "## Machine", "", *_table(("item", "value"), list(info.items())), "",
             "## Targets", "",
             f"- {_verdict(scaling >= SCALING_TARGET)} scaling on 2 cores: one more case costs {_num(scaling)} x less "
             f"on 2 workers than on 1 (target >= {SCALING_TARGET:g} x)",
             f"- {_verdict(overhead <= OVERHEAD_TARGET)} per-case overhead of a campaign on 1 worker against the "
             f"solver in a loop in one process with the worker's one thread: {100 * overhead:+.1f} % "
             f"({_num(per_case['1 worker'])} s against {_num(per_case['loop, 1 thread'])} s per case; target <= "
             f"{100 * OVERHEAD_TARGET:g} %); fixed per run: {_num(fixed['1 worker'])} s against "
             f"{_num(fixed['loop, 1 thread'])} s. The loop with this process's two threads takes "
             f"{_num(per_case['loop'])} s per case: a campaign's workers run one thread each, as the cluster is "
             "the parallelism (on 2 workers a case costs "
             f"{_num(per_case['2 workers'])} s, {_num(per_case['loop'] / per_case['2 workers'])} x less than the "
             "two-thread loop)",
             f"- time to the first finished case from an empty compile cache (2 workers): {_num(cold)} s", "",
             "## Times", "",
             *_table(("run", f"{n // 2} cases [s] (range)", f"{n} cases [s] (range)", "s per case (slope)",
                      "cases per minute", "fixed per run [s]"), rows), ""]
    path = output_dir / "bench_campaign.md"
    write_text_atomic(path, "\n".join(lines))
    _progress(f"wrote {path}")
    return path
