"""Optimal excitation (Swevers et al., 1997): Fourier coefficients that make the stacked
base regressor well conditioned, within joint position and velocity limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from ..errors import InputError
from ..model.base_parameters import BaseParameters
from ..model.robot import Robot
from ..sim.fourier import FourierTrajectory, RampedTrajectory
from ..validation import MAX_SAMPLES, positive_scalar
from .settings import setting


@dataclass
class Excitation:
    """An optimised excitation.

    Attributes:
        trajectory: the :class:`~pinadapt.sim.fourier.FourierTrajectory`.
        condition_number: of the stacked regressor [Y_b, Yf] over one period, columns scaled
            to unit norm (so that it does not depend on units).
        initial_condition_number: the same for the best of the random starts.
        iterations: of the optimiser.

    """

    trajectory: FourierTrajectory
    condition_number: float
    initial_condition_number: float
    iterations: int


class IdentificationMatrix:
    """[Y_b(q, dq, dq, ddq), diag(dq), diag(sgn dq)] stacked over samples, (N nv, r + 2 nv):
    tau = Y_b pi_b + Fv dq + Fc sgn(dq) at each sample (rigid body in base coordinates).
    """

    def __init__(self, robot: Robot, base: BaseParameters):
        self.regressor = robot.dynamics_regressor
        self.nv, self.rank = robot.nv, base.rank
        self.with_armature = robot.dynamics_regressor.with_armature
        self.columns = base.independent
        self._diagonal = np.arange(self.nv)

    def __call__(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """The matrix for q (N, nq), dq (N, nv), ddq (N, nv)."""
        nv, r, d = self.nv, self.rank, self._diagonal
        W = np.zeros((len(q) * nv, r + 2 * nv))
        for k, (qk, vk, ak) in enumerate(zip(q, dq, ddq, strict=True)):
            block = W[k * nv : (k + 1) * nv]
            Y = self.regressor.joint_torque_regressor(qk, vk, ak)
            if self.with_armature:
                Y = np.hstack([Y, np.diag(ak)])
            block[:, :r] = Y[:, self.columns]
            block[d, r + d] = vk
            block[d, r + nv + d] = np.sign(vk)
        return W


def scaled_condition_number(W: np.ndarray) -> float:
    """cond(W D^-1), D the column norms (from the eigenvalues of the Gram matrix: an SVD
    of the tall matrix costs far more, and cond below ~1e7 loses nothing).
    """
    norms = np.linalg.norm(W, axis=0)
    scaled = W / np.where(norms > 0, norms, 1.0)
    eigenvalues = np.linalg.eigvalsh(scaled.T @ scaled)
    return float(np.sqrt(eigenvalues[-1] / eigenvalues[0])) if eigenvalues[0] > 0 else float("inf")


def joint_bounds(robot: Robot, amplitude: float, speed: float, margin: float = 0.05):
    """Allowed excursion x from the home pose and speed per joint, each (nv,):
    (low, high, speed_limit). Position limits shrunk by ``margin`` of their range and
    intersected with +-``amplitude`` around the home pose (around the middle of the range
    when the home pose is outside the shrunk range); velocity limits times 0.8, capped at
    ``speed``.
    """
    model = robot.model
    low, high = np.full(robot.nv, -amplitude), np.full(robot.nv, amplitude)
    for j in range(1, model.njoints):
        if model.nqs[j] != 1:
            continue
        iq, iv = model.idx_qs[j], model.idx_vs[j]
        lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
        if np.isfinite(lo) and np.isfinite(hi) and hi > lo:
            pad = margin * (hi - lo)
            lo, hi = lo + pad - robot.q0[iq], hi - pad - robot.q0[iq]
            centre = 0.0 if lo < 0 < hi else 0.5 * (lo + hi)
            low[iv], high[iv] = max(lo, centre - amplitude), min(hi, centre + amplitude)
    limit = np.asarray(model.velocityLimit, dtype=float)
    speeds = np.where(np.isfinite(limit) & (limit > 0), np.minimum(0.8 * limit, speed), speed)
    return low, high, speeds


def optimise_excitation(
    robot: Robot,
    base: BaseParameters | None = None,
    harmonics: int = 4,
    frequency: float = 0.1,
    amplitude: float = 1.0,
    speed: float = 2.0,
    samples: int = 40,
    iterations: int = 30,
    starts: int = 8,
    seed: int = 0,
) -> Excitation:
    """Fourier coefficients minimising :func:`scaled_condition_number` of the
    :class:`IdentificationMatrix` over one period (L-BFGS-B), within the position (low <= x
    <= high) and speed (``abs(dx) <= limit``) bounds of :func:`joint_bounds` at the samples: each
    joint's coefficients are scaled until one of its bounds is reached (a 16-norm over the
    samples, smooth and >= the maximum); the offset is the middle of each joint's allowed
    range.

    Args:
        robot: the controller's model (its kinematics; the inertias do not matter).
        base: its base parameters (default ``robot.base_parameters()``).
        harmonics: H; frequency: base frequency f [Hz] (period 1 / f).
        amplitude: cap on each joint's excursion [rad or m]; speed: cap on its speed.
        samples: points per period where the regressor and the bounds are evaluated.
        iterations: L-BFGS-B iterations at most.
        starts: random coefficient sets drawn (with ``seed``); the best is optimised.

    """
    base = base or robot.base_parameters()
    nv = robot.nv
    low, high, speeds = joint_bounds(robot, amplitude, speed)
    offset, half = 0.5 * (low + high), 0.5 * (high - low)
    times = np.arange(samples) / (samples * frequency)
    matrix = IdentificationMatrix(robot, base)
    rng = np.random.default_rng(seed)

    # Any y is feasible: each joint's coefficients are scaled so that its excursion or its
    # speed (whichever binds first, at the samples) just reaches its bound. So the search is
    # unconstrained and every joint moves as much as its limits allow.
    def trajectory(y: np.ndarray) -> FourierTrajectory:
        a, b = y.reshape(2, nv, harmonics)
        raw = FourierTrajectory(robot.q0, robot, a, b, frequency)
        x, dx, _ = raw.tangent(times)
        scale = np.minimum(half / _soft_max(x), speeds / _soft_max(dx))[None, :, None]
        a, b = y.reshape(2, nv, harmonics) * scale
        return FourierTrajectory(robot.q0, robot, a, b, frequency, offset)

    def objective(y: np.ndarray) -> float:
        q, dq, ddq = trajectory(y).sample(times)
        return float(np.log(scaled_condition_number(matrix(q, dq, ddq))))

    # The landscape is rough (sgn(dq) columns, many local minima): start from the best of
    # ``starts`` seeded random draws.
    draws = [rng.standard_normal(2 * nv * harmonics) for _ in range(starts)]
    values = [objective(y) for y in draws]
    y0 = draws[int(np.argmin(values))]
    initial = float(np.exp(min(values)))
    solution = scipy.optimize.minimize(
        objective, y0, method="L-BFGS-B", options={"maxiter": iterations}
    )
    y = solution.x if solution.fun < objective(y0) else y0
    return Excitation(trajectory(y), float(np.exp(objective(y))), initial, int(solution.nit))


def _soft_max(values: np.ndarray) -> np.ndarray:
    """The 16-norm over the rows of each column of ``values`` (N, nv): >= max |values|,
    and smooth.
    """
    peak = np.maximum(np.abs(values).max(axis=0), 1e-300)
    return peak * np.sum((values / peak) ** 16, axis=0) ** (1 / 16)


@dataclass(frozen=True)
class ExcitationSettings:
    """Settings of an exported excitation (``pinadapt excite``)."""

    duration: float = setting(60.0, "length of the motion, ramps included", "s")
    rate: float = setting(1000.0, "sampling rate of the exported motion", "Hz")
    ramp: float = setting(2.0, "fade-in and fade-out time, from and to rest at q0", "s")
    max_acceleration: float = setting(
        5.0, "acceleration limit of every joint (URDFs declare none)", "rad/s^2 or m/s^2"
    )
    frequency: float = setting(0.1, "base frequency of the Fourier series", "Hz")
    harmonics: int = setting(4, "harmonics of the Fourier series")
    amplitude: float = setting(1.0, "cap on each joint's excursion from q0", "rad or m")
    speed: float = setting(2.0, "cap on each joint's speed (and 0.8 x its URDF limit)", "rad/s")
    iterations: int = setting(30, "iterations of the optimiser (L-BFGS-B)")

    def __post_init__(self):
        for name in (
            "duration",
            "rate",
            "ramp",
            "max_acceleration",
            "frequency",
            "amplitude",
            "speed",
        ):
            positive_scalar(getattr(self, name), name)
        for name in ("harmonics", "iterations"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise InputError(f"{name} must be a whole number >= 1, got {value!r}")


@dataclass
class ExportedExcitation:
    """An excitation for a real robot to execute: rest to rest at q0, inside the limits.

    Attributes:
        trajectory: the :class:`~pinadapt.sim.fourier.RampedTrajectory`.
        t: sample times (N,) [s]; q: joint positions (N, nv) [rad or m] (angles, also for
            continuous joints); dq, ddq: (N, nv).
        condition_number: of the identification matrix at the samples (columns scaled).
        limits: per joint, the largest fraction of its position, velocity and acceleration
            limit used (each <= 1).

    """

    trajectory: RampedTrajectory
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    condition_number: float
    limits: dict[str, dict[str, float]]


def export_excitation(
    robot: Robot,
    settings: ExcitationSettings | None = None,
    excitation: Excitation | None = None,
) -> ExportedExcitation:
    """The optimised excitation of :func:`optimise_excitation` (or ``excitation``), faded in
    and out over ``settings.ramp`` so that it starts and ends at rest at q0, scaled per
    joint into the URDF's position and velocity limits and ``settings.max_acceleration``,
    sampled at ``settings.rate`` for ``settings.duration``.
    """
    settings = settings or ExcitationSettings()
    duration, rate = settings.duration, settings.rate
    max_acceleration = settings.max_acceleration
    ramp = min(settings.ramp, duration / 2)
    if duration * rate > MAX_SAMPLES:
        raise InputError(
            f"duration {duration:g} s at {rate:g} Hz is more than {MAX_SAMPLES:.3g} samples"
        )
    excitation = excitation or optimise_excitation(
        robot,
        harmonics=settings.harmonics,
        frequency=settings.frequency,
        amplitude=settings.amplitude,
        speed=settings.speed,
        iterations=settings.iterations,
    )
    t = np.arange(int(math.floor(duration * rate + 1e-9)) + 1) / rate
    ramped = RampedTrajectory(excitation.trajectory, duration, ramp)
    x, dx, ddx = ramped.tangent(t)
    lower, upper = robot.position_limits()
    home = robot.angles(robot.q0[None])[0]
    low, high = lower - home, upper - home
    # Scaling x toward 0 (toward q0) keeps positions between q0 and a feasible point.
    with np.errstate(divide="ignore", invalid="ignore"):
        ratios = np.vstack(
            (
                np.where(x.max(0) > 0, x.max(0) / high, 0.0),
                np.where(x.min(0) < 0, x.min(0) / low, 0.0),
                np.abs(dx).max(0) / robot.velocity_limit,
                np.abs(ddx).max(0) / max_acceleration,
            )
        )
    ratios = np.nan_to_num(ratios, nan=0.0, posinf=np.inf)
    peak = ratios.max(0)
    scale = np.where(peak > 1.0, 1.0 / np.where(peak > 0, peak, 1.0), 1.0)
    ramped = RampedTrajectory(excitation.trajectory, duration, ramp, scale)
    q, dq, ddq = ramped.sample(t)
    used = ratios * scale
    names = robot.joint_names
    limits = {
        names[j]: {
            "position": float(max(used[0, j], used[1, j])),
            "velocity": float(used[2, j]),
            "acceleration": float(used[3, j]),
        }
        for j in range(robot.nv)
    }
    base = robot.base_parameters()
    every = max(1, len(t) // 2000)
    W = IdentificationMatrix(robot, base)(q[::every], dq[::every], ddq[::every])
    angles = robot.angles(q)
    return ExportedExcitation(ramped, t, angles, dq, ddq, scaled_condition_number(W), limits)
