"""What the controller checks of its inputs, and how it says why a torque is not finite."""

from __future__ import annotations

import math

import numpy as np

from ..model.robot import Robot
from ..validation import positive_scalar, vector
from .period import TorquePeriod

#: The dtype of the arrays :meth:`~.AdaptiveController.step` passes on without a copy.
_FLOAT = np.dtype(float)


def plain(shapes: tuple, q, dq, q_des, dq_des, ddq_des, dt) -> bool:
    """Whether the inputs of a step are float arrays of their ``shapes`` ((nq,), (nv,)) and
    dt a positive float: then they go to the period as they are.

    Their finiteness is left to the torque: every input reaches it (q, q_des, dq and
    dq_des through K sigma with K positive definite, ddq_des through the regressor's
    acceleration), so a non-finite one makes the torque non-finite, and the step stops
    before anything changes (or a regressor of its own refuses it); :func:`checked_inputs`
    then names the input.
    """
    shape_q, shape_v = shapes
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


def checked_inputs(robot: Robot, q, dq, q_des, dq_des, ddq_des, dt) -> tuple:
    """The inputs of a step checked one by one (InputError naming the first bad one)."""
    nv = robot.nv
    return (
        robot.configuration(q, "q"),
        vector(dq, nv, "dq"),
        robot.configuration(q_des, "q_des"),
        vector(dq_des, nv, "dq_des"),
        vector(ddq_des, nv, "ddq_des"),
        positive_scalar(dt, "dt"),
    )


def why_not_finite(period: TorquePeriod, tau: np.ndarray, dq: np.ndarray, estimate) -> str:
    """Which term of the torque (nv,) of ``period`` left double precision, and how large its
    inputs are (after :meth:`~.TorquePeriod.torque` filled its buffers).
    """
    joint = period.robot.joint_names[int(np.flatnonzero(~np.isfinite(tau))[0])]
    with np.errstate(over="ignore", invalid="ignore"):
        model_term = period.Yx @ estimate
    if not np.isfinite(model_term).all():
        return (
            f"the torque of joint {joint!r} is not finite: the model term "
            f"Y(q, dq, dq_r, ddq_r) pi_hat overflows (dq up to {largest(dq)}, "
            f"dq_r = dq_des + Lambda e up to {largest(period.dq_r)}, "
            f"ddq_r = ddq_des + Lambda de up to {largest(period.ddq_r)}, "
            f"estimates pi_hat (from initial_parameters) up to {largest(estimate)})"
        )
    return (
        f"the torque of joint {joint!r} is not finite: the feedback K sigma overflows "
        f"(K up to {largest(period.K)}, sigma = dq_r - dq up to {largest(period.sigma)})"
    )


def largest(x: np.ndarray) -> str:
    """The largest magnitude in ``x``, in 3 digits, or ``inf``."""
    return f"{np.abs(x).max():.3g}" if np.isfinite(x).all() else "inf"
