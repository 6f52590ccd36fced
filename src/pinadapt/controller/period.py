"""The arithmetic of the Python control period: the torque of equation (2.5) and the
adaptation input, in work arrays reused every period.

The extended regressor Yx = [Y, diag(dq_r), diag(sgn dq_r)] gives the torque and both
adaptation inputs in one product each: tau = Yx @ [pi_hat; beta_hat] + K sigma,
[Y' sigma; Yf' sigma] = sigma @ Yx. x = [e, dq_des, ddq_des, dq] gives the reference
signals in one more, y = A x (:func:`~pinadapt.controller.gains.reference_map`).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..model.friction import sign
from ..model.regressor import Regressor, SlotineLiRegressor
from ..model.robot import Robot
from .gains import InertiaScaledGain, mass_matrix, reference_map

#: The work arrays :meth:`TorquePeriod.make_buffers` makes (not copied nor pickled).
_BUFFERS = frozenset(
    ("Yx", "Y", "_Yx_dq_r", "_Yx_sign", "_x", "_x_e", "_x_rest", "_y", "dq_r")
    + ("ddq_r", "sigma", "_u", "_w", "_K_sigma", "_scratch")
)


class TorquePeriod:
    """tau = Y(q, dq, dq_r, ddq_r) theta_hat + K sigma for one robot, regressor and gains.

    After :meth:`torque`, :attr:`Yx` (nv, p + 2 nv), :attr:`dq_r`, :attr:`ddq_r` and
    :attr:`sigma` (nv,) hold that period's values (views into shared buffers).

    Args:
        robot: the controller's model; regressor: its parametrisation (p parameters).
        Lambda: (nv, nv); K: (nv, nv), K(q0) when scheduled; K_schedule: the schedule or
            None; sign_width: None for the exact sign in Yf, else a tanh width [rad/s].

    """

    def __init__(
        self,
        robot: Robot,
        regressor: Regressor,
        Lambda: np.ndarray,
        K: np.ndarray,
        K_schedule: InertiaScaledGain | None,
        sign_width: float | None,
    ):
        self.robot, self.regressor = robot, regressor
        self.nv, self.p = robot.nv, regressor.n_parameters
        self.K, self.K_schedule, self.sign_width = K, K_schedule, sign_width
        self._model = robot.model
        self._data = robot.model.createData()
        self._two_call = (
            regressor.from_velocities
            if type(regressor) is SlotineLiRegressor and regressor.calls == 2
            else None
        )
        self.A, self.K_folded = reference_map(Lambda, None if K_schedule else K)
        # e = q_des - q: pin.difference is the plain difference when nq = nv (every 1-DOF
        # joint but the continuous one, whose (cos, sin) pair step checks and scales).
        self._euclidean = robot.nq == robot.nv
        self.make_buffers()

    def make_buffers(self) -> None:
        """The work arrays reused every period (views of each other); made again, not
        copied, by copy and pickle.
        """
        nv, p = self.nv, self.p
        self.Yx = np.zeros((nv, p + 2 * nv))
        self.Y = self.Yx[:, :p]
        flat = self.Yx.ravel()  # a view
        stride = p + 2 * nv + 1
        self._Yx_dq_r = flat[p::stride][:nv]
        self._Yx_sign = flat[p + nv :: stride][:nv]
        self._x = np.zeros(4 * nv)
        self._x_e, self._x_rest = self._x[:nv], self._x[nv:]
        self._y = np.zeros(self.A.shape[0])
        rows = np.split(self._y, self._y.size // nv)  # views
        self.dq_r, self.ddq_r, self.sigma = rows[:3]
        self._u, self._w = rows[3:5]  # the two-call regressor's velocities
        # K sigma out of the map when K is folded in: the same product as K @ sigma, faster
        self._K_sigma = rows[-1] if self.K_folded else None  # pragma: no mutate (speed)
        self._scratch = np.empty(nv)

    def __getstate__(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k not in _BUFFERS}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self.make_buffers()

    def torque(self, q, dq, q_des, dq_des, ddq_des, estimate) -> np.ndarray:
        """tau = Y(q, dq, dq_r, ddq_r) theta_hat + K sigma (nv,), possibly not finite (call
        inside an errstate); fills the period's buffers (dq_r, ddq_r, sigma, Y).
        """
        # Positional out= and ndarray.dot: on arrays this small, call overhead is the cost.
        if self._euclidean:
            np.subtract(q_des, q, self._x_e)
        else:
            np.copyto(self._x_e, pin.difference(self._model, q, q_des))
        np.concatenate((dq_des, ddq_des, dq), out=self._x_rest)
        self.A.dot(self._x, self._y)
        dq_r, ddq_r, sigma = self.dq_r, self.ddq_r, self.sigma
        np.copyto(self._Yx_dq_r, dq_r)
        if self._two_call is not None:
            self._two_call(q, self._u, self._w, ddq_r, self.Y)
        else:
            self.regressor(q, dq, dq_r, ddq_r, out=self.Y)
        if self.sign_width is None:
            np.sign(dq_r, self._Yx_sign)
        else:
            sign(dq_r, self.sign_width, out=self._Yx_sign)
        tau = self.Yx.dot(estimate)
        if self._K_sigma is not None:
            np.add(tau, self._K_sigma, tau)
        elif self.K_schedule is not None:
            M = mass_matrix(self.robot, self._data, q)
            np.dot(M, sigma, out=self._scratch)
            self._scratch *= self.K_schedule.bandwidth
            tau += self._scratch
        else:  # K Lambda left double precision, so K is not in the map
            tau += self.K @ sigma
        return tau

    def refinite(self, tau: np.ndarray, estimate: np.ndarray) -> bool:
        """Whether the torque (nv,) is finite. K sigma from the product (K Lambda e +
        K dq_des - K dq) can overflow where K sigma itself does not (K dq beyond double
        precision, sigma small): then tau is first made again, in place, with K times sigma.
        """
        if np.isfinite(tau).all():
            return True
        if self._K_sigma is None:
            return False
        np.add(self.Yx.dot(estimate), self.K.dot(self.sigma), tau)
        return bool(np.isfinite(tau).all())
