"""What the posture studies (``kind: postures``, ``leg_postures``, ``stance``) share at their edges: the one reader
of the robot and leg a problem file names, one compiled leg model per process, checking a run's arguments, CSV
text and number formatting. No physics here. The vocabulary of sweeps is :mod:`crabster_plan.posture.sweep`, the
job executor :mod:`crabster_plan.io.jobs`, the progress bars :mod:`crabster_plan.io.progress`."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

from crabster_plan.io.atomic import OutputFolder, phase  # noqa: F401 (phase: for the studies)
from crabster_plan.io.errors import InputError
from crabster_plan.io.schema import Node, check_number, load_yaml
from crabster_plan.model.hydrodynamics import Quadrature
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.robot import Robot
from crabster_plan.model.robot_file import problem_robot

_LEG_MODELS: dict[tuple, LegModel] = {}


def problem_header(path: str | Path, kind: str, default_kind: str | None = None
                   ) -> tuple[Path, Node, str, str, Robot]:
    """The part every posture problem file starts with: the file read as a :class:`Node`, its ``kind`` checked
    (``default_kind`` when the key may be left out), ``name``, ``description`` and the robot it names.
    Returns ``(path, node, name, description, robot)``."""
    path = Path(path)
    node = Node(load_yaml(path), str(path))
    if default_kind is None:
        node.string("kind", choices=(kind,), doc="the problem kind")
    else:
        node.string("kind", default_kind, choices=(kind,), doc="the problem kind")
    name = node.string("name", doc="the study's name (titles)")
    return path, node, name, node.string("description", "", doc="free text"), problem_robot(node, path)


def problem_leg(node: Node, robot: Robot) -> str:
    """The leg named by ``leg``; optional when the robot has one leg."""
    legs = tuple(lg.name for lg in robot.legs)
    if node.has("leg"):
        return node.string("leg", choices=legs, form="a leg of the robot file", doc="the leg studied; optional "
                           "with one leg")
    if len(legs) == 1:
        return legs[0]
    raise node.error(f"the robot has several legs ({', '.join(legs)}); name one", "leg")


def leg_model(robot: Robot, leg: str, quadrature: Quadrature) -> LegModel:
    """The leg's model, built once per process, robot, leg and quadrature: building it (compiled functions from
    the disk cache) is the slow part; jobs that run in one process share it."""
    key = (robot, leg, quadrature)
    if key not in _LEG_MODELS:
        _LEG_MODELS[key] = LegModel(robot, leg, quadrature)
    return _LEG_MODELS[key]


def numbers(node: Node, key: str, min_value: float | None = None, doc: str = "") -> tuple[float, ...]:
    """A non-empty list of numbers under ``key``, each validated (``min_value`` optional); ``doc`` its meaning
    for the problem-file reference."""
    raw = node.raw(key, form="list of numbers" + ("" if min_value is None else f" >= {min_value:g}"), doc=doc)
    if not isinstance(raw, list) or not raw:
        raise node.error("expected a non-empty list of numbers", key)
    return tuple(check_number(v, node.file, f"{node.key_path(key)}[{i}]", min=min_value) for i, v in enumerate(raw))


def check_run_args(workers: object, output_dir: str | Path) -> Path:
    """``workers`` a whole number >= 1 and ``output_dir`` not an existing file; returns the folder."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(None, "--workers", f"expected a whole number >= 1, got {workers!r}")
    out = Path(output_dir)
    if out.exists() and not out.is_dir():
        raise InputError(None, "--output", f"expected a folder, {out} is a file")
    return out


def posture_folder(out: Path) -> OutputFolder:
    """The output folder of a posture study as one transaction (:class:`~crabster_plan.atomic.OutputFolder`):
    checked now, before any work; written into a temporary sibling; replacing the previous folder in one step
    when the study completes (an error or Ctrl-C leaves it byte-identical)."""
    return OutputFolder(out, files=("*.csv", "*.png", "*.npz", "summary.md"), markers=("summary.md",),
                        command="postures")


def csv_text(rows: list[list]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    return buf.getvalue()


def fmt(x: float | None, digits: int = 6) -> str:
    """``x`` to ``digits`` significant digits; ``nan`` for None, NaN or infinity."""
    return "nan" if x is None or not math.isfinite(x) else f"{x:.{digits}g}"
