"""Speed benchmark of campaigns (:mod:`crabster_plan.campaign`): writes ``<output>/bench_campaign.md``.

Methodology
-----------
A campaign of 20 rear-leg swings (``problems/rear_leg_swing.yaml``, README's main job, with its task's duration
from 1.8 to 2.75 s; 6 cases with ``--quick``), each case as the shipped campaigns run it (verified, retimed, no
figures). Measured in one run, interleaved, median of the repeats, each a whole run into a fresh folder (a warm
compile cache: the cases' functions are built once before the timing):

==================  ==================================================================================
loop                the baseline: ``run_solve`` of each resolved case, one after the other in this
                    process (what a user writes without a campaign), the same outputs
1 worker            ``run_campaign`` on a Dask ``LocalCluster`` of one worker process: validation of
                    every case, the cluster's start, the cases, the table, summary and figures
2 workers           the same with two worker processes (this machine's cores)
first case, cold    ``crabster-plan campaign`` as a process with an empty compile cache and 2 workers:
                    the time from its start until the first case's record is written
==================  ==================================================================================

Figures: cases per minute (cases / whole run), the scaling (2 workers against 1) and the per-case overhead of a
campaign against the loop (``1 worker / loop - 1``). The machine is shared: the load average is reported.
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
from crabster_plan.model.compiled import version_info

ROOT = Path(__file__).resolve().parents[2]
SCALING_TARGET = 1.8
OVERHEAD_TARGET = 0.10


def _progress(msg: str) -> None:
    print(f"bench campaign: {msg}", file=sys.stderr, flush=True)


def _campaign_file(folder: Path, cases: int) -> Path:
    doc = {"kind": "campaign", "name": "bench_rear_swings", "base": str(ROOT / "problems" / "rear_leg_swing.yaml"),
           "parameters": {"duration_s": {"key": "task.duration_s",
                                         "values": [round(float(v), 4) for v in np.linspace(1.8, 2.75, cases)]}},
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
        with contextlib.redirect_stdout(io.StringIO()):
            run_solve(str(p), str(folder / "cases" / cs.id), plots=False, retime=True, progress=False)
    return time.perf_counter() - t0


def _campaign(camp: Path, folder: Path, workers: int) -> float:
    t0 = time.perf_counter()
    res = run_campaign(camp, folder, workers=workers, progress=False)
    dt = time.perf_counter() - t0
    bad = [r for r in res.rows() if not r["verified"]]
    if bad:
        raise RuntimeError(f"bench campaign: a case did not verify: {bad[0]['message']}")
    return dt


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
    try:
        camp = _campaign_file(work, n)
        _progress(f"{n} rear-leg swings; building the cases' functions once (warm cache)")
        warm = work / "warm"
        warm.mkdir()
        _loop(_campaign_file(warm, 1), warm / "run")
        times: dict[str, list[float]] = {"loop": [], "1 worker": [], "2 workers": []}
        for r in range(repeats):
            for name in times:
                _progress(f"repeat {r + 1}/{repeats}: {name}")
                folder = work / f"{name.replace(' ', '_')}_{r}"
                if name == "loop":
                    times[name].append(_loop(camp, folder))
                else:
                    times[name].append(_campaign(camp, folder, int(name.split()[0])))
                shutil.rmtree(folder, ignore_errors=True)
        _progress("first case from an empty compile cache")
        cold = _first_case_cold(camp, work / "cold")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    med = {k: statistics.median(v) for k, v in times.items()}
    rate = {k: n / v * 60.0 for k, v in med.items()}
    scaling = rate["2 workers"] / rate["1 worker"]
    overhead = med["1 worker"] / med["loop"] - 1.0
    info = {"date": started.isoformat(timespec="seconds"), "cpu count": str(os.cpu_count()),
            "processor": _cpu_name(), "platform": platform.platform(), **version_info(),
            "load average (1 min) at start / end": f"{load0:.2f} / {os.getloadavg()[0]:.2f}"}
    rows = [(k, _num(med[k]), f"{_num(min(times[k]))} to {_num(max(times[k]))}", _num(rate[k]),
             _num(med[k] / n)) for k in times]
    lines = ["# Campaign throughput", "",
             f"`crabster-plan bench campaign`{' --quick' if s.quick else ''}: {n} rear-leg swings (README's main job, "
             f"durations 1.8-2.75 s; verified and retimed, no figures), {repeats} repeat(s), medians. Methodology: "
             "docstring of `crabster_plan/bench/campaign.py`.", "",
             "## Machine", "", *_table(("item", "value"), list(info.items())), "",
             "## Targets", "",
             f"- {_verdict(scaling >= SCALING_TARGET)} scaling on 2 cores: {_num(scaling)} x the cases per minute of "
             f"1 worker (target >= {SCALING_TARGET:g} x)",
             f"- {_verdict(overhead <= OVERHEAD_TARGET)} overhead of a campaign on 1 worker against the loop in one "
             f"process: {100 * overhead:+.1f} % ({_num((med['1 worker'] - med['loop']) / n)} s per case; target <= "
             f"{100 * OVERHEAD_TARGET:g} %)",
             f"- time to the first finished case from an empty compile cache (2 workers): {_num(cold)} s", "",
             "## Times", "",
             *_table(("run", "whole run [s]", "range [s]", "cases per minute", "s per case"), rows), ""]
    path = output_dir / "bench_campaign.md"
    write_text_atomic(path, "\n".join(lines))
    _progress(f"wrote {path}")
    return path
