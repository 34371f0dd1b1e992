"""Walking-gait problems: YAML -> validated, frozen :class:`GaitProblem` (units converted here only).

A gait problem names a robot file (with a ``body:`` block) and the legs that walk (all by default), the contact
pattern (a named pattern of :mod:`crabster_plan.gait.schedule` or per leg a duty factor and phase offset), the
cycle period (fixed or free), the mean speed over the ground or the stride along a heading, the seabed (a flat
plane with friction), the current, the objective terms with weights, the constraints, the transcription and the
solver. Every key: ``docs/problem-files.md`` (``crabster-plan schema gait``).

Frames: the world frame has its origin on the seabed plane under the body's initial position, z up, x along
the body's x axis at zero yaw; ``heading`` is the direction of travel in the world's x-y plane (0 = the body's
forward direction, 90 = to its left: crabs walk sideways). The current comes FROM ``from_deg`` (0 = from ahead,
the water flows towards -x; 90 = from the left), as in stance problems.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from crabster_plan.model.environment import Environment
from crabster_plan.model.hydrodynamics import Quadrature
from crabster_plan.model.robot import Leg, Robot
from crabster_plan.gait.schedule import LegPhase

# objective terms of a gait (weights >= 0; the objective is their weighted sum of period means, each scaled by
# its reference so that weights of 1 are comparable)
OBJECTIVE_TERMS = ("cost_of_transport", "drag_power", "friction", "effort")


@dataclass(frozen=True)
class GaitProblem:
    """A validated gait problem; SI units and radians throughout."""

    file: str
    file_sha256: str
    name: str
    description: str
    robot: Robot
    legs: tuple[Leg, ...]  # the walking legs, in the robot file's order
    pattern: str | None  # named pattern, or None for per-leg duty / phase
    phases: tuple[LegPhase, ...]  # per walking leg
    environment: Environment  # density, current (world frame, at the profile's reference height), gravity
    period: float | None  # fixed cycle period [s]
    period_bounds: tuple[float, float] | None  # free period [s]
    speed: float | None  # mean speed over the ground [m/s] (exactly one of speed, stride)
    stride: float | None  # advance per cycle [m]
    heading: float  # direction of travel [rad], world x-y plane, from the body's x axis
    body_height: float  # nominal height of the body origin above the seabed [m] (guess and nominal stance)
    height_bounds: tuple[float, float]  # body origin's height above the seabed [m]
    attitude_bound: float  # largest |roll|, |pitch| [rad]
    yaw_bound: float  # largest |yaw| [rad]
    reach: float  # nominal horizontal distance foot - hip [m] (guess and baseline)
    friction: float  # mu, foot-seabed
    min_normal_force: float  # f_z >= this on a stance foot [N]
    clearance: float  # swing foot's least apex height above the seabed [m]
    leg_clearance: float  # every other leg point above the seabed by this [m]
    near_bed_band: float | None  # [m] the band above the seabed where the feet's vertical speed is bounded
    near_bed_speed: float | None  # [m/s]
    body_clearance: float | None  # leg points (from the second link on) outside the body's box by this [m]
    foot_distance: float | None  # least distance between the feet of neighbouring legs [m]
    torque_margin: float
    speed_margin: float
    q_bounds: dict  # leg name -> ((n,), (n,)) [rad]
    velocity_bounds: dict  # leg name -> (n,) [rad/s]
    torque_bounds: dict  # leg name -> (n,) [N m]
    objective: dict  # term -> weight (OBJECTIVE_TERMS)
    scheme: str
    intervals: int
    eps: float  # [m/s] speed smoothing in the NLP
    quadrature: Quadrature  # the NLP's strip quadrature
    ipopt: dict = field(default_factory=dict)
    limit_tol: float = 1e-3
    samples_per_interval: int = 8
    baseline: bool = True  # evaluate the textbook tripod at the same speed and period
    endurance: tuple[float, float] | None = None  # (max head current [m/s], tolerance [m/s]) for the bisection

    @property
    def direction(self) -> np.ndarray:
        """(3,) unit direction of travel, world frame."""
        return np.array([np.cos(self.heading), np.sin(self.heading), 0.0])

    @property
    def free_period(self) -> bool:
        return self.period is None

    @property
    def leg_names(self) -> list[str]:
        return [leg.name for leg in self.legs]
