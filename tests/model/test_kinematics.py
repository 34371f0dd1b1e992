"""Kinematics of a DH leg (MODEL.md §1, §3; the paper's eq. (5)-(8)).

The package builds frames by ``forward_kinematics`` and point velocities by the geometric Jacobian
(``link_twists``: ``v_j + w_j x (R_j r)``). Here they are checked against constructions that share no code
with it:

- frames: a numpy product of the four elementary DH transforms ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``;
- point velocities: the paper's Lagrange-Euler matrices ``U_jk = T_0^{k-1} Q_k T_{k-1}^j`` (eq. (5)-(7)) in
  numpy, and, as a third method, the CasADi Jacobian of the symbolic point position;
- the wrench-to-torque map: virtual work, ``tau . qd = sum_j F_j . v_j + M_j . w_j`` for every ``qd``, with
  the link twists taken from the U_jk route.

The chains are random: twisted axes (alpha in {0, +-90 deg, random}), roll joints (a joint axis along the
previous link, alpha = +-90 deg with a = 0) and prismatic joints.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from crabster_plan.model.kinematics import forward_kinematics, link_twists, wrenches_to_torques
from crabster_plan.model.robot import Joint, Leg

# --------------------------------------------------------------------------------------------------------
# independent numpy kinematics
# --------------------------------------------------------------------------------------------------------

Q_REVOLUTE = np.array([[0.0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]])
Q_PRISMATIC = np.array([[0.0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0]])


def rot_z(t: float) -> np.ndarray:
    T = np.eye(4)
    T[:2, :2] = [[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]]
    return T


def rot_x(t: float) -> np.ndarray:
    T = np.eye(4)
    T[1:3, 1:3] = [[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]]
    return T


def trans(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def chain_np(leg: Leg, q) -> list[np.ndarray]:
    """``T_0^i`` for i = 0..n from the elementary transforms (standard DH, MODEL.md §1)."""
    T = [np.eye(4)]
    for i, j in enumerate(leg.joints):
        th = j.theta + (q[i] if j.type == "revolute" else 0.0)
        d = j.d + (q[i] if j.type == "prismatic" else 0.0)
        T.append(T[-1] @ rot_z(th) @ trans(z=d) @ trans(x=j.a) @ rot_x(j.alpha))
    return T


def u_matrix(leg: Leg, T: list[np.ndarray], j: int, k: int) -> np.ndarray:
    """The paper's ``U_jk = dT_0^j / dq_k = T_0^{k-1} Q_k T_{k-1}^j`` (eq. (5)-(7)); zero for k > j."""
    if k > j:
        return np.zeros((4, 4))
    Q = Q_REVOLUTE if leg.joints[k - 1].type == "revolute" else Q_PRISMATIC
    T_km1_j = np.linalg.solve(T[k - 1], T[j])
    return T[k - 1] @ Q @ T_km1_j


def point_velocity_u(leg: Leg, q, qd, j: int, r) -> np.ndarray:
    """Velocity of the point ``r`` fixed in link j (coordinates in frame j): ``sum_k U_jk qd_k r``."""
    T = chain_np(leg, q)
    rh = np.append(r, 1.0)
    return sum(u_matrix(leg, T, j, k) @ rh * qd[k - 1] for k in range(1, j + 1))[:3]


def angular_velocity_u(leg: Leg, q, qd, j: int) -> np.ndarray:
    """``w_j`` from ``skew(w_j) = dR_0^j/dt (R_0^j)^T`` with ``dR/dt`` from the U matrices."""
    T = chain_np(leg, q)
    Rdot = sum(u_matrix(leg, T, j, k)[:3, :3] * qd[k - 1] for k in range(1, j + 1))
    S = Rdot @ T[j][:3, :3].T
    assert np.allclose(S, -S.T, atol=1e-12)  # a rotation's rate is skew
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


# --------------------------------------------------------------------------------------------------------
# random chains
# --------------------------------------------------------------------------------------------------------

def random_chain(seed: int, n: int = 6) -> Leg:
    """A random DH chain with twisted axes, a roll joint and a prismatic joint."""
    rng = np.random.default_rng(seed)
    kinds = ["revolute"] * n
    kinds[int(rng.integers(1, n))] = "prismatic"
    roll = int(rng.integers(1, n - 1))  # joint roll+1 turns about the axis of link roll
    joints = []
    for i in range(n):
        alpha = [0.0, math.pi / 2, -math.pi / 2, rng.uniform(-math.pi, math.pi)][int(rng.integers(0, 4))]
        a = 0.0 if rng.random() < 0.25 else rng.uniform(0.05, 1.0)
        d = rng.uniform(-0.6, 0.6)
        if i == roll:
            alpha, a = (math.pi / 2 if rng.random() < 0.5 else -math.pi / 2), 0.0
        if i == roll + 1:
            d = rng.uniform(0.3, 0.9)  # the rolled link extends along the roll axis
        joints.append(Joint(name=f"j{i + 1}", type=kinds[i], theta=rng.uniform(-math.pi, math.pi), d=d, a=a,
                            alpha=alpha, segments=()))
    return Leg(name=f"chain{seed}", joints=tuple(joints))


SEEDS = (1, 2, 3, 4, 5)


class PackageKinematics:
    """The package's numbers for one chain, through CasADi functions of its kinematics code."""

    def __init__(self, leg: Leg) -> None:
        n = leg.dof
        q, qd = ca.SX.sym("q", n), ca.SX.sym("qd", n)
        r = ca.SX.sym("r", 3, n)  # one link-fixed point per link, in its frame
        F, M = ca.SX.sym("F", 3, n), ca.SX.sym("M", 3, n)
        fr = forward_kinematics(leg, q)
        v, w = link_twists(leg, fr, qd)
        vel = ca.horzcat(*[v[j] + ca.cross(w[j], ca.mtimes(fr.R[j], r[:, j - 1])) for j in range(1, n + 1)])
        pos = ca.horzcat(*[fr.o[j] + ca.mtimes(fr.R[j], r[:, j - 1]) for j in range(1, n + 1)])
        vel_jac = ca.reshape(ca.mtimes(ca.jacobian(ca.vec(pos), q), qd), 3, n)
        forces = [None] + [F[:, j] for j in range(n)]
        moments = [None] + [M[:, j] for j in range(n)]
        forces[0], moments[0] = ca.SX.zeros(3), ca.SX.zeros(3)
        tau = wrenches_to_torques(leg, fr, forces, moments)
        T = ca.horzcat(*[ca.vertcat(fr.R[i], fr.o[i].T) for i in range(n + 1)])  # 4 x 3(n+1)
        self.frames = ca.Function("frames", [q], [T])
        self.vel = ca.Function("vel", [q, qd, r], [vel, ca.horzcat(*w[1:]), vel_jac])
        self.tau = ca.Function("tau", [q, F, M], [tau])


@pytest.fixture(scope="module", params=SEEDS, ids=[f"chain{s}" for s in SEEDS])
def chain(request):
    leg = random_chain(request.param)
    return leg, PackageKinematics(leg), np.random.default_rng(100 + request.param)


def test_random_chains_have_the_intended_features():
    """The random chains exercise prismatic joints, roll joints and twisted axes (else the tests are weak)."""
    special = (0.0, math.pi / 2, -math.pi / 2)
    random_twists = 0
    for s in SEEDS:
        leg = random_chain(s)
        types = [j.type for j in leg.joints]
        assert "prismatic" in types and "revolute" in types
        # a roll joint: row i twists by +-90 deg with a = 0, row i+1 extends its link along z_i by d
        assert any(abs(abs(j.alpha) - math.pi / 2) < 1e-12 and j.a == 0.0 and abs(nxt.d) >= 0.3
                   for j, nxt in zip(leg.joints, leg.joints[1:], strict=False))
        random_twists += sum(all(abs(j.alpha - a) > 1e-9 for a in special) for j in leg.joints)
    assert random_twists >= 2


def test_frames_match_elementary_transforms(chain):
    leg, pk, rng = chain
    for _ in range(10):
        q = rng.uniform(-2, 2, leg.dof)
        T_ref = chain_np(leg, q)
        T_pkg = np.array(pk.frames(q))
        for i in range(leg.dof + 1):
            R, o = T_pkg[:3, 3 * i:3 * i + 3], T_pkg[3, 3 * i:3 * i + 3]
            np.testing.assert_allclose(R, T_ref[i][:3, :3], atol=1e-13)
            np.testing.assert_allclose(o, T_ref[i][:3, 3], atol=1e-13)
            np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-13)
            assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-13)


def test_point_velocity_three_methods(chain):
    """U_jk (paper) == geometric Jacobian (package) == CasADi Jacobian of the position, link-fixed points."""
    leg, pk, rng = chain
    n = leg.dof
    for _ in range(10):
        q, qd = rng.uniform(-2, 2, n), rng.uniform(-1, 1, n)
        r = rng.uniform(-1, 1, (3, n))
        vel, _w, vel_jac = (np.array(x) for x in pk.vel(q, qd, r))
        ref = np.column_stack([point_velocity_u(leg, q, qd, j, r[:, j - 1]) for j in range(1, n + 1)])
        scale = max(1.0, np.abs(ref).max())
        np.testing.assert_allclose(vel, ref, atol=1e-12 * scale)
        np.testing.assert_allclose(vel_jac, ref, atol=1e-12 * scale)


def test_angular_velocity_matches_rotation_rate(chain):
    leg, pk, rng = chain
    n = leg.dof
    for _ in range(10):
        q, qd = rng.uniform(-2, 2, n), rng.uniform(-1, 1, n)
        _v, w, _vj = (np.array(x) for x in pk.vel(q, qd, np.zeros((3, n))))
        ref = np.column_stack([angular_velocity_u(leg, q, qd, j) for j in range(1, n + 1)])
        np.testing.assert_allclose(w, ref, atol=1e-12)
        # a prismatic joint adds no rotation: the rates stay those of the revolute joints before it
        for j in range(1, n + 1):
            if leg.joints[j - 1].type == "prismatic":
                np.testing.assert_allclose(w[:, j - 1], w[:, j - 2] if j > 1 else 0.0, atol=1e-14)


def test_wrench_to_torque_is_jacobian_transpose(chain):
    """Virtual work: ``tau(F, M) . qd = sum_j F_j . v_j + M_j . w_j`` for every ``qd`` (moments about o_j)."""
    leg, pk, rng = chain
    n = leg.dof
    for _ in range(5):
        q = rng.uniform(-2, 2, n)
        F, M = rng.normal(size=(3, n)), rng.normal(size=(3, n))
        tau = np.array(pk.tau(q, F, M)).ravel()
        ref = np.zeros(n)
        for k in range(n):  # column k of the Jacobians: unit rate of joint k+1
            e = np.zeros(n)
            e[k] = 1.0
            for j in range(1, n + 1):
                v_o = point_velocity_u(leg, q, e, j, np.zeros(3))
                w = angular_velocity_u(leg, q, e, j)
                ref[k] += F[:, j - 1] @ v_o + M[:, j - 1] @ w
        np.testing.assert_allclose(tau, ref, atol=1e-12 * max(1.0, np.abs(ref).max()))


def test_rear_leg_straight_pose_matches_its_description(shipped_robots):
    """cr6000_rear_leg.yaml: at q = 0 coxa and femur point straight out (x), horizontal, the tibia hangs
    straight down, and the roll axis z3 lies along the tibia (MODEL.md §2, the roll case)."""
    leg = shipped_robots["cr6000_rear_leg.yaml"].leg()
    T = chain_np(leg, np.zeros(4))
    o = [t[:3, 3] for t in T]
    np.testing.assert_allclose(o[1], [0.25, 0, 0], atol=1e-14)
    np.testing.assert_allclose(o[2], [1.05, 0, 0], atol=1e-14)
    np.testing.assert_allclose(o[3], [1.05, 0, 0], atol=1e-14)
    np.testing.assert_allclose(o[4], [1.05, 0, -0.90], atol=1e-14)
    np.testing.assert_allclose(np.abs(T[3][:3, 2]), [0, 0, 1], atol=1e-14)  # roll axis along the tibia
    np.testing.assert_allclose(np.abs(T[1][:3, 2]), [0, 1, 0], atol=1e-14)  # hip pitch axis horizontal


def test_distinct_point_columns_drop_only_points_that_coincide_everywhere():
    """The leg points a seabed row is written for: every listed point equals one of the distinct ones at any
    configuration, and the distinct ones differ pairwise (CR6000 rear leg: 12 listed, 5 distinct)."""
    from pathlib import Path

    from crabster_plan import LegModel, load_robot
    from crabster_plan.model.points import distinct_point_columns, leg_points_body

    robot = load_robot(Path(__file__).resolve().parents[2] / "problems" / "robots" / "cr6000_rear_leg.yaml")
    model = LegModel(robot)
    q = ca.SX.sym("q", model.n)
    f = ca.Function("points", [q], [leg_points_body(model, q, "all")])
    keep = distinct_point_columns(model, "all")
    assert len(keep) == 5 and f.size2_out(0) == 12
    rng = np.random.default_rng(7)  # not the seed the function uses
    for _ in range(20):
        P = np.asarray(f(rng.uniform(-math.pi, math.pi, model.n)))
        D = np.linalg.norm(P[:, :, None] - P[:, None, keep], axis=0)  # (12, 5) distances to the distinct points
        assert np.all(D.min(axis=1) < 1e-12)  # each point is one of them
        off = D[keep][~np.eye(len(keep), dtype=bool)]
        assert off.min() > 1e-6  # and they are different points
    assert distinct_point_columns(model, "foot") == [0]
