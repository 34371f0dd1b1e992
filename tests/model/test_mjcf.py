"""Rigid-body dynamics against two independent implementations, and the MJCF export.

- MuJoCo: both CR6000 legs and the whole robot are exported with :func:`crabster_plan.model.mjcf.to_mjcf`, loaded,
  and on random states MuJoCo's ``mj_fullM`` and ``qfrc_bias`` are compared with our rigid ``M(q)`` and with
  ``inverse_dynamics(q, qd, 0)`` in vacuum (``C qd + G``), level and tilted gravity; centres of mass too.
- A classic recursive Newton-Euler written here in numpy (Luh-Walker-Paul, base frame, link data from
  :func:`crabster_plan.model.inertia.link_inertia` without added mass): ``M`` column by column and the full
  ``tau = M qdd + C qd + G``. It runs whether or not MuJoCo is installed.
- The ``mjcf`` subcommand writes a file MuJoCo loads.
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

from crabster_plan import LegModel, load_robot
from crabster_plan.cli import main
from crabster_plan.model.inertia import link_inertia
from crabster_plan.model.mjcf import export_mjcf, to_mjcf

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = ROOT / "problems" / "robots"
LEG_FILES = {"rear": ROBOTS / "cr6000_rear_leg.yaml", "forward": ROBOTS / "cr6000_forward_leg.yaml"}
WHOLE = ROBOTS / "cr6000.yaml"
G0 = np.array([0.0, 0.0, -9.80665])
G_TILT = 9.80665 * np.array([0.3, -0.25, -0.92]) / np.linalg.norm([0.3, -0.25, -0.92])
ZERO3 = np.zeros(3)
N_STATES = 20



@pytest.fixture(scope="module")
def vacuum_legs() -> dict[str, LegModel]:
    """Rigid-body models: density 0 switches off drag, added mass and buoyancy."""
    return {k: LegModel(load_robot(p), density=0.0) for k, p in LEG_FILES.items()}


@pytest.fixture(scope="module")
def whole_robot():
    robot = load_robot(WHOLE)
    return robot, [LegModel(robot, leg.name, density=0.0) for leg in robot.legs]


def states(rng, n):
    return rng.uniform(-math.pi, math.pi, n), rng.uniform(-2.0, 2.0, n)


# --------------------------------------------------------------------------------------------------------
# an independent numeric recursive Newton-Euler
# --------------------------------------------------------------------------------------------------------

def dh_matrix(theta, d, a, alpha) -> np.ndarray:
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d],
                     [0, 0, 0, 1.0]])


def numpy_rnea(leg, links, q, qd, qdd, g_base) -> np.ndarray:
    """``tau = M qdd + C qd + G`` by Luh-Walker-Paul in the base frame; gravity as a base acceleration."""
    n = len(leg.joints)
    T = np.eye(4)
    o, R = [T[:3, 3].copy()], [T[:3, :3].copy()]
    for i, j in enumerate(leg.joints):
        rev = j.type == "revolute"
        T = T @ dh_matrix(j.theta + (q[i] if rev else 0.0), j.d + (0.0 if rev else q[i]), j.a, j.alpha)
        o.append(T[:3, 3].copy())
        R.append(T[:3, :3].copy())
    w, dw, a = np.zeros(3), np.zeros(3), -np.asarray(g_base, float)
    f_link, n_link, rc = [], [], []
    for i in range(1, n + 1):
        z, r = R[i - 1][:, 2], o[i] - o[i - 1]
        if leg.joints[i - 1].type == "revolute":
            dw = dw + z * qdd[i - 1] + np.cross(w, z * qd[i - 1])
            w = w + z * qd[i - 1]
            a = a + np.cross(dw, r) + np.cross(w, np.cross(w, r))
        else:
            a = (a + z * qdd[i - 1] + 2 * np.cross(w, z * qd[i - 1]) + np.cross(dw, r)
                 + np.cross(w, np.cross(w, r)))
        li = links[i - 1]
        c = R[i] @ li.com
        ac = a + np.cross(dw, c) + np.cross(w, np.cross(w, c))
        I = R[i] @ li.inertia_com @ R[i].T
        f_link.append(li.mass * ac)
        n_link.append(I @ dw + np.cross(w, I @ w))
        rc.append(o[i] + c)
    tau = np.zeros(n)
    F, N = np.zeros(3), np.zeros(3)  # wrench of links i..n, moment about o[i-1]
    for i in range(n, 0, -1):
        N = N + np.cross(o[i] - o[i - 1], F) + n_link[i - 1] + np.cross(rc[i - 1] - o[i - 1], f_link[i - 1])
        F = F + f_link[i - 1]
        z = R[i - 1][:, 2]
        tau[i - 1] = z @ N if leg.joints[i - 1].type == "revolute" else z @ F
    return tau


@pytest.mark.parametrize("name", list(LEG_FILES))
def test_numpy_rnea_matches_rigid_model(vacuum_legs, name):
    model = vacuum_legs[name]
    leg, n = model.leg, model.n
    links = [link_inertia(j, model.robot.fluid.density, include_added_mass=False) for j in leg.joints]
    rng = np.random.default_rng(51)
    worst_M = worst_tau = 0.0
    for _ in range(N_STATES):
        q, qd = states(rng, n)
        qdd = rng.uniform(-3.0, 3.0, n)
        M_np = np.column_stack([numpy_rnea(leg, links, q, np.zeros(n), e, ZERO3) for e in np.eye(n)])
        M, M_rb, _ = (np.array(x) for x in model.mass_matrix(q))
        worst_M = max(worst_M, rel_err(M_rb, M_np), rel_err(M, M_np))
        for g in (G0, G_TILT):
            tau = np.array(model.inverse_dynamics(q, qd, qdd, ZERO3, g, 0.0)).ravel()
            worst_tau = max(worst_tau, rel_err(tau, numpy_rnea(leg, links, q, qd, qdd, g)))
    assert worst_M < 1e-12, worst_M
    assert worst_tau < 1e-12, worst_tau


# --------------------------------------------------------------------------------------------------------
# MuJoCo
# --------------------------------------------------------------------------------------------------------

def mj_terms(m, d, q, qd) -> tuple[np.ndarray, np.ndarray]:
    d.qpos[:] = q
    d.qvel[:] = qd
    d.qacc[:] = 0.0
    d.ctrl[:] = 0.0
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    return M, d.qfrc_bias.copy()


@needs_mujoco
@pytest.mark.parametrize("name", list(LEG_FILES))
@pytest.mark.parametrize("gravity", [G0, G_TILT], ids=["level", "tilted"])
def test_leg_against_mujoco(vacuum_legs, name, gravity):
    model = vacuum_legs[name]
    n = model.n
    m = mujoco.MjModel.from_xml_string(to_mjcf(model.robot, gravity=gravity))
    d = mujoco.MjData(m)
    assert (m.njnt, m.nq, m.nv) == (n, n, n)
    assert [m.joint(i).name for i in range(n)] == [f"{model.leg.name}/{j}" for j in model.leg.joint_names]
    rng = np.random.default_rng(52)
    worst_M = worst_bias = 0.0
    for _ in range(N_STATES):
        q, qd = states(rng, n)
        M_mj, bias_mj = mj_terms(m, d, q, qd)
        M_rb = np.array(model.mass_matrix(q)[1])
        bias = np.array(model.inverse_dynamics(q, qd, np.zeros(n), ZERO3, gravity, 0.0)).ravel()
        worst_M = max(worst_M, rel_err(M_rb, M_mj))
        worst_bias = max(worst_bias, rel_err(bias, bias_mj))
        # centres of mass of the links: ours by the model's frames, MuJoCo's xipos
        origins = np.array(model.frames(q)[0])
        T = np.eye(4)
        for j, joint in enumerate(model.leg.joints):
            rev = joint.type == "revolute"
            T = T @ dh_matrix(joint.theta + (q[j] if rev else 0.0), joint.d + (0.0 if rev else q[j]), joint.a,
                              joint.alpha)
            assert np.allclose(T[:3, 3], origins[:, j + 1], atol=1e-12)
            com = T[:3, :3] @ link_inertia(joint, 0.0, include_added_mass=False).com + T[:3, 3]
            np.testing.assert_allclose(d.xipos[j + 1], com, atol=1e-12)
    assert worst_M < 1e-9, worst_M
    assert worst_bias < 1e-9, worst_bias


@needs_mujoco
@pytest.mark.parametrize("gravity", [G0, G_TILT], ids=["level", "tilted"])
def test_whole_cr6000_against_mujoco(whole_robot, gravity):
    robot, models = whole_robot
    m = mujoco.MjModel.from_xml_string(to_mjcf(robot, gravity=gravity))
    d = mujoco.MjData(m)
    names = [f"{leg.name}/{j}" for leg in robot.legs for j in leg.joint_names]
    assert m.njnt == m.nv == len(names) == 2 * 6 + 4 * 4
    assert [m.joint(i).name for i in range(m.njnt)] == names
    total_mass = sum(link_inertia(j, 0.0, include_added_mass=False).mass
                     for leg in robot.legs for j in leg.joints)
    assert float(np.sum(m.body_mass)) == pytest.approx(total_mass, rel=1e-12)
    rng = np.random.default_rng(53)
    worst_M = worst_bias = 0.0
    for _ in range(N_STATES):
        qs = [states(rng, mdl.n) for mdl in models]
        q = np.concatenate([s[0] for s in qs])
        qd = np.concatenate([s[1] for s in qs])
        M_mj, bias_mj = mj_terms(m, d, q, qd)
        blocks = [np.array(mdl.mass_matrix(s[0])[1]) for mdl, s in zip(models, qs, strict=True)]
        M = np.zeros_like(M_mj)
        k = 0
        for B in blocks:
            M[k:k + len(B), k:k + len(B)] = B
            k += len(B)
        bias = np.concatenate([
            np.array(mdl.inverse_dynamics(s[0], s[1], np.zeros(mdl.n), ZERO3, gravity, 0.0)).ravel()
            for mdl, s in zip(models, qs, strict=True)])
        worst_M = max(worst_M, rel_err(M, M_mj))
        worst_bias = max(worst_bias, rel_err(bias, bias_mj))
    assert worst_M < 1e-9, worst_M
    assert worst_bias < 1e-9, worst_bias


@needs_mujoco
def test_mujoco_free_motion_matches_forward_dynamics(vacuum_legs):
    """One more route: MuJoCo's qacc with zero controls equals our forward dynamics in vacuum."""
    model = vacuum_legs["forward"]
    n = model.n
    m = mujoco.MjModel.from_xml_string(to_mjcf(model.robot, gravity=G_TILT))
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_LIMIT  # the random states may lie outside the limits
    d = mujoco.MjData(m)
    rng = np.random.default_rng(54)
    for _ in range(5):
        q, qd = states(rng, n)
        d.qpos[:] = q
        d.qvel[:] = qd
        mujoco.mj_forward(m, d)
        qdd = np.array(model.forward_dynamics(q, qd, np.zeros(n), ZERO3, G_TILT, 0.0)).ravel()
        assert rel_err(d.qacc, qdd) < 1e-8


@pytest.fixture(scope="module")
def random_chain(tmp_path_factory):
    """A seeded 6-joint chain with prismatic joints, general DH rows, full inertia tensors (products of
    inertia) and a base with an offset and a general rotation: what the CR6000 files do not exercise."""
    rng = np.random.default_rng(55)
    joints = []
    for i, jtype in enumerate(("revolute", "prismatic", "revolute", "revolute", "prismatic", "revolute")):
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        p = np.sort(rng.uniform(0.02, 0.2, 3))
        p[2] = min(p[2], 0.95 * (p[0] + p[1]))  # triangle inequality
        I = Q @ np.diag(p) @ Q.T
        joints.append({
            "name": f"j{i + 1}", "type": jtype,
            "dh": {"theta_deg": float(rng.uniform(-180, 180)), "d_m": float(rng.uniform(-0.3, 0.3)),
                   "a_m": float(rng.uniform(0.0, 0.5)), "alpha_deg": float(rng.uniform(-180, 180))},
            "link": {"mass_kg": float(rng.uniform(0.5, 5.0)), "com_m": rng.uniform(-0.2, 0.2, 3).tolist(),
                     "inertia_kg_m2": [float(I[0, 0]), float(I[1, 1]), float(I[2, 2]), float(I[0, 1]),
                                       float(I[0, 2]), float(I[1, 2])],
                     "segments": [{"from_m": [0.0, 0.0, 0.0], "to_m": [0.1, 0.05, 0.2],
                                   "section": {"shape": "circle", "diameter_m": 0.05},
                                   "drag": {"model": "cylinder"}}]}})
    spec = {"name": "random_chain", "fluid": {"density_kg_m3": 1025.0},
            "legs": [{"name": "arm", "base": {"xyz_m": [0.4, -0.3, 0.2], "rpy_deg": [35.0, -70.0, 160.0]},
                      "joints": joints}]}
    path = tmp_path_factory.mktemp("chain") / "random_chain.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    return LegModel(load_robot(path), density=0.0)


def test_random_chain_numpy_rnea(random_chain):
    model = random_chain
    leg, n = model.leg, model.n
    links = [link_inertia(j, 0.0, include_added_mass=False) for j in leg.joints]
    R = np.asarray(leg.base_rotation)
    rng = np.random.default_rng(56)
    for _ in range(N_STATES):
        q, qd = states(rng, n)
        qdd = rng.uniform(-3.0, 3.0, n)
        M_np = np.column_stack([numpy_rnea(leg, links, q, np.zeros(n), e, ZERO3) for e in np.eye(n)])
        assert rel_err(np.array(model.mass_matrix(q)[0]), M_np) < 1e-12
        tau = np.array(model.inverse_dynamics(q, qd, qdd, ZERO3, G_TILT, 0.0)).ravel()
        # gravity is given in the body frame; the numpy RNEA works in the leg base frame
        assert rel_err(tau, numpy_rnea(leg, links, q, qd, qdd, R.T @ G_TILT)) < 1e-12


@needs_mujoco
def test_random_chain_against_mujoco(random_chain):
    model = random_chain
    n = model.n
    m = mujoco.MjModel.from_xml_string(to_mjcf(model.robot, gravity=G_TILT))
    d = mujoco.MjData(m)
    assert [int(t) for t in m.jnt_type] == [int(mujoco.mjtJoint.mjJNT_SLIDE if j.type == "prismatic"
                                                 else mujoco.mjtJoint.mjJNT_HINGE) for j in model.leg.joints]
    rng = np.random.default_rng(57)
    worst_M = worst_bias = 0.0
    for _ in range(N_STATES):
        q, qd = states(rng, n)
        M_mj, bias_mj = mj_terms(m, d, q, qd)
        worst_M = max(worst_M, rel_err(np.array(model.mass_matrix(q)[1]), M_mj))
        bias = np.array(model.inverse_dynamics(q, qd, np.zeros(n), ZERO3, G_TILT, 0.0)).ravel()
        worst_bias = max(worst_bias, rel_err(bias, bias_mj))
    assert worst_M < 1e-9, worst_M
    assert worst_bias < 1e-9, worst_bias


# --------------------------------------------------------------------------------------------------------
# the export itself and the mjcf subcommand
# --------------------------------------------------------------------------------------------------------

def test_export_one_leg_of_the_whole_robot(whole_robot, tmp_path):
    robot, _ = whole_robot
    path = export_mjcf(robot, tmp_path / "ml.xml", legs=["middle_left"])
    text = path.read_text(encoding="utf-8")
    assert text == to_mjcf(robot, ["middle_left"])
    assert 'name="middle_left/hip_yaw"' in text and "forward_left" not in text
    if mujoco is not None:
        assert mujoco.MjModel.from_xml_path(str(path)).njnt == 4


@pytest.mark.parametrize("file", ["cr6000_rear_leg.yaml", "cr6000.yaml"])
def test_mjcf_subcommand_writes_a_loadable_file(tmp_path, capsys, file):
    out = tmp_path / "model.xml"
    assert main(["mjcf", str(ROBOTS / file), "-o", str(out)]) == 0
    assert str(out) in capsys.readouterr().out
    robot = load_robot(ROBOTS / file)
    assert out.read_text(encoding="utf-8") == to_mjcf(robot)
    if mujoco is not None:
        m = mujoco.MjModel.from_xml_path(str(out))
        assert m.njnt == sum(leg.dof for leg in robot.legs)
        assert np.allclose(m.opt.gravity, G0) and m.opt.density == 0.0


def test_mjcf_subcommand_with_one_leg(tmp_path, capsys):
    out = tmp_path / "leg.xml"
    assert main(["mjcf", str(WHOLE), "--leg", "forward_right", "-o", str(out)]) == 0
    if mujoco is not None:
        m = mujoco.MjModel.from_xml_path(str(out))
        assert [m.joint(i).name.split("/")[0] for i in range(m.njnt)] == ["forward_right"] * 6
    assert main(["mjcf", str(WHOLE), "--leg", "no_such_leg", "-o", str(tmp_path / "x.xml")]) == 2
    err = capsys.readouterr().err
    assert "no_such_leg" in err and not (tmp_path / "x.xml").exists()


def test_mjcf_rejects_a_massless_link(tmp_path, capsys):
    data = yaml.safe_load(LEG_FILES["rear"].read_text(encoding="utf-8"))
    data["legs"][0]["joints"][2]["link"].pop("material_density_kg_m3")
    path = tmp_path / "massless.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    robot = load_robot(path)
    with pytest.raises(ValueError, match="knee"):
        to_mjcf(robot)
    assert main(["mjcf", str(path), "-o", str(tmp_path / "out.xml")]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "knee" in err and "mass" in err
    assert not (tmp_path / "out.xml").exists()


def test_mjcf_subcommand_output_is_a_folder(tmp_path):
    folder = tmp_path / "out"
    folder.mkdir()
    proc = subprocess.run([sys.executable, "-m", "crabster_plan", "mjcf", str(LEG_FILES["rear"]),
                           "-o", str(folder)], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert "Traceback" not in proc.stderr, proc.stderr
    assert proc.returncode == 2
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and str(folder) in lines[0], proc.stderr
    assert list(folder.iterdir()) == [] and [p.name for p in tmp_path.iterdir()] == ["out"]
