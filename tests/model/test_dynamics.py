"""The manipulator equation ``M qdd + C qd + D + G = tau`` (MODEL.md §6-7) against independent results.

- structure: M symmetric positive definite; ``Mdot - 2C`` skew with C the Christoffel matrix of numerically
  differentiated M; ``C qd`` from Christoffel equals the RNEA Coriolis term; M columns equal RNEA with unit
  accelerations; forward(inverse(qdd)) = qdd; ``T = 1/2 qd^T M qd``; the power balance;
- a closed-form two-link planar arm in vacuum (textbook M, Coriolis and gravity);
- strip-theory added mass in closed form (circle, ellipse across and along its major axis, ellipse turning
  about its own axis) and its effect on the torque to start a leg from rest;
- gravity and buoyancy: neutrally buoyant links have G = 0, G = dV/dq, a tilted body equals a rotated base;
- bad inertial data in a robot file is rejected naming file and key path.

Models are built once per module; states are seeded.
"""

from __future__ import annotations

import copy
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from crabster_plan import InputError, LegModel, load_robot
from crabster_plan.cli import main
from crabster_plan.model.inertia import section_added_mass
from crabster_plan.model.robot import rpy_matrix

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = ROOT / "problems" / "robots"
REAR = ROBOTS / "cr6000_rear_leg.yaml"
FORWARD = ROBOTS / "cr6000_forward_leg.yaml"
G0 = np.array([0.0, 0.0, -9.80665])
RHO = 1025.0
ZERO3 = np.zeros(3)


def arr(x) -> np.ndarray:
    return np.array(x, dtype=float).squeeze()


def rel_err(a, b) -> float:
    """Largest absolute difference over the largest magnitude of the reference."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def random_unit(rng) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def write_robot(folder: Path, name: str, joints: list[dict], rho: float = RHO, rpy_deg=(0.0, 0.0, 0.0)):
    spec = {"name": name, "fluid": {"density_kg_m3": rho, "current_m_s": [0.0, 0.0, 0.0]},
            "legs": [{"name": "leg", "base": {"xyz_m": [0.0, 0.0, 0.0], "rpy_deg": list(rpy_deg)},
                      "joints": joints}]}
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    return load_robot(path)


def dh(theta=0.0, d=0.0, a=0.0, alpha=0.0) -> dict:
    return {"theta_deg": float(theta), "d_m": float(d), "a_m": float(a), "alpha_deg": float(alpha)}


def circle(start, end, d, ca=None) -> dict:
    sec = {"shape": "circle", "diameter_m": float(d)}
    if ca is not None:
        sec["added_mass_coefficient"] = float(ca)
    return {"from_m": list(map(float, start)), "to_m": list(map(float, end)), "section": sec,
            "drag": {"model": "cylinder"}}


def ellipse(start, end, major, minor, ref, ca=None) -> dict:
    sec = {"shape": "ellipse", "major_m": float(major), "minor_m": float(minor), "major_ref": ref}
    if ca is not None:
        sec["added_mass_coefficient"] = float(ca)
    return {"from_m": list(map(float, start)), "to_m": list(map(float, end)), "section": sec,
            "drag": {"model": "flat_plate"}}


# --------------------------------------------------------------------------------------------------------
# fixtures: the two CR6000 leg models, in sea water and in vacuum
# --------------------------------------------------------------------------------------------------------

MIXED_JOINTS = [  # a chain with a prismatic joint and general DH rows, every link with water around it
    {"name": "turn", "dh": dh(theta=15, d=0.1, a=0.3, alpha=70),
     "link": {"material_density_kg_m3": 1400.0, "segments": [circle((-0.3, 0, 0), (0, 0, 0), 0.12)]}},
    {"name": "slide", "type": "prismatic", "dh": dh(theta=-30, d=0.2, a=0.15, alpha=-50),
     "link": {"mass_kg": 4.0, "com_m": [0.05, 0.02, -0.1],
              "inertia_kg_m2": [0.05, 0.04, 0.03, 0.01, 0.0, -0.005],
              "segments": [circle((0, 0, -0.4), (0.1, 0, 0), 0.1)]}},
    {"name": "pitch", "dh": dh(theta=40, d=0.0, a=0.5, alpha=90),
     "link": {"material_density_kg_m3": 1600.0,
              "segments": [ellipse((-0.5, 0, 0), (0, 0, 0), 0.2, 0.05, "z"),
                           ellipse((0, 0, 0), (0, 0.1, 0.3), 0.1, 0.03, "x")]}},
    {"name": "roll", "dh": dh(d=0.4),
     "link": {"material_density_kg_m3": 1300.0,
              "segments": [ellipse((0, 0, -0.4), (0, 0, 0), 0.25, 0.04, "y")]}},
]


@pytest.fixture(scope="module")
def legs(tmp_path_factory) -> dict[str, LegModel]:
    mixed = write_robot(tmp_path_factory.mktemp("mixed"), "mixed_chain", MIXED_JOINTS, rpy_deg=(20, -35, 60))
    return {"rear": LegModel(load_robot(REAR)), "forward": LegModel(load_robot(FORWARD)),
            "mixed": LegModel(mixed)}


@pytest.fixture(scope="module")
def vacuum_legs(legs) -> dict[str, LegModel]:
    return {k: LegModel(m.robot, density=0.0) for k, m in legs.items()}


LEGS = ("rear", "forward", "mixed")


def random_state(rng, n, scale_q=math.pi, scale_qd=1.5, scale_qdd=3.0):
    return (rng.uniform(-scale_q, scale_q, n), rng.uniform(-scale_qd, scale_qd, n),
            rng.uniform(-scale_qdd, scale_qdd, n))


def mass_matrix(model: LegModel, q) -> np.ndarray:
    return np.array(model.mass_matrix(q)[0])


def dm_dq(model: LegModel, q, h=1e-5) -> np.ndarray:
    """``dM[:, :, k] = dM/dq_k`` by central differences (truncation ~h^2, round-off ~1e-16/h)."""
    n = model.n
    out = np.zeros((n, n, n))
    for k in range(n):
        e = np.zeros(n)
        e[k] = h
        out[:, :, k] = (mass_matrix(model, q + e) - mass_matrix(model, q - e)) / (2 * h)
    return out


def christoffel_matrix(dM: np.ndarray, qd) -> np.ndarray:
    """``C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) qd_k``."""
    return 0.5 * (np.einsum("ijk,k->ij", dM, qd) + np.einsum("ikj,k->ij", dM, qd)
                  - np.einsum("jki,k->ij", dM, qd))


# --------------------------------------------------------------------------------------------------------
# structure of M and C on the CR6000 legs
# --------------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", LEGS)
def test_mass_matrix_symmetric_positive_definite(legs, name):
    model = legs[name]
    rng = np.random.default_rng(11)
    for _ in range(20):
        q = rng.uniform(-math.pi, math.pi, model.n)
        M, M_rb, M_a = (np.array(x) for x in model.mass_matrix(q))
        np.testing.assert_allclose(M, M_rb + M_a, rtol=0, atol=1e-12 * np.abs(M).max())
        for A in (M, M_rb):
            assert rel_err(A, A.T) < 1e-14
            assert np.linalg.eigvalsh(A).min() > 1e-6 * np.abs(A).max()
        # the entrained water only adds kinetic energy: M_A is positive semi-definite
        assert np.linalg.eigvalsh(M_a).min() > -1e-12 * np.abs(M_a).max()


@pytest.mark.parametrize("name", LEGS)
def test_christoffel_coriolis_is_skew_and_matches_rnea(legs, name):
    """Lagrangian route (Christoffel symbols of numerically differentiated M, rigid + added) against the
    Kirchhoff RNEA route of ``dynamics_terms``' coriolis output."""
    model = legs[name]
    n = model.n
    rng = np.random.default_rng(12)
    worst_skew = worst_c = 0.0
    for _ in range(8):
        q, qd, _ = random_state(rng, n)
        dM = dm_dq(model, q)
        C = christoffel_matrix(dM, qd)
        Mdot = np.einsum("ijk,k->ij", dM, qd)
        N = Mdot - 2 * C
        scale = np.abs(Mdot).max()
        worst_skew = max(worst_skew, np.abs(N + N.T).max() / scale)
        assert abs(qd @ N @ qd) <= 1e-8 * scale * (qd @ qd)
        terms = model.dynamics_terms(q, qd, np.zeros(n), ZERO3, ZERO3, 0.0)
        coriolis = arr(terms[2])
        worst_c = max(worst_c, rel_err(C @ qd, coriolis))
        # the same property on the RNEA route alone: qd . (C qd) = 1/2 qd^T Mdot qd
        assert qd @ coriolis == pytest.approx(0.5 * qd @ Mdot @ qd, rel=1e-6, abs=1e-8 * scale)
    assert worst_skew < 1e-8, worst_skew
    assert worst_c < 1e-6, worst_c


@pytest.mark.parametrize("name", LEGS)
def test_mass_matrix_columns_are_rnea_with_unit_accelerations(legs, name):
    model = legs[name]
    n = model.n
    rng = np.random.default_rng(13)
    flow = np.array([0.3, -0.2, 0.1])
    for _ in range(5):
        q, qd, _ = random_state(rng, n)
        M = mass_matrix(model, q)
        cols = np.column_stack([arr(model.dynamics_terms(q, qd, np.eye(n)[i], flow, G0, 0.0)[1])
                                for i in range(n)])
        assert rel_err(cols, M) < 1e-12


@pytest.mark.parametrize("name", LEGS)
def test_terms_sum_to_tau_and_kinetic_energy_is_quadratic_form(legs, name):
    model = legs[name]
    n = model.n
    rng = np.random.default_rng(14)
    for _ in range(5):
        q, qd, qdd = random_state(rng, n)
        flow = rng.normal(scale=0.3, size=3)
        tau, inertial, coriolis, D, G, tau_drag, tau_lift, added_flow = (arr(x) for x in model.dynamics_terms(
            q, qd, qdd, flow, G0, 0.0))
        assert rel_err(inertial + coriolis + added_flow + D + G, tau) < 1e-12
        assert rel_err(D, -(tau_drag + tau_lift)) < 1e-12
        assert rel_err(arr(model.inverse_dynamics(q, qd, qdd, flow, G0, 0.0)), tau) < 1e-12
        kinetic = float(model.energy(q, qd, G0)[0])
        assert kinetic == pytest.approx(0.5 * qd @ mass_matrix(model, q) @ qd, rel=1e-12)


@pytest.mark.parametrize("name", LEGS)
def test_power_balance_at_random_states(legs, name):
    """``tau . qd = dT/dt + dV/dt + D . qd + tau_A . qd``: RNEA torques against derivatives of the energies
    (``tau_A`` the added mass of the relative flow)."""
    model = legs[name]
    n = model.n
    rng = np.random.default_rng(15)
    for _ in range(10):
        q, qd, qdd = random_state(rng, n)
        flow = rng.normal(scale=0.3, size=3)
        g = 9.80665 * random_unit(rng)
        actuator, water, dT, dV, added = (float(x) for x in model.power(q, qd, qdd, flow, g, 0.0))
        tau = arr(model.inverse_dynamics(q, qd, qdd, flow, g, 0.0))
        D = arr(model.dynamics_terms(q, qd, qdd, flow, g, 0.0)[3])
        assert actuator == pytest.approx(tau @ qd, rel=1e-12, abs=1e-12)
        assert water == pytest.approx(D @ qd, rel=1e-12, abs=1e-12)
        scale = abs(actuator) + abs(dT) + abs(dV) + abs(water) + abs(added)
        assert abs(actuator - (dT + dV + water + added)) < 1e-10 * scale
        # dT/dt by central differences along the motion
        h = 1e-6
        Tp = float(model.energy(q + h * qd + 0.5 * h * h * qdd, qd + h * qdd, g)[0])
        Tm = float(model.energy(q - h * qd + 0.5 * h * h * qdd, qd - h * qdd, g)[0])
        assert (Tp - Tm) / (2 * h) == pytest.approx(dT, rel=1e-6, abs=1e-6)


@pytest.mark.parametrize("name", LEGS)
@pytest.mark.parametrize("eps", [0.0, 0.05])
def test_forward_dynamics_inverts_inverse_dynamics(legs, name, eps):
    model = legs[name]
    n = model.n
    rng = np.random.default_rng(16 + int(100 * eps))
    for _ in range(20):
        q, qd, qdd = random_state(rng, n)
        flow = rng.normal(scale=0.4, size=3)
        g = 9.80665 * random_unit(rng)
        tau = arr(model.inverse_dynamics(q, qd, qdd, flow, g, eps))
        back = arr(model.forward_dynamics(q, qd, tau, flow, g, eps))
        np.testing.assert_allclose(back, qdd, rtol=1e-9, atol=1e-9)


# --------------------------------------------------------------------------------------------------------
# closed form: two-link planar arm in vacuum
# --------------------------------------------------------------------------------------------------------

L1, L2, LC1, LC2, M1, M2, I1, I2 = 0.7, 0.5, 0.3, 0.2, 3.0, 2.0, 0.15, 0.08
G_PLANE = 9.81


@pytest.fixture(scope="module")
def planar_arm(tmp_path_factory) -> LegModel:
    # frame j sits at the distal end of link j (DH a_j = l_j), so the centre of mass is at (lc_j - l_j, 0, 0)
    joints = [
        {"name": "shoulder", "dh": dh(a=L1),
         "link": {"mass_kg": M1, "com_m": [LC1 - L1, 0.0, 0.0], "inertia_kg_m2": [0.01, I1, I1],
                  "segments": []}},
        {"name": "elbow", "dh": dh(a=L2),
         "link": {"mass_kg": M2, "com_m": [LC2 - L2, 0.0, 0.0], "inertia_kg_m2": [0.01, I2, I2],
                  "segments": []}},
    ]
    robot = write_robot(tmp_path_factory.mktemp("planar"), "planar_arm", joints)
    return LegModel(robot, density=0.0)


def planar_closed_form(q, qd, qdd):
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    M11 = M1 * LC1**2 + I1 + M2 * (L1**2 + LC2**2 + 2 * L1 * LC2 * c2) + I2
    M12 = M2 * (LC2**2 + L1 * LC2 * c2) + I2
    M22 = M2 * LC2**2 + I2
    M = np.array([[M11, M12], [M12, M22]])
    h = -M2 * L1 * LC2 * s2
    Cqd = np.array([h * qd[1] ** 2 + 2 * h * qd[0] * qd[1], -h * qd[0] ** 2])
    g12 = M2 * LC2 * G_PLANE * math.cos(q[0] + q[1])
    G = np.array([(M1 * LC1 + M2 * L1) * G_PLANE * math.cos(q[0]) + g12, g12])
    return M, Cqd, G, M @ qdd + Cqd + G


def test_two_link_planar_arm_closed_form(planar_arm):
    model = planar_arm
    g = np.array([0.0, -G_PLANE, 0.0])
    rng = np.random.default_rng(21)
    for _ in range(20):
        q, qd, qdd = random_state(rng, 2)
        M_ref, C_ref, G_ref, tau_ref = planar_closed_form(q, qd, qdd)
        M, M_rb, M_a = (np.array(x) for x in model.mass_matrix(q))
        assert rel_err(M, M_ref) < 1e-12
        assert rel_err(M_rb, M_ref) < 1e-12
        assert np.abs(M_a).max() == 0.0
        terms = model.dynamics_terms(q, qd, qdd, ZERO3, g, 0.0)
        tau, inertial, coriolis, D, G, _, _, _ = (arr(x) for x in terms)
        assert rel_err(inertial, M_ref @ qdd) < 1e-12
        np.testing.assert_allclose(coriolis, C_ref, rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(G, G_ref, rtol=1e-11, atol=1e-11)
        assert np.abs(D).max() == 0.0
        assert rel_err(tau, tau_ref) < 1e-12
        assert rel_err(arr(model.inverse_dynamics(q, qd, qdd, ZERO3, g, 0.0)), tau_ref) < 1e-12
        # gravity out of the plane (along the joint axes) does nothing
        assert np.abs(arr(model.dynamics_terms(q, qd, qdd, ZERO3, [0.0, 0.0, -9.81], 0.0)[4])).max() < 1e-12
        # energies: T = 1/2 qd^T M qd, V = g (m1 y_c1 + m2 y_c2)
        kinetic, potential = (float(x) for x in model.energy(q, qd, g))
        y1 = LC1 * math.sin(q[0])
        y2 = L1 * math.sin(q[0]) + LC2 * math.sin(q[0] + q[1])
        assert kinetic == pytest.approx(0.5 * qd @ M_ref @ qd, rel=1e-12)
        assert potential == pytest.approx(G_PLANE * (M1 * y1 + M2 * y2), rel=1e-12, abs=1e-12)


# --------------------------------------------------------------------------------------------------------
# strip-theory added mass in closed form
# --------------------------------------------------------------------------------------------------------

D_CIRC, L_SEG = 0.2, 0.9
A_ELL, B_ELL = 0.15, 0.04  # semi-axes [m]


@pytest.fixture(scope="module")
def added_mass_robots(tmp_path_factory):
    folder = tmp_path_factory.mktemp("added_mass")
    L = L_SEG
    ell = (2 * A_ELL, 2 * B_ELL)

    def one(name, jtype, seg, dh_row=None, **link):
        joint = {"name": "j", "type": jtype, "dh": dh_row or dh(), "link": {"segments": [seg], **link}}
        return LegModel(write_robot(folder, name, [joint]))

    return {
        # translated along z, across a segment along x
        "slide_circle": one("slide_circle", "prismatic", circle((0, 0, 0), (L, 0, 0), D_CIRC)),
        "slide_circle_half": one("slide_circle_half", "prismatic", circle((0, 0, 0), (L, 0, 0), D_CIRC, 0.5)),
        "slide_axial": one("slide_axial", "prismatic", circle((0, 0, 0), (0, 0, L), D_CIRC)),
        "slide_across_major": one("slide_across_major", "prismatic",
                                  ellipse((0, 0, 0), (L, 0, 0), *ell, "y")),
        "slide_along_major": one("slide_along_major", "prismatic", ellipse((0, 0, 0), (L, 0, 0), *ell, "z")),
        # turning about z0 at one end of a segment along x (frame 1 at the tip: a = L)
        "turn_circle": one("turn_circle", "revolute", circle((-L, 0, 0), (0, 0, 0), D_CIRC), dh(a=L),
                           material_density_kg_m3=2000.0),
        "turn_circle_half": one("turn_circle_half", "revolute", circle((-L, 0, 0), (0, 0, 0), D_CIRC, 0.5),
                                dh(a=L)),
        "turn_offset": one("turn_offset", "revolute", circle((0.3, 0, 0), (0.3 + L, 0, 0), D_CIRC)),
        # an elliptic segment along x turning about z: major axis in the plane of motion (y) or across it (z)
        "turn_major_in_plane": one("turn_major_in_plane", "revolute",
                                   ellipse((-L, 0, 0), (0, 0, 0), *ell, "y"), dh(a=L),
                                   material_density_kg_m3=1700.0),
        "turn_major_across": one("turn_major_across", "revolute", ellipse((-L, 0, 0), (0, 0, 0), *ell, "z"),
                                 dh(a=L), material_density_kg_m3=1700.0),
        # turning about the segment's own axis (a roll joint)
        "roll_ellipse": one("roll_ellipse", "revolute", ellipse((0, 0, 0), (0, 0, L), *ell, "y"),
                            material_density_kg_m3=1800.0),
        "roll_ellipse_half": one("roll_ellipse_half", "revolute",
                                 ellipse((0, 0, 0), (0, 0, L), *ell, "y", 0.5)),
        "roll_circle": one("roll_circle", "revolute", circle((0, 0, 0), (0, 0, L), D_CIRC)),
    }


def test_section_added_mass_closed_form(added_mass_robots):
    circ = added_mass_robots["slide_circle"].leg.joints[0].segments[0]
    mu_m, mu_n, j_a = section_added_mass(circ, RHO)
    assert mu_m == pytest.approx(RHO * math.pi * D_CIRC**2 / 4, rel=1e-14)
    assert mu_n == pytest.approx(RHO * math.pi * D_CIRC**2 / 4, rel=1e-14)
    assert j_a == 0.0
    half = added_mass_robots["slide_circle_half"].leg.joints[0].segments[0]
    assert section_added_mass(half, RHO)[0] == pytest.approx(0.5 * RHO * math.pi * D_CIRC**2 / 4, rel=1e-14)
    ell = added_mass_robots["slide_across_major"].leg.joints[0].segments[0]
    mu_m, mu_n, j_a = section_added_mass(ell, RHO)
    assert mu_m == pytest.approx(RHO * math.pi * B_ELL**2, rel=1e-14)  # along the major axis
    assert mu_n == pytest.approx(RHO * math.pi * A_ELL**2, rel=1e-14)  # across it
    assert j_a == pytest.approx(RHO * math.pi * (A_ELL**2 - B_ELL**2) ** 2 / 8, rel=1e-14)


def added_1x1(model: LegModel, q=0.37) -> tuple[float, float]:
    _M, M_rb, M_a = (float(np.array(x).item()) for x in model.mass_matrix([q]))
    return M_rb, M_a


@pytest.mark.parametrize("name, expected", [
    ("slide_circle", RHO * math.pi * D_CIRC**2 / 4 * L_SEG),
    ("slide_circle_half", 0.5 * RHO * math.pi * D_CIRC**2 / 4 * L_SEG),
    ("slide_axial", 0.0),  # strip theory: no added mass along the segment axis
    ("slide_across_major", RHO * math.pi * A_ELL**2 * L_SEG),
    ("slide_along_major", RHO * math.pi * B_ELL**2 * L_SEG),
    ("turn_circle", RHO * math.pi * D_CIRC**2 / 4 * L_SEG**3 / 3),
    ("turn_circle_half", 0.5 * RHO * math.pi * D_CIRC**2 / 4 * L_SEG**3 / 3),
    ("turn_offset", RHO * math.pi * D_CIRC**2 / 4 * ((0.3 + L_SEG) ** 3 - 0.3**3) / 3),
    ("turn_major_in_plane", RHO * math.pi * B_ELL**2 * L_SEG**3 / 3),  # moving along its major axis
    ("turn_major_across", RHO * math.pi * A_ELL**2 * L_SEG**3 / 3),
    ("roll_ellipse", RHO * math.pi * (A_ELL**2 - B_ELL**2) ** 2 / 8 * L_SEG),
    ("roll_ellipse_half", 0.5 * RHO * math.pi * (A_ELL**2 - B_ELL**2) ** 2 / 8 * L_SEG),
    ("roll_circle", 0.0),
])
def test_added_mass_of_one_link_closed_form(added_mass_robots, name, expected):
    model = added_mass_robots[name]
    for q in (0.0, 0.37, -1.2):
        _, M_a = added_1x1(model, q)
        assert M_a == pytest.approx(expected, rel=1e-12, abs=1e-14)
    # and it acts on acceleration: the RNEA torque from rest is (M_RB + M_A) qdd
    M_rb, M_a = added_1x1(model)
    tau = float(np.array(model.inverse_dynamics([0.37], [0.0], [2.5], ZERO3, ZERO3, 0.0)).item())
    assert tau == pytest.approx((M_rb + M_a) * 2.5, rel=1e-12, abs=1e-14)


def test_rigid_inertia_of_derived_solids(added_mass_robots):
    """Solid cylinders from material density: about one end ``m (r^2/4 + L^2/3)``, about the axis of an
    elliptic cylinder ``m (a^2 + b^2)/4``, and an elliptic cylinder about one end."""
    r = D_CIRC / 2
    m = 2000.0 * math.pi * r * r * L_SEG
    M_rb, _ = added_1x1(added_mass_robots["turn_circle"])
    assert M_rb == pytest.approx(m * (r * r / 4 + L_SEG**2 / 3), rel=1e-12)
    m = 1800.0 * math.pi * A_ELL * B_ELL * L_SEG
    M_rb, _ = added_1x1(added_mass_robots["roll_ellipse"])
    assert M_rb == pytest.approx(m * (A_ELL**2 + B_ELL**2) / 4, rel=1e-12)
    # elliptic cylinder about a transverse axis through its end: m (s^2/4 + L^2/3), s the semi-axis in the
    # plane of rotation
    m = 1700.0 * math.pi * A_ELL * B_ELL * L_SEG
    M_rb, _ = added_1x1(added_mass_robots["turn_major_in_plane"])
    assert M_rb == pytest.approx(m * (A_ELL**2 / 4 + L_SEG**2 / 3), rel=1e-12)
    M_rb, _ = added_1x1(added_mass_robots["turn_major_across"])
    assert M_rb == pytest.approx(m * (B_ELL**2 / 4 + L_SEG**2 / 3), rel=1e-12)


@pytest.mark.parametrize("name", LEGS)
def test_added_mass_raises_the_torque_to_start_from_rest(legs, vacuum_legs, name):
    sea, vac = legs[name], vacuum_legs[name]
    n = sea.n
    rng = np.random.default_rng(31)
    for _ in range(10):
        q, _, qdd = random_state(rng, n)
        M, M_rb, M_a = (np.array(x) for x in sea.mass_matrix(q))
        assert rel_err(np.array(vac.mass_matrix(q)[0]), M_rb) < 1e-14
        assert np.all(np.diag(M_a) > 0)
        tau_sea = arr(sea.inverse_dynamics(q, np.zeros(n), qdd, ZERO3, ZERO3, 0.0))
        tau_vac = arr(vac.inverse_dynamics(q, np.zeros(n), qdd, ZERO3, ZERO3, 0.0))
        assert rel_err(tau_sea - tau_vac, M_a @ qdd) < 1e-11
        # one joint accelerated alone: the extra torque on it is the (positive) added inertia
        for i in range(n):
            e = np.eye(n)[i]
            d = arr(sea.inverse_dynamics(q, np.zeros(n), e, ZERO3, ZERO3, 0.0)) \
                - arr(vac.inverse_dynamics(q, np.zeros(n), e, ZERO3, ZERO3, 0.0))
            assert d[i] == pytest.approx(M_a[i, i], rel=1e-11) and d[i] > 0


# --------------------------------------------------------------------------------------------------------
# gravity and buoyancy
# --------------------------------------------------------------------------------------------------------

def neutral_link(m, com, inertia) -> dict:
    return {"mass_kg": m, "com_m": list(com), "inertia_kg_m2": list(inertia), "volume_m3": m / RHO,
            "cob_m": list(com), "segments": []}


@pytest.fixture(scope="module")
def buoyancy_robots(tmp_path_factory):
    folder = tmp_path_factory.mktemp("buoyancy")
    neutral = [
        {"name": "a", "dh": dh(theta=10, d=0.1, a=0.3, alpha=90),
         "link": neutral_link(5.0, (-0.1, 0.02, 0.03), (0.05, 0.06, 0.07))},
        {"name": "b", "dh": dh(theta=-20, d=0.0, a=0.6, alpha=-60),
         "link": neutral_link(3.0, (-0.3, -0.01, 0.05), (0.01, 0.09, 0.09))},
        {"name": "c", "type": "prismatic", "dh": dh(theta=30, d=0.2, a=0.1, alpha=45),
         "link": neutral_link(2.0, (0.05, 0.1, -0.2), (0.02, 0.03, 0.04))},
    ]
    dense = [
        {"name": "a", "dh": dh(a=0.4, alpha=90),
         "link": {"material_density_kg_m3": RHO, "segments": [circle((-0.4, 0, 0), (0, 0, 0), 0.1)]}},
        {"name": "b", "dh": dh(a=0.0, alpha=90),
         "link": {"material_density_kg_m3": RHO,
                  "segments": [circle((0, 0.1, 0), (0.2, 0.3, 0.6), 0.08),
                               ellipse((0, 0, 0), (0, 0, -0.5), 0.2, 0.05, "y")]}},
    ]
    return {"neutral": LegModel(write_robot(folder, "neutral", neutral)),
            "neutral_vacuum": LegModel(write_robot(folder, "neutral", neutral), density=0.0),
            "dense": LegModel(write_robot(folder, "dense", dense)),
            "dense_vacuum": LegModel(write_robot(folder, "dense", dense), density=0.0)}


@pytest.mark.parametrize("name", ["neutral", "dense"])
def test_neutrally_buoyant_links_have_no_g_term(buoyancy_robots, name):
    model, vacuum = buoyancy_robots[name], buoyancy_robots[name + "_vacuum"]
    rng = np.random.default_rng(41)
    for _ in range(20):
        q = rng.uniform(-math.pi, math.pi, model.n)
        g = rng.uniform(2.0, 12.0) * random_unit(rng)
        G = arr(model.dynamics_terms(q, np.zeros(model.n), np.zeros(model.n), ZERO3, g, 0.0)[4])
        G_vac = arr(vacuum.dynamics_terms(q, np.zeros(model.n), np.zeros(model.n), ZERO3, g, 0.0)[4])
        assert np.abs(G_vac).max() > 0.1  # gravity alone does act
        assert np.abs(G).max() < 1e-12 * np.abs(G_vac).max()
        assert abs(float(model.energy(q, np.zeros(model.n), g)[1])) < 1e-12 * np.abs(G_vac).max()


@pytest.mark.parametrize("name", LEGS)
def test_g_term_is_gradient_of_potential(legs, name):
    model = legs[name]
    n = model.n
    rng = np.random.default_rng(42)
    h = 1e-6
    for _ in range(10):
        q = rng.uniform(-math.pi, math.pi, n)
        g = 9.80665 * random_unit(rng)
        G = arr(model.dynamics_terms(q, np.zeros(n), np.zeros(n), ZERO3, g, 0.0)[4])
        grad = np.array([(float(model.energy(q + h * e, np.zeros(n), g)[1])
                          - float(model.energy(q - h * e, np.zeros(n), g)[1])) / (2 * h) for e in np.eye(n)])
        assert rel_err(grad, G) < 1e-7


def dh_chain(leg, q) -> list[np.ndarray]:
    """``T_j`` (base <- frame j), j = 1..n, by numpy DH products (independent of the CasADi kinematics)."""
    T, out = np.eye(4), []
    for i, jt in enumerate(leg.joints):
        th = jt.theta + (q[i] if jt.type == "revolute" else 0.0)
        d = jt.d + (q[i] if jt.type == "prismatic" else 0.0)
        ct, st, ca_, sa = math.cos(th), math.sin(th), math.cos(jt.alpha), math.sin(jt.alpha)
        T = T @ np.array([[ct, -st * ca_, st * sa, jt.a * ct], [st, ct * ca_, -ct * sa, jt.a * st],
                          [0, sa, ca_, d], [0, 0, 0, 1.0]])
        out.append(T)
    return out


def test_buoyancy_is_gradient_of_rho_v_g_height(legs, vacuum_legs):
    """``G(sea) - G(vacuum)`` is buoyancy alone: the gradient of ``-rho V_j |g| z_cob,j`` summed over the
    links, with the centres of buoyancy placed by numpy DH products; the volumes are the segment solids
    (the hip link's explicit mass does not change its displaced volume)."""
    sea, vac = legs["rear"], vacuum_legs["rear"]
    n = sea.n
    leg = sea.leg
    vols = [li.volume for li in sea.inertias]
    # solid elliptic cylinders: pi a b L
    expected_vols = [sum(math.pi * s.section.major * s.section.minor / 4 * s.length for s in j.segments)
                     for j in leg.joints]
    np.testing.assert_allclose(vols, expected_vols, rtol=1e-14)

    def buoyancy_potential(q):
        return -sum(RHO * li.volume * 9.80665 * (T[2, :3] @ li.cob + T[2, 3])
                    for li, T in zip(sea.inertias, dh_chain(leg, q), strict=True))

    rng = np.random.default_rng(43)
    for _ in range(5):
        q = rng.uniform(-1.0, 1.0, n)
        G_sea = arr(sea.dynamics_terms(q, np.zeros(n), np.zeros(n), ZERO3, G0, 0.0)[4])
        G_vac = arr(vac.dynamics_terms(q, np.zeros(n), np.zeros(n), ZERO3, G0, 0.0)[4])
        grad = np.array([(buoyancy_potential(q + 1e-6 * e) - buoyancy_potential(q - 1e-6 * e)) / 2e-6
                         for e in np.eye(n)])
        assert rel_err(G_sea - G_vac, grad) < 1e-7


RPY_TILT = (17.0, -25.0, 40.0)


@pytest.fixture(scope="module")
def tilted_rear(tmp_path_factory):
    """The rear leg with its base rotated by RPY_TILT (same joints)."""
    data = yaml.safe_load(REAR.read_text(encoding="utf-8"))
    data["legs"][0]["base"] = {"xyz_m": [0.3, -0.2, 0.1], "rpy_deg": list(RPY_TILT)}
    path = tmp_path_factory.mktemp("tilt") / "rear_tilted.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return LegModel(load_robot(path))


def test_tilted_body_equals_rotated_base(legs, tilted_rear):
    """A body tilted by R sees gravity ``R^T g`` in its frame; the same leg mounted on a base rotated by R
    under level gravity has the same G. And the tilt does change G."""
    level = legs["rear"]
    n = level.n
    R = rpy_matrix(*np.radians(RPY_TILT))
    rng = np.random.default_rng(44)
    for _ in range(10):
        q, qd, qdd = random_state(rng, n)
        G_tilted_body = arr(level.dynamics_terms(q, qd, qdd, ZERO3, R.T @ G0, 0.0)[4])
        G_rotated_base = arr(tilted_rear.dynamics_terms(q, qd, qdd, ZERO3, G0, 0.0)[4])
        G_level = arr(level.dynamics_terms(q, qd, qdd, ZERO3, G0, 0.0)[4])
        assert rel_err(G_rotated_base, G_tilted_body) < 1e-12
        assert rel_err(G_tilted_body, G_level) > 1e-2
        # torques in total too, with the current rotated the same way
        flow = np.array([0.2, 0.1, -0.05])
        a = arr(level.inverse_dynamics(q, qd, qdd, R.T @ flow, R.T @ G0, 0.0))
        b = arr(tilted_rear.inverse_dynamics(q, qd, qdd, flow, G0, 0.0))
        assert rel_err(b, a) < 1e-12


# --------------------------------------------------------------------------------------------------------
# bad inertial data in a robot file
# --------------------------------------------------------------------------------------------------------

def rear_with_link(tmp_path: Path, index: int, link_update: dict, drop=()) -> Path:
    data = yaml.safe_load(REAR.read_text(encoding="utf-8"))
    link = data["legs"][0]["joints"][index]["link"]
    for k in drop:
        link.pop(k, None)
    link.update(copy.deepcopy(link_update))
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


EXPLICIT = {"mass_kg": 10.0, "com_m": [-0.4, 0.0, 0.0], "inertia_kg_m2": [0.03, 0.5, 0.5]}


@pytest.mark.parametrize("index, update, key, needle", [
    (0, {"mass_kg": -1.0}, "legs[0].joints[0].link.mass_kg", ">= 0"),
    (1, {**EXPLICIT, "mass_kg": -2.5}, "legs[0].joints[1].link.mass_kg", ">= 0"),
    (1, {**EXPLICIT, "inertia_kg_m2": [0.3, 0.5, -0.5]}, "legs[0].joints[1].link.inertia_kg_m2", ">= 0"),
    (1, {**EXPLICIT, "inertia_kg_m2": [1.0, 1.0, 1.0, 2.0, 0.0, 0.0]}, "legs[0].joints[1].link.inertia_kg_m2",
     "positive semi-definite"),
    (1, {**EXPLICIT, "inertia_kg_m2": [0.1, 0.2, 0.5]}, "legs[0].joints[1].link.inertia_kg_m2", "triangle"),
    (1, {**EXPLICIT, "inertia_kg_m2": [0.5, 0.5, 0.5, 0.0, 0.0, 0.45]},
     "legs[0].joints[1].link.inertia_kg_m2", "triangle"),
    (1, {**EXPLICIT, "inertia_kg_m2": [0.5, 0.5]}, "legs[0].joints[1].link.inertia_kg_m2", "Ixx"),
    (1, {"volume_m3": -0.01}, "legs[0].joints[1].link.volume_m3", ">= 0"),
    (0, {"volume_m3": -0.01, "cob_m": [0.0, 0.0, 0.0]}, "legs[0].joints[0].link.volume_m3", ">= 0"),
])
def test_bad_inertial_data_is_rejected(tmp_path, index, update, key, needle):
    drop = ("material_density_kg_m3",) if "mass_kg" in update and index == 1 else ()
    path = rear_with_link(tmp_path, index, update, drop)
    with pytest.raises(InputError) as info:
        load_robot(path)
    err = info.value
    assert err.file == str(path)
    assert err.key is not None and err.key.startswith(key), err.key
    assert str(path) in str(err) and key in str(err) and needle in str(err), str(err)


def test_explicit_volume_overrides_the_solids_with_material_density(tmp_path):
    """inertia.py: "Buoyancy volumes and centres come from the same solids unless the link gives volume_m3 /
    cob_m". A link whose mass comes from material_density_kg_m3 may still state its displaced volume."""
    path = rear_with_link(tmp_path, 1, {"volume_m3": 0.05, "cob_m": [-0.3, 0.0, 0.01]})
    robot = load_robot(path)
    li = LegModel(robot).inertias[1]
    assert li.mass == pytest.approx(1500.0 * math.pi * 0.075**2 * 0.8, rel=1e-12)  # still from the density
    assert li.volume == 0.05
    np.testing.assert_array_equal(li.cob, [-0.3, 0.0, 0.01])


def test_good_explicit_inertia_is_accepted(tmp_path):
    """The same edit with valid values loads (the bad cases above fail for the stated reason only)."""
    path = rear_with_link(tmp_path, 1, {**EXPLICIT, "volume_m3": 0.01, "cob_m": [-0.4, 0, 0]},
                          ("material_density_kg_m3",))
    joint = load_robot(path).legs[0].joints[1]
    assert joint.inertia.mass == 10.0 and joint.inertia.volume == 0.01


# --------------------------------------------------------------------------------------------------------
# the dynamics subcommand
# --------------------------------------------------------------------------------------------------------

CLI_Q, CLI_QD, CLI_QDD = (0.3, -0.4, 0.7, 1.1), (0.5, -1.2, 0.8, 2.0), (-1.5, 2.0, 0.5, -3.0)
CLI_CURRENT, CLI_GRAVITY = (0.2, -0.1, 0.05), (0.5, -0.3, -9.7)


def csv_(v) -> str:
    return ",".join(repr(float(x)) for x in v)


def run_dynamics_json(capsys, *args: str) -> dict:
    capsys.readouterr()
    assert main(["dynamics", str(REAR), *args, "--json"]) == 0
    out = capsys.readouterr()
    assert out.err == ""
    return json.loads(out.out)


def test_cli_dynamics_json_matches_the_model(legs, capsys):
    model = legs["rear"]
    res = run_dynamics_json(capsys, "--rad", f"--q={csv_(CLI_Q)}", f"--qd={csv_(CLI_QD)}",
                            f"--qdd={csv_(CLI_QDD)}", f"--flow={csv_(CLI_CURRENT)}",
                            f"--gravity={csv_(CLI_GRAVITY)}")
    tau = np.array(res["tau"])
    parts = sum(np.array(res[k]) for k in ("inertial", "coriolis", "added_flow", "D", "G"))
    assert rel_err(parts, tau) < 1e-12
    ref = arr(model.inverse_dynamics(CLI_Q, CLI_QD, CLI_QDD, CLI_CURRENT, CLI_GRAVITY, 0.0))
    assert rel_err(tau, ref) < 1e-12
    assert rel_err(np.array(res["M"]), mass_matrix(model, np.array(CLI_Q))) < 1e-12
    assert rel_err(np.array(res["inertial"]), mass_matrix(model, np.array(CLI_Q)) @ np.array(CLI_QDD)) < 1e-12
    assert res["power"]["actuator"] == pytest.approx(float(tau @ np.array(CLI_QD)), rel=1e-12)
    p = res["power"]
    assert abs(p["added_flow"]) > 1e-3  # the CLI state is in a current: the relative-flow added mass works
    assert p["actuator"] == pytest.approx(p["kinetic_rate"] + p["potential_rate"] + p["water"] + p["added_flow"],
                                          rel=1e-10)


def test_cli_dynamics_degrees_and_defaults(legs, capsys):
    """Without --rad the angles are degrees; without --flow / --gravity the file's current (still water)
    and level gravity are used."""
    model = legs["rear"]
    deg = [np.degrees(v) for v in (CLI_Q, CLI_QD, CLI_QDD)]
    res = run_dynamics_json(capsys, f"--q={csv_(deg[0])}", f"--qd={csv_(deg[1])}", f"--qdd={csv_(deg[2])}")
    ref = arr(model.inverse_dynamics(CLI_Q, CLI_QD, CLI_QDD, ZERO3, G0, 0.0))
    assert rel_err(np.array(res["tau"]), ref) < 1e-12
    # the spaced spelling of a negative first value works too
    spaced = run_dynamics_json(capsys, "--q", csv_(-np.array(deg[0])), "--qd", csv_(deg[1]),
                               "--qdd", csv_(deg[2]))
    ref = arr(model.inverse_dynamics(-np.array(CLI_Q), CLI_QD, CLI_QDD, ZERO3, G0, 0.0))
    assert rel_err(np.array(spaced["tau"]), ref) < 1e-12


def test_cli_dynamics_prints_no_negative_zero(capsys):
    rest = ("--q=0,0,0,0", "--qd=0,0,0,0", "--qdd=0,0,0,0")
    assert main(["dynamics", str(REAR), *rest]) == 0
    text = capsys.readouterr().out
    res = run_dynamics_json(capsys, *rest)
    values = [v for k in ("tau", "inertial", "coriolis", "added_flow", "D", "G") for v in res[k]]
    values += list(res["power"].values())
    assert all(math.copysign(1.0, v) > 0 for v in values if v == 0.0), res
    assert " -0," not in text and " -0\n" not in text and " -0 " not in text, text


def test_cli_dynamics_text_output(capsys):
    assert main(["dynamics", str(REAR), "--rad", f"--q={csv_(CLI_Q)}", f"--qd={csv_(CLI_QD)}",
                 f"--qdd={csv_(CLI_QDD)}"]) == 0
    out = capsys.readouterr().out
    for name in ("hip_yaw", "hip_pitch", "knee", "roll", "tau", "coriolis", "power"):
        assert name in out


def cli_dynamics(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    return subprocess.run([sys.executable, "-m", "crabster_plan", "dynamics", str(REAR), *args], cwd=ROOT,
                          env=env, capture_output=True, text=True, timeout=120)


OK_ARGS = {"--q": "0,0,0,0", "--qd": "0,0,0,0", "--qdd": "0,0,0,0"}


@pytest.mark.parametrize("option, value, needle", [
    ("--q", "0,0,0", "4"),
    ("--qd", "0,0,0,0,0", "4"),
    ("--qdd", "0,x,0,0", "'0,x,0,0'"),
    ("--q", "1,2,three,4", "number"),
    ("--qd", "nan,0,0,0", "finite"),
    ("--flow", "1,0", "3"),
    ("--gravity", "0,0,g", "number"),
])
def test_cli_dynamics_bad_input_is_one_line(option, value, needle):
    args = dict(OK_ARGS)
    args[option] = value
    proc = cli_dynamics(*[f"{k}={v}" for k, v in args.items()])
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("crabster-plan: error: "), lines[0]
    assert option in lines[0] and needle in lines[0], lines[0]
    assert proc.stdout == ""
