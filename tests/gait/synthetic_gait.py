"""A synthetic but physically meaningful gait of the CR6000 for the figure and frame tests: no NLP, no baseline
(the package's baseline is the lead's; this is a test fixture only).

The CR6000 (``problems/robots/cr6000.yaml``) walks a tripod (:func:`crabster_plan.gait.schedule.pattern_phases`)
at ``speed`` along world x with its body origin 1.0 m above the seabed, rocking a little (roll, pitch, yaw of a
degree or two, heave of a centimetre, so that every rotation in the frames is exercised). Each foot stands on the
seabed (z = 0) 1.05 m out from its hip along the hip's outward axis, half a stance travel ahead of it at touchdown
and as much behind at lift-off; in swing it follows a cycloid of 0.15 m height to the next foothold. Every posture
is the foot IK (:func:`crabster_plan.model.points.solve_foot_ik`) of the foot's place in the body frame; ``qd``,
``qdd`` are periodic central differences of it. Loads from the model: the weight in water, the body's and the
legs' hydrodynamics in the flow ``R^T (current - v_body)``; the seabed's reaction ``-(weight + hydro)`` split
equally among the stance feet (so the force part of the body's residual is zero by construction and its moment
part is what the equal split leaves; the body's inertia is left out). Torques: the legs' inverse dynamics minus
``J^T R^T f`` of a stance foot; electrical power from the actuators (:mod:`crabster_plan.model.actuators`).

The world feet ``ev.feet`` are the forward kinematics of the postures placed with a rotation built by SciPy
(``Rotation.from_euler("ZYX", [yaw, pitch, roll])``), independent of the package's ``rpy_matrix``.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import casadi as ca
import numpy as np
from scipy.spatial.transform import Rotation

from crabster_plan import LegModel, load_robot
from crabster_plan.gait.evaluation import GaitEvaluation
from crabster_plan.gait.schedule import pattern_phases, stance_table
from crabster_plan.model.actuators import electrical_power, envelope_ratio
from crabster_plan.model.body import BodyModel
from crabster_plan.model.constants import G0
from crabster_plan.model.points import foot_position, leg_points_body, solve_foot_ik
from crabster_plan.posture.stance import convex_hull, polygon_margin

ROOT = Path(__file__).resolve().parents[2]
CR6000 = ROOT / "problems" / "robots" / "cr6000.yaml"
HEIGHT, REACH, SWING_HEIGHT, MU = 1.0, 1.05, 0.15, 0.5


def rotations(pose: np.ndarray) -> np.ndarray:
    """(K, 3, 3) world <- body by SciPy: intrinsic z-y'-x'' (yaw, pitch, roll) = Rz Ry Rx."""
    return Rotation.from_euler("ZYX", np.asarray(pose)[[5, 4, 3]].T).as_matrix()


def body_motion(t: np.ndarray, period: float, speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pose, rate and acceleration (6, K) of the rocking body (analytic derivatives)."""
    w = 2 * np.pi / period
    # (amplitude, angular frequency multiple, phase) per coordinate; x advances at the mean speed
    terms = {1: (0.02, 1, 0.0), 2: (0.01, 2, np.pi / 2), 3: (np.radians(2.0), 1, 0.0),
             4: (np.radians(1.5), 2, 0.3), 5: (np.radians(1.0), 1, 1.0)}
    pose, rate, acc = np.zeros((6, t.size)), np.zeros((6, t.size)), np.zeros((6, t.size))
    pose[0], rate[0] = speed * t, speed
    pose[2] = HEIGHT
    for i, (a, m, ph) in terms.items():
        pose[i] += a * np.sin(m * w * t + ph)
        rate[i] = a * m * w * np.cos(m * w * t + ph)
        acc[i] = -a * (m * w) ** 2 * np.sin(m * w * t + ph)
    return pose, rate, acc


def foot_paths(robot, phases, t: np.ndarray, period: float, speed: float) -> np.ndarray:
    """(3, L, K) [m, world] each foot's place: fixed on the seabed in stance, a cycloid in swing."""
    L, stride = len(robot.legs), speed * period
    out = np.zeros((3, L, t.size))
    for i, (leg, ph) in enumerate(zip(robot.legs, phases, strict=True)):
        axis = np.array(leg.base_rotation)[:, 0]
        axis = axis - axis[2] * np.array([0.0, 0.0, 1.0])
        nominal = np.array(leg.base_xyz)[:2] + REACH * axis[:2] / np.linalg.norm(axis)
        travel = speed * ph.duty * period  # the foot's travel relative to the body in one stance
        u = np.mod(t / period - ph.phase + 1e-12, 1.0) - 1e-12
        stance = u <= ph.duty + 1e-12
        t_touch = t - u * period
        x_stance = speed * t_touch + nominal[0] + travel / 2
        w = np.clip((u - ph.duty) / (1.0 - ph.duty), 0.0, 1.0)
        x_lift = speed * (t - (u - ph.duty) * period) + nominal[0] - travel / 2
        x_swing = x_lift + stride * (w - np.sin(2 * np.pi * w) / (2 * np.pi))
        out[0, i] = np.where(stance, x_stance, x_swing)
        out[1, i] = nominal[1]
        out[2, i] = np.where(stance, 0.0, SWING_HEIGHT * (1 - np.cos(2 * np.pi * w)) / 2)
    return out


def periodic_rate(x: np.ndarray, h: float) -> np.ndarray:
    """Central differences of periodic samples ``x`` (n, K) with ``x[:, -1]`` the cycle's end (= start)."""
    u = x[:, :-1]
    d = (np.roll(u, -1, axis=1) - np.roll(u, 1, axis=1)) / (2 * h)
    return np.hstack([d, d[:, :1]])


@lru_cache(maxsize=4)
def synthetic_gait(intervals: int = 40, period: float = 4.0, speed: float = 0.1,
                   current: tuple[float, float, float] = (0.0, 0.0, 0.0)):
    """``(robot, models, ev)``: the CR6000, its legs' models (robot order) and the gait (module docstring)."""
    robot = load_robot(CR6000)
    models = [LegModel(robot, leg) for leg in robot.legs]
    names = tuple(leg.name for leg in robot.legs)
    phases = pattern_phases("tripod", [tuple(leg.base_xyz[:2]) for leg in robot.legs])
    K = intervals + 1
    t = np.linspace(0.0, period, K)
    h = period / intervals
    stance = stance_table(phases, t / period)
    pose, rate, acc = body_motion(t, period, speed)
    R = rotations(pose)
    targets = foot_paths(robot, phases, t, period, speed)
    body_targets = np.einsum("kji,jlk->ilk", R, targets - pose[0:3, None, :])  # R^T (p - position)

    q, qd, qdd, feet = {}, {}, {}, np.zeros((3, len(names), K))
    for i, (nm, m) in enumerate(zip(names, models, strict=True)):
        lower, upper = m.leg.position_limits()
        cols, ref = [], np.zeros(m.n)
        for k in range(K - 1):
            sol = solve_foot_ik(m, body_targets[:, i, k], ref, lower, upper)
            assert sol.q is not None, f"{nm} at t = {t[k]}: {sol.message}"
            cols.append(sol.q)
            ref = sol.q
        Q = np.column_stack(cols + [cols[0]])
        q[nm], qd[nm] = Q, periodic_rate(Q, h)
        qdd[nm] = periodic_rate(qd[nm], h)
        fb = foot_position(m).map(K)(Q)
        feet[:, i, :] = pose[0:3] + np.einsum("kij,jk->ik", R, np.asarray(fb))

    cur = np.asarray(current, float)
    flow = np.einsum("kji,jk->ik", R, cur[:, None] - rate[0:3])  # (3, K) body frame
    g = np.einsum("kji,j->ik", R, np.array([0.0, 0.0, -G0]))
    body = BodyModel(robot)
    Fb, Mb = (np.asarray(v) for v in body.hydro.map(K)(flow, 0.0))
    Wb, Wm = (np.asarray(v) for v in body.weight.map(K)(g))
    F_h, M_h, F_w, M_w = Fb.copy(), Mb.copy(), Wb.copy(), Wm.copy()
    drag_leg = np.zeros(K)
    fluid = {}
    for nm, m in zip(names, models, strict=True):
        out = m.batched("fluid_torque")(q[nm], qd[nm], flow, 0.0)
        fluid[nm] = out
        F_h, M_h = F_h + out[4], M_h + out[5]
        drag_leg += np.sum(out[3] * qd[nm], axis=0)
        fw, mw = (np.asarray(v) for v in m.weight_wrench.map(K)(q[nm], g))
        F_w, M_w = F_w + fw, M_w + mw
    to_world = lambda v: np.einsum("kij,jk->ik", R, v)  # noqa: E731
    F_h, M_h, F_w, M_w = map(to_world, (F_h, M_h, F_w, M_w))
    reaction = -(F_h + F_w)
    count = stance.sum(axis=0)
    forces = np.where(stance[None], reaction[:, None, :] / count[None, None, :], 0.0)
    lever = feet - pose[0:3, None, :]
    residual = np.vstack([F_h + F_w + forces.sum(axis=1), M_h + M_w + np.cross(lever, forces, axis=0).sum(axis=1)])

    tau, ratio, env, power, clearance = {}, {}, {}, {}, np.zeros((len(names), K))
    for i, (nm, m) in enumerate(zip(names, models, strict=True)):
        qs = ca.SX.sym("q", m.n)
        foot = leg_points_body(m, qs, "foot")[:, 0]
        J = ca.Function("J", [qs], [ca.jacobian(foot, qs)]).map(K)(q[nm])
        J = np.asarray(J).reshape(3, K, m.n).transpose(1, 0, 2)  # (K, 3, n)
        f_body = np.einsum("kji,jk->ik", R, forces[:, i, :])
        tid = m.batched("inverse_dynamics")(q[nm], qd[nm], qdd[nm], flow, g, 0.0)[0]
        tau[nm] = tid - np.einsum("kji,jk->ik", J, f_body)
        limit = np.array([j.torque_limit if j.torque_limit is not None else np.inf for j in m.leg.joints])
        ratio[nm] = np.abs(tau[nm]) / limit[:, None]
        env[nm] = np.nan_to_num(envelope_ratio(m.leg, tau[nm], qd[nm]), nan=0.0)
        power[nm] = np.asarray(electrical_power(m.leg, tau[nm], qd[nm]), float)
        pts = np.asarray(ca.Function("P", [qs], [leg_points_body(m, qs, "all")]).map(K)(q[nm]))
        pts = pts.reshape(3, K, -1)
        world = pose[0:3, :, None] + np.einsum("kij,jkm->ikm", R, pts)
        at_foot = np.linalg.norm(world - feet[:, i, :, None], axis=0) < 1e-6
        z = np.where(at_foot & stance[i][:, None], np.inf, world[2])
        clearance[i] = z.min(axis=1)

    fz = forces[2]
    usage = np.where(stance, np.linalg.norm(forces[0:2], axis=0) / (MU * np.where(stance, fz, 1.0)), 0.0)
    margin = np.zeros(K)
    for k in range(K):
        on = stance[:, k]
        cop = (feet[0:2, on, k] * fz[on, k]).sum(axis=1) / fz[on, k].sum()
        margin[k] = polygon_margin(convex_hull(feet[0:2, on, k]), cop)
    electrical = sum(power.values())
    drag = drag_leg - np.einsum("ik,ik->k", F_h, rate[0:3])
    ev = GaitEvaluation(t=t, period=period, stride=speed * period, direction=np.array([1.0, 0.0, 0.0]), legs=names,
                        pose=pose, pose_rate=rate, pose_acc=acc, q=q, qd=qd, qdd=qdd, tau=tau, torque_ratio=ratio,
                        envelope_ratio=env, power=power, feet=feet, forces=forces, stance=stance,
                        friction_usage=usage, normal_force=np.where(stance, fz, 0.0), tipover_margin=margin,
                        clearance=clearance, foot_height=feet[2].copy(), body_residual=residual,
                        electrical_power=electrical, drag_power=drag, current=cur)
    return robot, models, ev
