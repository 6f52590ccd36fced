"""Robot: a checked Pinocchio model with its inertial parameters and regressors."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..errors import InputError
from ..validation import positive_scalar, vector
from .base_parameters import RANK_TOLERANCE, BaseParameters
from .files import RobotFiles
from .friction import friction_regressor
from .mimic import Coupling, MimicMap
from .regressor import SlotineLiRegressor, dof_names

#: The share of the mass beyond a branch point that makes a branch the arm
#: (:meth:`Robot.tool_link`): below it for every branch, the branches are fingers.
ARM_SHARE = 2 / 3


class Robot:
    """A fixed-base manipulator: Pinocchio model, nominal parameters, regressors.

    Build it with :func:`load_robot`. Every vector argument is checked for size and finiteness.

    Args:
        name, files: as the attributes.
        model: the Pinocchio model with every joint moving on its own.
        q0: home configuration of ``model``.
        couplings: its mimic joints (:class:`~pinadapt.model.mimic.Coupling`), each moving
            with its leader: the robot's coordinates are then those of the joints that move
            on their own (:class:`~pinadapt.model.mimic.MimicMap`).

    Attributes:
        name: short name (``"ur5"``, ``"two_link"``, or the URDF file's stem).
        model: the ``pinocchio.Model`` (with mimic joints when there are couplings).
        files: where the description came from (:class:`~pinadapt.model.files.RobotFiles`).
        q0: home configuration (nq,): the SRDF reference pose when there is one, else neutral.
        mimic: the :class:`~pinadapt.model.mimic.MimicMap` of the couplings, or None.
        dynamics_regressor: the unchecked Slotine-Li regressor of the rigid-body dynamics
            (:class:`~pinadapt.model.regressor.SlotineLiRegressor`), for loops whose inputs
            were checked once.

    """

    def __init__(
        self,
        name: str,
        model: pin.Model,
        files: RobotFiles,
        q0: np.ndarray,
        couplings: Sequence[Coupling] = (),
    ):
        self.name = name
        self.couplings = tuple(couplings)
        self.mimic = MimicMap(model, self.couplings) if self.couplings else None
        self.model = model if self.mimic is None else self.mimic.model
        self.files = files
        q0 = np.array(q0, dtype=float)
        self.q0 = q0 if self.mimic is None else self.mimic.reduced(q0)
        self.dynamics_regressor = SlotineLiRegressor(self.model, mimic=self.mimic)
        self._data = self.model.createData()
        self._base_parameters: dict[tuple, BaseParameters] = {}
        self._unbounded_joints = [j for j in range(1, self.model.njoints) if self.model.nqs[j] == 2]

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, nq={self.nq}, nv={self.nv}, parameters={self.n_parameters})"

    @property
    def nq(self) -> int:
        """Size of a configuration vector."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Number of degrees of freedom (size of velocity, torque)."""
        return self.model.nv

    @property
    def n_parameters(self) -> int:
        """Length of :meth:`parameters`."""
        return self.dynamics_regressor.n_parameters

    @property
    def joint_names(self) -> list[str]:
        """One name per degree of freedom, shape (nv,)."""
        return dof_names(self.model)

    @property
    def joint_units(self) -> list[str]:
        """Unit of each degree of freedom's position, ``"m"`` (prismatic) or ``"rad"``, (nv,)."""
        units = []
        for j in range(1, self.model.njoints):
            prismatic = self.model.joints[j].shortname().startswith("JointModelP")
            units += ["m" if prismatic else "rad"] * self.model.nvs[j]
        return units

    @property
    def damping(self) -> np.ndarray:
        """Viscous friction per joint from the URDF ``<dynamics damping>``, (nv,) [N m s/rad]."""
        return np.array(self.model.damping, dtype=float)

    @property
    def coulomb_friction(self) -> np.ndarray:
        """Coulomb friction per joint from the URDF ``<dynamics friction>``, (nv,) [N m]."""
        return np.array(self.model.friction, dtype=float)

    @property
    def effort_limit(self) -> np.ndarray:
        """Torque limit per joint from the URDF ``<limit effort>``, (nv,) [N m]."""
        return np.array(self.model.effortLimit, dtype=float)

    def parameters(self) -> np.ndarray:
        """Standard inertial parameters, (10 * nbodies [+ nv],); see
        :meth:`~pinadapt.model.regressor.SlotineLiRegressor.parameters`.
        """
        return self.dynamics_regressor.parameters()

    def parameter_names(self) -> list[str]:
        """Names of :meth:`parameters`, ``"<joint>.<field>"``."""
        return self.dynamics_regressor.parameter_names()

    def base_parameters(
        self, samples: int = 200, seed: int = 0, tolerance: float = RANK_TOLERANCE
    ) -> BaseParameters:
        """The base parameters of :meth:`parameters` (:class:`~pinadapt.model.base_parameters.
        BaseParameters`): pivoted QR of the regressor stacked at ``samples`` random states
        drawn with ``seed``; computed once per argument set.
        """
        key = (samples, seed, tolerance)
        if key not in self._base_parameters:
            self._base_parameters[key] = BaseParameters(
                self.dynamics_regressor, self.model, samples, seed, tolerance
            )
        return self._base_parameters[key]

    def regressor(self, q, dq, dq_r, ddq_r) -> np.ndarray:
        """Slotine-Li regressor Y, (nv, n_parameters): Y @ parameters() = M(q) ddq_r +
        C(q, dq) dq_r + g(q).

        Args:
            q: configuration (nq,); dq: velocity (nv,) [rad/s];
            dq_r: reference velocity (nv,); ddq_r: reference acceleration (nv,) [rad/s^2].

        """
        q = self.configuration(q, "q")
        dq, dq_r, ddq_r = (
            vector(x, self.nv, n) for x, n in ((dq, "dq"), (dq_r, "dq_r"), (ddq_r, "ddq_r"))
        )
        with np.errstate(over="ignore", invalid="ignore"):
            Y = self.dynamics_regressor(q, dq, dq_r, ddq_r)
        if not np.isfinite(Y).all():
            raise InputError(
                f"{self.name}: the regressor at these q, dq, dq_r, ddq_r leaves double precision "
                f"(|dq| up to {np.abs(dq).max():.3g}, |dq_r| {np.abs(dq_r).max():.3g}, "
                f"|ddq_r| {np.abs(ddq_r).max():.3g})"
            )
        return Y

    def friction_regressor(self, dq_r, sign_width: float | None = None) -> np.ndarray:
        """Yf(dq_r) = [diag(dq_r), diag(sgn(dq_r))], (nv, 2 nv); a tanh sign of the given
        width [rad/s] when ``sign_width`` is set.
        """
        if sign_width is not None:
            sign_width = positive_scalar(sign_width, "sign_width")
        return friction_regressor(vector(dq_r, self.nv, "dq_r"), sign_width)

    def configuration(self, q, name: str = "q") -> np.ndarray:
        """``q`` checked as a configuration: shape (nq,), finite, unit cos/sin pairs."""
        return self.normalized(vector(q, self.nq, name), name)

    def normalized(self, q: np.ndarray, name: str = "q") -> np.ndarray:
        """A finite float ``q`` (nq,) with the (cos, sin) pair of each continuous joint
        checked (nonzero norm) and scaled to unit norm: ``q`` itself when there is none.
        """
        for j in self._unbounded_joints:
            pair = q[self.model.idx_qs[j] : self.model.idx_qs[j] + 2]
            if not np.hypot(*pair) > 1e-9:
                raise InputError(
                    f"{name}: the (cos, sin) pair of continuous joint {self.model.names[j]!r} "
                    f"has norm zero: {pair.tolist()}"
                )
        return pin.normalize(self.model, q) if self._unbounded_joints else q

    def angles(self, q: np.ndarray) -> np.ndarray:
        """Joint positions (N, nv) [rad or m] of configurations q (N, nq): the value of each
        1-DOF joint, the angle of each continuous one (from its (cos, sin) pair, unwrapped
        along the rows).
        """
        q = np.asarray(q, dtype=float)
        neutral = pin.neutral(self.model)
        if self.nq == self.nv:
            return q - neutral
        angles = np.array([pin.difference(self.model, neutral, row) for row in q])
        return np.unwrap(angles, axis=0)

    def difference(self, q: np.ndarray, q_goal: np.ndarray) -> np.ndarray:
        """q_goal - q in the tangent space, (nv,): ``pinocchio.difference(model, q, q_goal)``."""
        return pin.difference(self.model, q, q_goal)

    def integrate(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Q moved by the tangent vector v, (nq,): ``pinocchio.integrate(model, q, v)``."""
        return pin.integrate(self.model, q, v)

    def mass_matrix(self, q) -> np.ndarray:
        """Joint-space inertia M(q), full symmetric (nv, nv), armature included."""
        if self.mimic is not None:
            return self.mimic.mass_matrix(self.configuration(q))
        M = pin.crba(self.model, self._data, self.configuration(q))
        return np.triu(M) + np.triu(M, 1).T

    def with_payload(self, mass: float, link: str, offset=(0.0, 0.0, 0.0)) -> Robot:
        """A copy carrying a point mass ``mass`` [kg] at ``offset`` (3,) [m] in the frame of
        ``link`` (any link or frame name of the model). The original is unchanged.
        """
        mass = positive_scalar(mass, "payload mass")
        offset = vector(offset, 3, "payload offset")
        frame = self._frame(link)
        if frame.parentJoint == 0:
            raise InputError(f"{link!r} is fixed to the base: a payload there does not move")
        model, q0 = self.uncoupled()
        lever = frame.placement.act(offset)
        point = pin.Inertia(mass, lever, np.zeros((3, 3)))
        model.inertias[frame.parentJoint] = model.inertias[frame.parentJoint] + point
        _check_finite_inertias(model, f"payload mass {mass:g} kg at offset {offset.tolist()} m")
        return Robot(self.name, model, self.files, q0, self.couplings)

    def uncoupled(self) -> tuple[pin.Model, np.ndarray]:
        """A copy of the model with every joint moving on its own, and q0 in its
        coordinates: the model a :class:`Robot` with :attr:`couplings` is built from.
        """
        if self.mimic is None:
            return self.model.copy(), self.q0.copy()
        return self.mimic.free.copy(), self.mimic.configuration(self.q0)

    def _frame(self, link: str) -> pin.Frame:
        """The frame named ``link``: its link (body frame) when a joint or sensor frame has
        the same name.
        """
        if not isinstance(link, str):
            raise InputError(f"a link name must be a string, got {link!r}")
        frames = [f for f in self.model.frames if f.name == link]
        if not frames:
            links = [f.name for f in self.model.frames if f.type == pin.FrameType.BODY]
            raise InputError(f"no link or frame {link!r} in {self.name}; links: {links}")
        bodies = [f for f in frames if f.type == pin.FrameType.BODY]
        return (bodies or frames)[0]

    def massless_joints(self) -> list[str]:
        """Joints that move no mass at q0 (a zero diagonal of M(q0)): M is singular there,
        so their motion is not determined by any torque.
        """
        inertia = np.diag(self.mass_matrix(self.q0))
        tiny = 1e-12 * max(1.0, float(inertia.max()))
        names = self.joint_names
        return sorted({names[v] for v in np.flatnonzero(inertia <= tiny)})

    def with_locked_joints(self, names: list[str]) -> Robot:
        """A copy with the joints ``names`` fixed at their q0 (``pinocchio.buildReducedModel``);
        the others keep their limits, damping, friction and armature. Holding a mimic
        joint's leader holds the joint too; a mimic joint is held only with its leader.
        """
        model, q0 = self.uncoupled()
        unknown = [n for n in names if not model.existJointName(n)]
        if unknown:
            raise InputError(f"{self.name} has no joints {unknown}; joints: {self.joint_names}")
        held = set(names)
        for coupling in self.couplings:
            if coupling.follower in held and coupling.leader not in held:
                raise InputError(
                    f"{self.name}: joint {coupling.follower!r} moves with {coupling.leader!r} "
                    f"(<mimic>): hold {coupling.leader!r}, which holds the joints that follow it"
                )
        names = list(names) + [c.follower for c in self.couplings if c.leader in held]
        couplings = [c for c in self.couplings if c.leader not in held]
        ids = sorted({model.getJointId(n) for n in names})
        # A link and a fixed joint may share a name (two frames of one name), which
        # buildReducedModel cannot look up: reduce with the later ones renamed, then rename back.
        unique, renamed, seen = model.copy(), {}, set()
        for i, frame in enumerate(model.frames):
            if frame.name in seen and frame.type != pin.FrameType.JOINT:
                renamed[f"{frame.name}\x00{i}"] = frame.name
                unique.frames[i].name = f"{frame.name}\x00{i}"
            seen.add(frame.name)
        try:
            reduced = pin.buildReducedModel(unique, ids, q0)
        except (ValueError, RuntimeError) as err:
            raise InputError(f"{self.name}: cannot hold joints {names} at q0: {err}") from None
        for i in range(len(reduced.frames)):
            if reduced.frames[i].name in renamed:
                reduced.frames[i].name = renamed[reduced.frames[i].name]
        kept = [
            i
            for j in range(1, model.njoints)
            if j not in ids
            for i in range(model.idx_qs[j], model.idx_qs[j] + model.nqs[j])
        ]
        return Robot(self.name, reduced, self.files, q0[kept], couplings)

    def with_scaled_inertia(self, factor: float) -> Robot:
        """A copy whose every body's mass, first and second moments are multiplied by
        ``factor`` > 0 (a uniformly heavier or lighter robot).
        """
        factor = positive_scalar(factor, "inertia scale factor")
        model, q0 = self.uncoupled()
        for j in range(1, model.njoints):
            inertia = model.inertias[j]
            model.inertias[j] = pin.Inertia(
                factor * inertia.mass, inertia.lever, factor * inertia.inertia
            )
        _check_finite_inertias(model, f"inertias scaled by {factor:g}")
        return Robot(self.name, model, self.files, q0, self.couplings)

    def position_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) position limit of each degree of freedom, (nv,) each [rad or m];
        -inf, inf for continuous joints and where the URDF declares none (lower == upper).
        """
        model = self.model
        lower, upper = np.full(self.nv, -np.inf), np.full(self.nv, np.inf)
        for j in range(1, model.njoints):
            if model.nqs[j] == model.nvs[j] == 1:
                low, high = (
                    model.lowerPositionLimit[model.idx_qs[j]],
                    model.upperPositionLimit[model.idx_qs[j]],
                )
                if np.isfinite(low) and np.isfinite(high) and high > low:
                    lower[model.idx_vs[j]], upper[model.idx_vs[j]] = low, high
        return lower, upper

    @property
    def velocity_limit(self) -> np.ndarray:
        """Speed limit of each degree of freedom from the URDF, (nv,) [rad/s or m/s]; inf
        where none is declared (0).
        """
        limit = np.array(self.model.velocityLimit, dtype=float)
        return np.where(limit > 0, limit, np.inf)

    def friction_scales(self) -> np.ndarray:
        """The magnitude of each friction coefficient, (2 nv,) [Fv (N m s/rad) then Fc (N m)]:
        max(M_jj(q0) x 1 s^-1, URDF damping) and max(M_jj(q0) x 1 rad/s^2, URDF friction), the
        friction a joint of that inertia has when it is felt (the default scenario's true
        friction is 0.5 and 1.0 times these). All > 0.
        """
        inertia = np.diag(self.mass_matrix(self.q0))
        return np.concatenate(
            (np.maximum(inertia, self.damping), np.maximum(inertia, self.coulomb_friction))
        )

    def total_mass(self) -> float:
        """Sum of the body masses [kg]."""
        return float(sum(self.model.inertias[j].mass for j in range(1, self.model.njoints)))

    def tool_link(self) -> str:
        """The link that carries a tool or a payload: the end of the arm, never a finger.

        From the base, follow the moving joints that carry mass. Where the chain branches:

        - a branch that holds at least :data:`ARM_SHARE` of the mass beyond the branch point
          is the arm (beside a head, a wheel): go on into it;
        - otherwise, branches that together weigh less than the body they leave are fingers
          (a gripper's, a hand's): stop, the tool is that body's link;
        - otherwise they are arms (two arms on a torso), and so is every branch at the fixed
          base: go on into the heaviest.

        The link is the one the last joint reached moves.
        """
        model = self.model
        data = model.createData()
        pin.computeSubtreeMasses(model, data)
        children: dict[int, list[int]] = {j: [] for j in range(model.njoints)}
        for j in range(1, model.njoints):
            children[model.parents[j]].append(j)
        joint = 0
        while True:
            branches = [k for k in children[joint] if data.mass[k] > 0]
            if not branches:
                break
            heaviest = max(branches, key=lambda k: data.mass[k])
            carried = sum(data.mass[k] for k in branches)
            fingers = joint != 0 and carried < model.inertias[joint].mass
            if data.mass[heaviest] < ARM_SHARE * carried and fingers:
                break
            joint = heaviest
        for frame in model.frames:
            if frame.type == pin.FrameType.BODY and frame.parentJoint == joint:
                return frame.name
        raise InputError(f"{self.name}: no link is attached to joint {model.names[joint]!r}")


def _check_finite_inertias(model: pin.Model, what: str) -> None:
    """Raise InputError when a body's inertia of ``model`` (made with ``what``) is not
    finite: mass, first or second moment beyond double precision.
    """
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        if not np.isfinite(inertia.toDynamicParameters()).all():
            raise InputError(
                f"{what} makes the inertia of the body of joint {model.names[j]!r} leave "
                "double precision"
            )
