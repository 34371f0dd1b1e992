"""Drag-optimal postures of one leg from a YAML problem: searches, 1-D and 2-D sweeps, current sweeps (issue 7).

The problem-file layer over :mod:`crabster_plan.posture.search` (which holds the quantities, the batched
sweeps and the multi-start IPOPT): it validates a ``kind: leg_postures`` file, runs its jobs (optionally in
several processes), and writes CSV tables, PNG figures and ``summary.md``. The paper's own SCARA study, with
its claim checks, is the separate ``kind: postures`` (:mod:`crabster_plan.posture.scara`); a whole robot standing
in a current is ``kind: stance`` (:mod:`crabster_plan.posture.stance_problem`).

=============  ===============================================================================================
symbol         meaning
=============  ===============================================================================================
``q``          joint positions [rad] (YAML and outputs: degrees), the leg's DH convention (MODEL.md §1)
``qd``         a velocity case's joint velocity [rad/s]; ``drag_torque`` is ``|D(q, qd)|`` [N m], eq. (20)
``flow``       water velocity relative to the body, body frame [m/s]; a current case's ``from_deg`` is the
               bearing the water comes from in the body's x-y plane: 0 = from ahead (flowing towards -x),
               90 = from the left (+y), as in the stance study
``saving``     ``1 - best / nominal``: what the best posture saves against the nominal one
=============  ===============================================================================================

Problem file (every key validated, unknown keys rejected with a near-miss hint)::

    kind              leg_postures
    name, description strings (description optional)
    robot, leg        robot file relative to this file; the leg's name (optional for a one-leg robot)
    model             {quadrature: {method, n}} (default exact/10)
    nominal_deg       {joint: angle}: the nominal standing posture (others 0) the savings are measured against
    foot              {height: nominal | <z_m number>, kind: equal | min}: the foot-height constraint of
                      searches and current sweeps (default: none). ``nominal`` = the nominal posture's foot
    velocities        list of {name, label, qd_rad_s: {joint: value}}; or ``unit_each: true`` under
                      ``velocity_cases`` for unit velocity of each joint in turn
    searches          list of {name, quantity, velocities: [names] (drag_torque), seeds: {samples, best,
                      random}, foot: true | false (default true: use the problem's foot), fixed_deg}
    sweeps            list of {name, quantity, velocity (drag_torque), axes: one or two of {joint, from_deg,
                      to_deg, step_deg}, posture_deg (default: nominal)}: a curve or a heat map
    currents          list of {name, quantity, speeds_m_s, from_deg: [bearings], foot: true | false}

Quantities: those of :data:`crabster_plan.posture.search.QUANTITIES`.
"""

from __future__ import annotations

import csv
import io
import math
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from crabster_plan.io.atomic import write_text_atomic
from crabster_plan.io.errors import InputError
from crabster_plan.io.jobs import run_jobs
from crabster_plan.io.progress import ProgressBar
from crabster_plan.io.schema import Node, check_number
from crabster_plan.model.constants import DEG, GRAVITY
from crabster_plan.model.environment import bearing_from
from crabster_plan.model.hydrodynamics import QUADRATURES, RECOMMENDED, Quadrature
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.robot import Robot
from crabster_plan.posture import search as ps
from crabster_plan.posture.common import (
    check_run_args,
    csv_text,
    fmt,
    leg_model,
    numbers,
    phase,
    posture_folder,
    problem_header,
    problem_leg,
)
from crabster_plan.posture.search import UNITS
from crabster_plan.posture.sweep import NAME, Sweep, SweepResult, VelocityCase, read_axes, read_velocity_case

VELOCITY_QUANTITIES = ("drag_torque",)
ZERO = 1e-9  # a nominal value below this is zero (e.g. a roll joint turning a segment about its own axis)
FLOW_QUANTITIES = ("holding_torque", "holding_ratio", "current_force", "current_moment")


# --------------------------------------------------------------------------------------------------------
# the problem
# --------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Search:
    """Multi-start optimisation of ``quantity``; one per velocity case for ``drag_torque``."""

    name: str
    quantity: str
    velocities: tuple[str, ...]
    samples: int
    best: int
    random: int
    use_foot: bool
    fixed: tuple[tuple[str, float], ...]  # (joint, rad)
    flow: tuple[float, float, float]


@dataclass(frozen=True)
class Currents:
    name: str
    quantity: str
    speeds: tuple[float, ...]  # [m/s]
    from_deg: tuple[float, ...]  # bearings the current comes from
    use_foot: bool


@dataclass(frozen=True)
class LegPostureProblem:
    """A validated ``kind: leg_postures`` file. Angles [rad]; ``foot`` is resolved to a height [m]."""

    name: str
    description: str
    file: str
    robot: Robot
    leg: str
    quadrature: Quadrature
    nominal: tuple[float, ...]
    foot: ps.FootConstraint | None
    velocities: tuple[VelocityCase, ...]
    searches: tuple[Search, ...]
    sweeps: tuple[Sweep, ...]
    currents: tuple[Currents, ...]

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.robot.leg(self.leg).joint_names

    def velocity(self, name: str) -> VelocityCase:
        return next(v for v in self.velocities if v.name == name)

    def model(self) -> LegModel:
        return leg_model(self.robot, self.leg, self.quadrature)


def _angles(node: Node, key: str, joints: tuple[str, ...], base: tuple[float, ...] | None = None,
            scale: float = DEG, doc: str = "") -> tuple[float, ...]:
    """``{joint: value}`` -> one value per joint times ``scale`` (degrees to radians by default); joints not
    named keep ``base`` (or 0). ``doc``: the block's meaning, for the problem-file reference."""
    q = list(base) if base is not None else [0.0] * len(joints)
    if not node.has(key):
        return tuple(q)
    sub = node.child(key, doc=doc)
    for jn in list(sub.data):
        if jn not in joints:
            raise sub.error(f"no joint {jn!r} in this leg; the joints are {', '.join(joints)}", str(jn))
        q[joints.index(jn)] = sub.number(jn, name="<joint name>", unit="deg", doc="the joint's angle") * scale
    sub.finish()
    return tuple(q)


def _name(node: Node, taken: list[str]) -> str:
    name = node.string("name", doc="its name (output files; letters, digits, _ or -; unique)")
    if not NAME.match(name):
        raise node.error("expected letters, digits, '_' or '-'", "name")
    if name in taken:
        raise node.error(f"names must be unique, {name!r} appears twice", "name")
    taken.append(name)
    return name


def _velocity_refs(node: Node, key: str, velocities: dict[str, VelocityCase], many: bool):
    if many:
        if not node.has(key):
            return tuple(velocities)
        raw = node.raw(key, form="list of velocity case names", default_doc="all cases",
                       doc="the velocity cases (drag_torque)")
        if not isinstance(raw, list) or not raw:
            raise node.error("expected a non-empty list of velocity names", key)
        names = raw
    else:
        names = [node.string(key, form="a velocity case's name", doc="the velocity case (drag_torque)")]
    for i, v in enumerate(names):
        if v not in velocities:
            where = f"{key}[{i}]" if many else key
            raise node.error(f"no velocity case {v!r}; the cases are {', '.join(velocities) or 'none'}", where)
    return tuple(names) if many else names[0]


def load_problem(path: str | Path) -> LegPostureProblem:
    """Read and validate a ``kind: leg_postures`` file. Raises :class:`InputError` (file, key, expectation)."""
    path, node, name, description, robot = problem_header(path, "leg_postures")
    leg = problem_leg(node, robot)
    leg_obj = robot.leg(leg)
    joints = leg_obj.joint_names
    quadrature = RECOMMENDED
    if node.has("model"):
        mn = node.child("model", doc="the fluid model's numerics")
        if mn.has("quadrature"):
            qn = mn.child("quadrature", doc="strip quadrature (default exact, 10)")
            quadrature = Quadrature(qn.string("method", choices=QUADRATURES, doc="quadrature along each segment"),
                                    qn.integer("n", 10, min=1, doc="points (strips) per segment"))
            qn.finish()
        mn.finish()
    nominal = _angles(node, "nominal_deg", joints, doc="the nominal standing posture (joints not named: 0) the "
                      "savings are measured against")
    model = leg_model(robot, leg, quadrature)
    lo, hi = leg_obj.position_limits()
    for i, (a, lb, ub) in enumerate(zip(nominal, lo, hi, strict=True)):
        if not lb - 1e-12 <= a <= ub + 1e-12:
            raise node.error(f"{joints[i]} = {a / DEG:g} deg is outside its limits [{lb / DEG:g}, {ub / DEG:g}]",
                             f"nominal_deg.{joints[i]}")
    foot = None
    if node.has("foot"):
        fn = node.child("foot", doc="the foot-height constraint of searches and current sweeps (default none)")
        kind = fn.string("kind", "equal", choices=("equal", "min"), doc="foot height equal to, or at least, height")
        raw = fn.raw("height", form="nominal or a number", unit="m", doc="foot height, body frame z; nominal: the "
                     "nominal posture's")
        height = float(ps.foot_height(model, np.array(nominal))[0]) if raw == "nominal" else \
            check_number(raw, fn.file, fn.key_path("height"))
        fn.finish()
        foot = ps.FootConstraint(height, kind)

    velocities: dict[str, VelocityCase] = {}
    taken: list[str] = []
    if node.has("velocity_cases"):
        vc = node.child("velocity_cases", doc="generated velocity cases")
        if vc.boolean("unit_each", False, doc="unit velocity of each joint in turn (cases unit_<joint>)"):
            for i, j in enumerate(joints):
                qd = [0.0] * len(joints)
                qd[i] = 1.0
                velocities[f"unit_{j}"] = VelocityCase(f"unit_{j}", f"unit velocity of {j}", tuple(qd))
                taken.append(f"unit_{j}")
        vc.finish()
    for vn in node.children("velocities", min_len=0, doc="joint-velocity cases") if node.has("velocities") else []:
        case = read_velocity_case(vn, leg_obj, taken)
        velocities[case.name] = case

    flow = tuple(robot.fluid.current)
    searches, sweeps, currents = [], [], []
    names: list[str] = []
    for sn in node.children("searches", min_len=0, doc="searches for the best posture (multi-start IPOPT)"
                            ) if node.has("searches") else []:
        sname = _name(sn, names)
        quantity = sn.string("quantity", choices=ps.QUANTITIES, doc="the quantity minimised")
        vels = _velocity_refs(sn, "velocities", velocities, True) if quantity in VELOCITY_QUANTITIES else ()
        if quantity in VELOCITY_QUANTITIES and not vels:
            raise sn.error("drag_torque needs velocity cases (velocities or velocity_cases)", "velocities")
        seeds = sn.child("seeds", None, doc="the starting points of the search")
        samples, best, rand = 4096, 4, 4
        if seeds is not None:
            samples = seeds.integer("samples", samples, min=0, doc="postures sampled to pick the best starts from")
            best = seeds.integer("best", best, min=0, doc="starts from the best samples")
            rand = seeds.integer("random", rand, min=0, doc="starts from random postures")
            seeds.finish()
        fixed = _angles(sn, "fixed_deg", joints, tuple([math.nan] * len(joints)), doc="joints held at an angle")
        use_foot = sn.boolean("foot", True, doc="apply the problem's foot constraint")
        sflow = sn.vector("flow_m_s", 3, flow, default_doc="the robot file's current",
                          doc="water velocity relative to the body, body frame")
        sn.finish()
        if best + rand == 0:
            raise sn.error("expected at least one seed besides the nominal posture (best or random > 0)", "seeds")
        searches.append(Search(sname, quantity, vels, samples, best, rand, use_foot and foot is not None,
                               tuple((joints[i], v) for i, v in enumerate(fixed) if not math.isnan(v)), sflow))
    for mn in node.children("sweeps", min_len=0, doc="curves (1 axis) and heat maps (2 axes)"
                            ) if node.has("sweeps") else []:
        mname = _name(mn, names)
        quantity = mn.string("quantity", choices=ps.QUANTITIES, doc="the quantity swept")
        vel = _velocity_refs(mn, "velocity", velocities, False) if quantity in VELOCITY_QUANTITIES else None
        axes = read_axes(mn, joints)
        posture = _angles(mn, "posture_deg", joints, nominal, doc="the joints not swept (default: nominal)")
        mflow = mn.vector("flow_m_s", 3, flow, default_doc="the robot file's current",
                          doc="water velocity relative to the body, body frame")
        mn.finish()
        cases = (velocities[vel],) if vel is not None else ()
        sweeps.append(Sweep(mname, axes, posture, quantity, cases, flow=mflow))
    for cn in node.children("currents", min_len=0, doc="best postures over current speeds and bearings"
                            ) if node.has("currents") else []:
        cname = _name(cn, names)
        quantity = cn.string("quantity", choices=FLOW_QUANTITIES, doc="the quantity minimised")
        speeds = numbers(cn, "speeds_m_s", 0.0, doc="current speeds")
        dirs = numbers(cn, "from_deg", doc="bearings the water comes from, body x-y plane: 0 from ahead, 90 from "
                       "the left")
        use_foot = cn.boolean("foot", True, doc="apply the problem's foot constraint")
        cn.finish()
        currents.append(Currents(cname, quantity, speeds, dirs, use_foot and foot is not None))
    node.finish()
    if not (searches or sweeps or currents):
        raise InputError(str(path), "searches", "at least one of searches, sweeps or currents")
    return LegPostureProblem(name, description, str(path), robot, leg, quadrature, nominal, foot,
                             tuple(velocities.values()), tuple(searches), tuple(sweeps), tuple(currents))


# --------------------------------------------------------------------------------------------------------
# jobs: each is one search case, one map or one current sweep; they run in any order, in any process
# --------------------------------------------------------------------------------------------------------
@dataclass
class SearchCase:
    """One optimisation: ``search`` for velocity case ``velocity`` (or ``None``)."""

    search: str
    quantity: str
    velocity: str | None
    nominal_value: float
    sample_best: float  # best of the batched random samples that meet the foot constraint (nan: none)
    result: ps.OptimisationResult

    @property
    def best(self) -> ps.LocalOptimum | None:
        return self.result.optima[0] if self.result.optima else None

    @property
    def saving(self) -> float:
        b = self.best
        return 1.0 - b.value / self.nominal_value if b is not None and self.nominal_value > ZERO else math.nan


@dataclass
class CurrentResult:
    spec: Currents
    cases: list[ps.CurrentCase]
    seconds: float


def _conditions(problem: LegPostureProblem, quantity: str, velocity: str | None, flow) -> ps.Conditions:
    qd = problem.velocity(velocity).qd if velocity is not None else None
    return ps.Conditions(flow=tuple(flow), gravity=GRAVITY, qd_dir=qd)


def jobs(problem: LegPostureProblem) -> list[tuple[str, int, str | None]]:
    out: list[tuple[str, int, str | None]] = []
    for i, s in enumerate(problem.searches):
        out += [("search", i, v) for v in (s.velocities or (None,))]
    out += [("sweep", i, None) for i in range(len(problem.sweeps))]
    out += [("current", i, None) for i in range(len(problem.currents))]
    return out


def sweep_velocity(sweep: Sweep) -> str | None:
    """The velocity case a leg sweep's ``drag_torque`` is evaluated for (None for the other quantities)."""
    return sweep.cases[0].name if sweep.cases else None


def run_job(problem: LegPostureProblem, job: tuple[str, int, str | None], model: LegModel | None = None):
    model = model or problem.model()
    kind, i, vel = job
    nominal = np.array(problem.nominal)
    if kind == "search":
        s = problem.searches[i]
        c = _conditions(problem, s.quantity, vel, s.flow)
        foot = problem.foot if s.use_foot else None
        fixed = dict(s.fixed)
        lo, hi = ps.search_box(model)
        for j, v in fixed.items():
            lo[model.leg.joint_names.index(j)] = hi[model.leg.joint_names.index(j)] = v
        rng = np.random.default_rng(1)
        Q = lo.reshape(-1, 1) + rng.random((model.n, s.samples)) * (hi - lo).reshape(-1, 1)
        if foot is not None and Q.shape[1]:
            z = ps.foot_height(model, Q)
            Q = Q[:, (np.abs(z - foot.height) <= 0.05) if foot.kind == "equal" else (z >= foot.height - 0.05)]
        seeds = [nominal.reshape(-1, 1)]
        sample_best = math.nan
        if Q.shape[1] and s.best:
            vals = ps.evaluate(model, s.quantity, Q, c)["value"]
            order = np.argsort(vals, kind="stable")
            sample_best = float(vals[order[0]])
            seeds.append(Q[:, order[: s.best]])
        res = ps.optimise(model, s.quantity, c, foot=foot, fixed=fixed or None, seeds=np.concatenate(seeds, axis=1),
                          n_random=s.random, random_seed=i)
        nom = float(ps.evaluate(model, s.quantity, nominal, c)["value"][0])
        return SearchCase(s.name, s.quantity, vel, nom, sample_best, res)
    if kind == "sweep":
        m = problem.sweeps[i]
        c = _conditions(problem, m.quantity, sweep_velocity(m), m.flow)
        sw = ps.sweep(model, m.quantity, {ax.name: ax.grid for ax in m.axes}, np.array(m.base), c)
        nom = float(ps.evaluate(model, m.quantity, nominal, c)["value"][0])
        return replace(sw, sweep=m, nominal_value=nom, joints=model.leg.joint_names)
    cur = problem.currents[i]
    t0 = time.perf_counter()
    towards = [(d + 180.0) % 360.0 for d in cur.from_deg]  # posture_search: the heading it flows towards
    cases = ps.current_sweep(model, cur.speeds, towards, nominal, cur.quantity,
                             foot=problem.foot if cur.use_foot else None)
    return CurrentResult(cur, cases, time.perf_counter() - t0)


def _label(job) -> str:
    kind, i, vel = job
    return f"{kind} {i}" + (f" / {vel}" if vel else "")


def solve_all(problem: LegPostureProblem, workers: int = 1, progress: bool = True) -> list:
    """Run every job; ``workers > 1`` spreads them over that many processes
    (:func:`~crabster_plan.io.jobs.run_jobs`). Progress goes to stderr."""
    todo = jobs(problem)
    with ProgressBar(len(todo), "postures", "job", progress) as bar:
        return run_jobs(run_job, [(problem, job) for job in todo], workers,
                        lambda _k, i, _value: bar.update(_label(todo[i])))


# --------------------------------------------------------------------------------------------------------
# tables and summary
# --------------------------------------------------------------------------------------------------------
def _deg(q) -> list[str]:
    return [f"{v / DEG:.3f}" for v in np.asarray(q, float)]


def searches_table(problem: LegPostureProblem, cases: list[SearchCase]) -> str:
    """Every distinct local optimum of every search case, best first (rank 1 is the best posture)."""
    joints = problem.joint_names
    rows = [["search", "quantity", "velocity", "rank", "value", "nominal_value", "saving", "seed_hits",
             "foot_z_m", "ipopt_status", *[f"{j}_deg" for j in joints]]]
    for c in cases:
        for r, o in enumerate(c.result.optima, start=1):
            rows.append([c.search, c.quantity, c.velocity or "", r, fmt(o.value, 10), fmt(c.nominal_value, 10),
                         fmt(1 - o.value / c.nominal_value if c.nominal_value > ZERO else math.nan), o.hits,
                         f"{o.foot_z:.6f}", o.status, *_deg(o.q)])
    return csv_text(rows)


@dataclass(frozen=True)
class BestPosture:
    """The best posture of one search case as ``searches.csv`` holds it (its rank-1 row): what
    ``best_postures.png`` draws. ``q`` [rad]; ``saving`` against the nominal posture (NaN where it is zero)."""

    search: str
    velocity: str | None
    value: float
    saving: float
    q: np.ndarray


def best_postures(problem: LegPostureProblem, table: str, source: str = "searches.csv") -> list[BestPosture]:
    """The rank-1 rows of a :func:`searches_table` text, in its order. The run draws ``best_postures.png`` from
    the table it writes and ``plot DIR`` from the folder's ``searches.csv``: one path, the same figure."""
    rows = [r for r in csv.reader(io.StringIO(table)) if r]
    cols = ["search", "velocity", "rank", "value", "saving", *[f"{j}_deg" for j in problem.joint_names]]
    if not rows or any(c not in rows[0] for c in cols):
        raise InputError(source, "header", f"expected the searches.csv of a leg_postures run of {problem.name} "
                         f"(columns {', '.join(cols)})")
    at = {c: rows[0].index(c) for c in cols}
    out = []
    try:
        for r in rows[1:]:
            if int(r[at["rank"]]) != 1:
                continue
            q = np.array([float(r[at[f"{j}_deg"]]) for j in problem.joint_names]) * DEG
            out.append(BestPosture(r[at["search"]], r[at["velocity"]] or None, float(r[at["value"]]),
                                   float(r[at["saving"]]), q))
    except (ValueError, IndexError) as exc:
        raise InputError(source, None, f"expected numbers in the searches table ({exc})") from None
    return out


def redraw(problem_path: str | Path, folder: Path, out_dir: Path) -> list[Path]:
    """``best_postures.png`` of a leg_postures folder drawn again from its ``searches.csv`` (the figure of the
    searches; the maps and current sweeps are drawn only by the run, from the study's results)."""
    from crabster_plan.posture import plots as posture_plots

    problem = load_problem(problem_path)
    source = folder / "searches.csv"
    try:
        table = source.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(str(source), None, f"expected the searches.csv of a leg_postures run ({exc})") from None
    best = best_postures(problem, table, str(source))
    return [posture_plots.plot_leg_postures(out_dir / "best_postures.png", problem.model(), problem, best)]


def sweep_table(sw: SweepResult) -> str:
    """A 1-D sweep as columns (angle [deg], value, and per joint the torques of ``drag_torque``/holding); a 2-D
    sweep as a matrix: first column the first axis [deg], header the second axis [deg]."""
    if len(sw.grids) == 1:
        parts = {k: v for k, v in sw.parts.items() if v.ndim == 2}  # per-joint parts: (n, len(grid))
        joints = sw.joints
        head = [f"{sw.names[0]}_deg", "value"] + [f"{k}_{j}" for k in parts for j in joints]
        rows = [head]
        for i, va in enumerate(sw.grids[0] / DEG):
            rows.append([f"{va:g}", fmt(float(sw.value[i]), 10)] + [fmt(float(v[r, i]), 10) for v in parts.values()
                                                                     for r in range(len(joints))])
        return csv_text(rows)
    a, b = (g / DEG for g in sw.grids)
    rows = [[f"{sw.names[0]}_deg \\ {sw.names[1]}_deg", *[f"{v:g}" for v in b]]]
    for i, va in enumerate(a):
        rows.append([f"{va:g}", *[fmt(v, 8) for v in sw.value[i]]])
    return csv_text(rows)


def currents_table(problem: LegPostureProblem, results: list[CurrentResult]) -> str:
    joints = problem.joint_names
    rows = [["sweep", "quantity", "speed_m_s", "from_deg", "nominal_value", "best_value", "saving",
             "local_optima", "seconds", *[f"{j}_deg" for j in joints]]]
    for r in results:
        for c in r.cases:
            q = c.best.q if c.best is not None else [math.nan] * len(joints)
            rows.append([r.spec.name, r.spec.quantity, f"{c.speed:g}", f"{bearing_from(c.direction_deg):g}",
                         fmt(c.nominal_value, 8), fmt(c.best.value if c.best else math.nan, 8), fmt(c.saving),
                         len(c.optima), f"{c.seconds:.3f}", *_deg(q)])
    return csv_text(rows)


def summary_markdown(problem: LegPostureProblem, results: list, files: list[str], seconds: float,
                     workers: int) -> str:
    joints = problem.joint_names
    cases = [r for r in results if isinstance(r, SearchCase)]
    sweeps = [r for r in results if isinstance(r, SweepResult)]
    currents = [r for r in results if isinstance(r, CurrentResult)]
    nominal = ", ".join(f"{j} {v / DEG:g}" for j, v in zip(joints, problem.nominal, strict=True))
    lines = [f"# {problem.name}: drag-optimal postures of {problem.leg}", "",
             problem.description.strip(), "",
             f"Robot `{Path(problem.robot.file).name}`, leg `{problem.leg}` ({len(joints)} joints: "
             f"{', '.join(joints)}); quadrature {problem.quadrature.method}-{problem.quadrature.n}. "
             f"Nominal posture [deg]: {nominal}."]
    if problem.foot is not None:
        lines.append(f"Foot constraint: body-frame z of the foot {'=' if problem.foot.kind == 'equal' else '>='} "
                     f"{problem.foot.height:.4f} m (the leg stays standing).")
    lines.append("")
    if cases:
        lines += ["## Best postures (multi-start IPOPT)", "",
                  "Seeds: the nominal posture, the best of a batch of random postures that meet the foot "
                  "constraint, and random postures within the limits. `optima` counts the distinct local "
                  "optima found; `grid best` is the best sampled posture, which the optimiser must not lose "
                  "to.", "",
                  "| search | velocity | quantity | nominal | best | saving | grid best | optima | best posture "
                  "[deg] |", "|---|---|---|---|---|---|---|---|---|"]
        for c in cases:
            b = c.best
            unit = UNITS[c.quantity]
            post = ", ".join(f"{v:.1f}" for v in np.asarray(b.q) / DEG) if b else "none converged"
            saving = f"{100 * c.saving:.1f} %" if np.isfinite(c.saving) else "n/a (zero)"
            lines.append(f"| {c.search} | {c.velocity or '-'} | {c.quantity} [{unit}] | {fmt(c.nominal_value, 4)} | "
                         f"{fmt(b.value if b else math.nan, 4)} | {saving} | {fmt(c.sample_best, 4)} | "
                         f"{len(c.result.optima)} | {post} |")
        zero = [c.velocity for c in cases if c.velocity and c.nominal_value <= ZERO]
        if zero:
            lines += ["", f"Zero at the nominal posture ({', '.join(zero)}): strip theory gives no drag torque for a "
                      "joint that turns a segment about its own axis (MODEL.md §5), so every posture is optimal."]
        failed = sum(1 for c in cases for r in c.result.runs if not r["success"])
        total = sum(len(c.result.runs) for c in cases)
        statuses = sorted({r["status"] for c in cases for r in c.result.runs if not r["success"]})
        lines += ["", f"{total} IPOPT runs; {failed} ended without a feasible optimum and are left out of the tables "
                  f"(IPOPT status: {', '.join(statuses)})." if failed else f"{total} IPOPT runs, all converged.", ""]
    if sweeps:
        lines += ["## Sweeps", "", "| sweep | quantity | velocity | grid | least value | at [deg] | nominal | time |",
                  "|---|---|---|---|---|---|---|---|"]
        for sw in sweeps:
            k = np.unravel_index(np.argmin(sw.value), sw.value.shape)
            at = ", ".join(f"{sw.names[d]} {sw.grids[d][k[d]] / DEG:g}" for d in range(len(sw.grids)))
            lines.append(f"| {sw.sweep.name} | {sw.sweep.quantity} | {sweep_velocity(sw.sweep) or '-'} | "
                         f"{' x '.join(str(n) for n in sw.value.shape)} | {fmt(float(sw.value[k]), 4)} | {at} | "
                         f"{fmt(sw.nominal_value, 4)} | {sw.seconds:.3f} s |")
        lines.append("")
    if currents:
        lines += ["## Currents", "", "From: the bearing the current comes from (0 = ahead, 90 = the left side, "
                  "body frame).", "",
                  "| sweep | quantity | speed [m/s] | from [deg] | nominal | best | saving | best posture [deg] |",
                  "|---|---|---|---|---|---|---|---|"]
        for r in currents:
            for c in r.cases:
                post = ", ".join(f"{v:.1f}" for v in np.asarray(c.best.q) / DEG) if c.best else "-"
                lines.append(f"| {r.spec.name} | {r.spec.quantity} | {c.speed:g} | {bearing_from(c.direction_deg):g} | "
                             f"{fmt(c.nominal_value, 4)} | {fmt(c.best.value if c.best else math.nan, 4)} | "
                             f"{100 * c.saving:.1f} % | {post} |")
        lines.append("")
    lines += ["## Run", "", f"{len(results)} jobs in {seconds:.2f} s wall-clock with {workers} worker(s) "
              "(this machine is shared; times vary with its load).", ""]
    for c in cases:
        lines.append(f"- search {c.search} / {c.velocity or '-'}: {c.result.seconds:.2f} s, "
                     f"{len(c.result.runs)} starts")
    for m in sweeps:
        lines.append(f"- sweep {m.sweep.name}: {m.value.size:,} postures in {m.seconds:.3f} s")
    for r in currents:
        lines.append(f"- currents {r.spec.name}: {len(r.cases)} conditions in {r.seconds:.2f} s")
    lines += ["", "Files: " + ", ".join(f"`{f}`" for f in files), ""]
    return "\n".join(lines)


@dataclass(frozen=True)
class LegPostureReport:
    problem: LegPostureProblem
    results: tuple
    files: tuple[Path, ...]
    seconds: float


def run(problem_path: str | Path, output_dir: str | Path, workers: int = 1, progress: bool = True
        ) -> LegPostureReport:
    """Run a ``kind: leg_postures`` problem and write its outputs (atomically) to ``output_dir``:
    ``searches.csv`` (every local optimum), ``<map>.csv`` and ``<map>.png`` (heat map with the optima),
    ``currents.csv`` and ``currents.png``, ``best_postures.png`` (the leg drawn in its best postures) and
    ``summary.md``."""
    out = check_run_args(workers, output_dir)
    folder = posture_folder(out)
    problem = load_problem(problem_path)
    t0 = time.perf_counter()
    results = solve_all(problem, workers, progress)
    seconds = time.perf_counter() - t0

    # matplotlib (an optional heavy dependency) is imported only here, where the figures are drawn
    from crabster_plan.posture import plots as posture_plots

    model = problem.model()
    cases = [r for r in results if isinstance(r, SearchCase)]
    phase("postures: writing the tables and figures", progress)
    with folder as tmp:
        files: list[Path] = []
        if cases:
            table = searches_table(problem, cases)
            files.append(write_text_atomic(tmp / "searches.csv", table))
            files.append(posture_plots.plot_leg_postures(tmp / "best_postures.png", model, problem,
                                                         best_postures(problem, table)))
        for r in results:
            if isinstance(r, SweepResult):
                files.append(write_text_atomic(tmp / f"{r.sweep.name}.csv", sweep_table(r)))
                marks = [c for c in cases if c.quantity == r.sweep.quantity and c.velocity == sweep_velocity(r.sweep)]
                files.append(posture_plots.plot_leg_sweep(tmp / f"{r.sweep.name}.png", problem, r, marks))
        currents = [r for r in results if isinstance(r, CurrentResult)]
        if currents:
            files.append(write_text_atomic(tmp / "currents.csv", currents_table(problem, currents)))
            files.append(posture_plots.plot_leg_currents(tmp / "currents.png", problem, currents))
        names = [f.name for f in files] + ["summary.md"]
        files.append(write_text_atomic(tmp / "summary.md", summary_markdown(problem, results, names, seconds, workers)))
    files = [out / f.name for f in files]
    if progress:
        print(f"postures: wrote {len(files)} files to {out}", file=sys.stderr, flush=True)
    return LegPostureReport(problem, tuple(results), tuple(files), seconds)


def describe(problem: LegPostureProblem) -> str:
    """One line for ``crabster-plan validate``."""
    n_cases = sum(max(1, len(s.velocities)) for s in problem.searches)
    n_cur = sum(len(c.speeds) * len(c.from_deg) for c in problem.currents)
    return (f"leg posture benchmark {problem.name} ({problem.leg}, {len(problem.joint_names)} joints): "
            f"{n_cases} search cases, {len(problem.sweeps)} sweeps, {n_cur} current conditions")
