"""A robot file of either form: the YAML robot file (:mod:`crabster_plan.model.robot`) or a URDF with its
hydrodynamic sidecar (:mod:`crabster_plan.model.urdf`). Here, above both, so that neither imports the other's
reader back (the URDF reader is built on the robot file's block readers)."""

from __future__ import annotations

from pathlib import Path

from crabster_plan.io.schema import Node
from crabster_plan.model.robot import Robot, load_robot_yaml


def load_robot(path: str | Path) -> Robot:
    """Read and validate a robot file, or a URDF (``.urdf``) with its sidecar (:func:`~crabster_plan.model.urdf.
    load_urdf`). Raises :class:`~crabster_plan.io.errors.InputError` naming file, key path and expectation."""
    if Path(path).suffix.lower() == ".urdf":
        from crabster_plan.model.urdf import load_urdf  # it imports yourdfpy (and trimesh): only for a URDF

        return load_urdf(path)
    return load_robot_yaml(path)


def problem_robot(node: Node, path: Path, doc: str = "robot file, relative to this file") -> Robot:
    """The robot file named by a problem's ``robot`` key (relative to the problem file ``path``), loaded and
    validated; a missing one is an error naming the key."""
    robot_path = path.parent / node.string("robot", doc=doc)
    if not robot_path.is_file():
        raise node.error(f"robot file not found: {robot_path} (paths are relative to the problem file)", "robot")
    return load_robot(robot_path)
