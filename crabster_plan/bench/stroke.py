"""Speed benchmark of the stroke solver (:mod:`crabster_plan.stroke.transcription`): writes
``<output>/bench_stroke.md`` and the strokes section of ``<output>/bench_solve.md``.

Methodology
-----------
Two shipped problems: ``problems/stroke_rear_leg.yaml`` (one 4-DOF leg, 60 Hermite-Simpson intervals, prescribed
swimming speed, max thrust for a power budget) and ``problems/stroke_four_legs_surge.yaml`` (the four middle and
rear legs, 16 joints, with the body's surge as a state, min cost of transport at a mean speed; 40 intervals).

=======================  =====================================================================================
compiled (ours)          :meth:`StrokeTranscription.solve`: IPOPT with the NLP's gradient, Jacobian and Hessian
                         assembled from the compiled per-point functions (disk cache warm)
automatic (reference)    the same NLP, same initial point, with CasADi's own derivatives of the symbolic
                         per-point function (``derivatives="automatic"``), in the same run
=======================  =====================================================================================

Each case is solved once untimed (compilation, caches), then ``repeats`` timed solves take turns (a slow spell
of the shared machine hits both alike); medians are reported, the speed-up is the median of the per-run
ratios. The build time (transcription with a warm compiled cache) is timed apart. The gain over the baseline
comes from the exact-model evaluation of one solve (:func:`crabster_plan.stroke.run.evaluate`).
"""

from __future__ import annotations

import os
import platform
import statistics
import sys
import time
from datetime import datetime
from pathlib import Path

import numpy as np

from crabster_plan.bench.harness import _cpu_name, _table, _verdict
from crabster_plan.io.atomic import write_files_atomic
from crabster_plan.stroke.problem import load_stroke_problem
from crabster_plan.stroke.run import ExactModels, baseline_stroke, evaluate, motion_of_solution
from crabster_plan.stroke.transcription import StrokeTranscription

CASES = (("stroke_rear_leg.yaml", "single 4-DOF leg, 60 intervals", 3.0),
         ("stroke_four_legs_surge.yaml", "four legs (16 joints) with body surge", 60.0))
BEGIN, END = "<!-- strokes: begin (crabster-plan bench stroke) -->", "<!-- strokes: end -->"


def _progress(msg: str) -> None:
    print(f"bench stroke: {msg}", file=sys.stderr, flush=True)


def _root() -> Path:
    return Path(__file__).resolve().parents[2] / "problems"


def bench_stroke(output_dir: Path, s) -> Path:
    """Run the benchmark with ``s.repeats`` timed solves per case (3 with ``s.quick``)."""

    repeats = 3 if s.quick else s.repeats
    load0 = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    rows, gains = [], []
    for file, label, target in CASES:
        problem = load_stroke_problem(_root() / file)
        _progress(f"{problem.name}: build and warm-up")
        StrokeTranscription(problem)  # compiles into the disk cache if needed
        builds = []
        for _ in range(max(1, min(repeats, 3))):
            t0 = time.perf_counter()
            tr = StrokeTranscription(problem)
            builds.append(time.perf_counter() - t0)
        modes = ["compiled", "automatic"]
        first = {m: tr.solve(progress=False, derivatives=m) for m in modes}
        times: dict[str, list[float]] = {m: [] for m in modes}
        for r in range(repeats):
            _progress(f"{problem.name}: timed run {r + 1}/{repeats}")
            for m in modes:
                sol = tr.solve(progress=False, derivatives=m)
                times[m].append(sol.solve_time)
        ratios = [a / c for a, c in zip(times["automatic"], times["compiled"], strict=True)]
        sol = first["compiled"]
        ex = ExactModels(problem)
        ev = evaluate(problem, motion_of_solution(sol), ex)
        base = evaluate(problem, baseline_stroke(problem, sol), ex)
        med = statistics.median(times["compiled"])
        rows.append({"label": label, "name": problem.name, "joints": sum(sl.leg.dof for sl in problem.legs),
                     "intervals": problem.intervals, "nx": tr.x.shape[0], "ng": tr.lbg.size,
                     "iterations": sol.iterations, "iterations_auto": first["automatic"].iterations,
                     "solve": med, "solve_min": min(times["compiled"]), "solve_max": max(times["compiled"]),
                     "auto": statistics.median(times["automatic"]), "speedup": statistics.median(ratios),
                     "build": statistics.median(builds), "target": target, "ok": med < target,
                     "per_iter_ms": 1e3 * med / max(sol.iterations, 1)})
        gains.append((problem, ev, base))
    load1 = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    section = _render(rows, gains, repeats, load0, load1)
    out = Path(output_dir)
    # the two files are one unit: both replaced together, or (error, Ctrl-C) neither
    path = out / "bench_stroke.md"
    write_files_atomic({path: "# Stroke solver benchmark\n\n" + section + "\n",
                        out / "bench_solve.md": _spliced(out / "bench_solve.md", section)})
    _progress(f"wrote {path} and the strokes section of {out / 'bench_solve.md'}")
    return path


def _render(rows, gains, repeats, load0, load1) -> str:
    lines = [BEGIN, "## Swimming strokes (periodic collocation)", "",
             f"Machine: {_cpu_name()}, {os.cpu_count()} cores, {platform.python_version()}; "
             f"{datetime.now().strftime('%Y-%m-%d %H:%M')}; load average {load0:.2f} at start, {load1:.2f} at end. "
             f"Medians of {repeats} timed solves per case (min-max in brackets), after an untimed warm-up; "
             "see `crabster_plan/bench/stroke.py` for the method. Regenerate with `crabster-plan bench stroke`.", ""]
    header = ["case", "joints", "intervals", "variables / constraints", "IPOPT iterations", "solve [s]",
              "target", "automatic derivatives [s] (iterations)", "speed-up", "build, warm cache [s]",
              "per iteration [ms]"]
    body = [[f"{r['label']} (`{r['name']}`)", str(r["joints"]), str(r["intervals"]), f"{r['nx']} / {r['ng']}",
             str(r["iterations"]), f"{r['solve']:.3f} ({r['solve_min']:.3f}-{r['solve_max']:.3f})",
             f"< {r['target']:g} s: {_verdict(r['ok'])}", f"{r['auto']:.3f} ({r['iterations_auto']})",
             f"{r['speedup']:.1f}x", f"{r['build']:.2f}", f"{r['per_iter_ms']:.1f}"] for r in rows]
    lines += _table(header, body)
    lines += ["", "Gain over the naive baseline (exact model; baseline = symmetric sinusoids of the same amplitude "
              "and period, no feathering):", ""]
    for p, ev, base in gains:
        d = np.array(p.direction)
        if p.motion == "surge":
            lines.append(f"- `{p.name}`: mean speed {ev.mean_speed:.3g} m/s at {ev.mean_power:.4g} W "
                         f"(cost of transport {ev.cost_of_transport:.4g} J/m) vs the baseline's {base.mean_speed:.3g} "
                         f"m/s at {base.mean_power:.4g} W ({base.cost_of_transport:.4g} J/m): "
                         f"{base.cost_of_transport / ev.cost_of_transport:.1f}x less energy per metre")
        else:
            # a ratio of thrusts per watt means nothing once the baseline pushes backwards (or not at all)
            gain = (f"{(ev.mean_thrust / ev.mean_power) / (base.mean_thrust / base.mean_power):.1f}x the thrust per "
                    "watt" if base.mean_thrust > 0 else "the baseline gives no forward thrust")
            lines.append(f"- `{p.name}`: mean thrust {float(ev.mean_force @ d):.4g} N at {ev.mean_power:.4g} W vs the "
                         f"baseline's {float(base.mean_force @ d):.4g} N at {base.mean_power:.4g} W: {gain}")
    lines += ["", END]
    return "\n".join(lines)


def _spliced(path: Path, section: str) -> str:
    """The text of ``path`` with its strokes section replaced (or appended), the rest of the file as it is."""
    text = path.read_text(encoding="utf-8") if path.exists() else ""
    if BEGIN in text and END in text:
        head, rest = text.split(BEGIN, 1)
        tail = rest.split(END, 1)[1]
        text = head + section + tail
    else:
        text = text.rstrip("\n") + ("\n\n" if text else "") + section + "\n"
    return text


def strokes_section(path: Path) -> str | None:
    """The strokes section of ``path`` (``bench solve`` keeps it when it rewrites ``bench_solve.md``)."""
    text = path.read_text(encoding="utf-8") if path.exists() else ""
    if BEGIN in text and END in text:
        return BEGIN + text.split(BEGIN, 1)[1].split(END, 1)[0] + END
    return None
