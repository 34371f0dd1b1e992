"""A gait's frames for the animation and the posture strip: the problem-free description of
:mod:`crabster_plan.io.frames` filled from a :class:`~crabster_plan.gait.evaluation.GaitEvaluation` with the legs'
models, so that :func:`crabster_plan.io.animation.write_animation` draws one cycle of the gait unchanged and
``postures.png`` (:func:`crabster_plan.gait.plots.postures_figure`) draws the same sticks.

The geometry is computed here, with the model, and not in the figures (which never call the model).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from crabster_plan.gait.evaluation import GaitEvaluation
from crabster_plan.io.frames import PLACEHOLDER_BODY, Frames
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.robot import Robot, rpy_matrix
from crabster_plan.motion.frames import leg_frames

POSTURE_INSTANTS = 8
"""Instants of the cycle in ``postures.png``."""


def body_rotations(pose: np.ndarray) -> np.ndarray:
    """(K, 3, 3) world <- body, ``R = Rz(yaw) Ry(pitch) Rx(roll)`` of the poses ``pose`` (6, K) [m, rad]
    (:func:`~crabster_plan.model.robot.rpy_matrix`, the convention of :class:`GaitEvaluation`)."""
    P = np.asarray(pose, float)
    return np.array([rpy_matrix(*P[3:6, k]) for k in range(P.shape[1])]).reshape(P.shape[1], 3, 3)


def sample_indices(ev: GaitEvaluation, frames: int | None = None) -> np.ndarray:
    """Indices of the samples of ``ev`` shown as frames: ``frames`` instants evenly spaced over ``[0, T)`` (each
    the nearest sample; never the same one twice), or with None every sample but the last. The last sample
    (``t = T``) is the next cycle's first posture, so a looping animation of ``[0, T)`` shows no frame twice."""
    K = ev.t.size
    if frames is None:
        return np.arange(max(K - 1, 1))
    if frames < 1:
        raise ValueError(f"frames must be at least 1, got {frames}")
    want = np.arange(frames) * ev.period / frames
    idx = np.unique(np.abs(ev.t[None, :] - want[:, None]).argmin(axis=1))
    return idx[idx < K - 1] if K > 1 and idx.size > 1 else idx


def _models(legs: Mapping[str, LegModel] | Sequence[LegModel], ev: GaitEvaluation) -> list[LegModel]:
    """The legs' models in ``ev.legs`` order: a mapping by leg name, or a sequence (keyed by each model's leg)."""
    by_name = dict(legs) if isinstance(legs, Mapping) else {m.leg.name: m for m in legs}
    missing = [nm for nm in ev.legs if nm not in by_name]
    if missing:
        raise ValueError(f"no leg model for {', '.join(missing)}; the models are of {', '.join(by_name)}")
    return [by_name[nm] for nm in ev.legs]


def gait_frames(robot: Robot, legs: Mapping[str, LegModel] | Sequence[LegModel], ev: GaitEvaluation,
                frames: int | None = None, title: str | None = None) -> Frames:
    """The gait ``ev`` as :class:`~crabster_plan.io.frames.Frames` at the samples :func:`sample_indices` picks
    (``frames`` instants of the cycle, None: every sample of ``[0, T)``).

    - body: position ``ev.pose[0:3]`` [m, world], attitude ``R = Rz(yaw) Ry(pitch) Rx(roll)``, velocity
      ``ev.pose_rate[0:3]`` [m/s, world]; its box from the robot's ``body:`` block (a marker without one);
    - each leg (``legs``: its :class:`LegModel`, by name or in any order): its stick from the model at ``ev.q``
      (:func:`~crabster_plan.motion.frames.leg_frames`, body frame, so that ``position + R chain[-1]`` is the foot
      ``ev.feet``) and its net hydrodynamic force ``force_body`` of ``fluid_torque(q, qd, flow, eps = 0)`` [N, body
      frame] in the flow the leg sees, ``flow = R^T (current - v_body)`` [m/s, body frame]. The current is
      ``ev.current`` taken as uniform (the models' own water column, if any, reads it as the flow at the
      profile's reference height), and the body's rotation rate is left out of the flow (the legs' hydrodynamic
      arrows are a picture of the loads; the evaluation's numbers are in ``ev``);
    - the seabed: the plane ``z = 0`` with the upward normal ``+z`` (world).
    """
    models = _models(legs, ev)
    idx = sample_indices(ev, frames)
    pose = np.asarray(ev.pose, float)[:, idx]
    R = body_rotations(pose)
    v = np.asarray(ev.pose_rate, float)[0:3, idx].T  # (M, 3) [m/s, world]
    current = np.asarray(ev.current, float).reshape(3)
    flow = np.einsum("kji,kj->ik", R, current[None, :] - v)  # R^T (current - v), (3, M) [m/s, body]
    leg_list = []
    for nm, model in zip(ev.legs, models, strict=True):
        q = np.asarray(ev.q[nm], float)[:, idx]
        qd = np.asarray(ev.qd[nm], float)[:, idx]
        force = model.batched("fluid_torque")(q, qd, flow, 0.0)[4]
        leg_list.append(leg_frames(model, q, force, nm))
    body = robot.body
    d = np.asarray(ev.direction, float).reshape(3)
    still = "still water" if not np.any(current) else \
        f"current ({', '.join(f'{c:.3g}' for c in current)}) m/s"
    subtitle = (f"gait of {len(ev.legs)} legs, period {ev.period:.3g} s, {ev.speed:.3g} m/s along "
                f"({', '.join(f'{c:.3g}' for c in d)}), {still}")
    return Frames(title=title if title is not None else f"{robot.name}: walking gait", subtitle=subtitle,
                  t=np.asarray(ev.t, float)[idx], duration=float(ev.period), legs=tuple(leg_list),
                  body_position=pose[0:3].T.copy(), body_rotation=R, body_velocity=v,
                  body_size=tuple(body.size) if body is not None else PLACEHOLDER_BODY,
                  body_given=body is not None, current=current,
                  seabed=(np.zeros(3), np.array([0.0, 0.0, 1.0])))


def posture_frames(robot: Robot, legs: Mapping[str, LegModel] | Sequence[LegModel], ev: GaitEvaluation,
                   count: int = POSTURE_INSTANTS, title: str | None = None) -> Frames:
    """The sticks ``postures.png`` draws: :func:`gait_frames` at ``count`` instants of the cycle."""
    return gait_frames(robot, legs, ev, frames=count, title=title)
