"""A controller's state on disk: saved where it stopped, loaded on the same robot.

The file is an ``.npz`` of two arrays: ``meta``, a JSON text (the format, the robot's
fingerprint, the law, the time), read and checked first; and ``state``, the pickled
controller (estimate, the law's internal state: the exponential law's integrals, a
barrier law's parts, composite filters; the gains; the prediction filters), unpickled only
once the fingerprint matches. A pickle runs code when loaded: load only states you saved.
"""

from __future__ import annotations

import hashlib
import io
import json
import pickle
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..atomic import atomic_file
from ..errors import InputError
from ..model.robot import Robot

if TYPE_CHECKING:
    from .adaptive import AdaptiveController

#: The format written, checked when read.
FORMAT = "pinadapt controller state 1"


def fingerprint(robot: Robot, parameter_names: list[str]) -> dict:
    """What a state must match: the joints (names and types), the parameters (names, in
    order: the layout) and a digest of the kinematics (joint placements and axes).
    """
    model = robot.model
    kinematics = hashlib.sha256()
    types = [joint.shortname() for joint in model.joints[1:]]  # the universe left out
    placements = model.jointPlacements[1:]
    for i, kind in enumerate(types):
        kinematics.update(kind.encode())
        kinematics.update(np.round(placements[i].homogeneous, 12).tobytes())
    return {
        "joints": list(robot.joint_names),
        "joint_types": types,
        "parameters": list(parameter_names),
        "kinematics": kinematics.hexdigest(),
    }


def save(controller: AdaptiveController, path: str | Path) -> Path:
    """Write ``controller``'s state to ``path`` (.npz), whole or not at all."""
    path = Path(path)
    if path.suffix.lower() != ".npz":
        raise InputError(f"{path}: a controller state is written as .npz")
    meta = {
        "format": FORMAT,
        "robot": controller.robot.name,
        "fingerprint": fingerprint(controller.robot, controller.parameter_names),
        "law": controller.describe(),
        "time": controller.time,
    }
    state = pickle.dumps(controller)
    buffer = io.BytesIO()
    np.savez(buffer, meta=np.array(json.dumps(meta)), state=np.frombuffer(state, np.uint8))
    with atomic_file(path) as file:
        file.write(buffer.getvalue())
    return path


def load(path: str | Path, robot: Robot) -> AdaptiveController:
    """The controller saved in ``path``, checked against ``robot``.

    Raises:
        InputError: not a controller state, another format, or saved for a robot whose
            joints, parameters or kinematics differ (the message names the difference).

    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:  # pragma: no mutate (numpy's default, said)
            meta = json.loads(str(data["meta"]))
            payload = data["state"].tobytes()
    except (OSError, ValueError, KeyError) as err:
        raise InputError(f"{path}: not a pinadapt controller state ({err})") from None
    if meta.get("format") != FORMAT:
        raise InputError(f"{path}: format {meta.get('format')!r}, pinadapt reads {FORMAT!r}")
    saved = meta["fingerprint"]
    mine = fingerprint(robot, saved["parameters"])
    for key, what in (
        ("joints", "joints"),
        ("joint_types", "joint types"),
        ("kinematics", "kinematics (joint placements and axes)"),
    ):
        if saved[key] != mine[key]:
            raise InputError(
                f"{path}: saved for {meta['robot']!r} with other {what} than {robot.name!r}: "
                f"{_difference(saved[key], mine[key])}"
            )
    controller = pickle.loads(payload)
    names = controller.parameter_names
    expected = list(robot.dynamics_regressor.parameter_names())
    if controller.regressor is controller.robot.dynamics_regressor and names != expected:
        raise InputError(
            f"{path}: saved with another parameter layout than {robot.name!r}'s: "
            f"{_difference(names, expected)}"
        )
    return controller


def _difference(saved, mine) -> str:
    """The first difference of two lists (or values), in words."""
    if isinstance(saved, list):  # then mine is one too: both come from fingerprint
        if len(saved) != len(mine):
            return f"{len(saved)} saved, {len(mine)} here"
        for i, entry in enumerate(saved):
            if entry != mine[i]:
                return f"entry {i}: {entry!r} saved, {mine[i]!r} here"
    return "the digests differ"
