"""A leg's model as named CasADi functions: the one place the equations become callables.

Every consumer (command line, posture study, benchmarks, later the NLP and TOPP-RA) calls these functions;
none re-derives an equation. Each function exists as an SX ``ca.Function`` (for building bigger graphs),
a compiled native version (:func:`~crabster_plan.model.compiled.compile_function`) and a batched evaluator over
many states.
"""

from __future__ import annotations

from functools import cached_property

import casadi as ca
import numpy as np

from crabster_plan.model.compiled import Batched, cached_by_source, compile_by_source, prefetch, shared, source_key
from crabster_plan.model.constants import GRAVITY
from crabster_plan.model.environment import CurrentProfile, WaterColumn
from crabster_plan.model.robot import Leg, Robot

from . import dynamics as dyn
from .hydrodynamics import RECOMMENDED, Quadrature, base_excess, leg_hydrodynamics
from .inertia import LinkInertia, link_inertia
from .kinematics import forward_kinematics, wrenches_to_torques

FLUID_OUTPUTS = ("tau_drag", "tau_lift", "tau_fluid", "D", "force_body", "moment_body")
TERM_OUTPUTS = ("tau", "inertial", "coriolis", "D", "G", "tau_drag", "tau_lift", "added_flow")
POWER_OUTPUTS = ("actuator", "water", "kinetic_rate", "potential_rate", "added_flow")
# compiled from their graphs after common-subexpression elimination (:func:`~crabster_plan.model.compiled.shared`),
# which leaves their outputs bit-identical (tests/model/test_compiled.py). Not inverse_dynamics: its one RNEA pass
# with both qd and qdd has terms such as ``qd (qd c) - (qdd s + qd (qd c))`` that cancel exactly once merged,
# which moves a few outputs in the last bit (<= 7e-16 relative)
SHARED = ("fluid_torque", "dynamics_terms", "added_flow")


class LegModel:
    """The model of one leg of ``robot`` with a chosen quadrature.

    Function ``fluid_torque(q[n], qd[n], flow[3], eps) -> tau_drag, tau_lift, tau_fluid, D, force_body,
    moment_body``: ``q`` [rad|m], ``qd`` [rad/s|m/s], ``flow`` the water velocity relative to the body in the
    body frame [m/s], ``eps`` the speed smoothing [m/s] (0 = exact). Torques [N m] are those the water exerts
    on the joints, ``D = -tau_fluid`` (eq. (20)); force [N] and moment [N m, about the body origin] are the
    leg's net hydrodynamic wrench in the body frame.

    ``water`` gives the current's profile over the seabed (:class:`~crabster_plan.model.environment.WaterColumn`;
    None: uniform); ``flow`` is then the relative flow at the profile's reference height. ``still_water`` promises
    that ``flow`` will be zero: the relative-flow added mass, identically zero then, is left out of the graphs
    (an NLP of a problem in still water is smaller and compiles faster; its verification uses a full model).
    """

    def __init__(self, robot: Robot, leg: str | Leg | None = None, quadrature: Quadrature = RECOMMENDED,
                 density: float | None = None, water: WaterColumn | None = None, still_water: bool = False) -> None:
        self.robot = robot
        self.leg = leg if isinstance(leg, Leg) else robot.leg(leg)
        self.quadrature = quadrature
        self.water = water
        self.still_water = still_water
        self._profiled: dict[tuple, ca.Function] = {}
        self.rho = robot.fluid.density if density is None else density
        self.n = self.leg.dof
        self._compiled: dict[str, ca.Function] = {}
        self._batched: dict[str, Batched] = {}

    @property
    def tag(self) -> str:
        safe = "".join(c if c.isalnum() else "_" for c in f"{self.robot.name}_{self.leg.name}")
        return safe

    @cached_property
    def fluid_torque(self) -> ca.Function:
        return self._fluid_function(self.water)

    def _fluid_function(self, water, extra=()) -> ca.Function:
        n = self.n
        q, qd = ca.SX.sym("q", n), ca.SX.sym("qd", n)
        flow, eps = ca.SX.sym("flow", 3), ca.SX.sym("eps")
        h = leg_hydrodynamics(self.leg, self.rho, q, qd, flow, eps, self.quadrature, water=water)
        tf = h.tau_fluid
        suffix = "_profiled" if extra else ""
        return ca.Function(f"fluid_torque_{self.tag}{suffix}", [q, qd, flow, eps, *extra],
                           [h.tau_drag, h.tau_lift, tf, -tf, h.force_body, h.moment_body],
                           ["q", "qd", "flow", "eps", *(["water"] if extra else [])], list(FLUID_OUTPUTS))

    def profiled(self, name: str, profile: CurrentProfile) -> ca.Function:
        """``fluid_torque``, ``inverse_dynamics`` or ``moving_base_dynamics`` (``name``) in a water column given as
        one more input, ``water[7]`` = (the current at the profile's reference height [m/s], the seabed's upward
        unit normal, the body origin's height above the seabed [m]), all in the body frame: for problems whose body
        pose is a variable (stances, gaits). ``flow`` stays the relative flow at the reference height."""
        key = (name, profile)
        if key not in self._profiled:
            w = ca.SX.sym("water", 7)
            water = WaterColumn(profile, w[0:3], w[3:6], w[6])
            build = {"fluid_torque": self._fluid_function, "inverse_dynamics": self._inverse_function,
                     "moving_base_dynamics": self._moving_base_function}[name]
            self._profiled[key] = build(water, (w,))
        return self._profiled[key]

    # ---- dynamics (MODEL.md §6-7) -------------------------------------------------------------------------
    @cached_property
    def inertias(self) -> list[LinkInertia]:
        """Per link: rigid body, buoyancy and strip-theory added mass (:mod:`.inertia`)."""
        return [link_inertia(j, self.rho) for j in self.leg.joints]

    def _sym(self):
        n = self.n
        return (ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qdd", n), ca.SX.sym("flow", 3),
                ca.SX.sym("gravity", 3), ca.SX.sym("eps"))

    def _added_flow(self, fr, q, qd, flow, water=None):
        """The added-mass loads of the relative flow (:func:`.dynamics.added_mass_flow`), base frame; ``water``
        defaults to the model's own water column."""
        if self.still_water:
            return ca.SX.zeros(self.n)
        u = ca.mtimes(ca.DM(np.array(self.leg.base_rotation)).T, flow)
        water = self.water if water is None else water
        return dyn.added_mass_flow(self.leg, self.rho, fr, q, qd, u, base_excess(self.leg, water))

    def _terms(self, q, qd, qdd, flow, gravity, eps):
        fr = forward_kinematics(self.leg, q)
        inertial = dyn.rnea_inertial(self.leg, self.inertias, fr, ca.SX.zeros(self.n), qdd)
        h = dyn.rnea_inertial(self.leg, self.inertias, fr, qd, ca.SX.zeros(self.n))
        A = self._added_flow(fr, q, qd, flow)
        hyd = leg_hydrodynamics(self.leg, self.rho, q, qd, flow, eps, self.quadrature, frames=fr, water=self.water)
        G = dyn.gravity_buoyancy(self.leg, self.inertias, fr, self.rho, dyn.base_gravity(self.leg, gravity))
        return fr, inertial, h, A, hyd, G

    @cached_property
    def inverse_dynamics(self) -> ca.Function:
        """``inverse_dynamics(q, qd, qdd, flow, gravity, eps) -> tau`` [N m], eq. (1): one RNEA pass plus the
        added-mass loads of the relative flow."""
        return self._inverse_function(self.water)

    def _inverse_function(self, water, extra=()) -> ca.Function:
        q, qd, qdd, flow, g, eps = self._sym()
        fr = forward_kinematics(self.leg, q)
        tau = dyn.rnea_inertial(self.leg, self.inertias, fr, qd, qdd) + self._added_flow(fr, q, qd, flow, water)
        hyd = leg_hydrodynamics(self.leg, self.rho, q, qd, flow, eps, self.quadrature, frames=fr, water=water)
        G = dyn.gravity_buoyancy(self.leg, self.inertias, fr, self.rho, dyn.base_gravity(self.leg, g))
        suffix = "_profiled" if extra else ""
        return ca.Function(f"inverse_dynamics_{self.tag}{suffix}", [q, qd, qdd, flow, g, eps, *extra],
                           [tau - hyd.tau_fluid + G],
                           ["q", "qd", "qdd", "flow", "gravity", "eps", *(["water"] if extra else [])], ["tau"])

    @cached_property
    def moving_base_dynamics(self) -> ca.Function:
        """``moving_base_dynamics(q, qd, qdd, flow, gravity, eps, body_acc, body_omega, body_alpha) -> tau,
        momentum_force, momentum_moment``: eq. (1) on a body that accelerates and turns (a walking robot's), body
        frame like ``flow`` and ``gravity``: ``body_acc`` [m/s^2] the body origin's acceleration, ``body_omega``
        [rad/s] and ``body_alpha`` [rad/s^2] its angular velocity and acceleration enter the Newton-Euler pass as
        the leg base's motion (:func:`.dynamics.rnea_wrenches`); ``tau`` [N m] the joint torques, and the rate of
        the leg's momentum (links and entrained water) [N, N m about the body origin], which the body supplies
        beyond the leg's external loads (:func:`.dynamics.base_wrench`). At rest (zero body motion) ``tau`` is
        :attr:`inverse_dynamics`."""
        return self._moving_base_function(self.water)

    def _moving_base_function(self, water, extra=()) -> ca.Function:
        q, qd, qdd, flow, g, eps = self._sym()
        a, w, al = ca.SX.sym("body_acc", 3), ca.SX.sym("body_omega", 3), ca.SX.sym("body_alpha", 3)
        Rb = ca.DM(np.array(self.leg.base_rotation))
        pb = ca.DM(np.array(self.leg.base_xyz))
        a_base = a + ca.cross(al, pb) + ca.cross(w, ca.cross(w, pb))  # the leg base, a point of the body
        base = (ca.mtimes(Rb.T, a_base), ca.mtimes(Rb.T, w), ca.mtimes(Rb.T, al))
        fr = forward_kinematics(self.leg, q)
        forces, moments = dyn.rnea_wrenches(self.leg, self.inertias, fr, qd, qdd, base)
        tau = wrenches_to_torques(self.leg, fr, forces, moments) + self._added_flow(fr, q, qd, flow, water)
        hyd = leg_hydrodynamics(self.leg, self.rho, q, qd, flow, eps, self.quadrature, frames=fr, water=water)
        G = dyn.gravity_buoyancy(self.leg, self.inertias, fr, self.rho, dyn.base_gravity(self.leg, g))
        F, M = dyn.base_wrench(fr, forces, moments)
        F_b = ca.mtimes(Rb, F)
        M_b = ca.mtimes(Rb, M) + ca.cross(pb, F_b)
        suffix = "_profiled" if extra else ""
        return ca.Function(f"moving_base_dynamics_{self.tag}{suffix}", [q, qd, qdd, flow, g, eps, a, w, al, *extra],
                           [tau - hyd.tau_fluid + G, F_b, M_b],
                           ["q", "qd", "qdd", "flow", "gravity", "eps", "body_acc", "body_omega", "body_alpha",
                            *(["water"] if extra else [])],
                           ["tau", "momentum_force", "momentum_moment"])

    @cached_property
    def dynamics_terms(self) -> ca.Function:
        """The separate terms of eq. (1): ``tau = inertial + coriolis + added_flow + D + G`` with
        ``inertial = M qdd``, ``coriolis = C qd`` (the leg's own motion), ``added_flow`` the added-mass loads of
        the relative flow (gyroscopic and Munk, :func:`.dynamics.added_mass_flow`; zero in still water),
        ``D = -(tau_drag + tau_lift)``."""
        q, qd, qdd, flow, g, eps = self._sym()
        _fr, inertial, h, A, hyd, G = self._terms(q, qd, qdd, flow, g, eps)
        D = -hyd.tau_fluid
        return ca.Function(f"dynamics_terms_{self.tag}", [q, qd, qdd, flow, g, eps],
                           [inertial + h + A + D + G, inertial, h, D, G, hyd.tau_drag, hyd.tau_lift, A],
                           ["q", "qd", "qdd", "flow", "gravity", "eps"], list(TERM_OUTPUTS))

    @cached_property
    def added_flow(self) -> ca.Function:
        """``added_flow(q, qd, flow) -> tau_A`` [N m]: the added-mass loads of the relative flow the joints must
        add (:func:`.dynamics.added_mass_flow`; zero in still water)."""
        q, qd, _qdd, flow, _g, _eps = self._sym()
        fr = forward_kinematics(self.leg, q)
        return ca.Function(f"added_flow_{self.tag}", [q, qd, flow], [self._added_flow(fr, q, qd, flow)],
                           ["q", "qd", "flow"], ["tau_A"])

    @cached_property
    def weight_wrench(self) -> ca.Function:
        """``weight_wrench(q, gravity) -> force_body, moment_body`` [N, N m]: the links' gravity (at the centres
        of mass) and buoyancy (at the centres of buoyancy) as one wrench in the body frame, about the body
        origin; what the leg's weight in water loads the body or the ground with (MODEL.md §6)."""
        q, g = ca.SX.sym("q", self.n), ca.SX.sym("gravity", 3)
        fr = forward_kinematics(self.leg, q)
        Rb = ca.DM(np.array(self.leg.base_rotation))
        pb = ca.DM(np.array(self.leg.base_xyz))
        F, M = ca.SX.zeros(3), ca.SX.zeros(3)
        for j, li in enumerate(self.inertias, start=1):
            pc = pb + ca.mtimes(Rb, fr.o[j] + ca.mtimes(fr.R[j], ca.DM(li.com)))
            pbuoy = pb + ca.mtimes(Rb, fr.o[j] + ca.mtimes(fr.R[j], ca.DM(li.cob)))
            Fg, Fb = li.mass * g, -self.rho * li.volume * g
            F = F + Fg + Fb
            M = M + ca.cross(pc, Fg) + ca.cross(pbuoy, Fb)
        return ca.Function(f"weight_wrench_{self.tag}", [q, g], [F, M], ["q", "gravity"],
                           ["force_body", "moment_body"])

    @cached_property
    def mass_matrix(self) -> ca.Function:
        """``mass_matrix(q) -> M, M_rigid, M_added`` [kg m^2 | kg m | kg]: ``sum_j J_j^T S_j J_j``."""
        q = ca.SX.sym("q", self.n)
        fr = forward_kinematics(self.leg, q)
        parts = [dyn.mass_matrix(self.leg, self.inertias, fr, p) for p in ("total", "rigid", "added")]
        return ca.Function(f"mass_matrix_{self.tag}", [q], parts, ["q"], ["M", "M_rigid", "M_added"])

    @cached_property
    def forward_dynamics(self) -> ca.Function:
        """``forward_dynamics(q, qd, tau, flow, gravity, eps) -> qdd`` [rad/s^2]: ``M^-1 (tau - C qd - D - G)``."""
        q, qd, tau, flow, g, eps = self._sym()
        fr = forward_kinematics(self.leg, q)
        h = dyn.rnea_inertial(self.leg, self.inertias, fr, qd, ca.SX.zeros(self.n)) + self._added_flow(fr, q, qd, flow)
        hyd = leg_hydrodynamics(self.leg, self.rho, q, qd, flow, eps, self.quadrature, frames=fr, water=self.water)
        G = dyn.gravity_buoyancy(self.leg, self.inertias, fr, self.rho, dyn.base_gravity(self.leg, g))
        M = dyn.mass_matrix(self.leg, self.inertias, fr)
        qdd = ca.solve(M, tau - h + hyd.tau_fluid - G)
        return ca.Function(f"forward_dynamics_{self.tag}", [q, qd, tau, flow, g, eps], [qdd],
                           ["q", "qd", "tau", "flow", "gravity", "eps"], ["qdd"])

    @cached_property
    def energy(self) -> ca.Function:
        """``energy(q, qd, gravity) -> kinetic, potential`` [J]: link and entrained-water kinetic energy,
        gravity-buoyancy potential (zero with all centres at the base origin)."""
        q, qd, _qdd, _flow, g, _eps = self._sym()
        fr = forward_kinematics(self.leg, q)
        T = dyn.kinetic_energy(self.leg, self.inertias, fr, qd)
        V = dyn.potential_energy(self.leg, self.inertias, fr, self.rho, dyn.base_gravity(self.leg, g))
        return ca.Function(f"energy_{self.tag}", [q, qd, g], [T, V], ["q", "qd", "gravity"],
                           ["kinetic", "potential"])

    @cached_property
    def power(self) -> ca.Function:
        """Instantaneous power flows [W] at ``(q, qd, qdd)``: ``actuator = tau . qd``, ``water = D . qd`` (what
        drag and lift take; >= 0 in still water), ``added_flow = tau_A . qd`` (the added mass of the relative flow;
        ``-dL2/dt``, no net work over a closed path), ``kinetic_rate = dT/dt`` (links and the water they entrain
        by their own motion), ``potential_rate = dV/dt``. They balance:
        ``actuator = kinetic_rate + potential_rate + water + added_flow``."""
        q, qd, qdd, flow, g, eps = self._sym()
        _fr, inertial, h, A, hyd, G = self._terms(q, qd, qdd, flow, g, eps)
        tau = inertial + h + A - hyd.tau_fluid + G
        fr = forward_kinematics(self.leg, q)
        T = dyn.kinetic_energy(self.leg, self.inertias, fr, qd)
        V = dyn.potential_energy(self.leg, self.inertias, fr, self.rho, dyn.base_gravity(self.leg, g))
        dT = ca.jtimes(T, ca.vertcat(q, qd), ca.vertcat(qd, qdd))
        dV = ca.jtimes(V, q, qd)
        return ca.Function(f"power_{self.tag}", [q, qd, qdd, flow, g, eps],
                           [ca.dot(tau, qd), -ca.dot(hyd.tau_fluid, qd), dT, dV, ca.dot(A, qd)],
                           ["q", "qd", "qdd", "flow", "gravity", "eps"], list(POWER_OUTPUTS))

    @cached_property
    def frames(self) -> ca.Function:
        """``frames(q) -> origins (3 x n+1), z_axes (3 x n+1)`` in the leg base frame [m]."""
        q = ca.SX.sym("q", self.n)
        fr = forward_kinematics(self.leg, q)
        return ca.Function(f"frames_{self.tag}", [q], [ca.horzcat(*fr.o), ca.horzcat(*[r[:, 2] for r in fr.R])],
                           ["q"], ["origins", "z_axes"])

    def source_key(self, what: str) -> str:
        """The cache's source key (:func:`~crabster_plan.model.compiled.source_key`) of a function ``what`` of
        this model: everything the model's functions are built from."""
        return source_key(what, (self.robot.name, self.leg, self.quadrature, self.water, self.still_water,
                                 self.rho))

    def compiled(self, name: str) -> ca.Function:
        """The native, disk-cached version of the function ``name`` (e.g. ``"fluid_torque"``); a warm cache
        loads it without building its graph."""
        if name not in self._compiled:
            self._compiled[name] = compile_by_source(self.source_key(name), lambda: self._to_compile(name),
                                                     f"{name} of {self.tag}")
        return self._compiled[name]

    def _to_compile(self, name: str) -> ca.Function:
        """The graph the library of ``name`` is generated from (:data:`SHARED`)."""
        f = getattr(self, name)
        return shared(f) if name in SHARED else f

    def prefetch(self, *names: str) -> None:
        """Start compiling the functions ``names`` on a spare core now (:func:`~crabster_plan.model.compiled.
        prefetch`): a command that will need them after its solve gets them compiled during it."""
        for name in names:
            if name not in self._compiled and not cached_by_source(self.source_key(name)):
                prefetch([self._to_compile(name)], f"{name} of {self.tag}")

    def batched(self, name: str) -> Batched:
        """Batched evaluation of the compiled function ``name``: inputs with one column per state."""
        if name not in self._batched:
            self._batched[name] = Batched(self.compiled(name))
        return self._batched[name]

    def evaluate_fluid(self, q, qd, flow=(0.0, 0.0, 0.0), eps: float = 0.0) -> dict[str, np.ndarray]:
        """Fluid torques for one state (1-D ``q``, ``qd``) or many (arrays n x N). Returns arrays keyed by
        :data:`FLUID_OUTPUTS`, shaped (n,) / (3,) for one state and (n, N) / (3, N) for many."""
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        single = q.ndim == 1
        out = self.batched("fluid_torque")(q, qd, np.asarray(flow, dtype=float), eps)
        return {k: (v[:, 0] if single else v) for k, v in zip(FLUID_OUTPUTS, out, strict=True)}

    def evaluate_terms(self, q, qd, qdd, flow=(0.0, 0.0, 0.0), gravity=GRAVITY, eps: float = 0.0
                       ) -> dict[str, np.ndarray]:
        """The terms of eq. (1) for one state or many (see :attr:`dynamics_terms`)."""
        q = np.asarray(q, dtype=float)
        single = q.ndim == 1
        out = self.batched("dynamics_terms")(q, qd, qdd, np.asarray(flow, float), np.asarray(gravity, float),
                                             eps)
        return {k: (v[:, 0] if single else v) for k, v in zip(TERM_OUTPUTS, out, strict=True)}
