"""Sampled-loop margins of a controller along a planned motion, and the adaptation gain
designed from them.

Two numbers say whether a 1 kHz loop can hold (frozen-regressor analysis: the state is
taken on the planned path, q = q_des, dq = dq_r = dq_des, ddq_r = ddq_des, and the
regressor is held for one period):

- the **adaptation margin** rho_K = dt lambda_max(K^-1 Yx G Yx'), Yx = [Y, Yf] the extended
  regressor and G the law's small-signal gain. Linearised, the estimate error e moves as
  e+ = e - dt G Yx' K^-1 Yx e once sigma has settled to K^-1 Yx e; forward Euler of that is
  stable for rho_K < 2 and free of overshoot for rho_K < 1. Across robots the critical
  scalar gain ranks with rho_K, whatever the units of the parameters.
- the **velocity-loop margin** mu = dt |lambda|_max(M^-1 (Lambda M_hat + K)): the sampled
  sigma-dynamics M dsigma/dt = -(Lambda M_hat + K) dq~ + ... is stable for mu < 2.
  M_hat = M here (the controller's own model); an estimate that grows (a light wrist inertia
  adapted 10^3 times larger) raises mu as the run goes.

Both are conditions for a frozen linearisation, not proofs for the nonlinear, time-varying
loop; they are necessary in practice (past them the run diverges within a few periods)
and cheap to check before a run.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..controller import AdaptiveController
from ..errors import InputError
from ..laws import AdaptationScaling
from ..model.friction import sign
from .trajectory import Trajectory

#: Largest adaptation margin rho_K that is stable (forward Euler of a first-order decay).
RHO_LIMIT = 1.0
#: Largest velocity-loop margin mu that is stable.
MU_LIMIT = 2.0


@dataclass(frozen=True)
class Margins:
    """The worst margins along a planned motion, and where they are reached.

    Attributes:
        rho_K: the largest adaptation margin (0 without adaptation); must stay below 1.
            None when the law gives no small-signal gain.
        rho_time: when it is reached [s].
        rho_joint: the joint that moves most in the limiting direction.
        rho_parameter: the parameter whose column contributes most to it.
        mu: the largest velocity-loop margin; must stay below 2.
        mu_time: when it is reached [s]; mu_joint: the joint of the limiting mode.
        dt: the control period [s] the margins are for.

    """

    rho_K: float | None
    rho_time: float
    rho_joint: str
    rho_parameter: str
    mu: float
    mu_time: float
    mu_joint: str
    dt: float

    @property
    def ok(self) -> bool:
        """Whether both margins hold: rho_K < 1 and mu < 2."""
        return (self.rho_K is None or self.rho_K < RHO_LIMIT) and self.mu < MU_LIMIT

    def advice(self) -> list[str]:
        """One line per margin exceeded, saying which gain to lower."""
        lines = []
        if self.rho_K is not None and self.rho_K >= RHO_LIMIT:
            lines.append(
                f"adaptation margin rho_K = {self.rho_K:.3g} >= {RHO_LIMIT:g} at t = "
                f"{self.rho_time:.3g} s (joint {self.rho_joint}, parameter "
                f"{self.rho_parameter}): lower the adaptation gain (--gamma) by "
                f"{self.rho_K / (0.5 * RHO_LIMIT):.2g}x or raise K"
            )
        if self.mu >= MU_LIMIT:
            lines.append(
                f"velocity-loop margin mu = {self.mu:.3g} >= {MU_LIMIT:g} at t = "
                f"{self.mu_time:.3g} s (joint {self.mu_joint}): lower K or Lambda, or the "
                "control period dt"
            )
        return lines

    def to_dict(self) -> dict:
        """JSON-ready."""
        return asdict(self)


def planned_states(trajectory: Trajectory, duration: float, samples: int = 200):
    """(times (N,), q (N, nq), dq (N, nv), ddq (N, nv)) on the planned motion."""
    times = np.linspace(0.0, duration, samples)
    q, dq, ddq = trajectory.sample(times)
    return times, q, dq, ddq


def _extended_regressor(controller: AdaptiveController, q, dq, ddq) -> np.ndarray:
    Y = controller.regressor(q, dq, dq, ddq)
    return np.hstack((Y, np.diag(dq), np.diag(sign(dq, controller.sign_width))))


def _adaptation(K: np.ndarray, Yx: np.ndarray, gain: np.ndarray):
    """lambda_max(K^-1 Yx G Yx'), its joint direction (nv,) and each column's share (n,)."""
    root = np.linalg.cholesky(K)
    A = np.linalg.solve(root, Yx)  # L^-1 Yx, with L L' = K
    if gain.ndim == 1:
        S = (A * gain) @ A.T
        share = gain * np.sum(A * A, axis=0)
    else:
        S = A @ gain @ A.T
        share = np.diag(gain) * np.sum(A * A, axis=0)
    values, vectors = np.linalg.eigh(0.5 * (S + S.T))
    direction = np.linalg.solve(root.T, vectors[:, -1])
    return float(values[-1]), direction, share


def _velocity_loop(controller: AdaptiveController, q) -> tuple[float, np.ndarray]:
    M = controller.robot.mass_matrix(q)
    values, vectors = np.linalg.eig(
        np.linalg.solve(M, controller.Lambda @ M + controller.gain_at(q))
    )
    k = int(np.argmax(np.abs(values)))
    return float(np.abs(values[k])), np.abs(vectors[:, k])


def sampled_margins(
    controller: AdaptiveController,
    trajectory: Trajectory,
    duration: float,
    dt: float,
    samples: int = 200,
) -> Margins:
    """rho_K and mu of ``controller`` (its law's current small-signal gain) at ``samples``
    instants of ``trajectory`` over ``duration`` [s], for the control period ``dt`` [s].
    """
    names = controller.robot.joint_names
    parameters = controller.parameter_names + controller.friction_names
    try:
        gain = controller.estimator.small_signal_gain()
    except NotImplementedError:
        gain = None
    worst_rho: tuple[float | None, float, str, str] = (None if gain is None else 0.0, 0.0, "-", "-")
    worst_mu: tuple[float, float, str] = (0.0, 0.0, "-")
    for t, q, dq, ddq in zip(*planned_states(trajectory, duration, samples), strict=True):
        if gain is not None and np.any(gain):
            value, direction, share = _adaptation(
                controller.gain_at(q), _extended_regressor(controller, q, dq, ddq), gain
            )
            if dt * value > (worst_rho[0] or 0.0):
                joint = names[int(np.argmax(np.abs(direction)))]
                worst_rho = (dt * value, float(t), joint, parameters[int(np.argmax(share))])
        value, mode = _velocity_loop(controller, q)
        if dt * value > worst_mu[0]:
            worst_mu = (dt * value, float(t), names[int(np.argmax(mode))])
    rho, rho_time, rho_joint, rho_parameter = worst_rho
    mu, mu_time, mu_joint = worst_mu
    return Margins(rho, rho_time, rho_joint, rho_parameter, mu, mu_time, mu_joint, dt)


def design_scaling(
    controller: AdaptiveController,
    trajectory: Trajectory,
    duration: float,
    dt: float,
    margin: float,
    samples: int = 200,
) -> AdaptationScaling:
    """Each parameter's own unit (:meth:`AdaptiveController.parameter_scales`) and the
    reference gain that puts the worst adaptation margin of a unit-gain law in those units
    (Gamma = diag(l^2) gamma_ref) at ``margin`` along ``trajectory``.

    A law with ``units="own"`` and gain gamma then has rho_K = gamma * margin on this motion,
    on any robot: the gain is read in the parameters' own units and its size in margins.
    """
    if not 0 < margin < RHO_LIMIT:
        raise InputError(f"the design margin must be in (0, {RHO_LIMIT:g}), got {margin!r}")
    scales = controller.parameter_scales()
    worst = 0.0
    for _, q, dq, ddq in zip(*planned_states(trajectory, duration, samples), strict=True):
        value, _, _ = _adaptation(
            controller.gain_at(q), _extended_regressor(controller, q, dq, ddq), scales**2
        )
        worst = max(worst, dt * value)
    if not worst > 0:
        raise InputError("the planned motion does not excite any parameter: no gain to design")
    return AdaptationScaling(scales, margin / worst, controller.parameter_extents())
