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


from crabster_plan.io.errors import CrabsterError, InputError, SolveError  # noqa: E402
from crabster_plan.io.versions import package_version  # noqa: E402
from crabster_plan.model.environment import current_from  # noqa: E402
from crabster_plan.model.hydrodynamics import QUADRATURES, RECOMMENDED, Quadrature  # noqa: E402
from crabster_plan.model.leg_model import FLUID_OUTPUTS, LegModel  # noqa: E402
from crabster_plan.model.robot import Robot, load_robot  # noqa: E402
from crabster_plan.motion.trajectory import Trajectory  # noqa: E402
from crabster_plan.plan.export import export  # noqa: E402
from crabster_plan.plan.problem import PlanProblem, load_problem  # noqa: E402
from crabster_plan.plan.transcription import Solution, Transcription, solve  # noqa: E402
from crabster_plan.plan.verify import Verification, verify  # noqa: E402
from crabster_plan.posture.stance import StanceConditions, StanceModel, evaluate_stance, nominal_stance  # noqa: E402
from crabster_plan.posture.stance_optimise import optimise_stance  # noqa: E402

__version__ = package_version()

__all__ = ["CrabsterError", "InputError", "LegModel", "Quadrature", "QUADRATURES", "RECOMMENDED",
           "FLUID_OUTPUTS", "Robot", "load_robot", "PlanProblem", "load_problem", "Transcription", "Solution",
           "SolveError", "solve", "Trajectory", "Verification", "verify", "export", "StanceModel",
           "StanceConditions", "current_from", "evaluate_stance", "nominal_stance", "optimise_stance",
           "__version__"]
