"""Ohri & Dewan (2009), Section 4: the 2-link arm in the paper's own 6 parameters.

The closed form here is the corrected one of the guide's Theory page ("The paper's 2-link
arm"): row 2 of the regressor uses ddq_r (the paper prints ddq), and Y13 uses the
skew-consistent (Christoffel) Coriolis factorisation. pi4 and pi5 multiply the same column,
so only their sum is identifiable.
"""

from __future__ import annotations

import math

import numpy as np

from .tables import GRAVITY, TABLE1

PARAMETER_NAMES = ("pi1", "pi2", "pi3", "pi4", "pi5", "pi6")


def six_parameters(m1, m2, l1, l2, lc1, lc2, I1, I2) -> np.ndarray:  # noqa: N803
    """The paper's (pi1..pi6), shape (6,), from link masses, lengths and COM inertias.

    pi1 = m1 lc1^2 + m2 l1^2 + I1, pi2 = m2 lc2^2 + I2, pi3 = m2 l1 lc2,
    pi4 = m1 lc1, pi5 = m2 l1, pi6 = m2 lc2. (l2 does not enter.)
    """
    return np.array(
        [
            m1 * lc1**2 + m2 * l1**2 + I1,
            m2 * lc2**2 + I2,
            m2 * l1 * lc2,
            m1 * lc1,
            m2 * l1,
            m2 * lc2,
        ]
    )


class TwoLinkPaperRegressor:
    """The paper's closed-form Slotine-Li regressor, (2, 6), in (pi1..pi6).

    A :class:`~pinadapt.model.regressor.Regressor`, interchangeable with Pinocchio's in the
    controller: call it with (q, dq, dq_r, ddq_r); :meth:`parameters` gives the nominal values.
    """

    nv = 2
    n_parameters = 6

    def __init__(self, nominal: np.ndarray | None = None):
        self._nominal = six_parameters(**TABLE1) if nominal is None else np.array(nominal)

    def parameters(self) -> np.ndarray:
        """Nominal (pi1..pi6) computed from Table 1 (Table 2 prints them rounded)."""
        return self._nominal.copy()

    def parameter_names(self) -> list[str]:
        """``["pi1", ..., "pi6"]``."""
        return list(PARAMETER_NAMES)

    def parameter_scales(self) -> np.ndarray:
        """Each parameter's own magnitude (6,): the nominal ``|pi_i|`` (all nonzero here)."""
        return np.abs(self._nominal)

    def parameter_extents(self) -> np.ndarray:
        """How far each may move (6,): the largest nominal ``|pi_i|``."""
        return np.full(6, np.abs(self._nominal).max())

    def __call__(self, q, dq, dq_r, ddq_r, out: np.ndarray | None = None) -> np.ndarray:
        """Y(q, dq, dq_r, ddq_r), (2, 6): Y pi = M ddq_r + C(q, dq) dq_r + g."""
        c1, c2, s2 = math.cos(q[0]), math.cos(q[1]), math.sin(q[1])
        c12 = math.cos(q[0] + q[1])
        Y = np.zeros((2, 6)) if out is None else out
        Y[0, 0] = ddq_r[0]
        Y[0, 1] = Y[1, 1] = ddq_r[0] + ddq_r[1]
        Y[0, 2] = c2 * (2 * ddq_r[0] + ddq_r[1]) - s2 * (
            dq[1] * dq_r[0] + (dq[0] + dq[1]) * dq_r[1]
        )
        Y[0, 3] = Y[0, 4] = GRAVITY * c1
        Y[0, 5] = Y[1, 5] = GRAVITY * c12
        Y[1, 2] = c2 * ddq_r[0] + s2 * dq[0] * dq_r[0]
        Y[1, 0] = Y[1, 3] = Y[1, 4] = 0.0
        return Y


def mass_matrix(q, pi) -> np.ndarray:
    """M(q), (2, 2), in the paper's parameters."""
    c2 = np.cos(q[1])
    return np.array(
        [[pi[0] + pi[1] + 2 * pi[2] * c2, pi[1] + pi[2] * c2], [pi[1] + pi[2] * c2, pi[1]]]
    )


def coriolis_matrix(q, dq, pi) -> np.ndarray:
    """C(q, dq), (2, 2), Christoffel form (Mdot - 2C skew)."""
    h = pi[2] * np.sin(q[1])
    return h * np.array([[-dq[1], -(dq[0] + dq[1])], [dq[0], 0.0]])


def gravity(q, pi) -> np.ndarray:
    """g(q), (2,) [N m], with q1 measured from the horizontal."""
    c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
    return GRAVITY * np.array([(pi[3] + pi[4]) * c1 + pi[5] * c12, pi[5] * c12])
