"""The YAML blocks plans, strokes and gaits share (crabster_plan.ocp.blocks): one reader each, one spelling."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from crabster_plan.io.errors import InputError
from crabster_plan.io.schema import Node
from crabster_plan.model.constants import DEG
from crabster_plan.model.robot_file import load_robot
from crabster_plan.ocp.blocks import (
    leg_limits,
    parse_body_clearance,
    parse_bounds,
    parse_horizon,
    parse_near_bed,
    parse_seabed,
    parse_transcription,
    parse_verify,
)

ROBOTS = Path(__file__).resolve().parents[2] / "problems" / "robots"


@pytest.mark.parametrize("data, name, fixed, bounds", [
    ({"duration_s": 2.0}, "duration", 2.0, None),                          # a plan's task, fixed
    ({"duration": {"min_s": 1.0, "max_s": 4.0}}, "duration", None, (1.0, 4.0)),  # free
    ({"period": {"period_s": 3.0}}, "period", 3.0, None),                  # the stroke files' fixed spelling
    ({"period_s": 3.0}, "period", 3.0, None),                              # the one spelling, for strokes too
    ({"period": {"min_s": 2.0, "max_s": 8.0}}, "period", None, (2.0, 8.0)),
])
def test_horizon_spellings(data, name, fixed, bounds):
    h = parse_horizon(Node(data, "p.yaml"), name)
    assert (h.fixed, h.bounds, h.name, h.free) == (fixed, bounds, name, fixed is None)
    expected_T0 = fixed if fixed is not None else math.sqrt(bounds[0] * bounds[1])
    t0 = h.T0
    assert t0 == pytest.approx(expected_T0, rel=1e-15)


@pytest.mark.parametrize("data, key, expected", [
    ({}, "task", "exactly one of duration_s (fixed) or duration: {min_s, max_s} (free)"),
    ({"duration_s": 2.0, "duration": {"min_s": 1, "max_s": 3}}, "task", "exactly one of duration_s"),
    ({"duration": {"min_s": 3.0, "max_s": 1.0}}, "task.duration.max_s", "min_s < max_s"),
    ({"duration": {"duration_s": 2.0, "min_s": 1.0}}, "task.duration", "either duration_s (fixed) or min_s"),
])
def test_horizon_errors_name_the_key(data, key, expected):
    with pytest.raises(InputError) as ei:
        parse_horizon(Node(data, "p.yaml", "task"), "duration")
    assert ei.value.key == key and expected in ei.value.expected


def test_transcription_verify_and_seabed_defaults_and_values():
    assert parse_transcription(Node({}, "p.yaml"), intervals=50, min_intervals=2) == ("hermite_simpson", None, 50,
                                                                                     "transcription.intervals")
    node = Node({"transcription": {"scheme": "radau", "intervals": 12}}, "p.yaml")
    assert parse_transcription(node, intervals=50, min_intervals=2)[:3] == ("radau", 3, 12)
    assert parse_transcription(node, intervals=50, min_intervals=2, override=30)[2:] == (30, "--intervals")
    with pytest.raises(InputError, match="degree applies to the radau scheme only"):
        parse_transcription(Node({"transcription": {"degree": 2}}, "p.yaml"), intervals=40, min_intervals=4)
    v = parse_verify(Node({"verify": {"state_drift_deg": 1.0, "samples_per_interval": 4}}, "p.yaml"), drift=True)
    assert v.state_drift_tol == pytest.approx(DEG) and v.samples_per_interval == 4 and v.limit_tol == 1e-3
    with pytest.raises(InputError):  # a stroke has no drift check
        parse_verify(Node({"verify": {"state_drift_deg": 1.0}}, "p.yaml"), drift=False)
    assert parse_seabed(None) is None and parse_seabed(Node({}, "p.yaml", "constraints")) is None
    cn = Node({"seabed": {"z_m": -1.0, "near_bed_speed": {"band_m": 0.2, "max_normal_speed_m_s": 0.1}}}, "p.yaml")
    sb = parse_seabed(cn, near_bed=True)
    assert (sb.z, sb.clearance, sb.points, sb.band, sb.max_normal_speed) == (-1.0, 0.0, "all", 0.2, 0.1)


def test_bounds_start_from_the_leg_limits_with_inf_for_none():
    robot = load_robot(ROBOTS / "cr6000.yaml")
    leg = robot.legs[0]
    own = leg_limits(leg)
    assert all(np.isinf(own.lower[i]) == (j.limits.lower is None) for i, j in enumerate(leg.joints))
    b = parse_bounds(Node({}, "p.yaml"), (leg,), overrides=True, speed_margin=False)[leg.name]
    np.testing.assert_array_equal(b.torque, own.torque)
    tight = Node({"bounds": {"torque_margin": 0.9, "velocity_deg_s": [1.0] * leg.dof,
                             "actuator_limits": True}}, "p.yaml")
    b = parse_bounds(tight, (leg,), overrides=True, speed_margin=False)[leg.name]
    assert b.torque_margin == 0.9 and b.speed_margin == 1.0
    assert np.all(b.velocity <= DEG * (1 + 1e-12))
    with pytest.raises(InputError):  # strokes take margins only
        parse_bounds(Node({"bounds": {"torque_N_m": [1.0] * leg.dof}}, "p.yaml"), (leg,), overrides=False,
                     speed_margin=True)


def test_the_near_bed_and_body_clearance_blocks_are_read_alike_wherever_they_sit():
    swing = Node({"near_bed_speed": {"band_m": 0.1, "max_normal_speed_m_s": 0.05}}, "g.yaml", "constraints.swing")
    assert parse_near_bed(swing) == (0.1, 0.05)
    assert parse_near_bed(Node({}, "g.yaml", "constraints.swing")) == (None, None)
    with pytest.raises(InputError, match=r"constraints\.swing\.near_bed_speed\.band_m: expected a number > 0"):
        parse_near_bed(Node({"near_bed_speed": {"band_m": 0.0, "max_normal_speed_m_s": 0.1}}, "g.yaml",
                            "constraints.swing"))
    whole, rear = load_robot(ROBOTS / "cr6000.yaml"), load_robot(ROBOTS / "cr6000_rear_leg.yaml")
    cn = Node({"body": {"clearance_m": 0.05}}, "g.yaml", "constraints")
    assert parse_body_clearance(cn, whole) == 0.05
    assert parse_body_clearance(None, whole) is None and parse_body_clearance(Node({}, "g.yaml"), whole) is None
    with pytest.raises(InputError, match=r"g\.yaml: constraints\.body\.clearance_m: .*has no body block"):
        parse_body_clearance(Node({"body": {"clearance_m": 0.05}}, "g.yaml", "constraints"), rear)
