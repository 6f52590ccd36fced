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
- the **velocity-loop margin** ``mu = dt |lambda|_max(M^-1 (Lambda M_hat + K))``: the sampled
  sigma-dynamics M dsigma/dt = -(Lambda M_hat + K) dq~ + ... is stable for mu < 2.
  M_hat = M here (the controller's own model); an estimate that grows (a light wrist inertia
  adapted 10^3 times larger) raises mu as the run goes.

Both are conditions for a frozen linearisation, not proofs for the nonlinear, time-varying
loop; they are necessary in practice (past them the run diverges within a few periods)
and cheap to check before a run.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from ..errors import InputError
from ..laws import AdaptationScaling
from ..model.friction import sign
from ..validation import positive_scalar

if TYPE_CHECKING:
    from .adaptive import AdaptiveController


class Motion(Protocol):
    """A planned motion: any object that samples (q (N, nq), dq, ddq (N, nv)) at times (N,)
    [s], as every :class:`~pinadapt.sim.trajectory.Trajectory` does.
    """

    def sample(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, dq, ddq at ``times``."""
        ...


@dataclass(frozen=True)
class MotionSamples:
    """A planned motion given as samples, e.g. a robot program's own q_des(t).

    Attributes:
        t: times (N,) [s], increasing; q: configurations (N, nq); dq, ddq: (N, nv).

    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray

    def __post_init__(self):
        t = np.asarray(self.t, dtype=float)
        if t.ndim != 1 or t.size < 2 or not np.all(np.diff(t) > 0) or not np.isfinite(t).all():
            raise InputError("a motion's times must be finite and increasing, at least 2")
        for name in ("q", "dq", "ddq"):
            x = np.asarray(getattr(self, name), dtype=float)
            if x.ndim != 2 or len(x) != t.size or not np.isfinite(x).all():
                raise InputError(
                    f"the motion's {name} must be finite, one row per time ({t.size}), got "
                    f"shape {x.shape}"
                )

    @property
    def duration(self) -> float:
        """The last time [s]."""
        return float(self.t[-1])

    def sample(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, dq, ddq at ``times`` (N,) [s], linearly interpolated between the samples (held
        outside them).
        """
        times = np.asarray(times, dtype=float)

        def at(x) -> np.ndarray:
            x = np.asarray(x, dtype=float)
            return np.column_stack([np.interp(times, self.t, x[:, j]) for j in range(x.shape[1])])

        return at(self.q), at(self.dq), at(self.ddq)


#: Largest adaptation margin rho_K that is stable (forward Euler of a first-order decay).
RHO_LIMIT = 1.0
#: Largest velocity-loop margin mu that is stable.
MU_LIMIT = 2.0
#: The design lowers the gain of a parameter whose column alone takes more than this many
#: times the :data:`OUTLIER_QUANTILE` of the columns' shares of the margin (:func:`design_scaling`).
OUTLIER_FACTOR = 10.0
OUTLIER_QUANTILE = 0.9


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


@dataclass(frozen=True)
class PlannedPath:
    """What the margins need at each sampled instant of a planned motion, computed once
    for a regressor and gains K, Lambda and shared by every law that uses them.

    Attributes:
        times: (N,) [s].
        factors: per instant, (L, A): L the Cholesky factor of K(q) (L L' = K), A = L^-1 Yx
            with Yx the extended regressor (nv, n) on the path.
        mu: per instant, (``|lambda|_max`` of M^-1 (Lambda M + K), index of its joint).

    """

    times: np.ndarray
    factors: list[tuple[np.ndarray, np.ndarray]]
    mu: list[tuple[float, int]]

    @classmethod
    def of(
        cls,
        controller: AdaptiveController,
        trajectory: Motion,
        duration: float,
        samples: int = 100,
    ) -> PlannedPath:
        """The path of ``trajectory`` (a :class:`Motion`: a trajectory or
        :class:`MotionSamples`) over ``duration`` [s] at ``samples`` instants, for the
        regressor and gains of ``controller``.
        """
        positive_scalar(duration, "duration")
        times = np.linspace(0.0, duration, samples)
        factors, mu = [], []
        for q, dq, ddq in zip(*trajectory.sample(times), strict=True):
            Y = controller.regressor(q, dq, dq, ddq)
            Yx = np.hstack((Y, np.diag(dq), np.diag(sign(dq, controller.sign_width))))
            K = controller.gain_at(q)
            root = np.linalg.cholesky(K)
            factors.append((root, np.linalg.solve(root, Yx)))
            M = controller.robot.mass_matrix(q)
            values, vectors = np.linalg.eig(np.linalg.solve(M, controller.Lambda @ M + K))
            k = int(np.argmax(np.abs(values)))
            mu.append((float(np.abs(values[k])), int(np.argmax(np.abs(vectors[:, k])))))
        return cls(times, factors, mu)


def _adaptation(root: np.ndarray, A: np.ndarray, gain: np.ndarray):
    """lambda_max(K^-1 Yx G Yx'), its joint direction (nv,) and each column's share (n,),
    from L (L L' = K) and A = L^-1 Yx.
    """
    if gain.ndim == 1:
        S = (A * gain) @ A.T
        share = gain * np.sum(A * A, axis=0)
    else:
        S = A @ gain @ A.T
        share = np.diag(gain) * np.sum(A * A, axis=0)
    values, vectors = np.linalg.eigh(0.5 * (S + S.T))
    direction = np.linalg.solve(root.T, vectors[:, -1])
    return float(values[-1]), direction, share


def sampled_margins(
    controller: AdaptiveController,
    trajectory: Motion,
    duration: float,
    dt: float,
    samples: int = 100,
    path: PlannedPath | None = None,
) -> Margins:
    """rho_K and mu of ``controller`` (its law's current small-signal gain) at ``samples``
    instants of ``trajectory`` over ``duration`` [s], for the control period ``dt`` [s];
    ``path`` reuses what another law with the same regressor and gains computed.
    """
    path = path or PlannedPath.of(controller, trajectory, duration, samples)
    names = controller.robot.joint_names
    parameters = controller.parameter_names + controller.friction_names
    try:
        gain = controller.estimator.small_signal_gain()
    except NotImplementedError:
        gain = None
    worst_rho: tuple[float | None, float, str, str] = (None if gain is None else 0.0, 0.0, "-", "-")
    worst_mu: tuple[float, float, str] = (0.0, 0.0, "-")
    for t, (root, A), (value, joint) in zip(path.times, path.factors, path.mu, strict=True):
        if dt * value > worst_mu[0]:
            worst_mu = (dt * value, float(t), names[joint])
        if gain is None or not np.any(gain):
            continue
        value, direction, share = _adaptation(root, A, gain)
        if dt * value > (worst_rho[0] or 0.0):
            limiting = names[int(np.argmax(np.abs(direction)))]
            worst_rho = (dt * value, float(t), limiting, parameters[int(np.argmax(share))])
    rho, rho_time, rho_joint, rho_parameter = worst_rho
    mu, mu_time, mu_joint = worst_mu
    return Margins(rho, rho_time, rho_joint, rho_parameter, mu, mu_time, mu_joint, dt)


def design_scaling(
    controller: AdaptiveController,
    trajectory: Motion,
    duration: float,
    dt: float,
    margin: float,
    samples: int = 100,
    path: PlannedPath | None = None,
) -> AdaptationScaling:
    """Each parameter's own unit l (:meth:`AdaptiveController.parameter_scales`), a weight
    w_i <= 1 per parameter and the reference gain that puts the worst adaptation margin of a
    unit-gain law (Gamma = gamma_ref diag(w l^2)) at ``margin`` along ``trajectory``.

    Column i of the extended regressor alone has the margin r_i = max_t dt l_i^2
    ``|K^-1/2 Yx_i|^2`` at unit gain (its share of rho_K; it does not depend on the unit of
    parameter i). Own units leave a few r_i decades above the rest on some robots (the
    friction of a near-massless wrist joint, where K = K_bandwidth M(q) is tiny): the margin
    is then spent on them and every other parameter learns slowly. A column whose r_i exceeds
    :data:`OUTLIER_FACTOR` times the :data:`OUTLIER_QUANTILE` of all r_i gets w_i that brings
    it down to that ceiling; every other w_i is 1, so robots without such outliers keep the
    plain own-unit design.

    A law with ``units="own"`` and gain gamma then has rho_K = gamma * margin on this motion,
    on any robot: the gain is read in the parameters' own units and its size in margins.
    """
    if not 0 < margin < RHO_LIMIT:
        raise InputError(f"the design margin must be in (0, {RHO_LIMIT:g}), got {margin!r}")
    path = path or PlannedPath.of(controller, trajectory, duration, samples)
    scales = controller.parameter_scales()
    shares = np.max([np.sum(A * A, axis=0) for _, A in path.factors], axis=0) * scales**2
    if not shares.size or not shares.max() > 0:
        raise InputError("the planned motion does not excite any parameter: no gain to design")
    ceiling = OUTLIER_FACTOR * float(np.quantile(shares, OUTLIER_QUANTILE))
    weights = None
    if ceiling > 0 and shares.max() > ceiling:
        weights = ceiling / np.maximum(shares, ceiling)
    gain = scales**2 if weights is None else weights * scales**2
    worst = max(dt * _adaptation(root, A, gain)[0] for root, A in path.factors)
    extents = controller.parameter_extents()
    return AdaptationScaling(scales, margin / worst, extents, weights=weights)
