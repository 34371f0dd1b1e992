"""The gait's animation frames (crabster_plan.gait.frames) on the synthetic CR6000 tripod (synthetic_gait.py):
the sticks put each foot where the evaluation has it, the legs' flow is the current relative to the body, and
crabster_plan.io.animation draws the frames unchanged."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from PIL import Image
from synthetic_gait import rotations, synthetic_gait

from crabster_plan.gait.frames import body_rotations, gait_frames, posture_frames, sample_indices
from crabster_plan.io.animation import write_animation


@pytest.fixture(scope="module")
def gait():
    return synthetic_gait()


def test_the_synthetic_gait_stands_on_the_seabed(gait):
    """The fixture is what it claims: stance feet on the seabed (z = 0) and fixed in the world through each
    stance phase (to the foot IK's tolerance), swing feet above it, the advance of a stride per cycle."""
    _, _, ev = gait
    for i in range(len(ev.legs)):
        on = ev.stance[i]
        assert np.max(np.abs(ev.feet[2, i, on])) < 1e-6
        assert np.all(ev.feet[2, i, ~on] > 0)
        runs = np.split(np.flatnonzero(on), np.flatnonzero(np.diff(np.flatnonzero(on)) > 1) + 1)
        for run in runs:
            assert np.max(np.ptp(ev.feet[:, i, run], axis=1)) < 2e-6
    assert ev.pose[0, -1] - ev.pose[0, 0] == pytest.approx(ev.stride, abs=1e-12)


def test_feet_from_the_sticks_are_the_evaluations_feet(gait):
    """position + R chain[-1] (R built here as Rz Ry Rx by the package, the fixture's feet placed with SciPy's
    rotation) is ev.feet within 1e-9 m at every frame; the rotation itself agrees with SciPy's."""
    robot, models, ev = gait
    fr = gait_frames(robot, models, ev)
    idx = sample_indices(ev)
    assert fr.count == ev.t.size - 1
    np.testing.assert_allclose(fr.body_rotation, rotations(ev.pose[:, idx]), atol=1e-14)
    np.testing.assert_allclose(body_rotations(ev.pose), rotations(ev.pose), atol=1e-14)
    for i, leg in enumerate(fr.legs):
        assert leg.name == ev.legs[i]
        foot = fr.to_world(leg.chain[:, -1:, :])[:, 0]  # (M, 3)
        assert np.max(np.abs(foot.T - ev.feet[:, i, idx])) < 1e-9
        # the segments' last end point of a leg is the foot too (straight segments end at the last frame)
        assert np.min(np.linalg.norm(fr.to_world(leg.segments)[:, :, 1] - foot[:, None], axis=-1), axis=1).max() \
            < 1e-9
    np.testing.assert_allclose(fr.body_velocity, ev.pose_rate[0:3, idx].T)
    p, n = fr.seabed
    assert np.allclose(p, 0) and np.allclose(n, [0, 0, 1])


def test_leg_flow_is_the_current_relative_to_the_body(gait):
    """Galilean: a body moving at v in still water gives each leg the same hydrodynamic force as a still body
    in the current -v; and in a current on still legs (qd = 0) every leg's net force has a positive component
    along the current (drag along the flow, lift across it)."""
    robot, models, ev = gait
    v = np.array([0.25, -0.1, 0.05])
    rate = ev.pose_rate.copy()
    rate[0:3] = v[:, None]
    still = ev.pose_rate.copy()
    still[0:3] = 0.0
    moving = gait_frames(robot, models, dataclasses.replace(ev, pose_rate=rate, current=np.zeros(3)), frames=6)
    drifting = gait_frames(robot, models, dataclasses.replace(ev, pose_rate=still, current=-v), frames=6)
    for a, b in zip(moving.legs, drifting.legs, strict=True):
        assert np.max(np.abs(a.force)) > 1.0  # a real load, not zeros
        np.testing.assert_allclose(a.force, b.force, rtol=1e-12, atol=1e-9)
    zero = {k: np.zeros_like(x) for k, x in ev.qd.items()}
    c = np.array([-0.3, 0.1, 0.0])
    fr = gait_frames(robot, models, dataclasses.replace(ev, pose_rate=still, qd=zero, current=c), frames=6)
    for leg in fr.legs:
        assert np.all(fr.vectors_to_world(leg.force) @ c > 0)


def test_sample_indices_cover_the_cycle_once(gait):
    _, _, ev = gait
    all_ = sample_indices(ev)
    assert all_.tolist() == list(range(ev.t.size - 1))  # t = T is the next cycle's t = 0
    eight = sample_indices(ev, 8)
    np.testing.assert_allclose(ev.t[eight], np.arange(8) * ev.period / 8, atol=1e-12)
    assert sample_indices(ev, 1000).size == ev.t.size - 1
    with pytest.raises(ValueError):
        sample_indices(ev, 0)


def test_leg_models_by_name_or_in_any_order(gait):
    robot, models, ev = gait
    a = posture_frames(robot, models, ev, count=3)
    b = posture_frames(robot, {m.leg.name: m for m in reversed(models)}, ev, count=3)
    for la, lb in zip(a.legs, b.legs, strict=True):
        assert la.name == lb.name
        np.testing.assert_array_equal(la.chain, lb.chain)
    with pytest.raises(ValueError, match="no leg model for"):
        gait_frames(robot, models[:-1], ev, frames=2)


def test_animation_of_one_cycle(gait, tmp_path):
    """crabster_plan.io.animation draws the gait's frames unchanged: a GIF of the requested frame count."""
    robot, models, ev = gait
    fr = gait_frames(robot, models, ev, frames=5)
    path = write_animation(fr, tmp_path / "animation.gif", fps=5)
    with Image.open(path) as im:
        assert im.n_frames == 5
        assert im.size == (640, 480)
