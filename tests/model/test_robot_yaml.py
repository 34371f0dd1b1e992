"""Robot YAML files: the shipped robots load with SI units, and every class of bad input is reported as
one InputError naming the file, the full key path and what was expected."""

from __future__ import annotations

import copy
import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from crabster_plan.io.errors import InputError
from crabster_plan.model.robot_file import load_robot

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = ROOT / "problems" / "robots"
SHIPPED = sorted(ROBOTS.glob("*.yaml"))

# leg name -> DOF, per shipped file
EXPECTED_DOF = {
    "scara_paper": {"arm": 3},
    "cr6000_rear_leg": {"rear": 4},
    "cr6000_forward_leg": {"forward": 6},
    "cr6000": {"forward_left": 6, "forward_right": 6, "middle_left": 4, "middle_right": 4,
               "rear_left": 4, "rear_right": 4},
}


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def assert_rotation(R) -> None:
    R = np.asarray(R, dtype=float)
    assert R.shape == (3, 3)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)


# --------------------------------------------------------------------------------------------------------
# shipped robots
# --------------------------------------------------------------------------------------------------------

def test_all_expected_robots_are_shipped():
    assert {p.stem for p in SHIPPED} >= set(EXPECTED_DOF)


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_robot_loads(path):
    robot = load_robot(path)
    assert robot.name
    assert robot.legs
    assert robot.fluid.density > 0
    assert len({leg.name for leg in robot.legs}) == len(robot.legs)
    for leg in robot.legs:
        assert leg.dof >= 1
        assert len(set(leg.joint_names)) == leg.dof, f"duplicate joint names in {leg.name}"
        assert_rotation(leg.base_rotation)
        for joint in leg.joints:
            for seg in joint.segments:
                assert seg.length > 0
                assert seg.section.major >= seg.section.minor > 0
                assert np.linalg.norm(seg.section.major_axis) == pytest.approx(1.0)
                # the major axis is normal to the segment axis
                assert float(np.dot(seg.section.major_axis, seg.axis)) == pytest.approx(0.0, abs=1e-12)
            lim = joint.limits
            if lim.lower is not None and lim.upper is not None:
                assert lim.lower < lim.upper
    if path.stem in EXPECTED_DOF:
        assert {leg.name: leg.dof for leg in robot.legs} == EXPECTED_DOF[path.stem]


def test_scara_paper_values():
    robot = load_robot(ROBOTS / "scara_paper.yaml")
    leg = robot.leg()
    assert leg.joint_names == ("q1", "q2", "q3")
    assert robot.fluid.density == 1.0
    assert robot.fluid.current == (0.0, 0.0, 0.0)
    for j in leg.joints:
        assert j.type == "revolute"
        assert (j.theta, j.d, j.a, j.alpha) == (0.0, 0.0, 1.0, 0.0)
        (seg,) = j.segments
        assert seg.start == (-1.0, 0.0, 0.0) and seg.end == (0.0, 0.0, 0.0)
        assert seg.section.circular and seg.section.major == 1.0
        assert seg.section.drag.model == "constant" and seg.section.drag.value == 1.0
        assert seg.section.drag_width == 1.0
        assert seg.section.lift is None


def test_rear_leg_units_are_converted():
    leg = load_robot(ROBOTS / "cr6000_rear_leg.yaml").leg()
    hip_yaw, hip_pitch, knee, roll = leg.joints
    assert hip_yaw.alpha == pytest.approx(math.pi / 2)  # alpha_deg: 90
    assert hip_yaw.a == pytest.approx(0.25)
    assert knee.alpha == pytest.approx(math.pi / 2)
    assert roll.d == pytest.approx(0.90)
    assert hip_yaw.limits.lower == pytest.approx(-math.pi / 3)  # lower_deg: -60
    assert hip_yaw.limits.upper == pytest.approx(math.pi / 3)
    assert hip_pitch.limits.upper == pytest.approx(math.pi / 2)  # upper_deg: 90
    assert roll.limits.lower == pytest.approx(-math.pi)
    paddle = roll.segments[0].section
    assert paddle.shape == "flat"
    assert (paddle.major, paddle.minor) == (pytest.approx(0.30), pytest.approx(0.05))
    np.testing.assert_allclose(paddle.major_axis, (0.0, 1.0, 0.0), atol=1e-12)  # major_ref y, sigma0 0
    assert paddle.drag.model == "flat_plate" and paddle.drag.value == pytest.approx(1.98)
    assert paddle.lift is not None and paddle.lift.model == "flat_plate"


def test_forward_leg_table_in_radians():
    leg = load_robot(ROBOTS / "cr6000_forward_leg.yaml").leg()
    assert leg.joints[3].alpha == pytest.approx(-math.pi / 2)  # alpha_deg: -90
    gripper = leg.joints[-1].segments[0].section
    assert gripper.shape == "ellipse"
    drag = gripper.drag
    assert drag.model == "table"
    np.testing.assert_allclose(drag.sigma, np.deg2rad([0, 30, 60, 90, 120, 150]))
    assert drag.values == pytest.approx((0.35, 0.75, 1.45, 1.65, 1.45, 0.75))
    assert drag.period == pytest.approx(math.pi)  # period_deg: 180


def test_cr6000_base_poses_and_included_legs():
    robot = load_robot(ROBOTS / "cr6000.yaml")
    rear = load_robot(ROBOTS / "cr6000_rear_leg.yaml").leg()
    forward = load_robot(ROBOTS / "cr6000_forward_leg.yaml").leg()
    yaws = {"forward_left": 45, "forward_right": -45, "middle_left": 90, "middle_right": -90,
            "rear_left": 135, "rear_right": -135}
    for leg in robot.legs:
        R = np.array(leg.base_rotation)
        assert_rotation(R)
        np.testing.assert_allclose(R, rot_z(math.radians(yaws[leg.name])), atol=1e-12)
        assert leg.joints == (forward if leg.name.startswith("forward") else rear).joints
    fl = robot.leg("forward_left")
    assert fl.base_xyz == (1.0, 0.8, -0.4)
    # the leg's x axis points away from the body, 45 deg to the left of forward
    np.testing.assert_allclose(np.array(fl.base_rotation)[:, 0], [math.sqrt(0.5), math.sqrt(0.5), 0.0])


# --------------------------------------------------------------------------------------------------------
# a small valid robot, mutated one thing at a time
# --------------------------------------------------------------------------------------------------------

SMALL = {
    "name": "small",
    "fluid": {"density_kg_m3": 1000.0, "current_m_s": [0.0, 0.0, 0.0]},
    "legs": [{
        "name": "arm",
        "base": {"xyz_m": [0.1, 0.0, 0.0], "rpy_deg": [0.0, 0.0, 0.0]},
        "joints": [
            {"name": "j1",
             "dh": {"theta_deg": 0.0, "d_m": 0.0, "a_m": 0.5, "alpha_deg": 90.0},
             "limits": {"lower_deg": -90.0, "upper_deg": 90.0},
             "link": {"segments": [{"from_m": [-0.5, 0.0, 0.0], "to_m": [0.0, 0.0, 0.0],
                                    "section": {"shape": "circle", "diameter_m": 0.1},
                                    "drag": {"model": "cylinder"}}],
                      "mass_kg": 2.0, "com_m": [-0.25, 0.0, 0.0], "inertia_kg_m2": [0.002, 0.04, 0.04],
                      "volume_m3": 0.004}},
            {"name": "j2",
             "dh": {"theta_deg": 0.0, "d_m": 0.0, "a_m": 0.4, "alpha_deg": 0.0},
             "link": {"segments": [{"from_m": [-0.4, 0.0, 0.0], "to_m": [0.0, 0.0, 0.0],
                                    "section": {"shape": "circle", "diameter_m": 0.08}},
                                   {"from_m": [0.0, 0.0, 0.0], "to_m": [0.1, 0.0, 0.0],
                                    "section": {"shape": "ellipse", "major_m": 0.1, "minor_m": 0.04},
                                    "drag": {"model": "flat_plate"}}]}},
        ],
    }],
}

J1 = "legs[0].joints[0]"
J2 = "legs[0].joints[1]"
SEC = f"{J2}.link.segments[0].section"  # circular
ELL = f"{J2}.link.segments[1].section"  # elliptic
DELETE = object()


def _walk(data, path: str):
    """The node at a key path such as ``legs[0].joints[1].link``."""
    for part in re.findall(r"[^.\[\]]+|\[\d+\]", path):
        data = data[int(part[1:-1])] if part.startswith("[") else data[part]
    return data


def mutate(parent: str, key, value):
    d = copy.deepcopy(SMALL)
    node = _walk(d, parent) if parent else d
    if value is DELETE:
        del node[key]
    else:
        node[key] = value
    return d


def rename(parent: str, old: str, new: str):
    d = copy.deepcopy(SMALL)
    node = _walk(d, parent) if parent else d
    node[new] = node.pop(old)
    return d


def write(tmp_path: Path, data, name: str = "robot.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def check_error(path: Path, key: str | None, match: str) -> InputError:
    with pytest.raises(InputError, match=match) as info:
        load_robot(path)
    err = info.value
    msg = str(err)
    assert "\n" not in msg
    assert err.file == str(path)
    assert msg.startswith(f"{path}: ")
    if key is not None:
        assert err.key == key
        assert msg.startswith(f"{path}: {key}: "), msg
    return err


def test_small_robot_is_valid(tmp_path):
    robot = load_robot(write(tmp_path, SMALL))
    leg = robot.leg()
    assert leg.joint_names == ("j1", "j2")
    j1, j2 = leg.joints
    assert j1.alpha == pytest.approx(math.pi / 2)
    assert j1.limits.lower == pytest.approx(-math.pi / 2)
    assert j1.inertia.mass == 2.0
    assert j1.inertia.volume == 0.004
    np.testing.assert_allclose(j1.inertia.inertia, np.diag([0.002, 0.04, 0.04]))
    assert len(j2.segments) == 2
    assert j2.segments[1].section.drag.model == "flat_plate"
    assert robot.file == str(tmp_path / "robot.yaml")


def test_base_rpy_becomes_rotation_matrix(tmp_path):
    data = mutate("legs[0].base", "rpy_deg", [10.0, 20.0, 30.0])
    R = np.array(load_robot(write(tmp_path, data)).leg().base_rotation)
    assert_rotation(R)
    r, p, y = np.deg2rad([10.0, 20.0, 30.0])
    np.testing.assert_allclose(R, rot_z(y) @ rot_y(p) @ rot_x(r), atol=1e-12)


def test_six_component_inertia(tmp_path):
    data = mutate(f"{J1}.link", "inertia_kg_m2", [0.03, 0.04, 0.05, 0.001, -0.002, 0.003])
    inertia = np.array(load_robot(write(tmp_path, data)).leg().joints[0].inertia.inertia)
    np.testing.assert_allclose(inertia, [[0.03, 0.001, -0.002], [0.001, 0.04, 0.003], [-0.002, 0.003, 0.05]])


BAD_CASES = [
    # -- unknown keys, with near-miss suggestion --------------------------------------------------------
    ("unknown-section-key", mutate(SEC, "diameter_mm", 0.1), f"{SEC}.diameter_mm",
     r"unknown key \(did you mean 'diameter_m'\?\)"),
    ("unknown-dh-key", rename(f"{J1}.dh", "alpha_deg", "alpha_dg"), f"{J1}.dh.alpha_dg",
     r"unknown key \(did you mean 'alpha_deg'\?\)"),
    ("unknown-top-key", mutate("", "fluids", {}), "fluids", r"unknown key \(did you mean 'fluid'\?\)"),
    ("unknown-joint-key", mutate(J2, "limit", {}), f"{J2}.limit", r"unknown key \(did you mean 'limits'\?\)"),
    ("unknown-drag-key", mutate(f"{J1}.link.segments[0].drag", "C_N", 1.0),
     f"{J1}.link.segments[0].drag.C_N", r"unknown key"),
    # -- wrong types ----------------------------------------------------------------------------------
    ("string-for-number", mutate(f"{J2}.dh", "a_m", "0.4"), f"{J2}.dh.a_m",
     r"expected a number, got the string '0\.4'"),
    ("bool-for-number", mutate(SEC, "diameter_m", True), f"{SEC}.diameter_m",
     r"expected a number, got a boolean"),
    ("null-for-number", mutate(SEC, "diameter_m", None), f"{SEC}.diameter_m",
     r"expected a number, got nothing"),
    ("mapping-for-segment-list", mutate(f"{J2}.link", "segments", {"from_m": [0, 0, 0]}),
     f"{J2}.link.segments", r"expected a list .*got a mapping"),
    ("mapping-for-joint-list", mutate("legs[0]", "joints", {"name": "j1"}), "legs[0].joints",
     r"expected a list .*got a mapping"),
    ("mapping-for-vector", mutate(f"{J2}.link.segments[0]", "from_m", {"x": 0.0}),
     f"{J2}.link.segments[0].from_m", r"expected a list of 3 numbers, got a mapping"),
    ("string-in-vector", mutate(f"{J2}.link.segments[0]", "from_m", [-0.4, "zero", 0.0]),
     f"{J2}.link.segments[0].from_m[1]", r"expected a number, got the string 'zero'"),
    ("list-for-mapping", mutate(J2, "dh", [0, 0, 0.4, 0]), f"{J2}.dh", r"expected a mapping, got a list"),
    ("number-for-name", mutate(J2, "name", 2), f"{J2}.name", r"expected a string, got 2"),
    # -- non-physical values --------------------------------------------------------------------------
    ("negative-a", mutate(f"{J2}.dh", "a_m", -0.3), f"{J2}.dh.a_m", r"expected a number >= 0, got -0\.3"),
    ("zero-diameter", mutate(SEC, "diameter_m", 0), f"{SEC}.diameter_m", r"expected a number > 0, got 0"),
    ("negative-diameter", mutate(SEC, "diameter_m", -0.08), f"{SEC}.diameter_m",
     r"expected a number > 0, got -0\.08"),
    ("nan-diameter", mutate(SEC, "diameter_m", float("nan")), f"{SEC}.diameter_m",
     r"expected a finite number"),
    ("inf-a", mutate(f"{J2}.dh", "a_m", float("inf")), f"{J2}.dh.a_m", r"expected a finite number"),
    ("minus-inf-in-vector", mutate(f"{J2}.link.segments[0]", "to_m", [0.0, float("-inf"), 0.0]),
     f"{J2}.link.segments[0].to_m[1]", r"expected a finite number"),
    ("minor-above-major", mutate(ELL, "minor_m", 0.2), f"{ELL}.minor_m",
     r"expected minor_m <= major_m, got 0\.2 > 0\.1"),
    ("zero-length-segment", mutate(f"{J2}.link.segments[0]", "to_m", [-0.4, 0.0, 0.0]),
     f"{J2}.link.segments[0].to_m", r"expected a segment of positive length"),
    ("negative-mass", mutate(f"{J1}.link", "mass_kg", -2.0), f"{J1}.link.mass_kg",
     r"expected a number >= 0, got -2"),
    ("negative-inertia-moment", mutate(f"{J1}.link", "inertia_kg_m2", [-0.002, 0.04, 0.04]),
     f"{J1}.link.inertia_kg_m2[0]", r"expected a number >= 0"),
    ("inertia-not-positive-definite", mutate(f"{J1}.link", "inertia_kg_m2", [1.0, 1.0, 1.0, 2.0, 0.0, 0.0]),
     f"{J1}.link.inertia_kg_m2", r"positive semi-definite"),
    ("inertia-triangle-inequality", mutate(f"{J1}.link", "inertia_kg_m2", [0.01, 0.01, 0.05]),
     f"{J1}.link.inertia_kg_m2", r"triangle inequality"),
    ("negative-volume", mutate(f"{J1}.link", "volume_m3", -0.004), f"{J1}.link.volume_m3",
     r"expected a number >= 0, got -0\.004"),
    ("negative-density", mutate("fluid", "density_kg_m3", -1000.0), "fluid.density_kg_m3",
     r"expected a number > 0"),
    ("lower-equals-upper", mutate(f"{J1}.limits", "upper_deg", -90.0), f"{J1}.limits.upper_deg",
     r"expected lower < upper"),
    ("lower-above-upper", mutate(f"{J1}.limits", "lower_deg", 120.0), f"{J1}.limits.upper_deg",
     r"expected lower < upper, got 120 >= 90"),
    # -- wrong row counts -----------------------------------------------------------------------------
    ("from-with-2-numbers", mutate(f"{J2}.link.segments[0]", "from_m", [-0.4, 0.0]),
     f"{J2}.link.segments[0].from_m", r"expected a list of 3 numbers, got a list of 2"),
    ("inertia-with-4-numbers", mutate(f"{J1}.link", "inertia_kg_m2", [0.01, 0.01, 0.01, 0.0]),
     f"{J1}.link.inertia_kg_m2", r"expected \[Ixx, Iyy, Izz\] or \[Ixx, Iyy, Izz, Ixy, Ixz, Iyz\]"),
    ("rpy-with-2-numbers", mutate("legs[0].base", "rpy_deg", [0.0, 0.0]), "legs[0].base.rpy_deg",
     r"expected a list of 3 numbers, got a list of 2"),
    ("empty-joint-list", mutate("legs[0]", "joints", []), "legs[0].joints", r"expected a list of at least 1"),
    # -- unknown choices ------------------------------------------------------------------------------
    ("shape-square", mutate(SEC, "shape", "square"), f"{SEC}.shape",
     r"expected one of circle, ellipse, flat, got 'square'"),
    ("joint-type", mutate(J2, "type", "rotary"), f"{J2}.type", r"expected one of revolute, prismatic"),
    ("drag-model-typo", mutate(f"{J1}.link.segments[0].drag", "model", "cylindr"),
     f"{J1}.link.segments[0].drag.model", r"got 'cylindr' \(did you mean 'cylinder'\?\)"),
    # -- duplicate names, missing keys ----------------------------------------------------------------
    ("duplicate-joint-names", mutate(J2, "name", "j1"), f"{J2}.name",
     r"joint names must be unique within a leg, 'j1' appears twice"),
    ("missing-joint-name", mutate(J1, "name", DELETE), f"{J1}.name", r"required key is missing"),
    ("missing-shape", mutate(SEC, "shape", DELETE), f"{SEC}.shape", r"required key is missing"),
    ("missing-major", mutate(ELL, "major_m", DELETE), f"{ELL}.major_m", r"required key is missing"),
    ("missing-link", mutate(J2, "link", DELETE), f"{J2}.link", r"required key is missing"),
    ("missing-legs", mutate("", "legs", DELETE), "legs", r"required key is missing"),
    ("missing-robot-name", mutate("", "name", DELETE), "name", r"required key is missing"),
]


@pytest.mark.parametrize(("data", "key", "match"), [c[1:] for c in BAD_CASES], ids=[c[0] for c in BAD_CASES])
def test_bad_input_names_file_key_and_expectation(tmp_path, data, key, match):
    check_error(write(tmp_path, data), key, match)


def test_error_message_has_the_documented_shape(tmp_path):
    path = write(tmp_path, mutate(SEC, "diameter_m", -0.08))
    with pytest.raises(InputError) as info:
        load_robot(path)
    assert str(info.value) == (f"{path}: legs[0].joints[1].link.segments[0].section.diameter_m: "
                               "expected a number > 0, got -0.08")


# Near-miss suggestions for misspelt keys that the parser reads only when present (or that are required).
# The contract (schema.py docstring): "Unknown keys are rejected with a near-miss suggestion".
TYPO_CASES = [
    ("required-diameter", rename(SEC, "diameter_m", "diamter_m"), f"{SEC}.", "diamter_m", "diameter_m"),
    ("required-robot-name", rename("", "name", "nme"), "", "nme", "name"),
    ("optional-limit", rename(f"{J1}.limits", "lower_deg", "lowr_deg"), f"{J1}.limits.",
     "lowr_deg", "lower_deg"),
    # today: "did you mean 'com_m'?" -- a wrong suggestion, only keys already read are candidates
    ("optional-volume", rename(f"{J1}.link", "volume_m3", "volume_m"), f"{J1}.link.",
     "volume_m", "volume_m3"),
    ("optional-density", mutate(f"{J2}.link", "material_density_kg_m", 7800.0), f"{J2}.link.",
     "material_density_kg_m", "material_density_kg_m3"),
]


@pytest.mark.parametrize(("data", "prefix", "typo", "meant"), [c[1:] for c in TYPO_CASES],
                         ids=[c[0] for c in TYPO_CASES])
def test_misspelt_key_gets_a_suggestion(tmp_path, data, prefix, typo, meant):
    path = write(tmp_path, data)
    with pytest.raises(InputError) as info:
        load_robot(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: {prefix}"), msg
    assert typo in msg, msg
    assert f"did you mean '{meant}'" in msg, msg


# --------------------------------------------------------------------------------------------------------
# included leg files
# --------------------------------------------------------------------------------------------------------

def test_leg_include_places_the_single_leg(tmp_path):
    write(tmp_path, SMALL, "leg.yaml")
    outer = {"name": "body", "legs": [
        {"name": "left", "file": "leg.yaml", "base": {"xyz_m": [0.0, 0.5, 0.0], "rpy_deg": [0, 0, 90]}},
        {"name": "right", "file": "leg.yaml", "base": {"xyz_m": [0.0, -0.5, 0.0], "rpy_deg": [0, 0, -90]}},
    ]}
    robot = load_robot(write(tmp_path, outer, "body.yaml"))
    assert [leg.name for leg in robot.legs] == ["left", "right"]
    assert robot.leg("left").joints == load_robot(tmp_path / "leg.yaml").leg().joints
    np.testing.assert_allclose(robot.leg("right").base_rotation, rot_z(-math.pi / 2), atol=1e-12)


def test_leg_include_with_several_legs_is_rejected(tmp_path):
    two = copy.deepcopy(SMALL)
    two["legs"].append(copy.deepcopy(two["legs"][0]) | {"name": "arm2"})
    write(tmp_path, two, "two.yaml")
    path = write(tmp_path, {"name": "body", "legs": [{"name": "a", "file": "two.yaml"}]}, "body.yaml")
    err = check_error(path, "legs[0].file", r"must hold exactly one leg, it holds 2")
    assert "two.yaml" in err.expected


def test_error_inside_included_file_names_that_file(tmp_path):
    leg = write(tmp_path, mutate(SEC, "diameter_m", -1.0), "leg.yaml")
    outer = write(tmp_path, {"name": "body", "legs": [{"name": "a", "file": "leg.yaml"}]}, "body.yaml")
    with pytest.raises(InputError, match=r"expected a number > 0") as info:
        load_robot(outer)
    assert str(info.value).startswith(f"{leg}: {SEC}.diameter_m: ")


def test_nested_include_is_rejected(tmp_path):
    write(tmp_path, SMALL, "leg.yaml")
    write(tmp_path, {"name": "mid", "legs": [{"name": "a", "file": "leg.yaml"}]}, "mid.yaml")
    write(tmp_path, {"name": "top", "legs": [{"name": "b", "file": "mid.yaml"}]}, "top.yaml")
    with pytest.raises(InputError, match=r"cannot include a file itself") as info:
        load_robot(tmp_path / "top.yaml")
    assert str(info.value).startswith(f"{tmp_path / 'mid.yaml'}: legs[0].file: ")


def test_included_file_missing(tmp_path):
    path = write(tmp_path, {"name": "body", "legs": [{"name": "a", "file": "nope.yaml"}]}, "body.yaml")
    with pytest.raises(InputError, match=r"file not found") as info:
        load_robot(path)
    assert "nope.yaml" in str(info.value)


def test_duplicate_leg_names(tmp_path):
    write(tmp_path, SMALL, "leg.yaml")
    path = write(tmp_path, {"name": "body", "legs": [{"name": "a", "file": "leg.yaml"},
                                                     {"name": "a", "file": "leg.yaml"}]}, "body.yaml")
    check_error(path, "legs[1].name", r"leg names must be unique, 'a' appears twice")


# --------------------------------------------------------------------------------------------------------
# file-level problems
# --------------------------------------------------------------------------------------------------------

def test_invalid_yaml_syntax_reports_line(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("name: x\nlegs:\n  - name: a\n    joints: [1, 2\n  - b: 3\n", encoding="utf-8")
    err = check_error(path, None, r"invalid YAML at line 5, column \d+")
    assert err.key is None


def test_missing_file(tmp_path):
    path = tmp_path / "does_not_exist.yaml"
    check_error(path, None, r"file not found")


@pytest.mark.parametrize("text", ["", "- just\n- a list\n", "42\n"], ids=["empty", "list", "scalar"])
def test_top_level_must_be_a_mapping(tmp_path, text):
    path = tmp_path / "robot.yaml"
    path.write_text(text, encoding="utf-8")
    check_error(path, "(top level)", r"expected a mapping")


def test_yaml_is_read_with_the_safe_loader(tmp_path):
    marker = tmp_path / "executed"
    path = tmp_path / "evil.yaml"
    path.write_text(f'name: !!python/object/apply:os.system ["touch {marker}"]\nlegs: []\n', encoding="utf-8")
    check_error(path, None, r"invalid YAML at line 1.*python/object/apply")
    assert not marker.exists()
