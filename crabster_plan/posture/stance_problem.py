"""The whole robot standing in a current, from a YAML problem (``kind: stance``; issue 7).

The problem-file layer over :mod:`crabster_plan.posture.stance` (loads, foot forces, friction and tip-over margins)
and :mod:`crabster_plan.posture.stance_optimise` (multi-start IPOPT over all legs' postures, body attitude and height
with the foot forces as variables): it validates the file, optimises each named case against the nominal
stance, runs the current sweep, and writes CSV tables, PNG figures and ``summary.md``.

Problem file (every key validated, unknown keys rejected with a near-miss hint)::

    kind                 stance
    name, description    strings (description optional)
    robot                a robot file with a ``body`` block, relative to this file
    nominal              {height_m (default 1.0), reach_m (default 1.05)}: every foot ``reach_m`` out from its hip
                         on the seabed ``height_m`` below the body origin
                         (:func:`~crabster_plan.posture.stance.nominal_stance`)
    friction             foot-seabed friction coefficient mu (default 0.5)
    torque_margin        admissible |tau| / torque limit of the holding torques (default 1.0)
    min_normal_force_N   least normal force per foot (default 10 N)
    bounds               {height_m: [lo, hi], roll_deg: max |roll|, pitch_deg: max |pitch|, body_clearance_m}
    cases                list of {name, speed_m_s, from_deg, objective}: one optimisation each, reported in full
    sweep                {objective, speeds_m_s, from_deg: [bearings]}: the current sweep (optional)
    endurance            {from_deg: [bearings], max_speed_m_s (default 3), tolerance_m_s (default 0.01)}: the
                         strongest current the nominal and the optimised stance stand in, per bearing (optional)
    fluid                {profile: {kind, reference_height_m, exponent, roughness_m}}: the current's profile over
                         the seabed (optional; :class:`~crabster_plan.model.environment.CurrentProfile`); each case's
                         speed is the current at the reference height
    grids                list of {name, speed_m_s, from_deg, quantity, axes: one or two of {parameter, from, to,
                         step}}: the quantity over a grid of standing stances (no optimisation), ``parameter`` one
                         of height_m, reach_m, roll_deg, pitch_deg of the nominal stance (the others as ``nominal``)

``--workers N`` runs the study's independent parts in N processes forked from the command's (so they start with
its imports and model): the endurance bearings, the grids (those over the same stances as one part), the sweep's
bearings (each warm-started along its speeds) and the cases, the longest first. The numbers do not depend on N.

``from_deg`` is the bearing the current comes FROM in the body's horizontal plane: 0 = from ahead (the water
flows towards -x), 90 = from the left (+y), 180 = from behind. Objectives:
:data:`~crabster_plan.posture.stance_optimise.OBJECTIVES` (``tipover_margin`` is maximised, the others minimised).
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from crabster_plan.io.atomic import write_text_atomic
from crabster_plan.io.drawing import Drawing
from crabster_plan.io.errors import InputError
from crabster_plan.io.jobs import run_jobs
from crabster_plan.io.progress import ProgressBar
from crabster_plan.model.constants import DEG
from crabster_plan.model.environment import UNIFORM, CurrentProfile, bearing_from, current_from, parse_profile
from crabster_plan.model.robot import Robot
from crabster_plan.posture.common import (
    check_run_args,
    csv_text,
    fmt,
    numbers,
    phase,
    posture_folder,
    problem_header,
)
from crabster_plan.posture.stance import Stance, StanceConditions, StanceModel, evaluate_stance, nominal_stance
from crabster_plan.posture.stance_optimise import (
    OBJECTIVES,
    UNITS,
    StanceOptimisation,
    endurance,
    optimise_stance,
    stance_current_sweep,
)
from crabster_plan.posture.sweep import Sweep, SweepResult, read_axes


def _fmt(x: float | None, digits: int = 4) -> str:
    return fmt(x, digits)


@dataclass(frozen=True)
class Case:
    name: str
    speed: float  # [m/s]
    from_deg: float
    objective: str


@dataclass(frozen=True)
class SweepSpec:
    objective: str
    speeds: tuple[float, ...]
    from_deg: tuple[float, ...]


GRID_PARAMETERS = ("height_m", "reach_m", "roll_deg", "pitch_deg")


@dataclass(frozen=True)
class EnduranceSpec:
    from_deg: tuple[float, ...]
    max_speed: float  # [m/s]
    tolerance: float  # [m/s]


@dataclass(frozen=True)
class StanceProblem:
    name: str
    description: str
    file: str
    robot: Robot
    height: float
    reach: float
    conditions: StanceConditions  # its current is set per case
    height_bounds: tuple[float, float]
    attitude_bounds_deg: tuple[float, float]
    body_clearance: float
    cases: tuple[Case, ...]
    sweep: SweepSpec | None
    endurance: EnduranceSpec | None = None
    grids: tuple[Sweep, ...] = ()  # cases: ((speed [m/s], from_deg),); base: GRID_PARAMETERS of the nominal
    profile: CurrentProfile = CurrentProfile()  # the current over the seabed (fluid.profile)


def load_problem(path: str | Path) -> StanceProblem:
    """Read and validate a ``kind: stance`` file. Raises :class:`InputError` naming file, key and expectation."""
    path, node, name, description, robot = problem_header(path, "stance")
    if robot.body is None:
        raise node.error(f"{robot.file} has no body block; a stance needs the body's mass, buoyancy and drag",
                         "robot")
    if len(robot.legs) < 3:
        raise node.error(f"a stance needs at least 3 legs, {robot.file} has {len(robot.legs)}", "robot")
    height, reach = 1.0, 1.05
    if node.has("nominal"):
        nn = node.child("nominal", doc="the nominal stance")
        height = nn.number("height_m", height, positive=True, doc="body height above the seabed")
        reach = nn.number("reach_m", reach, positive=True, doc="horizontal distance of the feet from the hips")
        nn.finish()
    cond = StanceConditions(friction=node.number("friction", 0.5, positive=True, doc="friction coefficient "
                                                 "foot-seabed"),
                            torque_margin=node.number("torque_margin", 1.0, positive=True, doc="admissible "
                                                      "holding ratio |tau| / torque limit"),
                            min_normal_force=node.number("min_normal_force_N", 10.0, min=0.0,
                                                         doc="least normal force per foot (optimiser)"))
    hb, ab, clear = (0.6, 1.6), (15.0, 15.0), 0.1
    if node.has("bounds"):
        bn = node.child("bounds", doc="bounds of the stance optimiser")
        hb = bn.vector("height_m", 2, hb, positive=True, doc="[lower, upper] body height above the seabed")
        if hb[1] <= hb[0]:
            raise bn.error(f"expected [lower, upper] with lower < upper, got {list(hb)}", "height_m")
        ab = (bn.number("roll_deg", ab[0], min=0.0, max=45.0, doc="largest body roll"),
              bn.number("pitch_deg", ab[1], min=0.0, max=45.0, doc="largest body pitch"))
        clear = bn.number("body_clearance_m", clear, min=0.0, doc="least height of the body above the seabed")
        bn.finish()
    if not hb[0] <= height <= hb[1]:
        raise node.error(f"expected the nominal height within bounds.height_m {list(hb)}, got {height}",
                         "nominal.height_m")
    cases, names = [], []
    for cn in node.children("cases", min_len=0, doc="single currents, each optimised") if node.has("cases") else []:
        cname = cn.string("name", doc="the case's name (unique)")
        if cname in names:
            raise cn.error(f"case names must be unique, {cname!r} appears twice", "name")
        names.append(cname)
        cases.append(Case(cname, cn.number("speed_m_s", min=0.0, doc="current speed"),
                          cn.number("from_deg", doc="bearing the water comes from, body x-y plane: 0 from ahead, "
                                    "90 from the left"),
                          cn.string("objective", "tipover_margin", choices=OBJECTIVES, doc="what the stance "
                                    "optimiser improves")))
        cn.finish()
    sweep = None
    if node.has("sweep"):
        sn = node.child("sweep", doc="the best stance over a grid of current speeds and bearings")
        sweep = SweepSpec(sn.string("objective", choices=OBJECTIVES, doc="what the stance optimiser improves"),
                          numbers(sn, "speeds_m_s", 0.0, doc="current speeds"),
                          numbers(sn, "from_deg", doc="bearings the water comes from"))
        sn.finish()
    endurance = None
    if node.has("endurance"):
        en = node.child("endurance", doc="the strongest current the nominal and the best stance endure, by "
                        "bisection")
        endurance = EnduranceSpec(numbers(en, "from_deg", doc="bearings the water comes from"),
                                  en.number("max_speed_m_s", 3.0, positive=True, doc="highest speed tried"),
                                  en.number("tolerance_m_s", 0.01, positive=True, doc="bisection tolerance"))
        en.finish()
    grids = []
    for gn in node.children("grids", min_len=0, doc="maps of a quantity over stance parameters "
                            f"({', '.join(GRID_PARAMETERS)}) in one current") if node.has("grids") else []:
        gname = gn.string("name", doc="the grid's name (unique)")
        if gname in names or gname in [g.name for g in grids]:
            raise gn.error(f"names must be unique, {gname!r} appears twice", "name")
        axes = read_axes(gn, GRID_PARAMETERS, key="parameter", suffix="", scale=1.0)
        current = (gn.number("speed_m_s", min=0.0, doc="current speed"),
                   gn.number("from_deg", doc="bearing the water comes from"))
        grids.append(Sweep(gname, axes, (height, reach, 0.0, 0.0), gn.string("quantity", choices=OBJECTIVES,
                                                                              doc="the quantity mapped"),
                           (current,)))
        gn.finish()
    profile = CurrentProfile()
    fl = node.child("fluid", None, doc="the water (the currents are the cases')")
    if fl is not None:
        profile = parse_profile(fl.child("profile", None, doc="the current's profile over the seabed (default "
                                         "uniform)"))
        fl.finish()
    node.finish()
    if not cases and sweep is None and endurance is None and not grids:
        raise InputError(str(path), "cases", "at least one of cases, sweep, endurance or grids")
    return StanceProblem(name, description, str(path), robot, height, reach, cond, hb, ab, clear, tuple(cases),
                         sweep, endurance, tuple(grids), profile)


def describe(problem: StanceProblem) -> str:
    n = len(problem.sweep.speeds) * len(problem.sweep.from_deg) if problem.sweep else 0
    e = len(problem.endurance.from_deg) if problem.endurance else 0
    return (f"stance study {problem.name} ({problem.robot.name}, {len(problem.robot.legs)} legs): "
            f"{len(problem.cases)} cases, {n} sweep conditions, {e} endurance bearings, {len(problem.grids)} grids")


def solve_grid(problem: StanceProblem, spec: Sweep, model: StanceModel, nominal: Stance) -> SweepResult:
    """Evaluate ``spec.quantity`` at every grid stance (inverse kinematics from the nominal posture, exact model).
    ``value`` has the grid's shape (NaN where the feet cannot reach the seabed: counted in ``unreachable``)."""
    return solve_grids(problem, [spec], model, nominal)[0]


def solve_grids(problem: StanceProblem, specs: list[Sweep], model: StanceModel, nominal: Stance
                ) -> list[SweepResult]:
    """:func:`solve_grid` of each of ``specs``, the stance of a grid point found once for all the grids that have
    it (the inverse kinematics is most of a grid's time: the shipped study maps two quantities over one grid) and
    each stance evaluated once per current and kind of report. ``seconds``: the inverse kinematics a grid asked
    for first plus its evaluations."""
    stances: dict[tuple, Stance | None] = {}
    reports: dict[tuple, object] = {}
    out = []
    for spec in specs:
        t0 = time.perf_counter()
        speed, from_deg = spec.cases[0]
        c = replace(problem.conditions, current=tuple(current_from(speed, from_deg)))
        forces = spec.quantity == "holding_ratio"
        points = spec.points()  # rows: GRID_PARAMETERS
        values = np.full(points.shape[1], math.nan)
        unreachable = 0
        for k, point in enumerate(points.T):
            key = tuple(float(v) for v in point)
            if key not in stances:
                height, reach, roll_deg, pitch_deg = key
                try:
                    stances[key] = nominal_stance(model, height, reach, roll_deg * DEG, pitch_deg * DEG,
                                                  q_ref=nominal.q)
                except InputError:  # a foot cannot reach the seabed there: not a stance
                    stances[key] = None
            st = stances[key]
            if st is None:
                unreachable += 1
                continue
            rkey = (key, c, forces)
            if rkey not in reports:
                reports[rkey] = evaluate_stance(model, st, c, forces=forces)
            values[k] = reports[rkey].objective(spec.quantity)
        nom = evaluate_stance(model, nominal, c, forces=forces).objective(spec.quantity)
        out.append(SweepResult(spec.names, spec.grids, values.reshape(spec.shape), time.perf_counter() - t0,
                               sweep=spec, base=np.asarray(spec.base, float), index=tuple(ax.index for ax in spec.axes),
                               nominal_value=nom, unreachable=unreachable))
    return out


def grid_table(result: SweepResult) -> str:
    axes, grids = result.sweep.axes, result.grids
    if len(axes) == 1:
        rows = [[axes[0].name, result.sweep.quantity]]
        rows += [[f"{v:g}", _fmt(float(y), 10)] for v, y in zip(grids[0], result.value, strict=True)]
        return csv_text(rows)
    rows = [[f"{axes[0].name} \\ {axes[1].name}", *[f"{v:g}" for v in grids[1]]]]
    for v, line in zip(grids[0], result.value, strict=True):
        rows.append([f"{v:g}", *[_fmt(float(y), 10) for y in line]])
    return csv_text(rows)


# --------------------------------------------------------------------------------------------------------
# running
# --------------------------------------------------------------------------------------------------------
@dataclass
class CaseResult:
    case: Case
    conditions: StanceConditions
    nominal: object  # StanceReport
    optimisation: StanceOptimisation

    @property
    def best(self):
        return self.optimisation.optima[0] if self.optimisation.optima else None


def _options(problem: StanceProblem) -> dict:
    return {"height_bounds": problem.height_bounds, "attitude_bounds_deg": problem.attitude_bounds_deg,
            "body_clearance": problem.body_clearance}


REPORT_COLUMNS = ("drag_force_N", "overturning_moment_N_m", "friction_usage", "tipover_margin_m",
                  "holding_ratio", "worst_joint", "height_m", "roll_deg", "pitch_deg")


def _report_values(r) -> list[str]:
    s = r.stance
    return [_fmt(r.drag_force, 8), _fmt(r.overturning_moment, 8), _fmt(r.friction_usage, 8),
            _fmt(r.tipover_margin, 8), _fmt(r.worst_ratio, 8), r.worst_joint, f"{s.height:.6f}",
            f"{s.roll / DEG:.4f}", f"{s.pitch / DEG:.4f}"]


def _joint_columns(model: StanceModel) -> list[str]:
    return [f"{leg}.{j}_deg" for leg, m in zip(model.leg_names, model.legs, strict=True) for j in m.leg.joint_names]


def cases_table(model: StanceModel, results: list[CaseResult]) -> str:
    """Per case, the nominal stance and every distinct local optimum (rank 1 = best)."""
    rows = [["case", "speed_m_s", "from_deg", "objective", "stance", "value", "ipopt_status", "seed_hits",
             *REPORT_COLUMNS, *_joint_columns(model)]]
    for r in results:
        c = r.case
        rows.append([c.name, f"{c.speed:g}", f"{c.from_deg:g}", c.objective, "nominal",
                     _fmt(r.nominal.objective(c.objective), 8), "", "", *_report_values(r.nominal),
                     *[f"{v / DEG:.3f}" for v in r.nominal.stance.q]])
        for k, o in enumerate(r.optimisation.optima, start=1):
            rows.append([c.name, f"{c.speed:g}", f"{c.from_deg:g}", c.objective, f"optimum {k}", _fmt(o.value, 8),
                         o.status, o.hits, *_report_values(o.report), *[f"{v / DEG:.3f}" for v in o.stance.q]])
    return csv_text(rows)


def foot_forces_table(model: StanceModel, results: list[CaseResult]) -> str:
    rows = [["case", "stance", "leg", "foot_x_m", "foot_y_m", "foot_z_m", "f_x_N", "f_y_N", "f_z_N",
             "tangential_over_mu_normal"]]
    for r in results:
        mu = r.conditions.friction
        for label, rep in (("nominal", r.nominal), ("best", r.best.report if r.best else None)):
            if rep is None:
                continue
            for i, leg in enumerate(model.leg_names):
                f = rep.foot_forces[:, i]
                ratio = rep.foot_tangential[i] / (mu * f[2]) if f[2] > 0 else math.inf
                rows.append([r.case.name, label, leg, *[f"{v:.6f}" for v in rep.feet[:, i]],
                             *[f"{v:.4f}" for v in f], _fmt(ratio, 6)])
    return csv_text(rows)


def sweep_table(model: StanceModel, spec: SweepSpec, rows) -> str:
    out = [["speed_m_s", "from_deg", "objective", "nominal_value", "best_value", "gain", "saving",
            "nominal_friction_usage", "best_friction_usage", "nominal_tipover_margin_m", "best_tipover_margin_m",
            "runs", "seconds", "height_m", "roll_deg", "pitch_deg"]]
    for r in rows:
        b = r.best.report if r.best else None
        out.append([f"{r.speed:g}", f"{bearing_from(r.direction_deg):g}", spec.objective, _fmt(r.nominal_value, 8),
                    _fmt(r.value, 8), _fmt(r.gain, 8), _fmt(r.saving, 6), _fmt(r.nominal.friction_usage, 6),
                    _fmt(b.friction_usage if b else math.nan, 6), _fmt(r.nominal.tipover_margin, 6),
                    _fmt(b.tipover_margin if b else math.nan, 6), len(r.runs), f"{r.seconds:.3f}",
                    f"{b.stance.height:.4f}" if b else "", f"{b.stance.roll / DEG:.3f}" if b else "",
                    f"{b.stance.pitch / DEG:.3f}" if b else ""])
    return csv_text(out)


def endurance_table(model: StanceModel, endurances) -> str:
    rows = [["from_deg", "nominal_speed_m_s", "nominal_limit", "best_speed_m_s", "gives_way_first", "slack_sliding",
             "slack_lifting_a_foot", "slack_torque", "binding", "optimiser_runs", "seconds", "height_m", "roll_deg",
             "pitch_deg", *_joint_columns(model)]]
    for e in endurances:
        b = e.best.report.stance if e.best else None
        stance = ([f"{b.height:.4f}", f"{b.roll / DEG:.3f}", f"{b.pitch / DEG:.3f}", *[f"{v / DEG:.3f}" for v in b.q]]
                  if b else [""] * (3 + model.n))
        rows.append([f"{bearing_from(e.direction_deg):g}", f"{e.nominal_speed:.6f}", e.nominal_limit,
                     f"{e.best_speed:.6f}", e.limit,
                     *[f"{e.slack.get(k, math.nan):.6f}" for k in ("sliding", "lifting a foot", "torque")],
                     "; ".join(e.binding), e.solves, f"{e.seconds:.2f}", *stance])
    return csv_text(rows)


def summary_markdown(problem: StanceProblem, model: StanceModel, results: list[CaseResult], sweep_rows,
                     sweep_seconds: float, files: list[str], seconds: float, endurances=(),
                     endurance_seconds: float = 0.0, workers: int = 1, grids=()) -> str:
    c = problem.conditions
    lines = [f"# {problem.name}: the whole {problem.robot.name} standing in a current", "",
             problem.description.strip(), "",
             f"Friction coefficient {c.friction:g}; holding torques within {c.torque_margin:g} of the actuator "
             f"limits; at least {c.min_normal_force:g} N on every foot; body height {problem.height_bounds[0]:g}-"
             f"{problem.height_bounds[1]:g} m, |roll| <= {problem.attitude_bounds_deg[0]:g} deg, |pitch| <= "
             f"{problem.attitude_bounds_deg[1]:g} deg, the body's bottom {problem.body_clearance:g} m above the "
             f"seabed. Nominal stance: feet {problem.reach:g} m out from the hips, body origin "
             f"{problem.height:g} m above the seabed, level.", "",
             "Friction usage = |horizontal reaction| / (mu x normal reaction) (the robot slides at 1); tip-over "
             "margin = distance [m] from the centre of pressure to the nearest edge of the support polygon "
             "(it tips at 0); holding ratio = worst |tau| / torque limit over all joints with the feet loaded.",
             ""]
    if results:
        lines += ["## Cases", "", "| case | current | objective | stance | drag force [N] | overturning [N m] | "
                  "friction usage | tip-over margin [m] | holding ratio | height [m] | roll, pitch [deg] |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in results:
            cur = f"{r.case.speed:g} m/s from {r.case.from_deg:g}°"
            for label, rep in (("nominal", r.nominal), ("best", r.best.report if r.best else None)):
                if rep is None:
                    lines.append(f"| {r.case.name} | {cur} | {r.case.objective} | best | no run converged "
                                 f"({', '.join(sorted({x['status'] for x in r.optimisation.runs}))}) |||||||")
                    continue
                s = rep.stance
                lines.append(f"| {r.case.name} | {cur} | {r.case.objective} | {label} | {_fmt(rep.drag_force)} | "
                             f"{_fmt(rep.overturning_moment)} | {_fmt(rep.friction_usage, 3)} | "
                             f"{_fmt(rep.tipover_margin, 3)} | {_fmt(rep.worst_ratio, 3)} | {s.height:.3f} | "
                             f"{s.roll / DEG:.1f}, {s.pitch / DEG:.1f} |")
        lines.append("")
        for r in results:
            o = r.optimisation
            ok = sum(1 for x in o.runs if x["success"] and x["feasible"])
            its = [x.get("iterations") for x in o.runs if x.get("iterations") is not None]
            lines.append(f"- {r.case.name}: {len(o.runs)} IPOPT starts, {ok} feasible, {len(o.optima)} distinct "
                         f"local optima, {o.seconds:.2f} s" + (f", median {int(np.median(its))} iterations" if its
                                                               else ""))
        lines.append("")
    if sweep_rows:
        spec = problem.sweep
        unit = UNITS[spec.objective]
        lines += [f"## Current sweep: {spec.objective}", "",
                  f"{len(sweep_rows)} conditions with optimisation in {sweep_seconds:.1f} s of compute (summed over "
                  "the conditions; per bearing the speeds run in order, each warm-started from the previous "
                  "speed's best and from the nominal stance).", "",
                  f"| speed [m/s] | from [deg] | nominal [{unit}] | best [{unit}] | saving | friction usage "
                  "nominal -> best | tip-over margin [m] nominal -> best | height, roll, pitch |",
                  "|---|---|---|---|---|---|---|---|"]
        for r in sweep_rows:
            b = r.best.report if r.best else None
            lines.append(f"| {r.speed:g} | {bearing_from(r.direction_deg):g} | {_fmt(r.nominal_value)} | "
                         f"{_fmt(r.value)} | {_fmt(100 * r.saving, 3)} % | {_fmt(r.nominal.friction_usage, 3)} -> "
                         f"{_fmt(b.friction_usage if b else math.nan, 3)} | {_fmt(r.nominal.tipover_margin, 3)} -> "
                         f"{_fmt(b.tipover_margin if b else math.nan, 3)} | " +
                         (f"{b.stance.height:.2f} m, {b.stance.roll / DEG:.1f}°, {b.stance.pitch / DEG:.1f}° |"
                          if b else "- |"))
        lines.append("")
    if grids:
        lines += ["## Grids of standing stances", "",
                  "The nominal stance's parameters varied, the feet put on the seabed by inverse kinematics, no "
                  "optimisation.", "",
                  "| grid | current | quantity | points | best | at | nominal | unreachable | time |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for g in grids:
            v = g.value
            spec = g.sweep
            speed, from_deg = spec.cases[0]
            sign = -1.0 if spec.quantity == "tipover_margin" else 1.0
            finite = np.isfinite(v)
            if finite.any():
                k = np.unravel_index(np.nanargmin(sign * v), v.shape)
                at = ", ".join(f"{ax.name} {g.grids[d][k[d]]:g}" for d, ax in enumerate(spec.axes))
                best = _fmt(float(v[k]))
            else:
                at, best = "-", "nan"
            lines.append(f"| {spec.name} | {speed:g} m/s from {from_deg:g}° | {spec.quantity} | "
                         f"{v.size} | {best} | {at} | {_fmt(g.nominal_value)} | {g.unreachable} | {g.seconds:.1f} s |")
        lines.append("")
    if endurances:
        e0 = problem.endurance
        lines += ["## The strongest current it stands in", "",
                  f"Bisection on the current speed to {e0.tolerance:g} m/s (up to {e0.max_speed:g} m/s) per bearing: "
                  "the nominal stance holds while a foot-force distribution exists inside the friction cones "
                  "and the torque limits; the optimised stance (least friction usage, all the optimiser's "
                  f"constraints) is re-solved at every speed. {endurance_seconds:.1f} s of compute.", "",
                  "| from [deg] | nominal holds to [m/s] | beyond it | optimised holds to [m/s] | gain | gives way "
                  "first | slack at the limit (sliding, lifting a foot, torque) | stance at the limit |",
                  "|---|---|---|---|---|---|---|---|"]
        for e in endurances:
            b = e.best.report.stance if e.best else None
            sl = ", ".join(f"{v:.3f}" for v in e.slack.values()) if e.slack else "-"
            gain = f"{e.best_speed / e.nominal_speed:.2f} x" if e.nominal_speed > 0 else "-"
            lines.append(f"| {bearing_from(e.direction_deg):g} | {e.nominal_speed:.3f} | {e.nominal_limit} | "
                         f"{e.best_speed:.3f} | {gain} | {e.limit} | {sl} | " +
                         (f"{b.height:.2f} m, roll {b.roll / DEG:.1f}°, pitch {b.pitch / DEG:.1f}° |" if b else "- |"))
        lines.append("")
    lines += ["## Run", "", f"Everything in {seconds:.1f} s wall-clock on this shared machine with {workers} "
              "worker(s).", "",
              "Files: " + ", ".join(f"`{f}`" for f in files), ""]
    return "\n".join(lines)


@dataclass(frozen=True)
class StanceRunReport:
    problem: StanceProblem
    cases: tuple[CaseResult, ...]
    sweep: tuple
    files: tuple[Path, ...]
    seconds: float
    sweep_seconds: float
    endurance: tuple = ()
    grids: tuple = ()


_MODELS: dict[tuple, StanceModel] = {}


def stance_model(robot: Robot, profile: CurrentProfile = UNIFORM) -> StanceModel:
    """The robot's :class:`StanceModel` in a current ``profile``, built once per process (with it the NLPs it
    caches): the jobs that run in one process share it."""
    if (robot, profile) not in _MODELS:
        _MODELS[robot, profile] = StanceModel(robot, profile=profile)
    return _MODELS[robot, profile]


def stance_job(problem: StanceProblem, kind: str, key: float, model: StanceModel | None = None,
               nominal: Stance | None = None):
    """One independent part of a study, runnable in any process: a bearing of the sweep (its speeds in order,
    each warm-started from the previous) or of the endurance study (``kind`` "sweep", "endurance", ``key`` the
    bearing from_deg [deg]), one case (``kind`` "case", ``key`` its index), or grids that have the same stances
    (``kind`` "grid", ``key`` a tuple of their indices; a list of :class:`SweepResult`, :func:`solve_grids`)."""
    model = stance_model(problem.robot, problem.profile) if model is None else model
    nominal = nominal_stance(model, problem.height, problem.reach) if nominal is None else nominal
    if kind == "case":
        case = problem.cases[int(key)]
        c = replace(problem.conditions, current=tuple(current_from(case.speed, case.from_deg)))
        return CaseResult(case, c, evaluate_stance(model, nominal, c),
                          optimise_stance(model, c, case.objective, **_options(problem)))
    if kind == "grid":
        return solve_grids(problem, [problem.grids[int(k)] for k in key], model, nominal)
    if kind == "sweep":
        return stance_current_sweep(model, problem.sweep.speeds, [key + 180.0], nominal,
                                    problem.sweep.objective, conditions=problem.conditions, **_options(problem))
    e = problem.endurance
    return endurance(model, key + 180.0, nominal, conditions=problem.conditions, max_speed=e.max_speed,
                     tolerance=e.tolerance, **_options(problem))


def _grid_groups(grids) -> list[tuple[int, ...]]:
    """The grids' indices, those with the same stances (the same points) together, in the file's order."""
    groups: dict[bytes, list[int]] = {}
    for k, spec in enumerate(grids):
        groups.setdefault(spec.points().tobytes(), []).append(k)
    return [tuple(g) for g in groups.values()]


def _draw_figures(figures: list[tuple[Path, str, tuple]]) -> None:
    """Draw ``(path, function name in posture.plots, arguments)`` figures (in a child of :class:`Drawing`)."""
    # matplotlib (an optional heavy dependency) is imported only where the figures are drawn
    from crabster_plan.posture import plots as posture_plots

    for path, fn, args in figures:
        getattr(posture_plots, fn)(path, *args)


def run(problem_path: str | Path, output_dir: str | Path, workers: int = 1, progress: bool = True
        ) -> StanceRunReport:
    """Run a ``kind: stance`` problem; write ``cases.csv``, ``foot_forces.csv``, ``stance_<case>.png``,
    ``sweep.csv``, ``sweep.png``, ``endurance.csv``, ``endurance.png`` and ``summary.md`` to ``output_dir``
    (atomically). ``workers > 1`` runs the sweep's and the endurance study's bearings in that many processes
    (:func:`~crabster_plan.io.jobs.run_jobs`); the numbers do not depend on it."""
    out = check_run_args(workers, output_dir)
    folder = posture_folder(out)
    problem = load_problem(problem_path)
    t0 = time.perf_counter()
    model = stance_model(problem.robot, problem.profile)
    nominal_stance(model, problem.height, problem.reach)  # unreachable: an input error before any work starts
    # every part is independent: the longest first (the endurance bisections, then the grids, whose inverse
    # kinematics is a second per hundred stances), so that the processes finish together
    jobs = [("endurance", d) for d in (problem.endurance.from_deg if problem.endurance else ())]
    jobs += [("grid", g) for g in _grid_groups(problem.grids)]
    jobs += [("sweep", d) for d in (problem.sweep.from_deg if problem.sweep else ())]
    jobs += [("case", k) for k in range(len(problem.cases))]
    total = len(jobs)

    def label(kind: str, d) -> str:
        if kind == "case":
            return f"case {problem.cases[d].name}"
        if kind == "grid":
            return f"grid{'s' if len(d) > 1 else ''} {', '.join(problem.grids[k].name for k in d)}"
        return f"{kind} from {d:g}°"

    phase(f"postures: {total} parts of the stance study in {min(workers, total)} process(es)", progress)
    with ProgressBar(total, "postures", "part", progress) as bar:
        # forked workers: this process has only read the problem and built the model (no threads of ours)
        values = run_jobs(stance_job, [(problem, *job) for job in jobs], workers,
                          lambda _k, i, _value: bar.update(label(*jobs[i])), fork=True)
    done = dict(zip(jobs, values, strict=True))
    results = [done[("case", k)] for k in range(len(problem.cases))]
    by_grid = {k: r for kind, key in jobs if kind == "grid" for k, r in zip(key, done[kind, key], strict=True)}
    grids = [by_grid[k] for k in range(len(problem.grids))]
    rows = []
    if problem.sweep is not None:  # speed-major, bearings in the file's order, whatever ran first
        by_bearing = {d: done[("sweep", d)] for d in problem.sweep.from_deg}
        rows = [by_bearing[d][i] for i in range(len(problem.sweep.speeds)) for d in problem.sweep.from_deg]
    # compute time summed over the conditions (in whichever process they ran): comparable for any --workers
    sweep_seconds = sum(r.seconds for r in rows)
    endurances = [done[("endurance", d)] for d in problem.endurance.from_deg] if problem.endurance else []
    seconds = time.perf_counter() - t0

    phase("postures: writing the tables and figures", progress)
    with folder as tmp, Drawing() as draw:
        # the files in the order summary.md lists them; the figures are drawn after the tables are written
        files: list[Path] = []
        drawn: list[tuple[Path, str, tuple]] = []

        def table(name: str, text: str) -> None:
            files.append(write_text_atomic(tmp / name, text))

        def figure(name: str, fn: str, *args) -> None:
            files.append(tmp / name)
            drawn.append((tmp / name, fn, args))

        if results:
            table("cases.csv", cases_table(model, results))
            table("foot_forces.csv", foot_forces_table(model, results))
            for r in results:
                figure(f"stance_{r.case.name}.png", "plot_stance", model, r)
        if rows:
            table("sweep.csv", sweep_table(model, problem.sweep, rows))
            figure("sweep.png", "plot_stance_sweep", problem, rows)
        for g in grids:
            table(f"{g.sweep.name}.csv", grid_table(g))
            figure(f"{g.sweep.name}.png", "plot_stance_grid", problem, g)
        if endurances:
            table("endurance.csv", endurance_table(model, endurances))
            figure("endurance.png", "plot_endurance", problem, endurances)
        if drawn:
            # matplotlib imported once, inherited by the two children that draw while summary.md is written
            draw.preload("crabster_plan.posture.plots")
            for k in range(2):
                draw.submit(f"the stance figures ({k + 1}/2)", _draw_figures, drawn[k::2])
        names = [f.name for f in files] + ["summary.md"]
        files.append(write_text_atomic(tmp / "summary.md", summary_markdown(problem, model, results, rows,
                                                                             sweep_seconds, names, seconds,
                                                                             endurances,
                                                                             sum(e.seconds for e in endurances),
                                                                             workers, grids)))
    files = [out / f.name for f in files]
    if progress:
        print(f"postures: wrote {len(files)} files to {out}", file=sys.stderr, flush=True)
    return StanceRunReport(problem, tuple(results), tuple(rows), tuple(files), seconds, sweep_seconds,
                           tuple(endurances), tuple(grids))
