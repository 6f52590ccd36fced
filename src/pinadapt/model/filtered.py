"""The filtered torque and the filtered regressor of Slotine & Li (1989), without ddq.

With the momentum-like A(q, dq) = M(q) dq + g(q) (regressor Y(q, 0, 0, dq)), the
dynamics plus friction read, with no acceleration,

    tau = d/dt A - D + C(q, dq) dq + g + Fv dq + Fc sgn(dq),

where D = (d/ds) A(q + s dq, dq) at s = 0 = Mdot dq + dg/dt (a central difference along
dq) and C dq + g = Y(q, dq, dq, 0). Every term is linear in theta = [pi; Fv; Fc]. Over one
control period, where the torque is held (zero-order hold), its mean is exactly
(A_{k+1} - A_k) / dt plus the mean of the other terms (trapezoidal rule, O(dt^2)); the
same first-order filter f_{k+1} = alpha f_k + (1 - alpha) m_k, alpha = exp(-a dt), applied
to both sides gives tau_f and W with W theta = tau_f: the filters a / (s + a) of Slotine
& Li, in discrete time.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pinocchio as pin

from .friction import sign
from .regressor import Regressor, SlotineLiRegressor

#: Step [rad or m] of the central difference along dq (relative error ~1e-10).
DIFFERENCE_STEP = 1e-5


class FilteredRegressor:
    """tau_f (nv,) and W (nv, p + 2 nv) from measured q, dq and the torque of each period.

    Args:
        model: the Pinocchio model (for q + s dq on the configuration space).
        regressor: the parametrisation of the rigid-body part (p parameters).
        bandwidth: a [1/s] of the filters a / (s + a).
        sign_width: None for the exact sgn in the Coulomb columns, else a tanh width [rad/s].

    Columns of W: the regressor's p parameters, then Fv (nv) and Fc (nv), as in the
    controller's [pi_hat; beta_hat].

    """

    def __init__(
        self,
        model: pin.Model,
        regressor: Regressor,
        bandwidth: float,
        sign_width: float | None = None,
    ):
        self.model = model
        self.regressor = regressor
        self.bandwidth = float(bandwidth)
        self.sign_width = sign_width
        nv, p = regressor.nv, regressor.n_parameters
        self.nv, self.p = nv, p
        self._zero = np.zeros(nv)
        self._diagonal = np.arange(nv)
        self._alpha = (0.0, 0.0)  # (dt, alpha) of the last period
        self.reset()

    def reset(self) -> None:
        """Forget the past: filters at zero, no previous sample."""
        nv, p = self.nv, self.p
        self.W = np.zeros((nv, p + 2 * nv))
        self.torque = np.zeros(nv)
        self._previous: tuple[np.ndarray, np.ndarray] | None = None

    def terms(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A (nv, p), the regressor of M dq + g, and B (nv, p + 2 nv), the regressor of
        C dq + g - D plus the friction columns [diag(dq), diag(sgn dq)].
        """
        Y, zero = self.regressor, self._zero
        A = Y(q, zero, zero, dq)
        B = np.empty((self.nv, self.p + 2 * self.nv))
        Y(q, dq, dq, zero, out=B[:, : self.p])
        speed = float(np.max(np.abs(dq)))
        if speed > 0:
            h = DIFFERENCE_STEP / speed
            forward = Y(pin.integrate(self.model, q, h * dq), zero, zero, dq)
            backward = Y(pin.integrate(self.model, q, -h * dq), zero, zero, dq)
            B[:, : self.p] -= (forward - backward) / (2 * h)
        friction = B[:, self.p :]
        friction[:] = 0.0
        friction[self._diagonal, self._diagonal] = dq
        friction[self._diagonal, self.nv + self._diagonal] = sign(dq, self.sign_width)
        return A, B

    def update(
        self, q: np.ndarray, dq: np.ndarray, torque: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Advance the filters to this sample: q (nq,), dq (nv,) measured now, ``torque``
        (nv,) [N m] the torque held over the period that just ended, dt [s] its length.

        Returns:
            (W, tau_f): the filtered regressor (nv, p + 2 nv) and torque (nv,); both stay
            zero at the first sample (the filters start at rest).

        """
        A, B = self.terms(q, dq)
        if self._previous is not None:
            A_before, B_before = self._previous
            if self._alpha[0] != dt:
                self._alpha = (dt, math.exp(-self.bandwidth * dt))
            alpha = self._alpha[1]
            mean = B + B_before
            mean *= 0.5
            mean[:, : self.p] += (A - A_before) / dt
            self.W *= alpha
            self.W += (1 - alpha) * mean
            self.torque *= alpha
            self.torque += (1 - alpha) * np.asarray(torque, dtype=float)
        self._previous = (A, B)
        return self.W, self.torque


def filtered_series(
    model: pin.Model,
    regressor: Regressor,
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    dt: float,
    bandwidth: float,
    chunk: int = 2000,
) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """:class:`FilteredRegressor` over a whole recording, vectorised: W (n, nv, p + 2 nv) and
    tau_f (n, nv) for consecutive blocks of ``chunk`` samples of q (N, nq), dq (N, nv)
    [rad/s] and tau (N, nv) [N m] (held from sample k to k + 1), period dt [s].

    The same numbers as calling :meth:`FilteredRegressor.update` at every sample, to
    round-off: for Pinocchio's regressor (:class:`~pinadapt.model.regressor.
    SlotineLiRegressor`) or its base columns (:class:`~pinadapt.model.base_parameters.
    BaseRegressor`) each term is one ``computeJointTorqueRegressor`` call (M dq + g and
    C dq + g directly, not by polarisation); any other regressor uses
    :meth:`FilteredRegressor.terms`.
    """
    nv, p = regressor.nv, regressor.n_parameters
    terms = _batch_terms(model, regressor)
    alpha = math.exp(-float(bandwidth) * dt)
    state_W, state_tau = np.zeros((nv, p + 2 * nv)), np.zeros(nv)
    previous: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # A, B, tau at k - 1
    for start in range(0, len(q), chunk):
        stop = min(len(q), start + chunk)
        A, B = terms(q[start:stop], dq[start:stop])
        if previous is None:
            previous = (A[:1], B[:1], np.zeros((1, nv)))
            first = True
        else:
            first = False
        A_all = np.concatenate((previous[0], A))
        B_all = np.concatenate((previous[1], B))
        tau_all = np.concatenate((previous[2], tau[start:stop]))
        mean = 0.5 * (B_all[1:] + B_all[:-1])
        mean[:, :, :p] += (A_all[1:] - A_all[:-1]) / dt
        held = tau_all[:-1].copy()
        if first:  # the filters start at rest: nothing at the first sample
            mean[0], held[0] = 0.0, 0.0
        W, tau_f = _first_order(mean, state_W, alpha), _first_order(held, state_tau, alpha)
        state_W, state_tau = W[-1], tau_f[-1]
        previous = (A[-1:], B[-1:], tau[stop - 1 : stop])
        yield W, tau_f


def _first_order(x: np.ndarray, y: np.ndarray, alpha: float) -> np.ndarray:
    """y_k = alpha y_{k-1} + (1 - alpha) x_k along the first axis of x, from y_{-1} = y."""
    out = np.empty_like(x)
    y = y.copy()
    gain = 1.0 - alpha
    for k in range(len(x)):
        y *= alpha
        y += gain * x[k]
        out[k] = y
    return out


def _batch_terms(model: pin.Model, regressor: Regressor):
    """A function (q (n, nq), dq (n, nv)) -> (A (n, nv, p), B (n, nv, p + 2 nv)), the
    :meth:`FilteredRegressor.terms` of each sample.
    """
    from .base_parameters import BaseRegressor  # the base module builds on this one's layer

    columns = None
    standard = regressor
    if isinstance(regressor, BaseRegressor):
        base = regressor.base_parameters
        standard, columns = base.regressor, base.independent
    if not isinstance(standard, SlotineLiRegressor):
        filters = FilteredRegressor(model, regressor, 1.0)

        def generic(q, dq):
            pairs = [filters.terms(qk, vk) for qk, vk in zip(q, dq, strict=True)]
            return np.array([a for a, _ in pairs]), np.array([b for _, b in pairs])

        return generic

    nv, inertial = standard.nv, standard.n_inertial
    zero = np.zeros(nv)
    diagonal = np.arange(nv)
    regress = standard.joint_torque_regressor  # Pinocchio's Yt, of mimic joints too

    def pinocchio(q, dq):
        n = len(q)
        A = np.zeros((n, nv, standard.n_parameters))
        B = np.zeros((n, nv, standard.n_parameters))
        speeds = np.abs(dq).max(axis=1)
        steps = DIFFERENCE_STEP / np.where(speeds > 0, speeds, 1.0)
        for k in range(n):
            qk, vk = q[k], dq[k]
            A[k, :, :inertial] = regress(qk, zero, vk)
            B[k, :, :inertial] = regress(qk, vk, zero)
            if speeds[k] > 0:
                step = steps[k] * vk
                forward = regress(pin.integrate(model, qk, step), zero, vk)
                forward -= regress(pin.integrate(model, qk, -step), zero, vk)
                forward *= 0.5 / steps[k]
                B[k, :, :inertial] -= forward
        if standard.with_armature:  # columns diag(dq) in A; constant along dq, so none in B
            A[:, diagonal, inertial + diagonal] = dq
        if columns is not None:
            A, B = A[:, :, columns], B[:, :, columns]
        friction = np.zeros((n, nv, 2 * nv))
        friction[:, diagonal, diagonal] = dq
        friction[:, diagonal, nv + diagonal] = sign(dq)
        return A, np.concatenate((B, friction), axis=2)

    return pinocchio
