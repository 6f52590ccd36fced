"""load_robot: a URDF path, ``"two_link"`` or an example-robot-data name to a checked Robot."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import URDFError
from .files import RobotFiles, locate
from .robot import Robot
from .urdf import CheckedURDF, read_urdf


def load_robot(source: str | Path) -> Robot:
    """Load a fixed-base robot.

    Args:
        source: a URDF path, ``"two_link"`` (the paper's arm), or the name of a fixed-base
            robot of example-robot-data (``"ur5"``, ``"panda"``, ...;
            :func:`pinadapt.robot_names` lists them).

    The URDF is parsed and checked with yourdfpy first, then the same XML builds the
    Pinocchio model. For example-robot-data robots the SRDF adds rotor inertia (armature)
    and the reference pose used as :attr:`Robot.q0`.

    Raises:
        UnknownRobotError: a name that is not known (the message lists the valid ones).
        URDFError: a missing, malformed or physically invalid description.

    """
    files = locate(source)
    checked = read_urdf(files.urdf)
    model = _build_model(checked)
    q0 = pin.neutral(model)
    if files.srdf is not None:
        q0 = _apply_srdf(model, files, q0)
    return Robot(files.name, model, files, q0)


def _build_model(checked: CheckedURDF) -> pin.Model:
    try:
        model = pin.buildModelFromXML(checked.xml)
    except (ValueError, RuntimeError) as err:
        raise URDFError(checked.path, f"Pinocchio cannot build a model: {err}") from err
    if model.nv == 0:
        raise URDFError(checked.path, "has no moving joint")
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.nv != 1:
            raise URDFError(
                checked.path,
                f"Pinocchio built a {joint.shortname()} joint; only 1-DOF joints are supported",
                f"joint {model.names[j]!r}",
            )
    return model


def _apply_srdf(model: pin.Model, files: RobotFiles, q0: np.ndarray) -> np.ndarray:
    srdf = str(files.srdf)
    try:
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
