"""The table of problem kinds a campaign runs: for each, its reader, its run into one output folder, and the key
figures read back from the folder's own files (JSON for plans, strokes and gaits, so that a verified and an
UNVERIFIED case report the same way; the CSV tables of the posture studies, a study counting as verified when
every optimisation in it converged)."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from crabster_plan.gait.problem import load_gait_problem
from crabster_plan.plan.problem import load_problem
from crabster_plan.posture import leg, stance_problem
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


def _json_figures(name: str, figures: dict[str, tuple[str, str]]) -> Callable[[Path], dict]:
    """The key figures of a folder's ``name`` JSON export: the solver's, and ``figures`` (metric -> (section,
    key); NaN where the export has no such section, e.g. a gait run without its baseline)."""

    def read(out: Path) -> dict:
        meta = json.loads((out / name).read_text())
        s = meta["solver"]
        fig = {"verified": bool(meta["verified"]), "objective": _num(s.get("objective")),
               "iterations": int(s.get("iterations", -1)), "solve_time_s": _num(s.get("solve_time_s")),
               "versions": meta.get("versions", {})}
        fig.update({m: _num((meta.get(sec) or {}).get(key)) for m, (sec, key) in figures.items()})
        return fig

    return read


_plan_figures = _json_figures("solution.json", {
    "drag_energy_J": ("verification", "drag_energy_J"),
    "electrical_energy_J": ("verification", "electrical_energy_J"),
    "peak_torque_ratio": ("verification", "worst_torque_ratio"),
    "min_clearance_m": ("verification", "min_clearance_m")})


# ---- strokes --------------------------------------------------------------------------------------------
def _run_stroke(path: str, out: str, plots: bool, retime: bool, warm: str | None) -> None:
    from crabster_plan.stroke.run import run_stroke

    run_stroke(path, out, plots=plots, retime=retime, baseline=False, progress=False)


_stroke_figures = _json_figures("stroke.json", {m: ("exact", m) for m in (
    "mean_thrust_N", "mean_electrical_power_W", "thrust_per_power_N_W", "mean_speed_m_s", "cost_of_transport_J_m",
    "peak_torque_ratio")})


# ---- gaits ----------------------------------------------------------------------------------------------
def _run_gait(path: str, out: str, plots: bool, retime: bool, warm: str | None) -> None:
    from crabster_plan.gait.run import run_gait

    # a gait has no retiming (its fine grid is the exact model's) and no warm start; the textbook tripod (one
    # evaluation, no solve) and the endurance bisection (several re-plans) run as the case's problem says: the
    # campaign keeps the base's endurance block only when its case_outputs ask for it (spec.expand)
    run_gait(path, out, plots=plots, baseline=True, endurance_study=True, progress=False)


_gait_figures = _json_figures("gait.json", {
    **{m: ("exact", m) for m in ("cost_of_transport_J_m", "mean_electrical_power_W", "mean_drag_power_W",
                                 "peak_torque_ratio", "peak_envelope_ratio", "peak_friction_usage",
                                 "min_tipover_margin_m", "mean_body_height_m")},
    "textbook_cost_of_transport_J_m": ("baseline", "cost_of_transport_J_m"),
    "cost_of_transport_saving": ("saving", "cost_of_transport_J_m"),
    "fastest_scale": ("fastest_cycle", "scale"),
    "strongest_head_current_m_s": ("endurance", "optimised_m_s")})


# ---- posture studies (their folders hold CSV tables) ----------------------------------------------------
def _run_posture(kind: str):
    def run(path: str, out: str, plots: bool, retime: bool, warm: str | None) -> None:
        # one process per case: the campaign's workers are the parallelism
        {"leg_postures": leg, "stance": stance_problem}[kind].run(path, out, workers=1, progress=False)

    return run


def _csv_rows(path: Path) -> list[dict]:
    import csv

    if not path.is_file():
        return []
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _float(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _unconverged(rows: list[dict]) -> int:
    fine = (None, "", "Solve_Succeeded", "Solved_To_Acceptable_Level")
    return sum(1 for r in rows if r.get("ipopt_status") not in fine)


def _study_status(figures: dict, unconverged: int) -> dict:
    # a study is verified when every optimisation in it converged (its nominal rows have no status)
    figures["verified"] = unconverged == 0
    figures["unconverged_runs"] = unconverged
    return figures


def _stance_figures(out: Path) -> dict:
    cases, endurance = _csv_rows(out / "cases.csv"), _csv_rows(out / "endurance.csv")
    opt = [r for r in cases if r["stance"].startswith("optimum")]
    tip = [_float(r["tipover_margin"]) for r in opt if r["objective"] == "tipover_margin"]
    fri = [_float(r["friction_usage"]) for r in opt if r["objective"] == "friction_usage"]
    nom = [_float(r["friction_usage"]) for r in cases if r["stance"] == "nominal"]
    return _study_status({
        "best_tipover_margin_m": max(tip) if tip else math.nan,
        "best_friction_usage": min(fri) if fri else math.nan,
        "nominal_friction_usage": max(nom) if nom else math.nan,
        "endured_current_m_s": min((_float(r["best_speed_m_s"]) for r in endurance), default=math.nan),
        "nominal_endured_current_m_s": min((_float(r["nominal_speed_m_s"]) for r in endurance), default=math.nan),
        "solve_time_s": math.nan, "iterations": -1, "objective": math.nan, "versions": {}},
        _unconverged(cases))


def _leg_posture_figures(out: Path) -> dict:
    rows = [r for r in _csv_rows(out / "searches.csv") if r.get("rank") == "1"]
    savings = [_float(r["saving"]) for r in rows]
    worst = [_float(r["value"]) for r in rows if r["quantity"] == "worst_drag"]
    drag = [_float(r["value"]) for r in rows if r["quantity"] == "drag_torque"]
    return _study_status({
        "least_drag_torque_N_m": min(drag) if drag else math.nan,
        "least_worst_drag_N_m": min(worst) if worst else math.nan,
        "mean_saving": sum(savings) / len(savings) if savings else math.nan,
        "solve_time_s": math.nan, "iterations": -1, "objective": math.nan, "versions": {}},
        _unconverged(_csv_rows(out / "searches.csv")))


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
    "gait": Kind(load_gait_problem, _run_gait, _gait_figures,
                 ("objective", "cost_of_transport_J_m", "mean_electrical_power_W", "mean_drag_power_W",
                  "peak_torque_ratio", "peak_envelope_ratio", "peak_friction_usage", "min_tipover_margin_m",
                  "mean_body_height_m", "textbook_cost_of_transport_J_m", "cost_of_transport_saving", "fastest_scale",
                  "strongest_head_current_m_s", "iterations", "solve_time_s"),
                 ("cost_of_transport_J_m", "peak_torque_ratio", "peak_friction_usage"),
                 larger_is_better=("min_tipover_margin_m", "cost_of_transport_saving", "fastest_scale",
                                   "strongest_head_current_m_s")),
    "stance": Kind(stance_problem.load_problem, _run_posture("stance"), _stance_figures,
                   ("best_tipover_margin_m", "best_friction_usage", "nominal_friction_usage", "endured_current_m_s",
                    "nominal_endured_current_m_s", "unconverged_runs"),
                   ("best_friction_usage", "best_tipover_margin_m", "endured_current_m_s"),
                   larger_is_better=("best_tipover_margin_m", "endured_current_m_s", "nominal_endured_current_m_s")),
    "leg_postures": Kind(leg.load_problem, _run_posture("leg_postures"), _leg_posture_figures,
                         ("least_drag_torque_N_m", "least_worst_drag_N_m", "mean_saving", "unconverged_runs"),
                         ("least_drag_torque_N_m", "least_worst_drag_N_m", "mean_saving"),
                         larger_is_better=("mean_saving",)),
}


def pareto_front(rows: list[dict], metrics: tuple[str, str], larger_is_better: tuple[str, ...]) -> list[dict]:
    """The rows not dominated in the two metrics (each minimised, or maximised when in ``larger_is_better``),
    sorted by the first."""
    sgn = [(-1.0 if m in larger_is_better else 1.0) for m in metrics]
    pts = [(r, sgn[0] * r[metrics[0]], sgn[1] * r[metrics[1]]) for r in rows
           if all(isinstance(r[m], float) and math.isfinite(r[m]) for m in metrics)]
    front = [r for r, a, b in pts
             if not any((a2 <= a and b2 <= b) and (a2 < a or b2 < b) for _, a2, b2 in pts)]
    return sorted(front, key=lambda r: sgn[0] * r[metrics[0]])
