"""The body as a floating base: pose, rates and the Newton-Euler terms of a walking robot (MODEL.md §1, §6).

The body's pose in the world is ``[x, y, z, roll, pitch, yaw]``: the body origin's position [m] and the
fixed-axis x-y-z angles [rad] with ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (world <- body,
:func:`~crabster_plan.model.robot.rpy_matrix`). Its angular velocity is ``omega = E(rpy) rpy_rate`` (world
frame) and its angular acceleration ``E rpy_acc + dE/dt rpy_rate``.

The body's own momentum balance about its origin, body frame::

    m (a_o + alpha x c + omega x (omega x c)) + M_A a_o               = F_body + sum_l W_l
    m c x (a_o + ...) + I_c alpha + omega x I_c omega                  = M_body + sum_l M_l

with ``a_o`` the body origin's acceleration, ``c`` its centre of mass, ``M_A`` its translational added mass
(``body.added_mass``, body axes), ``I_c`` its rotational inertia about the centre of mass (a uniform box of
``body.mass`` and ``body.size``: the robot file gives no inertia tensor; the box's rotational added mass is
not modelled), ``F_body, M_body`` its drag, weight and buoyancy and ``W_l`` the wrench each leg exerts on it:
the leg's external loads (fluid, weight, the seabed's force on the foot) less the rate of its momentum, from
the leg's Newton-Euler pass on the moving base
(:attr:`~crabster_plan.model.leg_model.LegModel.moving_base_dynamics`). Stated simplifications: the flow each
strip sees is the current relative to the body's translation (the body's rotation rate is not added to it), and
the relative-flow added-mass loads of the legs (Munk, gyroscopic) enter their joint torques but not the body's
balance.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from crabster_plan.model.body import BodyModel
from crabster_plan.model.leg_model import LegModel
from crabster_plan.model.robot import Body, Robot


def rotation(rpy):
    """``Rz(yaw) Ry(pitch) Rx(roll)`` of a CasADi 3-vector [rad] (world <- body)."""
    r, p, y = rpy[0], rpy[1], rpy[2]
    cr, sr, cp, sp, cy, sy = ca.cos(r), ca.sin(r), ca.cos(p), ca.sin(p), ca.cos(y), ca.sin(y)
    return ca.vertcat(ca.horzcat(cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
                      ca.horzcat(sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
                      ca.horzcat(-sp, cp * sr, cp * cr))


def rate_matrix(rpy):
    """``E`` with ``omega_world = E rpy_rate`` for fixed-axis x-y-z angles: the yaw axis z, the pitch axis
    ``Rz e_y``, the roll axis ``Rz Ry e_x``."""
    p, y = rpy[1], rpy[2]
    return ca.horzcat(ca.vertcat(ca.cos(y) * ca.cos(p), ca.sin(y) * ca.cos(p), -ca.sin(p)),
                      ca.vertcat(-ca.sin(y), ca.cos(y), 0), ca.vertcat(0, 0, 1))


def _angular_rates() -> ca.Function:
    """``(rpy, rpy_rate, rpy_acc) -> omega, alpha`` [rad/s, rad/s^2; world]: ``omega = E rpy_rate``, ``alpha =
    E rpy_acc + dE/dt rpy_rate`` (differentiated on symbols, so that it applies to any expression)."""
    r, dr, ddr = ca.SX.sym("rpy", 3), ca.SX.sym("rpy_rate", 3), ca.SX.sym("rpy_acc", 3)
    E = rate_matrix(r)
    omega = ca.mtimes(E, dr)
    alpha = ca.mtimes(E, ddr) + ca.jtimes(omega, r, dr)
    return ca.Function("angular_rates", [r, dr, ddr], [omega, alpha])


def body_motion(pose, rate, acc) -> dict:
    """The body's motion from its pose (6), rates (6) and accelerations (6): ``R``, and in the body frame the
    origin's velocity ``v`` [m/s] and acceleration ``a`` [m/s^2], ``omega`` [rad/s], ``alpha`` [rad/s^2]."""
    rpy, drpy, ddrpy = pose[3:6], rate[3:6], acc[3:6]
    R = rotation(rpy)
    omega_w, alpha_w = _angular_rates()(rpy, drpy, ddrpy)
    return {"R": R, "v": ca.mtimes(R.T, rate[0:3]), "a": ca.mtimes(R.T, acc[0:3]),
            "omega": ca.mtimes(R.T, omega_w), "alpha": ca.mtimes(R.T, alpha_w)}


def point_accelerations(c, dc, ddc, motion: dict):
    """Acceleration [m/s^2, body frame] of a point at ``c`` (relative velocity ``dc``, acceleration ``ddc``)
    of the moving body frame."""
    w, al = motion["omega"], motion["alpha"]
    return motion["a"] + ca.cross(al, c) + ca.cross(w, ca.cross(w, c)) + 2 * ca.cross(w, dc) + ddc


def box_inertia(body: Body) -> np.ndarray:
    """[kg m^2] the body's rotational inertia about its centre of mass: a uniform box of ``mass`` and
    ``size``."""
    a, b, c = body.size
    return body.mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])


def body_momentum_rate(body: Body, motion: dict):
    """``(F, M)`` [N, N m; body frame, about the body origin]: the body's own mass at its centre of mass, its
    translational added mass and its rotational inertia about its centre of mass
    (:func:`box_inertia`)."""
    c = ca.DM(body.com)
    a_c = point_accelerations(c, ca.DM.zeros(3), ca.DM.zeros(3), motion)
    I = ca.DM(box_inertia(body))
    w = motion["omega"]
    F = body.mass * a_c + ca.mtimes(ca.DM(np.diag(body.added_mass)), motion["a"])
    M = body.mass * ca.cross(c, a_c) + ca.mtimes(I, motion["alpha"]) + ca.cross(w, ca.mtimes(I, w))
    return F, M


def weight_in_water(robot: Robot, gravity) -> np.ndarray:
    """[N] gravity + buoyancy of the body and all the robot's legs, in the frame of ``gravity`` [m/s^2] (the
    legs' net force does not depend on their posture)."""
    F = np.asarray(BodyModel(robot).weight(gravity)[0]).ravel()
    for leg in robot.legs:
        F = F + np.asarray(LegModel(robot, leg).weight_wrench(np.zeros(leg.dof), gravity)[0]).ravel()
    return F
