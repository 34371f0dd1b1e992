"""ROS 2 export of trajectories (crabster_plan/motion/ros.py, ``--format``): the JointTrajectory YAML that
``ros2 topic pub`` reads and the MCAP file of that message, checked against the NPZ/CSV of the same run, read
back with PyYAML (the loader ``ros2 topic pub`` uses) and with the MCAP reader and its ROS 2 decoder.

Cheap problem: the rear-leg swing with 10 intervals (its compiled NLP comes from the disk cache), solved once for
the module in every format.
"""

from __future__ import annotations

import csv
import hashlib
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from crabster_plan.cli import main
from crabster_plan.model.robot_file import load_robot
from crabster_plan.model.urdf import to_urdf
from crabster_plan.motion.export import message_of, write_trajectory
from crabster_plan.motion.ros import (
    JointTrajectoryMessage,
    controller_joint_names,
    schema_text,
    topic_of,
    write_mcap,
    yaml_text,
)
from crabster_plan.stroke.problem import load_stroke_problem
from crabster_plan.stroke.run import StrokeMotion, stroke_message

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = ROOT / "problems"
ROBOTS = PROBLEMS / "robots"
TOPIC = "/cr6000_rear_leg/joint_trajectory"
# the fields of the ROS 2 messages (trajectory_msgs, std_msgs, builtin_interfaces as released since Humble)
MESSAGE_KEYS = {"header", "joint_names", "points"}
POINT_KEYS = {"positions", "velocities", "accelerations", "effort", "time_from_start"}
ARRAYS = {"positions": "q", "velocities": "qd", "accelerations": "qdd", "effort": "tau"}


def swing(tmp_path: Path) -> Path:
    data = yaml.safe_load((PROBLEMS / "rear_leg_swing.yaml").read_text(encoding="utf-8"))
    data["robot"] = str(ROBOTS / "cr6000_rear_leg.yaml")
    data["transcription"]["intervals"] = 10
    path = tmp_path / "swing.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def snapshot(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.iterdir())}


@pytest.fixture(scope="module")
def solved(tmp_path_factory) -> tuple[Path, Path]:
    """(problem file, output folder) of the swing solved and retimed with every export format."""
    tmp = tmp_path_factory.mktemp("ros")
    problem = swing(tmp)
    out = tmp / "all"
    assert main(["solve", str(problem), "-o", str(out), "--quiet", "--no-plots",
                 "--format", "csv,npz,json,ros2,mcap"]) == 0
    return problem, out


def npz_arrays(path: Path) -> dict[str, np.ndarray]:
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


def the_message(path: Path) -> SimpleNamespace:
    """The one message of an MCAP file, decoded by mcap_ros2's CDR decoder from the file's own schema."""
    with path.open("rb") as f:
        records = list(make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages())
    assert len(records) == 1
    schema, channel, message, decoded = records[0]
    return SimpleNamespace(schema=schema, channel=channel, log_time_ns=message.log_time,
                           publish_time_ns=message.publish_time, ros_msg=decoded)


# ---- YAML --------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("stem", ["trajectory", "retimed"])
def test_yaml_is_the_message_with_the_npz_values(solved, stem):
    _, out = solved
    doc = yaml.safe_load((out / f"{stem}.ros2.yaml").read_text(encoding="utf-8"))
    z = npz_arrays(out / f"{stem}.npz")
    assert set(doc) == MESSAGE_KEYS
    assert doc["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
    # a one-leg robot: the robot's own joint names, as in the NPZ
    assert doc["joint_names"] == [str(n) for n in z["joint_names"]] == ["hip_yaw", "hip_pitch", "knee", "roll"]
    assert len(doc["points"]) == z["t"].size > 100
    for field, key in ARRAYS.items():
        values = np.array([p[field] for p in doc["points"]]).T
        assert values.dtype == float
        np.testing.assert_array_equal(values, z[key])  # bit for bit: the floats round-trip
    assert all(set(p) == POINT_KEYS and set(p["time_from_start"]) == {"sec", "nanosec"} for p in doc["points"])
    t = np.array([p["time_from_start"]["sec"] + 1e-9 * p["time_from_start"]["nanosec"] for p in doc["points"]])
    assert np.max(np.abs(t - z["t"])) <= 1e-9
    assert np.all(np.diff(t) >= 0)
    assert all(0 <= p["time_from_start"]["nanosec"] < 1_000_000_000 for p in doc["points"])


def test_yaml_matches_the_csv(solved):
    _, out = solved
    doc = yaml.safe_load((out / "trajectory.ros2.yaml").read_text(encoding="utf-8"))
    with (out / "trajectory.csv").open(newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], float)
    for field, key in ARRAYS.items():
        unit = {"q": "rad", "qd": "rad_s", "qdd": "rad_s2", "tau": "N_m"}[key]
        cols = [header.index(f"{key}_{n}_{unit}") for n in doc["joint_names"]]
        values = np.array([p[field] for p in doc["points"]])
        np.testing.assert_allclose(values, data[:, cols], rtol=1e-9, atol=1e-12)  # the CSV keeps 10 digits


def test_floats_of_every_magnitude_round_trip_through_yaml():
    rng = np.random.default_rng(7)
    special = [0.0, -0.0, 1e-5, -1e-05, 1e16, 1.5e300, 5e-324, 2.2250738585072014e-308, 123456789012345680.0,
               0.1 + 0.2, math.pi, math.inf, -math.inf]
    values = np.concatenate([special, rng.standard_normal(200) * 10.0 ** rng.integers(-300, 300, 200)])
    K = values.size
    msg = JointTrajectoryMessage(np.arange(K) * 0.01, ("j",), values[None, :], values[None, ::-1],
                                 np.zeros((1, K)), np.ones((1, K)))
    doc = yaml.safe_load(yaml_text(msg))
    back = np.array([p["positions"][0] for p in doc["points"]])
    assert back.tobytes() == values.tobytes()  # the same doubles, sign of zero included
    assert all(isinstance(p["velocities"][0], float) for p in doc["points"])


def test_time_from_start_rounds_to_the_nanosecond_and_never_goes_back():
    rng = np.random.default_rng(3)
    t = np.sort(np.concatenate([[0.0, 0.9999999999, 1.0, 1.0000000004, 1.0000000006, 2.5e-10, 3599.999999999],
                                rng.uniform(0, 3600, 500)]))
    msg = JointTrajectoryMessage(t, ("a",), *(np.zeros((1, t.size)) for _ in range(4)))
    sec, ns = np.array(msg.time_from_start()).T
    back = sec + 1e-9 * ns
    assert np.all(ns < 1_000_000_000) and np.all(ns >= 0)
    assert np.max(np.abs(back - t)) <= 0.5e-9 + 1e-12 * 3600
    assert np.all(np.diff(sec * 1_000_000_000 + ns) >= 0)
    assert msg.time_from_start()[1] == (0, 0) and (1, 0) in msg.time_from_start()  # 2.5e-10 s; 0.9999999999 s


# ---- MCAP --------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("stem", ["trajectory", "retimed"])
def test_mcap_reads_back_as_the_trajectory(solved, stem):
    _, out = solved
    z = npz_arrays(out / f"{stem}.npz")
    rec = the_message(out / f"{stem}.mcap")
    assert rec.channel.topic == TOPIC and rec.channel.message_encoding == "cdr"
    assert rec.schema.name == "trajectory_msgs/msg/JointTrajectory" and rec.schema.encoding == "ros2msg"
    assert rec.log_time_ns == 0 and rec.publish_time_ns == 0
    msg = rec.ros_msg
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id) == (0, 0, "")
    assert list(msg.joint_names) == [str(n) for n in z["joint_names"]]
    assert len(msg.points) == z["t"].size
    for field, key in ARRAYS.items():
        np.testing.assert_array_equal(np.array([getattr(p, field) for p in msg.points]).T, z[key])
    t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in msg.points])
    assert np.max(np.abs(t - z["t"])) <= 1e-9 and np.all(np.diff(t) >= 0)
    with (out / f"{stem}.mcap").open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert meta["crabster_plan"]["verified"] == "true" and meta["crabster_plan"]["robot"] == "cr6000_rear_leg"


def test_mcap_schema_is_the_full_definition_in_rosbag2s_form(solved):
    _, out = solved
    text = the_message(out / "trajectory.mcap").schema.data.decode()
    assert text == schema_text()
    parts = text.split("\n" + "=" * 80 + "\n")
    names = [p.splitlines()[0] for p in parts[1:]]
    assert names == ["MSG: std_msgs/Header", "MSG: builtin_interfaces/Time",
                     "MSG: trajectory_msgs/JointTrajectoryPoint", "MSG: builtin_interfaces/Duration"]
    fields = [[tuple(line.split()) for line in p.splitlines() if line and not line.startswith("MSG:")] for p in parts]
    assert fields == [[("std_msgs/Header", "header"), ("string[]", "joint_names"),
                       ("JointTrajectoryPoint[]", "points")],
                      [("builtin_interfaces/Time", "stamp"), ("string", "frame_id")],
                      [("int32", "sec"), ("uint32", "nanosec")],
                      [("float64[]", "positions"), ("float64[]", "velocities"), ("float64[]", "accelerations"),
                       ("float64[]", "effort"), ("builtin_interfaces/Duration", "time_from_start")],
                      [("int32", "sec"), ("uint32", "nanosec")]]


def test_same_input_gives_the_same_mcap_bytes(solved, tmp_path):
    """Rebuilt from the NPZ in this process, the MCAP equals the solve's byte for byte (no clock in the file)."""
    _, out = solved
    z = npz_arrays(out / "trajectory.npz")
    names = tuple(str(n) for n in z["joint_names"])
    meta = {"problem": "rear_leg_swing", "robot": "cr6000_rear_leg", "leg": "rear", "trajectory": "plan"}
    write_trajectory(tmp_path / "a", "trajectory", True, ("mcap", "ros2"), message=message_of(z, names), topic=TOPIC,
                     metadata=meta)
    write_trajectory(tmp_path / "b", "trajectory", True, ("mcap",), message=message_of(z, names), topic=TOPIC,
                     metadata=meta)
    first = (tmp_path / "a" / "trajectory.mcap").read_bytes()
    assert first == (tmp_path / "b" / "trajectory.mcap").read_bytes() == (out / "trajectory.mcap").read_bytes()
    assert (tmp_path / "a" / "trajectory.ros2.yaml").read_bytes() == (out / "trajectory.ros2.yaml").read_bytes()


def test_unverified_trajectory_is_marked_in_every_format(tmp_path):
    K = 5
    msg = JointTrajectoryMessage(np.linspace(0, 1, K), ("a", "b"), *(np.ones((2, K)) for _ in range(4)))
    paths = write_trajectory(tmp_path, "trajectory", False, ("csv", "ros2", "mcap"), table="x\n", message=msg,
                             topic=TOPIC)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trajectory_UNVERIFIED.csv", "trajectory_UNVERIFIED.mcap",
                                                         "trajectory_UNVERIFIED.ros2.yaml"]
    assert "# UNVERIFIED" in paths["ros2"].read_text()
    with paths["mcap"].open("rb") as f:
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}["crabster_plan"]
    assert meta["verified"] == "false" and meta["note"].startswith("UNVERIFIED")


# ---- joint names of several legs -------------------------------------------------------------------------------------
def test_joint_names_are_the_robots_or_prefixed_by_the_leg():
    single = load_robot(ROBOTS / "cr6000_rear_leg.yaml")
    assert controller_joint_names(single, "rear") == single.leg("rear").joint_names
    robot = load_robot(ROBOTS / "cr6000.yaml")
    names = [n for leg in robot.legs for n in controller_joint_names(robot, leg.name)]
    assert len(set(names)) == len(names) == sum(leg.dof for leg in robot.legs)
    assert controller_joint_names(robot, "rear_left") == tuple(f"rear_left__{j}" for j in robot.leg("rear_left")
                                                                .joint_names)
    # a controller configured from the URDF export knows the trajectories' joints by the same names
    root = ET.fromstring(to_urdf(robot))
    moving = {j.get("name") for j in root.iter("joint") if j.get("type") != "fixed"}
    assert set(names) == moving
    assert topic_of("cr6000") == "/cr6000/joint_trajectory" and topic_of("9 legs-v2") == "/_9_legs_v2/joint_trajectory"


def test_multi_leg_stroke_is_one_message_with_unique_names():
    """Four legs of the surge stroke in one JointTrajectory: each leg's joints once, named <leg>_<joint>, in the
    file's order, each row its leg's arrays."""
    problem = load_stroke_problem(PROBLEMS / "stroke_four_legs_surge.yaml")
    t = np.linspace(0.0, 2.0, 9)
    rng = np.random.default_rng(1)
    arrays = {k: {sl.name: rng.standard_normal((sl.leg.dof, t.size)) for sl in problem.legs}
              for k in ("q", "qd", "qdd", "tau")}
    msg = stroke_message(problem, StrokeMotion(t, arrays["q"], arrays["qd"], arrays["qdd"], np.zeros(t.size)),
                         arrays["tau"])
    want = [f"{sl.name}__{j}" for sl in problem.legs for j in problem.robot.leg(sl.name).joint_names]
    assert list(msg.joint_names) == want and len(set(want)) == len(want) == 16
    doc = yaml.safe_load(yaml_text(msg))
    assert doc["joint_names"] == want
    row = 0
    for sl in problem.legs:
        for field, key in ARRAYS.items():
            got = np.array([p[field][row:row + sl.leg.dof] for p in doc["points"]]).T
            np.testing.assert_array_equal(got, arrays[key][sl.name])
        row += sl.leg.dof


def test_mcap_of_a_multi_leg_message_reads_back(tmp_path):
    problem = load_stroke_problem(PROBLEMS / "stroke_four_legs_surge.yaml")
    t = np.linspace(0.0, 1.0, 4)
    zeros = {sl.name: np.full((sl.leg.dof, t.size), 0.5) for sl in problem.legs}
    msg = stroke_message(problem, StrokeMotion(t, zeros, zeros, zeros, np.zeros(t.size)), zeros)
    write_mcap(tmp_path / "s.mcap", msg, topic_of(problem.robot.name))
    rec = the_message(tmp_path / "s.mcap")
    assert rec.channel.topic == "/cr6000/joint_trajectory"
    assert list(rec.ros_msg.joint_names) == list(msg.joint_names)
    assert all(len(p.positions) == 16 for p in rec.ros_msg.points)


# ---- the command line ----------------------------------------------------------------------------------------------
def test_cli_format_writes_only_the_formats_asked_for(solved, tmp_path):
    problem, _ = solved
    out = tmp_path / "some"
    assert main(["solve", str(problem), "-o", str(out), "--quiet", "--no-plots", "--format", "csv,ros2,mcap"]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(
        f"{s}.{e}" for s in ("trajectory", "retimed") for e in ("csv", "ros2.yaml", "mcap"))
    # an output without its JSON is still recognised as a solve's: the next run replaces it
    assert main(["solve", str(problem), "-o", str(out), "--quiet", "--no-plots", "--no-retime",
                 "--format", "mcap"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["trajectory.mcap"]


def test_cli_retime_exports_the_message(solved, tmp_path):
    """``retime`` of the solve folder with ``--format ros2,mcap``: the two message files (and its figures), the
    same message in both, on the robot's topic."""
    _, out = solved
    dst = tmp_path / "rt"
    assert main(["retime", str(out), "--robot", str(ROBOTS / "cr6000_rear_leg.yaml"), "--duration", "2.5",
                 "-o", str(dst), "--format", "ros2,mcap"]) == 0
    assert sorted(p.name for p in dst.iterdir()) == ["phase_plane.png", "retimed.mcap", "retimed.ros2.yaml",
                                                   "retimed_limits.png"]
    doc = yaml.safe_load((dst / "retimed.ros2.yaml").read_text(encoding="utf-8"))
    rec = the_message(dst / "retimed.mcap")
    assert rec.channel.topic == TOPIC and list(rec.ros_msg.joint_names) == doc["joint_names"]
    for field in ARRAYS:
        np.testing.assert_array_equal([getattr(p, field) for p in rec.ros_msg.points],
                                      [p[field] for p in doc["points"]])
    last = doc["points"][-1]["time_from_start"]
    assert last["sec"] + 1e-9 * last["nanosec"] == pytest.approx(2.5, abs=1e-9)


def test_cli_default_formats_are_unchanged(solved, tmp_path):
    problem, _ = solved
    out = tmp_path / "default"
    assert main(["solve", str(problem), "-o", str(out), "--quiet", "--no-plots"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["retimed.csv", "retimed.json", "retimed.npz", "solution.json",
                                                   "trajectory.csv", "trajectory.npz"]


@pytest.mark.parametrize("command", ["solve", "retime", "stroke"])
@pytest.mark.parametrize("value", ["csv,ros3", "", "csv;npz"])
def test_cli_bad_format_is_one_line_exit_2_and_touches_nothing(solved, capsys, command, value):
    problem, out = solved
    before = snapshot(out)
    args = {"solve": ["solve", str(problem)],
            "retime": ["retime", str(out), "--robot", str(ROBOTS / "cr6000_rear_leg.yaml")],
            "stroke": ["stroke", str(PROBLEMS / "stroke_rear_leg.yaml")]}[command]
    capsys.readouterr()
    assert main([*args, "-o", str(out), "--format", value]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--format" in err[0] and "csv, npz, json, ros2, mcap" in err[0], err
    assert snapshot(out) == before
    assert not [p for p in out.parent.iterdir() if p.name.startswith(f".{out.name}.")]
