"""MuJoCo as the plant: the robot compiled by MuJoCo's own URDF importer, integrated by
MuJoCo, behind the interface of :class:`~pinadapt.sim.plant.Plant` (extra ``mujoco``).

What is MuJoCo's and what is Pinocchio's:

- The kinematic tree (body placements, joint axes and types) comes from MuJoCo's URDF
  importer (``mujoco.MjModel.from_xml_string``), with ``<visual>``/``<collision>`` dropped
  (no meshes are read, so ``package://`` paths do not matter), ``<mimic>`` dropped and
  ``inertiafromgeom`` off. A mimic joint the robot models (:mod:`pinadapt.model.mimic`)
  becomes a MuJoCo joint equality (q_f = a q_l + b, added with ``MjSpec``) as stiff as
  MuJoCo allows (time constant 2 sub-steps, impedance 0.9999): a soft constraint, so a
  follower lags its leader by a little where the internal plant holds it exactly.
- Masses, centres of mass and inertias are written from the Pinocchio model (each moving
  body gets the inertia of its Pinocchio joint, fixed children included; bodies welded to
  the world get none), so both engines simulate the same robot; the payload event rewrites
  the loaded body at its time. Armature is ``model.armature`` (of every joint, followers
  included); viscous friction is the joint ``damping``, Coulomb friction is
  ``frictionloss`` (on the joints that move on their own).
- At construction M(q) and the bias forces C(q, dq) dq + g(q) of MuJoCo are compared with
  Pinocchio's at a few states; a relative difference above 1e-9 is an
  :class:`~pinadapt.errors.EngineMismatchError` naming the joint and body.

Integration: MuJoCo's RK4 (``mjINT_RK4``) with time step dt / steps, ``steps`` sub-steps per
control period as for the internal plant (``substeps``, more when viscous friction is
stiff). The torque is held over the period; the disturbance enters through
``qfrc_applied``, held over each sub-step at its value at the sub-step's middle. Contacts
and joint limits are off (the internal plant has neither).

Coulomb friction differs on purpose: MuJoCo's ``frictionloss`` is a soft constraint, a force
bounded by Fc that opposes the velocity, not the discontinuous Fc sgn(dq) of the internal
plant. While a joint slides it is the same force; near dq = 0 the constraint holds the joint
(up to its softness) instead of chattering, so the two plants differ most at rest and where
a joint reverses.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from typing import Any
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin

from ..errors import (
    EngineMismatchError,
    InputError,
    MissingExtraError,
    SimulationError,
    SimulationWarning,
)
from ..model.friction import JointFriction
from ..model.robot import Robot
from .perturbations import Payload
from .plant import Plant
from .plants import register_plant

#: Largest relative difference between MuJoCo's and Pinocchio's M(q) and bias forces.
MATCH_TOLERANCE = 1e-9
#: States (besides the home pose at rest) at which the two engines are compared.
CHECKED_STATES = 3


#: MuJoCo's warnings not yet reported (its own handler would append them to MUJOCO_LOG.TXT
#: in the working folder): a compile warns them, a period clears them (its bad
#: acceleration is an error of its own).
_ENGINE_MESSAGES: list[str] = []


def _mujoco():
    try:
        import mujoco
    except ImportError as err:
        raise MissingExtraError("mujoco", "mujoco") from err
    if mujoco.get_mju_user_warning() is None:  # a handler the user installed is kept
        mujoco.set_mju_user_warning(_keep_engine_message)
    return mujoco


def _keep_engine_message(message: str) -> None:
    """MuJoCo's warning handler: keep the message (at most 100) for :func:`_compile`."""
    if len(_ENGINE_MESSAGES) < 100:
        _ENGINE_MESSAGES.append(str(message).strip())


def _full_mass_matrix(mujoco, m, d, out: np.ndarray) -> None:
    """MuJoCo's joint-space inertia (nv, nv) into ``out`` (mj_fullM of MuJoCo 3 or 4)."""
    try:
        mujoco.mj_fullM(m, d, out)  # MuJoCo >= 4
    except TypeError:
        mujoco.mj_fullM(m, out, d.qM)


def mujoco_xml(robot: Robot) -> str:
    """The robot's URDF for MuJoCo's importer: no visuals, collisions or ``<mimic>`` (which
    MuJoCo would turn into an equality constraint that Pinocchio's model does not have),
    joints that Pinocchio's model has locked made fixed (they move no mass),
    ``inertiafromgeom`` off, static bodies fused; masses bounded below and inertias
    balanced (A + B >= C) so that every URDF compiles: the compiled inertias are then all
    replaced by Pinocchio's (:meth:`MujocoPlant._use_stage`), non-physical ones included.
    """
    try:
        root = ElementTree.parse(robot.files.urdf).getroot()
    except (OSError, ElementTree.ParseError) as err:
        raise InputError(f"{robot.files.urdf}: cannot be read for MuJoCo: {err}") from err
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
    moving = set(robot.model.names)
    for joint in root.iter("joint"):
        for element in joint.findall("mimic"):  # the modelled ones: equalities (_compile)
            joint.remove(element)
        if joint.get("type") != "fixed" and joint.get("name") not in moving:
            joint.set("type", "fixed")  # locked in Pinocchio's model (it moves no mass)
    for element in root.findall("mujoco"):
        root.remove(element)
    options = ElementTree.SubElement(root, "mujoco")
    ElementTree.SubElement(
        options,
        "compiler",
        discardvisual="true",
        inertiafromgeom="false",
        fusestatic="true",
        balanceinertia="true",  # only what MuJoCo compiles: Pinocchio's inertias replace it
        boundmass="1e-9",
        boundinertia="1e-12",
    )
    return ElementTree.tostring(root, encoding="unicode")


def _compile(mujoco, robot: Robot) -> Any:
    """MuJoCo's model of the robot: :func:`mujoco_xml`, and a joint equality per mimic
    joint the robot models (q_f = a q_l + b), as stiff as MuJoCo allows.
    """
    model = _compile_model(mujoco, robot)
    for message in dict.fromkeys(_ENGINE_MESSAGES):  # each once, in order
        if "limit ignored" in message:  # the plant has joint limits off anyway
            continue
        warnings.warn(f"{robot.name}: MuJoCo: {message}", SimulationWarning, stacklevel=4)
    _ENGINE_MESSAGES.clear()
    return model


def _compile_model(mujoco, robot: Robot) -> Any:
    xml = mujoco_xml(robot)
    if robot.mimic is None:
        return mujoco.MjModel.from_xml_string(xml)
    spec = mujoco.MjSpec.from_string(xml)
    for coupling in robot.mimic.couplings:
        equality = spec.add_equality()
        equality.type, equality.objtype = mujoco.mjtEq.mjEQ_JOINT, mujoco.mjtObj.mjOBJ_JOINT
        equality.name1, equality.name2 = coupling.follower, coupling.leader
        equality.data[:5] = [coupling.offset, coupling.multiplier, 0.0, 0.0, 0.0]
        equality.solref = [1e-9, 1.0]  # raised to 2 time steps by MuJoCo (its safe limit)
        equality.solimp = [0.9999, 0.9999, 0.001, 0.5, 2.0]
    return spec.compile()


class _Layout:
    """Where each Pinocchio joint lives in the MuJoCo model: body, qpos and dof addresses,
    and G (mj nv, nv), MuJoCo's velocity of a Pinocchio velocity (a follower's row: a).
    """

    def __init__(self, robot: Robot, mj_model: Any):
        model = robot.model
        free = model if robot.mimic is None else robot.mimic.free
        if mj_model.nv != free.nv:
            raise EngineMismatchError(
                f"{robot.name}: MuJoCo's model has {mj_model.nv} degrees of freedom, "
                f"Pinocchio's {free.nv}"
            )
        names = [mj_model.joint(i).name for i in range(mj_model.njnt)]
        self.joints, self.bodies, self.continuous = [], [], []
        self.dof = np.empty(model.nv, dtype=int)  # MuJoCo dof of each Pinocchio dof
        self.G = np.zeros((mj_model.nv, model.nv))
        q_index, qpos_index = [], []  # Pinocchio q index, MuJoCo qpos index (1-dof joints)
        followers = {c.follower: c for c in robot.mimic.couplings} if robot.mimic else {}
        self.followers = []  # (MuJoCo qpos, Pinocchio q of the leader, a, b)
        for j in range(1, model.njoints):
            name = model.names[j]
            if name not in names or free.nvs[j] != 1:
                raise EngineMismatchError(
                    f"{robot.name}: joint {name!r} has no one-dof counterpart in MuJoCo's "
                    f"model (its joints: {names})"
                )
            jid = names.index(name)
            self.joints.append(j)
            self.bodies.append(int(mj_model.jnt_bodyid[jid]))
            qpos = int(mj_model.jnt_qposadr[jid])
            if name in followers:
                coupling = followers[name]
                leader = model.getJointId(coupling.leader)
                a, b = coupling.multiplier, coupling.offset
                self.G[mj_model.jnt_dofadr[jid], model.idx_vs[leader]] = a
                self.followers.append((qpos, model.idx_qs[leader], a, b))
                continue
            self.dof[model.idx_vs[j]] = mj_model.jnt_dofadr[jid]
            self.G[mj_model.jnt_dofadr[jid], model.idx_vs[j]] = 1.0
            if model.nqs[j] == 2:  # continuous: (cos, sin) in Pinocchio, the angle in MuJoCo
                self.continuous.append((model.idx_qs[j], qpos))
            else:
                q_index.append(model.idx_qs[j])
                qpos_index.append(qpos)
        self.q_index, self.qpos = np.array(q_index, int), np.array(qpos_index, int)
        # MuJoCo dof of each dof of the model without mimic joints (for the armature)
        self.free_dof = np.array(
            [mj_model.jnt_dofadr[names.index(free.names[j])] for j in range(1, free.njoints)],
            dtype=int,
        )

    def body_name(self, mj_model: Any, dof: int) -> str:
        """Name of the MuJoCo body moved by Pinocchio dof ``dof``."""
        return mj_model.body(int(mj_model.dof_bodyid[self.dof[dof]])).name

    def to_qpos(self, q: np.ndarray, out: np.ndarray) -> None:
        """Pinocchio configuration (nq,) into MuJoCo's qpos ``out``."""
        out[self.qpos] = q[self.q_index]
        for iq, iqpos in self.continuous:
            out[iqpos] = np.arctan2(q[iq + 1], q[iq])
        for iqpos, iq, a, b in self.followers:
            out[iqpos] = a * q[iq] + b

    def from_qpos(self, qpos: np.ndarray, nq: int) -> np.ndarray:
        """MuJoCo qpos as a Pinocchio configuration (nq,)."""
        q = np.empty(nq)
        q[self.q_index] = qpos[self.qpos]
        for iq, iqpos in self.continuous:
            q[iq], q[iq + 1] = np.cos(qpos[iqpos]), np.sin(qpos[iqpos])
        return q


@register_plant("mujoco")
class MujocoPlant(Plant):
    """The plant integrated by MuJoCo (see the module notes); arguments as :class:`Plant`.

    Coulomb friction is MuJoCo's ``frictionloss`` whatever the friction's ``sign_width``
    (a tanh sign has no MuJoCo counterpart). ``mj_model`` and ``mj_data`` are MuJoCo's.

    Raises:
        MissingExtraError: mujoco is not installed (extra ``mujoco``).
        EngineMismatchError: MuJoCo's model disagrees with Pinocchio's (joint, body named).

    """

    explicit_coulomb = False  # frictionloss: a constraint MuJoCo's solver holds, no chatter

    def __init__(
        self,
        robot: Robot,
        friction: JointFriction | None = None,
        disturbance: Callable[[float], np.ndarray | float] | None = None,
        payloads: Sequence[Payload] = (),
        torque_limit=None,
        substeps: int = 1,
    ):
        mujoco = self._mj = _mujoco()
        try:
            self.mj_model = _compile(mujoco, robot)
        except ValueError as err:
            raise EngineMismatchError(
                f"{robot.name}: MuJoCo cannot compile {robot.files.urdf}: {err}"
            ) from err
        self.mj_data = mujoco.MjData(self.mj_model)
        self._scratch = mujoco.MjData(self.mj_model)  # for mj_setConst, which moves qpos
        self.layout = _Layout(robot, self.mj_model)
        self._mj_stage = -1
        self._bad_acceleration = mujoco.mjtWarning.mjWARN_BADQACC
        super().__init__(
            robot, friction, disturbance, payloads, torque_limit, substeps, compiled=False
        )
        m = self.mj_model
        m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
        m.opt.gravity[:] = robot.model.gravity.linear
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(
            mujoco.mjtDisableBit.mjDSBL_LIMIT
        )
        dofs = self.layout.dof
        m.dof_damping[:], m.dof_frictionloss[:] = 0.0, 0.0  # a follower's: on its leader
        m.dof_damping[dofs] = self.friction.viscous
        m.dof_frictionloss[dofs] = self.friction.coulomb
        free = robot.model if robot.mimic is None else robot.mimic.free
        m.dof_armature[self.layout.free_dof] = np.asarray(free.armature, dtype=float)
        self._use_stage(0)
        self.check_against_pinocchio()
        self.reset(robot.q0, np.zeros(robot.nv))

    def _use_stage(self, index: int) -> None:
        """Write the inertias of stage ``index`` (0: before any payload) into MuJoCo."""
        if index == self._mj_stage:
            return
        m, model = self.mj_model, self._stages[index][1].model
        moving = set(self.layout.bodies)
        for body in range(1, m.nbody):
            if body not in moving:  # welded to the world (fused static bodies)
                m.body_mass[body], m.body_inertia[body] = 0.0, 0.0
        for j, body in zip(self.layout.joints, self.layout.bodies, strict=True):
            inertia = model.inertias[j]
            moments, axes = np.linalg.eigh(inertia.inertia)
            if np.linalg.det(axes) < 0:
                axes[:, 0] *= -1
            quaternion = np.empty(4)
            self._mj.mju_mat2Quat(quaternion, axes.flatten())
            m.body_mass[body] = inertia.mass
            m.body_ipos[body] = inertia.lever
            m.body_iquat[body] = quaternion
            m.body_inertia[body] = np.maximum(moments, 0.0)
        self._mj.mj_setConst(m, self._scratch)
        self._mj_stage = index

    def check_against_pinocchio(self, states: int = CHECKED_STATES, seed: int = 0) -> float:
        """Compare MuJoCo's M(q) and bias forces with Pinocchio's (``crba``, ``rnea`` with
        zero acceleration) at the home pose at rest and ``states`` random states.

        Returns:
            the largest relative difference found.

        Raises:
            EngineMismatchError: a difference above :data:`MATCH_TOLERANCE`, naming the joint.

        """
        robot, m, d = self._stages[self._mj_stage][1], self.mj_model, self._scratch
        rng = np.random.default_rng(seed)
        pin_data = robot.model.createData()
        cases = [(robot.q0, np.zeros(robot.nv))] + [
            (robot.integrate(robot.q0, rng.uniform(-1, 1, robot.nv)), rng.uniform(-1, 1, robot.nv))
            for _ in range(states)
        ]
        worst = 0.0
        M_mj = np.empty((m.nv, m.nv))
        G = self.layout.G
        for q, v in cases:
            self.layout.to_qpos(q, d.qpos)
            d.qvel[:] = G @ v
            self._mj.mj_forward(m, d)
            _full_mass_matrix(self._mj, m, d, M_mj)
            M_pin = robot.mass_matrix(q)
            bias_pin = (
                pin.rnea(robot.model, pin_data, q, v, np.zeros(robot.nv))
                if robot.mimic is None
                else robot.mimic.bias(q, v)
            )
            for what, ours, theirs in (
                ("mass matrix", G.T @ M_mj @ G, M_pin),
                ("bias forces", G.T @ d.qfrc_bias, bias_pin),
            ):
                scale = max(float(np.abs(theirs).max()), 1e-300)
                error = np.abs(ours - theirs).reshape(robot.nv, -1).max(axis=1) / scale
                worst = max(worst, float(error.max()))
                if error.max() > MATCH_TOLERANCE:
                    i = int(np.argmax(error))
                    raise EngineMismatchError(
                        f"{robot.name}: MuJoCo's {what} differs from Pinocchio's at joint "
                        f"{robot.joint_names[i]!r} (body {self.layout.body_name(m, i)!r}) by "
                        f"{error[i]:.3g} (relative) at q = {np.round(q, 4).tolist()}, "
                        f"dq = {np.round(v, 4).tolist()}"
                    )
        return worst

    def reset(self, q, dq, t: float = 0.0) -> None:
        """Put the plant at configuration q (nq,), velocity dq (nv,), time t [s]."""
        super().reset(q, dq, t)
        self._mj.mj_resetData(self.mj_model, self.mj_data)
        self.layout.to_qpos(self.q, self.mj_data.qpos)
        self.mj_data.qvel[:] = self.layout.G @ self.dq
        if self._mj_stage >= 0:
            self._use_stage(self.stage(self.t))

    def advance(self, tau: np.ndarray, dt: float) -> None:
        """Hold ``tau`` (nv,) [N m] for ``dt`` [s]: MuJoCo RK4 sub-steps.

        Raises:
            SimulationError: the state became non-finite, faster than ``DIVERGED_SPEED``, or
                MuJoCo found a bad acceleration.

        """
        if not dt > 0:
            raise InputError(f"dt must be a positive number, got {dt!r}")
        m, d, dofs = self.mj_model, self.mj_data, self.layout.dof
        self._use_stage(self.stage(self.t))
        tau = self.applied_torque(tau)
        steps = self.steps_per_period(dt)
        h = dt / steps
        m.opt.timestep = h
        bad_accelerations = d.warning[self._bad_acceleration].number
        t = self.t
        for _ in range(steps):
            applied = tau if self.disturbance is None else tau - self.disturbance(t + 0.5 * h)
            d.qfrc_applied[dofs] = applied
            self._mj.mj_step(m, d)
            t += h
        _ENGINE_MESSAGES.clear()  # the bad acceleration below says it
        if d.warning[self._bad_acceleration].number != bad_accelerations:
            raise SimulationError(
                "the plant diverged: MuJoCo found a bad acceleration and reset its state; "
                "try lower K, Lambda or Gamma",
                self.t + dt,
            )
        q, v = self.layout.from_qpos(d.qpos, self.robot.nq), d.qvel[dofs].copy()
        self._check_state(q, v, self.t + dt)
        self.q, self.dq, self.t = q, v, self.t + dt
