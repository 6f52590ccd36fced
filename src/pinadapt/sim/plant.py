"""The simulated "true" robot: dynamics, friction, disturbance, payload events, torque limits.

    M(q) ddq + C(q, dq) dq + g(q) + F(dq) + tau_d(t) = sat(tau)            (2.1)

The torque is held over each control period; inside it the state is integrated with
classical Runge-Kutta 4 in fixed sub-steps, ddq from Pinocchio's ABA. For the 1-DOF joints
pinadapt supports, RK4 on (q, dq) with ``pinocchio.integrate`` is exact Lie-group RK4.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin

from ..compiled import choose, make_rk4, unavailable_reason, warn_unavailable
from ..errors import CompiledUnavailableError, InputError, SimulationError
from ..model.friction import JointFriction
from ..model.mimic import MimicMap
from ..model.robot import Robot
from ..validation import vector
from .perturbations import Payload, SineDisturbance
from .plants import register_plant

#: Speed (sum of ``|dq_i|``) [rad/s or m/s] beyond which the plant is declared diverged.
DIVERGED_SPEED = 1e4

#: The most RK4 sub-steps per control period. Stiffer friction than that (a decay rate above
#: MAX_SUBSTEPS / dt) is refused before the run: the work of a period stays bounded.
MAX_SUBSTEPS = 1000
#: A divergence message names the Coulomb friction as the cause when the speed it alone gives
#: a joint in one RK4 step (h Fc_i (M^-1)_ii) is at least this [rad/s or m/s]: a chatter
#: within two orders of magnitude of DIVERGED_SPEED. From DIVERGED_SPEED on, it is refused.
CHATTER_NAMED = 1e-2 * DIVERGED_SPEED


@register_plant("pinocchio")
class Plant:
    """The robot being controlled, integrated over each control period (the engine
    ``pinocchio``: RK4 with Pinocchio's ABA).

    The exact-sign Coulomb friction is integrated explicitly: a joint held at rest by it
    chatters, its speed changing by up to h Fc_i (M^-1)_ii per RK4 step of h [s]. A period
    whose chatter would reach :data:`DIVERGED_SPEED` is refused (:meth:`steps_per_period`).

    Args:
        robot: the true robot (may differ from the controller's model).
        friction: :class:`~pinadapt.model.friction.JointFriction`; None means frictionless.
        disturbance: callable t -> torque (nv,) or scalar [N m], subtracted from the input.
        payloads: :class:`~pinadapt.sim.perturbations.Payload` events; each adds its mass
            from its time on.
        torque_limit: None, ``"urdf"`` (the URDF effort limits) or (nv,) [N m]: the applied
            torque is clipped to +-limit.
        substeps: the least number of RK4 steps per control period. More are taken when the
            friction makes the dynamics stiff: each step is at most :attr:`max_step`.
        compiled: integrate each period in C++ (:mod:`pinadapt.compiled`): None (default)
            when the extension is installed and the disturbance is None or a
            :class:`~pinadapt.sim.perturbations.SineDisturbance`, True to require it, False
            for the Python RK4 (the reference). :attr:`compiled` tells which one runs.

    """

    #: Whether the Coulomb friction is integrated explicitly (and can chatter); MuJoCo holds
    #: it as a constraint.
    explicit_coulomb = True

    def __init__(
        self,
        robot: Robot,
        friction: JointFriction | None = None,
        disturbance: Callable[[float], np.ndarray | float] | None = None,
        payloads: Sequence[Payload] = (),
        torque_limit=None,
        substeps: int = 1,
        compiled: bool | None = None,
    ):
        self.robot = robot
        nv = robot.nv
        self.friction = (
            friction if friction is not None else JointFriction(np.zeros(nv), np.zeros(nv))
        )
        if self.friction.viscous.size != nv:
            raise InputError(f"friction has {self.friction.viscous.size} joints, the robot {nv}")
        self.disturbance = disturbance
        self.payloads = tuple(sorted(payloads, key=lambda p: p.time))
        self._stages = [(-np.inf, robot)]
        current = robot
        for payload in self.payloads:
            current = current.with_payload(payload.mass, payload.link, payload.offset)
            self._stages.append((float(payload.time), current))
        self.torque_limit = self._torque_limit(torque_limit)
        if not isinstance(substeps, int | np.integer) or substeps < 1:
            raise InputError(f"substeps must be a positive integer, got {substeps!r}")
        self.substeps = int(substeps)
        # Pinocchio's ABA refuses mimic joints: the stage's MimicMap stands in for its data
        self._datas = [
            stage.model.createData() if stage.mimic is None else stage.mimic
            for _, stage in self._stages
        ]
        self._stage_start, self._stage_end = np.inf, -np.inf
        self._current = (robot, self._datas[0])  # replaced at the first _stage_at
        self._current_index = 0
        self._ones, self._ones_q = np.ones(nv), np.ones(robot.nq)
        self._torque_shape = (nv,)
        self._period = (math.nan, 0, 0)  # (dt, substeps, RK4 steps) of the last period
        self._friction_buffer = np.empty(nv)
        self._stage_velocities, self._stage_accelerations = np.empty((2, 4, nv))
        self._rk4_weights = np.array([1.0, 2.0, 2.0, 1.0]) / 6.0
        self.reset(robot.q0, np.zeros(nv))
        for index, payload in enumerate(self.payloads, start=1):
            start, stage = self._stages[index]
            M = stage.mass_matrix(robot.q0)
            if not np.isfinite(M).all():
                raise InputError(
                    f"{robot.name}: with the payload from t = {start:g} s the mass matrix is not "
                    "finite (payload mass beyond double precision)"
                )
            if _singular(M):
                raise InputError(
                    f"{robot.name}: with the payload from t = {start:g} s ({payload.mass:g} kg "
                    f"on {payload.link}) the mass matrix at q0 is singular in double precision "
                    "(condition number beyond 1e12): the payload outweighs the arm"
                )
        self.max_step = self._stable_step()  # after reset: M(q0) is known to be definite
        self._coulomb_acceleration = self._coulomb_accelerations()
        self._rk4_compiled = None
        choice = choose(compiled)
        if choice is not False:
            self._rk4_compiled, reason = self._compiled_rk4()
            if self._rk4_compiled is None and choice:
                raise CompiledUnavailableError(str(reason))
            if self._rk4_compiled is None and unavailable_reason() is not None:
                warn_unavailable()

    def _compiled_rk4(self):
        disturbance = self.disturbance
        if disturbance is not None and type(disturbance) is not SineDisturbance:
            return None, f"the disturbance is a {type(disturbance).__name__}, not a sine"
        if disturbance is not None and np.ndim(disturbance.amplitude) != 0:
            return None, "the disturbance has one amplitude per joint"
        amplitude, frequency = (
            (0.0, 0.0)
            if disturbance is None
            else (float(disturbance.amplitude), float(disturbance.frequency))
        )
        friction = self.friction
        return make_rk4(
            [stage for _, stage in self._stages],
            friction.viscous,
            friction.coulomb,
            friction.sign_width,
            amplitude,
            frequency,
        )

    @property
    def compiled(self) -> bool:
        """Whether each period is integrated in C++ (else the Python RK4)."""
        return self._rk4_compiled is not None

    @property
    def disturbance(self) -> Callable[[float], np.ndarray | float] | None:
        """tau_d(t) [N m], or None."""
        return self._disturbance

    @disturbance.setter
    def disturbance(self, value: Callable[[float], np.ndarray | float] | None) -> None:
        """A new disturbance: the compiled RK4 takes it if it can, else the Python one runs."""
        self._disturbance = value
        if getattr(self, "_rk4_compiled", None) is not None:
            self._rk4_compiled, _ = self._compiled_rk4()

    def _torque_limit(self, limit) -> np.ndarray | None:
        if limit is None:
            return None
        if isinstance(limit, str):
            if limit != "urdf":
                raise InputError(f"torque_limit must be None, 'urdf' or (nv,), got {limit!r}")
            limit = self.robot.effort_limit
        limit = vector(limit, self.robot.nv, "torque_limit")
        if np.any(limit <= 0):
            raise InputError(f"torque limits must be > 0, got {limit.tolist()}")
        return limit

    def reset(self, q, dq, t: float = 0.0) -> None:
        """Put the plant at configuration q (nq,), velocity dq (nv,), time t [s]."""
        self.q = self.robot.configuration(q, "initial q")
        self.dq = vector(dq, self.robot.nv, "initial dq")
        self.t = float(t)
        self._check_mass_matrix()

    def _check_mass_matrix(self) -> None:
        M = self.robot.mass_matrix(self.q)
        if not np.isfinite(M).all():
            raise InputError(
                f"{self.robot.name}: the mass matrix at the initial configuration is not finite "
                "(inertias beyond double precision): the plant cannot be simulated"
            )
        if _singular(M):
            light = [self.robot.joint_names[i] for i in np.flatnonzero(np.diag(M) <= 1e-12)]
            raise InputError(
                f"{self.robot.name}: the mass matrix is singular at the initial configuration"
                + (f"; joints that move no mass: {light}" if light else "")
                + ": the plant cannot be simulated"
            )

    def stage(self, t: float) -> int:
        """Index of the robot variant in force at time t (0 before the first payload)."""
        index = 0
        for i, (start, _) in enumerate(self._stages):
            if t >= start - 1e-12:
                index = i
        return index

    def robot_at(self, t: float) -> Robot:
        """The true robot at time t [s], payloads included."""
        return self._stages[self.stage(t)][1]

    def applied_torque(self, tau: np.ndarray) -> np.ndarray:
        """Tau after the torque limits (nv,)."""
        if self.torque_limit is None:
            return tau
        return np.clip(tau, -self.torque_limit, self.torque_limit)

    def advance(self, tau: np.ndarray, dt: float) -> None:
        """Hold ``tau`` (nv,) [N m] for ``dt`` [s] and integrate the state.

        Raises:
            InputError: dt is not a positive number, or tau is not (nv,).
            SimulationError: the state became non-finite or faster than ``DIVERGED_SPEED``.

        """
        if dt != self._period[0] or self.substeps != self._period[1]:
            if not 0 < dt < math.inf:  # an infinite dt would reach math.ceil(nan) below
                raise InputError(f"dt must be a positive number, got {dt!r}")
            self._period = (dt, self.substeps, self.steps_per_period(dt))
        steps = self._period[2]
        if type(tau) is not np.ndarray or tau.dtype != np.float64:
            tau = np.asarray(tau, dtype=float)
        if tau.shape != self._torque_shape:
            raise InputError(f"tau must have shape {self._torque_shape}, got {tau.shape}")
        t = self.t
        robot, data = self._stage_at(t)
        tau = self.applied_torque(tau)
        if self._rk4_compiled is not None:
            q, v, speed, q_sum = self._rk4_compiled.advance(
                self._current_index, self.q, self.dq, tau, t, dt, steps
            )
            if not (speed < DIVERGED_SPEED and math.isfinite(q_sum)):
                self._diverged(v, t + dt, dt / steps)
        else:
            h = dt / steps
            q, v = self.q, self.dq
            for _ in range(steps):
                q, v = self._rk4(robot.model, data, q, v, tau, t, h)
                t += h
            self._check_state(q, v, self.t + dt, h)
        self.q, self.dq, self.t = q, v, self.t + dt

    def _check_state(self, q: np.ndarray, v: np.ndarray, t: float, h: float = 0.0) -> None:
        """Raise SimulationError (at time t [s]) if (q, v) is non-finite or too fast; ``h``
        [s] is the RK4 step just taken (0: the Coulomb chatter is not judged).
        """
        if not (np.abs(v) @ self._ones < DIVERGED_SPEED and math.isfinite(q @ self._ones_q)):
            self._diverged(v, t, h)

    def _diverged(self, v: np.ndarray, t: float, h: float) -> None:
        """Raise the SimulationError of a plant that diverged at time t [s], its velocity v."""
        speed = f"{np.abs(v).max():.3g}" if np.isfinite(v).all() else "a non-finite value"
        joint, chatter = self._coulomb_chatter(h)
        if chatter >= CHATTER_NAMED:
            raise SimulationError(
                f"the plant diverged (|dq| up to {speed}): "
                f"{self._chatter_text(joint, chatter, h)}: with the exact sign, the joint "
                "chatters about rest by that much; lower the Coulomb friction or dt (or K, "
                "Lambda or Gamma)",
                t,
            )
        raise SimulationError(
            f"the plant diverged (|dq| up to {speed}): the gains are too high for the "
            "control period or the adaptation is unstable; try lower K, Lambda or Gamma",
            t,
        )

    def _coulomb_accelerations(self) -> np.ndarray:
        """Fc_i (M^-1)_ii (nv,) [rad/s^2 or m/s^2] at q0, the largest over the payload stages:
        the acceleration the Coulomb friction alone gives each joint (0 where the engine
        holds the friction itself, :attr:`explicit_coulomb` False).
        """
        worst = np.zeros(self.robot.nv)
        if not self.explicit_coulomb:
            return worst
        with np.errstate(over="ignore", invalid="ignore"):
            for _, stage in self._stages:
                root = np.linalg.inv(np.linalg.cholesky(stage.mass_matrix(self.robot.q0)))
                inverse_diagonal = np.einsum("ij,ij->j", root, root)  # (M^-1)_ii
                worst = np.fmax(worst, self.friction.coulomb * inverse_diagonal)
        return worst

    def _coulomb_chatter(self, h: float) -> tuple[int, float]:
        """(joint index, speed [rad/s or m/s]): the largest h Fc_i (M^-1)_ii, the speed the
        Coulomb friction alone changes a joint's by in one RK4 step of ``h`` [s].
        """
        with np.errstate(over="ignore", invalid="ignore"):
            chatter = h * self._coulomb_acceleration
        chatter = np.where(np.isnan(chatter), np.inf, chatter)
        joint = int(np.argmax(chatter))
        return joint, float(chatter[joint])

    def _chatter_text(self, joint: int, chatter: float, h: float) -> str:
        """What the Coulomb friction of ``joint`` does in a step of ``h`` [s], for messages."""
        size = (
            f"{chatter:.3g} rad/s or m/s"
            if math.isfinite(chatter)
            else "more than double precision holds"
        )
        return (
            f"the Coulomb friction of joint {self.robot.joint_names[joint]!r} (Fc = "
            f"{self.friction.coulomb[joint]:.3g} N m or N) changes its speed by {size} in one "
            f"RK4 step of {h:g} s (h Fc (M^-1)_ii at the initial configuration)"
        )

    def steps_per_period(self, dt: float) -> int:
        """RK4 steps in a period of ``dt`` [s]: ``substeps``, or more if the step would
        exceed :attr:`max_step`.

        Raises:
            InputError: the friction needs more than :data:`MAX_SUBSTEPS` steps, or the
                Coulomb friction's chatter in one step reaches :data:`DIVERGED_SPEED`.

        """
        needed = dt / self.max_step if self.max_step > 0 else math.inf
        if needed > MAX_SUBSTEPS:
            joint, damping = self._stiffest
            raise InputError(
                f"{self.robot.name}: the friction of joint {joint!r} (damping {damping:.3g} "
                f"N m s/rad or N s/m at the initial configuration) decays faster than the plant "
                f"can integrate: a period dt = {dt:g} s would need {needed:.3g} RK4 sub-steps, "
                f"more than the cap of {MAX_SUBSTEPS}; lower the viscous (or Coulomb) friction "
                "or dt"
            )
        steps = max(self.substeps, math.ceil(needed - 1e-9))
        chattering, chatter = self._coulomb_chatter(dt / steps)
        if not chatter < DIVERGED_SPEED:
            raise InputError(
                f"{self.robot.name}: {self._chatter_text(chattering, chatter, dt / steps)}, at or "
                f"beyond the divergence speed of {DIVERGED_SPEED:g}: with the exact sign, the "
                "joint would chatter about rest by that much; lower the Coulomb friction or dt"
            )
        return steps

    def _stable_step(self) -> float:
        """The largest RK4 step [s] that the friction's decay rates allow, with margin.

        Viscous friction (and a smooth Coulomb sign, slope Fc / width) damps the joints at
        rates lambda, the eigenvalues of M(q0)^-1 D with D = diag(Fv + Fc / width). Explicit
        RK4 is stable for h lambda < 2.78; this keeps h lambda <= 1.
        """
        damping = self.friction.viscous.copy()
        if self.friction.sign_width is not None:
            damping += self.friction.coulomb / self.friction.sign_width
        self._stiffest = (self.robot.joint_names[int(np.argmax(damping))], float(damping.max()))
        if not np.any(damping > 0):
            return math.inf
        fastest = 0.0
        with np.errstate(over="ignore", invalid="ignore"):
            for _, stage in self._stages:
                M = stage.mass_matrix(self.robot.q0)
                root = np.linalg.inv(np.linalg.cholesky(M))
                weighted = root @ np.diag(damping) @ root.T
                if not np.isfinite(weighted).all():
                    return 0.0  # a decay too fast for double precision: steps_per_period refuses
                rates = np.linalg.eigvalsh(weighted)
                fastest = max(fastest, float(rates[-1]))
                # the joint whose own decay rate (D_ii (M^-1)_ii) is fastest, for the message
                own = damping * np.diag(root.T @ root)
                stiffest = int(np.argmax(own))
                self._stiffest = (self.robot.joint_names[stiffest], float(damping[stiffest]))
        return math.inf if fastest <= 0 else 1.0 / fastest

    def _stage_at(self, t: float):
        """(robot, data) in force at t, remembering the stage between calls."""
        if not self._stage_start <= t < self._stage_end:
            index = self.stage(t)
            self._stage_start = self._stages[index][0] - 1e-12
            following = self._stages[index + 1][0] if index + 1 < len(self._stages) else np.inf
            self._stage_end = following - 1e-12
            self._current = (self._stages[index][1], self._datas[index])
            self._current_index = index
        return self._current

    def _load(self, tau_d: np.ndarray, v: np.ndarray) -> np.ndarray:
        """tau_d - F(v), with tau_d = tau - tau_dist: the force that accelerates the robot."""
        return tau_d - self.friction.torque(v, out=self._friction_buffer)

    @staticmethod
    def _aba(model: pin.Model, data, q: np.ndarray, v: np.ndarray, tau: np.ndarray):
        """The acceleration (nv,): Pinocchio's ABA, or for a robot with mimic joints (which
        it refuses) M^-1 (tau - h) of its MimicMap, which stands in for the data.
        """
        if isinstance(data, MimicMap):
            return data.acceleration(q, v, tau)
        return pin.aba(model, data, q, v, tau)

    def _rk4(self, model, data, q, v, tau, t, h):
        """One classical Runge-Kutta 4 step of (q, v) over h [s] (new arrays)."""
        half = 0.5 * h
        if self.disturbance is None:
            start = middle = end = tau
        else:
            disturbance = self.disturbance
            start, middle, end = (
                tau - disturbance(t),
                tau - disturbance(t + half),
                tau - disturbance(t + h),
            )
        V, A = self._stage_velocities, self._stage_accelerations  # rows: the 4 stages
        V[0] = v
        A[0] = self._aba(model, data, q, v, self._load(start, v))
        np.multiply(A[0], half, out=V[1])
        V[1] += v
        A[1] = self._aba(
            model, data, pin.integrate(model, q, half * v), V[1], self._load(middle, V[1])
        )
        np.multiply(A[1], half, out=V[2])
        V[2] += v
        A[2] = self._aba(
            model, data, pin.integrate(model, q, half * V[1]), V[2], self._load(middle, V[2])
        )
        np.multiply(A[2], h, out=V[3])
        V[3] += v
        A[3] = self._aba(
            model, data, pin.integrate(model, q, h * V[2]), V[3], self._load(end, V[3])
        )
        weights = self._rk4_weights * h  # h/6 (1, 2, 2, 1)
        return pin.integrate(model, q, weights @ V), v + weights @ A


def _singular(M: np.ndarray) -> bool:
    """Whether the finite mass matrix M (nv, nv) is singular beyond what the integration can
    use: its smallest eigenvalue at most 1e-12 of its largest entry (or of 1).
    """
    return bool(np.linalg.eigvalsh(M)[0] <= 1e-12 * max(1.0, np.abs(M).max()))
