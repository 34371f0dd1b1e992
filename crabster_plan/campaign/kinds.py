"""The table of problem kinds a campaign runs: for each, its reader, its run into one output folder, and the key
figures read back from the folder's own JSON (so a verified and an UNVERIFIED case report the same way)."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from crabster_plan.plan.problem import load_problem
from crabster_plan.stroke.problem import load_stroke_problem


@dataclass(frozen=True)
class Kind:
    """``load(path)`` checks a problem file; ``run(path, out, plots, retime, warm)`` solves it into the folder
    ``out`` (atomically; raises the task's errors); ``figures(out)`` the key figures of a finished folder;
    ``metrics`` their names, with ``larger_is_better`` those to maximise (Pareto fronts)."""

    load: Callable[[str], object]
    run: Callable[..., None]
    figures: Callable[[Path], dict]
    metrics: tuple[str, ...]
    default_metrics: tuple[str, ...]
    larger_is_better: tuple[str, ...] = ()


def _num(v) -> float:
    return float(v) if isinstance(v, int | float) and v is not None else math.nan


# ---- plans ----------------------------------------------------------------------------------------------
def _run_plan(path: str, out: str, plots: bool, retime: bool, warm: str | None) -> None:
    from crabster_plan.plan.run import run_solve  # the planner's run (figures, retiming) only where it runs

    run_solve(path, out, plots=plots, retime=retime, progress=False, warm=warm)


def _plan_figures(out: Path) -> dict:
    meta = json.loads((out / "solution.json").read_text())
    v, s = meta["verification"], meta["solver"]
    return {"verified": bool(meta["verified"]), "objective": _num(s.get("objective")),
            "drag_energy_J": _num(v.get("drag_energy_J")), "electrical_energy_J": _num(v.get("electrical_energy_J")),
            "peak_torque_ratio": _num(v.get("worst_torque_ratio")),
            "min_clearance_m": _num(v.get("min_clearance_m")), "iterations": int(s.get("iterations", -1)),
            "solve_time_s": _num(s.get("solve_time_s")), "versions": meta.get("versions", {})}


# ---- strokes --------------------------------------------------------------------------------------------
def _run_stroke(path: str, out: str, plots: bool, retime: bool, warm: str | None) -> None:
    from crabster_plan.stroke.run import run_stroke

    run_stroke(path, out, plots=plots, retime=retime, baseline=False, progress=False)


def _stroke_figures(out: Path) -> dict:
    meta = json.loads((out / "stroke.json").read_text())
    e, s = meta["exact"], meta["solver"]
    return {"verified": bool(meta["verified"]), "objective": _num(s.get("objective")),
            "mean_thrust_N": _num(e.get("mean_thrust_N")),
            "mean_electrical_power_W": _num(e.get("mean_electrical_power_W")),
            "thrust_per_power_N_W": _num(e.get("thrust_per_power_N_W")),
            "mean_speed_m_s": _num(e.get("mean_speed_m_s")),
            "cost_of_transport_J_m": _num(e.get("cost_of_transport_J_m")),
            "peak_torque_ratio": _num(e.get("peak_torque_ratio")), "iterations": int(s.get("iterations", -1)),
            "solve_time_s": _num(s.get("solve_time_s")), "versions": meta.get("versions", {})}


KINDS: dict[str, Kind] = {
    "plan": Kind(load_problem, _run_plan, _plan_figures,
                 ("objective", "drag_energy_J", "electrical_energy_J", "peak_torque_ratio", "min_clearance_m",
                  "iterations", "solve_time_s"),
                 ("drag_energy_J", "electrical_energy_J", "peak_torque_ratio")),
    "stroke": Kind(load_stroke_problem, _run_stroke, _stroke_figures,
                   ("objective", "mean_thrust_N", "mean_electrical_power_W", "thrust_per_power_N_W", "mean_speed_m_s",
                    "cost_of_transport_J_m", "peak_torque_ratio", "iterations", "solve_time_s"),
                   ("mean_thrust_N", "mean_electrical_power_W", "thrust_per_power_N_W"),
                   larger_is_better=("mean_thrust_N", "thrust_per_power_N_W", "mean_speed_m_s")),
}
