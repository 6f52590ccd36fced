"""The adaptive controller of equation (2.5): Slotine-Li structure, pluggable estimation law.

    q~ = q_des - q,  dq_r = dq_des + Lambda q~,  ddq_r = ddq_des + Lambda dq~
    sigma = dq_r - dq
    tau = Y(q, dq, dq_r, ddq_r) pi_hat + Yf(dq_r) beta_hat + K sigma

then pi_hat advances with u = Y' sigma and beta_hat with Yf' sigma. K is a constant
positive definite matrix or, with :class:`InertiaScaledGain`, K(q) = k M(q) from the
controller's own model (the same bandwidth k in every configuration).
A law that learns from the prediction error (``prediction_bandwidth`` set, e.g.
``"composite"``) first gets the filtered regressor and torque of the measured q, dq and the
torque of the previous period (the commanded one: with torque limits, what the plant
applied may differ).
The same period runs as one C++ call when the optional compiled extension is there
(:mod:`pinadapt.compiled`).

"""

from __future__ import annotations

import contextvars
import copy
import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .compiled import choose, make_period, unavailable_reason, warn_unavailable, write_back
from .errors import CompiledUnavailableError, EstimatorOverflowError, InputError, SimulationError
from .laws import AdaptationScaling, EstimationLaw, ParameterLayout, make_law, stack
from .model.base_parameters import BaseParameters
from .model.filtered import FilteredRegressor
from .model.friction import sign
from .model.regressor import Regressor, SlotineLiRegressor
from .model.robot import Robot
from .validation import diagonal_of, gain_matrix, positive_scalar, vector


@dataclass(frozen=True)
class InertiaScaledGain:
    """The gain K(q) = bandwidth * M(q), M the controller's model's mass matrix.

    Then M^-1 K = bandwidth [1/s] at every configuration, so the sampled velocity loop has
    the same margin along any path (a constant K = k M(q0) does not: M(q) changes, on some
    arms by 7x along an ordinary move). Positive definite wherever M is, so the Slotine-Li
    Lyapunov argument (dV/dt = -sigma' K sigma) holds unchanged.
    """

    bandwidth: float

    def __post_init__(self):
        positive_scalar(self.bandwidth, "K bandwidth")

    def describe(self) -> str:
        """``"100 M(q)"``."""
        return f"{self.bandwidth:g} M(q)"


class AdaptiveController:
    """One control period at a time, for any plant: it never reads the plant.

    Args:
        robot: the controller's model of the robot (kinematics and nominal parameters).
        law: ``"exponential"`` (the paper), ``"slotine-li"``, ``"none"``, or an
            :class:`~pinadapt.laws.EstimationLaw` (copied, never shared with the caller).
            ``pinadapt laws`` lists the registered names.
            The running law is :attr:`estimator`, over [pi_hat; beta_hat].
        K: gain on sigma [N m s/rad], positive definite: scalar, (nv,) or (nv, nv), or an
            :class:`InertiaScaledGain` (K(q) = k M(q), recomputed every period).
        Lambda: sliding-surface gain [1/s], same forms.
        adapt_friction: estimate viscous + Coulomb friction (else beta_hat stays initial).
        friction_law: law for beta_hat; default a fresh copy of ``law``.
        regressor: the parametrisation, a :class:`~pinadapt.model.regressor.Regressor`:
            default ``robot.dynamics_regressor`` (Pinocchio, 10 per body), or e.g.
            :class:`~pinadapt.studies.paper.TwoLinkPaperRegressor` (the paper's 6 parameters).
        initial_parameters: pi_hat(0) (p,); default ``regressor.parameters()`` (Table 2).
        initial_friction: beta_hat(0) (2 nv,) = [Fv_11..Fv_nn, Fc_11..Fc_nn]; default 0.
        sign_width: None for the exact sgn in Yf, else a tanh width [rad/s].
        scaling: each parameter's own unit for laws with ``units="own"``
            (:func:`pinadapt.sim.margins.design_scaling` makes one for a planned motion);
            None: the laws' gains are in SI units.
        compiled: run each period as one C++ call (:mod:`pinadapt.compiled`): None (default)
            when the extension is installed and supports the regressor and the laws, True to
            require it (:class:`~pinadapt.errors.CompiledUnavailableError` otherwise), False
            for the Python period; None defers to ``pinadapt.compiled.default`` (environment
            variable PINADAPT_COMPILED=0/1). :attr:`compiled` tells which one runs.

    """

    def __init__(
        self,
        robot: Robot,
        law: str | EstimationLaw = "exponential",
        *,
        K,
        Lambda,
        adapt_friction: bool = True,
        friction_law: str | EstimationLaw | None = None,
        regressor: Regressor | None = None,
        initial_parameters=None,
        initial_friction=None,
        sign_width: float | None = None,
        scaling: AdaptationScaling | None = None,
        compiled: bool | None = None,
    ):
        nv = robot.nv
        self.robot = robot
        self.K_schedule = K if isinstance(K, InertiaScaledGain) else None
        self._data = robot.model.createData()
        #: K, or K(q0) when it is scheduled.
        self.K = self.gain_at(robot.q0) if self.K_schedule else gain_matrix(K, nv, "K")
        self.Lambda = gain_matrix(Lambda, nv, "Lambda")
        self.regressor: Regressor = robot.dynamics_regressor if regressor is None else regressor
        if not isinstance(self.regressor, Regressor):
            raise InputError(
                f"regressor must be a pinadapt Regressor (nv, n_parameters, parameters(), "
                f"parameter_names(), __call__), got {type(regressor).__name__}"
            )
        if self.regressor.nv != nv:
            raise InputError(f"regressor has nv = {self.regressor.nv}, the robot has nv = {nv}")
        self.parameter_names = list(self.regressor.parameter_names())
        self.sign_width = None if sign_width is None else positive_scalar(sign_width, "sign_width")
        self.adapt_friction = bool(adapt_friction)
        p = len(self.parameter_names)
        pi0 = self.regressor.parameters() if initial_parameters is None else initial_parameters
        beta0 = np.zeros(2 * nv) if initial_friction is None else initial_friction
        self._initial_parameters = vector(pi0, p, "initial_parameters")
        self._initial_friction = vector(beta0, 2 * nv, "initial_friction")
        chosen = friction_law if friction_law is not None else law
        self._laws = (make_law(law), make_law(chosen if adapt_friction else "none"))
        self.law_name = self._laws[0].name
        # One estimator over theta = [pi_hat; beta_hat] (its own copies of the laws): a single
        # law when the friction law is the same as the parameter law, as in (3.23)/(3.24), or
        # when the law's gains are sized for all of theta (p + 2 nv).
        whole = friction_law is None and adapt_friction and self._laws[0].gain_size() == p + 2 * nv
        self._estimator = copy.deepcopy(self._laws[0]) if whole else stack(self._laws, (p, 2 * nv))
        bandwidth = self._estimator.prediction_bandwidth
        #: The filtered torque and regressor, for laws that learn from the prediction error.
        self.prediction: FilteredRegressor | None = None
        if bandwidth is not None:
            self.prediction = FilteredRegressor(
                robot.model, self.regressor, bandwidth, self.sign_width
            )
        self.friction_names = [f"{j}.Fv" for j in robot.joint_names] + [
            f"{j}.Fc" for j in robot.joint_names
        ]
        self._names = self.parameter_names + self.friction_names
        self._p = p
        self._model = robot.model
        regressor = self.regressor
        self._two_call = (
            regressor.from_velocities
            if type(regressor) is SlotineLiRegressor and regressor.calls == 2
            else None
        )
        self._A, self._K_folded = _reference_map(self.Lambda, None if self.K_schedule else self.K)
        self._K_diagonal = diagonal_of(self.K)
        # e = q_des - q: pin.difference is the plain difference when nq = nv (every 1-DOF
        # joint but the continuous one, whose (cos, sin) pair step checks and scales).
        self._euclidean = robot.nq == nv
        # The hook costs a call every period: made only for laws that use sigma.
        self._observes_sigma = (
            type(self._estimator).observe_sigma is not EstimationLaw.observe_sigma
        )
        self._ones_v, self._ones = np.ones(nv), np.ones(p + 2 * nv)
        self._shapes = ((robot.nq,), (nv,))  # of q and of the other inputs of step
        self._make_buffers()
        if scaling is not None and scaling.scales.shape != (p + 2 * nv,):
            raise InputError(
                f"scaling has {scaling.scales.shape} scales, the controller {p + 2 * nv} "
                "parameters (the regressor's, then 2 nv friction)"
            )
        if scaling is not None and scaling.layout is None:
            scaling = dataclasses.replace(scaling, layout=self.parameter_layout())
        if (
            scaling is not None
            and scaling.unidentifiable is None
            and self._estimator.uses_unidentifiable()
        ):
            scaling = dataclasses.replace(scaling, unidentifiable=self.unidentifiable())
        self.scaling = scaling
        self._period = None
        self._time = 0.0
        self.reset()
        compiled = choose(compiled)
        if compiled is not False:
            self._period, reason = make_period(self)
            if self._period is None and compiled:
                raise CompiledUnavailableError(str(reason))
            if self._period is None and unavailable_reason() is not None:
                warn_unavailable()

    def _make_buffers(self) -> None:
        """The work arrays reused every period (views of each other), and the context the
        Python period runs in; made again, not copied, by copy and pickle.

        The extended regressor Yx = [Y, diag(dq_r), diag(sgn dq_r)] gives the torque and both
        adaptation inputs in one product each: tau = Yx @ [pi_hat; beta_hat] + K sigma,
        [Y' sigma; Yf' sigma] = sigma @ Yx. x = [e, dq_des, ddq_des, dq] gives the
        reference signals in one more, y = A x (:func:`_reference_map`).
        """
        nv, p = self.robot.nv, self._p
        self._Yx = np.zeros((nv, p + 2 * nv))
        self._Y = self._Yx[:, :p]
        flat = self._Yx.reshape(-1)
        stride = p + 2 * nv + 1
        self._Yx_dq_r = flat[p::stride][:nv]
        self._Yx_sign = flat[p + nv :: stride][:nv]
        self._x = np.zeros(4 * nv)
        self._x_e, self._x_rest = self._x[:nv], self._x[nv:]
        self._y = np.zeros(self._A.shape[0])
        rows = list(self._y.reshape(-1, nv))
        self._dq_r, self._ddq_r, self._sigma = rows[:3]
        self._u, self._w = rows[3:5]  # the two-call regressor's velocities
        self._K_sigma = rows[-1] if self._K_folded else None
        self._scratch = np.empty(nv)
        self._quiet = _quiet_context()

    def __getstate__(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k not in _BUFFERS}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._make_buffers()

    @property
    def compiled(self) -> bool:
        """Whether each period runs as one C++ call (else the Python period)."""
        return self._period is not None

    @property
    def time(self) -> float:
        """Controller time [s]: the sum of the dt of the periods run since :meth:`reset`."""
        return self._period.time if self._period is not None else self._time

    @property
    def estimator(self) -> EstimationLaw:
        """The running law over [pi_hat; beta_hat] (with the compiled period, its state is
        brought up to date when read).
        """
        if self._period is not None:
            write_back(self._estimator, self._period.estimate(), self._period.exponential_state())
        return self._estimator

    def reset(self) -> None:
        """Back to the initial estimates and time 0."""
        initial = np.concatenate((self._initial_parameters, self._initial_friction))
        self._estimator.reset(initial, self.scaling)
        self._checks_estimate = not self._estimator.finite_estimates
        self._time = 0.0
        if self._period is not None:
            self._period.reset()
        if self.prediction is not None:
            self.prediction.reset()
            self._torque = np.zeros(self.robot.nv)

    def parameter_scales(self) -> np.ndarray:
        """Each estimated parameter's own magnitude, (p + 2 nv,): the regressor's, then
        the robot's friction scales (see :meth:`~pinadapt.model.robot.Robot.friction_scales`).
        """
        return np.concatenate((self.regressor.parameter_scales(), self.robot.friction_scales()))

    def parameter_layout(self) -> ParameterLayout:
        """Where bodies, armature and friction sit in [pi_hat; beta_hat]: 10 per body and
        the armature for Pinocchio's regressor; a regressor of its own parameters (the
        paper's) counts as ``other``.
        """
        friction = 2 * self.robot.nv
        regressor = self.regressor
        if isinstance(regressor, SlotineLiRegressor):
            armature = regressor.n_parameters - regressor.n_inertial
            return ParameterLayout(regressor.n_inertial // 10, armature, friction)
        return ParameterLayout(friction=friction, other=self._p)

    def unidentifiable(self) -> np.ndarray:
        """A basis (p + 2 nv, k) of the directions of the bodies' parameters that no torque
        sees (:meth:`~pinadapt.model.base_parameters.BaseParameters.null_space`), zero in
        armature and friction; (p + 2 nv, 0) for a regressor of its own parameters.
        """
        layout, robot = self.parameter_layout(), self.robot
        if not layout.bodies:
            return np.zeros((layout.size, 0))
        regressor = self.regressor
        base = (
            robot.base_parameters()
            if regressor is robot.dynamics_regressor
            else BaseParameters(regressor, robot.model)
        )
        basis = base.null_space(within=10 * layout.bodies)
        return np.vstack((basis, np.zeros((layout.friction, basis.shape[1]))))

    def parameter_extents(self) -> np.ndarray:
        """How far each estimated parameter may plausibly move, (p + 2 nv,): the
        regressor's extents, then the robot's total viscous and total Coulomb scale.
        """
        friction = self.robot.friction_scales().reshape(2, -1)
        totals = np.repeat(friction.sum(axis=1), self.robot.nv)
        return np.concatenate((self.regressor.parameter_extents(), totals))

    def gain_at(self, q: np.ndarray) -> np.ndarray:
        """K at configuration q (nq,), (nv, nv)."""
        if self.K_schedule is None:
            return self.K
        return self.K_schedule.bandwidth * np.array(self._mass_matrix(q))

    def _mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q) (nv, nv) for the gain schedule (Pinocchio's CRBA, or the mimic form)."""
        if self.robot.mimic is not None:
            return self.robot.mimic.mass_matrix(q)
        return pin.crba(self.robot.model, self._data, q)

    @property
    def parameter_estimate(self) -> np.ndarray:
        """pi_hat (p,), read-only."""
        if self._period is not None:
            return _read_only(self._period.estimate()[: self._p])
        return self._estimator.estimate[: self._p]

    @property
    def friction_estimate(self) -> np.ndarray:
        """beta_hat (2 nv,) = [Fv_11..Fv_nn, Fc_11..Fc_nn], read-only."""
        if self._period is not None:
            return _read_only(self._period.estimate()[self._p :])
        return self._estimator.estimate[self._p :]

    def describe(self) -> str:
        """Law and gains in one line, for reports and legends."""
        friction = self._laws[1].describe() if self.adapt_friction else "not adapted"
        return (
            f"law {self._laws[0].describe()}, friction {friction}, "
            f"K = {self.K_schedule.describe() if self.K_schedule else _gain_text(self.K)}, "
            f"Lambda = {_gain_text(self.Lambda)}"
        )

    def step(self, q, dq, q_des, dq_des, ddq_des, dt: float) -> np.ndarray:
        """One control period: the torque (nv,) [N m] for the measured state, then the
        estimates advance by ``dt`` [s].

        Args:
            q: measured configuration (nq,); dq: measured velocity (nv,) [rad/s];
            q_des (nq,), dq_des (nv,), ddq_des (nv,): the desired motion at this instant.

        Raises:
            InputError: mis-sized or non-finite input, dt <= 0.
            SimulationError: the torque would not be finite.
            EstimatorOverflowError: the exponential law left double precision (the
                estimates keep their last finite values).

        """
        if self._period is not None:
            try:
                return self._period.step_checked(q, dq, q_des, dq_des, ddq_des, dt)
            except TypeError:  # not float arrays (a list, a string): the Python checks below
                pass
            except SimulationError as err:  # a non-finite input is named first
                self._checked_inputs(q, dq, q_des, dq_des, ddq_des, dt)
                raise self._diagnosed(err, q, dq, q_des, dq_des, ddq_des) from None
        if not self._plain(q, dq, q_des, dq_des, ddq_des, dt):
            return self.step_unchecked(*self._checked_inputs(q, dq, q_des, dq_des, ddq_des, dt))
        robot = self.robot
        try:
            if not self._euclidean:
                q, q_des = robot.normalized(q, "q"), robot.normalized(q_des, "q_des")
            if self._period is None:  # step_unchecked's Python period, one call less
                return self._quiet.run(self._python_step, q, dq, q_des, dq_des, ddq_des, dt)
            return self.step_unchecked(q, dq, q_des, dq_des, ddq_des, dt)
        except Exception:  # perhaps from a non-finite input or a zero (cos, sin) pair: named
            self._checked_inputs(q, dq, q_des, dq_des, ddq_des, dt)
            raise

    def _plain(self, q, dq, q_des, dq_des, ddq_des, dt) -> bool:
        """Whether the inputs of :meth:`step` are float arrays of their shapes and dt a
        positive float: then they go to :meth:`step_unchecked` as they are.

        Their finiteness is left to the torque: every input reaches it (q, q_des, dq and
        dq_des through K sigma with K positive definite, ddq_des through the regressor's
        acceleration), so a non-finite one makes the torque non-finite, and the step stops
        before anything changes (or a regressor of its own refuses it); :meth:`_checked_inputs`
        then names the input.
        """
        shape_q, shape_v = self._shapes
        try:
            return (
                q.dtype is dq.dtype is q_des.dtype is dq_des.dtype is ddq_des.dtype is _FLOAT
                and q.shape == q_des.shape == shape_q
                and dq.shape == dq_des.shape == ddq_des.shape == shape_v
                and isinstance(dt, float)
                and 0.0 < dt < math.inf
            )
        except AttributeError:  # not arrays
            return False

    def _checked_inputs(self, q, dq, q_des, dq_des, ddq_des, dt) -> tuple:
        """The inputs of :meth:`step` checked one by one (InputError naming the first bad one)."""
        robot, nv = self.robot, self.robot.nv
        return (
            robot.configuration(q, "q"),
            vector(dq, nv, "dq"),
            robot.configuration(q_des, "q_des"),
            vector(dq_des, nv, "dq_des"),
            vector(ddq_des, nv, "ddq_des"),
            positive_scalar(dt, "dt"),
        )

    def _why_not_finite(self, tau: np.ndarray, dq: np.ndarray, estimate=None) -> str:
        """Which term of the torque left double precision, and how large its inputs are."""
        joint = self.robot.joint_names[int(np.flatnonzero(~np.isfinite(tau))[0])]
        estimate = self._estimator.estimate if estimate is None else estimate
        with np.errstate(over="ignore", invalid="ignore"):
            model_term = self._Yx @ estimate
        if not np.isfinite(model_term).all():
            return (
                f"the torque of joint {joint!r} is not finite: the model term "
                f"Y(q, dq, dq_r, ddq_r) pi_hat overflows (dq up to {_largest(dq)}, "
                f"dq_r = dq_des + Lambda e up to {_largest(self._dq_r)}, "
                f"ddq_r = ddq_des + Lambda de up to {_largest(self._ddq_r)}, "
                f"estimates pi_hat (from initial_parameters) up to {_largest(estimate)})"
            )
        return (
            f"the torque of joint {joint!r} is not finite: the feedback K sigma overflows "
            f"(K up to {_largest(self.K)}, sigma = dq_r - dq up to {_largest(self._sigma)})"
        )

    def step_unchecked(self, q, dq, q_des, dq_des, ddq_des, dt: float) -> np.ndarray:
        """:meth:`step` without the input checks, for loops whose inputs are known good
        (float arrays of the right sizes).
        """
        if self._period is not None:
            try:
                return self._period.step(q, dq, q_des, dq_des, ddq_des, dt)
            except SimulationError as err:
                raise self._diagnosed(err, q, dq, q_des, dq_des, ddq_des) from None
        return self._quiet.run(self._python_step, q, dq, q_des, dq_des, ddq_des, dt)

    def _python_step(self, q, dq, q_des, dq_des, ddq_des, dt: float) -> np.ndarray:
        """The Python period, run in :attr:`_quiet` (over and invalid ignored: non-finite
        numbers are refused here, the torque first, then the estimate).
        """
        sigma, estimator = self._sigma, self._estimator
        tau = self._model_torque(q, dq, q_des, dq_des, ddq_des, estimator.estimate)
        # A finite sum means finite entries (inf and NaN propagate); else look at each.
        if not math.isfinite(tau.dot(self._ones_v)) and not self._finite(tau, estimator.estimate):
            raise SimulationError(self._why_not_finite(tau, dq), self.time)
        if self.prediction is not None:  # the torque of the period that just ended
            estimator.observe(*self.prediction.update(q, dq, self._torque, dt))
            self._torque = tau
        try:
            if self._observes_sigma:
                estimator.observe_sigma(sigma)
            estimator.update(sigma.dot(self._Yx), dt)
        except EstimatorOverflowError as err:
            raise err.at(self.time + dt, self._names[int(err.parameter)]) from None
        estimate = estimator.estimate
        if (
            self._checks_estimate
            and not math.isfinite(estimate.dot(self._ones))
            and not np.isfinite(estimate).all()
        ):
            bad = int(np.flatnonzero(~np.isfinite(estimate))[0])
            raise SimulationError(
                f"the estimate of {self._names[bad]!r} left double precision (the adaptation "
                "gain is too large)",
                self.time + dt,
            )
        self._time += dt
        return tau

    def _finite(self, tau: np.ndarray, estimate: np.ndarray) -> bool:
        """Whether the torque (nv,) is finite. K sigma from the product (K Lambda e +
        K dq_des - K dq) can overflow where K sigma itself does not (K dq beyond double
        precision, sigma small): then tau is first made again, in place, with K times sigma.
        """
        if np.isfinite(tau).all():
            return True
        if self._K_sigma is None:
            return False
        np.add(self._Yx.dot(estimate), self.K.dot(self._sigma), tau)
        return bool(np.isfinite(tau).all())

    def _diagnosed(self, err: SimulationError, q, dq, q_des, dq_des, ddq_des) -> SimulationError:
        """The compiled period's non-finite torque, told as the Python period tells it (which
        term overflowed, from which inputs); other errors as they are.
        """
        if "torque is not finite" not in str(err):
            return err
        estimate = self.estimator.estimate  # brought up to date from the compiled state
        with np.errstate(over="ignore", invalid="ignore"):
            tau = self._model_torque(q, dq, q_des, dq_des, ddq_des, estimate)
        if np.isfinite(tau).all():
            return err
        return SimulationError(self._why_not_finite(tau, dq, estimate), err.time)

    def _model_torque(self, q, dq, q_des, dq_des, ddq_des, estimate) -> np.ndarray:
        """tau = Y(q, dq, dq_r, ddq_r) theta_hat + K sigma (nv,), possibly not finite (call
        inside an errstate); fills the period's buffers (dq_r, ddq_r, sigma, Y).
        """
        # Positional out= and ndarray.dot: on arrays this small, call overhead is the cost.
        if self._euclidean:
            np.subtract(q_des, q, self._x_e)
        else:
            np.copyto(self._x_e, pin.difference(self._model, q, q_des))
        np.concatenate((dq_des, ddq_des, dq), out=self._x_rest)
        self._A.dot(self._x, self._y)
        dq_r, ddq_r, sigma = self._dq_r, self._ddq_r, self._sigma
        np.copyto(self._Yx_dq_r, dq_r)
        if self._two_call is not None:
            self._two_call(q, self._u, self._w, ddq_r, self._Y)
        else:
            self.regressor(q, dq, dq_r, ddq_r, out=self._Y)
        if self.sign_width is None:
            np.sign(dq_r, self._Yx_sign)
        else:
            sign(dq_r, self.sign_width, out=self._Yx_sign)
        tau = self._Yx.dot(estimate)
        if self._K_sigma is not None:
            np.add(tau, self._K_sigma, tau)
        elif self.K_schedule is not None:
            M = self._mass_matrix(q)
            np.dot(M, sigma, out=self._scratch)
            self._scratch *= self.K_schedule.bandwidth
            tau += self._scratch
        elif self._K_diagonal is not None:
            tau += np.multiply(self._K_diagonal, sigma, out=self._scratch)
        else:
            tau += np.dot(self.K, sigma, out=self._scratch)
        return tau


def _reference_map(Lambda: np.ndarray, K: np.ndarray | None) -> tuple:
    """A (m nv, 4 nv) with A [e, dq_des, ddq_des, dq] = [dq_r, ddq_r, sigma, u, w,
    (K sigma)], and whether K sigma is there.

    dq_r = dq_des + Lambda e, ddq_r = ddq_des + Lambda (dq_des - dq), sigma = dq_r - dq;
    the two-call regressor's u = (dq + dq_r) / 2 and w = (dq - dq_r) / 2;
    with a constant K (not None) K sigma, unless K Lambda leaves double precision (then the
    caller multiplies K and sigma itself). e = q_des - q comes in as such (on a tracking path
    q_des - q is far smaller than q: its own subtraction keeps it exact); the velocity
    differences round like dq_r - dq does, at the ulp of dq.
    """
    nv = len(Lambda)
    eye, zero = np.eye(nv), np.zeros((nv, nv))
    rows = [
        [Lambda, eye, zero, zero],
        [zero, Lambda, eye, -Lambda],
        [Lambda, eye, zero, -eye],
        [0.5 * Lambda, 0.5 * eye, zero, 0.5 * eye],
        [-0.5 * Lambda, -0.5 * eye, zero, 0.5 * eye],
    ]
    folded = False
    if K is not None:
        with np.errstate(over="ignore", invalid="ignore"):
            K_Lambda = K @ Lambda
        folded = bool(np.isfinite(K_Lambda).all())
        if folded:
            rows.append([K_Lambda, K, zero, -K])
    return np.block(rows), folded


#: What :meth:`AdaptiveController._make_buffers` makes.
_BUFFERS = frozenset(
    ("_Yx", "_Y", "_Yx_dq_r", "_Yx_sign", "_x", "_x_e", "_x_rest", "_y", "_dq_r")
    + ("_ddq_r", "_sigma", "_u", "_w", "_K_sigma", "_scratch", "_quiet")
)


def _quiet_context() -> contextvars.Context:
    """A context with numpy's default error handling but for overflow and invalid
    operations, ignored: the Python period runs in it (``Context.run`` costs about 0.05 us,
    entering ``np.errstate`` about 1 us), and refuses non-finite numbers itself.
    """

    def make() -> contextvars.Context:
        with np.errstate(over="ignore", invalid="ignore"):
            return contextvars.copy_context()

    return contextvars.Context().run(make)


#: The dtype of the arrays :meth:`AdaptiveController.step` passes on without a copy.
_FLOAT = np.dtype(float)


def _largest(x: np.ndarray) -> str:
    return f"{np.abs(x).max():.3g}" if np.isfinite(x).all() else "inf"


def _read_only(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


def _gain_text(matrix: np.ndarray) -> str:
    diagonal = diagonal_of(matrix)
    if diagonal is None:
        return "full matrix"
    if np.all(diagonal == diagonal[0]):
        return f"{diagonal[0]:g}"
    return "diag(" + ", ".join(f"{d:g}" for d in diagonal) + ")"
