"""The one Environment (MODEL.md §1): the world-frame current and gravity rotated into the body frame once,
and every problem kind solved in that body-frame flow.

Independent references: rotation matrices written out by hand (not ``rpy_matrix``), and the same plan posed
with the rotated current and gravity given directly.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from crabster_plan.io.errors import InputError
from crabster_plan.io.schema import Node
from crabster_plan.model.environment import CurrentProfile, Environment, parse_fluid
from crabster_plan.model.robot_file import load_robot
from crabster_plan.plan.problem import load_problem
from crabster_plan.plan.run import run_solve
from crabster_plan.plan.transcription import Transcription
from crabster_plan.stroke.problem import load_stroke_problem

ROOT = Path(__file__).resolve().parents[2]
REAR = ROOT / "problems" / "rear_leg_swing.yaml"


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def write_problem(folder: Path, name: str, **changes) -> Path:
    data = yaml.safe_load(REAR.read_text(encoding="utf-8"))
    data["robot"] = str(ROOT / "problems" / "robots" / "cr6000_rear_leg.yaml")
    data["name"] = name
    for key, value in changes.items():
        node = data
        *parents, last = key.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        node[last] = value
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def test_yawed_body_sees_the_current_turned_the_other_way():
    # body yawed 90 deg to the left: its x axis points along world +y, so a current along world +x flows
    # along body -y; gravity stays along -z
    env = Environment(current_world=(0.4, 0.0, 0.0), rotation=tuple(map(tuple, rot_z(math.pi / 2))))
    np.testing.assert_allclose(env.flow, [0.0, -0.4, 0.0], atol=1e-15)
    np.testing.assert_allclose(env.gravity, [0.0, 0.0, -9.80665], atol=1e-15)


def test_attitude_rotates_current_and_gravity_alike():
    rpy = (12.0, -7.0, 35.0)
    env = Environment.of_robot(SimpleNamespace(fluid=SimpleNamespace(density=1025.0, current=(0.3, -0.1, 0.05))),
                               rpy)
    R = rot_z(math.radians(rpy[2])) @ rot_y(math.radians(rpy[1])) @ rot_x(math.radians(rpy[0]))
    np.testing.assert_allclose(env.flow, R.T @ [0.3, -0.1, 0.05], atol=1e-15)
    np.testing.assert_allclose(env.gravity, R.T @ [0, 0, -9.80665], atol=1e-14)
    # a rotation keeps lengths: the body sees the same speed and the same g
    assert np.linalg.norm(env.flow) == pytest.approx(np.linalg.norm([0.3, -0.1, 0.05]), rel=1e-14)
    # a body moving at the current's velocity sees still water (Galilean)
    np.testing.assert_allclose(env.relative_flow(env.flow), 0.0, atol=1e-15)


def test_problem_files_carry_the_rotated_current(tmp_path):
    path = write_problem(tmp_path, "tilted", **{"body.rpy_deg": [10, 20, 30], "fluid.current_m_s": [0.2, 0.0, 0.0]})
    plan = load_problem(path)
    R = rot_z(math.radians(30)) @ rot_y(math.radians(20)) @ rot_x(math.radians(10))
    np.testing.assert_allclose(plan.environment.flow, R.T @ [0.2, 0, 0], atol=1e-15)
    stroke = load_stroke_problem(ROOT / "problems" / "stroke_rear_leg.yaml")
    np.testing.assert_allclose(stroke.environment.flow, stroke.robot.fluid.current, atol=0)  # level body


def test_tilted_plan_in_a_current_equals_the_level_plan_with_both_rotated_by_hand(tmp_path, virtual_machine):
    """The bug this guards against: the current was passed to the body-frame model unrotated."""
    rpy, current = (15.0, -10.0, 60.0), [0.25, 0.1, 0.0]
    tilted = load_problem(write_problem(tmp_path, "tilted", **{"body.rpy_deg": list(rpy),
                                                                "fluid.current_m_s": current,
                                                                "transcription.intervals": 10}))
    R = rot_z(math.radians(rpy[2])) @ rot_y(math.radians(rpy[1])) @ rot_x(math.radians(rpy[0]))
    by_hand = dataclasses.replace(tilted, environment=SimpleNamespace(flow=R.T @ np.array(current),
                                                                      gravity=R.T @ np.array([0, 0, -9.80665]),
                                                                      water_column=lambda *a: None))
    a = Transcription(tilted).solve(progress=False)
    b = Transcription(by_hand).solve(progress=False)
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-9)
    assert a.terms["drag_energy"] == pytest.approx(b.terms["drag_energy"], rel=1e-9)
    # and the current does matter here: the same tilted plan in still water differs
    still = Transcription(dataclasses.replace(tilted, environment=dataclasses.replace(
        tilted.environment, current_world=(0.0, 0.0, 0.0)))).solve(progress=False)
    assert abs(still.terms["drag_energy"] - a.terms["drag_energy"]) > 1e-3 * a.terms["drag_energy"]


def test_retime_inside_solve_holds_the_problems_tightened_limits(tmp_path):
    """bounds.velocity_deg_s / torque_N_m tighten the actuator limits for the NLP, its verification and the
    retiming (which used to retime to the actuator limits only: 60.59 deg/s against a 60 deg/s bound)."""
    vmax_deg, tmax = 60.0, 280.0
    path = write_problem(tmp_path, "tight", **{"bounds.velocity_deg_s": [vmax_deg] * 4,
                                               "bounds.torque_N_m": [tmax] * 4})
    out = tmp_path / "out"
    run_solve(str(path), str(out), plots=False, progress=False, gridpoints=300)
    meta = yaml.safe_load((out / "retimed.json").read_text(encoding="utf-8"))
    assert meta["verified"] is True
    with np.load(out / "retimed.npz") as z:
        qd, tau = z["qd"], z["tau"]
    assert np.max(np.abs(qd)) <= math.radians(vmax_deg) * (1 + 1e-3)
    assert np.max(np.abs(tau)) <= tmax * (1 + 1e-3)
    # the reported ratios are against the tightened limits, not the actuators' (hip speed limit ~1.6 rad/s)
    assert meta["retime"]["worst_speed_ratio"] == pytest.approx(np.max(np.abs(qd)) / math.radians(vmax_deg),
                                                                rel=2e-2)


def test_the_fluid_block_without_a_current_vector():
    """A gait names its current by a bearing: its fluid block takes density and profile only."""
    robot = load_robot(Path(__file__).resolve().parents[2] / "problems" / "robots" / "cr6000.yaml")
    out, profile = parse_fluid(Node({"fluid": {"density_kg_m3": 1000.0, "profile": {"kind": "power_law"}}},
                                    "g.yaml"), robot, current=False)
    assert out.fluid.density == 1000.0 and out.fluid.current == robot.fluid.current and profile.kind == "power_law"
    assert parse_fluid(Node({}, "g.yaml"), robot, current=False) == (robot, CurrentProfile())
    with pytest.raises(InputError, match=r"fluid\.current_m_s: unknown key"):
        parse_fluid(Node({"fluid": {"current_m_s": [0.3, 0, 0]}}, "g.yaml"), robot, current=False)
    both, _ = parse_fluid(Node({"fluid": {"current_m_s": [0.3, 0, 0]}}, "p.yaml"), robot)
    assert both.fluid.current == (0.3, 0.0, 0.0)
