"""Forward simulation (MODEL.md §7) against physical properties: the energy balance

    actuator work = change of (kinetic + potential) energy + energy taken by the water

along a driven motion of the rear leg (gravity on, still water and a current) for every integrator, a coast
down that only loses kinetic energy to the water, an equilibrium that stays put, and agreement between the
integrators. Tolerances are relative to the largest energy in play:

- cvodes (rtol = atol = 1e-10) and Radau collocation: 1e-7;
- rk4 (20 fixed steps per interval): 1e-5 for the balance, 1e-5 for the states against cvodes.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from crabster_plan import LegModel, load_robot
from crabster_plan.motion.simulate import METHODS, simulate

ROOT = Path(__file__).resolve().parents[2]
REAR = ROOT / "problems" / "robots" / "cr6000_rear_leg.yaml"
G0 = np.array([0.0, 0.0, -9.80665])
ZERO3 = np.zeros(3)
Q0 = np.array([0.2, 0.3, -0.6, 0.4])
BALANCE_TOL = {"cvodes": 1e-7, "collocation": 1e-7, "rk4": 1e-5}
FLOWS = {"still": (0.0, 0.0, 0.0), "current": (0.35, -0.15, 0.05)}


@pytest.fixture(scope="module")
def model() -> LegModel:
    return LegModel(load_robot(REAR))


def energies(model: LegModel, res, gravity) -> tuple[np.ndarray, np.ndarray]:
    E = np.array([[float(v) for v in model.energy(res.q[:, k], res.qd[:, k], gravity)]
                  for k in range(res.t.size)])
    return E[:, 0], E[:, 1]


def torque_history(model: LegModel, t: np.ndarray) -> np.ndarray:
    """Hold the start pose against gravity and buoyancy, plus smooth swings of a few N m."""
    G = np.array(model.dynamics_terms(Q0, np.zeros(4), np.zeros(4), ZERO3, G0, 0.0)[4]).ravel()
    swing = np.vstack([60 * np.sin(2 * math.pi * t), 30 * np.sin(math.pi * t) ** 2,
                       -20 * np.sin(3 * t), 1.5 * np.cos(2 * t) - 1.5])
    return G[:, None] + swing


@pytest.fixture(scope="module")
def driven(model):
    """Simulations of the driven leg, {(flow, method): result}, 1 s in 20 intervals."""
    t = np.linspace(0.0, 1.0, 21)
    tau = torque_history(model, t)
    return {(f, m): simulate(model, t, tau, Q0, np.zeros(4), flow=FLOWS[f], gravity=G0, method=m)
            for f in FLOWS for m in METHODS}


@pytest.mark.parametrize("flow", list(FLOWS))
@pytest.mark.parametrize("method", list(METHODS))
def test_energy_balance_of_a_driven_motion(model, driven, flow, method):
    res = driven[(flow, method)]
    T, V = energies(model, res, G0)
    residual = res.work_actuator - (T - T[0]) - (V - V[0]) - res.work_water
    scale = max(np.abs(res.work_actuator).max(), np.abs(T).max(), np.abs(V - V[0]).max(),
                np.abs(res.work_water).max())
    assert np.abs(residual).max() < BALANCE_TOL[method] * scale, (np.abs(residual).max(), scale)
    # the motion is a real one: the joints move and the water takes a noticeable share
    assert np.ptp(res.q, axis=1).min() > 0.05
    assert res.work_water[-1] > 1e-3 * scale
    if flow == "still":
        # in still water drag only takes energy (lift does no work): work_water never decreases
        assert np.all(np.diff(res.work_water) >= -1e-9 * scale)
    np.testing.assert_array_equal(res.tau, torque_history(model, res.t))
    assert res.work_actuator[0] == 0.0 and res.work_water[0] == 0.0


@pytest.mark.parametrize("flow", list(FLOWS))
def test_integrators_agree(driven, flow):
    ref = driven[(flow, "cvodes")]
    for method, tol in (("collocation", 1e-7), ("rk4", 1e-5)):
        res = driven[(flow, method)]
        for a, b in ((res.q, ref.q), (res.qd, ref.qd)):
            assert np.abs(a - b).max() < tol * max(1.0, np.abs(b).max()), method
        assert np.abs(res.work_actuator - ref.work_actuator).max() < tol * np.abs(ref.work_actuator).max()


def test_current_changes_the_motion(driven):
    still, current = driven[("still", "cvodes")], driven[("current", "cvodes")]
    assert np.abs(still.q[:, -1] - current.q[:, -1]).max() > 1e-3


def test_coast_down_only_loses_kinetic_energy(model):
    """No torque, no gravity, still water: the leg (and its entrained water) coasts to a stop; its kinetic
    energy never rises, and what it loses is exactly what the water took."""
    t = np.linspace(0.0, 2.0, 201)
    qd0 = np.array([1.2, -0.8, 1.5, 3.0])
    res = simulate(model, t, np.zeros((4, t.size)), Q0, qd0, flow=ZERO3, gravity=ZERO3, method="cvodes")
    T, V = energies(model, res, ZERO3)
    assert np.all(V == 0.0)
    assert np.all(res.work_actuator == 0.0)
    assert np.all(np.diff(T) <= 1e-10 * T[0]), np.diff(T).max()
    assert T[-1] < 0.5 * T[0]  # it really slows down
    np.testing.assert_allclose(res.work_water, T[0] - T, rtol=0, atol=1e-8 * T[0])


def test_equilibrium_stays_put(model):
    """Holding torque = G(q0) at rest in still water: nothing moves (drag is zero at rest)."""
    t = np.linspace(0.0, 1.0, 6)
    G = np.array(model.dynamics_terms(Q0, np.zeros(4), np.zeros(4), ZERO3, G0, 0.0)[4]).ravel()
    assert np.abs(G).max() > 10.0
    for method in METHODS:
        res = simulate(model, t, np.repeat(G[:, None], t.size, axis=1), Q0, np.zeros(4), gravity=G0,
                       method=method)
        assert np.abs(res.q - Q0[:, None]).max() < 1e-9, method
        assert np.abs(res.qd).max() < 1e-9, method
        # without the holding torque it falls
        res = simulate(model, t, np.zeros((4, t.size)), Q0, np.zeros(4), gravity=G0, method=method)
        assert np.abs(res.q[:, -1] - Q0).max() > 0.05


def test_bad_arguments(model):
    t = np.linspace(0.0, 1.0, 5)
    with pytest.raises(ValueError, match="unknown simulation method"):
        simulate(model, t, np.zeros((4, 5)), Q0, np.zeros(4), method="euler")
    with pytest.raises(ValueError, match="increasing"):
        simulate(model, t[::-1], np.zeros((4, 5)), Q0, np.zeros(4))
    with pytest.raises(ValueError, match="shape"):
        simulate(model, t, np.zeros((4, 4)), Q0, np.zeros(4))
