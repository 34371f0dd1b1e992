"""The campaign file (``kind: campaign``): a base problem of any kind and parameters by key path, expanded into
cases, each a resolved problem (and robot) file that is validated by its kind's own reader before anything runs.

A campaign file::

    kind: campaign
    name: rear_swing_current
    base: ../../problems/rear_leg_swing.yaml       # relative to this file
    sampling: grid                                  # grid (product, default) | zip | {random: {samples, seed}}
    parameters:
      current:                                      # a current written as speed and bearing (two axes)
        key: fluid.current_m_s
        speed_m_s: [0.0, 0.1, 0.2]
        bearing_deg: [0, 90, 180, 270]
      duration: {key: task.duration_s, values: [1.5, 2.0]}
      paddle: {key: robot.legs.rear.joints.roll.link.segments.0.section.major_m, values: [0.2, 0.3]}
    warm_start: duration                            # optional: continuation along this axis (plans)
    case_outputs: {plots: false, retime: true}     # gaits: also endurance (default false)
    summary: {metrics: [drag_energy_J, electrical_energy_J], pareto: [drag_energy_J, electrical_energy_J]}

Key paths: mapping keys separated by dots; in a list, an index or the element whose ``name`` (or ``term``) is
that word. ``robot.`` paths change the base problem's robot file (legs included from other files are inlined
first, so every joint of the robot can be addressed as ``robot.legs.<leg>.joints.<joint>...``). A speed-and-bearing
parameter sets ``[s cos b, s sin b, w]`` (``w`` the base's vertical component; the bearing in degrees from +x
towards +y of the frame the key is written in); on a key that holds a mapping (a gait's ``current`` block, a
stance case) it sets that mapping's ``speed_m_s`` and ``from_deg`` (the bearing the water comes from, the block's
own meaning; a missing ``current`` key is such a block). Random sampling takes each axis as ``{range: [lo, hi]}``
(uniform) and the seed, so a campaign is the same cases every time.

Case id: the first 12 hex digits of the SHA-256 of the resolved problem, the resolved robot and the case outputs
(canonical JSON), so the same case is found again by a later run (resume) and a changed base changes the ids;
two parameter sets that resolve to the same problem (any bearing at zero speed) are one case.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from crabster_plan.io.errors import CrabsterError, InputError
from crabster_plan.io.schema import Node, _describe, load_yaml

SAMPLINGS = ("grid", "zip", "random")
MAX_CASES = 20_000  # a campaign's rows; beyond it the table and the validation get slow, say so early


@dataclass(frozen=True)
class Axis:
    """One column of the campaign's table: ``name``, the ``values`` it takes (grid, zip) or its ``range``
    (random), and how it writes into its parameter's key."""

    name: str
    values: tuple | None
    range: tuple[float, float] | None


@dataclass(frozen=True)
class Parameter:
    """A parameter by key path: ``scope`` ``problem`` or ``robot``; ``path`` the parts inside it; ``form``
    ``value`` (one axis) or ``speed_bearing`` (two axes, a current as a vector)."""

    name: str
    key: str
    scope: str
    path: tuple[str, ...]
    form: str
    axes: tuple[Axis, ...]


@dataclass(frozen=True)
class Campaign:
    file: str
    name: str
    description: str
    base: Path
    kind: str
    parameters: tuple[Parameter, ...]
    sampling: str
    samples: int | None
    seed: int | None
    warm_start: str | None
    plots: bool
    retime: bool
    endurance: bool  # gaits: keep the base's endurance study in every case (several re-plans per case)
    metrics: tuple[str, ...]
    pareto: tuple[str, str] | None

    @property
    def axes(self) -> list[Axis]:
        return [a for p in self.parameters for a in p.axes]


@dataclass
class Case:
    """One row of the campaign: its ``index``, the axes' ``values`` (name -> value) and the resolved problem
    and robot (dicts), its ``id``; ``warm_from`` the index of the row it continues from (warm start)."""

    index: int
    values: dict
    problem: dict
    robot: dict
    id: str = ""
    warm_from: int | None = None
    label: str = field(default="")


def _value_list(node: Node, key: str, doc: str = "", default_doc: str | None = None) -> tuple:
    v = node.raw(key, form="non-empty list of values", doc=doc, default_doc=default_doc)
    if not isinstance(v, list) or not v:
        raise node.error(f"expected a non-empty list of values, got {_describe(v)}", key)
    return tuple(v)


def _range(node: Node, key: str, doc: str = "") -> tuple[float, float]:
    r = node.child(key, doc=doc)
    lo, hi = r.vector("range", 2, doc="[lo, hi]: sampled uniformly (random sampling)")
    if not lo < hi:
        raise InputError(node.file, f"{r.key_path('range')}", f"expected lo < hi, got [{lo:g}, {hi:g}]")
    r.finish()
    return lo, hi


def _parameter(node: Node, name: str, random: bool) -> Parameter:
    key = node.string("key", doc="the dotted key path the parameter sets in the base problem (robot.: in its "
                      "robot file; list elements by index or name), e.g. fluid.current_m_s")
    parts = tuple(p for p in key.split("."))
    if not parts or any(p == "" for p in parts):
        raise node.error(f"expected a dotted key path such as fluid.current_m_s, got {key!r}", "key")
    scope = "robot" if parts[0] == "robot" else "problem"
    path = parts[1:] if scope == "robot" else parts
    if not path:
        raise node.error("expected a key inside the robot file after robot., such as "
                         "robot.legs.rear.joints.hip_yaw.actuator.gear_ratio", "key")
    if node.has("speed_m_s") or node.has("bearing_deg"):
        axes = []
        for k in ("speed_m_s", "bearing_deg"):
            what = "current speeds" if k == "speed_m_s" else "bearings the water comes from (0 from ahead)"
            if random:
                axes.append(Axis(f"{name}.{k}", None, _range(node, k, doc=f"{what}: a range (random sampling)")))
            else:
                vals = _value_list(node, k, doc=f"{what} (a current vector set from speed and bearing)",
                                   default_doc="instead of values, with the other")
                for i, v in enumerate(vals):
                    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                        raise InputError(node.file, f"{node.key_path(k)}[{i}]",
                                         f"expected a number, got {_describe(v)}")
                    if k == "speed_m_s" and v < 0:
                        raise InputError(node.file, f"{node.key_path(k)}[{i}]", f"expected a speed >= 0, got {v}")
                axes.append(Axis(f"{name}.{k}", vals, None))
        form = "speed_bearing"
    else:
        axes = [Axis(name, None, _range(node, "values", doc="a range (random sampling)")) if random else
                Axis(name, _value_list(node, "values", doc="the values the key takes (grid, zip)",
                                       default_doc="values or speed_m_s and bearing_deg"), None)]
        form = "value"
    node.finish()
    return Parameter(name, key, scope, path, form, tuple(axes))


def load_campaign(path: str | Path) -> Campaign:
    """Read and check a campaign file (every key; the cases are checked by :func:`expand`)."""
    path = Path(path)
    node = Node(load_yaml(path), str(path))
    kind = node.string("kind", form="campaign", doc="the problem kind")
    if kind != "campaign":
        raise node.error(f"expected kind: campaign, got {kind!r}", "kind")
    name = node.string("name", doc="the campaign's name (a file name)")
    if not name or any(c in name for c in "/\\") or name.startswith("."):
        raise node.error(f"expected a name usable as a file name, got {name!r}", "name")
    description = node.string("description", "", doc="free text")
    base_rel = node.string("base", doc="the base problem file (plan, stroke, gait or posture kind), relative "
                           "to this file")
    base = path.parent / base_rel
    if not base.is_file():
        raise node.error(f"expected a problem file, {base} does not exist", "base")
    try:
        data = load_yaml(base)
    except InputError as exc:
        raise InputError(str(path), "base", f"cannot read the base problem: {exc}") from None
    if not isinstance(data, dict):
        raise InputError(str(base), None, f"expected a mapping, got {_describe(data)}")
    base_kind = data.get("kind", "plan")
    from crabster_plan.campaign.kinds import KINDS  # the table of problem kinds (below the campaign)

    if base_kind not in KINDS:
        raise node.error(f"a base problem of kind {base_kind!r}: campaigns run the kinds {', '.join(KINDS)}", "base")
    samp = node.raw("sampling", "grid", form="grid, zip or a mapping", doc="grid: every combination of the "
                    "parameters' values; zip: the i-th values together; {random: ...}: random samples of ranges")
    samples = seed = None
    if isinstance(samp, dict):
        sn = node.child("sampling", doc="random sampling")
        rn = sn.child("random", doc="random samples of the parameters' ranges")
        samples = rn.integer("samples", min=1, max=MAX_CASES, doc="number of cases")
        seed = rn.integer("seed", 0, min=0, doc="random seed")
        rn.finish()
        sn.finish()
        sampling = "random"
    elif samp in ("grid", "zip"):
        sampling = samp
    else:
        raise node.error(f"expected grid, zip or {{random: {{samples: N, seed: S}}}}, got {_describe(samp)}",
                         "sampling")
    pn = node.child("parameters", doc="the parameters, by a name you choose (a column of the results)")
    if not pn.data:
        raise pn.error("expected at least one parameter")
    params = tuple(_parameter(pn.child(k, name="<parameter name>", doc="one parameter: key, and values or "
                                        "speed_m_s and bearing_deg"), str(k), sampling == "random")
                   for k in list(pn.data))
    pn.finish()
    axes = [a for p in params for a in p.axes]
    names = [a.name for a in axes]
    reserved = {"row", "case", "kind", "status", "verified", "message", "worker", "wall_time_s",
                "computed_in_this_run", "crabster_plan", "casadi", "python", *KINDS[base_kind].metrics}
    for nm in names:
        if nm in reserved:
            raise pn.error(f"{nm!r} is a column of the results table; name the parameter otherwise",
                           nm.split(".")[0])
    if sampling == "zip":
        lens = {a.name: len(a.values) for a in axes}
        if len(set(lens.values())) > 1:
            raise node.error("zip sampling needs lists of one length; got "
                             + ", ".join(f"{k}: {v}" for k, v in lens.items()), "parameters")
    warm = node.raw("warm_start", None, form="an axis name", doc="continue each case from the previous one along "
                    "this grid or zip axis (plans only)")
    if warm is not None:
        if base_kind != "plan":
            raise node.error(f"warm-start chaining is available for plan problems (the base is a {base_kind})",
                             "warm_start")
        if sampling == "random" or warm not in names:
            raise node.error(f"expected the name of a grid or zip axis ({', '.join(names)}), got {_describe(warm)}",
                             "warm_start")
    co = node.child("case_outputs", {}, doc="what each case writes")
    plots = co.boolean("plots", False, doc="each case's figures")
    retime = co.boolean("retime", True, doc="retime each case's trajectory for the actuators (plans and strokes; "
                        "a gait has no retiming)")
    endurance = co.boolean("endurance", False, doc="gaits: run the base problem's endurance study (the strongest "
                           "head current, a bisection that re-plans the gait several times) in every case; without "
                           "it the cases' problems have no endurance block")
    co.finish()
    if endurance and base_kind != "gait":
        raise co.error(f"expected false: the endurance study of a campaign's cases is a gait's (the base is a "
                       f"{base_kind}; a stance study's endurance is in its problem file)", "endurance")
    if base_kind == "gait":
        _check_endurance(str(path), base, data, params, endurance)
    known = KINDS[base_kind].metrics
    sn = node.child("summary", {}, doc="the campaign's summary")
    metrics = sn.raw("metrics", list(KINDS[base_kind].default_metrics), form="list of metric names",
                     default_doc="the base kind's", doc="columns of the summary (the base kind's metrics)")
    if not isinstance(metrics, list) or not metrics:
        raise sn.error(f"expected a list of metrics of {', '.join(known)}, got {_describe(metrics)}", "metrics")
    metrics = tuple(metrics)
    for i, m in enumerate(metrics):
        if m not in known:
            raise InputError(str(path), f"summary.metrics[{i}]", f"expected one of {', '.join(known)}, got {m!r}")
    pareto = sn.raw("pareto", None, form="two metric names", doc="draw the Pareto front of these two metrics")
    if pareto is not None:
        if not (isinstance(pareto, list) and len(pareto) == 2 and all(m in known for m in pareto)
                and pareto[0] != pareto[1]):
            raise InputError(str(path), "summary.pareto", f"expected two different metrics of {', '.join(known)}, "
                             f"got {_describe(pareto)}")
        pareto = tuple(pareto)
    sn.finish()
    node.finish()
    return Campaign(str(path), name, description, base, base_kind, params, sampling, samples, seed, warm,
                    plots, retime, endurance, metrics, pareto)


def _check_endurance(file: str, base: Path, data: dict, params: tuple[Parameter, ...], endurance: bool) -> None:
    """A gait campaign's parameters agree with ``case_outputs.endurance``: without it :func:`expand` drops the
    base's endurance block, so a parameter inside it would set nothing; with it the cases need a block."""
    inside = [p for p in params if p.scope == "problem" and p.path[0] == "endurance"]
    if inside and not endurance:
        raise InputError(file, f"parameters.{inside[0].name}.key", f"{inside[0].key} is in the endurance study, "
                         "which the cases run only with case_outputs: {endurance: true}")
    if endurance and not isinstance(data.get("endurance"), dict) and not inside:
        raise InputError(file, "case_outputs.endurance", f"expected a base problem with an endurance block "
                         f"({{max_speed_m_s, tolerance_m_s}}); {base} has none")


# ---- expansion ----------------------------------------------------------------------------------------------
def _rows(c: Campaign) -> list[dict]:
    axes = c.axes
    if c.sampling == "grid":
        combos = itertools.product(*(a.values for a in axes))
    elif c.sampling == "zip":
        combos = zip(*(a.values for a in axes), strict=True)
    else:
        rng = np.random.default_rng(c.seed)
        u = rng.uniform(size=(c.samples, len(axes)))
        combos = [tuple(float(a.range[0] + (a.range[1] - a.range[0]) * u[i, j]) for j, a in enumerate(axes))
                  for i in range(c.samples)]
    rows = [dict(zip((a.name for a in axes), combo, strict=True)) for combo in combos]
    if len(rows) > MAX_CASES:
        raise InputError(c.file, "parameters", f"expected at most {MAX_CASES} cases, got {len(rows)}")
    return rows


def _inline_robot(path: Path) -> dict:
    """The robot file as a dict, its legs included from other files inlined (their joints, this file's name and
    base), so that a key path can reach every joint."""
    data = copy.deepcopy(load_yaml(path))
    for i, leg in enumerate(data.get("legs", []) if isinstance(data, dict) else []):
        if isinstance(leg, dict) and "file" in leg:
            inner = load_yaml(path.parent / leg["file"])
            il = inner["legs"][0]
            new = {"name": leg.get("name", il.get("name")), **({"base": leg["base"]} if "base" in leg else {}),
                   "joints": copy.deepcopy(il["joints"])}
            data["legs"][i] = new
    return data


def _element(node: list, part: str) -> int | None:
    """The index in a list that a key-path word names: an index, or the element whose ``name`` (or ``term``) it
    is; None when there is none."""
    if part.lstrip("-").isdigit():
        return int(part) if -len(node) <= int(part) < len(node) else None
    return next((i for i, e in enumerate(node) if isinstance(e, dict) and part in (e.get("name"), e.get("term"))),
                None)


def _set(data: Any, path: tuple[str, ...], value: Any, file: str, where: str) -> None:
    """Write ``value`` at ``path`` inside ``data`` (mappings created where missing; lists by index or name)."""
    node = data
    for depth, part in enumerate(path):
        last = depth == len(path) - 1
        shown = ".".join(path[:depth + 1])
        if isinstance(node, dict):
            key = part
            if not last and node.get(part) is None:
                node[part] = {}
        elif isinstance(node, list):
            key = _element(node, part)
            if key is None and part.lstrip("-").isdigit():
                raise InputError(file, where, f"{shown}: index {part} is outside the list of {len(node)}")
            if key is None:
                names = [str(e.get("name", e.get("term"))) for e in node if isinstance(e, dict)]
                raise InputError(file, where, f"{shown}: no element named {part!r} in this list (names: "
                                 f"{', '.join(names) or 'none'})")
        else:
            raise InputError(file, where, f"{'.'.join(path[:depth]) or '(top level)'} is {_describe(node)}, "
                             f"not a mapping or list: cannot reach {part!r}")
        if last:
            node[key] = value
            return
        node = node[key]


def _get(data: Any, path: tuple[str, ...]) -> Any:
    node = data
    for part in path:
        if isinstance(node, dict):
            node = node.get(part)
        elif isinstance(node, list):
            i = _element(node, part)
            node = None if i is None else node[i]
        else:
            return None
    return node


def _plain(v: Any) -> Any:
    """YAML/JSON-safe numbers (numpy scalars to Python)."""
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, list | tuple):
        return [_plain(x) for x in v]
    return v


def case_id(problem: dict, robot: dict, c: Campaign) -> str:
    # the endurance study is in the problem (expand keeps or drops its block), so the outputs need not name it
    blob = json.dumps({"problem": {k: v for k, v in problem.items() if k != "robot"}, "robot": robot,
                       "kind": c.kind, "outputs": {"plots": c.plots, "retime": c.retime}},
                      sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:12]


def expand(c: Campaign) -> list[Case]:
    """The campaign's rows as resolved cases (not yet validated: :func:`validate_cases`)."""
    base = load_yaml(c.base)
    robot_rel = base.get("robot") if isinstance(base, dict) else None
    robot_path = c.base.parent / robot_rel if isinstance(robot_rel, str) else None
    if robot_path is None or not robot_path.is_file():
        raise InputError(str(c.base), "robot", f"expected the robot file, {robot_path} does not exist")
    robot0 = _inline_robot(robot_path)
    if c.kind == "gait" and not c.endurance and isinstance(base, dict):
        # a gait case runs the endurance bisection only when its problem has the block: off unless asked for
        base = {k: v for k, v in base.items() if k != "endurance"}
    cases = []
    for i, row in enumerate(_rows(c)):
        prob, rob = copy.deepcopy(base), copy.deepcopy(robot0)
        for p in c.parameters:
            target = rob if p.scope == "robot" else prob
            where = f"parameters.{p.name}.key"
            if p.form == "speed_bearing":
                s, b = row[p.axes[0].name], row[p.axes[1].name]
                old = _get(target, p.path)
                if isinstance(old, dict) or (old is None and p.path[-1] == "current"):
                    # a {speed_m_s, from_deg} block (a still-water base has none yet): the bearing is where the
                    # water comes from; at zero speed every bearing is one case
                    _set(target, p.path, {**(old or {}), "speed_m_s": s, "from_deg": b if s else 0}, c.file, where)
                    continue
                vertical = isinstance(old, list) and len(old) == 3 and isinstance(old[2], int | float)
                w = float(old[2]) if vertical else 0.0
                br = math.radians(b)
                # rounded so that the zero speed is one case whatever the bearing, and ids do not hang on 1e-17
                val = [round(s * math.cos(br), 12) + 0.0, round(s * math.sin(br), 12) + 0.0, w]
            else:
                val = _plain(row[p.axes[0].name])
            _set(target, p.path, val, c.file, where)
        cases.append(Case(i, {k: _plain(v) for k, v in row.items()}, prob, rob))
    for cs in cases:
        cs.id = case_id(cs.problem, cs.robot, c)
        cs.label = ", ".join(f"{k}={v:g}" if isinstance(v, int | float) else f"{k}={v}" for k, v in cs.values.items())
    if c.warm_start is not None:
        # continuation along one axis: each row starts from the row with the previous value of that axis and
        # the same values of the others
        ax = next(a for a in c.axes if a.name == c.warm_start)
        order = {v: k for k, v in enumerate(ax.values)}
        by_key = {}
        for cs in cases:
            others = tuple((k, json.dumps(v)) for k, v in cs.values.items() if k != ax.name)
            by_key[(others, order[cs.values[ax.name]])] = cs.index
        for cs in cases:
            others = tuple((k, json.dumps(v)) for k, v in cs.values.items() if k != ax.name)
            cs.warm_from = by_key.get((others, order[cs.values[ax.name]] - 1))
    return cases


def write_case_inputs(case: Case, folder: Path) -> Path:
    """``folder/problem.yaml`` and ``folder/robot.yaml`` of one case; returns the problem file."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "robot.yaml").write_text(yaml.safe_dump(case.robot, sort_keys=False))
    prob = dict(case.problem)
    prob["robot"] = "robot.yaml"
    path = folder / "problem.yaml"
    path.write_text(f"# case {case.id} of a campaign: {case.label}\n" + yaml.safe_dump(prob, sort_keys=False))
    return path


def validate_cases(c: Campaign, cases: list[Case]) -> None:
    """Every distinct case read by its kind's own reader (in a scratch folder); the first bad one raises one
    :class:`InputError` that names the campaign file, the case and the key."""
    from crabster_plan.campaign.kinds import KINDS

    load = KINDS[c.kind].load
    seen = set()
    with tempfile.TemporaryDirectory(prefix="crabster_campaign_") as tmp:
        for cs in cases:
            if cs.id in seen:
                continue
            seen.add(cs.id)
            path = write_case_inputs(cs, Path(tmp) / cs.id)
            try:
                load(str(path))
            except CrabsterError as exc:
                key = getattr(exc, "key", None)
                what = getattr(exc, "expected", str(exc))
                src = "robot " if getattr(exc, "file", "") and str(exc.file).endswith("robot.yaml") else ""
                raise InputError(c.file, f"case {cs.index} ({cs.label})",
                                 f"{src}{key + ': ' if key else ''}{what}") from None
