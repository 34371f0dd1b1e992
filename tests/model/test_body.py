"""Body loads (crabster_plan.model.body) and the legs' weight wrench, against closed forms and point sums."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from crabster_plan.io.errors import InputError
from crabster_plan.model.body import BodyModel
from crabster_plan.model.constants import GRAVITY
from crabster_plan.model.kinematics import forward_kinematics
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.robot_file import load_robot

ROBOTS = Path(__file__).resolve().parents[2] / "problems" / "robots"


@pytest.fixture(scope="module")
def robot():
    return load_robot(ROBOTS / "cr6000.yaml")


def test_body_block_is_read_in_si(robot):
    b = robot.body
    assert b.mass == 265.0 and b.volume == 0.315
    assert b.areas == pytest.approx((2.0, 2.4, 4.8))
    assert b.cob == (0.0, 0.0, 0.15)


def test_body_drag_closed_form(robot):
    bm = BodyModel(robot)
    # 0.5 m/s from ahead on the 2.0 m^2 front: 1/2 * 1025 * 1.05 * 2.0 * 0.25 = 269.0625 N, along the flow
    F, M = (np.asarray(v).ravel() for v in bm.hydro([0.5, 0.0, 0.0], 0.0))
    assert pytest.approx([269.0625, 0.0, 0.0], abs=1e-9) == F
    assert pytest.approx([0.0, 0.0, 0.0], abs=1e-12) == M
    # odd in the flow, quadratic in its size, axis by axis
    F2 = np.asarray(bm.hydro([-1.0, 0.3, -0.2], 0.0)[0]).ravel()
    assert pytest.approx([-4 * 269.0625, 0.5 * 1025 * 1.05 * 2.4 * 0.09, -0.5 * 1025 * 1.2 * 4.8 * 0.04]) == F2


def test_body_drag_moment_is_lever_times_force(robot):
    body = replace(robot.body, centre_of_pressure=(0.1, -0.2, 0.3))
    bm = BodyModel(replace(robot, body=body))
    w = np.array([0.4, -0.3, 0.1])
    F, M = (np.asarray(v).ravel() for v in bm.hydro(w, 0.0))
    assert pytest.approx(np.cross([0.1, -0.2, 0.3], F), abs=1e-12) == M
    assert float(F @ w) > 0.0  # drag pushes the body along the relative flow


def test_body_weight_in_water(robot):
    F, M = (np.asarray(v).ravel() for v in BodyModel(robot).weight(GRAVITY))
    net = (265.0 - 1025.0 * 0.315) * 9.80665  # buoyancy exceeds the body's weight: -567.8 N = lift
    assert pytest.approx([0.0, 0.0, -net]) == F
    assert F[2] > 0.0
    assert pytest.approx([0.0, 0.0, 0.0], abs=1e-12) == M  # both centres on the z axis
    # rolled by -10 deg about x (gravity gains a +y part): buoyancy above the mass rights the body with a
    # moment about +x
    a = np.deg2rad(10.0)
    g = 9.80665 * np.array([0.0, np.sin(a), -np.cos(a)])
    M = np.asarray(BodyModel(robot).weight(g)[1]).ravel()
    assert M[0] == pytest.approx(0.15 * 1025.0 * 0.315 * 9.80665 * np.sin(a))


def test_robot_without_body_is_named():
    r = load_robot(ROBOTS / "cr6000_rear_leg.yaml")
    with pytest.raises(InputError, match="body"):
        BodyModel(r)


def test_leg_weight_wrench_is_the_sum_over_links(robot):
    rng = np.random.default_rng(3)
    for name in ("forward_left", "rear_right"):
        model = LegModel(robot, name)
        q = rng.uniform(-1.0, 1.0, model.n)
        g = np.array([0.5, -1.0, -9.7])
        F, M = (np.asarray(v).ravel() for v in model.weight_wrench(q, g))
        m = sum(li.mass for li in model.inertias)
        V = sum(li.volume for li in model.inertias)
        assert pytest.approx((m - 1025.0 * V) * g, rel=1e-12) == F
        # second method: numeric frames and an explicit point sum
        fr = forward_kinematics(model.leg, q)
        Rb, pb = np.array(model.leg.base_rotation), np.array(model.leg.base_xyz)
        Mref = np.zeros(3)
        for j, li in enumerate(model.inertias, start=1):
            o, R = np.asarray(fr.o[j], float).ravel(), np.asarray(fr.R[j], float)
            Mref += np.cross(pb + Rb @ (o + R @ li.com), li.mass * g)
            Mref += np.cross(pb + Rb @ (o + R @ li.cob), -1025.0 * li.volume * g)
        assert pytest.approx(Mref, rel=1e-12, abs=1e-9) == M


def test_leg_weight_moment_matches_joint_gravity_torque(robot):
    """Virtual work: G(q) of eq. (1) is the gradient of the potential of the same forces, so the weight
    wrench's moment about the first joint axis equals G_1 (a single-revolute-joint identity)."""
    model = LegModel(robot, "rear_left")
    q = np.array([0.3, 0.4, -0.7, 0.2])
    terms = model.evaluate_terms(q, np.zeros(4), np.zeros(4))
    F, M = (np.asarray(v).ravel() for v in model.weight_wrench(q, GRAVITY))
    Rb, pb = np.array(model.leg.base_rotation), np.array(model.leg.base_xyz)
    z0 = Rb[:, 2]
    moment_about_hip = M - np.cross(pb, F)
    assert -float(z0 @ moment_about_hip) == pytest.approx(terms["G"][0], rel=1e-10)
