"""TOPP-RA retiming with the exact underwater torque model (crabster_plan.motion.retime; MODEL.md §8-9).

References are independent of toppra and of the code under test:

- a single link turning about its end, ``I thdd + kappa thd|thd| = tau``, ``|tau| <= tau_m``, rest to rest over
  ``Theta``: the minimum time is bang-bang with one switch. With ``w = thd^2`` the branches are
  ``w = (tau_m/kappa)(1 - exp(-2 kappa th / I))`` (accelerating) and
  ``w = (tau_m/kappa)(exp(2 kappa (Theta - th) / I) - 1)`` (braking), which meet at ``r^2 = kappa w / tau_m =
  tanh(kappa Theta / I)``; integrating ``dt = I dthd / (+-tau_m - kappa thd^2)`` on each branch gives
  ``T = I / sqrt(tau_m kappa) (atanh r + atan r)``. With ``kappa -> 0``: ``T = 2 sqrt(Theta I / tau_m)``.
  Strip theory (MODEL.md §5-6): ``kappa = rho C_D d L^4 / 8``, added inertia ``rho pi d^2/4 L^3/3``.
  Both are cross-checked by a plain RK4 integration of the two phase-plane branches.
- trapezoidal speed profile: ``T = Theta / v + v / A``.
- the torque-speed line ``|tau| <= S (1 - |thd| / w_nl)`` without water: ``thd = w_nl (1 - exp(-t / t_c))``,
  ``t_c = I w_nl / S``, symmetric braking, so ``T = 2 t_half`` with ``th(t_half) = Theta / 2``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from crabster_plan import LegModel, load_robot
from crabster_plan.io.errors import CrabsterError, RetimeError
from crabster_plan.motion.retime import RetimedTrajectory, canonical_coefficients, joint_path, retime
from crabster_plan.motion.trajectory import Trajectory

L, D, RHO, CD, MASS, TAU, THETA = 1.0, 0.1, 1000.0, 1.2, 10.0, 50.0, 1.0
NO_GRAVITY = (0.0, 0.0, 0.0)


def link_spec(water: bool = True, torque: float | None = TAU, actuator: dict | None = None) -> dict:
    """One revolute joint about z0, a link of length L along x1 (mass MASS, centre at mid-length)."""
    link = {"mass_kg": MASS, "com_m": [-L / 2, 0.0, 0.0], "inertia_kg_m2": [0.0, MASS * L * L / 12, MASS * L * L / 12],
            "segments": []}
    if water:
        link["segments"] = [{"from_m": [-L, 0.0, 0.0], "to_m": [0.0, 0.0, 0.0],
                             "section": {"shape": "circle", "diameter_m": D}, "drag": {"model": "constant", "C": CD}}]
    joint = {"name": "arm", "dh": {"a_m": L}, "link": link}
    if torque is not None:
        joint["limits"] = {"torque_N_m": torque}
    if actuator is not None:
        joint["actuator"] = actuator
    return {"name": "single_link", "fluid": {"density_kg_m3": RHO, "current_m_s": [0.0, 0.0, 0.0]},
            "legs": [{"name": "leg", "joints": [joint]}]}


@pytest.fixture(scope="module")
def link_models(tmp_path_factory):
    import yaml

    folder = tmp_path_factory.mktemp("retime_robots")
    cache: dict[str, LegModel] = {}

    def get(name: str, **kw) -> LegModel:
        if name not in cache:
            path = folder / f"{name}.yaml"
            path.write_text(yaml.safe_dump(link_spec(**kw), sort_keys=False), encoding="utf-8")
            cache[name] = LegModel(load_robot(path))
        return cache[name]

    return get


@pytest.fixture(scope="module")
def rear(model_cache) -> LegModel:
    return model_cache("cr6000_rear_leg.yaml")


def water_inertia() -> tuple[float, float]:
    """``I`` [kg m^2] (rigid + added) and ``kappa`` [kg m^2] of the link in water."""
    return MASS * L * L / 3 + RHO * math.pi * D * D / 4 * L**3 / 3, RHO * CD * D * L**4 / 8


def drag_bang_bang_time(I: float, kappa: float, tau: float, theta: float) -> float:
    r = math.sqrt(math.tanh(kappa * theta / I))
    return I / math.sqrt(tau * kappa) * (math.atanh(r) + math.atan(r))


def rk4_phase_plane_time(I: float, kappa: float, tau: float, theta: float, steps: int = 20000) -> float:
    """Minimum time by integrating the accelerating branch forward and the braking branch backward in time (RK4)
    and joining them where their speeds meet."""

    def branch(sign: float):
        # accelerating: thdd = (tau - kappa w^2)/I; braking run backwards in time: the same with the drag helping
        def f(y):
            return np.array([y[1], (tau - sign * kappa * y[1] * y[1]) / I])

        h = 4 * math.sqrt(theta * I / tau) / steps
        ys, ts = [np.zeros(2)], [0.0]
        while ys[-1][0] < theta:
            y = ys[-1]
            k1 = f(y)
            k2 = f(y + h / 2 * k1)
            k3 = f(y + h / 2 * k2)
            k4 = f(y + h * k3)
            ys.append(y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
            ts.append(ts[-1] + h)
        Y = np.array(ys)
        return Y[:, 0], Y[:, 1], np.array(ts)

    th_a, w_a, t_a = branch(1.0)
    th_b, w_b, t_b = branch(-1.0)  # distance from the goal, speed, time before the end
    grid = np.linspace(0.0, theta, 20001)
    gap = np.interp(grid, th_a, w_a) - np.interp(theta - grid, th_b, w_b)
    k = int(np.argmax(gap >= 0))
    th = grid[k - 1] - gap[k - 1] * (grid[k] - grid[k - 1]) / (gap[k] - gap[k - 1])
    return float(np.interp(th, th_a, t_a) + np.interp(theta - th, th_b, t_b))


# ---- (a) single link in water -------------------------------------------------------------------------------
def test_closed_forms_agree_with_phase_plane_integration():
    I, kappa = water_inertia()
    assert rk4_phase_plane_time(I, kappa, TAU, THETA) == pytest.approx(drag_bang_bang_time(I, kappa, TAU, THETA),
                                                                          rel=2e-4)
    assert rk4_phase_plane_time(3.0, 0.0, TAU, THETA) == pytest.approx(2 * math.sqrt(THETA * 3.0 / TAU), rel=2e-4)


def test_link_in_water_converges_to_the_phase_plane_optimum_from_above(link_models):
    model = link_models("water")
    I, kappa = water_inertia()
    T_ref = drag_bang_bang_time(I, kappa, TAU, THETA)  # 0.79301 s
    durations = []
    for N in (100, 300, 1000):
        res = retime(model, [[0.0, THETA]], gravity=NO_GRAVITY, gridpoints=N)
        assert res.valid, res.reasons
        assert res.torque_ratio[0] <= 1 + 1e-6  # the torque is affine in s on each interval here: exact
        durations.append(res.duration)
    assert durations[0] > durations[1] > durations[2] > T_ref
    assert durations[2] == pytest.approx(T_ref, rel=1e-3)  # measured: +0.077 % at N = 1000
    # first order in the grid step: the error shrinks with 1/N
    errors = np.array(durations) - T_ref
    assert errors[0] / errors[2] == pytest.approx(10.0, rel=0.05)


# ---- (b) without water: bang-bang and trapezoid --------------------------------------------------------------
def test_without_water_the_link_is_bang_bang(link_models):
    model = link_models("dry", water=False)
    res = retime(model, [[0.0, THETA]], gravity=NO_GRAVITY, gridpoints=200)
    I = MASS * L * L / 3
    assert res.duration == pytest.approx(2 * math.sqrt(THETA * I / TAU), rel=1e-6)  # 0.51640 s
    assert res.valid and res.torque_ratio[0] == pytest.approx(1.0, abs=1e-6)
    # the profile is the triangle: peak speed sqrt(tau Theta / I) at mid-path
    assert np.max(res.trajectory.qd) == pytest.approx(math.sqrt(TAU * THETA / I), rel=1e-6)


def test_velocity_and_acceleration_limits_give_the_trapezoid(link_models):
    model = link_models("free", water=False, torque=None)
    v, A = 0.8, 2.0
    res = retime(model, [[0.0, THETA]], gravity=NO_GRAVITY, gridpoints=500, velocity_limits=[v],
                 acceleration_limits=[A])
    assert res.duration == pytest.approx(THETA / v + v / A, rel=1e-3)  # 1.65 s
    assert res.valid
    assert res.speed_ratio[0] == pytest.approx(1.0, abs=1e-6)
    assert res.acceleration_ratio[0] == pytest.approx(1.0, abs=1e-6)


def test_torque_speed_envelope(link_models):
    act = {"gear_ratio": 100.0, "efficiency": 1.0, "motor_peak_torque_N_m": TAU / 100,
           "motor_continuous_torque_N_m": TAU / 200, "motor_no_load_speed_rpm": 3000.0}
    model = link_models("motor", water=False, torque=None, actuator=act)
    S, w_nl, I = TAU, 3000.0 * 2 * math.pi / 60 / 100, MASS * L * L / 3
    tc = I * w_nl / S

    def theta_of(t):
        return w_nl * (t - tc * (1 - math.exp(-t / tc)))

    lo, hi = 0.0, 10.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if theta_of(mid) < THETA / 2 else (lo, mid)
    T_ref = 2 * lo  # 0.6487 s, vs 0.5164 s for the bare torque limit
    res = retime(model, [[0.0, THETA]], gravity=NO_GRAVITY, gridpoints=400)
    assert res.valid, res.reasons
    assert res.envelope_ratio[0] <= 1 + 1e-3
    assert T_ref <= res.duration <= T_ref * 1.005
    free = retime(model, [[0.0, THETA]], gravity=NO_GRAVITY, gridpoints=400, envelope=False)
    assert free.duration < T_ref and free.envelope_ratio[0] > 1.1  # the bare limit would break the envelope


# ---- (c) canonical coefficients are exact in still water ------------------------------------------------------
def test_canonical_coefficients_reproduce_inverse_dynamics(rear):
    rng = np.random.default_rng(7)
    g = (0.0, 0.0, -9.80665)
    for _ in range(3):
        path = joint_path(np.radians(rng.uniform(-40, 40, (rear.n, 5))))
        ss = np.sort(rng.uniform(0, 1, 40))
        a, b, c = canonical_coefficients(rear, path, ss, g)
        sd, u = rng.uniform(0, 3, ss.size), rng.uniform(-5, 5, ss.size)
        qs, qss = path(ss, 1).T, path(ss, 2).T
        tau = rear.batched("inverse_dynamics")(path(ss).T, qs * sd, qs * u + qss * sd**2, np.zeros(3), g, 0.0)[0]
        lhs = (a * u[:, None] + b * (sd**2)[:, None] + c).T
        assert np.max(np.abs(lhs - tau)) <= 1e-9 * max(1.0, np.max(np.abs(tau)))


def test_agrees_with_toppra_stock_torque_constraint_and_desired_duration(rear):
    """A second method: toppra's own JointTorqueConstraint with a per-grid-point inverse-dynamics callback, its
    own forward pass and TOPPRAsd; the durations agree (measured: 1e-7 and 4e-6 relative)."""
    import toppra.algorithm as ta
    import toppra.constraint as tc

    from crabster_plan.motion.retime import ArrayConstraint, RetimeLimits, torque_rows

    knots = np.radians([[-20.0, 0.0, 25.0], [10.0, 30.0, 5.0], [-40.0, -20.0, -50.0], [0.0, 60.0, 90.0]])
    g, N = np.array([0.0, 0.0, -9.80665]), 300
    f = rear.compiled("inverse_dynamics")

    def inv_dyn(q, qd, qdd):
        return np.asarray(f(q, qd, qdd, np.zeros(3), g, 0.0)).ravel()

    lim = np.array([j.torque_limit for j in rear.leg.joints])
    vel = np.array([j.velocity_limit for j in rear.leg.joints])
    path, ss = joint_path(knots), np.linspace(0.0, 1.0, N + 1)
    stock = ta.TOPPRA([tc.JointVelocityConstraint(vel),
                       tc.JointTorqueConstraint(inv_dyn, np.vstack([-lim, lim]).T, np.zeros(rear.n),
                                                discretization_scheme=tc.DiscretizationType.Interpolation)],
                      path, gridpoints=ss, solver_wrapper="seidel")
    _, sd, _ = stock.compute_parameterization(0.0, 0.0)
    ours = retime(rear, knots, gridpoints=N, envelope=False)
    assert ours.duration == pytest.approx(np.sum(2 * np.diff(ss) / (sd[1:] + sd[:-1])), rel=1e-5)

    a, b, c = canonical_coefficients(rear, path, ss, g)
    sd_alg = ta.TOPPRAsd([tc.JointVelocityConstraint(vel), ArrayConstraint(*torque_rows(a, b, c,
                                                                                      RetimeLimits.of(rear)))],
                         path, gridpoints=ss, solver_wrapper="seidel")
    sd_alg.set_desired_duration(1.5 * ours.duration)
    _, sd2, _ = sd_alg.compute_parameterization(0.0, 0.0)
    slow = retime(rear, knots, gridpoints=N, envelope=False, duration=1.5 * ours.duration)
    assert np.max(np.abs(sd2**2 - slow.sd**2)) <= 1e-3 * np.max(slow.sd**2)


# ---- (d) current: iteration converges, fine-grid check passes --------------------------------------------------
def test_current_iteration_converges_and_the_check_passes(rear):
    knots = np.radians([[-20.0, 0.0, 25.0], [10.0, 30.0, 5.0], [-40.0, -20.0, -50.0], [0.0, 60.0, 90.0]])
    still = retime(rear, knots, gridpoints=400, envelope=False)
    res = retime(rear, knots, flow=(0.3, 0.1, 0.0), gridpoints=400, envelope=False)
    assert len(res.durations) >= 3
    assert abs(res.durations[-1] - res.durations[-2]) <= 1e-4 * res.durations[-1]
    assert res.valid, res.reasons
    assert np.nanmax(res.torque_ratio) <= 1 + 1e-3
    assert np.nanmax(res.speed_ratio) <= 1 + 1e-3
    assert res.duration != pytest.approx(still.duration, rel=1e-3)  # the current matters
    # the excess used in the last solve is the current's drag along the final profile
    from crabster_plan.motion.retime import current_excess

    e = current_excess(rear, res.trajectory.path, res.s, res.sd, (0.3, 0.1, 0.0))
    assert np.max(np.abs(e - res.excess)) <= 0.01 * np.max(np.abs(res.excess))


def test_envelope_and_prescribed_duration_on_the_rear_leg(rear):
    knots = np.radians([[-20.0, 25.0], [10.0, 5.0], [-40.0, -50.0], [0.0, 90.0]])
    fast = retime(rear, knots, gridpoints=300)
    assert fast.valid, fast.reasons
    assert np.nanmax(fast.envelope_ratio) <= 1 + 1e-3
    slow = retime(rear, knots, gridpoints=300, duration=1.5 * fast.duration)
    assert slow.valid and slow.trajectory.duration == pytest.approx(1.5 * fast.duration, rel=1e-9)
    assert np.nanmax(slow.torque_ratio) < np.nanmax(fast.torque_ratio)
    with pytest.raises(RetimeError, match="shorter than the fastest"):
        retime(rear, knots, gridpoints=300, duration=0.5 * fast.duration)


def test_retimed_trajectory_is_exact_between_knots(rear):
    knots = np.radians([[-20.0, 25.0], [10.0, 5.0], [-40.0, -50.0], [0.0, 90.0]])
    res = retime(rear, knots, gridpoints=200, envelope=False)
    traj = res.trajectory
    assert isinstance(traj, RetimedTrajectory)
    q, qd, qdd = traj.sample(traj.t)
    assert np.allclose(q, traj.q) and np.allclose(qd, traj.qd) and np.allclose(qdd[:, :-1], traj.qdd[:, :-1])
    assert np.allclose(traj.q[:, 0], knots[:, 0]) and np.allclose(traj.q[:, -1], knots[:, -1])
    assert np.allclose(traj.qd[:, [0, -1]], 0.0)
    out = traj.resample(0.01)
    assert isinstance(out, Trajectory) and out.t[-1] == pytest.approx(traj.duration)
    # the controller-rate samples respect the limits as well
    tau = rear.batched("inverse_dynamics")(out.q, out.qd, out.qdd, np.zeros(3), (0, 0, -9.80665), 0.0)[0]
    lim = np.array([j.torque_limit for j in rear.leg.joints])
    assert np.max(np.abs(tau) / lim[:, None]) <= 1 + 1e-3


# ---- (e) infeasible path ----------------------------------------------------------------------------------------
def test_a_path_the_actuator_cannot_hold_names_the_joint(link_models):
    # gravity in the plane of the link: holding it horizontal takes m g L / 2 = 49 N m > 30 N m
    model = link_models("weak", water=False, torque=30.0)
    with pytest.raises(RetimeError, match=r"joint arm cannot hold the path at s = 0\.000") as err:
        retime(model, [[0.0, 1.0]], gravity=(0.0, -9.80665, 0.0), gridpoints=100)
    assert isinstance(err.value, CrabsterError)
    assert "49.0 N m" in str(err.value) and "30.0 N m" in str(err.value)
    # the same link, hanging (q = -90 deg) and swung only near the vertical, is fine
    ok = retime(model, [[-math.pi / 2, -math.pi / 2 + 0.3]], gravity=(0.0, -9.80665, 0.0), gridpoints=100)
    assert ok.valid


def test_bad_paths_are_rejected(link_models):
    model = link_models("water")
    with pytest.raises(RetimeError, match="coincide"):
        retime(model, [[0.0, 0.0, 1.0]], gravity=NO_GRAVITY)
    with pytest.raises(RetimeError, match="the path has 2 joints"):
        retime(model, [[0.0, 1.0], [0.0, 1.0]], gravity=NO_GRAVITY)
