"""A log matched to a robot: its columns named, the robot's other joints held."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import InputError, PinadaptWarning
from ..logs import RobotLog
from ..model.robot import Robot


@dataclass
class Matched:
    """A log matched to a robot: the robot with the joints the log lacks held, and the log's
    columns in that robot's order (positions as angles, continuous joints unwrapped).
    """

    robot: Robot
    log: RobotLog
    held: dict[str, float]
    ignored: list[str]
    positions: dict[str, float]

    def held_positions(self) -> dict[str, float]:
        """Every joint of the URDF the log does not name (mimic followers included) and the
        position [rad or m] it is held at.
        """
        return dict(self.positions)


def match(robot: Robot, log: RobotLog, hold: dict[str, float] | None = None) -> Matched:
    """Match ``log``'s joints to ``robot``'s by name and hold the others.

    A log without joint names (an npz without ``joints``) takes the robot's first k joints.
    A log column of a joint that moves with another (``<mimic>``) is ignored. The robot's
    joints that the log does not name are held at q0, or at the value [rad or m] ``hold``
    gives, with one warning naming them.
    """
    names = robot.joint_names
    joints = list(log.joints)
    if all(j.startswith("#") for j in joints):
        if len(joints) > len(names):
            raise InputError(
                f"{log.source}: {len(joints)} unnamed columns, but {robot.name} has only "
                f"{len(names)} joints"
            )
        joints = names[: len(joints)]
        warnings.warn(
            f"{log.source}: the log does not name its joints; its {len(joints)} columns are "
            f"taken as {robot.name}'s first joints {joints}",
            PinadaptWarning,
            stacklevel=2,
        )
        log = RobotLog(log.t, log.q, log.tau, tuple(joints), log.dq, {}, log.source)
    followers = {c.follower: c.leader for c in robot.couplings}
    renamed = _by_suffix(joints, [*names, *followers])
    if renamed:
        joints = [renamed.get(j, j) for j in joints]
        warnings.warn(
            f"{log.source}: columns matched to joints by the end of their names: "
            + ", ".join(f"{a} -> {b}" for a, b in renamed.items()),
            PinadaptWarning,
            stacklevel=2,
        )
        log = RobotLog(log.t, log.q, log.tau, tuple(joints), log.dq, {}, log.source)
    ignored = [j for j in joints if j in followers]
    unknown = [j for j in joints if j not in names and j not in followers]
    if unknown:
        raise InputError(
            f"{log.source}: columns of {unknown} name no joint of {robot.name}; its joints "
            f"are {names}"
        )
    if ignored:
        warnings.warn(
            f"{log.source}: columns of {ignored} ignored: they move with "
            f"{[followers[j] for j in ignored]} (<mimic>)",
            PinadaptWarning,
            stacklevel=2,
        )
    held_names = [n for n in names if n not in joints]
    hold = dict(hold or {})
    wrong = sorted(set(hold) - set(held_names))
    if wrong:
        raise InputError(
            f"cannot hold {wrong}: only joints the log does not name are held "
            f"({held_names or 'none'})"
        )
    positions: dict[str, float] = {}
    if held_names:
        values = {n: hold.get(n) for n in held_names}
        shown = ", ".join(f"{n} at {'q0' if v is None else f'{v:g}'}" for n, v in values.items())
        warnings.warn(
            f"{log.source}: the log has no columns for {held_names}: held ({shown})",
            PinadaptWarning,
            stacklevel=2,
        )
        robot, positions = held_robot(robot, held_names, hold)
    order = [joints.index(n) for n in robot.joint_names]
    q = log.q[:, order].copy()
    for j in _continuous_dofs(robot):
        q[:, j] = np.unwrap(q[:, j])
    matched = RobotLog(
        log.t,
        q,
        log.tau[:, order],
        tuple(robot.joint_names),
        None if log.dq is None else log.dq[:, order],
        {},
        log.source,
    )
    _warn_degrees(robot, matched)
    held = {n: float(hold[n]) if n in hold else float("nan") for n in held_names}
    return Matched(robot, matched, held, ignored, positions)


#: Separators after which a name may be prefixed (``panda_joint1``, ``arm/joint1``).
_SEPARATORS = ("_", "/", ":", ".")


def _by_suffix(columns: list[str], joints: list[str]) -> dict[str, str]:
    """Columns that name no joint exactly but end one joint's name (``joint1`` for
    ``panda_joint1``) or are one joint's name with a prefix (``left/elbow`` for ``elbow``):
    column -> joint, where one joint matches, or, of several, the one that adds the prefix
    the unambiguous matches share; a joint named by two columns is matched to neither.
    """
    exact = {c for c in columns if c in joints}

    def candidates(column: str) -> list[str]:
        return [
            j
            for j in joints
            if j not in exact
            and any(j.endswith(sep + column) or column.endswith(sep + j) for sep in _SEPARATORS)
        ]

    found = {c: m[0] for c in columns if c not in exact and len(m := candidates(c)) == 1}
    prefixes = {j[: -len(c)] for c, j in found.items() if j.endswith(c)}
    for column in columns:
        if column in exact or column in found:
            continue
        preferred = [j for j in candidates(column) if j in {p + column for p in prefixes}]
        if len(preferred) == 1:
            found[column] = preferred[0]
    targets = list(found.values())
    return {c: j for c, j in found.items() if targets.count(j) == 1}


def held_robot(robot: Robot, names: list[str], hold: dict[str, float]) -> tuple[Robot, dict]:
    """``robot`` with ``names`` locked, at ``hold``'s values where given, else at q0, and
    the position of every joint the lock holds (mimic followers included).
    """
    model, q_full = robot.uncoupled()
    copy = Robot(robot.name, model, robot.files, q_full, robot.couplings)
    for name, value in hold.items():
        joint = copy.model.joints[copy.model.getJointId(name)]
        if joint.nq == 2:
            copy.q0[joint.idx_q : joint.idx_q + 2] = (math.cos(value), math.sin(value))
        else:
            copy.q0[joint.idx_q] = float(value)
    free, q_full = copy.uncoupled()
    kept = set(copy.with_locked_joints(names).uncoupled()[0].names)
    positions = {}
    for j in range(1, free.njoints):
        if free.names[j] in kept or free.nvs[j] == 0:
            continue
        i = free.idx_qs[j]
        angle = math.atan2(q_full[i + 1], q_full[i]) if free.nqs[j] == 2 else q_full[i]
        positions[free.names[j]] = float(angle)
    return copy.with_locked_joints(names), positions


def _continuous_dofs(robot: Robot) -> list[int]:
    """Velocity indices of the continuous joints (angle stored as cos, sin)."""
    model = robot.model
    return [model.idx_vs[j] for j in range(1, model.njoints) if model.nqs[j] == 2]


def _warn_degrees(robot: Robot, log: RobotLog) -> None:
    continuous = set(_continuous_dofs(robot))
    suspicious = [
        name
        for v, (name, unit) in enumerate(zip(robot.joint_names, robot.joint_units, strict=True))
        if unit == "rad" and v not in continuous and np.abs(log.q[:, v]).max() > 2 * np.pi
    ]
    if suspicious:
        warnings.warn(
            f"{log.source}: positions of {suspicious} exceed 2 pi rad: they look like "
            "degrees (pinadapt reads radians)",
            PinadaptWarning,
            stacklevel=3,
        )


def configurations(robot: Robot, angles: np.ndarray) -> np.ndarray:
    """Configurations (n, nq) of joint angles (n, nv) [rad or m]."""
    neutral = pin.neutral(robot.model)
    if robot.nq == robot.nv:
        return angles + neutral
    return np.array([robot.integrate(neutral, a) for a in angles])
