"""URDF in and out: a robot as a URDF (the rigid body: frames, inertias, limits, geometry) plus a YAML *sidecar*
(what a URDF cannot hold: segments, sections, coefficients, actuators, fluid, body drag), keyed by the URDF's
link and joint names.

**Writing** (:func:`to_urdf`, :func:`export_urdf`). A URDF joint is ``child = parent · T(origin) · motion(axis,
q)``: the motion comes *after* the fixed part, while a DH row puts it first (``A = Rz(q) F``, ``F = Rz(theta)
Tz(d) Tx(a) Rx(alpha)``). So each joint N of the model is written as two URDF links: ``N__moving`` (the frame
after the motion, origin on the joint axis, no mass) and ``N`` itself, fixed to it by the joint ``N__link`` at
``F`` (a DH row) or at the joint's link offset. Link ``N``'s frame **is the model's link frame**: its inertial
(the model's rigid-body data, incl. masses derived from ``material_density_kg_m3``), its geometry and the
sidecar's segments are those of the robot file, number for number; only the fixed transforms go through
xyz/rpy (rounding ~1e-16). A general joint without link offset needs no ``__moving`` link: joint ``N`` moves
link ``N`` directly. The leg's base pose is the fixed joint ``L__base`` from ``base_link`` (the body: mass and
centre of mass of the robot's ``body:`` block, the inertia of a solid box of ``body.size``, a box visual) to
the link ``L__base``. With several legs every joint and link name is prefixed by its leg and two underscores
(``rear_left__hip_yaw``: a ``/`` is not a valid name in every tool). A segment is drawn as a cylinder (circular
section) or a box (elliptic and flat sections: major x minor x length) along it, as visual and collision. URDF
requires ``effort`` and ``velocity`` on every revolute or prismatic joint: a joint without a torque or speed
limit gets :data:`UNLIMITED` (1e30), which the reader reads back as no limit (as it reads 0, a common
placeholder); a revolute joint without position limits is ``continuous``.

**Reading** (:func:`load_urdf`, through :func:`crabster_plan.model.robot_file.load_robot` on a ``.urdf`` path, with
the sidecar :func:`sidecar_path` next to it). The URDF is parsed with yourdfpy. The root link is the body; a leg
is the chain from it to a leaf link (or to the ``tip_link`` the sidecar's ``legs`` names). Fixed joints before
the leg's first moving joint make the leg's base pose; each moving joint i becomes a general joint
``A_i = O_i Rot(k_i, q_i) P_i`` with its URDF origin ``O_i`` and axis ``k_i``, and the fixed joints after it
(down the chain to the parent link of the next moving joint, or to the tip) make its link offset ``P_i``: the
model's link frame i is that last link's frame, so the foot is the tip link's origin. Links fixed to the same
moving link (off the chain too) are merged into it: masses summed, centres of mass and inertias moved into the
link frame, their sidecar segments too. ``continuous`` is ``revolute`` without position limits; ``mimic``,
``floating`` and ``planar`` joints are refused. The sidecar's blocks go through the robot file's own readers
(:mod:`crabster_plan.model.robot`: one reader per block). Its format, by example::

    name: cr6000                     # optional: the URDF's robot name
    fluid: {density_kg_m3: 1025.0, current_m_s: [0, 0, 0]}
    body: {size_m: [2.4, 2.0, 1.0], drag_coefficients: [1.05, 1.05, 1.2], volume_m3: 0.315, ...}
    legs: [{name: rear_left, tip_link: rear_left__roll}]   # optional: default one leg per leaf link
    links:                           # a link's segments in its own frame, volume_m3 / cob_m optional
      rear_left__hip_yaw:
        segments: [{from_m: [-0.25, 0, 0], to_m: [0, 0, 0], section: {shape: circle, diameter_m: 0.15}}]
    joints:
      rear_left__hip_yaw: {actuator: {gear_ratio: 160, ...}}

The body block is the robot file's; ``mass_kg`` and ``centre_of_mass_m`` default to the base link's inertial.
A leg's joint names lose their ``<leg>__`` prefix in the model (``hip_yaw``), so a round trip keeps them.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from xml.etree import ElementTree
from xml.sax.saxutils import quoteattr

import numpy as np
import yaml

from crabster_plan.io.atomic import write_files_atomic
from crabster_plan.io.errors import InputError
from crabster_plan.io.schema import Node, load_yaml
from crabster_plan.model.constants import DEG
from crabster_plan.model.inertia import link_inertia
from crabster_plan.model.robot import (
    JOINT_ID_SEP,
    RPM,
    Body,
    Coefficient,
    Inertia,
    Joint,
    Leg,
    Limits,
    Robot,
    Segment,
    _default_ref,
    _parse_body,
    _parse_fluid,
    _parse_inertia,
    _parse_joint,
    _parse_segment,
    homogeneous,
    joint_parts,
    matrix_rpy,
)

UNLIMITED = 1e30  # effort / velocity / position bound written for "no limit" (URDF requires a number)
SEP = JOINT_ID_SEP  # leg prefix separator of joint and link names (one rule with Robot.joint_ids)
BASE_LINK = "base_link"


def sidecar_path(urdf: str | Path) -> Path:
    """The hydrodynamic sidecar of a URDF file: ``FILE.urdf`` -> ``FILE.hydro.yaml``."""
    urdf = Path(urdf)
    return urdf.with_name(urdf.stem + ".hydro.yaml")


# --------------------------------------------------------------------------------------------------------
# writing
# --------------------------------------------------------------------------------------------------------

def _f(v) -> str:
    return " ".join(f"{float(x) + 0.0:.17g}" for x in np.ravel(v))  # + 0.0: no "-0"


def _origin(T: np.ndarray) -> str:
    return f'<origin xyz="{_f(T[:3, 3])}" rpy="{_f(matrix_rpy(T[:3, :3]))}"/>'


def _inertial(mass: float, com, I, indent: str) -> list[str]:
    I = np.asarray(I, float)
    return [f"{indent}<inertial>",
            f'{indent}  <origin xyz="{_f(com)}" rpy="0 0 0"/>',
            f'{indent}  <mass value="{mass:.17g}"/>',
            f'{indent}  <inertia ixx="{I[0, 0]:.17g}" ixy="{I[0, 1]:.17g}" ixz="{I[0, 2]:.17g}" '
            f'iyy="{I[1, 1]:.17g}" iyz="{I[1, 2]:.17g}" izz="{I[2, 2]:.17g}"/>',
            f"{indent}</inertial>"]


def _segment_geometry(seg: Segment, indent: str) -> list[str]:
    """Visual and collision of a segment: a cylinder (circle) or a box (ellipse, flat: major x minor x L),
    centred on it, its z along the segment and (box) its x along the section's major axis."""
    e = seg.axis
    m = np.asarray(seg.section.major_axis, float)
    T = homogeneous((np.asarray(seg.start) + np.asarray(seg.end)) / 2, np.column_stack([m, np.cross(e, m), e]))
    sec = seg.section
    if sec.circular:
        geom = f'<cylinder radius="{sec.major / 2:.17g}" length="{seg.length:.17g}"/>'
    else:
        geom = f'<box size="{sec.major:.17g} {sec.minor:.17g} {seg.length:.17g}"/>'
    return [f"{indent}<{tag}>{_origin(T)}<geometry>{geom}</geometry></{tag}>" for tag in ("visual", "collision")]


def _limit(joint: Joint, continuous: bool) -> str:
    lim = joint.limits
    eff = joint.torque_limit if joint.torque_limit is not None else UNLIMITED
    vel = joint.velocity_limit if joint.velocity_limit is not None else UNLIMITED
    bounds = "" if continuous else (f' lower="{-UNLIMITED if lim.lower is None else lim.lower:.17g}"'
                                    f' upper="{UNLIMITED if lim.upper is None else lim.upper:.17g}"')
    return f'<limit{bounds} effort="{eff:.17g}" velocity="{vel:.17g}"/>'


def _link(name: str, body: list[str]) -> list[str]:
    return [f"  <link name={quoteattr(name)}>", *body, "  </link>"] if body else [f"  <link name={quoteattr(name)}/>"]


def _joint(name: str, jtype: str, parent: str, child: str, T: np.ndarray, extra: tuple[str, ...] = ()) -> list[str]:
    return [f"  <joint name={quoteattr(name)} type=\"{jtype}\">",
            f"    <parent link={quoteattr(parent)}/>", f"    <child link={quoteattr(child)}/>",
            f"    {_origin(T)}", *(f"    {x}" for x in extra), "  </joint>"]


def _prefix(leg: Leg, legs: list[Leg]) -> str:
    return f"{leg.name}{SEP}" if len(legs) > 1 else ""


def _body_lines(body: Body | None) -> list[str]:
    if body is None:
        return []
    a, b, c = body.size
    I = body.mass / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])  # solid box: for other tools only
    box = f'<origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="{_f(body.size)}"/></geometry>'
    return [*_inertial(body.mass, body.com, I, "    "), f"    <visual>{box}</visual>",
            f"    <collision>{box}</collision>"]


def to_urdf(robot: Robot, legs: list[str] | None = None) -> str:
    """URDF text of the robot (all legs, or those named): see the module docstring for the frames and names."""
    chosen = [robot.leg(n) for n in legs] if legs else list(robot.legs)
    out = ['<?xml version="1.0"?>', f"<robot name={quoteattr(robot.name)}>",
           *_link(BASE_LINK, _body_lines(robot.body))]
    for leg in chosen:
        p = _prefix(leg, chosen)
        base = f"{leg.name}{SEP}base"
        out += _joint(base, "fixed", BASE_LINK, base, homogeneous(leg.base_xyz, leg.base_rotation))
        out += _link(base, [])
        parent = base
        for j in leg.joints:
            O, k, P = joint_parts(j)
            name = p + j.name
            moving = not np.array_equal(P, np.eye(4))
            child = name + SEP + "moving" if moving else name
            continuous = j.type == "revolute" and j.limits.lower is None and j.limits.upper is None
            jtype = "continuous" if continuous else j.type
            out += _joint(name, jtype, parent, child, O, (f'<axis xyz="{_f(k)}"/>', _limit(j, continuous)))
            if moving:
                out += _link(child, [])
                out += _joint(name + SEP + "link", "fixed", child, name, P)
            li = link_inertia(j, robot.fluid.density, include_added_mass=False)
            body = _inertial(li.mass, li.com, li.inertia_com, "    ") if li.mass > 0 else []
            for seg in j.segments:
                body += _segment_geometry(seg, "    ")
            out += _link(name, body)
            parent = name
    out += ["</robot>", ""]
    return "\n".join(out)


def _in(value: float, unit: float) -> float:
    """``value`` [SI] in ``unit`` (deg, rpm), as the shortest decimal that the reader turns back into the same
    float (``3000`` rpm, not ``3000.0000000000005``), else the plain quotient."""
    for digits in range(1, 18):
        x = float(f"{value / unit:.{digits}g}")
        if x * unit == value:
            return x
    return value / unit


def _coefficient(c: Coefficient) -> dict:
    if c.model == "constant":
        return {"model": "constant", "C": c.value}
    if c.model == "flat_plate":
        return {"model": "flat_plate", "C_N": c.value}
    return {"model": "table", "sigma_deg": [_in(s, DEG) for s in c.sigma], "C": list(c.values),
            "period_deg": _in(c.period, DEG)}


def _segment(seg: Segment) -> dict:
    """The robot file's segment block of ``seg`` (read back by the same reader to ~1e-16)."""
    sec = seg.section
    e = seg.axis
    ref_name = _default_ref(e)
    ref = np.array({"x": (1.0, 0, 0), "y": (0, 1.0, 0), "z": (0, 0, 1.0)}[ref_name])
    ref_n = ref - e * (e @ ref)
    ref_n /= np.linalg.norm(ref_n)
    m = np.asarray(sec.major_axis, float)
    sigma0 = math.atan2(float(np.cross(ref_n, m) @ e), float(ref_n @ m))
    section = {"shape": sec.shape}
    if sec.circular:
        section["diameter_m"] = sec.major
    else:
        section.update(major_m=sec.major, minor_m=sec.minor)
    section.update(major_ref=ref_name, sigma0_deg=_in(sigma0, DEG), added_mass_coefficient=sec.added_mass_coefficient)
    out = {"from_m": list(seg.start), "to_m": list(seg.end), "section": section,
           "drag": {**_coefficient(sec.drag), "d_ref_m": sec.drag_width}}
    for key, c, width in (("lift", sec.lift, sec.lift_width), ("moment", sec.moment, sec.moment_width)):
        if c is not None:
            out[key] = {**_coefficient(c), "d_ref_m": width}
    return out


def _actuator(j: Joint) -> dict:
    a = j.actuator
    out = {"gear_ratio": a.gear_ratio, "efficiency": a.efficiency, "motor_peak_torque_N_m": a.peak_torque,
           "motor_continuous_torque_N_m": a.continuous_torque, "motor_stall_torque_N_m": a.stall_torque,
           "motor_no_load_speed_rpm": _in(a.no_load_speed, RPM), "regeneration": a.regeneration}
    if a.torque_constant is not None:
        out["torque_constant_N_m_A"] = a.torque_constant
    if a.resistance is not None:
        out["winding_resistance_ohm"] = a.resistance
    return out


def to_sidecar(robot: Robot, legs: list[str] | None = None, urdf_name: str = "FILE.urdf") -> str:
    """The YAML sidecar of :func:`to_urdf` (module docstring): segments, volumes, actuators, fluid, body."""
    chosen = [robot.leg(n) for n in legs] if legs else list(robot.legs)
    data: dict = {"name": robot.name}
    if robot.source:
        data["source"] = robot.source
    if robot.description:
        data["description"] = robot.description
    data["fluid"] = {"density_kg_m3": robot.fluid.density, "current_m_s": list(robot.fluid.current)}
    if robot.body is not None:
        b = robot.body
        data["body"] = {"mass_kg": b.mass, "centre_of_mass_m": list(b.com), "volume_m3": b.volume,
                        "centre_of_buoyancy_m": list(b.cob), "size_m": list(b.size),
                        "drag_coefficients": list(b.drag_coefficients), "added_mass_kg": list(b.added_mass),
                        "centre_of_pressure_m": list(b.centre_of_pressure)}
    data["legs"] = [{"name": leg.name, "tip_link": _prefix(leg, chosen) + leg.joints[-1].name}
                    for leg in chosen]
    links, joints = {}, {}
    for leg in chosen:
        p = _prefix(leg, chosen)
        for j in leg.joints:
            block: dict = {"segments": [_segment(s) for s in j.segments]}
            if j.inertia is not None and j.inertia.volume is not None:
                block["volume_m3"] = j.inertia.volume
            if j.inertia is not None and j.inertia.cob is not None:
                block["cob_m"] = list(j.inertia.cob)
            links[p + j.name] = block
            if j.actuator is not None:
                joints[p + j.name] = {"actuator": _actuator(j)}
    data["links"] = links
    data["joints"] = joints
    head = (f"# Hydrodynamic sidecar of {urdf_name} (crabster-plan urdf): the parts of the robot a URDF cannot\n"
            "# hold, keyed by its link and joint names; SI units, angles in degrees. Read both with\n"
            f"# load_robot({urdf_name!r}).\n")
    return head + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=120, allow_unicode=True)


def export_urdf(robot: Robot, path: str | Path, legs: list[str] | None = None) -> tuple[Path, Path]:
    """Write :func:`to_urdf` to ``path`` and :func:`to_sidecar` to :func:`sidecar_path` next to it, as one
    atomic unit. Returns both paths."""
    path = Path(path)
    side = sidecar_path(path)
    write_files_atomic({path: to_urdf(robot, legs), side: to_sidecar(robot, legs, path.name)})
    return path, side


# --------------------------------------------------------------------------------------------------------
# reading
# --------------------------------------------------------------------------------------------------------

def _parse_urdf(path: Path):
    """The yourdfpy model of ``path``; a malformed file is one InputError."""
    if path.is_dir():
        raise InputError(str(path), None, "expected a URDF file, got a folder")
    if not path.is_file():
        raise InputError(str(path), None, "no such file (expected a URDF)")
    # yourdfpy recovers from broken XML (a truncated file loads as its first half): check it is well formed first
    try:
        root = ElementTree.parse(path).getroot()
    except (ElementTree.ParseError, UnicodeDecodeError) as exc:
        raise InputError(str(path), None, f"not a valid URDF: {exc}") from None
    if root.tag != "robot":
        raise InputError(str(path), None, f"not a valid URDF: the top element is <{root.tag}>, not <robot>")
    # yourdfpy pulls in trimesh (and lxml): imported here, when a URDF is read, not with the model package
    import yourdfpy  # noqa: PLC0415

    try:
        return yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False,
                                  load_collision_meshes=False).robot
    except Exception as exc:  # noqa: BLE001 (lxml and yourdfpy raise many kinds; each is a malformed file)
        msg = " ".join(str(exc).split()) or type(exc).__name__
        raise InputError(str(path), None, f"not a valid URDF: {msg}") from None


def _inertial_data(urdf_file: str, link) -> Inertia | None:
    """A link's ``<inertial>`` in its own frame (centre of mass, inertia about it), read by the robot file's
    inertia reader (so it is checked the same way), or None without mass."""
    ine = link.inertial
    if ine is None or ine.mass is None or ine.mass <= 0:
        return None
    T = np.eye(4) if ine.origin is None else np.asarray(ine.origin, float)
    I = np.asarray(ine.inertia if ine.inertia is not None else np.zeros((3, 3)), float)
    R = T[:3, :3]
    I = I if np.array_equal(R, np.eye(3)) else R @ I @ R.T
    node = Node({"mass_kg": float(ine.mass), "com_m": [float(x) for x in T[:3, 3]],
                 "inertia_kg_m2": [float(I[0, 0]), float(I[1, 1]), float(I[2, 2]), float(I[0, 1]), float(I[0, 2]),
                                   float(I[1, 2])]}, urdf_file, f"link {link.name!r} inertial")
    return _parse_inertia(node)


def _moved(data: Inertia, T: np.ndarray) -> Inertia:
    """Rigid-body data of a link given in a frame X, expressed in frame B with ``T`` = B <- X."""
    if np.array_equal(T, np.eye(4)):
        return data
    R = T[:3, :3]
    c = R @ np.asarray(data.com) + T[:3, 3]
    return Inertia(data.mass, tuple(float(x) for x in c), tuple(map(tuple, R @ np.asarray(data.inertia) @ R.T)))


def _merged(parts: list[Inertia]) -> Inertia | None:
    """One rigid body of several (same frame): masses summed, parallel-axis inertias about the joint centre."""
    parts = [p for p in parts if p.mass > 0]
    if len(parts) <= 1:
        return parts[0] if parts else None
    m = sum(p.mass for p in parts)
    c = sum(p.mass * np.asarray(p.com) for p in parts) / m
    I = sum(np.asarray(p.inertia) + p.mass * (float((np.asarray(p.com) - c) @ (np.asarray(p.com) - c)) * np.eye(3)
            - np.outer(np.asarray(p.com) - c, np.asarray(p.com) - c)) for p in parts)
    return Inertia(m, tuple(float(x) for x in c), tuple(map(tuple, I)))


def _moved_segment(seg: Segment, T: np.ndarray) -> Segment:
    if np.array_equal(T, np.eye(4)):
        return seg
    R, t = T[:3, :3], T[:3, 3]
    sec = replace(seg.section, major_axis=tuple(float(x) for x in R @ np.asarray(seg.section.major_axis)))
    return Segment(tuple(float(x) for x in R @ np.asarray(seg.start) + t),
                   tuple(float(x) for x in R @ np.asarray(seg.end) + t), sec)


MOVING = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic"}


def load_urdf(path: str | Path, sidecar: str | Path | None = None) -> Robot:
    """A :class:`Robot` from a URDF and its hydrodynamic sidecar (default :func:`sidecar_path`; module
    docstring for the frames and the sidecar's format). Raises :class:`InputError` naming the file and key."""
    path = Path(path)
    ufile = str(path)
    side = Path(sidecar) if sidecar is not None else sidecar_path(path)
    urdf = _parse_urdf(path)
    if not side.is_file():
        raise InputError(str(side), None, f"missing: the hydrodynamic sidecar of {path.name} (segments, sections, "
                         "coefficients, actuators keyed by link and joint names; README 'URDF')")
    node = Node(load_yaml(side), str(side))
    links = {lk.name: lk for lk in urdf.links}
    joints = {jt.name: jt for jt in urdf.joints}
    for what, items, named in (("link", urdf.links, links), ("joint", urdf.joints, joints)):
        if len(named) != len(items):
            names = [x.name for x in items]
            twice = next(n for i, n in enumerate(names) if n in names[:i])
            raise InputError(ufile, f"{what} {twice!r}", f"{what} names must be unique")
    for jt in urdf.joints:
        if jt.type not in (*MOVING, "fixed"):
            raise InputError(ufile, f"joint {jt.name!r}", f"a {jt.type} joint is not supported (revolute, "
                             "continuous, prismatic and fixed are)")
        if jt.mimic is not None:
            raise InputError(ufile, f"joint {jt.name!r}", "mimic joints are not supported (each joint of a leg "
                             "is a coordinate of its own)")
        if jt.parent not in links or jt.child not in links:
            raise InputError(ufile, f"joint {jt.name!r}", "names a link the URDF does not have")
    parent_joint = {}
    for jt in urdf.joints:
        if jt.child in parent_joint:
            raise InputError(ufile, f"joint {jt.name!r}", f"link {jt.child!r} is the child of two joints "
                             f"({parent_joint[jt.child].name!r} too): a URDF is a tree")
        parent_joint[jt.child] = jt
    children: dict[str, list] = {name: [] for name in links}
    for jt in urdf.joints:
        children[jt.parent].append(jt)
    roots = [name for name in links if name not in parent_joint]
    if len(roots) != 1:
        raise InputError(ufile, None, f"expected one root link (the body), found {len(roots)}: {', '.join(roots)}")
    root = roots[0]

    def chain(tip: str) -> list:
        out, at = [], tip
        while at != root:
            if at not in parent_joint or len(out) > len(links):
                raise InputError(ufile, f"link {tip!r}", f"is not connected to the root link {root!r}")
            jt = parent_joint[at]
            out.append(jt)
            at = jt.parent
        return out[::-1]

    # legs: named in the sidecar, or one per leaf link below a moving joint
    if node.has("legs"):
        tips = []
        for ln in node.children("legs", doc="the legs, each by the link it ends at (default: one per leaf link "
                                                  "below a moving joint, named after it)"):
            tip = ln.string("tip_link", doc="the URDF link the leg ends at (its foot is that link's origin)")
            if tip not in links:
                raise ln.error(f"the URDF {path.name} has no link {tip!r}", "tip_link")
            tips.append((ln.string("name", tip, default_doc="tip_link", doc="the leg's name"), tip))
            ln.finish()
    else:
        tips = [(name, name) for name in links if not children[name] and name != root
                and any(jt.type in MOVING for jt in chain(name))]
    if not tips:
        raise InputError(ufile, None, "no leg: no chain from the root link to a leaf passes a moving joint")

    links_node = node.child("links", {}, doc="the hydrodynamic parts of links, by URDF link name")
    joints_node = node.child("joints", {}, doc="what a URDF does not say of joints (actuators), by URDF joint "
                             "name")
    for key, block, known in (("links", links_node, links), ("joints", joints_node, joints)):
        for name in block.data:
            if name not in known:
                raise InputError(str(side), block.key_path(str(name)),
                                 f"the URDF {path.name} has no {key[:-1]} {name!r}")
    owner: dict[str, str] = {}
    legs = []
    for leg_name, tip in tips:
        path_joints = chain(tip)
        moving = [i for i, jt in enumerate(path_joints) if jt.type in MOVING]
        if not moving:
            raise InputError(str(side), "legs", f"leg {leg_name!r}: no moving joint between {root!r} and {tip!r}")
        for i in moving:
            jname = path_joints[i].name
            if jname in owner:
                where = (str(side), "legs") if node.has("legs") else (ufile, f"joint {jname!r}")
                raise InputError(*where, f"the legs {owner[jname]!r} and {leg_name!r} share the joint {jname!r}; "
                                 "legs must be separate chains from the body (name their tips in the sidecar's legs)")
            owner[jname] = leg_name
        base = np.eye(4)
        for jt in path_joints[:moving[0]]:
            base = base @ _origin_of(jt)
        model_joints = []
        for n_i, i in enumerate(moving):
            jt = path_joints[i]
            end = moving[n_i + 1] if n_i + 1 < len(moving) else len(path_joints)
            offset = np.eye(4)
            for f in path_joints[i + 1:end]:
                offset = offset @ _origin_of(f)
            frame_link = path_joints[end - 1].child  # the model's link frame: last link before the next joint
            model_joints.append(_joint_from_urdf(jt, offset, frame_link, path_joints[i:end], children, links,
                                                 links_node, joints_node, ufile))
        prefix = f"{leg_name}{SEP}"
        if all(j.name.startswith(prefix) for j in model_joints):
            model_joints = [replace(j, name=j.name[len(prefix):]) for j in model_joints]
        names = [j.name for j in model_joints]
        if len(set(names)) != len(names):
            raise InputError(ufile, None, f"leg {leg_name!r}: joint names repeat after removing the leg prefix")
        legs.append(Leg(name=leg_name, joints=tuple(model_joints), base_xyz=tuple(float(x) for x in base[:3, 3]),
                        base_rotation=tuple(tuple(float(x) for x in r) for r in base[:3, :3])))
    for jt in urdf.joints:
        if jt.type in MOVING and jt.name not in owner:
            raise InputError(ufile, f"joint {jt.name!r}", "is on no leg (a leg is the chain from the root link to "
                             "a leaf or to a tip_link the sidecar's legs name)")
    lnames = [leg.name for leg in legs]
    if len(set(lnames)) != len(lnames):
        raise InputError(str(side), "legs", "leg names must be unique")
    for name in links_node.data:
        if not any(name in _group_links(jt_child, children) for jt_child in
                   (joints[j].child for j in owner)):
            raise InputError(str(side), links_node.key_path(str(name)), f"link {name!r} is not part of a leg "
                             "(the root link is the body block)")
    for name in joints_node.data:
        if name not in owner:
            raise InputError(str(side), joints_node.key_path(str(name)), f"joint {name!r} is not a moving joint "
                             "of a leg")
    root_data = _inertial_data(ufile, links[root])
    body_node = node.child("body", None, doc="the body (the root link): drag, added mass, buoyancy; its mass and "
                           "centre of mass default to the root link's <inertial>")
    body = None
    if body_node is not None:
        body = _parse_body(body_node, None if root_data is None else root_data.mass,
                           None if root_data is None else root_data.com)
    name = node.string("name", urdf.name, default_doc="the URDF's robot name", doc="the robot's name")
    robot = Robot(name=name, legs=tuple(legs), fluid=_parse_fluid(node),
                  source=node.string("source", "", doc="where the data come from (free text)"),
                  description=node.string("description", "", doc="free text"), file=ufile,
                  body=body)
    node.finish()
    return robot


def _origin_of(jt) -> np.ndarray:
    return np.eye(4) if jt.origin is None else np.asarray(jt.origin, float)


def _group_links(first: str, children: dict) -> list[str]:
    """The link ``first`` and every link fixed to it (through fixed joints only)."""
    out, todo = [], [first]
    while todo:
        at = todo.pop()
        out.append(at)
        todo += [jt.child for jt in children[at] if jt.type == "fixed"]
    return out


def _joint_from_urdf(jt, offset: np.ndarray, frame_link: str, path_part: list, children: dict, links: dict,
                     links_node: Node, joints_node: Node, ufile: str) -> Joint:
    """Model joint of the moving URDF joint ``jt``; ``path_part`` = ``jt`` and the fixed joints after it down
    the chain to ``frame_link`` (the model's link frame, ``offset`` = moving frame <- link frame)."""
    k = np.asarray(jt.axis if jt.axis is not None else (1.0, 0.0, 0.0), float)
    if k.shape != (3,) or not np.all(np.isfinite(k)) or np.linalg.norm(k) < 1e-9:
        raise InputError(ufile, f"joint {jt.name!r} axis", f"expected a non-zero axis, got {k.tolist()}")
    k = k / np.linalg.norm(k)
    lim = jt.limit
    jtype = MOVING[jt.type]

    def bound(x):
        return None if x is None or jt.type == "continuous" or abs(x) >= UNLIMITED else float(x)

    def rate(x):
        return None if x is None or x <= 0 or x >= UNLIMITED else float(x)

    limits = Limits() if lim is None else Limits(lower=bound(lim.lower), upper=bound(lim.upper),
                                                 velocity=rate(lim.velocity), torque=rate(lim.effort))
    if limits.lower is not None and limits.upper is not None and limits.lower >= limits.upper:
        raise InputError(ufile, f"joint {jt.name!r} limit", f"expected lower < upper, got {limits.lower:g} >= "
                         f"{limits.upper:g}")
    # every link rigidly attached to the moving link, with its transform into the model's link frame
    to_frame = {frame_link: np.eye(4)}
    at = frame_link
    for f in reversed(path_part[1:]):  # up the chain: parent = child · inv(origin)
        to_frame[f.parent] = to_frame[at] @ np.linalg.inv(_origin_of(f))
        at = f.parent
    todo = list(to_frame)
    while todo:
        name = todo.pop()
        for c in children[name]:
            if c.type == "fixed" and c.child not in to_frame:
                to_frame[c.child] = to_frame[name] @ _origin_of(c)
                todo.append(c.child)
    rigid = _merged([_moved(d, T) for name, T in to_frame.items()
                     if (d := _inertial_data(ufile, links[name])) is not None])
    link_block = links_node.child(frame_link, {"segments": []}, name="<link name>",
                                  # no block: a link without segments
                                  doc="a link's segments and buoyancy (volume_m3, cob_m), in its URDF frame")
    extra = []
    for name, T in to_frame.items():
        if name != frame_link and links_node.has(name, name="<link name>"):
            other = links_node.child(name, name="<link name>",
                                     doc="a link's segments and buoyancy (volume_m3, cob_m), in its URDF frame")
            for key in other.data:
                if key != "segments":
                    raise other.error(f"link {name!r} is fixed to {frame_link!r}, the model's link frame of joint "
                                      f"{jt.name!r}: give only its segments here ({key} belongs to {frame_link!r}, "
                                      "mass data to the URDF's <inertial>)", str(key))
            extra += [_moved_segment(_parse_segment(s), T) for s in other.children(
                "segments", min_len=0, doc="straight pieces of the link, each with a cross-section (strip theory)")]
            other.finish()
    jnode = joints_node.child(jt.name, {}, name="<joint name>", doc="a moving joint's actuator")
    frame = (0.0, 0.0, 0.0, 0.0, tuple(map(tuple, _origin_of(jt))), tuple(float(x) for x in k))
    joint = _parse_joint(jnode, link_block, {"name": jt.name, "type": jtype, "frame": frame,
                                             "link_offset": None if np.array_equal(offset, np.eye(4))
                                             else tuple(map(tuple, offset)), "rigid": rigid, "limits": limits})
    return replace(joint, segments=joint.segments + tuple(extra)) if extra else joint
