"""Joint friction F(dq) = Fv dq + Fc sgn(dq), equation (2.3): the plant's true friction
(:class:`JointFriction`) and the regressor Yf the controller estimates it with, (2.6).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..validation import positive_scalar, vector

if TYPE_CHECKING:
    from .robot import Robot


class JointFriction:
    """Viscous plus Coulomb friction per joint (diagonal Fv, Fc).

    Args:
        viscous: Fv diagonal (nv,) [N m s/rad], >= 0.
        coulomb: Fc diagonal (nv,) [N m], >= 0.
        sign_width: None for the exact sgn (0 at rest, no stiction), else a tanh width [rad/s].

    """

    def __init__(self, viscous, coulomb, sign_width: float | None = None):
        viscous = np.atleast_1d(np.asarray(viscous, dtype=float))
        self.viscous = vector(viscous, viscous.size, "viscous friction")
        self.coulomb = vector(coulomb, viscous.size, "Coulomb friction")
        for name, values in (("viscous", self.viscous), ("Coulomb", self.coulomb)):
            if np.any(values < 0):
                raise InputError(f"{name} friction must be >= 0, got {values.tolist()}")
        self.sign_width = None if sign_width is None else positive_scalar(sign_width, "sign_width")
        self._has_coulomb = bool(np.any(self.coulomb))
        self._sign = np.empty_like(self.coulomb)  # work array of torque()

    @classmethod
    def from_robot(cls, robot: Robot, sign_width: float | None = None) -> JointFriction:
        """The URDF's ``<dynamics damping friction>`` as viscous and Coulomb coefficients."""
        return cls(robot.damping, robot.coulomb_friction, sign_width)

    @property
    def parameters(self) -> np.ndarray:
        """[Fv_11..Fv_nn, Fc_11..Fc_nn] (2 nv,): the vector the controller estimates."""
        return np.concatenate((self.viscous, self.coulomb))

    def torque(self, dq: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """F(dq) (nv,) [N m], written into ``out`` (nv,) when given."""
        out = np.multiply(self.viscous, dq, out=out)
        if self._has_coulomb:
            coulomb = sign(dq, self.sign_width, out=self._sign)
            coulomb *= self.coulomb
            out += coulomb
        return out


def sign(x: np.ndarray, width: float | None = None, out: np.ndarray | None = None) -> np.ndarray:
    """sgn(x) elementwise (0 at 0), or the smooth tanh(x / width) when ``width`` > 0 is given.

    Args:
        x: velocities (any shape), [rad/s] or [m/s].
        width: velocity [same unit] over which the smooth sign goes from 0 to tanh(1) = 0.76.
        out: an array of x's shape to write into (returned), or None for a new one.

    """
    if width is None:
        return np.sign(x, out=out)
    # tanh is 1.0 in double precision beyond 20: clipping there first is exact and keeps
    # x / width from overflowing for a tiny (even subnormal) width.
    bound = 20.0 * width
    y = np.clip(np.asarray(x, dtype=float), -bound, bound, out=out)
    np.divide(y, width, out=y)
    return np.tanh(y, out=y)


def friction_regressor(dq_r: np.ndarray, sign_width: float | None = None) -> np.ndarray:
    """Yf(dq_r) = [diag(dq_r), diag(sgn(dq_r))], shape (nv, 2 nv), equation (2.6).

    Yf @ [Fv_11..Fv_nn, Fc_11..Fc_nn] is the viscous plus Coulomb friction torque at dq_r.

    Args:
        dq_r: reference velocity (nv,).
        sign_width: None for the exact sign, else the width of a tanh sign (see :func:`sign`).

    """
    dq_r = np.asarray(dq_r, dtype=float)
    return np.hstack((np.diag(dq_r), np.diag(sign(dq_r, sign_width))))
