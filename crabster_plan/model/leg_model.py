"""A leg's model as named CasADi functions: the one place the equations become callables.

Every consumer (command line, posture study, benchmarks, later the NLP and TOPP-RA) calls these functions;
none re-derives an equation. Each function exists as an SX ``ca.Function`` (for building bigger graphs),
a compiled native version (:func:`~crabster_plan.compiled.compile_function`) and a batched evaluator over
many states.
"""

from __future__ import annotations

from functools import cached_property

import casadi as ca
import numpy as np

from ..compiled import Batched, compile_function
from ..robot import Leg, Robot
from .hydrodynamics import RECOMMENDED, Quadrature, leg_hydrodynamics
from .kinematics import forward_kinematics

FLUID_OUTPUTS = ("tau_drag", "tau_lift", "tau_fluid", "D", "force_body", "moment_body")


class LegModel:
    """The model of one leg of ``robot`` with a chosen quadrature.

    Function ``fluid_torque(q[n], qd[n], flow[3], eps) -> tau_drag, tau_lift, tau_fluid, D, force_body,
    moment_body``: ``q`` [rad|m], ``qd`` [rad/s|m/s], ``flow`` the water velocity relative to the body in the
    body frame [m/s], ``eps`` the speed smoothing [m/s] (0 = exact). Torques [N m] are those the water exerts
    on the joints, ``D = -tau_fluid`` (eq. (20)); force [N] and moment [N m, about the body origin] are the
    leg's net hydrodynamic wrench in the body frame.
    """

    def __init__(self, robot: Robot, leg: str | Leg | None = None, quadrature: Quadrature = RECOMMENDED,
                 density: float | None = None) -> None:
        self.robot = robot
        self.leg = leg if isinstance(leg, Leg) else robot.leg(leg)
        self.quadrature = quadrature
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
        n = self.n
        q, qd = ca.SX.sym("q", n), ca.SX.sym("qd", n)
        flow, eps = ca.SX.sym("flow", 3), ca.SX.sym("eps")
        h = leg_hydrodynamics(self.leg, self.rho, q, qd, flow, eps, self.quadrature)
        tf = h.tau_fluid
        return ca.Function(f"fluid_torque_{self.tag}", [q, qd, flow, eps],
                           [h.tau_drag, h.tau_lift, tf, -tf, h.force_body, h.moment_body],
                           ["q", "qd", "flow", "eps"], list(FLUID_OUTPUTS))

    @cached_property
    def frames(self) -> ca.Function:
        """``frames(q) -> origins (3 x n+1), z_axes (3 x n+1)`` in the leg base frame [m]."""
        q = ca.SX.sym("q", self.n)
        fr = forward_kinematics(self.leg, q)
        return ca.Function(f"frames_{self.tag}", [q], [ca.horzcat(*fr.o), ca.horzcat(*[r[:, 2] for r in fr.R])],
                           ["q"], ["origins", "z_axes"])

    def compiled(self, name: str) -> ca.Function:
        """The native, disk-cached version of the function ``name`` (e.g. ``"fluid_torque"``)."""
        if name not in self._compiled:
            self._compiled[name] = compile_function(getattr(self, name))
        return self._compiled[name]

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
