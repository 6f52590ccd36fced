"""pinadapt: adaptive trajectory-tracking control of robot manipulators on Pinocchio."""

from .controller import AdaptiveController
from .errors import (
    EstimatorOverflowError,
    InputError,
    MissingExtraError,
    PinadaptError,
    SimulationError,
    UnknownRobotError,
    URDFError,
)
from .laws import EstimationLaw, ExponentialLaw, FixedLaw, SlotineLiLaw
from .result import Result
from .robot import Robot, load_robot
from .robot_files import robot_names
from .simulate import MeasurementNoise, simulate

__version__ = "0.1.0"

__all__ = [
    "AdaptiveController",
    "EstimationLaw",
    "ExponentialLaw",
    "FixedLaw",
    "MeasurementNoise",
    "Result",
    "SlotineLiLaw",
    "simulate",
    "EstimatorOverflowError",
    "InputError",
    "MissingExtraError",
    "PinadaptError",
    "Robot",
    "SimulationError",
    "URDFError",
    "UnknownRobotError",
    "load_robot",
    "robot_names",
]
