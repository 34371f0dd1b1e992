"""``crabster-plan fk`` and ``ik``: the points of a posture and the posture of a foot position.

- fk against MuJoCo on the MJCF export of the shipped robots (body origins, the foot site and the segment
  capsules' end points at random postures, to 1e-9 m), and against a product of 4x4 DH matrices written here in
  numpy (also a chain with prismatic joints and a rotated base).
- ik: the foot of the posture found (by the numpy product) is the target to 1e-6 m for targets sampled as the
  feet of random in-limit postures; the posture lies within the limits; the same call gives the same bits; the
  posture is the one a plan's ``foot_m`` resolves to. A point beyond the leg's reach (closed form: coxa + femur +
  tibia) and a point reachable only outside the limits are refused with exit 3 and one line saying why; the
  posture outside the limits it reports does reach the point, and no sampled in-limit posture comes nearer than
  the nearest point reported.
- Bad input: one line naming the option and what was expected, exit 2.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import yaml

from crabster_plan import LegModel, load_robot
from crabster_plan.cli import main
from crabster_plan.model.mjcf import to_mjcf
from crabster_plan.model.points import leg_points_body, mid_range, point_labels, solve_foot_ik
from crabster_plan.plan.problem import load_problem
from crabster_plan.plan.transcription import end_postures

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = ROOT / "problems" / "robots"
REAR = ROBOTS / "cr6000_rear_leg.yaml"
FORWARD = ROBOTS / "cr6000_forward_leg.yaml"
WHOLE = ROBOTS / "cr6000.yaml"
LEGS = [(REAR, "rear"), (FORWARD, "forward"), (WHOLE, "middle_left"), (WHOLE, "forward_right")]

try:
    import mujoco
except ImportError:  # pragma: no cover - MuJoCo is a test extra
    mujoco = None
needs_mujoco = pytest.mark.skipif(mujoco is None, reason="mujoco is not installed")


def dh(theta, d, a, alpha) -> np.ndarray:
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d],
                     [0, 0, 0, 1.0]])


def numpy_frames(leg, q) -> list[np.ndarray]:
    """Body <- frame i (i = 0..n) as 4x4 products: the base pose, then one DH matrix per joint."""
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = np.asarray(leg.base_rotation), leg.base_xyz
    out = [T]
    for j, qj in zip(leg.joints, q, strict=True):
        rev = j.type == "revolute"
        T = T @ dh(j.theta + (qj if rev else 0.0), j.d + (0.0 if rev else qj), j.a, j.alpha)
        out.append(T)
    return out


def numpy_foot(leg, q) -> np.ndarray:
    return numpy_frames(leg, q)[-1][:3, 3]


def in_limits(leg, rng) -> np.ndarray:
    lo, hi = leg.position_limits()
    return rng.uniform(np.where(np.isfinite(lo), lo, -math.pi), np.where(np.isfinite(hi), hi, math.pi))


def run(capsys, *args) -> tuple[int, str, str]:
    capsys.readouterr()
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def fk_json(capsys, robot, leg, q) -> dict:
    code, out, err = run(capsys, "fk", robot, "--leg", leg, "--rad", "--q", ",".join(repr(float(v)) for v in q),
                         "--json")
    assert code == 0 and err == "", err
    return json.loads(out)


# --------------------------------------------------------------------------------------------------------
# fk
# --------------------------------------------------------------------------------------------------------

@needs_mujoco
@pytest.mark.parametrize(("robot", "leg"), LEGS, ids=[f"{p.stem}-{g}" for p, g in LEGS])
def test_fk_against_mujoco(capsys, robot, leg):
    lg = load_robot(robot).leg(leg)
    m = mujoco.MjModel.from_xml_string(to_mjcf(load_robot(robot), [leg]))
    d = mujoco.MjData(m)
    n = lg.dof
    body = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{leg}/{j}") for j in lg.joint_names]
    foot_site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{leg}/foot")
    assert foot_site >= 0 and min(body) >= 0
    rng = np.random.default_rng(71)
    worst = 0.0
    for _ in range(12):
        q = rng.uniform(-math.pi, math.pi, n)
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        doc = fk_json(capsys, robot, leg, q)
        assert [f["name"] for f in doc["frames"]] == ["base", *lg.joint_names]
        # MuJoCo body j sits at DH frame j-1 (its joint turns it about its own z); the foot is a site
        frames = np.array([f["body_m"] for f in doc["frames"]])
        expect = np.vstack([d.xpos[body], d.site_xpos[foot_site]])
        worst = max(worst, float(np.max(np.abs(frames - expect))))
        np.testing.assert_allclose(doc["foot"]["body_m"], d.site_xpos[foot_site], atol=1e-9)
        # leg base frame: the first body's frame turned back by q1 about its z
        c, s = math.cos(q[0]), math.sin(q[0])
        R0 = d.xmat[body[0]].reshape(3, 3) @ np.array([[c, s, 0], [-s, c, 0], [0, 0, 1.0]])
        base = (frames - d.xpos[body[0]]) @ R0
        np.testing.assert_allclose(np.array([f["base_m"] for f in doc["frames"]]), base, atol=1e-9)
        # segments: MuJoCo's capsule from..to, link by link: centre +/- half length along the geom's z axis,
        # which MuJoCo turns from the second point towards the first
        seg = [(g, int(m.geom_bodyid[g])) for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE]
        assert len(seg) == len(doc["segments"]) == sum(len(j.segments) for j in lg.joints)
        for (g, b), s_doc in zip(seg, doc["segments"], strict=True):
            assert b == body[lg.joint_names.index(s_doc["link"])]
            axis = d.geom_xmat[g].reshape(3, 3)[:, 2] * m.geom_size[g][1]
            np.testing.assert_allclose(s_doc["start_body_m"], d.geom_xpos[g] + axis, atol=1e-9)
            np.testing.assert_allclose(s_doc["end_body_m"], d.geom_xpos[g] - axis, atol=1e-9)
    assert worst < 1e-9, worst


@pytest.fixture(scope="module")
def slider_chain(tmp_path_factory) -> Path:
    """A 4-joint chain with two prismatic joints, general DH rows and a rotated, offset base."""
    joints = []
    for i, (jtype, th, d, a, al) in enumerate((("revolute", 20, 0.1, 0.3, 60), ("prismatic", -35, 0.2, 0.1, -90),
                                                ("revolute", 110, -0.05, 0.4, 30), ("prismatic", 0, 0.3, 0.0, 0))):
        lim = {"lower_deg": -90, "upper_deg": 90} if jtype == "revolute" else {"lower_m": -0.2, "upper_m": 0.3}
        segment = {"from_m": [0.0, 0.0, 0.0], "to_m": [0.1, 0.05, 0.2],
                   "section": {"shape": "circle", "diameter_m": 0.05}}
        joints.append({"name": f"j{i + 1}", "type": jtype,
                       "dh": {"theta_deg": th, "d_m": d, "a_m": a, "alpha_deg": al}, "limits": lim,
                       "link": {"mass_kg": 1.0, "inertia_kg_m2": [0.01, 0.01, 0.01], "segments": [segment]}})
    spec = {"name": "slider_chain", "legs": [{"name": "arm", "base": {"xyz_m": [0.4, -0.3, 0.2],
                                                                     "rpy_deg": [35.0, -70.0, 160.0]},
                                              "joints": joints}]}
    path = tmp_path_factory.mktemp("chain") / "slider_chain.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    return path


@pytest.mark.parametrize("which", ["rear", "forward", "whole", "slider"])
def test_fk_against_a_product_of_dh_matrices(capsys, slider_chain, which):
    robot, leg = {"rear": (REAR, "rear"), "forward": (FORWARD, "forward"), "whole": (WHOLE, "rear_right"),
                  "slider": (slider_chain, "arm")}[which]
    lg = load_robot(robot).leg(leg)
    rng = np.random.default_rng(72)
    for _ in range(10):
        q = rng.uniform(-1.5, 1.5, lg.dof)
        doc = fk_json(capsys, robot, leg, q)
        T = numpy_frames(lg, q)
        np.testing.assert_allclose([f["body_m"] for f in doc["frames"]], [t[:3, 3] for t in T], atol=1e-12)
        base_inv = np.linalg.inv(T[0])
        np.testing.assert_allclose([f["base_m"] for f in doc["frames"]], [(base_inv @ t)[:3, 3] for t in T],
                                   atol=1e-12)
        k = 0
        for j, joint in enumerate(lg.joints, start=1):
            for s in joint.segments:
                seg = doc["segments"][k]
                assert (seg["link"], seg["index"]) == (joint.name, joint.segments.index(s) + 1)
                np.testing.assert_allclose(seg["start_body_m"], (T[j] @ [*s.start, 1.0])[:3], atol=1e-12)
                np.testing.assert_allclose(seg["end_body_m"], (T[j] @ [*s.end, 1.0])[:3], atol=1e-12)
                k += 1


@pytest.mark.parametrize(("robot", "leg"), LEGS[:2], ids=["rear", "forward"])
def test_point_labels_name_the_columns_of_leg_points_body(capsys, robot, leg):
    model = LegModel(load_robot(robot), leg)
    q = np.random.default_rng(76).uniform(-1.0, 1.0, model.n)
    doc = fk_json(capsys, robot, leg, q)
    named = {f["name"]: f["body_m"] for f in doc["frames"]} | {"foot": doc["foot"]["body_m"]}
    named.update({f"{s['link']} segment {s['index']} {e}": s[f"{e}_body_m"] for s in doc["segments"]
                  for e in ("start", "end")})
    for which in ("foot", "frames", "all"):
        P = np.array(leg_points_body(model, ca.DM(q), which))
        labels = point_labels(model.leg, which)
        assert len(labels) == P.shape[1] == len(set(labels)), which
        for i, lab in enumerate(labels):
            np.testing.assert_allclose(P[:, i], named[lab], atol=1e-15)


def test_fk_text_in_degrees_equals_radians(capsys):
    q_deg = (10.0, 20.0, -30.0, 45.0)
    code, out, err = run(capsys, "fk", REAR, "--q", ",".join(map(str, q_deg)))
    assert code == 0 and err == ""
    assert "hip_yaw 10 deg" in out and "frame 0 (base)" in out and "roll segment 1 end" in out
    foot = numpy_foot(load_robot(REAR).leg(), np.radians(q_deg))
    line = next(ln for ln in out.splitlines() if ln.strip().startswith("as a plan waypoint: foot_m:"))
    np.testing.assert_allclose(yaml.safe_load(line.split("waypoint:", 1)[1])["foot_m"], foot, atol=1e-8)
    row = next(ln for ln in out.splitlines() if ln.strip().startswith("foot "))
    np.testing.assert_allclose([float(v) for v in row.split()[1:4]], foot, atol=1e-6)
    deg = fk_json(capsys, REAR, "rear", np.radians(q_deg))
    code, out, _ = run(capsys, "fk", REAR, "--q", ",".join(map(str, q_deg)), "--json")
    assert json.loads(out)["foot"]["body_m"] == pytest.approx(deg["foot"]["body_m"], abs=1e-15)


# --------------------------------------------------------------------------------------------------------
# ik
# --------------------------------------------------------------------------------------------------------

@pytest.mark.parametrize(("robot", "leg"), LEGS, ids=[f"{p.stem}-{g}" for p, g in LEGS])
def test_ik_reaches_the_feet_of_random_postures(robot, leg):
    """Every sampled point is found (one IPOPT solve from the middle of the ranges alone missed 14 of 200 such
    points of the rear leg, 7 of 200 of the forward leg)."""
    model = LegModel(load_robot(robot), leg)
    lo, hi = model.leg.position_limits()
    rng = np.random.default_rng(73)
    worst = 0.0
    for _ in range(40 if leg == "rear" else 15):
        target = numpy_foot(model.leg, in_limits(model.leg, rng))
        res = solve_foot_ik(model, target, mid_range(lo, hi), lo, hi)
        assert res.success, res.message
        assert np.all(res.q >= lo) and np.all(res.q <= hi)
        err = float(np.linalg.norm(numpy_foot(model.leg, res.q) - target))
        assert res.residual == pytest.approx(err, abs=1e-12)
        worst = max(worst, err)
        again = solve_foot_ik(model, target, mid_range(lo, hi), lo, hi)
        assert np.array_equal(again.q, res.q)  # deterministic, bit for bit
    assert worst < 1e-6, worst


def test_ik_with_prismatic_joints_and_a_rotated_base(capsys, slider_chain):
    model = LegModel(load_robot(slider_chain))
    lo, hi = model.leg.position_limits()
    rng = np.random.default_rng(77)
    for _ in range(10):
        target = numpy_foot(model.leg, in_limits(model.leg, rng))
        res = solve_foot_ik(model, target, mid_range(lo, hi), lo, hi)
        assert res.success, res.message
        assert np.all(res.q >= lo) and np.all(res.q <= hi)
        assert float(np.linalg.norm(numpy_foot(model.leg, res.q) - target)) < 1e-6
    # the slides cannot leave their rails: 10 m away is out of reach whatever the revolute joints' limits
    code, out, err = run(capsys, "ik", slider_chain, "--foot", "10,0,0")
    assert code == 3 and "out of reach" in err and "whatever the revolute joints' limits" in err


def test_ik_command_posture_reaches_the_point_and_is_what_foot_m_resolves_to(capsys, tmp_path):
    target = (1.2, 0.3, -0.8)
    code, out, err = run(capsys, "ik", REAR, "--foot", ",".join(map(str, target)))
    assert code == 0 and err == "", err
    leg = load_robot(REAR).leg()
    lines = {ln.split(":", 1)[0].strip(): ln.split(":", 1)[1] for ln in out.splitlines()
             if ln.strip().startswith(("foot_m:", "q_deg:"))}
    q_deg = yaml.safe_load(lines["q_deg"])
    assert yaml.safe_load(lines["foot_m"]) == list(target)
    assert float(np.linalg.norm(numpy_foot(leg, np.radians(q_deg)) - target)) < 1e-6
    code, out, _ = run(capsys, "ik", REAR, "--foot", ",".join(map(str, target)), "--json")
    doc = json.loads(out)
    assert code == 0 and doc["success"] and doc["joint_names"] == list(leg.joint_names)
    np.testing.assert_allclose(doc["q_deg"], np.degrees(doc["q"]), rtol=1e-15)
    np.testing.assert_allclose(doc["q_deg"], q_deg, atol=1e-6)
    lo, hi = leg.position_limits()
    assert np.all(np.array(doc["q"]) >= lo) and np.all(np.array(doc["q"]) <= hi)
    assert doc["residual_m"] < 1e-9
    # the plan's foot_m with the robot's own limits resolves to this very posture
    data = yaml.safe_load((ROOT / "problems" / "rear_leg_swing.yaml").read_text(encoding="utf-8"))
    data["robot"] = str(REAR)
    data["task"]["start"] = {"foot_m": list(target)}
    data.pop("bounds", None)
    path = tmp_path / "foot.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    problem = load_problem(path)
    q_start, _ = end_postures(problem, LegModel(problem.robot, problem.leg))
    np.testing.assert_array_equal(q_start, doc["q"])


def test_ik_seed_in_degrees_equals_radians(capsys):
    seed = (30.0, 40.0, -90.0, 20.0)
    args = ("ik", REAR, "--foot", "0.5667,-0.6753,-0.7474", "--json")  # the foot at (-50, 10, -20, 0) deg
    deg = json.loads(run(capsys, *args, "--seed", ",".join(map(str, seed)))[1])
    rad = json.loads(run(capsys, *args, "--rad", "--seed", ",".join(repr(float(v)) for v in np.radians(seed)))[1])
    default = json.loads(run(capsys, *args)[1])
    np.testing.assert_allclose(deg["q"], rad["q"], atol=1e-12)
    assert deg["q"][3] == pytest.approx(math.radians(20.0), abs=1e-9)  # the roll does not move the foot: kept
    assert default["q"][3] == pytest.approx(0.0, abs=1e-9)  # mid-range of [-180, 180] deg


def test_ik_out_of_reach(capsys):
    code, out, err = run(capsys, "ik", REAR, "--foot", "3,0,-0.8")
    assert code == 3 and out == ""
    lines = err.splitlines()
    assert len(lines) == 1, err
    # the rear leg reaches coxa + femur + tibia = 0.25 + 0.80 + 0.90 m from its hip, whatever the limits
    assert re.search(r"out of reach: the point is 3\.105 m from the leg base .*the foot reaches 0 to 1\.95 m from "
                     r"the base", lines[0])
    assert str(REAR) in lines[0]
    code, out, _ = run(capsys, "ik", REAR, "--foot", "3,0,-0.8", "--json")
    doc = json.loads(out)
    assert code == 3 and not doc["success"] and doc["reason"] == "out_of_reach"
    assert doc["reach_m"][1] == pytest.approx(1.95, abs=1e-6)
    assert doc["distance_from_base_m"] == pytest.approx(math.hypot(3.0, 0.8), rel=1e-12)
    # the nearest foot position within the limits: no sampled in-limit posture comes nearer
    leg = load_robot(REAR).leg()
    near = numpy_foot(leg, doc["nearest_q"])
    assert float(np.linalg.norm(near - [3, 0, -0.8])) == pytest.approx(doc["nearest_distance_m"], abs=1e-9)
    rng = np.random.default_rng(74)
    sampled = min(float(np.linalg.norm(numpy_foot(leg, in_limits(leg, rng)) - [3, 0, -0.8])) for _ in range(3000))
    assert doc["nearest_distance_m"] <= sampled + 1e-9


def test_ik_reachable_only_outside_the_limits_names_the_joint(capsys):
    target = np.array([-1.2, 0.0, -0.3])  # behind the hip: the femur would have to swing back past its limit
    code, out, err = run(capsys, "ik", REAR, "--foot", "-1.2,0,-0.3")
    assert code == 3 and len(err.splitlines()) == 1, err
    assert "reachable only outside the joint limits" in err
    code, out, _ = run(capsys, "ik", REAR, "--foot", "-1.2,0,-0.3", "--json")
    doc = json.loads(out)
    assert doc["reason"] == "outside_limits" and doc["joints_outside"]
    leg = load_robot(REAR).leg()
    lo, hi = leg.position_limits()
    q = np.array(doc["unlimited_q"])
    assert float(np.linalg.norm(numpy_foot(leg, q) - target)) < 1e-6  # it does reach the point
    for name in doc["joints_outside"]:
        k = leg.joint_names.index(name)
        assert not lo[k] <= q[k] <= hi[k]
        assert re.search(rf"{name} would be at {q[k] / math.pi * 180:.4g} deg \(limits {lo[k] / math.pi * 180:g} to "
                         rf"{hi[k] / math.pi * 180:g} deg\)", err)
    # and no in-limit posture sampled reaches it
    rng = np.random.default_rng(75)
    sampled = min(float(np.linalg.norm(numpy_foot(leg, in_limits(leg, rng)) - target)) for _ in range(3000))
    assert doc["nearest_distance_m"] <= sampled + 1e-9 and doc["nearest_distance_m"] > 0.1


@pytest.mark.parametrize(("args", "needle"), [
    (("fk", REAR, "--q", "10,20,30"), r"--q: expected 4 comma-separated numbers, got 3"),
    (("fk", REAR, "--q", "10,x,30,0"), r"--q: expected comma-separated numbers, got '10,x,30,0'"),
    (("fk", REAR, "--q", "10,nan,30,0"), r"--q: expected finite numbers"),
    (("fk", WHOLE, "--q", "0,0,0,0"), r"several legs .* choose one with --leg"),
    (("fk", WHOLE, "--leg", "tail", "--q", "0,0,0,0"),
     r"--leg tail: no leg called 'tail' in .*cr6000\.yaml; expected one of forward_left"),
    (("ik", REAR, "--foot", "1,0"), r"--foot: expected 3 comma-separated numbers, got 2"),
    (("ik", REAR, "--foot", "1,0,a"), r"--foot: expected comma-separated numbers"),
    (("ik", REAR, "--foot", "1,0,-0.8", "--seed", "1,2"), r"--seed: expected 4 comma-separated numbers, got 2"),
])
def test_bad_input_is_one_line_exit_2(capsys, args, needle):
    code, out, err = run(capsys, *args)
    assert code == 2 and out == ""
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("crabster-plan: error: "), err
    assert re.search(needle, lines[0]), lines[0]


def test_negative_vectors_parse(capsys):
    code, out, _ = run(capsys, "ik", REAR, "--foot", "0.5667,-0.6753,-0.7474", "--seed", "-10,0,0,0", "--json")
    assert code == 0 and json.loads(out)["success"]
    code, out, _ = run(capsys, "fk", REAR, "--q", "-10,-20,-30,-40", "--json")
    assert code == 0
