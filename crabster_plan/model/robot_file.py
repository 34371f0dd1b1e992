"""A robot file of either form: the YAML robot file (:mod:`crabster_plan.model.robot`) or a URDF with its
hydrodynamic sidecar (:mod:`crabster_plan.model.urdf`). Here, above both, so that neither imports the other's
reader back (the URDF reader is built on the robot file's block readers)."""

from __future__ import annotations

from pathlib import Path

from crabster_plan.model.robot import Robot, load_robot_yaml


def load_robot(path: str | Path) -> Robot:
    """Read and validate a robot file, or a URDF (``.urdf``) with its sidecar (:func:`~crabster_plan.model.urdf.
    load_urdf`). Raises :class:`~crabster_plan.io.errors.InputError` naming file, key path and expectation."""
    if Path(path).suffix.lower() == ".urdf":
        from crabster_plan.model.urdf import load_urdf  # it imports yourdfpy (and trimesh): only for a URDF

        return load_urdf(path)
    return load_robot_yaml(path)
