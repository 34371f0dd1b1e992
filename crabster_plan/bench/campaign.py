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

Figures: the median time of one case (inside its worker for a campaign; each ``run_solve`` for the loop, its first
case left out of both: it carries the process's imports), the per-case overhead (``1 worker / loop, 1 thread - 1``),
the steady cases per minute (after the first round) and their scaling (2 workers against 1), and the whole runs.
The machine is shared: the load average is reported.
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
    each = []
    for cs, p in zip(cases, paths, strict=True):
        t1 = time.perf_counter()
        # a case that fails verification is exported as UNVERIFIED and costs the same: part of the work
        with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(VerificationError):
            run_solve(str(p), str(folder / "cases" / cs.id), plots=False, retime=True, progress=False)
        each.append(time.perf_counter() - t1)
    return time.perf_counter() - t0, each


def _loop_main() -> None:
    camp, folder = sys.argv[1], sys.argv[2]
    whole, each = _loop(Path(camp), Path(folder))
    print(" ".join(f"{v:.6f}" for v in (whole, *each)))


def _loop_single_threaded(camp: Path, folder: Path) -> tuple[float, list[float]]:
    """:func:`_loop` in a fresh process with a campaign worker's environment (one thread): the baseline of the
    per-case overhead, so that the comparison is of the machinery, not of the threads."""
    code = "import sys; from crabster_plan.bench.campaign import _loop_main; _loop_main()"
    out = subprocess.run([sys.executable, "-c", code, str(camp), str(folder)], env={**os.environ, **WORKER_ENV},
                         capture_output=True, text=True, check=True)
    vals = [float(v) for v in out.stdout.strip().splitlines()[-1].split()]
    return vals[0], vals[1:]


def _campaign(camp: Path, folder: Path, workers: int) -> tuple[float, list[float], float]:
    """Whole run [s], each case's time inside its worker [s], and the steady throughput [cases/s]: the cases
    finished after the first round (one per worker), over the time from the end of that round to the last."""
    t0 = time.perf_counter()
    res = run_campaign(camp, folder, workers=workers, progress=False)
    dt = time.perf_counter() - t0
    ends = sorted(r["finished_at"] for r in res.records.values())
    rate = (len(ends) - workers) / (ends[-1] - ends[workers - 1])
    first = {}
    for r in sorted(res.records.values(), key=lambda r: r["finished_at"]):
        first.setdefault(r["worker"], r["case"])
    # each worker's first case carries the process's imports and library loads: left out, as the loop's first
    each = [r["wall_time_s"] for r in res.records.values() if r["case"] not in first.values()]
    _STATUS.update(r["status"] for r in res.rows())
    if _STATUS - {"verified", "unverified"}:
        raise RuntimeError(f"bench campaign: a case failed: {[r['message'] for r in res.rows()][:1]}")
    _VERIFIED[0] = sum(r["verified"] for r in res.rows())
    return dt, each, rate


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
    repeats = 1 if s.quick else min(s.repeats, 3)
    work = Path(tempfile.mkdtemp(prefix="crabster_bench_campaign_"))
    runs = ("loop", "loop, 1 thread", "1 worker", "2 workers")
    whole: dict[str, list[float]] = {k: [] for k in runs}
    each: dict[str, list[float]] = {k: [] for k in runs}
    rate: dict[str, list[float]] = {k: [] for k in runs}
    try:
        camp = _campaign_file(work, n)
        _progress(f"{n} rear-leg swings; building the cases' functions once (warm cache)")
        warm = work / "warm"
        warm.mkdir()
        _loop(_campaign_file(warm, 1), warm / "run")
        for r in range(repeats):
            for name in runs:
                _progress(f"repeat {r + 1}/{repeats}: {name}")
                folder = work / f"{name.replace(' ', '_').replace(',', '')}_{r}"
                if name.startswith("loop"):
                    w, e = (_loop if name == "loop" else _loop_single_threaded)(camp, folder)
                    # the loop's steady rate: its cases after the first, one after the other
                    rate[name].append((len(e) - 1) / sum(e[1:]))
                else:
                    w, e, rt = _campaign(camp, folder, int(name.split()[0]))
                    rate[name].append(rt)
                whole[name].append(w)
                each[name] += e[1:] if name.startswith("loop") else e
                shutil.rmtree(folder, ignore_errors=True)
        _progress("first case from an empty compile cache")
        (work / "cold_c").mkdir()
        cold = _first_case_cold(_campaign_file(work / "cold_c", n), work / "cold")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    wm = {k: statistics.median(v) for k, v in whole.items()}
    em = {k: statistics.median(v) for k, v in each.items()}
    rm = {k: statistics.median(v) for k, v in rate.items()}
    scaling = rm["2 workers"] / rm["1 worker"]
    overhead = em["1 worker"] / em["loop, 1 thread"] - 1.0
    info = {"date": started.isoformat(timespec="seconds"), "cpu count": str(os.cpu_count()),
            "processor": _cpu_name(), "platform": platform.platform(), **version_info(),
            "load average (1 min) at start / end": f"{load0:.2f} / {os.getloadavg()[0]:.2f}"}
    rows = [(k, _num(wm[k]), f"{_num(min(whole[k]))} to {_num(max(whole[k]))}", _num(n / wm[k] * 60),
             _num(rm[k] * 60), _num(em[k])) for k in runs]
    lines = ["# Campaign throughput", "",
             f"`crabster-plan bench campaign`{' --quick' if s.quick else ''}: a campaign of {n} rear-leg swings "
             "(README's main job, durations 2.0-3.0 s; verified and retimed, no figures; "
             f"{_VERIFIED[0]} of the {n} verify, the others are exported as UNVERIFIED at the same cost), "
             f"{repeats} repeat(s), medians. Methodology: docstring of `crabster_plan/bench/campaign.py`.", "",
             "## Machine", "", *_table(("item", "value"), list(info.items())), "",
             "## Targets", "",
             f"- {_verdict(scaling >= SCALING_TARGET)} scaling on 2 cores: {_num(scaling)} x the steady cases per "
             f"minute of 1 worker (target >= {SCALING_TARGET:g} x)",
             f"- {_verdict(overhead <= OVERHEAD_TARGET)} per-case overhead of a campaign on 1 worker against the "
             f"solver in a loop in one process with the worker's one thread: {100 * overhead:+.1f} % (median case "
             f"{_num(em['1 worker'])} s inside the worker against {_num(em['loop, 1 thread'])} s in the loop; "
             f"target <= {100 * OVERHEAD_TARGET:g} %). Fixed per run on top (the cluster's start, reading and "
             f"validating every case, the table and figures): the whole 1-worker run took {_num(wm['1 worker'])} s "
             f"against {_num(wm['loop, 1 thread'])} s for the loop",
             f"- time to the first finished case from an empty compile cache (2 workers): {_num(cold)} s", "",
             "## Times", "",
             *_table(("run", "whole run [s]", "range [s]", "cases per minute (whole run)",
                      "steady cases per minute", "median case [s]"), rows), "",
             "Steady cases per minute: the cases finished after the first round (the loop: after its first case; "
             "N workers: after the first N), over the time from the end of that round to the last case. The "
             "first round carries each process's imports and library loads. A campaign's workers run one thread "
             "each (the cluster is the parallelism); the loop with this process's two threads is shown for "
             "comparison.", ""]
    path = output_dir / "bench_campaign.md"
    write_text_atomic(path, "\n".join(lines))
    _progress(f"wrote {path}")
    return path
