"""URDF in and out (:mod:`crabster_plan.model.urdf`) and general joints (origin, axis) in the model.

- Round trip: every shipped robot file -> URDF + sidecar -> Robot gives the same ``M(q)``, ``C(q, qd) qd``,
  ``G(q)``, drag, lift and the added-mass loads of a current (the uncompiled CasADi functions) to 1e-12.
- General joints against trusted libraries: a hand-written URDF with tilted axes, arbitrary rpy origins, fixed
  joints between and after the moving ones, a prismatic joint and a rotated inertial: joint axes, anchors and
  centres of mass against MuJoCo, link frames against yourdfpy's forward kinematics, ``M`` and the bias forces
  (``C qd + G``) against MuJoCo's ``mj_fullM`` and ``qfrc_bias``.
- The exported URDFs load in yourdfpy and MuJoCo; MuJoCo's total mass is the robot's, its mass matrix of each
  leg ours (rigid body).
- A general joint written in a robot YAML equals the same joint read from a URDF.
- Bad inputs: one InputError naming file and key; the CLI exits 2 with one line.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import mujoco, needs_mujoco, rel_err

from crabster_plan.cli import main
from crabster_plan.io.errors import InputError
from crabster_plan.model.constants import DEG
from crabster_plan.model.hydrodynamics import RECOMMENDED
from crabster_plan.model.inertia import link_inertia
from crabster_plan.model.kinematics import forward_kinematics
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.robot_file import load_robot
from crabster_plan.model.urdf import export_urdf, sidecar_path, to_urdf

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = ROOT / "problems" / "robots"
SHIPPED = sorted(ROBOTS.glob("*.yaml"))
G0 = np.array([0.0, 0.0, -9.81])



def model_terms(model: LegModel, q, qd, qdd, flow, gravity=G0) -> dict[str, np.ndarray]:
    """``M``, ``M qdd``, ``C qd``, ``G``, drag, lift and the added-mass loads of the flow, numerically from the
    uncompiled CasADi functions."""
    out = model.dynamics_terms(q, qd, qdd, flow, gravity, 0.0)
    terms = {k: np.array(out[i]).ravel() for i, k in ((1, "M_qdd"), (2, "C_qd"), (4, "G"), (5, "tau_drag"),
                                                       (6, "tau_lift"), (7, "added_flow"))}
    terms["M"] = np.array(model.mass_matrix(q)[0])
    return terms


# --------------------------------------------------------------------------------------------------------
# round trip of the shipped robots
# --------------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("file", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_round_trip_of_shipped_robots(tmp_path, file):
    robot = load_robot(file)
    urdf, side = export_urdf(robot, tmp_path / f"{file.stem}.urdf")
    assert side == tmp_path / f"{file.stem}.hydro.yaml" and side.is_file()
    back = load_robot(urdf)
    assert back.name == robot.name and back.fluid == robot.fluid and back.body == robot.body
    assert [leg.name for leg in back.legs] == [leg.name for leg in robot.legs]
    rng = np.random.default_rng(170)
    worst = {}
    for leg in robot.legs:
        leg2 = back.leg(leg.name)
        assert leg2.joint_names == leg.joint_names
        np.testing.assert_allclose(leg2.base_xyz, leg.base_xyz, atol=1e-15)
        np.testing.assert_allclose(leg2.base_rotation, leg.base_rotation, atol=1e-15)
        for a, b in zip(leg.joints, leg2.joints, strict=True):
            assert (b.type, b.torque_limit, b.velocity_limit) == (a.type, a.torque_limit, a.velocity_limit)
            assert (b.limits.lower, b.limits.upper, b.actuator) == (a.limits.lower, a.limits.upper, a.actuator)
            assert not b.is_dh and len(b.segments) == len(a.segments)
        m1, m2 = LegModel(robot, leg.name, RECOMMENDED), LegModel(back, leg.name, RECOMMENDED)
        n = m1.n
        for _ in range(3):
            q, qd, qdd = rng.uniform(-2.5, 2.5, n), rng.uniform(-2.0, 2.0, n), rng.uniform(-3.0, 3.0, n)
            flow = rng.uniform(-0.6, 0.6, 3)  # a current past the body: drag, lift and added mass of the flow
            t1, t2 = model_terms(m1, q, qd, qdd, flow), model_terms(m2, q, qd, qdd, flow)
            for k in t1:
                if np.max(np.abs(t1[k])) > 0:
                    worst[k] = max(worst.get(k, 0.0), rel_err(t2[k], t1[k]))
                else:
                    assert np.max(np.abs(t2[k])) == 0.0, k
    assert {"M", "C_qd", "tau_drag"} <= set(worst)
    assert max(worst.values()) < 1e-12, worst


# --------------------------------------------------------------------------------------------------------
# a general URDF against MuJoCo and yourdfpy
# --------------------------------------------------------------------------------------------------------

def _inertial(m, xyz, rpy, I):
    ixx, iyy, izz, ixy, ixz, iyz = I
    return (f'<inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{m}"/><inertia ixx="{ixx}" iyy="{iyy}" '
            f'izz="{izz}" ixy="{ixy}" ixz="{ixz}" iyz="{iyz}"/></inertial>')


GENERAL_URDF = f"""<?xml version="1.0"?>
<robot name="tilted_arm">
  <link name="base_link">{_inertial(5.0, "0 0 0", "0 0 0", (1, 1, 1, 0, 0, 0))}</link>
  <joint name="mount" type="fixed"><parent link="base_link"/><child link="mount"/>
    <origin xyz="0.1 -0.2 0.05" rpy="0.3 -0.2 0.7"/></joint>
  <link name="mount"/>
  <joint name="j1" type="revolute"><parent link="mount"/><child link="l1"/>
    <origin xyz="0.05 0.02 -0.1" rpy="0.4 0.1 -0.3"/><axis xyz="0.3 -0.5 0.81"/>
    <limit lower="-2" upper="2" effort="40" velocity="3"/></joint>
  <link name="l1">{_inertial(2.0, "0.15 0.01 -0.02", "0.2 -0.4 0.9", (0.012, 0.03, 0.035, 0.001, -0.002, 0.0015))}
  </link>
  <joint name="f1" type="fixed"><parent link="l1"/><child link="l1b"/>
    <origin xyz="0.4 0.05 0" rpy="0 0.5 0.2"/></joint>
  <link name="l1b">{_inertial(0.7, "0.03 0 0.01", "0 0 0", (0.002, 0.003, 0.004, 0, 0, 0))}</link>
  <joint name="j2" type="prismatic"><parent link="l1b"/><child link="l2"/>
    <origin xyz="0.1 0 0.05" rpy="-0.6 0.2 0.1"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-0.3" upper="0.3" effort="100" velocity="0.5"/></joint>
  <link name="l2">{_inertial(1.3, "0.0 0.1 0.05", "0 0 0", (0.02, 0.01, 0.025, 0.0, 0.001, 0.0))}</link>
  <joint name="sensor_mount" type="fixed"><parent link="l2"/><child link="sensor"/>
    <origin xyz="0.05 -0.05 0.1" rpy="1.0 0 0"/></joint>
  <link name="sensor">{_inertial(0.4, "0 0 0.02", "0 0 0", (0.001, 0.001, 0.0015, 0, 0, 0))}</link>
  <joint name="j3" type="continuous"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0.25 0.1" rpy="0.9 -0.7 0.3"/><axis xyz="1 1 0"/>
    <limit effort="20" velocity="4"/></joint>
  <link name="l3">{_inertial(0.9, "0 0 -0.15", "0 0 0", (0.008, 0.008, 0.001, 0, 0, 0))}</link>
  <joint name="tip" type="fixed"><parent link="l3"/><child link="foot"/>
    <origin xyz="0 0 -0.3" rpy="0.2 0 0"/></joint>
  <link name="foot"/>
</robot>
"""

GENERAL_SIDECAR = {
    "fluid": {"density_kg_m3": 1025.0, "current_m_s": [0.0, 0.0, 0.0]},
    "legs": [{"name": "arm", "tip_link": "foot"}],
    "links": {
        "l1": {"segments": [{"from_m": [0, 0, 0], "to_m": [0.4, 0.05, 0],
                             "section": {"shape": "circle", "diameter_m": 0.1}}]},
        "l2": {"segments": [{"from_m": [0, 0, 0], "to_m": [0, 0.25, 0.1],
                             "section": {"shape": "flat", "major_m": 0.2, "minor_m": 0.03},
                             "drag": {"model": "flat_plate"}, "lift": {"model": "flat_plate"}}]},
        "l3": {"segments": [{"from_m": [0, 0, 0], "to_m": [0, 0, -0.3],
                             "section": {"shape": "circle", "diameter_m": 0.06}}]},
    },
    "joints": {"j1": {"actuator": {"gear_ratio": 100, "motor_peak_torque_N_m": 0.5,
                                   "motor_continuous_torque_N_m": 0.2, "motor_no_load_speed_rpm": 3000}}},
}


@pytest.fixture
def general_urdf(tmp_path) -> Path:
    path = tmp_path / "tilted.urdf"
    path.write_text(GENERAL_URDF, encoding="utf-8")
    sidecar_path(path).write_text(yaml.safe_dump(GENERAL_SIDECAR), encoding="utf-8")
    return path


def test_general_urdf_reads_into_general_joints(general_urdf):
    robot = load_robot(general_urdf)
    leg = robot.leg()
    assert leg.name == "arm" and leg.joint_names == ("j1", "j2", "j3")
    assert [j.type for j in leg.joints] == ["revolute", "prismatic", "revolute"]
    j1, j2, j3 = leg.joints
    np.testing.assert_allclose(j3.axis, np.array([1, 1, 0]) / math.sqrt(2), atol=1e-16)
    assert (j3.limits.lower, j3.limits.upper, j3.limits.torque) == (None, None, 20.0)  # continuous
    assert j1.torque_limit == 40.0 and j1.actuator.gear_ratio == 100
    assert j1.link_offset is not None and j2.link_offset is None and j3.link_offset is not None
    # merged links: l1 + l1b in l1b's frame, l2 + sensor; segments of l1 moved into l1b, of l3 into foot
    assert j1.inertia.mass == pytest.approx(2.7) and j2.inertia.mass == pytest.approx(1.7)
    assert len(j1.segments) == 1 and len(j3.segments) == 1
    fr = forward_kinematics(leg, np.zeros(3))
    foot_local = np.asarray(fr.o[3]).ravel()
    # the foot is the tip link's origin: 0.3 m from l3's origin along l3's -z, i.e. at l3's segment end
    seg = j3.segments[0]
    np.testing.assert_allclose(seg.end, [0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(np.subtract(seg.start, seg.end)), 0.3, rtol=1e-15)
    assert np.linalg.norm(foot_local) > 0.3


def _yourdfpy_poses(path: Path, q) -> dict[str, np.ndarray]:
    import yourdfpy

    u = yourdfpy.URDF.load(str(path), load_meshes=False)
    u.update_cfg(np.asarray(q, float))
    return {name: u.get_transform(name, "base_link") for name in u.link_map}


@needs_mujoco
def test_general_urdf_against_mujoco_and_yourdfpy(general_urdf):
    robot = load_robot(general_urdf)
    model = LegModel(robot, density=0.0)  # rigid body: no added mass, no buoyancy, no drag
    leg = model.leg
    m = mujoco.MjModel.from_xml_path(str(general_urdf))
    d = mujoco.MjData(m)
    assert [m.joint(i).name for i in range(m.njnt)] == ["j1", "j2", "j3"]
    Rb, pb = np.asarray(leg.base_rotation), np.asarray(leg.base_xyz)
    rng = np.random.default_rng(171)
    worst = {"M": 0.0, "bias": 0.0, "G": 0.0}
    for _ in range(8):
        q = np.array([rng.uniform(-2, 2), rng.uniform(-0.3, 0.3), rng.uniform(-3, 3)])
        qd = rng.uniform(-2, 2, 3)
        d.qpos[:], d.qvel[:] = q, 0.0
        mujoco.mj_forward(m, d)
        M_mj = np.zeros((3, 3))
        mujoco.mj_fullM(m, d, M_mj)
        G_mj = d.qfrc_bias.copy()
        d.qvel[:] = qd
        mujoco.mj_forward(m, d)
        bias_mj = d.qfrc_bias.copy()
        worst["M"] = max(worst["M"], rel_err(np.array(model.mass_matrix(q)[1]), M_mj))
        worst["G"] = max(worst["G"], rel_err(np.array(model.inverse_dynamics(q, 0 * q, 0 * q, np.zeros(3), G0,
                                                                              0.0)).ravel(), G_mj))
        worst["bias"] = max(worst["bias"], rel_err(np.array(model.inverse_dynamics(q, qd, 0 * q, np.zeros(3), G0,
                                                                                   0.0)).ravel(), bias_mj))
        fr = forward_kinematics(leg, q)
        poses = _yourdfpy_poses(general_urdf, q)
        for i, (joint, frame_link) in enumerate(zip(leg.joints, ("l1b", "l2", "foot"), strict=True)):
            # joint axis and anchor against MuJoCo, in the body (= world) frame
            np.testing.assert_allclose(Rb @ np.asarray(fr.axes[i]).ravel(), d.xaxis[i], atol=1e-12)
            np.testing.assert_allclose(Rb @ np.asarray(fr.points[i]).ravel() + pb, d.xanchor[i], atol=1e-12)
            # the model's link frames against yourdfpy's forward kinematics
            T = poses[frame_link]
            np.testing.assert_allclose(Rb @ np.asarray(fr.o[i + 1]).ravel() + pb, T[:3, 3], atol=1e-12)
            np.testing.assert_allclose(Rb @ np.asarray(fr.R[i + 1]), T[:3, :3], atol=1e-12)
            # centre of mass of the merged link against MuJoCo's (fused static bodies)
            li = link_inertia(joint, 0.0, include_added_mass=False)
            com = Rb @ (np.asarray(fr.o[i + 1]).ravel() + np.asarray(fr.R[i + 1]) @ li.com) + pb
            np.testing.assert_allclose(com, d.xipos[m.jnt_bodyid[i]], atol=1e-12)
            assert li.mass == pytest.approx(m.body_mass[m.jnt_bodyid[i]], rel=1e-14)
    assert max(worst.values()) < 1e-9, worst


# --------------------------------------------------------------------------------------------------------
# the exported URDFs in yourdfpy and MuJoCo
# --------------------------------------------------------------------------------------------------------

def _floating(urdf_text: str) -> str:
    """The URDF with its base link on a floating joint, so that MuJoCo keeps the body's mass (a fixed root is
    merged into the world); the legs' joint block of the mass matrix is the fixed-base one."""
    return urdf_text.replace('<link name="base_link"', '<link name="world"/>\n  <joint name="float" type="floating">'
                             '<parent link="world"/><child link="base_link"/></joint>\n  <link name="base_link"', 1)


@pytest.mark.parametrize("file", [f for f in SHIPPED if f.stem != "scara_paper"], ids=lambda p: p.stem)
def test_exported_urdf_loads_in_yourdfpy_and_mujoco(tmp_path, file):
    import yourdfpy

    robot = load_robot(file)
    path, _ = export_urdf(robot, tmp_path / "robot.urdf")
    u = yourdfpy.URDF.load(str(path), load_meshes=False)
    several = len(robot.legs) > 1
    names = [f"{leg.name}__{j}" if several else j for leg in robot.legs for j in leg.joint_names]
    assert u.actuated_joint_names == names
    for leg in robot.legs:
        for j in leg.joints:
            uj = u.joint_map[f"{leg.name}__{j.name}" if several else j.name]
            assert (uj.limit.lower, uj.limit.upper) == (j.limits.lower, j.limits.upper)
            assert (uj.limit.effort, uj.limit.velocity) == (j.torque_limit, j.velocity_limit)
    if mujoco is None:
        return
    text = path.read_text(encoding="utf-8")
    m = mujoco.MjModel.from_xml_string(_floating(text) if robot.body is not None else text)
    d = mujoco.MjData(m)
    mass = sum(link_inertia(j, 0.0, include_added_mass=False).mass for leg in robot.legs for j in leg.joints)
    mass += robot.body.mass if robot.body is not None else 0.0
    assert mujoco.mj_getTotalmass(m) == pytest.approx(mass, rel=1e-13)
    rng = np.random.default_rng(172)
    models = [LegModel(robot, leg.name, density=0.0) for leg in robot.legs]
    for _ in range(4):
        d.qpos[:] = 0.0
        if robot.body is not None:
            d.qpos[3] = 1.0  # the free joint's unit quaternion
        qs = [rng.uniform(-math.pi, math.pi, mdl.n) for mdl in models]
        for leg, q in zip(robot.legs, qs, strict=True):
            for j, qj in zip(leg.joints, q, strict=True):
                d.qpos[m.joint(f"{leg.name}__{j.name}" if several else j.name).qposadr[0]] = qj
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        for leg, mdl, q in zip(robot.legs, models, qs, strict=True):
            idx = [m.joint(f"{leg.name}__{j}" if several else j).dofadr[0] for j in leg.joint_names]
            assert rel_err(M[np.ix_(idx, idx)], np.array(mdl.mass_matrix(q)[1])) < 1e-12


def test_one_leg_and_the_cli(tmp_path, capsys):
    out = tmp_path / "leg.urdf"
    assert main(["urdf", str(ROBOTS / "cr6000.yaml"), "--leg", "rear_left", "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert str(out) in printed and str(sidecar_path(out)) in printed
    robot = load_robot(ROBOTS / "cr6000.yaml")
    assert out.read_text(encoding="utf-8") == to_urdf(robot, ["rear_left"])
    back = load_robot(out)
    assert [leg.name for leg in back.legs] == ["rear_left"] and back.leg().joint_names == robot.leg(
        "rear_left").joint_names
    assert sorted(p.name for p in tmp_path.iterdir()) == ["leg.hydro.yaml", "leg.urdf"]


# --------------------------------------------------------------------------------------------------------
# the general joint form of the robot YAML
# --------------------------------------------------------------------------------------------------------

GENERAL = [  # name, type, origin xyz [m], origin rpy [deg], axis
    ("j1", "revolute", [0.05, 0.02, -0.1], [20.0, 5.0, -15.0], [0.3, -0.5, 0.81]),
    ("j2", "prismatic", [0.4, 0.05, 0.0], [-30.0, 10.0, 5.0], [0.0, 0.6, 0.8]),
    ("j3", "revolute", [0.0, 0.1, 0.3], [0.0, 45.0, 0.0], [1.0, 1.0, 0.0]),
]
LINKS = [  # mass, com, inertia (6), segment
    (2.0, [0.2, 0.0, 0.0], [0.01, 0.02, 0.02, 0.001, 0.0, 0.0],
     {"from_m": [0, 0, 0], "to_m": [0.4, 0.05, 0], "section": {"shape": "circle", "diameter_m": 0.1}}),
    (1.1, [0.0, 0.1, 0.0], [0.02, 0.01, 0.02, 0.0, 0.0, 0.002],
     {"from_m": [0, 0, 0], "to_m": [0, 0.1, 0.3], "section": {"shape": "flat", "major_m": 0.2, "minor_m": 0.04,
                                                               "sigma0_deg": 25},
      "drag": {"model": "flat_plate"}, "lift": {"model": "flat_plate", "C_N": 1.5}}),
    (0.6, [0.0, 0.0, 0.1], [0.004, 0.004, 0.001, 0.0, 0.0, 0.0],
     {"from_m": [0, 0, 0], "to_m": [0, 0, 0.2], "section": {"shape": "ellipse", "major_m": 0.08, "minor_m": 0.05},
      "drag": {"model": "table", "sigma_deg": [0, 45, 90, 135], "C": [0.4, 1.0, 1.6, 1.0], "period_deg": 180}}),
]
BASE = ([0.1, -0.2, 0.05], [10.0, -5.0, 30.0])


def _general_yaml() -> dict:
    joints = []
    for (name, jtype, xyz, rpy, axis), (mass, com, inertia, seg) in zip(GENERAL, LINKS, strict=True):
        unit = "deg" if jtype == "revolute" else "m"
        joints.append({"name": name, "type": jtype, "origin": {"xyz_m": xyz, "rpy_deg": rpy}, "axis": axis,
                       "limits": {f"lower_{unit}": -0.25, f"upper_{unit}": 0.5},
                       "link": {"mass_kg": mass, "com_m": com, "inertia_kg_m2": inertia, "segments": [seg]}})
    return {"name": "general", "fluid": {"density_kg_m3": 1025.0, "current_m_s": [0.2, -0.1, 0.0]},
            "legs": [{"name": "arm", "base": {"xyz_m": BASE[0], "rpy_deg": BASE[1]}, "joints": joints}]}


def _general_urdf_files(tmp_path: Path) -> Path:
    """The robot of :func:`_general_yaml` written by hand as a URDF (radians) and a sidecar."""
    def rad(v):
        return " ".join(repr(x * DEG) for x in v)

    def num(v):
        return " ".join(repr(float(x)) for x in v)

    parts = ['<robot name="general">', '<link name="base_link"/>',
             f'<joint name="mount" type="fixed"><parent link="base_link"/><child link="mount"/>'
             f'<origin xyz="{num(BASE[0])}" rpy="{rad(BASE[1])}"/></joint>', '<link name="mount"/>']
    parent, links = "mount", {}
    for (name, jtype, xyz, rpy, axis), (mass, com, inertia, seg) in zip(GENERAL, LINKS, strict=True):
        lo, hi = (-0.25 * DEG, 0.5 * DEG) if jtype == "revolute" else (-0.25, 0.5)
        parts.append(f'<joint name="{name}" type="{jtype}"><parent link="{parent}"/><child link="{name}"/>'
                     f'<origin xyz="{num(xyz)}" rpy="{rad(rpy)}"/><axis xyz="{num(axis)}"/>'
                     f'<limit lower="{lo!r}" upper="{hi!r}" effort="1e30" velocity="1e30"/></joint>')
        ixx, iyy, izz, ixy, ixz, iyz = inertia
        parts.append(f'<link name="{name}"><inertial><origin xyz="{num(com)}"/><mass value="{mass}"/>'
                     f'<inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="{ixy}" ixz="{ixz}" iyz="{iyz}"/>'
                     '</inertial></link>')
        links[name] = {"segments": [seg]}
        parent = name
    parts.append("</robot>")
    path = tmp_path / "general.urdf"
    path.write_text("\n".join(parts), encoding="utf-8")
    side = {"fluid": {"density_kg_m3": 1025.0, "current_m_s": [0.2, -0.1, 0.0]},
            "legs": [{"name": "arm", "tip_link": "j3"}], "links": links}
    sidecar_path(path).write_text(yaml.safe_dump(side), encoding="utf-8")
    return path


def test_general_yaml_joint_equals_the_urdf_joint(tmp_path):
    yml = tmp_path / "general.yaml"
    yml.write_text(yaml.safe_dump(_general_yaml(), sort_keys=False), encoding="utf-8")
    from_yaml = load_robot(yml)
    from_urdf = load_robot(_general_urdf_files(tmp_path))
    a, b = from_yaml.leg(), from_urdf.leg()
    np.testing.assert_allclose(b.base_xyz, a.base_xyz, atol=1e-15)
    np.testing.assert_allclose(b.base_rotation, a.base_rotation, atol=1e-15)
    for ja, jb in zip(a.joints, b.joints, strict=True):
        assert not ja.is_dh and ja.link_offset is None and jb.link_offset is None
        assert (ja.name, ja.type, ja.limits, ja.segments, ja.inertia) == (jb.name, jb.type, jb.limits, jb.segments,
                                                                         jb.inertia)
        np.testing.assert_allclose(jb.origin, ja.origin, atol=1e-15)
        np.testing.assert_allclose(jb.axis, ja.axis, atol=1e-16)
        assert np.linalg.norm(ja.axis) == pytest.approx(1.0, abs=1e-15)
    ma, mb = LegModel(from_yaml), LegModel(from_urdf)
    rng = np.random.default_rng(173)
    for _ in range(3):
        q, qd, qdd = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        ta, tb = model_terms(ma, q, qd, qdd, (0.2, -0.1, 0.0)), model_terms(mb, q, qd, qdd, (0.2, -0.1, 0.0))
        for k in ta:
            assert rel_err(tb[k], ta[k]) < 1e-12, k
    # YAML -> URDF: a general joint without link offset is one URDF joint and one link
    text = to_urdf(from_yaml)
    assert "__moving" not in text and text.count("<joint ") == 4


def test_joint_general_constructor_equals_the_yaml_joint():
    from crabster_plan.model.robot import Joint, Node, _parse_robot, rpy_matrix

    robot = _parse_robot(Node(_general_yaml(), "general.yaml"), Path("general.yaml"), 0)
    for (name, jtype, xyz, rpy, axis), joint in zip(GENERAL, robot.leg().joints, strict=True):
        made = Joint.general(name, jtype, xyz, rpy=[a * DEG for a in rpy], axis=axis, segments=joint.segments,
                             inertia=joint.inertia, limits=joint.limits)
        assert made == joint
        R = rpy_matrix(*(a * DEG for a in rpy))
        assert Joint.general(name, jtype, xyz, rotation=R, axis=axis, segments=joint.segments,
                             inertia=joint.inertia, limits=joint.limits) == joint
    with pytest.raises(ValueError, match="non-zero"):
        Joint.general("j", axis=(0, 0, 0))


def test_general_yaml_form_against_the_numpy_reference():
    """A general chain through the CasADi model and the independent numpy strips (own chain, scipy rotations)."""
    from crabster_plan.model.reference import fluid_torque_strips
    from crabster_plan.model.robot import Node, _parse_robot

    robot = _parse_robot(Node(_general_yaml(), "general.yaml"), Path("general.yaml"), 0)
    model = LegModel(robot, quadrature=RECOMMENDED)
    rng = np.random.default_rng(174)
    for _ in range(3):
        q, qd, flow = rng.uniform(-1, 1, 3), rng.uniform(-1.5, 1.5, 3), rng.uniform(-0.3, 0.3, 3)
        ours = model.fluid_torque(q, qd, flow, 0.0)
        ref = fluid_torque_strips(model.leg, model.rho, q, qd, flow, strips=4000)
        assert rel_err(np.array(ours[2]).ravel(), ref["tau_fluid"]) < 1e-5
        np.testing.assert_allclose(np.array(ours[4]).ravel(), ref["force_body"], rtol=1e-5, atol=1e-9)


@needs_mujoco
@pytest.mark.parametrize("source", ["yaml", "urdf"])
def test_general_joints_in_the_mjcf_export(tmp_path, general_urdf, source):
    """The MJCF writer places general joints (origins, tilted axes, link offsets) as MuJoCo sees them."""
    from crabster_plan.model.mjcf import to_mjcf
    from crabster_plan.model.robot import Node, _parse_robot

    robot = (_parse_robot(Node(_general_yaml(), "general.yaml"), Path("general.yaml"), 0) if source == "yaml"
             else load_robot(general_urdf))
    model = LegModel(robot, density=0.0)
    m = mujoco.MjModel.from_xml_string(to_mjcf(robot, gravity=G0))
    d = mujoco.MjData(m)
    rng = np.random.default_rng(176)
    for _ in range(5):
        q, qd = rng.uniform(-0.2, 0.2, 3), rng.uniform(-2, 2, 3)
        d.qpos[:], d.qvel[:] = q, qd
        mujoco.mj_forward(m, d)
        M = np.zeros((3, 3))
        mujoco.mj_fullM(m, d, M)
        assert rel_err(np.array(model.mass_matrix(q)[1]), M) < 1e-12
        tau = np.array(model.inverse_dynamics(q, qd, 0 * q, np.zeros(3), G0, 0.0)).ravel()
        assert rel_err(tau, d.qfrc_bias) < 1e-11


def test_general_chain_coriolis_is_the_christoffel_term_of_M():
    """With added mass (not Galilean invariant like a rigid body, so the RNEA's carrying of velocities between a
    general joint's axis point and the frame origins matters): the RNEA's ``C qd`` and ``M qdd`` equal the
    Lagrangian ones of the independently assembled ``M(q) = sum J^T S J``."""
    import casadi as ca

    from crabster_plan.model.robot import Node, _parse_robot

    robot = _parse_robot(Node(_general_yaml(), "general.yaml"), Path("general.yaml"), 0)
    model = LegModel(robot)
    q, qd = ca.SX.sym("q", 3), ca.SX.sym("qd", 3)
    M = model.mass_matrix(q)[0]
    T = 0.5 * ca.mtimes([qd.T, M, qd])
    christoffel = ca.Function("c", [q, qd], [ca.jtimes(ca.gradient(T, qd), q, qd) - ca.gradient(T, q), M])
    rng = np.random.default_rng(175)
    for _ in range(4):
        x, xd, xdd = rng.uniform(-1.5, 1.5, (3, 3))
        out = model.dynamics_terms(x, xd, xdd, np.zeros(3), np.zeros(3), 0.0)
        c_ref, M_ref = (np.array(v) for v in christoffel(x, xd))
        assert rel_err(np.array(out[2]).ravel(), c_ref.ravel()) < 1e-12
        assert rel_err(np.array(out[1]).ravel(), M_ref @ xdd) < 1e-12


# --------------------------------------------------------------------------------------------------------
# bad inputs
# --------------------------------------------------------------------------------------------------------

def _leg_yaml(tmp_path: Path, joint_patch) -> Path:
    data = yaml.safe_load((ROBOTS / "cr6000_rear_leg.yaml").read_text(encoding="utf-8"))
    joint_patch(data["legs"][0]["joints"][1])
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


@pytest.mark.parametrize("patch, key, words", [
    (lambda j: j.update(axis=[0, 0, 1]), "legs[0].joints[1].axis", "not both"),
    (lambda j: j.pop("dh"), "legs[0].joints[1].dh", "origin"),
    (lambda j: (j.pop("dh"), j.update(axis=[0, 0, 0])), "legs[0].joints[1].axis", "non-zero"),
    (lambda j: (j.pop("dh"), j.update(origin={"xyz_m": [0, 0, 0]})), "legs[0].joints[1].axis", "axis"),
], ids=["both", "neither", "zero_axis", "origin_without_axis"])
def test_bad_general_yaml_joint(tmp_path, patch, key, words):
    path = _leg_yaml(tmp_path, patch)
    with pytest.raises(InputError) as err:
        load_robot(path)
    assert err.value.file == str(path) and err.value.key == key and words in err.value.expected


def _edit(text: str, old: str, new: str) -> str:
    assert old in text
    return text.replace(old, new, 1)


BAD_URDF = [  # (what, edit of the URDF text or of the sidecar dict, file: "urdf" | "sidecar", key, words)
    ("malformed", lambda t: t[: len(t) // 2], "urdf", None, "not a valid URDF"),
    ("mimic", lambda t: _edit(t, '<axis xyz="1 1 0"/>', '<axis xyz="1 1 0"/><mimic joint="j1"/>'), "urdf",
     "joint 'j3'", "mimic"),
    ("floating", lambda t: _edit(t, 'name="j3" type="continuous"', 'name="j3" type="floating"'), "urdf",
     "joint 'j3'", "floating"),
    ("planar", lambda t: _edit(t, 'name="j2" type="prismatic"', 'name="j2" type="planar"'), "urdf",
     "joint 'j2'", "planar"),
    ("zero_axis", lambda t: _edit(t, '<axis xyz="1 1 0"/>', '<axis xyz="0 0 0"/>'), "urdf", "joint 'j3' axis",
     "non-zero"),
    ("unknown_link", lambda s: s["links"].update(nope={"segments": []}), "sidecar", "links.nope", "no link 'nope'"),
    ("unknown_joint", lambda s: s["joints"].update(jx={}), "sidecar", "joints.jx", "no joint 'jx'"),
    ("fixed_joint_key", lambda s: s["joints"].update(f1={}), "sidecar", "joints.f1", "not a moving joint"),
    ("body_link", lambda s: s["links"].update(base_link={"segments": []}), "sidecar", "links.base_link",
     "not part of a leg"),
    ("mass_in_sidecar", lambda s: s["links"].update(foot={"segments": [], "mass_kg": 1.0}), "sidecar",
     "links.foot.mass_kg", "<inertial>"),
    ("volume_on_fixed_link", lambda s: s["links"]["l3"].update(volume_m3=0.01), "sidecar", "links.l3.volume_m3",
     "fixed to 'foot'"),
    ("bad_segment", lambda s: s["links"]["l3"]["segments"][0].update(to_m=[0, 0]), "sidecar",
     "links.l3.segments[0].to_m", "3 numbers"),
    ("unknown_tip", lambda s: s["legs"][0].update(tip_link="toe"), "sidecar", "legs[0].tip_link", "no link 'toe'"),
    ("missing_sidecar", None, "sidecar", None, "missing"),
    ("not_a_tree", lambda t: _edit(t, '<link name="foot"/>', '<link name="foot"/><joint name="loop" type="fixed">'
     '<parent link="l1"/><child link="foot"/></joint>'), "urdf", "joint 'loop'", "a URDF is a tree"),
    ("duplicate_link", lambda t: _edit(t, '<link name="foot"/>', '<link name="foot"/><link name="foot"/>'), "urdf",
     "link 'foot'", "unique"),
    ("not_robot", lambda t: "<sdf><model/></sdf>", "urdf", None, "not <robot>"),
    ("joint_on_no_leg", lambda t: _edit(t, '<link name="foot"/>', '<link name="foot"/><joint name="toe" '
     'type="revolute"><parent link="l2"/><child link="toe"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" '
     'effort="1" velocity="1"/></joint><link name="toe"/>'), "urdf", "joint 'toe'", "on no leg"),
    ("shared_joint", lambda s: s.update(legs=[{"name": "a", "tip_link": "foot"}, {"name": "b", "tip_link": "sensor"}]),
     "sidecar", "legs", "legs 'a' and 'b' share the joint 'j1'"),
    ("shared_leaf", lambda t: _edit(t, '<link name="foot"/>', '<link name="foot"/><joint name="toe" type="fixed">'
     '<parent link="l3"/><child link="toe"/></joint><link name="toe"/>'), "urdf-no-legs", "joint 'j1'",
     "share the joint 'j1'"),
]


@pytest.mark.parametrize("what, edit, where, key, words", BAD_URDF, ids=[b[0] for b in BAD_URDF])
def test_bad_urdf_inputs(tmp_path, capsys, what, edit, where, key, words):
    path = tmp_path / "tilted.urdf"
    side = sidecar_path(path)
    text, data = GENERAL_URDF, yaml.safe_load(yaml.safe_dump(GENERAL_SIDECAR))
    if where == "urdf-no-legs":  # the legs found from the URDF's leaves, not named in the sidecar
        where = "urdf"
        data.pop("legs")
    if where == "urdf":
        text = edit(text)
    elif edit is not None:
        edit(data)
    path.write_text(text, encoding="utf-8")
    if what != "missing_sidecar":
        side.write_text(yaml.safe_dump(data), encoding="utf-8")
    with pytest.raises(InputError) as err:
        load_robot(path)
    assert err.value.file == str(path if where == "urdf" else side), str(err.value)
    assert err.value.key == key and words in err.value.expected, str(err.value)
    out = tmp_path / "out.urdf"
    assert main(["urdf", str(path), "-o", str(out)]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and str(err.value) in lines[0]
    assert not out.exists()


@pytest.mark.parametrize("out", ["robot.xml", "folder/x.urdf", "existing_dir.urdf"])
def test_cli_refuses_a_bad_output_before_work(tmp_path, out):
    (tmp_path / "existing_dir.urdf").mkdir()
    before = sorted(p.name for p in tmp_path.iterdir())
    proc = subprocess.run([sys.executable, "-m", "crabster_plan", "urdf", str(ROBOTS / "cr6000_rear_leg.yaml"),
                           "-o", str(tmp_path / out)], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert "Traceback" not in proc.stderr, proc.stderr
    assert proc.returncode == 2
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and "-o" in lines[0], proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_readme_sidecar_example_loads(tmp_path):
    """README's sidecar example is a complete sidecar of the exported rear leg."""
    block = (ROOT / "README.md").read_text(encoding="utf-8").split("## URDF")[1].split("```yaml\n")[1]
    robot = load_robot(ROBOTS / "cr6000_rear_leg.yaml")
    path, side = export_urdf(robot, tmp_path / "rear.urdf")
    side.write_text(block.split("```")[0], encoding="utf-8")
    leg = load_robot(path).leg()
    assert leg.joint_names == robot.leg().joint_names
    assert [len(j.segments) for j in leg.joints] == [0, 0, 0, 1]
    assert leg.joints[3].segments[0] == robot.leg().joints[3].segments[0]
    a, b = leg.joints[3].actuator, robot.leg().joints[3].actuator
    assert (a.joint_peak_torque, a.joint_no_load_speed) == (b.joint_peak_torque, b.joint_no_load_speed)
