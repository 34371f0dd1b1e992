"""crabster_plan: hydrodynamics-in-the-loop motion planning for the legs of the KIOST Crabster CR6000.

Public API (the command line is a thin layer over it)::

    from crabster_plan import load_robot, LegModel, Quadrature
    robot = load_robot("problems/robots/cr6000_rear_leg.yaml")
    model = LegModel(robot)                      # recommended quadrature
    out = model.evaluate_fluid(q, qd, flow=(0.2, 0, 0))
"""

from .errors import CrabsterError, InputError
from .model.hydrodynamics import QUADRATURES, RECOMMENDED, Quadrature
from .model.leg_model import FLUID_OUTPUTS, LegModel
from .robot import Robot, load_robot

__version__ = "0.1.0"

__all__ = ["CrabsterError", "InputError", "LegModel", "Quadrature", "QUADRATURES", "RECOMMENDED",
           "FLUID_OUTPUTS", "Robot", "load_robot", "__version__"]
