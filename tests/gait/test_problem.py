"""Gait problem files (``kind: gait``): the shipped files read into the numbers they state (radians, the current
as a world vector worked out by hand from its bearing), the defaults, and every bad input one InputError naming
the key, also through ``crabster-plan validate`` (exit 2, one line, no traceback)."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from crabster_plan.cli import main
from crabster_plan.gait.problem import describe_gait, is_gait_file, load_gait_problem
from crabster_plan.io.errors import InputError

ROOT = Path(__file__).resolve().parents[2]
GAITS = ROOT / "problems" / "gaits"
ROBOTS = ROOT / "problems" / "robots"
EXAMPLES = ROOT / "docs" / "examples"
SIX = ["forward_left", "forward_right", "middle_left", "middle_right", "rear_left", "rear_right"]


def test_the_shipped_head_current_tripod_reads_as_stated():
    p = load_gait_problem(GAITS / "tripod_head_current.yaml")
    assert p.name == "tripod_head_current" and p.robot.name == "cr6000"
    assert p.leg_names == SIX and p.pattern == "tripod"
    assert [ph.duty for ph in p.phases] == [0.5] * 6
    assert (p.period, p.period_bounds, p.speed, p.stride) == (6.0, None, 0.1, None)
    assert p.heading == 0.0 and np.allclose(p.direction, [1.0, 0.0, 0.0])
    # 0.3 m/s from ahead (+x): the water flows towards -x
    assert np.allclose(p.environment.current_world, [-0.3, 0.0, 0.0], atol=1e-15)
    assert np.allclose(p.environment.rotation, np.eye(3))
    assert p.environment.density == 1025.0 and p.environment.profile.uniform
    assert np.allclose(p.robot.fluid.current, p.environment.current_world)
    assert p.attitude_bound == pytest.approx(math.radians(10)) and p.yaw_bound == pytest.approx(math.pi / 18)
    assert (p.body_height, p.height_bounds, p.reach) == (1.0, (0.6, 1.4), 1.05)
    assert (p.friction, p.min_normal_force) == (0.5, 20.0)
    assert (p.clearance, p.near_bed_band, p.near_bed_speed) == (0.15, 0.1, 0.1)
    assert (p.leg_clearance, p.body_clearance, p.foot_distance) == (0.02, None, 0.3)
    assert (p.torque_margin, p.speed_margin) == (0.9, 1.0)
    assert p.objective == {"cost_of_transport": 1.0, "effort": 0.1}
    assert p.baseline and p.endurance == (0.8, 0.1)
    assert (p.scheme, p.intervals) == ("hermite_simpson", 16)
    # the joint bounds are the robot file's, per walking leg (degrees in the file, radians here)
    fl = p.robot.leg("forward_left")
    assert set(p.q_bounds) == set(SIX) and len(p.q_bounds["forward_left"][0]) == fl.dof == 6
    assert np.allclose(p.q_bounds["forward_left"][0], [j.limits.lower for j in fl.joints])
    assert np.allclose(p.torque_bounds["rear_left"], [j.torque_limit for j in p.robot.leg("rear_left").joints])


@pytest.mark.parametrize(("name", "pattern", "intervals", "current", "endurance"), [
    ("tripod_side_current", "tripod", 16, (0.0, -0.3, 0.0), None),  # from the left (+y): flows towards -y
    ("wave_head_current", "wave", 18, (-0.3, 0.0, 0.0), (0.8, 0.1)),
    ("wave_side_current", "wave", 18, (0.0, -0.3, 0.0), None),
])
def test_the_other_shipped_gaits(name, pattern, intervals, current, endurance):
    p = load_gait_problem(GAITS / f"{name}.yaml")
    assert (p.pattern, p.intervals, p.endurance) == (pattern, intervals, endurance)
    assert np.allclose(p.environment.current_world, current, atol=1e-15)
    assert p.intervals % 6 == 0 if pattern == "wave" else True
    if pattern == "wave":
        assert [round(ph.duty * 6) for ph in p.phases] == [5] * 6


def test_the_options_example_per_leg_free_period_stride_sideways_and_a_profile():
    p = load_gait_problem(EXAMPLES / "gait_options.yaml")
    assert p.pattern is None and p.leg_names == SIX  # the robot file's order, not the file's
    by_leg = dict(zip(p.leg_names, p.phases, strict=True))
    assert by_leg["middle_left"].phase == pytest.approx(1 / 3) and by_leg["rear_left"].phase == pytest.approx(2 / 3)
    assert all(ph.duty == pytest.approx(2 / 3) for ph in p.phases)
    assert (p.period, p.period_bounds, p.speed, p.stride) == (None, (4.0, 10.0), None, 0.5)
    assert p.free_period
    assert p.heading == pytest.approx(math.pi / 2) and np.allclose(p.direction, [0.0, 1.0, 0.0])
    c = 0.2 / math.sqrt(2)  # from 45 deg, between ahead and the left: flows towards -x and -y
    assert np.allclose(p.environment.current_world, [-c, -c, 0.0])
    assert p.environment.profile.kind == "power_law"
    assert p.objective == {"cost_of_transport": 1.0, "drag_power": 0.2, "friction": 0.1, "effort": 0.05}
    assert not p.baseline and p.endurance == (1.0, 0.05)
    assert (p.scheme, p.intervals, p.ipopt) == ("trapezoidal", 12, {"max_iter": 500})
    assert (p.torque_margin, p.speed_margin) == (0.95, 0.95)
    assert p.attitude_bound == pytest.approx(math.radians(8))


def test_defaults_and_the_intervals_of_each_pattern(tmp_path):
    p = load_gait_problem(EXAMPLES / "gait_period_block.yaml")
    assert (p.pattern, p.period, p.intervals) == ("ripple", 6.0, 42)  # the least multiple of 6 from 40 on
    assert p.environment.profile.kind == "log_law"
    assert (p.body_height, p.height_bounds, p.friction, p.min_normal_force) == (1.0, (0.6, 1.4), 0.5, 10.0)
    assert (p.clearance, p.leg_clearance, p.near_bed_band, p.body_clearance, p.foot_distance) == \
        (0.1, 0.0, None, None, None)
    assert p.objective == {"cost_of_transport": 1.0} and p.baseline and p.endurance is None
    assert (p.scheme, p.limit_tol, p.samples_per_interval) == ("hermite_simpson", 1e-3, 8)
    assert p.heading == 0.0
    tripod = write(tmp_path, base(transcription=None))
    assert load_gait_problem(tripod).intervals == 40
    assert load_gait_problem(tripod, intervals=12).intervals == 12
    still = write(tmp_path, {k: v for k, v in base().items() if k != "current"}, "still.yaml")
    assert np.all(np.asarray(load_gait_problem(still).environment.current_world) == 0.0)


def base(**changes) -> dict:
    """A small tripod gait problem (12 intervals) as a dict; ``changes`` replace top-level keys (None drops)."""
    spec = {"kind": "gait", "name": "small", "robot": str(ROBOTS / "cr6000.yaml"), "gait": {"pattern": "tripod"},
            "period_s": 6.0, "motion": {"speed_m_s": 0.1}, "current": {"speed_m_s": 0.3, "from_deg": 0.0},
            "transcription": {"intervals": 12}}
    spec.update(changes)
    return {k: v for k, v in spec.items() if v is not None}


def write(folder: Path, spec: dict, name: str = "gait.yaml") -> Path:
    path = folder / name
    path.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    return path


def per_leg(**legs) -> dict:
    """A per-leg schedule: the tripod's, with the named legs' entries replaced."""
    out = {n: {"duty": 0.5, "phase": 0.0 if n in ("forward_left", "middle_right", "rear_left") else 0.5}
           for n in SIX}
    out.update(legs)
    return {"legs": {k: v for k, v in out.items() if v is not None}}


BAD = [
    ("no body block", {"robot": str(ROBOTS / "cr6000_rear_leg.yaml")}, "robot", "no body block"),
    ("robot missing", {"robot": "nowhere.yaml"}, "robot", "robot file not found"),
    ("two legs", {"legs": ["forward_left", "rear_right"]}, "legs", "at least 3 walking legs"),
    ("unknown leg", {"legs": ["forward_lef", "middle_left", "rear_left"]}, "legs[0]",
     "did you mean 'forward_left'"),
    ("leg twice", {"legs": ["rear_left", "middle_left", "rear_left"]}, "legs[2]", "listed twice"),
    ("legs not a list", {"legs": "forward_left"}, "legs", "list of leg names, got the string"),
    ("no schedule", {"gait": {}}, "gait", "exactly one of pattern"),
    ("both schedules", {"gait": {"pattern": "tripod", **per_leg()}}, "gait", "exactly one of pattern"),
    ("unknown pattern", {"gait": {"pattern": "tripd"}}, "gait.pattern", "did you mean 'tripod'"),
    ("duty 1", {"gait": per_leg(rear_left={"duty": 1.0})}, "gait.legs.rear_left.duty", r"in \(0, 1\)"),
    ("duty 0", {"gait": per_leg(rear_left={"duty": 0})}, "gait.legs.rear_left.duty", r"in \(0, 1\)"),
    ("phase 1", {"gait": per_leg(rear_left={"duty": 0.5, "phase": 1.0})}, "gait.legs.rear_left.phase",
     r"in \[0, 1\)"),
    ("phase negative", {"gait": per_leg(rear_left={"duty": 0.5, "phase": -0.5})}, "gait.legs.rear_left.phase",
     r"in \[0, 1\)"),
    ("bad fraction", {"gait": per_leg(rear_left={"duty": "2/0"})}, "gait.legs.rear_left.duty",
     "fraction p/q"),
    ("a walking leg without entry", {"gait": per_leg(rear_left=None)}, "gait.legs.rear_left",
     "required key is missing"),
    ("an entry for a leg that does not walk",
     {"legs": ["forward_left", "middle_left", "rear_left"], "gait": {"legs": {
         "forward_left": {"duty": 0.75, "phase": 0.0}, "middle_left": {"duty": 0.75, "phase": "1/3"},
         "rear_left": {"duty": 0.75, "phase": "2/3"}, "rear_right": {"duty": 0.5}}}},
     "gait.legs.rear_right", "'rear_right' does not walk"),
    ("a misspelt leg entry", {"gait": per_leg(rear_right=None) | {"legs": {
        **per_leg(rear_right=None)["legs"], "rear_rigth": {"duty": 0.5, "phase": 0.5}}}},
     "gait.legs.rear_rigth", "did you mean 'rear_right'"),
    ("two feet down (a trot on four legs)", {"legs": ["forward_left", "forward_right", "rear_left", "rear_right"]},
     "gait.pattern", "at least 3 feet on the seabed at every instant, got 2"),
    ("two feet down per leg", {"gait": per_leg(rear_left={"duty": 0.4, "phase": 0.0})}, "gait.legs",
     "got 2 at"),
    ("switches off every grid", {"gait": {"legs": {n: {"duty": 0.9, "phase": 1 / math.pi if k == 0 else k / 6}
                                                 for k, n in enumerate(SIX)}}}, "gait", "multiples of 1/N"),
    ("intervals off the grid", {"gait": per_leg(rear_left={"duty": 0.6, "phase": 0.0})},
     "transcription.intervals", r"multiple of 10 for these duty factors and phases \(rear_left's lift-off .* "
     r"nearest valid counts are 10 and 20\), got 12"),
    ("wave on 40", {"gait": {"pattern": "wave"}, "transcription": {"intervals": 40}}, "transcription.intervals",
     r"multiple of 6 for the wave pattern .*36 and 42"),
    ("radau", {"transcription": {"scheme": "radau"}}, "transcription.scheme", "expected one of"),
    ("no period", {"period_s": None}, "(top level)", "exactly one of period_s"),
    ("period bounds reversed", {"period_s": None, "period": {"min_s": 8, "max_s": 4}}, "period.max_s",
     "min_s < max_s"),
    ("speed and stride", {"motion": {"speed_m_s": 0.1, "stride_m": 0.6}}, "motion", "exactly one of speed_m_s"),
    ("zero speed", {"motion": {"speed_m_s": 0.0}}, "motion.speed_m_s", "> 0"),
    ("negative stride", {"motion": {"stride_m": -0.6}}, "motion.stride_m", "> 0"),
    ("negative current", {"current": {"speed_m_s": -0.3}}, "current.speed_m_s", ">= 0"),
    ("a world current vector", {"fluid": {"current_m_s": [0.3, 0, 0]}}, "fluid.current_m_s", "unknown key"),
    ("height outside bounds", {"nominal": {"height_m": 1.5}}, "nominal.height_m", r"within body\.height_bounds_m"),
    ("bounds reversed", {"body": {"height_bounds_m": [1.4, 0.6]}}, "body.height_bounds_m", "lower < upper"),
    ("tilt too large", {"body": {"max_tilt_deg": 60}}, "body.max_tilt_deg", "<= 45"),
    ("friction zero", {"seabed": {"friction": 0}}, "seabed.friction", "> 0"),
    ("near-bed band missing", {"constraints": {"swing": {"near_bed_speed": {"max_normal_speed_m_s": 0.1}}}},
     "constraints.swing.near_bed_speed.band_m", "required key is missing"),
    ("no weight", {"objective": {"effort": 0}}, "objective", "positive weight"),
    ("negative weight", {"objective": {"effort": -1}}, "objective.effort", ">= 0"),
    ("unknown term", {"objective": {"cost_of_transprt": 1}}, "objective.cost_of_transprt",
     "did you mean 'cost_of_transport'"),
    ("baseline not boolean", {"baseline": "yes"}, "baseline", "true or false"),
    ("endurance tolerance", {"endurance": {"max_speed_m_s": 0.5, "tolerance_m_s": 0.5}},
     "endurance.tolerance_m_s", "below max_speed_m_s"),
    ("unknown key", {"frictoin": 0.5}, "frictoin", "unknown key"),
    ("wrong kind", {"kind": "stroke"}, "kind", "one of gait"),
]


@pytest.mark.parametrize(("what", "changes", "key", "message"), BAD, ids=[b[0] for b in BAD])
def test_each_bad_input_is_one_error_naming_its_key(tmp_path, what, changes, key, message):
    path = write(tmp_path, base(**changes))
    with pytest.raises(InputError) as info:
        load_gait_problem(path)
    assert (info.value.file, info.value.key) == (str(path), key)
    assert re.search(message, info.value.expected), str(info.value)


def test_the_intervals_override_is_checked_against_the_pattern(tmp_path):
    path = write(tmp_path, base(gait={"pattern": "wave"}, transcription=None))
    assert load_gait_problem(path).intervals == 42  # the default: the least multiple of 6 from 40 on
    assert load_gait_problem(path, intervals=36).intervals == 36
    with pytest.raises(InputError, match=r"--intervals: expected a multiple of 6 for the wave pattern"):
        load_gait_problem(path, intervals=40)
    with pytest.raises(InputError, match=r"--intervals: expected an integer from 4 to 1000"):
        load_gait_problem(path, intervals=2)


def test_validate_summarises_a_gait_and_rejects_a_bad_one_in_one_line(tmp_path, capsys):
    good = GAITS / "tripod_side_current.yaml"
    assert main(["validate", str(good)]) == 0
    out = capsys.readouterr().out.strip()
    assert out == describe_gait(load_gait_problem(good))
    assert out.startswith(f"{good}: ok: tripod_side_current: robot cr6000, 6 walking legs")
    assert "tripod pattern" in out and "current 0.3 m/s from 90 deg" in out and "16 intervals" in out
    bad = write(tmp_path, base(motion={"speed_m_s": 0.1, "stride_m": 0.6}), "bad.yaml")
    run = subprocess.run([sys.executable, "-m", "crabster_plan", "validate", str(bad)], capture_output=True,
                         text=True, cwd=ROOT)
    assert run.returncode == 2
    assert "Traceback" not in run.stderr and run.stdout == ""
    lines = run.stderr.strip().splitlines()
    assert lines == [f"crabster-plan: error: {bad}: motion: expected exactly one of speed_m_s (mean speed) or "
                     "stride_m (advance per cycle)"]


def test_is_gait_file(tmp_path):
    assert is_gait_file(GAITS / "wave_head_current.yaml")
    assert not is_gait_file(ROOT / "problems" / "stroke_rear_leg.yaml")
    assert not is_gait_file(tmp_path / "missing.yaml")


def test_the_small_test_gait_is_the_shipped_tripod_on_a_coarse_grid():
    small = load_gait_problem(Path(__file__).parent / "tripod_small.yaml")
    shipped = load_gait_problem(GAITS / "tripod_head_current.yaml")
    assert (small.intervals, small.baseline, small.endurance) == (12, False, None)
    for name in ("phases", "period", "speed", "heading", "friction", "min_normal_force", "clearance", "objective"):
        assert getattr(small, name) == getattr(shipped, name), name
    assert small.environment == shipped.environment


def test_a_subset_of_legs_walks_in_the_robot_files_order(tmp_path):
    path = write(tmp_path, base(legs=["rear_left", "middle_left", "forward_right", "forward_left"],
                                gait={"pattern": "wave"}, transcription={"intervals": 12}))
    p = load_gait_problem(path)
    assert p.leg_names == ["forward_left", "forward_right", "middle_left", "rear_left"]
    assert [leg.dof for leg in p.legs] == [6, 6, 4, 4] and set(p.q_bounds) == set(p.leg_names)
    # wave on four legs: duty 3/4, one leg in swing at a time, rear to front on the left, then the right
    by_leg = dict(zip(p.leg_names, p.phases, strict=True))
    assert all(ph.duty == pytest.approx(0.75) for ph in p.phases)
    assert [by_leg[n].phase for n in ("rear_left", "middle_left", "forward_left", "forward_right")] == \
        pytest.approx([0.0, 0.25, 0.5, 0.75])
