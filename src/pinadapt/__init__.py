"""pinadapt: adaptive trajectory-tracking control of robot manipulators on Pinocchio.

The layers, bottom up (each imports only those below it): :mod:`pinadapt.model` (robots,
URDF checks, regressors), :mod:`pinadapt.laws` (estimation laws and their registry),
:mod:`pinadapt.controller`, :mod:`pinadapt.sim` (plant, trajectories, closed loop, results,
metrics), :mod:`pinadapt.studies` (scenarios, the paper, sweeps), :mod:`pinadapt.output`
(tables, files, figures, MeshCat) and :mod:`pinadapt.cli`. This module re-exports the
public names.
"""

from .controller import AdaptiveController
from .errors import (
    EstimatorOverflowError,
    InputError,
    MarginWarning,
    MissingExtraError,
    PhysicalConsistencyWarning,
    PinadaptError,
    PinadaptWarning,
    SimulationError,
    SimulationWarning,
    UnknownRobotError,
    URDFError,
    URDFWarning,
)
from .laws import EstimationLaw, ExponentialLaw, FixedLaw, SlotineLiLaw, make_law
from .model import JointFriction, Regressor, Robot, SlotineLiRegressor, load_robot, robot_names
from .sim import (
    MeasurementNoise,
    Payload,
    Plant,
    PolynomialTrajectory,
    Result,
    SineDisturbance,
    SineExcitation,
    Trajectory,
    cubic,
    quintic,
    simulate,
)
from .studies import Scenario, simulate_scenario

__version__ = "0.2.0"

__all__ = [
    "AdaptiveController",
    "EstimationLaw",
    "EstimatorOverflowError",
    "ExponentialLaw",
    "FixedLaw",
    "InputError",
    "JointFriction",
    "MarginWarning",
    "MeasurementNoise",
    "MissingExtraError",
    "Payload",
    "PhysicalConsistencyWarning",
    "PinadaptError",
    "PinadaptWarning",
    "Plant",
    "PolynomialTrajectory",
    "Regressor",
    "Result",
    "Robot",
    "Scenario",
    "SimulationError",
    "SimulationWarning",
    "SineDisturbance",
    "SineExcitation",
    "SlotineLiLaw",
    "SlotineLiRegressor",
    "Trajectory",
    "URDFError",
    "URDFWarning",
    "UnknownRobotError",
    "cubic",
    "load_robot",
    "make_law",
    "quintic",
    "robot_names",
    "simulate",
    "simulate_scenario",
]
