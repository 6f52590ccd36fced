"""The model layer: robot descriptions checked and loaded into Pinocchio, their inertial
parameters, the Slotine-Li and friction regressors. Knows nothing of laws or simulation.
"""

from .base_parameters import BaseParameters, BaseRegressor
from .files import RobotFiles, robot_names
from .friction import JointFriction, friction_regressor, sign
from .loading import load_robot
from .mimic import Coupling, MimicMap
from .regressor import Regressor, SlotineLiRegressor
from .robot import Robot

__all__ = [
    "BaseParameters",
    "BaseRegressor",
    "Coupling",
    "JointFriction",
    "MimicMap",
    "Regressor",
    "Robot",
    "RobotFiles",
    "SlotineLiRegressor",
    "friction_regressor",
    "load_robot",
    "robot_names",
    "sign",
]
