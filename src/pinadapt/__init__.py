"""pinadapt: adaptive trajectory-tracking control of robot manipulators on Pinocchio.

The layers, bottom up (each imports only those below it): :mod:`pinadapt.model` (robots,
URDF checks, regressors), :mod:`pinadapt.laws` (estimation laws and their registry),
:mod:`pinadapt.controller`, :mod:`pinadapt.sim` (plant, trajectories, closed loop, results,
metrics), :mod:`pinadapt.studies` (scenarios, the paper, sweeps), :mod:`pinadapt.output`
(tables, files, figures, MeshCat) and :mod:`pinadapt.cli`. This module re-exports the
public names.
"""

import importlib
from typing import TYPE_CHECKING

from .errors import (
    EngineMismatchError,
    EstimatorOverflowError,
    InputError,
    Interrupted,
    MarginWarning,
    MeasurementError,
    MeasurementWarning,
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

if TYPE_CHECKING:
    from .controller import AdaptiveController, MeasurementGuard, MotionSamples, design
    from .laws import EstimationLaw, ExponentialLaw, FixedLaw, SlotineLiLaw, make_law
    from .logs import RobotLog, read_log, write_log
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

#: Where each re-exported name lives: imported on first use (PEP 562), so that
#: ``import pinadapt`` (and the ``pinadapt`` command's start, which must answer Ctrl-C with
#: one line) does not wait for Pinocchio.
_LAZY = {
    "AdaptiveController": ".controller",
    "MotionSamples": ".controller",
    "MeasurementGuard": ".controller",
    "design": ".controller",
    "RobotLog": ".logs",
    "read_log": ".logs",
    "write_log": ".logs",
    "EstimationLaw": ".laws",
    "ExponentialLaw": ".laws",
    "FixedLaw": ".laws",
    "SlotineLiLaw": ".laws",
    "make_law": ".laws",
    "JointFriction": ".model",
    "Regressor": ".model",
    "Robot": ".model",
    "SlotineLiRegressor": ".model",
    "load_robot": ".model",
    "robot_names": ".model",
    "MeasurementNoise": ".sim",
    "Payload": ".sim",
    "Plant": ".sim",
    "PolynomialTrajectory": ".sim",
    "Result": ".sim",
    "SineDisturbance": ".sim",
    "SineExcitation": ".sim",
    "Trajectory": ".sim",
    "cubic": ".sim",
    "quintic": ".sim",
    "simulate": ".sim",
    "Scenario": ".studies",
    "simulate_scenario": ".studies",
}
_SUBPACKAGES = (
    "cli",
    "compiled",
    "controller",
    "laws",
    "logs",
    "model",
    "output",
    "sim",
    "studies",
    "validation",
)


def __getattr__(name: str):
    """A re-exported name or a subpackage, imported when first asked for."""
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
    elif name in _SUBPACKAGES:
        value = importlib.import_module(f".{name}", __name__)
    else:
        raise AttributeError(f"module 'pinadapt' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__) | set(_SUBPACKAGES))


from .version import __version__ as __version__  # noqa: E402

__all__ = [
    "AdaptiveController",
    "EstimationLaw",
    "EngineMismatchError",
    "EstimatorOverflowError",
    "ExponentialLaw",
    "FixedLaw",
    "InputError",
    "Interrupted",
    "JointFriction",
    "MarginWarning",
    "MeasurementError",
    "MeasurementGuard",
    "MeasurementNoise",
    "MeasurementWarning",
    "MissingExtraError",
    "MotionSamples",
    "Payload",
    "PhysicalConsistencyWarning",
    "PinadaptError",
    "PinadaptWarning",
    "Plant",
    "PolynomialTrajectory",
    "Regressor",
    "Result",
    "Robot",
    "RobotLog",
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
    "design",
    "load_robot",
    "make_law",
    "quintic",
    "read_log",
    "robot_names",
    "simulate",
    "simulate_scenario",
    "write_log",
]
