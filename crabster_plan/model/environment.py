"""The environment a problem's body-frame model sees: water and gravity rotated into the body frame once.

MODEL.md §1: a current ``v_c`` is given in the world frame; the body has an attitude ``R`` (world <- body,
fixed-axis roll-pitch-yaw ``rpy_deg``); every vector that enters the body-frame model is rotated once, here:
``flow = R^T v_c`` [m/s] (the water's velocity relative to the still body, body frame) and
``gravity = R^T (0, 0, -g)`` [m/s^2]. A body that moves with velocity ``U`` (body frame) sees
``flow - U`` (:meth:`Environment.relative_flow`).

Every problem kind reads its ``fluid`` and ``body`` blocks through :func:`parse_environment` and passes the
:class:`Environment` down; nothing else rotates a current or gravity.

A current in the horizontal plane is named by a heading or a bearing (degrees, from +x towards +y, the world
frame of a level body): :func:`current_vector` flows TOWARDS a heading, :func:`current_from` comes FROM a
bearing (the form problem files use: 0 = from ahead, +x; 90 = from the left, +y), :func:`bearing_from` turns
the one into the other.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from crabster_plan.io.schema import Node
from crabster_plan.model.constants import DEG, G0
from crabster_plan.model.robot import Fluid, Robot, rpy_matrix

IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def current_vector(speed: float, towards_deg: float) -> np.ndarray:
    """The horizontal current [m/s, world] of ``speed`` flowing TOWARDS the heading ``towards_deg`` (0 = along
    +x, i.e. the water comes from behind; 90 = towards +y, from the right side)."""
    a = towards_deg * DEG
    return np.array([speed * math.cos(a), speed * math.sin(a), 0.0])


def current_from(speed: float, from_deg: float) -> np.ndarray:
    """The horizontal current [m/s, world] of ``speed`` coming FROM the bearing ``from_deg`` (0 = from ahead,
    +x, so it flows towards -x; 90 = from the left, +y): ``current_vector(speed, from_deg + 180)``."""
    return current_vector(speed, from_deg + 180.0)


def bearing_from(towards_deg: float) -> float:
    """The bearing [deg, 0..360) a current comes from, given the heading [deg] it flows towards."""
    return round((towards_deg - 180.0) % 360.0, 9) % 360.0


@dataclass(frozen=True)
class Environment:
    """Water and gravity of one problem.

    ``density`` [kg/m^3]; ``current_world`` [m/s, world frame]; ``rotation`` R (world <- body) of the body's
    attitude; ``g`` [m/s^2] the magnitude of gravity (world -z).
    """

    density: float = 1025.0
    current_world: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple[tuple[float, float, float], ...] = IDENTITY
    g: float = G0

    @property
    def flow(self) -> np.ndarray:
        """(3,) [m/s, body frame] the water's velocity relative to the still body, ``R^T v_c``."""
        return np.asarray(self.rotation, float).T @ np.asarray(self.current_world, float)

    @property
    def gravity(self) -> np.ndarray:
        """(3,) [m/s^2, body frame] ``R^T (0, 0, -g)``."""
        return np.asarray(self.rotation, float).T @ np.array([0.0, 0.0, -self.g])

    def relative_flow(self, body_velocity) -> np.ndarray:
        """[m/s, body frame] the flow a body moving at ``body_velocity`` (body frame, (3,) or (3, K)) sees."""
        U = np.asarray(body_velocity, float)
        return (self.flow[:, None] if U.ndim == 2 else self.flow) - U

    @classmethod
    def of_robot(cls, robot: Robot, rpy_deg=(0.0, 0.0, 0.0), g: float = G0) -> Environment:
        """The robot file's fluid with the body at attitude ``rpy_deg`` [deg]."""
        R = rpy_matrix(*(a * DEG for a in rpy_deg))
        return cls(robot.fluid.density, tuple(float(v) for v in robot.fluid.current),
                   tuple(tuple(float(v) for v in row) for row in R), float(g))


def parse_environment(node: Node, robot: Robot) -> tuple[Robot, Environment]:
    """The ``fluid`` block (``density_kg_m3``, ``current_m_s`` world frame; overrides the robot file's) and the
    ``body`` block (attitude ``rpy_deg``, ``gravity_m_s2``) of a problem file: the robot with its fluid
    replaced, and the :class:`Environment` (MODEL.md §1, §6)."""
    fl = node.child("fluid", None)
    if fl is not None:
        robot = dataclasses.replace(robot, fluid=Fluid(fl.number("density_kg_m3", robot.fluid.density, positive=True),
                                                       fl.vector("current_m_s", 3, robot.fluid.current)))
        fl.finish()
    rpy, g = (0.0, 0.0, 0.0), G0
    body = node.child("body", None)
    if body is not None:
        rpy = body.vector("rpy_deg", 3, rpy)
        g = body.number("gravity_m_s2", G0, min=0.0)
        body.finish()
    return robot, Environment.of_robot(robot, rpy, g)
