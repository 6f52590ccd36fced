"""Torque models evaluated on a log's samples: regressor rows, friction columns, the
links whose inertia is identified, and the torque of a URDF as Pinocchio alone reads it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import InputError
from ..logs import RobotLog
from ..model.building import link_parameters
from ..model.friction import sign
from ..model.robot import Robot
from ..model.urdf import read_urdf
from .log_matching import configurations
from .log_signals import Segment
from .physical_fit import LinkInertia

#: Friction models per joint (the terms of each, in this order).
FRICTION_MODELS = {
    "viscous-coulomb-offset": ("viscous", "coulomb", "offset"),
    "viscous-coulomb": ("viscous", "coulomb"),
    "viscous": ("viscous",),
    "none": (),
}


@dataclass
class Columns:
    """The unknowns besides the links' inertias: names, prior, bounds, and how each column
    is made from (dq, ddq) of its joint.
    """

    names: list[str]
    kinds: list[tuple[str, int]]  # (term, joint index)
    widths: np.ndarray  # sign width per joint [rad/s or m/s] (0: exact sign)
    still: frozenset[int] = frozenset()  # joints that do not move: no velocity terms

    def matrix(self, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """(n, k, len(names)): each unknown's column at samples dq, ddq (n, k); zero for the
        armature, viscous and Coulomb terms of a joint that does not move (their velocity
        is noise: its sign would fit anything).
        """
        n, k = dq.shape
        X = np.zeros((n, k, len(self.kinds)))
        for c, (term, j) in enumerate(self.kinds):
            if j in self.still and term != "offset":
                continue
            if term == "armature":
                X[:, j, c] = ddq[:, j]
            elif term == "viscous":
                X[:, j, c] = dq[:, j]
            elif term == "coulomb":
                w = self.widths[j]
                X[:, j, c] = sign(dq[:, j], w if w > 0 else None)
            else:  # offset
                X[:, j, c] = 1.0
        return X


def friction_columns(
    robot: Robot,
    friction: str,
    widths: np.ndarray,
    armature: bool = True,
    still: frozenset[int] = frozenset(),
) -> Columns:
    """The columns of ``friction``'s terms for each joint (widths: their sign widths), after
    the armature's when the robot has armature and ``armature``.
    """
    with_armature = armature and robot.dynamics_regressor.with_armature
    terms = (("armature",) if with_armature else ()) + FRICTION_MODELS[friction]
    names, kinds = [], []
    for term in terms:
        for j, joint in enumerate(robot.joint_names):
            names.append(f"{joint}.{term}")
            kinds.append((term, j))
    return Columns(names, kinds, widths, still)


@dataclass
class Samples:
    """Regressor rows at a set of samples: Y (n, k, 10 nb), the states and the torque."""

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau: np.ndarray
    Y: np.ndarray

    def __len__(self) -> int:
        return len(self.t)


def regressor_rows(robot: Robot, t, angles, dq, ddq, tau) -> Samples:
    """:class:`Samples` of Pinocchio's joint-torque regressor Yt(q, dq, ddq) (no armature)."""
    q = configurations(robot, angles)
    regress = robot.dynamics_regressor.joint_torque_regressor
    with np.errstate(over="ignore", invalid="ignore"):
        Y = np.array([regress(qk, vk, ak) for qk, vk, ak in zip(q, dq, ddq, strict=True)])
    if not np.isfinite(Y).all():
        raise InputError("the regressor leaves double precision at some samples of the log")
    columns = robot.dynamics_regressor.n_inertial
    return Samples(t, angles, dq, ddq, tau, Y.reshape(len(t), robot.nv, columns))


def fit_samples(robot: Robot, parts: list[Segment], step: int) -> Samples:
    """Every ``step``-th sample in use of the smoothed ``parts``, stacked."""
    chosen = [(s, s.inner(step)) for s in parts]
    stack = [
        np.concatenate([getattr(s, name)[i] for s, i in chosen] or [np.zeros((0, robot.nv))])
        for name in ("t", "q", "dq", "ddq", "tau")
    ]
    return regressor_rows(robot, stack[0].reshape(-1), *stack[1:])


def logged_samples(robot: Robot, log: RobotLog, parts: list[Segment]) -> Samples:
    """The logged samples inside the parts in use: the torque as logged, the states from the
    smoothed signals at the logged times.
    """
    pieces = []
    for segment in parts:
        inside = np.flatnonzero((log.t >= segment.start) & (log.t <= segment.stop))
        if inside.size:
            pieces.append((inside, *segment.at(log.t[inside])))
    if not pieces:
        return regressor_rows(robot, *(np.zeros((0, robot.nv)) for _ in range(5)))
    index = np.concatenate([p[0] for p in pieces])
    q, dq, ddq = (np.concatenate([p[i] for p in pieces]) for i in (1, 2, 3))
    return regressor_rows(robot, log.t[index], q, dq, ddq, log.tau[index])


@dataclass
class Model:
    """A torque model: standard inertial parameters (10 nb,), the other unknowns x and the
    columns they multiply.
    """

    standard: np.ndarray
    x: np.ndarray
    columns: Columns

    def torque(self, samples: Samples) -> np.ndarray:
        """Predicted torque (n, k) at ``samples``."""
        return samples.Y @ self.standard + self.columns.matrix(samples.dq, samples.ddq) @ self.x


def rms(error: np.ndarray) -> list[float] | None:
    """Per-joint RMS (k,) of ``error`` (n, k); None without samples."""
    if len(error) == 0:
        return None
    return np.sqrt(np.mean(np.square(error), axis=0)).tolist()


def nominal_model(robot: Robot) -> Model:
    """The URDF as it is: its inertias, damping dq + friction sgn(dq), the robot's armature."""
    columns = friction_columns(robot, "viscous-coulomb", np.zeros(robot.nv))
    extra = [robot.model.armature] if robot.dynamics_regressor.with_armature else []
    x = np.concatenate([*extra, robot.damping, robot.coulomb_friction])
    n = robot.dynamics_regressor.n_inertial
    return Model(robot.dynamics_regressor.parameters()[:n], x, columns)


def identified_links(robot: Robot) -> tuple[list[LinkInertia], np.ndarray, list[str]]:
    """The links whose inertia is identified, the parameters (10 nb,) of what each body
    carries besides them (not identified), and the links whose mass went to another.

    A link is identified when it has mass and moves. Where a body of the robot's model is
    not the sum of its URDF links (a robot changed after loading, e.g. a payload), the
    body is identified as one link, its first, and its other links are left massless.
    """
    regressor = robot.dynamics_regressor
    kinematics = robot.model if robot.mimic is None else robot.mimic.free
    own = link_parameters(read_urdf(robot.files.urdf, warn_now=False))
    total = regressor.parameters()[: regressor.n_inertial]
    bodies: dict[int, list[LinkInertia]] = {}
    firsts: dict[int, str] = {}
    for frame in kinematics.frames:
        if frame.type != pin.FrameType.BODY or frame.parentJoint == 0:
            continue
        body = frame.parentJoint - 1
        firsts.setdefault(body, frame.name)
        nominal = own.get(frame.name)
        if nominal is None or not nominal[0] > 0:
            continue
        placed = LinkInertia.placed(frame.name, body, frame.placement.homogeneous, nominal)
        bodies.setdefault(body, []).append(placed)
    links, fixed, massless = [], total.copy(), []
    for body in range(regressor.n_inertial // 10):
        rows = slice(10 * body, 10 * body + 10)
        members = bodies.get(body, [])
        summed = sum((link.to_body @ link.nominal for link in members), np.zeros(10))
        tolerance = 1e-9 * (1.0 + np.abs(total[rows]).max())
        if np.abs(summed - total[rows]).max() <= tolerance:
            links += members
            fixed[rows] = total[rows] - summed
        elif total[rows][0] > 0:
            links.append(LinkInertia(firsts[body], body, np.eye(10), total[rows].copy()))
            fixed[rows] = 0.0
            massless += [link.name for link in members if link.name != firsts[body]]
    return links, fixed, massless


def urdf_torque(path, joints: list[str], held: dict[str, float], samples: Samples) -> np.ndarray:
    """Torque (n, k) [N m or N] that the URDF at ``path`` predicts as Pinocchio alone reads
    it: ``rnea`` plus each joint's ``<dynamics>`` (damping dq + friction sgn(dq)), the
    ``joints`` (k) at the ``samples``' states, every other joint at its ``held`` position.
    """
    from ..model.building import captured_output

    with captured_output():
        model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    q0 = pin.neutral(model)
    for name, value in held.items():
        joint = model.joints[model.getJointId(name)]
        if joint.nq == 2:
            q0[joint.idx_q : joint.idx_q + 2] = (math.cos(value), math.sin(value))
        else:
            q0[joint.idx_q] = value
    ids = [model.getJointId(n) for n in joints]
    iq = [model.joints[j].idx_q for j in ids]
    iv = [model.joints[j].idx_v for j in ids]
    two = [model.joints[j].nq == 2 for j in ids]
    damping, friction = np.asarray(model.damping)[iv], np.asarray(model.friction)[iv]
    out = np.empty((len(samples), len(joints)))
    v, a = np.zeros(model.nv), np.zeros(model.nv)
    for k in range(len(samples)):
        q = q0.copy()
        for c, (i, is_two) in enumerate(zip(iq, two, strict=True)):
            if is_two:
                q[i : i + 2] = (math.cos(samples.q[k, c]), math.sin(samples.q[k, c]))
            else:
                q[i] = samples.q[k, c]
        v[iv], a[iv] = samples.dq[k], samples.ddq[k]
        out[k] = pin.rnea(model, data, q, v, a)[iv]
    return out + damping * samples.dq + friction * np.sign(samples.dq)
