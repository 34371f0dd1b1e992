"""What a user waits for: ``crabster-plan bench cli`` times README's commands as whole processes and writes
``<output>/bench_cli.md``.

Methodology
-----------
Each case is the command as README gives it (``crabster-plan ...`` through the installed entry point, or
``python -m crabster_plan`` when the script is not on ``PATH``), run in a subprocess from the repository root
with a fresh output folder, its wall time taken from just before the process starts to its exit
(:func:`time.perf_counter`): imports, problem reading, compilation or cache loads, solve, verification,
export, plots and retiming, all of it.

=================  ==========================================================================================
warm               the compiled-function cache filled by one untimed run of the same command first (and the
                   background ``-O1`` builds that run started finished, as on a user's machine a minute later); then
                   ``repeats`` timed runs, median (and range) reported
cold               each timed run with its own empty ``CRABSTER_PLAN_CACHE`` (the first run on a new machine; the
                   background build it leaves is stopped before the next run);
                   only for the cases with a cold target, ``cold_repeats`` runs
phases             the progress lines a command prints on stderr (one per phase, flushed also when piped) are
                   time-stamped as they arrive; a phase lasts until the next line. ``start-up`` is the time to
                   the first line (interpreter, imports, argument checks). Medians over the timed runs
=================  ==========================================================================================

The machine is shared (2 cores here): the load average at the start and end is in the table, and every
figure is a median over runs taken in turns with the other cases' runs of the same round.
"""

from __future__ import annotations

import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

from crabster_plan.bench.harness import _cpu_name, _num, _table, _verdict
from crabster_plan.io.atomic import write_text_atomic
from crabster_plan.model.compiled import pending_builds, version_info

ROOT = Path(__file__).resolve().parents[2]
OUT = "{out}"  # replaced by a fresh output folder per run


@dataclass(frozen=True)
class Case:
    """One command line (arguments after ``crabster-plan``), its targets [s] (None: reported only)."""

    name: str
    args: tuple[str, ...]
    warm_target: float | None
    cold_target: float | None = None
    quick: bool = False  # part of the quick run (the smoke test)


CASES = (
    Case("torque, one state", ("torque", "problems/robots/cr6000_rear_leg.yaml", "--q", "0,20,-40,0",
                               "--qd", "30,0,0,0"), 1.0, quick=True),
    Case("validate", ("validate", "problems/rear_leg_swing.yaml"), 1.0, quick=True),
    Case("dynamics, one state", ("dynamics", "problems/robots/cr6000_rear_leg.yaml", "--q", "0,20,-40,0",
                                 "--qd", "30,0,0,0", "--qdd", "10,0,0,0"), 1.0),
    Case("solve rear-leg swing (README's main job)", ("solve", "problems/rear_leg_swing.yaml", "-o", OUT), 3.0,
         cold_target=20.0),
    Case("solve forward-leg swing", ("solve", "problems/forward_leg_swing.yaml", "-o", OUT), 5.0),
    Case("stroke, four legs", ("stroke", "problems/stroke_four_legs_surge.yaml", "-o", OUT), 10.0,
         cold_target=60.0),
    Case("postures, SCARA paper study", ("postures", "problems/scara_paper.yaml", "-o", OUT), None),
    Case("postures, stance study", ("postures", "problems/postures/cr6000_stance.yaml", "-o", OUT), 30.0),
    Case("compare the two swings", ("compare", "problems/rear_leg_swing.yaml", "problems/forward_leg_swing.yaml",
                                    "-o", OUT), 15.0),
)


@dataclass
class Run:
    seconds: float
    phases: dict[str, float] = field(default_factory=dict)
    returncode: int = 0
    tail: str = ""


def _progress(msg: str) -> None:
    print(f"bench cli: {msg}", file=sys.stderr, flush=True)


def _command() -> list[str]:
    exe = shutil.which("crabster-plan")
    return [exe] if exe else [sys.executable, "-m", "crabster_plan"]


_NAME = re.compile(r"^[\w.-]+: ")


def _phase_key(line: str) -> str | None:
    """``cr6000_rear_leg: verifying (re-simulating ...)`` -> ``verifying``: the phase without the problem's name
    and details, so the runs of one case and the cases of one kind line up. None for a progress line inside a
    phase (the solver's iteration lines); a study's progress lines (``postures: [3/13] ...``) are one phase."""
    text = _NAME.sub("", line.strip(), count=1)
    if text.startswith("IPOPT iteration"):
        return None
    if text.startswith("[") and "/" in text:
        return "the study's parts"
    return re.split(r":|\s\(", text, maxsplit=1)[0].strip() or line.strip()


def run_once(case: Case, cache: Path, out: Path) -> Run:
    """One timed whole-process run of ``case`` with the compiled-function cache ``cache``."""
    args = [a.replace(OUT, str(out)) for a in case.args]
    env = {**os.environ, "CRABSTER_PLAN_CACHE": str(cache), "MPLBACKEND": "Agg"}
    t0 = time.perf_counter()
    proc = subprocess.Popen([*_command(), *args], cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    marks: list[tuple[float, str]] = []
    lines: list[str] = []
    assert proc.stderr is not None
    for raw in proc.stderr:  # one line per phase, flushed as it starts
        now = time.perf_counter() - t0
        decoded = raw.decode(errors="replace")
        text = decoded.split("\r")[0].strip()
        lines.append(text)
        key = _phase_key(text) if text and "\r" not in decoded else None  # the solver's live line is no phase
        if key is not None and not (marks and marks[-1][1] == key):
            marks.append((now, key))
    rc = proc.wait()
    total = time.perf_counter() - t0
    phases: dict[str, float] = {"start-up": marks[0][0]} if marks else {"whole run (no progress lines)": total}
    ends = [t for t, _ in marks[1:]] + [total] if marks else []
    for (t, key), t_next in zip(marks, ends, strict=True):
        phases[key] = phases.get(key, 0.0) + t_next - t
    return Run(total, phases, rc, "\n".join(lines[-3:]))


def settle(cache: Path, kill: bool, timeout: float = 900.0) -> None:
    """Wait until no background ``-O1`` upgrade (:func:`~crabster_plan.model.compiled.compile_library`) is
    building into ``cache`` (its ``*.building`` markers); ``kill``: stop them first (a throw-away cache: their
    result is never used, and they would slow the next timed run)."""
    if kill and shutil.which("pkill"):
        subprocess.run(["pkill", "-f", str(cache)], check=False)
    t0 = time.perf_counter()
    announced = False
    # a killed builder's marker is stale and removed by pending_builds
    while pending_builds(cache) and time.perf_counter() - t0 < timeout:
        if not announced:
            _progress(f"waiting for the background builds into {cache}")
            announced = True
        time.sleep(1.0)


def _median_phases(runs: list[Run]) -> dict[str, float]:
    keys = list(dict.fromkeys(k for r in runs for k in r.phases))
    return {k: statistics.median(r.phases.get(k, 0.0) for r in runs) for k in keys}


def _phase_text(phases: dict[str, float], top: int = 5) -> str:
    big = sorted(phases.items(), key=lambda kv: -kv[1])[:top]
    return "; ".join(f"{k} {v:.2f}" for k, v in big)


def bench_cli(output_dir: Path, s) -> Path:
    """Run the benchmark (``s.repeats`` warm runs per case, 3 at most when ``s.quick``, which also runs the
    quick cases only and no cold runs); write ``output_dir/bench_cli.md``."""
    started = datetime.now().astimezone()
    load0 = os.getloadavg()[0]
    cases = [c for c in CASES if c.quick] if s.quick else list(CASES)
    repeats = min(s.repeats, 3) if s.quick else s.repeats
    cold_repeats = 0 if s.quick else max(1, min(s.repeats, 3))
    warm: dict[str, list[Run]] = {c.name: [] for c in cases}
    cold: dict[str, list[Run]] = {c.name: [] for c in cases}
    failures: list[str] = []
    with tempfile.TemporaryDirectory(prefix="bench_cli_") as tmp:
        work = Path(tmp)
        cache = work / "cache"
        counter = iter(range(10**6))

        def fresh() -> Path:
            return work / f"out{next(counter)}"

        for c in cases:  # the untimed run that fills the cache
            first = run_once(c, cache, fresh())
            _progress(f"{c.name}: first run {first.seconds:.2f} s (fills the cache)")
            if first.returncode != 0:
                failures.append(f"{c.name}: exit {first.returncode}: {first.tail}")
        settle(cache, kill=False)  # warm means the -O1 upgrades of the first runs are in the cache too
        for k in range(repeats):  # rounds: each case once per round, so a slow spell hits all alike
            for c in cases:
                r = run_once(c, cache, fresh())
                warm[c.name].append(r)
                _progress(f"{c.name}: warm run {k + 1}/{repeats}: {r.seconds:.2f} s")
        for k in range(cold_repeats):
            for c in cases:
                if c.cold_target is None:
                    continue
                folder = work / f"cold{next(counter)}"
                r = run_once(c, folder, fresh())
                settle(folder, kill=True)  # its background upgrade would slow the next run
                cold[c.name].append(r)
                _progress(f"{c.name}: cold run {k + 1}/{cold_repeats}: {r.seconds:.2f} s")
    load1 = os.getloadavg()[0]
    rows, targets = [], []
    for c in cases:
        w = [r.seconds for r in warm[c.name]]
        cl = [r.seconds for r in cold[c.name]]
        wm = statistics.median(w)
        cm = statistics.median(cl) if cl else None
        rows.append((c.name, "`crabster-plan " + " ".join(a.replace(OUT, "DIR") for a in c.args) + "`",
                     _num(wm), f"{_num(min(w))} to {_num(max(w))}",
                     "" if cm is None else _num(cm), _phase_text(_median_phases(warm[c.name]))))
        if c.warm_target is not None:
            targets.append(f"- {_verdict(wm < c.warm_target)} {c.name}, warm: {_num(wm)} s "
                           f"(target < {c.warm_target:g} s)")
        if c.cold_target is not None and cm is not None:
            targets.append(f"- {_verdict(cm < c.cold_target)} {c.name}, empty cache: {_num(cm)} s "
                           f"(target < {c.cold_target:g} s; phases {_phase_text(_median_phases(cold[c.name]))})")
    info = {"date": started.isoformat(timespec="seconds"), "cpu count": str(os.cpu_count()),
            "processor": _cpu_name(), "platform": platform.platform(), **version_info(),
            "command": " ".join(_command()),
            "load average (1 min) at start / end": f"{load0:.2f} / {load1:.2f}",
            "wall time of the benchmark": f"{(datetime.now().astimezone() - started).total_seconds():.0f} s"}
    lines = ["# Whole-command times", "",
             f"`crabster-plan bench cli`{' --quick' if s.quick else ''}: each command as README gives it, a whole "
             f"process from start to exit; {repeats} warm run(s) per case (median), {cold_repeats} from an empty "
             "compile cache for the cases with a cold target. Methodology: docstring of "
             "`crabster_plan/bench/cli.py`.", "",
             "## Machine", "", *_table(("item", "value"), list(info.items())), "",
             "## Targets", "", *targets, ""]
    if failures:
        lines += ["## Failed commands", "", *(f"- {f}" for f in failures), ""]
    lines += ["## Times [s]", "",
              *_table(("case", "command", "warm median", "warm range", "empty cache", "warm phases [s]"), rows),
              ""]
    path = write_text_atomic(Path(output_dir) / "bench_cli.md", "\n".join(lines))
    _progress(f"wrote {path}")
    return path
