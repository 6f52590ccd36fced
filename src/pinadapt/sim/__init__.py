"""The simulation layer: the plant (the "true" robot), what perturbs it, desired
trajectories, the closed loop, its Result and the measures of a run.
"""

from .closed_loop import MeasurementNoise, simulate
from .metrics import MEASURES, summary
from .perturbations import Payload, SineDisturbance
from .plant import Plant
from .result import Result
from .trajectory import PolynomialTrajectory, SineExcitation, Trajectory, cubic, quintic

__all__ = [
    "MEASURES",
    "MeasurementNoise",
    "Payload",
    "Plant",
    "PolynomialTrajectory",
    "Result",
    "SineDisturbance",
    "SineExcitation",
    "Trajectory",
    "cubic",
    "quintic",
    "simulate",
    "summary",
]
