"""The robot body's own loads: quadratic drag in the relative flow, gravity and buoyancy (MODEL.md §1, §6, §10).

The legs' loads come from their strip-theory models (:class:`~crabster_plan.model.leg_model.LegModel`); the
body is a bluff box, for which strip theory does not apply. Its hydrodynamic force is the axis-by-axis
quadratic drag of marine-vehicle models (Fossen's diagonal damping), smoothed like the legs' so that IPOPT
can differentiate it::

    F_i = 1/2 rho C_i A_i sqrt(w_i^2 + eps^2) w_i        i = x, y, z (body axes)

with ``w`` the water velocity relative to the body [m/s] (body frame), ``A_i`` the box's projected area
normal to axis i and ``eps`` [m/s] the smoothing (0 = exact ``|w_i| w_i``). The force acts at the centre
of pressure; moments are about the body origin.

=========  ================================================================================
symbol     meaning
=========  ================================================================================
``w``      water velocity relative to the body, body frame [m/s] (current minus body velocity)
``C_i``    drag coefficient on ``A_i`` (``Body.drag_coefficients``)
``g``      gravity in the body frame [m/s^2]
=========  ================================================================================
"""

from __future__ import annotations

import math
from functools import cached_property

import casadi as ca
import numpy as np

from crabster_plan.io.errors import InputError
from crabster_plan.model.robot import Body, Robot


class BodyModel:
    """CasADi functions of the body of ``robot`` (which must have a ``body:`` block).

    ``hydro(flow[3], eps) -> force[3], moment[3]`` [N, N m] and ``weight(gravity[3]) -> force[3], moment[3]``
    (gravity at the centre of mass plus buoyancy ``-rho V g`` at the centre of buoyancy), body frame, moments
    about the body origin.
    """

    def __init__(self, robot: Robot, density: float | None = None) -> None:
        if robot.body is None:
            raise InputError(robot.file, "body", "a body block (mass_kg, size_m, drag_coefficients, ...) for "
                             "whole-robot loads")
        self.robot = robot
        self.body: Body = robot.body
        self.rho = robot.fluid.density if density is None else density

    @cached_property
    def hydro(self) -> ca.Function:
        w, eps = ca.SX.sym("flow", 3), ca.SX.sym("eps")
        k = 0.5 * self.rho * np.asarray(self.body.drag_coefficients) * np.asarray(self.body.areas)
        F = ca.vertcat(*[k[i] * ca.sqrt(w[i] ** 2 + eps ** 2) * w[i] for i in range(3)])
        M = ca.cross(ca.DM(self.body.centre_of_pressure), F)
        return ca.Function(f"body_hydro_{_tag(self.robot)}", [w, eps], [F, M], ["flow", "eps"],
                           ["force", "moment"])

    @cached_property
    def weight(self) -> ca.Function:
        g = ca.SX.sym("gravity", 3)
        Fg = self.body.mass * g
        Fb = -self.rho * self.body.volume * g
        M = ca.cross(ca.DM(self.body.com), Fg) + ca.cross(ca.DM(self.body.cob), Fb)
        return ca.Function(f"body_weight_{_tag(self.robot)}", [g], [Fg + Fb, M], ["gravity"],
                           ["force", "moment"])

    @property
    def surge_mass(self) -> float:
        """Rigid plus added mass of the body alone along body x [kg]."""
        return self.body.mass + self.body.added_mass[0]


def _tag(robot: Robot) -> str:
    return "".join(c if c.isalnum() else "_" for c in robot.name)


# ---- keeping the legs out of the body -------------------------------------------------------------------------
GAP_POWER = 16  # exponent of the smooth box norm: its corner overshoot 3^(1/16) = 1.071 is covered exactly


def body_gap(points, body: Body, margin: float):
    """Smooth clearance of points (3 x m, body frame [m]) from the body's box grown by ``margin`` [m]:
    ``log(|| (p - c) / h ||_k / 3^(1/k))`` per point, ``k`` = :data:`GAP_POWER`, ``h`` the grown half sizes,
    ``c`` the box centre (the body origin). ``>= 0`` guarantees that the point is outside the grown box, because
    ``||x||_k <= 3^(1/k) ||x||_inf``; the logarithm keeps the row's scale near 1 whatever k is. Works on numbers
    and on CasADi expressions (one value per point, as a column)."""
    h = 0.5 * np.asarray(body.size, float) + margin
    k = GAP_POWER
    if isinstance(points, (ca.SX, ca.MX, ca.DM)):
        P = points
        s = sum((P[i, :] / h[i]) ** k for i in range(3))
        return (ca.log(s) / k - math.log(3.0) / k).T
    P = np.asarray(points, float)
    s = sum((P[i] / h[i]) ** k for i in range(3))
    return np.log(s) / k - math.log(3.0) / k


def box_depth(points, body: Body, margin: float = 0.0) -> np.ndarray:
    """How deep each point (3 x m, body frame) lies inside the body's box grown by ``margin`` [m]: ``min_i (h_i -
    |p_i|)``, positive inside, the exact (non-smooth) test that :func:`body_gap` is conservative for."""
    h = (0.5 * np.asarray(body.size, float) + margin).reshape(3, 1)
    return np.min(h - np.abs(np.asarray(points, float)), axis=0)


def body_point_indices(leg) -> list[int]:
    """Columns of :func:`~crabster_plan.model.points.leg_points_body` ``(..., "all")`` that must keep out of the
    body: every frame origin and segment end from the second link on (the first link, the coxa, is mounted on
    the body)."""
    n = leg.dof
    idx = list(range(1, n))  # frame origins 2..n (column 0 is frame 1, the coxa's end)
    col = n
    for j, joint in enumerate(leg.joints, start=1):
        for _seg in joint.segments:
            if j >= 2:
                idx += [col, col + 1]
            col += 2
    return idx
