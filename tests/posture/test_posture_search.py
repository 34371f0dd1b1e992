"""Leg-level posture search (issue 7): quantities, sweeps, optimisation, current sweeps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.robot_file import load_robot
from crabster_plan.posture import search as ps

ROBOTS = Path(__file__).resolve().parents[2] / "problems" / "robots"


@pytest.fixture(scope="module")
def rear():
    return LegModel(load_robot(ROBOTS / "cr6000_rear_leg.yaml"))


@pytest.fixture(scope="module")
def q_nom(rear):
    return ps.posture(rear, (0, 20, -40, 0))


def test_mirror_symmetry_of_current_force(rear, q_nom):
    # The leg's base frame has its x-z plane as mirror plane: q1 -> -q1 (paddle at q4 = 0) with the current
    # mirrored about x (vy -> -vy) mirrors the wrench, so |F| is the same along a yaw sweep.
    yaw = np.linspace(-60, 60, 121) * ps.DEG
    flow = (0.3, 0.4, -0.1)
    a = ps.sweep(rear, "current_force", {"hip_yaw": yaw}, q_nom, ps.Conditions(flow=flow))
    b = ps.sweep(rear, "current_force", {"hip_yaw": -yaw}, q_nom, ps.Conditions(flow=(0.3, -0.4, -0.1)))
    assert a.value.max() > 10.0
    np.testing.assert_allclose(a.value, b.value, rtol=1e-10)
    np.testing.assert_allclose(a.parts["force"][1], -b.parts["force"][1], rtol=1e-10, atol=1e-12)
    # and the drag torque of a yaw motion: hip-yaw torque flips sign, |D| is equal
    c = ps.Conditions(qd_dir=(1.0, 0.3, 0.0, 0.0))
    d1 = ps.sweep(rear, "drag_torque", {"hip_yaw": yaw}, q_nom, c)
    d2 = ps.sweep(rear, "drag_torque", {"hip_yaw": -yaw}, q_nom, ps.Conditions(qd_dir=(-1.0, 0.3, 0.0, 0.0)))
    np.testing.assert_allclose(d1.value, d2.value, rtol=1e-10)


def test_sweep_slice_equals_direct_evaluation(rear, q_nom):
    g2 = np.arange(-45, 91, 5) * ps.DEG
    g3 = np.arange(-120, 61, 5) * ps.DEG
    c = ps.Conditions(flow=(0.5, 0.0, 0.0))
    for quantity in ("holding_torque", "current_force", "drag_torque"):
        cc = ps.Conditions(flow=c.flow, qd_dir=(0.0, 1.0, 0.0, 0.0))
        r = ps.sweep(rear, quantity, {"hip_pitch": g2, "knee": g3}, q_nom, cc)
        assert r.value.shape == (len(g2), len(g3))
        i = 7
        q = np.repeat(q_nom.reshape(-1, 1), len(g3), axis=1)
        q[1] = g2[i]
        q[2] = g3
        direct = ps.evaluate(rear, quantity, q, cc)
        np.testing.assert_allclose(r.value[i], direct["value"], rtol=1e-12)
        one = ps.sweep(rear, quantity, {"knee": g3}, ps.posture(rear, (0, g2[i] / ps.DEG, 0, 0)), cc)
        np.testing.assert_allclose(r.value[i], one.value, rtol=1e-12)
    assert np.allclose(r.postures()[:, 7 * len(g3) + 3], [0, g2[7], g3[3], 0])


def test_worst_drag_beats_brute_force(rear):
    rng = np.random.default_rng(3)
    lo, hi = ps.search_box(rear)
    Q = lo.reshape(-1, 1) + rng.random((4, 12)) * (hi - lo).reshape(-1, 1)
    w = ps.worst_drag(rear, Q)
    U = rng.standard_normal((4, 20_000))
    U /= np.linalg.norm(U, axis=0)
    for i in range(Q.shape[1]):
        D = rear.evaluate_fluid(np.repeat(Q[:, i : i + 1], U.shape[1], axis=1), U)["D"]
        brute = np.linalg.norm(D, axis=0).max()
        assert brute <= w["value"][i] * (1 + 1e-6), (i, brute, w["value"][i])
        assert w["value"][i] >= 0.999 * brute > 0
    np.testing.assert_allclose(np.linalg.norm(w["u"], axis=0), 1.0, rtol=1e-12)
    # homogeneity: a doubled speed scale gives four times the torque
    w2 = ps.worst_drag(rear, Q[:, :3], speed_scale=(2, 2, 2, 2))
    np.testing.assert_allclose(w2["value"], 4 * w["value"][:3], rtol=1e-7)


def test_holding_torque_is_G_in_still_water_and_quadratic_in_current(rear):
    rng = np.random.default_rng(5)
    Q = rng.uniform(-1.0, 1.0, (4, 50))
    z = np.zeros((4, 50))
    h0 = ps.holding_torque(rear, Q)
    G = rear.evaluate_terms(Q, z, z)["G"]
    np.testing.assert_allclose(h0["tau"], G, rtol=1e-12, atol=1e-12)
    v = np.array([0.3, -0.2, 0.1])
    h1 = ps.holding_torque(rear, Q, flow=v)
    h2 = ps.holding_torque(rear, Q, flow=2 * v)
    c1, c2 = h1["tau"] - G, h2["tau"] - G
    assert np.abs(c1).max() > 1.0
    np.testing.assert_allclose(c2, 4 * c1, rtol=1e-9, atol=1e-9)
    lim = ps.torque_limits(rear)
    np.testing.assert_allclose(h1["max_ratio"], (np.abs(h1["tau"]) / lim[:, None]).max(axis=0))


def test_optimiser_no_worse_than_grid_and_feasible(rear, q_nom):
    lo, hi = ps.search_box(rear)
    g2 = np.linspace(lo[1], hi[1], 46)
    g3 = np.linspace(lo[2], hi[2], 61)
    fixed = {"hip_yaw": 0.0, "roll": 0.0}
    cases = [("drag_torque", ps.Conditions(qd_dir=(1.0, 0.0, 0.0, 0.0))),
             ("holding_ratio", ps.Conditions(flow=(0.5, 0.0, 0.0))),
             ("worst_drag", ps.Conditions())]
    for quantity, c in cases:
        grid = ps.sweep(rear, quantity, {"hip_pitch": g2, "knee": g3}, q_nom, c)
        # the min-max from the grid's two best seeds only: each of its exchange runs takes seconds
        res = ps.optimise(rear, quantity, c, fixed=fixed, seeds=grid.best(2),
                          n_random=0 if quantity == "worst_drag" else 2)
        assert res.optima, quantity
        best = res.best
        assert best.value <= grid.value.min() * (1 + 1e-6) + 1e-9, (quantity, best.value, grid.value.min())
        assert np.all(best.q >= lo - 1e-8) and np.all(best.q <= hi + 1e-8)
        assert best.q[0] == 0.0 and best.q[3] == 0.0
        assert best.value == pytest.approx(ps.evaluate(rear, quantity, best.q, c)["value"][0], rel=1e-9)
        vals = [o.value for o in res.optima]
        assert vals == sorted(vals)
    # foot constraints: above a height, and equal to one, with all four joints free
    c = ps.Conditions(flow=(0.0, 0.5, 0.0))
    for foot in (ps.FootConstraint(-0.3, "min"), ps.FootConstraint(-0.6, "equal")):
        res = ps.optimise(rear, "holding_torque", c, foot=foot, seeds=q_nom, n_random=3)
        for o in res.optima:
            z = ps.foot_height(rear, o.q)[0]
            assert z >= foot.height - 1e-6
            if foot.kind == "equal":
                assert z == pytest.approx(foot.height, abs=1e-6)
            assert o.foot_z == pytest.approx(z)
        assert res.best.value <= ps.holding_torque(rear, q_nom, flow=c.flow)["value"][0] or foot.kind == "min"


def test_current_sweep_mirrors_and_saves(rear, q_nom):
    cases = ps.current_sweep(rear, [0.0, 0.5], [90.0, 270.0], q_nom, "holding_torque", n_samples=1024)
    assert len(cases) == 4
    still = [c for c in cases if c.speed == 0.0]
    assert still[0].best.value == pytest.approx(still[1].best.value, rel=1e-6)
    side = {c.direction_deg: c for c in cases if c.speed == 0.5}
    a, b = side[90.0], side[270.0]
    assert a.nominal_value == pytest.approx(b.nominal_value, rel=1e-9)  # nominal yaw 0: a mirror pair
    assert a.best.value == pytest.approx(b.best.value, rel=1e-4)
    for c in side.values():
        assert 0.0 <= c.saving < 1.0
        assert c.best.value <= c.nominal_value
        assert c.best.foot_z == pytest.approx(ps.foot_height(rear, q_nom)[0], abs=1e-6)
    # the mirrored optimum: q1 -> -q1 and the paddle's roll mirrored too (q4 -> -q4)
    qa, qb = a.best.q, b.best.q
    mirrored = ps.holding_torque(rear, qa * np.array([-1, 1, 1, -1]), flow=b.flow)["value"][0]
    assert mirrored == pytest.approx(a.best.value, rel=1e-6)
    assert qb is not None
