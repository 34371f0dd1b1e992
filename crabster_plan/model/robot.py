"""Robot description: YAML -> validated, frozen dataclasses (MODEL.md §1-2, §6, §10).

Units are converted here and only here: every field below is SI (m, kg, rad, s). The YAML names carry
their units (``a_m``, ``alpha_deg``); angles in degrees become radians on reading.

A robot file holds a fluid and one or more legs. A leg is a base pose in the body frame and a chain of
joints, each in standard Denavit-Hartenberg form (MODEL.md §1)::

    A_i = Rz(theta_i + q_i) Tz(d_i + q_i [prismatic]) Tx(a_i) Rx(alpha_i)

or as a **general joint**, as URDF writes one: a fixed origin ``O_i`` (``origin: {xyz_m, rpy_deg}`` in the
robot file), a unit axis ``k_i`` in the joint frame after the origin (``axis: [x, y, z]``), and the motion
about / along it::

    A_i = O_i · Rot(k_i, q_i) · P_i        (prismatic: Trans(k_i q_i))

``P_i`` (``Joint.link_offset``, identity unless the joint comes from a URDF whose link frames follow the
moving frame through fixed joints, :mod:`crabster_plan.model.urdf`) is a fixed part after the motion; a DH
row is the general joint ``O = I``, ``k = z``, ``P = Rz(theta) Tz(d) Tx(a) Rx(alpha)``
(:func:`joint_parts`). Either way frame i (the *link frame* of joint i's link) is ``T_{i-1} A_i(q_i)``, and
**the link's segments, centre of mass, inertia and centre of buoyancy are given in that link frame**; the
joint's axis in the leg base frame is ``R_{i-1} O_R k_i`` through the point ``o_{i-1} + R_{i-1} O_t`` (for a
DH row: ``z_{i-1}`` through ``o_{i-1}``), which is what kinematics and dynamics use
(:class:`crabster_plan.model.kinematics.Frames`). The foot is the origin of the last link frame.

Each joint carries the link it moves. A link is zero or more straight slender *segments*, each given by its
two end points in the link's own frame, a cross-section and hydrodynamic coefficient models (MODEL.md §2).
A leg entry may instead name another robot file (``file:``) whose single leg it places at its own base pose,
which is how the whole CR6000 reuses its leg files.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from crabster_plan.io.errors import InputError
from crabster_plan.io.schema import Node, load_yaml
from crabster_plan.model.constants import DEG

AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


@dataclass(frozen=True)
class Coefficient:
    """A 2-D section coefficient as a function of the angle of attack sigma (MODEL.md §4).

    ``model`` is one of
      - ``constant``: ``value``;
      - ``cylinder``: a circular cylinder at subcritical Reynolds number, ``value`` (default 1.2);
      - ``flat_plate``: thin plate / thin ellipse, ``C_D = C_N sin^2 sigma``, ``C_L = C_N sin sigma cos sigma``
        with ``C_N = value`` (default 1.98, Hoerner's normal-force coefficient of a flat plate);
      - ``table``: a periodic table, ``sigma`` [rad] and ``values``, period ``period`` [rad], interpolated by a
        trigonometric series (smooth and periodic; exact at equally spaced nodes).
    """

    model: str
    value: float = 0.0
    sigma: tuple[float, ...] = ()
    values: tuple[float, ...] = ()
    period: float = math.pi


@dataclass(frozen=True)
class Section:
    """A cross-section of a slender segment (MODEL.md §2, §6).

    shape ``circle`` has ``major = minor = d``. ``ellipse`` and ``flat`` have major/minor axes [m]
    (``major_m``, ``minor_m``, full widths, not semi-axes). ``major_axis`` is the unit major-axis direction in
    the link frame (already rotated by ``sigma_0`` about the segment axis, eq. (21)).

    **The solid of every non-circular section is the ellipse with these axes**, for ``flat`` as for
    ``ellipse``: area ``pi/4 d_m d_n`` (volume, mass from ``material_density_kg_m3``, buoyancy, inertia of
    :func:`crabster_plan.model.inertia.segment_solid`) and the ellipse's added masses (Newman §4.13, the
    formulas of :func:`crabster_plan.model.inertia.section_added_mass`, which assume that shape). A
    rectangular plate of the same ``d_m x d_n`` has 4/pi = 1.27 times the area (the ellipse is 21 % less);
    give ``volume_m3`` (and mass data) on the link to model one. ``flat`` differs from ``ellipse`` only in
    its default drag and lift models (``flat_plate``: thin-plate coefficients).
    """

    shape: str
    major: float
    minor: float
    major_axis: tuple[float, float, float]
    drag: Coefficient
    lift: Coefficient | None
    drag_width: float  # d_ref for C_D [m] (the paper's d_p)
    lift_width: float  # d_ref for C_L [m] (the paper's d_m)
    added_mass_coefficient: float = 1.0
    moment: Coefficient | None = None  # C_M(sigma) of the centre-of-pressure moment about the axis (optional)
    moment_width: float = 0.0  # d_ref for C_M [m] (the chord)

    @property
    def circular(self) -> bool:
        return self.shape == "circle"


@dataclass(frozen=True)
class Segment:
    """A straight slender segment from ``start`` to ``end`` [m], both in its link's frame."""

    start: tuple[float, float, float]
    end: tuple[float, float, float]
    section: Section

    @property
    def length(self) -> float:
        return float(np.linalg.norm(np.subtract(self.end, self.start)))

    @property
    def axis(self) -> np.ndarray:
        d = np.subtract(self.end, self.start)
        return d / np.linalg.norm(d)


@dataclass(frozen=True)
class Inertia:
    """Rigid-body data of a link, in the link frame: mass [kg], centre of mass [m], inertia about the centre
    of mass [kg m^2] (3x3, row major), volume [m^3] and centre of buoyancy [m] (``None``: from segments)."""

    mass: float
    com: tuple[float, float, float]
    inertia: tuple[tuple[float, float, float], ...]
    volume: float | None = None
    cob: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class Limits:
    lower: float | None = None  # [rad] or [m]
    upper: float | None = None
    velocity: float | None = None  # [rad/s] or [m/s]
    torque: float | None = None  # [N m] or [N]


@dataclass(frozen=True)
class Actuator:
    """A motor through a gear (MODEL.md §9). Motor-side values; SI units.

    ``gear_ratio`` G (motor turns per joint turn), ``efficiency`` eta of the gear, motor ``peak_torque`` and
    ``continuous_torque`` [N m], ``stall_torque`` [N m] of the torque-speed line (default: the peak torque),
    ``no_load_speed`` [rad/s], and optionally ``torque_constant`` k_t [N m/A] and ``resistance`` R [ohm]
    of the winding for current and copper loss. ``regeneration`` (robot file ``regeneration: true|false``,
    default true): whether the drive can feed braking power back to the supply (MODEL.md §9); a drive that
    cannot dissipates it, so its electrical power never falls below the copper loss.
    """

    gear_ratio: float
    efficiency: float
    peak_torque: float
    continuous_torque: float
    no_load_speed: float
    stall_torque: float
    torque_constant: float | None = None
    resistance: float | None = None
    regeneration: bool = True

    @property
    def joint_peak_torque(self) -> float:
        """``G eta tau_peak`` [N m]."""
        return self.gear_ratio * self.efficiency * self.peak_torque

    @property
    def joint_stall_torque(self) -> float:
        return self.gear_ratio * self.efficiency * self.stall_torque

    @property
    def joint_no_load_speed(self) -> float:
        """``omega_nl / G`` [rad/s]."""
        return self.no_load_speed / self.gear_ratio


@dataclass(frozen=True)
class Joint:
    """One joint and the link it moves: a DH row (``theta``/``alpha`` [rad], ``d``/``a`` [m]; ``origin`` None)
    or a general joint (module docstring): ``origin`` the fixed 4x4 transform parent link frame <- joint frame
    [m], ``axis`` the unit joint axis in the joint frame, ``link_offset`` the fixed 4x4 transform moving joint
    frame <- link frame (None: identity); a general joint has ``theta = d = a = alpha = 0``."""

    name: str
    type: str  # "revolute" | "prismatic"
    theta: float
    d: float
    a: float
    alpha: float
    segments: tuple[Segment, ...]
    inertia: Inertia | None = None
    material_density: float | None = None  # [kg/m^3], derive mass from segments when no inertia is given
    limits: Limits = field(default_factory=Limits)
    actuator: Actuator | None = None
    origin: tuple[tuple[float, ...], ...] | None = None
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    link_offset: tuple[tuple[float, ...], ...] | None = None

    @classmethod
    def general(cls, name: str, type: str = "revolute", xyz=(0.0, 0.0, 0.0), rpy=None, rotation=None,
                axis=(0.0, 0.0, 1.0), segments: tuple[Segment, ...] = (), **link) -> Joint:
        """A general joint (module docstring) from its origin, ``xyz`` [m] and either ``rpy`` [rad] (URDF's
        roll-pitch-yaw, :func:`rpy_matrix`) or a 3x3 ``rotation``, and its ``axis`` (any non-zero length: made
        unit). ``link`` takes the other fields (``inertia``, ``limits``, ``actuator``, ...)."""
        if rpy is not None and rotation is not None:
            raise ValueError("give rpy or rotation, not both")
        R = rpy_matrix(*rpy) if rpy is not None else rotation
        k = np.asarray(axis, float)
        if not np.linalg.norm(k) > 1e-9:
            raise ValueError(f"joint {name}: the axis must be non-zero, got {list(k)}")
        origin = tuple(map(tuple, homogeneous(xyz, R)))
        return cls(name=name, type=type, theta=0.0, d=0.0, a=0.0, alpha=0.0, segments=tuple(segments),
                   origin=origin, axis=tuple(float(v) for v in k / np.linalg.norm(k)), **link)

    @property
    def is_dh(self) -> bool:
        """Whether the joint is a DH row (its axis is the z axis of the previous frame, through its origin)."""
        return self.origin is None

    @property
    def torque_limit(self) -> float | None:
        """Joint torque bound [N m]: the tighter of ``limits.torque`` and the actuator's peak."""
        vals = [v for v in (self.limits.torque, self.actuator.joint_peak_torque if self.actuator else None)
                if v is not None]
        return min(vals) if vals else None

    @property
    def velocity_limit(self) -> float | None:
        """Joint speed bound [rad/s]: the tighter of ``limits.velocity`` and the no-load speed."""
        vals = [v for v in (self.limits.velocity, self.actuator.joint_no_load_speed if self.actuator else None)
                if v is not None]
        return min(vals) if vals else None


@dataclass(frozen=True)
class Leg:
    """A serial leg. ``base_xyz`` [m] and ``base_rotation`` (3x3, body <- leg base) place it on the body."""

    name: str
    joints: tuple[Joint, ...]
    base_xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    base_rotation: tuple[tuple[float, ...], ...] = ((1.0, 0, 0), (0, 1.0, 0), (0, 0, 1.0))

    @property
    def dof(self) -> int:
        return len(self.joints)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    def position_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper joint position limits (dof,) [rad or m]; ``-inf``/``+inf`` where the robot file
        gives none (the one meaning of a missing limit: the joint is free)."""
        lo = np.array([-np.inf if j.limits.lower is None else j.limits.lower for j in self.joints], float)
        hi = np.array([np.inf if j.limits.upper is None else j.limits.upper for j in self.joints], float)
        return lo, hi


@dataclass(frozen=True)
class Body:
    """The robot's body (the frame the legs hang from), body frame, SI.

    ``mass`` [kg] at ``com`` [m]; ``volume`` [m^3] displaced (buoyancy ``rho V g`` at ``cob``); ``size`` [m]
    the box lengths along body x, y, z that give the projected areas ``A_x = size_y size_z`` (and so on);
    ``drag_coefficients`` per body axis on those areas; ``added_mass`` [kg] per body axis for translation;
    the drag acts at ``centre_of_pressure`` [m]. The drag model is the quadratic, axis-by-axis one of
    marine vehicles (:mod:`crabster_plan.model.body`).
    """

    mass: float
    com: tuple[float, float, float]
    volume: float
    cob: tuple[float, float, float]
    size: tuple[float, float, float]
    drag_coefficients: tuple[float, float, float]
    added_mass: tuple[float, float, float]
    centre_of_pressure: tuple[float, float, float]

    @property
    def areas(self) -> tuple[float, float, float]:
        """Projected areas [m^2] normal to body x, y and z."""
        a, b, c = self.size
        return (b * c, a * c, a * b)


@dataclass(frozen=True)
class Fluid:
    density: float = 1025.0  # [kg/m^3]
    current: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [m/s], world frame


JOINT_ID_SEP = "__"  # between a leg's name and its joint's in robot-wide joint names (Robot.joint_ids)


@dataclass(frozen=True)
class Robot:
    name: str
    legs: tuple[Leg, ...]
    fluid: Fluid
    source: str = ""
    description: str = ""
    file: str | None = None
    body: Body | None = None

    def joint_ids(self, leg_name: str) -> tuple[str, ...]:
        """The robot-wide names of leg ``leg_name``'s joints, as the URDF export and the ROS 2 / MCAP trajectories
        name them (one rule, so a controller loaded with the exported URDF knows the exported trajectories'
        joints): the joint's own name on a one-leg robot, else ``<leg>__<joint>`` (``rear_left__hip_yaw``: a
        ``/`` is not a valid name in every tool, and the double underscore splits back into leg and joint)."""
        leg = self.leg(leg_name)
        if len(self.legs) == 1:
            return leg.joint_names
        return tuple(f"{leg.name}{JOINT_ID_SEP}{j}" for j in leg.joint_names)

    def leg(self, name: str | None = None) -> Leg:
        """The leg called ``name``; without a name, the only leg (error if the robot has several)."""
        if name is None:
            if len(self.legs) != 1:
                names = ", ".join(leg.name for leg in self.legs)
                raise InputError(self.file, "legs", f"the robot has several legs ({names}); name one")
            return self.legs[0]
        for leg in self.legs:
            if leg.name == name:
                return leg
        names = ", ".join(leg.name for leg in self.legs)
        raise InputError(self.file, "legs", f"no leg called {name!r}; the legs are {names}")


# --------------------------------------------------------------------------------------------------------
# parsing
# --------------------------------------------------------------------------------------------------------

def canonical_leg(leg: Leg) -> Leg:
    """The leg with its base at the body origin, unrotated: its 'body frame' is its base frame. Legs of one leg
    file then share one model graph, with their base poses applied around it (the NLPs' leg functions)."""
    return dataclasses.replace(leg, name=f"{leg.name}_canonical", base_xyz=(0.0, 0.0, 0.0),
                               base_rotation=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)))


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """``Rz(yaw) Ry(pitch) Rx(roll)`` [rad]: fixed-axis x-y-z roll-pitch-yaw."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def homogeneous(xyz=(0.0, 0.0, 0.0), R=None) -> np.ndarray:
    """4x4 homogeneous transform of a translation ``xyz`` [m] and a rotation ``R`` (3x3, None: identity)."""
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = np.asarray(R, float)
    T[:3, 3] = np.asarray(xyz, float)
    return T


def dh_fixed(joint: Joint) -> np.ndarray:
    """``Rz(theta) Tz(d) Tx(a) Rx(alpha)`` (4x4): the fixed part of a DH row, after its joint motion."""
    ct, st, ca, sa = (math.cos(joint.theta), math.sin(joint.theta), math.cos(joint.alpha),
                      math.sin(joint.alpha))
    return np.array([[ct, -st * ca, st * sa, joint.a * ct], [st, ct * ca, -ct * sa, joint.a * st],
                     [0, sa, ca, joint.d], [0, 0, 0, 1.0]])


def joint_parts(joint: Joint) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(O, k, P)`` with ``A(q) = O · motion(k, q) · P`` (module docstring): origin (4x4), unit axis (3,) in
    the joint frame, link offset (4x4). A DH row gives ``(I, z, Rz(theta) Tz(d) Tx(a) Rx(alpha))``."""
    if joint.is_dh:
        return np.eye(4), np.array([0.0, 0.0, 1.0]), dh_fixed(joint)
    P = np.eye(4) if joint.link_offset is None else np.asarray(joint.link_offset, float)
    return np.asarray(joint.origin, float), np.asarray(joint.axis, float), P


def axis_rotation(k, q: float) -> np.ndarray:
    """Rotation by ``q`` [rad] about the unit axis ``k`` (Rodrigues), 3x3."""
    k = np.asarray(k, float)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(q) * K + (1 - math.cos(q)) * K @ K


def matrix_rpy(R) -> tuple[float, float, float]:
    """Roll, pitch, yaw [rad] of a rotation matrix, the inverse of :func:`rpy_matrix` (URDF's convention)."""
    R = np.asarray(R, float)
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if math.hypot(R[0, 0], R[1, 0]) < 1e-12:  # gimbal lock: put the whole turn in the roll
        return math.atan2(-R[1, 2], R[1, 1]), pitch, 0.0
    return math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0])


def load_robot_yaml(path: str | Path) -> Robot:
    """Read and validate a robot file (YAML). Raises :class:`InputError` naming file, key path and expectation.
    :func:`crabster_plan.model.robot_file.load_robot` reads either form (this or a URDF with its sidecar)."""
    path = Path(path)
    node = Node(load_yaml(path), str(path))
    return _parse_robot(node, path, depth=0)


def _parse_robot(node: Node, path: Path, depth: int) -> Robot:
    name = node.string("name", doc="the robot's name")
    source = node.string("source", "", doc="where the data come from (free text)")
    description = node.string("description", "", doc="free text")
    fluid = _parse_fluid(node)
    body_node = node.child("body", None, doc="the body the legs hang from (needed by stance problems and strokes "
                           "that move the body)")
    body = _parse_body(body_node) if body_node is not None else None
    legs = []
    for leg_node in node.children("legs", doc="the legs, each a serial chain from the body"):
        legs.append(_parse_leg(leg_node, path, depth))
    names = [leg.name for leg in legs]
    for i, n in enumerate(names):
        if n in names[:i]:
            raise node.error(f"leg names must be unique, {n!r} appears twice", f"legs[{i}].name")
    node.finish()
    return Robot(name=name, legs=tuple(legs), fluid=fluid, source=source, description=description,
                 file=str(path), body=body)


def _parse_fluid(node: Node) -> Fluid:
    fluid_node = node.child("fluid", None, doc="the water the robot is in (problems may override it)")
    if fluid_node is None:
        return Fluid()
    fluid = Fluid(density=fluid_node.number("density_kg_m3", 1025.0, positive=True, doc="water density"),
                  current=fluid_node.vector("current_m_s", 3, (0.0, 0.0, 0.0),
                                                    doc="current, world frame"))
    fluid_node.finish()
    return fluid


def _parse_body(node: Node, mass: float | None = None, com: tuple[float, float, float] | None = None) -> Body:
    """The ``body`` block; ``mass`` [kg] and ``com`` [m] are the defaults of ``mass_kg`` and ``centre_of_mass_m``
    (a URDF's base link gives them; a robot file must give the mass)."""
    size = node.vector("size_m", 3, positive=True, doc="box lengths along body x, y, z (projected areas of the "
                       "drag)")
    centre = node.vector("centre_of_pressure_m", 3, (0.0, 0.0, 0.0), doc="where the body's drag acts, body frame")
    com = node.vector("centre_of_mass_m", 3, (0.0, 0.0, 0.0) if com is None else com, doc="body frame")
    body = Body(mass=node.number("mass_kg", *(() if mass is None else (mass,)), positive=True,
                                 doc="the body's mass (without the legs)"), com=com,
                volume=node.number("volume_m3", 0.0, min=0.0, doc="displaced volume (buoyancy rho V g)"),
                cob=node.vector("centre_of_buoyancy_m", 3, com, default_doc="centre_of_mass_m", doc="body frame"),
                size=size, drag_coefficients=node.vector("drag_coefficients", 3, min=0.0,
                                                         doc="drag coefficients along body x, y, z"),
                added_mass=node.vector("added_mass_kg", 3, (0.0, 0.0, 0.0), min=0.0,
                                       doc="added mass along body x, y, z (translation)"),
                centre_of_pressure=centre)
    node.finish()
    return body


def _parse_base(node: Node, key: str = "base") -> tuple[tuple[float, float, float], tuple[tuple[float, ...], ...]]:
    """A pose block ``{xyz_m, rpy_deg}`` (a leg's ``base``, a general joint's ``origin``): xyz [m], rotation."""
    base = node.child(key, None, doc="the leg's base frame on the body" if key == "base" else
                      "the joint frame in the parent link's frame (URDF's <origin>): the joint moves about axis "
                      "after it")
    if base is None:
        return (0.0, 0.0, 0.0), tuple(map(tuple, np.eye(3)))
    frames = ("the leg base", "body") if key == "base" else ("the joint frame", "parent link")
    xyz = base.vector("xyz_m", 3, (0.0, 0.0, 0.0), doc=f"origin of {frames[0]}, {frames[1]} frame")
    rpy = base.vector("rpy_deg", 3, (0.0, 0.0, 0.0), doc=f"orientation of {frames[0]} ({frames[1]} <- it, "
                      "fixed-axis roll-pitch-yaw)")
    base.finish()
    R = rpy_matrix(*(a * DEG for a in rpy))
    return xyz, tuple(map(tuple, R))


def _parse_leg(node: Node, path: Path, depth: int) -> Leg:
    if node.has("file"):
        if depth > 0:
            raise node.error("a leg included from another file cannot include a file itself", "file")
        ref = path.parent / node.string("file", doc="a robot file with one leg to include (relative to this "
                                        "file); then only name and base may be given here")
        inner = _parse_robot(Node(load_yaml(ref), str(ref)), ref, depth + 1)
        if len(inner.legs) != 1:
            raise node.error(f"{ref} must hold exactly one leg, it holds {len(inner.legs)}", "file")
        xyz, R = _parse_base(node)
        name = node.string("name", inner.legs[0].name, default_doc="the included leg's name",
                           doc="the leg's name")
        node.finish()
        return Leg(name=name, joints=inner.legs[0].joints, base_xyz=xyz, base_rotation=R)
    name = node.string("name", doc="the leg's name (unique)")
    xyz, R = _parse_base(node)
    joints = tuple(_parse_joint(j) for j in node.children("joints", doc="the joints from the base outwards"))
    jn = [j.name for j in joints]
    for i, n in enumerate(jn):
        if n in jn[:i]:
            raise node.error(f"joint names must be unique within a leg, {n!r} appears twice",
                             f"joints[{i}].name")
    node.finish()
    return Leg(name=name, joints=joints, base_xyz=xyz, base_rotation=R)


def _parse_frame(node: Node) -> tuple[float, float, float, float, tuple | None, tuple[float, float, float]]:
    """A joint's place: a DH row (``dh:``) or a general origin and axis (``origin:``, ``axis:``), exactly one.
    Returns ``theta, d, a, alpha, origin (4x4 or None), axis``."""
    general = [k for k in ("origin", "axis") if node.has(k)]
    if node.has("dh") and general:
        raise node.error("give either a DH row (dh) or a general joint (origin and axis), not both", general[0])
    if not node.has("dh") and not node.has("axis"):
        raise node.error("expected a DH row (dh: {theta_deg, d_m, a_m, alpha_deg}) or a general joint "
                         "(origin: {xyz_m, rpy_deg} and axis: [x, y, z])", "dh" if not general else "axis")
    if general:
        k = np.array(node.vector("axis", 3, doc="the joint axis in the joint frame (after origin; normalised)"),
                     float)
        norm = float(np.linalg.norm(k))
        if norm < 1e-9:
            raise node.error(f"expected a non-zero joint axis [x, y, z], got {list(k)}", "axis")
        xyz, R = _parse_base(node, "origin")
        return 0.0, 0.0, 0.0, 0.0, tuple(map(tuple, homogeneous(xyz, R))), tuple(float(v) for v in k / norm)
    dh = node.child("dh", doc="the joint's Denavit-Hartenberg row, A = Rz(theta + q) Tz(d) Tx(a) Rx(alpha) "
                    "(docs/model.md §1); or origin and axis instead")
    if not isinstance(dh.data, dict) or len(dh.data) == 0:
        raise node.error("expected a DH row with theta_deg, d_m, a_m, alpha_deg", "dh")
    theta = dh.number("theta_deg", 0.0, doc="joint-angle offset about z_(j-1)") * DEG
    d = dh.number("d_m", 0.0, doc="offset along z_(j-1)")
    a = dh.number("a_m", 0.0, min=0.0, doc="link length along x_j")
    alpha = dh.number("alpha_deg", 0.0, doc="twist about x_j") * DEG
    dh.finish()
    return theta, d, a, alpha, None, (0.0, 0.0, 1.0)


def _parse_joint(node: Node, link: Node | None = None, given: dict | None = None) -> Joint:
    """A joint of a robot file; or, for the URDF reader (:mod:`crabster_plan.model.urdf`), of a sidecar: then
    ``given`` holds what the URDF says (``name``, ``type``, ``frame`` as :func:`_parse_frame` returns it,
    ``link_offset``, ``rigid``: the link's :class:`Inertia` or None, ``limits``), ``node`` is the sidecar's block
    of the joint (``actuator``) and ``link`` the sidecar's block of its link (``segments``, ``volume_m3``,
    ``cob_m``)."""
    if given is None:
        name = node.string("name", doc="the joint's name (unique in the leg)")
        jtype = node.string("type", "revolute", choices=("revolute", "prismatic"), doc="joint type")
        theta, d, a, alpha, origin, axis = _parse_frame(node)
        link_offset = None
        link = node.child("link", doc="the link the joint moves: hydrodynamic segments and rigid-body data")
    else:
        name, jtype, link_offset = given["name"], given["type"], given["link_offset"]
        theta, d, a, alpha, origin, axis = given["frame"]
    segments = tuple(_parse_segment(s) for s in link.children("segments", min_len=0, doc="straight pieces of "
                                                                     "the link, each with a cross-section (strip "
                                                                     "theory)"))
    inertia = None if given is None else given["rigid"]
    if given is not None:
        for key in ("mass_kg", "com_m", "inertia_kg_m2", "material_density_kg_m3"):
            if key in link.data:  # refused, so not asked (has() would list it among the keys a sidecar takes)
                raise link.error("the URDF's <inertial> gives the link's mass, centre of mass and inertia; "
                                 f"remove {key}", key)
    material_density = None
    if given is None:  # a sidecar's link takes its rigid-body data from the URDF's <inertial>
        material_density = link.number("material_density_kg_m3", None, positive=True, doc="the segments are "
                                       "solid of this density (instead of mass_kg)") if link.has(
            "material_density_kg_m3") else None
        if link.has("mass_kg"):
            inertia = _parse_inertia(link)
        elif link.has("com_m") or link.has("inertia_kg_m2"):
            raise link.error("com_m and inertia_kg_m2 need mass_kg", "mass_kg")
        if inertia is not None and material_density is not None:
            raise link.error("give either mass_kg (with com_m, inertia_kg_m2) or material_density_kg_m3, not both",
                             "material_density_kg_m3")
    volume = link.number("volume_m3", None, min=0.0, doc="displaced volume (default: the segments' solids)"
                         ) if link.has("volume_m3") else None
    cob = link.vector("cob_m", 3, doc="centre of buoyancy, frame j (default: the segments' solids)"
                      ) if link.has("cob_m") else None
    if inertia is not None and (volume is not None or cob is not None):
        inertia = Inertia(inertia.mass, inertia.com, inertia.inertia, volume, cob)
    elif volume is not None or cob is not None:
        # no rigid-body data: the mass comes from material_density (or is zero); volume and centre of
        # buoyancy override the segment solids
        inertia = Inertia(0.0, (0.0, 0.0, 0.0), ((0.0,) * 3,) * 3, volume, cob)
    link.finish()
    limits = (_parse_limits(node.child("limits", None, doc="joint position, speed and torque limits"), jtype)
              if given is None else given["limits"])
    act_node = node.child("actuator", None, doc="the motor and gearbox (torque-speed envelope, power)")
    actuator = _parse_actuator(act_node) if act_node is not None else None
    node.finish()
    return Joint(name=name, type=jtype, theta=theta, d=d, a=a, alpha=alpha, segments=segments,
                 inertia=inertia, material_density=material_density, limits=limits, actuator=actuator,
                 origin=origin, axis=axis, link_offset=link_offset)


def _parse_inertia(link: Node) -> Inertia:
    mass = link.number("mass_kg", min=0.0, doc="the link's mass (with com_m, inertia_kg_m2)")
    com = link.vector("com_m", 3, (0.0, 0.0, 0.0), doc="centre of mass, frame j")
    # peeked for its form (has(): a near miss is still named), read as a vector below
    raw = link.data["inertia_kg_m2"] if link.has("inertia_kg_m2") else [0.0, 0.0, 0.0]
    key = link.key_path("inertia_kg_m2")
    if isinstance(raw, list) and len(raw) == 3 and not isinstance(raw[0], list):
        vals = link.vector("inertia_kg_m2", 3, (0.0, 0.0, 0.0), min=0.0, doc="[Ixx, Iyy, Izz] about the centre "
                           "of mass, frame j axes")
        I = np.diag(vals)
    elif isinstance(raw, list) and len(raw) == 6:
        ixx, iyy, izz, ixy, ixz, iyz = link.vector("inertia_kg_m2", 6, default_doc="the 3-number form",
                                                   doc="or the full tensor [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]")
        I = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    else:
        raise InputError(link.file, key, "expected [Ixx, Iyy, Izz] or [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] in kg m^2 "
                         f"about the centre of mass, got {raw!r}")
    eig = np.linalg.eigvalsh(I)
    tol = 1e-12 * max(1.0, float(np.max(np.abs(eig))))
    if eig[0] < -tol:
        raise InputError(link.file, key, f"inertia tensor must be positive semi-definite, eigenvalues {eig}")
    a, b, c = sorted(eig)
    if a + b < c - tol:
        raise InputError(link.file, key, f"principal moments {a:g}, {b:g}, {c:g} violate the triangle "
                         "inequality (no physical body has them)")
    return Inertia(mass=mass, com=com, inertia=tuple(map(tuple, I)))


def _parse_limits(node: Node | None, jtype: str) -> Limits:
    if node is None:
        return Limits()
    ang = jtype == "revolute"
    scale = DEG if ang else 1.0
    unit = "deg" if ang else "m"
    kind = "revolute" if ang else "prismatic"
    lower = node.number(f"lower_{unit}", None, doc=f"lower position limit ({kind})") if node.has(
        f"lower_{unit}") else None
    upper = node.number(f"upper_{unit}", None, doc=f"upper position limit ({kind})") if node.has(
        f"upper_{unit}") else None
    vel = node.number(f"velocity_{unit}_s", None, positive=True, doc=f"speed limit ({kind}; the actuator's "
                      "no-load speed also bounds it)") if node.has(f"velocity_{unit}_s") else None
    tq_key = "torque_N_m" if ang else "force_N"
    tq = node.number(tq_key, None, positive=True, doc=f"torque (force) limit ({kind}; the actuator's peak "
                     "also bounds it)") if node.has(tq_key) else None
    if lower is not None and upper is not None and lower >= upper:
        raise node.error(f"expected lower < upper, got {lower:g} >= {upper:g}", f"upper_{unit}")
    node.finish()
    return Limits(lower=None if lower is None else lower * scale, upper=None if upper is None else upper * scale,
                  velocity=None if vel is None else vel * scale, torque=tq)


RPM = 2 * math.pi / 60.0


def _parse_actuator(node: Node) -> Actuator:
    peak = node.number("motor_peak_torque_N_m", positive=True, doc="motor peak torque (before the gearbox)")
    cont = node.number("motor_continuous_torque_N_m", positive=True, doc="motor continuous (rated) torque")
    if cont > peak:
        raise node.error(f"expected continuous torque <= peak torque ({peak:g}), got {cont:g}",
                         "motor_continuous_torque_N_m")
    stall = node.number("motor_stall_torque_N_m", peak, positive=True, default_doc="motor_peak_torque_N_m",
                        doc="torque at zero speed of the linear torque-speed line")
    if stall < peak:
        raise node.error(f"expected stall torque >= peak torque ({peak:g}), got {stall:g}", "motor_stall_torque_N_m")
    kt = node.number("torque_constant_N_m_A", None, positive=True, doc="motor torque constant (with the "
                     "resistance: copper losses in the electrical power)") if node.has("torque_constant_N_m_A") \
        else None
    R = node.number("winding_resistance_ohm", None, positive=True, doc="motor winding resistance"
                    ) if node.has("winding_resistance_ohm") else None
    act = Actuator(gear_ratio=node.number("gear_ratio", positive=True, doc="motor turns per joint turn"),
                   efficiency=node.number("efficiency", 1.0, positive=True, max=1.0, doc="gearbox efficiency"),
                   peak_torque=peak, continuous_torque=cont,
                   no_load_speed=node.number("motor_no_load_speed_rpm", positive=True,
                                             doc="motor speed at zero torque") * RPM,
                   stall_torque=stall, torque_constant=kt, resistance=R,
                   regeneration=node.boolean("regeneration", True, doc="the drive recovers braking power "
                                             "(false: negative mechanical power costs nothing back)"))
    node.finish()
    return act


def _parse_coefficient(node: Node, default_model: str) -> Coefficient:
    model = node.string("model", default_model, choices=("constant", "cylinder", "flat_plate", "table"),
                        default_doc="cylinder (circle), flat_plate", doc="how the coefficient depends on the "
                        "angle of attack sigma (docs/model.md §2, §4)")
    if model == "constant":
        c = Coefficient("constant", value=node.number("C", min=0.0, doc="the coefficient (model: constant)"))
    elif model == "cylinder":
        c = Coefficient("constant", value=node.number("C", 1.2, min=0.0, doc="the coefficient (model: cylinder)"))
    elif model == "flat_plate":
        c = Coefficient("flat_plate", value=node.number("C_N", 1.98, min=0.0, unit="", doc="normal-force "
                                                        "coefficient of the flat plate (model: flat_plate)"))
    else:
        # peeked for the lengths (has(): a near miss such as sigma_dg is still named), read as vectors below
        sig = node.data["sigma_deg"] if node.has("sigma_deg") else None
        vals = node.data["C"] if node.has("C") else None
        if not isinstance(sig, list) or not isinstance(vals, list) or len(sig) != len(vals) or len(sig) < 3:
            raise node.error("expected lists sigma_deg and C of the same length (at least 3)", "C")
        n = len(sig)
        sigma = node.vector("sigma_deg", n, per="table entry", default_doc="required (table)",
                            doc="angles of attack of the table (model: table)")
        values = node.vector("C", n, per="table entry", default_doc="required (table)",
                             doc="coefficients at sigma_deg (model: table)")
        period = node.number("period_deg", 180.0, positive=True, doc="period of the table in sigma (model: table)")
        ratio = 360.0 / period
        if abs(ratio - round(ratio)) > 1e-9:
            raise node.error(f"expected 360/period to be a whole number, got {period:g}", "period_deg")
        if any(b <= a for a, b in zip(sigma, sigma[1:], strict=False)) or sigma[-1] - sigma[0] >= period:
            raise node.error(f"expected increasing angles within one period of {period:g} deg", "sigma_deg")
        c = Coefficient("table", sigma=tuple(s * DEG for s in sigma), values=values, period=period * DEG)
    node.finish()
    return c


def _parse_segment(node: Node) -> Segment:
    start = node.vector("from_m", 3, doc="segment start, frame j")
    end = node.vector("to_m", 3, doc="segment end, frame j")
    length = math.dist(start, end)
    if length <= 1e-9:
        raise node.error(f"expected a segment of positive length, from_m and to_m are {length:g} m apart", "to_m")
    axis = np.subtract(end, start) / length
    sec = node.child("section", doc="the cross-section (docs/model.md §2)")
    shape = sec.string("shape", choices=("circle", "ellipse", "flat"), doc="cross-section shape")
    if shape == "circle":
        major = minor = sec.number("diameter_m", positive=True, doc="diameter (circle)")
    else:
        major = sec.number("major_m", positive=True, doc="major axis (width) of the section")
        minor = sec.number("minor_m", positive=True, doc="minor axis (thickness), <= major_m")
        if minor > major:
            raise sec.error(f"expected minor_m <= major_m, got {minor:g} > {major:g}", "minor_m")
    ref_name = sec.string("major_ref", _default_ref(axis), choices=("x", "y", "z"), default_doc="y (z for a "
                          "segment along y)", doc="frame-j axis the major axis is measured from")
    sigma0 = sec.number("sigma0_deg", 0.0, doc="angle of the major axis from major_ref about the segment "
                        "(paper eq. (21))") * DEG
    ref = np.array(AXES[ref_name])
    ref_n = ref - axis * (axis @ ref)
    if np.linalg.norm(ref_n) < 1e-6:
        raise sec.error(f"the reference axis {ref_name} is parallel to the segment axis; choose another",
                        "major_ref")
    ref_n /= np.linalg.norm(ref_n)
    # Rodrigues rotation of the reference direction by sigma_0 about the segment axis (eq. (21)).
    m = ref_n * math.cos(sigma0) + np.cross(axis, ref_n) * math.sin(sigma0)
    ca_ = sec.number("added_mass_coefficient", 1.0, min=0.0, doc="added-mass coefficient C_a")
    sec.finish()

    drag_node = node.child("drag", None, doc="drag coefficient (default: C_D 1.2 for a circle; required "
                           "otherwise)")
    if drag_node is None:
        if shape != "circle":
            raise node.error("a non-circular section needs a drag model (e.g. model: flat_plate)", "drag")
        drag = Coefficient("constant", value=1.2)
        drag_width = major
    else:
        drag_width = drag_node.number("d_ref_m", major, positive=True, default_doc="the major axis",
                                      doc="reference width of the coefficient")
        drag = _parse_coefficient(drag_node, "cylinder" if shape == "circle" else "flat_plate")
    lift, lift_width = _optional_coefficient(node, "lift", shape, major, "lift")
    if shape == "circle" and drag.model not in ("constant",):
        raise node.error("a circular section has a constant C_D (model: constant or cylinder)", "drag.model")
    moment, moment_width = _optional_coefficient(node, "moment", shape, major, "centre-of-pressure moment")
    node.finish()
    section = Section(shape=shape, major=major, minor=minor, major_axis=tuple(float(v) for v in m), drag=drag,
                      lift=lift, drag_width=drag_width, lift_width=lift_width, added_mass_coefficient=ca_,
                      moment=moment, moment_width=moment_width)
    return Segment(start=start, end=end, section=section)


def _optional_coefficient(node: Node, key: str, shape: str, major: float, what: str
                          ) -> tuple[Coefficient | None, float]:
    """A section's optional ``lift`` or ``moment`` block: its coefficient (default ``flat_plate``) and reference
    width ``d_ref_m`` (default the major axis); a circular section has neither, by symmetry."""
    sub = node.child(key, None, doc=f"{what} coefficient (non-circular sections)")
    if sub is None:
        return None, major
    if shape == "circle":
        raise sub.error(f"a circular section has no {what} by symmetry; remove {key}")
    width = sub.number("d_ref_m", major, positive=True, default_doc="the major axis",
                       doc="reference width of the coefficient")
    return _parse_coefficient(sub, "flat_plate"), width


def _default_ref(axis: np.ndarray) -> str:
    # The paper measures sigma_0 from y_j for a link along x_j (eq. (21)); for a segment along z_j (the
    # roll-joint case, eq. (24)) y_j is normal to it as well. Only a segment along y needs another axis.
    return "z" if abs(axis[1]) > 0.9 else "y"
