"""The environment a problem's body-frame model sees: water and gravity rotated into the body frame once.

MODEL.md §1: a current ``v_c`` is given in the world frame; the body has an attitude ``R`` (world <- body,
fixed-axis roll-pitch-yaw ``rpy_deg``); every vector that enters the body-frame model is rotated once, here:
``flow = R^T v_c`` [m/s] (the water's velocity relative to the still body, body frame) and
``gravity = R^T (0, 0, -g)`` [m/s^2]. A body that moves with velocity ``U`` (body frame) sees
``flow - U`` (:meth:`Environment.relative_flow`).

Every problem kind reads its ``fluid`` and ``body`` blocks through :func:`parse_environment` (a gait, whose
``body`` block is the body's motion and whose current is named by a bearing, its ``fluid`` block through
:func:`parse_fluid`) and passes the :class:`Environment` down; nothing else rotates a current or gravity.

A current in the horizontal plane is named by a heading or a bearing (degrees, from +x towards +y, the world
frame of a level body): :func:`current_vector` flows TOWARDS a heading, :func:`current_from` comes FROM a
bearing (the form problem files use: 0 = from ahead, +x; 90 = from the left, +y), :func:`bearing_from` turns
the one into the other.

**Current profile** (MODEL.md §1). The CR6000 walks inside the bottom boundary layer, so the current may vary
with the height ``h`` above the problem's seabed plane (:class:`CurrentProfile`, the ``fluid.profile`` block):
``uniform`` ``U(h) = U``; ``power_law`` ``U(h) = U (h/h_ref)^alpha`` (``alpha = 1/7`` by default, 1 gives a
linear shear); ``log_law`` ``U(h) = U ln(h/z0) / ln(h_ref/z0)`` with roughness length ``z0``, zero below ``z0``.
``current_m_s`` is the current at the reference height ``h_ref``. The profile scales the current only: a body
moving at ``U`` through the water column sees ``f(h) v_c - U`` at a point ``h`` above the seabed
(:class:`WaterColumn`). The water column is steady in the body frame, which holds for a body at rest or moving
parallel to the seabed.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import casadi as ca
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


PROFILE_KINDS = ("uniform", "power_law", "log_law")
HEIGHT_SMOOTHING = 1e-3
"""[m] ``h_+ = (h + sqrt(h^2 + delta^2)) / 2``: the profiles see a smooth positive height, so a point at or below
the seabed gets no current and the NLPs a finite derivative there (changes ``h`` by ``delta^2 / 4h``, 2.5e-7 m at
1 m)."""


@dataclass(frozen=True)
class CurrentProfile:
    """How the current varies with the height ``h`` [m] above the seabed (module docstring).

    ``kind`` in :data:`PROFILE_KINDS`; ``reference_height`` ``h_ref`` [m] where the current is the given one;
    ``exponent`` ``alpha`` of the power law; ``roughness`` ``z0`` [m] of the log law.
    """

    kind: str = "uniform"
    reference_height: float = 1.0
    exponent: float = 1.0 / 7.0
    roughness: float = 0.01

    @property
    def uniform(self) -> bool:
        return self.kind == "uniform"

    def factor(self, h):
        """``U(h) / U`` for a height ``h`` [m] (float, numpy array or CasADi expression)."""
        if self.uniform:
            return 1.0 + 0.0 * h
        sym = isinstance(h, (ca.SX, ca.MX))
        sqrt, log, fmax = (ca.sqrt, ca.log, ca.fmax) if sym else (np.sqrt, np.log, np.maximum)
        hp = 0.5 * (h + sqrt(h * h + HEIGHT_SMOOTHING**2))
        if self.kind == "power_law":
            return (hp / self.reference_height) ** self.exponent
        z0 = self.roughness
        return fmax(log(fmax(hp, z0) / z0), 0.0) / math.log(self.reference_height / z0)


UNIFORM = CurrentProfile()
"""The uniform current (no profile)."""


@dataclass(frozen=True)
class WaterColumn:
    """The current's profile as one leg model sees it (body frame): ``current`` [m/s] the current at the
    reference height, ``bed_normal`` the seabed's upward unit normal, ``origin_height`` [m] the body origin's
    height above the seabed. The water at a body-frame point ``p`` moves ``flow + (f(h) - 1) current`` relative
    to the body, ``h = bed_normal . p + origin_height``, ``flow`` the relative flow at the reference height."""

    profile: CurrentProfile
    current: tuple[float, float, float]
    bed_normal: tuple[float, float, float] = (0.0, 0.0, 1.0)
    origin_height: float = 1.0

    def height(self, p):
        """Height [m] above the seabed of a body-frame point ``p``."""
        n = self.bed_normal
        return n[0] * p[0] + n[1] * p[1] + n[2] * p[2] + self.origin_height

    def seen_from(self, rotation, origin) -> WaterColumn:
        """The same water column in a frame with ``rotation`` (body <- frame) and ``origin`` [m, body frame]
        (a leg's base frame)."""
        Rt = np.asarray(rotation, float).T
        n = np.asarray(self.bed_normal, float)
        return WaterColumn(self.profile, tuple(float(v) for v in Rt @ np.asarray(self.current, float)),
                           tuple(float(v) for v in Rt @ n), float(n @ np.asarray(origin, float) + self.origin_height))

    def excess(self, p):
        """``(f(h(p)) - 1) current`` [m/s, body frame]: what the profile adds to the reference flow at ``p``."""
        k = self.profile.factor(self.height(p)) - 1.0
        c = self.current
        if isinstance(k, (ca.SX, ca.MX)):
            return k * (c if isinstance(c, (ca.SX, ca.MX)) else ca.DM(c))
        return np.multiply.outer(np.asarray(c, float), k) if np.ndim(k) else k * np.asarray(c, float)

    def flow_at(self, flow, p):
        """The flow [m/s, body frame] at the body-frame point ``p``: ``flow`` (the reference flow, the current at
        the reference height relative to the body: a CasADi vector, a 3-vector, or 3 x N columns) plus what the
        profile adds there (:meth:`excess`). The body's drag sees it at its centre of pressure."""
        extra = self.excess(p)
        if isinstance(flow, (ca.SX, ca.MX)):
            return flow + (extra if isinstance(extra, (ca.SX, ca.MX)) else ca.DM(extra))
        flow = np.asarray(flow, float)
        return flow + (extra[:, None] if flow.ndim == 2 else extra)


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
    profile: CurrentProfile = CurrentProfile()

    @property
    def flow(self) -> np.ndarray:
        """(3,) [m/s, body frame] the water's velocity relative to the still body, ``R^T v_c``."""
        return np.asarray(self.rotation, float).T @ np.asarray(self.current_world, float)

    @property
    def gravity(self) -> np.ndarray:
        """(3,) [m/s^2, body frame] ``R^T (0, 0, -g)``."""
        return np.asarray(self.rotation, float).T @ np.array([0.0, 0.0, -self.g])

    def water_column(self, origin_height: float, bed_normal=(0.0, 0.0, 1.0)) -> WaterColumn | None:
        """The :class:`WaterColumn` of this environment above a seabed ``origin_height`` [m] below the body origin
        (upward normal ``bed_normal``, body frame); None for a uniform current."""
        if self.profile.uniform:
            return None
        return WaterColumn(self.profile, tuple(float(v) for v in self.flow),
                           tuple(float(v) for v in bed_normal), float(origin_height))

    def relative_flow(self, body_velocity) -> np.ndarray:
        """[m/s, body frame] the flow a body moving at ``body_velocity`` (body frame, (3,) or (3, K); or a 3 x 1
        CasADi expression, giving one) sees."""
        if isinstance(body_velocity, (ca.SX, ca.MX)):
            return ca.DM(self.flow) - body_velocity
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
    robot, profile = parse_fluid(node, robot)
    rpy, g = (0.0, 0.0, 0.0), G0
    body = node.child("body", None, doc="the body's attitude")
    if body is not None:
        rpy = body.vector("rpy_deg", 3, rpy, doc="roll, pitch, yaw of the body in the world (fixed-axis x-y-z); "
                          "rotates the current and gravity into the body frame")
        g = body.number("gravity_m_s2", G0, min=0.0, doc="gravitational acceleration")
        body.finish()
    return robot, dataclasses.replace(Environment.of_robot(robot, rpy, g), profile=profile)


def parse_fluid(node: Node, robot: Robot, current: bool = True) -> tuple[Robot, CurrentProfile]:
    """The ``fluid`` block of a problem file: ``density_kg_m3``, with ``current`` the world-frame
    ``current_m_s`` (both over the robot file's fluid), and the ``profile`` (:func:`parse_profile`). Returns the
    robot with its fluid replaced and the profile. Kinds that name their current otherwise (a gait's ``current:
    {speed_m_s, from_deg}``) read it without ``current``, so that a current cannot be given twice."""
    fl = node.child("fluid", None, doc="the water (overrides the robot file's fluid)")
    if fl is None:
        return robot, CurrentProfile()
    density = fl.number("density_kg_m3", robot.fluid.density, positive=True, doc="water density",
                        default_doc="the robot file's")
    vc = robot.fluid.current
    if current:
        vc = fl.vector("current_m_s", 3, vc, default_doc="the robot file's",
                       doc="current, world frame (at the profile's reference height)")
    robot = dataclasses.replace(robot, fluid=Fluid(density, vc))
    profile = parse_profile(fl.child("profile", None, doc="the current's profile over the seabed (default uniform)"))
    fl.finish()
    return robot, profile


def require_seabed(node: Node, environment: Environment, seabed_z: float | None, key: str) -> None:
    """A non-uniform current profile is measured from the problem's seabed: one line naming ``key`` if the
    problem has none."""
    if not environment.profile.uniform and seabed_z is None:
        raise node.error(f"a {environment.profile.kind} current profile (fluid.profile) is measured from the "
                         f"seabed; give {key}", "fluid")


def parse_profile(node: Node | None) -> CurrentProfile:
    """The ``fluid.profile`` block: ``kind`` (:data:`PROFILE_KINDS`), ``reference_height_m``, ``exponent``
    (power law), ``roughness_m`` (log law, below the reference height)."""
    if node is None:
        return CurrentProfile()
    kind = node.string("kind", choices=PROFILE_KINDS, doc="uniform, power law (u ~ z^exponent) or log law "
                       "(u ~ ln(z/roughness)), scaled to the current at the reference height")
    if kind == "uniform":
        node.finish()
        return CurrentProfile()
    h_ref = node.number("reference_height_m", 1.0, positive=True, doc="height above the seabed where the "
                        "current is current_m_s")
    exponent, z0 = 1.0 / 7.0, 0.01
    if kind == "power_law":
        exponent = node.number("exponent", exponent, positive=True, max=1.0, doc="power-law exponent",
                               default_doc="1/7")
    else:
        z0 = node.number("roughness_m", z0, positive=True, max=h_ref / 1.5, form="number in (0, "
                         "reference_height_m / 1.5]", doc="log-law roughness length")
    node.finish()
    return CurrentProfile(kind, h_ref, exponent, z0)
