"""The frames of an animation: what is drawn at each instant, computed by a task and drawn by
:mod:`crabster_plan.io.animation`.

A description of frames knows no problem kind: a solve, a stroke (and later a gait) each turn their output into
one :class:`Frames` with the model, and the drawing only draws it. Per frame ``k`` (times ``t[k]``):

- per leg (:class:`LegFrames`) its stick in the **body frame** [m]: the chain of frame origins from the base to
  the foot and the straight segments' end points, and the leg's net hydrodynamic force [N, body frame] with the
  point it is drawn from;
- the body's pose: position [m, world] and attitude ``R`` (world <- body), so that a leg point ``p`` [body] sits
  at ``position + R p`` [world]; the body's velocity [m/s, world];
- once for the animation: the body's box size [m] (centred on the body origin, along the body axes), the
  current [m/s, world], the seabed plane (a point and the upward unit normal, world) or none.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ANIMATION_FILES = ("animation.gif", "animation.mp4")
"""The animation an output folder may hold beside its run's files (``crabster-plan animate DIR -o
DIR/animation.gif``): the commands that write the folder own these names, so a folder with one stays theirs (a new
run replaces the folder and drops the animation of the old one)."""

PLACEHOLDER_BODY = (0.2, 0.2, 0.2)
"""[m] the box drawn at the body origin of a robot without a ``body:`` block (a marker, not a body)."""


@dataclass(frozen=True)
class LegFrames:
    """One leg over ``K`` frames: ``chain`` (K, n+1, 3) frame origins base..foot [m, body frame]; ``segments``
    (K, S, 2, 3) start and end of each segment [m, body frame]; ``force`` (K, 3) the leg's net hydrodynamic
    force [N, body frame]; ``force_point`` (K, 3) where its arrow starts [m, body frame]."""

    name: str
    chain: np.ndarray
    segments: np.ndarray
    force: np.ndarray
    force_point: np.ndarray

    def __post_init__(self) -> None:
        K = self.chain.shape[0]
        if self.chain.ndim != 3 or self.chain.shape[2] != 3:
            raise ValueError(f"leg {self.name}: chain must be (K, n+1, 3), got {self.chain.shape}")
        if self.segments.ndim != 4 or self.segments.shape[0] != K or self.segments.shape[2:] != (2, 3):
            raise ValueError(f"leg {self.name}: segments must be (K, S, 2, 3), got {self.segments.shape}")
        for nm in ("force", "force_point"):
            if getattr(self, nm).shape != (K, 3):
                raise ValueError(f"leg {self.name}: {nm} must be (K, 3), got {getattr(self, nm).shape}")


@dataclass(frozen=True)
class Frames:
    """``K`` frames of a robot (see the module docstring). ``t`` (K,) [s]; ``duration`` [s] the horizon or the
    period shown in the time stamp; ``body_position`` (K, 3) [m, world]; ``body_rotation`` (K, 3, 3) world <-
    body; ``body_velocity`` (K, 3) [m/s, world]; ``body_size`` (3,) [m]; ``body_given`` False when the robot has
    no body block (the box is then only a marker of the body origin); ``current`` (3,) [m/s, world];
    ``seabed`` (point, upward unit normal) [m, world] or None; ``title`` and ``subtitle`` label the figure."""

    title: str
    subtitle: str
    t: np.ndarray
    duration: float
    legs: tuple[LegFrames, ...]
    body_position: np.ndarray
    body_rotation: np.ndarray
    body_velocity: np.ndarray
    body_size: tuple[float, float, float]
    body_given: bool
    current: np.ndarray
    seabed: tuple[np.ndarray, np.ndarray] | None

    def __post_init__(self) -> None:
        K = self.t.shape[0]
        shapes = {"body_position": (K, 3), "body_rotation": (K, 3, 3), "body_velocity": (K, 3), "current": (3,)}
        for nm, want in shapes.items():
            if getattr(self, nm).shape != want:
                raise ValueError(f"{nm} must be {want}, got {getattr(self, nm).shape}")
        for leg in self.legs:
            if leg.chain.shape[0] != K:
                raise ValueError(f"leg {leg.name}: {leg.chain.shape[0]} frames, expected {K}")

    @property
    def count(self) -> int:
        return int(self.t.shape[0])

    def to_world(self, points: np.ndarray) -> np.ndarray:
        """Body-frame points (K, ..., 3) [m] in the world frame: ``position + R p`` frame by frame."""
        P = np.asarray(points, float)
        return np.einsum("kij,k...j->k...i", self.body_rotation, P) + \
            self.body_position.reshape((P.shape[0],) + (1,) * (P.ndim - 2) + (3,))

    def vectors_to_world(self, vectors: np.ndarray) -> np.ndarray:
        """Body-frame vectors (K, ..., 3) in the world frame: ``R v`` frame by frame."""
        return np.einsum("kij,k...j->k...i", self.body_rotation, np.asarray(vectors, float))
