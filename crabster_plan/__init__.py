"""crabster_plan: hydrodynamics-in-the-loop motion planning for the legs of the KIOST Crabster CR6000.

Public API (the command line is a thin layer over it)::

    from crabster_plan import load_robot, LegModel, Quadrature
    robot = load_robot("problems/robots/cr6000_rear_leg.yaml")
    model = LegModel(robot)                      # recommended quadrature
    out = model.evaluate_fluid(q, qd, flow=(0.2, 0, 0))

    problem = load_problem("problems/rear_leg_swing.yaml")
    sol = solve(problem)                                   # IPOPT; raises SolveError on failure
    traj = Trajectory(sol.t, sol.q, sol.qd, sol.qdd, problem.leg.joint_names)
    report = verify(problem, traj)                         # exact model, fine grid, re-simulation
    export(problem, traj, report, "out/", solution=sol)

    whole = StanceModel(load_robot("problems/robots/cr6000.yaml"))   # six legs and the body
    stance = nominal_stance(whole, height=1.0, reach=1.05)
    report = evaluate_stance(whole, stance, StanceConditions(current=tuple(current_from(0.5, 0.0))))
    best = optimise_stance(whole, StanceConditions(current=(-0.5, 0, 0)), "tipover_margin").best
"""


from __future__ import annotations

import importlib
from typing import Any

from crabster_plan.io.versions import package_version

# The public names, each from the module that defines it. They are imported on first use (PEP 562), so that
# importing the package, or running a quick command, does not load CasADi, IPOPT and every problem kind.
_PUBLIC = {
    "CrabsterError": "crabster_plan.io.errors", "InputError": "crabster_plan.io.errors",
    "SolveError": "crabster_plan.io.errors",
    "current_from": "crabster_plan.model.environment",
    "QUADRATURES": "crabster_plan.model.hydrodynamics", "RECOMMENDED": "crabster_plan.model.hydrodynamics",
    "Quadrature": "crabster_plan.model.hydrodynamics",
    "FLUID_OUTPUTS": "crabster_plan.model.leg_model", "LegModel": "crabster_plan.model.leg_model",
    "Robot": "crabster_plan.model.robot", "load_robot": "crabster_plan.model.robot_file",
    "Trajectory": "crabster_plan.motion.trajectory",
    "export": "crabster_plan.plan.export",
    "PlanProblem": "crabster_plan.plan.problem", "load_problem": "crabster_plan.plan.problem",
    "Solution": "crabster_plan.plan.transcription", "Transcription": "crabster_plan.plan.transcription",
    "solve": "crabster_plan.plan.transcription",
    "Verification": "crabster_plan.plan.verify", "verify": "crabster_plan.plan.verify",
    "StanceConditions": "crabster_plan.posture.stance", "StanceModel": "crabster_plan.posture.stance",
    "evaluate_stance": "crabster_plan.posture.stance", "nominal_stance": "crabster_plan.posture.stance",
    "optimise_stance": "crabster_plan.posture.stance_optimise",
}

__version__ = package_version()

__all__ = [*_PUBLIC, "__version__"]


def __getattr__(name: str) -> Any:
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'crabster_plan' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # once imported, a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
