"""The simulation layer: the plant (the "true" robot), what perturbs it, desired
trajectories, the closed loop, its Result and the measures of a run.
"""

from . import mujoco_plant as mujoco_plant  # registers "mujoco" (MuJoCo loads when used)
from .closed_loop import MeasurementNoise, simulate
from .metrics import MEASURES, summary
from .perturbations import Payload, SineDisturbance
from .plant import Plant
from .plants import PLANTS, PlantProtocol, make_plant, register_plant
from .result import Result
from .trajectory import PolynomialTrajectory, SineExcitation, Trajectory, cubic, quintic

__all__ = [
    "MEASURES",
    "MeasurementNoise",
    "PLANTS",
    "Payload",
    "Plant",
    "PlantProtocol",
    "PolynomialTrajectory",
    "Result",
    "SineDisturbance",
    "SineExcitation",
    "Trajectory",
    "cubic",
    "make_plant",
    "quintic",
    "register_plant",
    "simulate",
    "summary",
]
