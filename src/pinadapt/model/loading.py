"""load_robot: a URDF path, ``"two_link"`` or an example-robot-data name to a checked Robot."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import URDFError, URDFWarning
from .building import build_model, captured_output
from .files import RobotFiles, locate
from .robot import Robot
from .urdf import read_urdf


def load_robot(source: str | Path) -> Robot:
    """Load a fixed-base robot.

    Args:
        source: a URDF path, ``"two_link"`` (the paper's arm), or the name of a fixed-base
            robot of example-robot-data (``"ur5"``, ``"panda"``, ...;
            :func:`pinadapt.robot_names` lists them).

    The URDF is read and checked (:func:`pinadapt.model.urdf.read_urdf`), Pinocchio builds
    the model from the checked description, and the model is compared with it
    (:func:`pinadapt.model.building.build_model`). For example-robot-data robots the SRDF
    adds rotor inertia (armature) and the reference pose used as :attr:`Robot.q0`. A
    ``<mimic>`` joint moves with its leader (:mod:`pinadapt.model.mimic`): the robot's
    coordinates are those of the joints that move on their own.

    Raises:
        InputError: ``source`` is not a string or a path.
        UnknownRobotError: a name that is not known (the message lists the valid ones).
        URDFError: a missing, malformed, too large or physically invalid description.

    Warns:
        URDFWarning: a description that is unusual but simulable; the message says what was
            assumed.

    """
    files = locate(source)
    description = read_urdf(files.urdf, warn_now=False)
    model = build_model(description)
    description.give_warnings()  # only for a file that was accepted
    q0 = pin.neutral(model)
    if files.srdf is not None:
        q0 = _apply_srdf(model, files, q0)
    robot = Robot(files.name, model, files, q0, description.couplings)
    for note in robot.mimic.notes if robot.mimic is not None else ():
        warnings.warn(f"{description.path}: {note}", URDFWarning, stacklevel=2)
    return robot


def _apply_srdf(model: pin.Model, files: RobotFiles, q0: np.ndarray) -> np.ndarray:
    srdf = str(files.srdf)
    try:
        with captured_output():
            if files.rotor_parameters:
                pin.loadRotorParameters(model, srdf, False)
                model.armature = np.multiply(
                    np.asarray(model.rotorInertia), np.square(np.asarray(model.rotorGearRatio))
                )
            pin.loadReferenceConfigurations(model, srdf, False)
    except (ValueError, RuntimeError) as err:
        raise URDFError(srdf, f"Pinocchio cannot read the SRDF: {err}") from err
    poses = model.referenceConfigurations
    if files.reference_pose and files.reference_pose in poses:
        return np.array(poses[files.reference_pose], dtype=float)
    return q0
