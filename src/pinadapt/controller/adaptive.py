"""The adaptive controller of equation (2.5): Slotine-Li structure, pluggable estimation law.

    q~ = q_des - q,  dq_r = dq_des + Lambda q~,  ddq_r = ddq_des + Lambda dq~
    sigma = dq_r - dq
    tau = Y(q, dq, dq_r, ddq_r) pi_hat + Yf(dq_r) beta_hat + K sigma

then pi_hat advances with u = Y' sigma and beta_hat with Yf' sigma. K is a constant
positive definite matrix or, with :class:`~.gains.InertiaScaledGain`, K(q) = k M(q) from
the controller's own model (the same bandwidth k in every configuration).
A law that learns from the prediction error (``prediction_bandwidth`` set, e.g.
``"composite"``) first gets the filtered regressor and torque of the measured q, dq and the
torque of the previous period (the commanded one: with torque limits, what the plant
applied may differ).
The period's arithmetic is :mod:`.period`, its checks and diagnoses :mod:`.diagnostics`,
its gains :mod:`.gains`; the same period runs as one C++ call when the optional compiled
extension is there (:mod:`pinadapt.compiled`).
"""

from __future__ import annotations

import contextvars
import copy
import dataclasses
import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ..compiled import (
    choose,
    make_period,
    restore,
    restore_prediction,
    warn_unavailable,
    write_back,
    write_back_prediction,
)
from ..errors import (
    CompiledUnavailableError,
    EstimatorOverflowError,
    InputError,
    MeasurementError,
    MeasurementWarning,
    SimulationError,
)
from ..laws import AdaptationScaling, EstimationLaw, ParameterLayout, make_law, stack
from ..model.base_parameters import BaseParameters
from ..model.filtered import FilteredRegressor
from ..model.regressor import Regressor, SlotineLiRegressor
from ..model.robot import Robot
from ..validation import gain_matrix, per_joint, positive_scalar, vector
from . import state
from .design import Designer, robot_motion
from .diagnostics import checked_inputs, plain, why_not_finite
from .gains import DESIGN_DT, K_BANDWIDTH, LAMBDA, InertiaScaledGain, gain_text, mass_matrix
from .period import TorquePeriod
from .safety import MeasurementGuard


class AdaptiveController:
    """One control period at a time, for any plant: it never reads the plant.

    A controller can be frozen (:attr:`adapting` False: the torque of the current estimate,
    no adaptation), returned to its initial estimate (:meth:`reset_estimate`), and saved
    and loaded with its whole state (:meth:`save`, :meth:`load`).

    Args:
        robot: the controller's model of the robot (kinematics and nominal parameters).
        law: ``"exponential"`` (the paper), ``"slotine-li"``, ``"none"``, or an
            :class:`~pinadapt.laws.EstimationLaw` (copied, never shared with the caller).
            ``pinadapt laws`` lists the registered names.
            The running law is :attr:`estimator`, over [pi_hat; beta_hat].
        K: gain on sigma [N m s/rad], positive definite: scalar, (nv,) or (nv, nv), or an
            :class:`~.gains.InertiaScaledGain` (K(q) = k M(q), recomputed every period);
            default K(q) = :data:`~.gains.K_BANDWIDTH` M(q).
        Lambda: sliding-surface gain [1/s], same forms; default :data:`~.gains.LAMBDA`.
        adapt_friction: estimate viscous + Coulomb friction (else beta_hat stays initial).
        friction_law: law for beta_hat; default a fresh copy of ``law``.
        regressor: the parametrisation, a :class:`~pinadapt.model.regressor.Regressor`:
            default ``robot.dynamics_regressor`` (Pinocchio, 10 per body), or e.g.
            :class:`~pinadapt.studies.paper.TwoLinkPaperRegressor` (the paper's 6 parameters).
        initial_parameters: pi_hat(0) (p,); default ``regressor.parameters()`` (Table 2).
        initial_friction: beta_hat(0) (2 nv,) = [Fv_11..Fv_nn, Fc_11..Fc_nn]; default 0.
        sign_width: None for the exact sgn in Yf, else a tanh width [rad/s].
        scaling: each parameter's own unit for laws with ``units="own"``
            (:func:`pinadapt.design` makes the controller with one for a planned motion);
            None: the laws' gains are in SI units, but for a law that needs a scaling (the
            physically consistent ones, :meth:`~pinadapt.laws.EstimationLaw.needs_scaling`):
            its gains are then designed as :func:`pinadapt.design` does, on
            :func:`~.design.robot_motion` (the robot alone) for a period of
            :data:`~.gains.DESIGN_DT`.
        compiled: run each period as one C++ call (:mod:`pinadapt.compiled`): None (default)
            when the extension is installed and supports the regressor and the laws, True to
            require it (:class:`~pinadapt.errors.CompiledUnavailableError` otherwise), False
            for the Python period; None defers to ``pinadapt.compiled.default`` (environment
            variable PINADAPT_COMPILED=0/1). :attr:`compiled` tells which one runs.
        torque_limit: None, ``"urdf"`` (the URDF's effort limits) or (nv,) [N m or N]: the
            command is clipped, and a clipped joint's sigma is left out of the adaptation
            (anti-windup, :mod:`.safety`); runs the Python period.
        guard: a :class:`~.safety.MeasurementGuard`: every period's dt and state are checked
            first, a refused one answered by its policy without touching the estimate.

    """

    def __init__(
        self,
        robot: Robot,
        law: str | EstimationLaw = "exponential",
        *,
        K=None,
        Lambda=None,
        adapt_friction: bool = True,
        friction_law: str | EstimationLaw | None = None,
        regressor: Regressor | None = None,
        initial_parameters=None,
        initial_friction=None,
        sign_width: float | None = None,
        scaling: AdaptationScaling | None = None,
        compiled: bool | None = None,
        torque_limit=None,
        guard: MeasurementGuard | None = None,
    ):
        nv = robot.nv
        K = InertiaScaledGain(K_BANDWIDTH) if K is None else K
        Lambda = LAMBDA if Lambda is None else Lambda
        if scaling is None and _needs_scaling(law, friction_law, adapt_friction):
            motion = robot_motion(robot)
            designer = Designer.on(type(self), robot, motion, motion.duration, DESIGN_DT, K, Lambda)
            built = designer.controller(
                law,
                adapt_friction=adapt_friction,
                friction_law=friction_law,
                regressor=regressor,
                initial_parameters=initial_parameters,
                initial_friction=initial_friction,
                sign_width=sign_width,
                compiled=compiled,
                torque_limit=torque_limit,
                guard=guard,
            )
            self.__dict__.update(built.__dict__)
            return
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
        parameter_law = make_law(law)
        self._laws = (parameter_law, make_law(chosen if adapt_friction else "none"))
        self.law_name = parameter_law.name
        # One estimator over theta = [pi_hat; beta_hat] (its own copies of the laws): a single
        # law when the friction law is the same as the parameter law, as in (3.23)/(3.24), or
        # when the law's gains are sized for all of theta (p + 2 nv).
        whole = friction_law is None and adapt_friction and parameter_law.gain_size() == p + 2 * nv
        if whole:  # its own copy (a shallow one would run alike: reset rebinds every array)
            self._estimator = copy.deepcopy(parameter_law)  # pragma: no mutate (see above)
        else:
            self._estimator = stack(self._laws, (p, 2 * nv))
        bandwidth = self._estimator.prediction_bandwidth
        self._prediction: FilteredRegressor | None = None
        if bandwidth is not None:
            self._prediction = FilteredRegressor(
                robot.model, self.regressor, bandwidth, self.sign_width
            )
        self.friction_names = [f"{j}.Fv" for j in robot.joint_names] + [
            f"{j}.Fc" for j in robot.joint_names
        ]
        self._names = self.parameter_names + self.friction_names
        self._p = p
        self._arithmetic = TorquePeriod(
            robot, self.regressor, self.Lambda, self.K, self.K_schedule, self.sign_width
        )
        self._euclidean = robot.nq == nv  # no (cos, sin) pair to check and scale
        # The hook costs a call every period: made only for laws that use sigma.
        self._observes_sigma = (
            type(self._estimator).observe_sigma is not EstimationLaw.observe_sigma
        )
        self._ones_v, self._ones = np.ones(nv), np.ones(p + 2 * nv)
        self._shapes = ((robot.nq,), (nv,))  # of q and of the other inputs of step
        self._quiet = _quiet_context()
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
        self._limit = _torque_limit(robot, torque_limit)
        if guard is not None and not isinstance(guard, MeasurementGuard):
            raise InputError(f"guard must be a MeasurementGuard, got {type(guard).__name__}")
        self.guard = guard
        self._adapting = True
        self._last_tau = np.zeros(nv)
        self._refused = 0
        self._period: Any = None  # the compiled period (a C++ object), or None
        self.reset()  # the time and the last measurement too
        compiled = choose(compiled)
        if self._limit is not None:
            if compiled:
                raise CompiledUnavailableError("a torque limit runs in the Python period")
            compiled = False
        if compiled is not False:
            self._period, reason = make_period(self)
            if self._period is None and compiled:
                raise CompiledUnavailableError(str(reason))
            warn_unavailable()  # once per process, where the extension is missing

    def __getstate__(self) -> dict:
        """The controller's state for copy and pickle: the compiled period (a C++ object)
        is left out, its state written back into the Python law, and made again on load.
        """
        compiled_time = None
        if self._period is not None:
            compiled_time = self.time
            self.estimator  # noqa: B018 - brings the Python law up to date
            self.prediction  # noqa: B018 - and the filters
        skipped = ("_quiet", "_period")
        state = {k: v for k, v in self.__dict__.items() if k not in skipped}
        state["_compiled_time"] = compiled_time
        return state

    def __setstate__(self, state: dict) -> None:
        compiled_time = state.pop("_compiled_time", None)
        if "prediction" in state:  # saved before the filters could run compiled
            state["_prediction"] = state.pop("prediction")
        self.__dict__.update(state)
        self._quiet = _quiet_context()
        self._period = None
        if compiled_time is None:
            return
        running = self._estimator
        self._estimator = copy.deepcopy(running)  # at its reset, the period's origin
        initial = np.concatenate((self._initial_parameters, self._initial_friction))
        self._estimator.reset(initial, self.scaling)
        period, _ = make_period(self)
        self._estimator = running
        if period is None:  # the extension is gone: the Python period goes on from here
            self._time = compiled_time
            return
        restore(period, running, compiled_time)
        if self._prediction is not None:
            restore_prediction(period, self._prediction, self._torque)
        self._period = period

    @property
    def compiled(self) -> bool:
        """Whether each period runs as one C++ call (else the Python period)."""
        return self._period is not None

    @property
    def time(self) -> float:
        """Controller time [s]: the sum of the dt of the periods run since :meth:`reset`."""
        return self._period.time if self._compiled_runs() else self._time

    def _compiled_runs(self) -> bool:
        """Whether this period runs compiled (not while frozen)."""
        return self._period is not None and self._adapting

    @property
    def prediction(self) -> FilteredRegressor | None:
        """The filtered torque and regressor, for laws that learn from the prediction error
        (None for the others); with the compiled period, brought up to date when read.
        """
        if self._prediction is not None and self._compiled_runs():
            self._torque = write_back_prediction(self._prediction, self._period)
        return self._prediction

    @property
    def estimator(self) -> EstimationLaw:
        """The running law over [pi_hat; beta_hat] (with the compiled period, its state is
        brought up to date when read).
        """
        if self._compiled_runs():
            write_back(self._estimator, self._period)
        return self._estimator

    def reset(self) -> None:
        """Back to the initial estimates and time 0."""
        initial = np.concatenate((self._initial_parameters, self._initial_friction))
        self._estimator.reset(initial, self.scaling)
        self._checks_estimate = not self._estimator.finite_estimates
        self._time = 0.0
        self._last_q: np.ndarray | None = None
        if self._period is not None:
            self._period.reset()
        if self._prediction is not None:
            self._prediction.reset()
            self._torque = np.zeros(self.robot.nv)  # pragma: no mutate (first sample: unread)

    def reset_estimate(self) -> None:
        """Back to the initial estimates (the prior), keeping the time and the filters."""
        time = self.time
        initial = np.concatenate((self._initial_parameters, self._initial_friction))
        self._estimator.reset(initial, self.scaling)
        if self._period is not None:
            restore(self._period, self._estimator, time)

    @property
    def adapting(self) -> bool:
        """Whether the estimates adapt; set False to freeze them (the torque is then the
        current estimate's, on the Python period), True to go on.
        """
        return self._adapting

    @adapting.setter
    def adapting(self, value: bool) -> None:
        value = bool(value)
        if value == self._adapting:
            return
        if self._period is not None:
            if not value:  # the Python period runs while frozen: bring it up to date
                self._time = self._period.time
                self.estimator  # noqa: B018 - writes the compiled state back
                self.prediction  # noqa: B018 - and the filters'
            else:
                restore(self._period, self._estimator, self._time)
                if self._prediction is not None:
                    restore_prediction(self._period, self._prediction, self._torque)
        self._adapting = value

    def save(self, path) -> Path:
        """Write the whole state (estimate, the law's internal state, gains, filters, time)
        to ``path`` (.npz), with the robot's fingerprint (:mod:`.state`).
        """
        return state.save(self, path)

    @classmethod
    def load(cls, path, robot: Robot) -> AdaptiveController:
        """The controller saved in ``path``, refused (InputError, naming the difference)
        when ``robot``'s joints, kinematics or parameter layout are not the saved ones; it
        produces the torques the saved one would have produced next.
        """
        return state.load(path, robot)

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
        friction = self.robot.friction_scales().reshape(2, self.robot.nv)  # viscous, Coulomb
        totals = np.repeat(friction.sum(axis=1), self.robot.nv)
        return np.concatenate((self.regressor.parameter_extents(), totals))

    def gain_at(self, q: np.ndarray) -> np.ndarray:
        """K at configuration q (nq,), (nv, nv)."""
        if self.K_schedule is None:
            return self.K
        return self.K_schedule.bandwidth * np.array(mass_matrix(self.robot, self._data, q))

    @property
    def parameter_estimate(self) -> np.ndarray:
        """pi_hat (p,), read-only."""
        if self._compiled_runs():
            return _read_only(self._period.estimate()[: self._p])
        return self._estimator.estimate[: self._p]

    @property
    def friction_estimate(self) -> np.ndarray:
        """beta_hat (2 nv,) = [Fv_11..Fv_nn, Fc_11..Fc_nn], read-only."""
        if self._compiled_runs():
            return _read_only(self._period.estimate()[self._p :])
        return self._estimator.estimate[self._p :]

    def describe(self) -> str:
        """Law and gains in one line, for reports and legends. Without a scaling a law's
        "own units" are SI units, which the line then says.
        """
        friction = self._laws[1].describe() if self.adapt_friction else "not adapted"
        text = (
            f"law {self._laws[0].describe()}, friction {friction}, "
            f"K = {self.K_schedule.describe() if self.K_schedule else gain_text(self.K)}, "
            f"Lambda = {gain_text(self.Lambda)}"
        )
        if self.scaling is None and "own units" in text:
            text += " (no scaling: own units are SI units)"
        return text

    def step(self, q, dq, q_des, dq_des, ddq_des, dt: float) -> np.ndarray:
        """One control period: the torque (nv,) [N m] for the measured state, then the
        estimates advance by ``dt`` [s].

        Args:
            q: measured configuration (nq,); dq: measured velocity (nv,) [rad/s];
            q_des (nq,), dq_des (nv,), ddq_des (nv,): the desired motion at this instant.

        Raises:
            InputError: mis-sized or non-finite input, dt <= 0 (without a guard).
            MeasurementError: a measurement the guard refused, with the policy ``"raise"``.
            SimulationError: the torque would not be finite.
            EstimatorOverflowError: the exponential law left double precision (the
                estimates keep their last finite values).

        """
        if self.guard is not None:
            refused = self._refused_torque(q, dq, dt)
            if refused is not None:
                return refused
            tau = self._step(q, dq, q_des, dq_des, ddq_des, dt)
            self._last_tau[:] = tau
            return tau
        return self._step(q, dq, q_des, dq_des, ddq_des, dt)

    def _step(self, q, dq, q_des, dq_des, ddq_des, dt: float) -> np.ndarray:
        """:meth:`step` past the guard."""
        if self._period is not None and self._adapting:
            return self._compiled_step(q, dq, q_des, dq_des, ddq_des, dt)
        if not plain(self._shapes, q, dq, q_des, dq_des, ddq_des, dt):
            inputs = checked_inputs(self.robot, q, dq, q_des, dq_des, ddq_des, dt)
            return self._quiet.run(self._python_step, *inputs)
        try:
            if not self._euclidean:  # a zero (cos, sin) pair is named by checked_inputs
                q, q_des = self.robot.normalized(q), self.robot.normalized(q_des)
            return self._quiet.run(self._python_step, q, dq, q_des, dq_des, ddq_des, dt)
        except Exception:  # perhaps from a non-finite input or a zero (cos, sin) pair: named
            checked_inputs(self.robot, q, dq, q_des, dq_des, ddq_des, dt)
            raise

    def _compiled_step(self, q, dq, q_des, dq_des, ddq_des, dt: float) -> np.ndarray:
        """One C++ call checks float arrays and runs the period; other inputs (lists,
        integers) are checked and converted here, then run unchecked.
        """
        try:
            return self._period.step_checked(q, dq, q_des, dq_des, ddq_des, dt)
        except TypeError:  # not float arrays (a list, a string)
            inputs = checked_inputs(self.robot, q, dq, q_des, dq_des, ddq_des, dt)
        except SimulationError as err:  # a non-finite input is named first
            checked_inputs(self.robot, q, dq, q_des, dq_des, ddq_des, dt)
            raise self._diagnosed(err, q, dq, q_des, dq_des, ddq_des) from None
        return self._unchecked(*inputs)

    def step_unchecked(self, q, dq, q_des, dq_des, ddq_des, dt: float) -> np.ndarray:
        """:meth:`step` without the input checks, for loops whose inputs are known good
        (float arrays of the right sizes); the guard, when there is one, still checks.
        """
        if self.guard is not None:
            refused = self._refused_torque(q, dq, dt)
            if refused is not None:
                return refused
            tau = self._unchecked(q, dq, q_des, dq_des, ddq_des, dt)
            self._last_tau[:] = tau
            return tau
        return self._unchecked(q, dq, q_des, dq_des, ddq_des, dt)

    def _refused_torque(self, q, dq, dt) -> np.ndarray | None:
        """None when the guard accepts this period; else its policy's torque (nv,), or the
        MeasurementError it raises. The estimate is not touched.
        """
        guard = self.guard
        assert guard is not None
        problem = guard.problem(q, dq, dt, self._last_q)
        measured = np.array(q, dtype=float)
        if measured.shape == self._shapes[0] and np.isfinite(measured).all():
            self._last_q = measured  # a jump is judged against the last finite measurement
        if problem is None:
            return None
        if guard.policy == "raise":
            raise MeasurementError(problem, self.time)
        self._refused += 1
        if self._refused % 1000 == 1:
            warnings.warn(
                f"t = {self.time:.6g} s: measurement refused ({problem}); the controller "
                f"answers with {guard.policy} ({self._refused} refused so far)",
                MeasurementWarning,
                stacklevel=3,  # pragma: no mutate (mutmut's frames shift it; tested outside)
            )
        if guard.policy == "hold":
            return self._last_tau.copy()
        velocity = np.asarray(dq, dtype=float)
        velocity = np.where(np.isfinite(velocity), velocity, 0.0)
        return -np.diag(self.K) * velocity

    def _unchecked(self, q, dq, q_des, dq_des, ddq_des, dt: float) -> np.ndarray:
        """:meth:`step_unchecked` past the guard."""
        if self._period is not None and self._adapting:
            try:
                return self._period.step(q, dq, q_des, dq_des, ddq_des, dt)
            except SimulationError as err:
                raise self._diagnosed(err, q, dq, q_des, dq_des, ddq_des) from None
        return self._quiet.run(self._python_step, q, dq, q_des, dq_des, ddq_des, dt)

    def _python_step(self, q, dq, q_des, dq_des, ddq_des, dt: float) -> np.ndarray:
        """The Python period, run in :attr:`_quiet` (over and invalid ignored: non-finite
        numbers are refused here, the torque first, then the estimate).
        """
        arithmetic, estimator = self._arithmetic, self._estimator
        sigma = arithmetic.sigma
        tau = arithmetic.torque(q, dq, q_des, dq_des, ddq_des, estimator.estimate)
        # A finite sum means finite entries (inf and NaN propagate); else look at each.
        if not math.isfinite(tau.dot(self._ones_v)) and not arithmetic.refinite(
            tau, estimator.estimate
        ):
            raise SimulationError(
                why_not_finite(arithmetic, tau, dq, estimator.estimate), self.time
            )
        if self._limit is not None:  # anti-windup: a clipped joint's sigma does not adapt
            clipped = np.abs(tau) > self._limit
            if clipped.any():
                np.clip(tau, -self._limit, self._limit, out=tau)
                sigma = np.where(clipped, 0.0, sigma)
        if self._prediction is not None:  # the torque of the period that just ended
            filtered = self._prediction.update(q, dq, self._torque, dt)
            if self._adapting:
                estimator.observe(*filtered)
            self._torque = tau
        if not self._adapting:
            self._time += dt
            return tau
        try:
            if self._observes_sigma:
                estimator.observe_sigma(sigma)
            estimator.update(sigma.dot(arithmetic.Yx), dt)
        except EstimatorOverflowError as err:
            raise err.at(self.time + dt, self._names[int(err.parameter)]) from None
        if self._checks_estimate:  # a law whose estimates stay finite skips it
            self._check_estimate(estimator.estimate, dt)
        self._time += dt
        return tau

    def _check_estimate(self, estimate: np.ndarray, dt: float) -> None:
        """Raise SimulationError naming the first non-finite entry of the new estimate: the
        sum is the cheap test, the entries the exact one (a sum of finite entries can
        overflow).
        """
        if not math.isfinite(estimate.dot(self._ones)) and not np.isfinite(estimate).all():
            bad = int(np.flatnonzero(~np.isfinite(estimate))[0])
            raise SimulationError(
                f"the estimate of {self._names[bad]!r} left double precision (the adaptation "
                "gain is too large)",
                self.time + dt,
            )

    def _diagnosed(self, err: SimulationError, q, dq, q_des, dq_des, ddq_des) -> SimulationError:
        """The compiled period's non-finite torque, told as the Python period tells it (which
        term overflowed, from which inputs); other errors as they are.
        """
        if "torque is not finite" not in str(err):
            return err
        estimate = self.estimator.estimate  # brought up to date from the compiled state
        with np.errstate(over="ignore", invalid="ignore"):
            tau = self._arithmetic.torque(q, dq, q_des, dq_des, ddq_des, estimate)
        if np.isfinite(tau).all():
            return err
        return SimulationError(why_not_finite(self._arithmetic, tau, dq, estimate), err.time)


def _torque_limit(robot: Robot, limit) -> np.ndarray | None:
    """The torque limit (nv,) [N m or N] of ``limit``: None, ``"urdf"`` or a vector > 0."""
    if limit is None:
        return None
    if isinstance(limit, str):
        if limit != "urdf":
            raise InputError(f"torque_limit must be 'urdf' or numbers, got {limit!r}")
        effort = robot.effort_limit
        return np.where(effort > 0, effort, np.inf)
    values = per_joint(limit, robot.nv, "torque_limit")
    if not np.all(values > 0):
        raise InputError(f"torque_limit must be > 0, got {values.tolist()}")
    return values


def _needs_scaling(
    law: str | EstimationLaw, friction_law: str | EstimationLaw | None, adapt_friction: bool
) -> bool:
    """Whether the parameter law, or the friction law, needs a scaling to start."""
    laws = [law] + ([friction_law] if adapt_friction and friction_law is not None else [])
    return any(make_law(one).needs_scaling() for one in laws)


def _quiet_context() -> contextvars.Context:
    """A context with numpy's default error handling but for overflow and invalid
    operations, ignored: the Python period runs in it (``Context.run`` costs about 0.05 us,
    entering ``np.errstate`` about 1 us), and refuses non-finite numbers itself.
    """

    def make() -> contextvars.Context:
        with np.errstate(over="ignore", invalid="ignore"):
            return contextvars.copy_context()

    return contextvars.Context().run(make)


def _read_only(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False  # pragma: no mutate (None is False to numpy)
    return array
