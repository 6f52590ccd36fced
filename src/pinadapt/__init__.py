"""pinadapt: adaptive trajectory-tracking control of robot manipulators on Pinocchio."""

from .errors import (
    EstimatorOverflowError,
    InputError,
    MissingExtraError,
    PinadaptError,
    SimulationError,
    UnknownRobotError,
    URDFError,
)
from .robot import Robot, load_robot
from .robot_files import robot_names

__version__ = "0.1.0"

__all__ = [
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
