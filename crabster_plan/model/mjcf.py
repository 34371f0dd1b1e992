"""Export a leg or a whole robot as MJCF, so it loads in MuJoCo (the rigid-body part of the model).

MuJoCo knows nothing of strip theory; the export carries the kinematic tree, joint limits, the link
masses and inertias, and visual geometry of the segments. The tests load it to check our rigid-body
``M(q)`` and bias forces against MuJoCo's ``mj_fullM`` and ``qfrc_bias``.

DH to MJCF: ``A_j = J(q_j) F_j`` with the joint motion ``J`` (rotation about / translation along z) first and
the fixed part ``F_j = Rz(theta_j) Tz(d_j) Tx(a_j) Rx(alpha_j)``. MuJoCo body j is therefore placed at
``F_{j-1}`` in body j-1 (at the base pose for j = 1) with its joint along its own z axis, and link j's DH frame
sits at ``F_j`` inside body j; centres of mass and inertias are moved there. A general joint
``A_j = O_j Rot(k_j, q_j) P_j`` (:mod:`crabster_plan.model.robot`) is the same with ``F_j`` replaced by ``P_j``
(its link offset): body j sits at ``P_{j-1} O_j`` in body j-1 with its joint along ``k_j``. The foot, the origin of the
last link frame, is the site ``<leg>/foot`` of the last body.
"""

from __future__ import annotations

import math
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from crabster_plan.io.atomic import write_text_atomic
from crabster_plan.model.constants import GRAVITY
from crabster_plan.model.inertia import link_inertia
from crabster_plan.model.robot import Leg, Robot, joint_parts


def _quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method)."""
    tr = np.trace(R)
    if tr > 0:
        s = 2 * math.sqrt(tr + 1)
        q = [s / 4, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2 * math.sqrt(1 + R[i, i] - R[j, j] - R[k, k])
        q = [0.0] * 4
        q[0] = (R[k, j] - R[j, k]) / s
        q[1 + i] = s / 4
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + k] = (R[k, i] + R[i, k]) / s
    q = np.array(q)
    return q / np.linalg.norm(q)


def _f(v) -> str:
    return " ".join(f"{x:.17g}" for x in np.ravel(v))


def _leg_xml(leg: Leg, rho: float, indent: str) -> list[str]:
    lines = []
    base = np.eye(4)
    base[:3, :3] = np.asarray(leg.base_rotation)
    base[:3, 3] = leg.base_xyz
    place = base
    depth = indent
    for j in leg.joints:
        O, k, F = joint_parts(j)
        if not j.is_dh:
            place = place @ O
        li = link_inertia(j, rho, include_added_mass=False)
        if li.mass <= 0:
            raise ValueError(f"link {j.name} of leg {leg.name} has no mass; MuJoCo needs positive masses")
        lines.append(f'{depth}<body name={quoteattr(leg.name + "/" + j.name)} pos="{_f(place[:3, 3])}" '
                     f'quat="{_f(_quat(place[:3, :3]))}">')
        inner = depth + "  "
        jtype = "hinge" if j.type == "revolute" else "slide"
        rng = ""
        if j.limits.lower is not None and j.limits.upper is not None:
            rng = f' limited="true" range="{j.limits.lower:.17g} {j.limits.upper:.17g}"'
        lines.append(f'{inner}<joint name={quoteattr(leg.name + "/" + j.name)} type="{jtype}" axis="{_f(k)}"{rng}/>')
        R = F[:3, :3]
        com = F[:3, :3] @ li.com + F[:3, 3]
        I = R @ li.inertia_com @ R.T
        full = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
        lines.append(f'{inner}<inertial pos="{_f(com)}" mass="{li.mass:.17g}" fullinertia="{_f(full)}"/>')
        for seg in j.segments:
            p0 = F[:3, :3] @ np.asarray(seg.start) + F[:3, 3]
            p1 = F[:3, :3] @ np.asarray(seg.end) + F[:3, 3]
            r = seg.section.major / 2
            lines.append(f'{inner}<geom type="capsule" fromto="{_f(np.concatenate([p0, p1]))}" size="{r:.6g}" '
                         'contype="0" conaffinity="0" group="1"/>')
        lines.append("")
        place = F
        depth = inner
    # the foot (origin of the last DH frame, what a plan's foot_m places) as a site, so MuJoCo reports it
    lines.append(f'{depth}<site name={quoteattr(leg.name + "/foot")} pos="{_f(place[:3, 3])}" size="0.02"/>')
    for _ in leg.joints:
        depth = depth[:-2]
        lines.append(f"{depth}</body>")
    return [ln for ln in lines if ln != ""]


def to_mjcf(robot: Robot, legs: list[str] | None = None, gravity=GRAVITY) -> str:
    """MJCF text of the robot (all legs, or those named), the robot body fixed at the world origin.

    ``gravity`` [m/s^2] is in the body frame. Fluid density is set to zero: MuJoCo's own lumped fluid
    model is not the strip theory of this package.
    """
    chosen = [robot.leg(n) for n in legs] if legs else list(robot.legs)
    out = [f'<mujoco model={quoteattr(robot.name)}>',
           '  <compiler angle="radian" inertiafromgeom="false"/>',
           f'  <option gravity="{_f(gravity)}" density="0" viscosity="0" integrator="RK4"/>',
           "  <worldbody>"]
    for leg in chosen:
        out += _leg_xml(leg, robot.fluid.density, "    ")
    out += ["  </worldbody>", "</mujoco>", ""]
    return "\n".join(out)


def export_mjcf(robot: Robot, path: str | Path, legs: list[str] | None = None, gravity=GRAVITY) -> Path:
    """Write :func:`to_mjcf` atomically to ``path``."""
    return write_text_atomic(path, to_mjcf(robot, legs, gravity))
