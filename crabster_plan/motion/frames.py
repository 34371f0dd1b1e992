"""A leg's frames for an animation (:class:`~crabster_plan.io.frames.LegFrames`) from the model: its stick by
:func:`~crabster_plan.model.points.leg_points_body` and the net hydrodynamic force a task computed with the
model, drawn from the middle of the leg.

The arrow's point is the length-weighted centroid of the leg's segments (their mid-points weighted by their
lengths) [m, body frame]: the leg's wrench has no single point of application (a couple remains about any
point), and the central axis of the wrench runs far from the leg when the forces on its links nearly cancel,
so the middle of the leg is where the arrow is read best.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from crabster_plan.io.frames import PLACEHOLDER_BODY, LegFrames
from crabster_plan.model.environment import Environment
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.points import leg_points_body
from crabster_plan.model.robot import Robot


def leg_stick(model: LegModel, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The leg's frame origins (K, n+1, 3) and segment end points (K, S, 2, 3) [m, body frame] at the K postures
    ``q`` (n x K) [rad|m], from :func:`leg_points_body` (``"frames"`` and ``"all"``)."""
    qs = ca.SX.sym("q", model.n)
    f = ca.Function("stick", [qs], [leg_points_body(model, qs, "frames"), leg_points_body(model, qs, "all")])
    q = np.atleast_2d(np.asarray(q, float))
    K = q.shape[1]
    frames, every = f.map(K)(q)
    n1 = model.n + 1
    chain = np.asarray(frames).reshape(3, K, n1).transpose(1, 2, 0)
    allp = np.asarray(every).reshape(3, K, -1).transpose(1, 2, 0)
    # "all": the frame origins after the base, then each segment's start and end
    segs = allp[:, model.n:, :]
    return chain, segs.reshape(K, -1, 2, 3)


def leg_middle(chain: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """(K, 3) [m]: the length-weighted centroid of the segments (module docstring); the mean of the frame
    origins for a leg without segments."""
    mid = segments.mean(axis=2)
    w = np.linalg.norm(segments[:, :, 1] - segments[:, :, 0], axis=-1)
    total = w.sum(axis=1)
    out = chain.mean(axis=1)
    ok = total > 0
    out[ok] = np.einsum("ks,ksi->ki", w[ok], mid[ok]) / total[ok, None]
    return out


def leg_frames(model: LegModel, q: np.ndarray, force: np.ndarray, name: str | None = None) -> LegFrames:
    """:class:`LegFrames` of ``model``'s leg at postures ``q`` (n x K) with its net hydrodynamic force ``force``
    (3 x K) [N, body frame], as the task evaluated it with the model (``force_body`` of ``fluid_torque``)."""
    chain, segs = leg_stick(model, q)
    return LegFrames(name or model.leg.name, chain, segs, np.asarray(force, float).T.copy(), leg_middle(chain, segs))


def scene(robot: Robot, environment: Environment, seabed_z: float | None) -> dict:
    """The parts of :class:`~crabster_plan.io.frames.Frames` a problem fixes for the whole animation: the body's
    box (``body.size``, or :data:`~crabster_plan.io.frames.PLACEHOLDER_BODY` without a body block), the current
    [m/s, world] and the seabed plane ``z = seabed_z`` of the body frame placed in the world by the body's
    attitude at the world origin (point, upward normal)."""
    R = np.asarray(environment.rotation, float)
    body = robot.body
    seabed = None if seabed_z is None else (R @ np.array([0.0, 0.0, seabed_z]), R[:, 2].copy())
    return {"body_size": tuple(body.size) if body is not None else PLACEHOLDER_BODY, "body_given": body is not None,
            "current": np.asarray(environment.current_world, float), "seabed": seabed}
