"""The controller's gains: K (constant or scheduled on the mass matrix) and Lambda, and the
reference map that turns the measured and desired motion into dq_r, ddq_r and sigma.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..model.robot import Robot
from ..validation import diagonal_of, positive_scalar

#: The defaults of a controller built from the robot alone (and of the default scenario):
#: K(q) = K_BANDWIDTH M(q) [1/s], Lambda [1/s], the design margin of unit gains in own
#: units, and the control period [s] the gains of a law that needs a scaling are designed for.
K_BANDWIDTH = 100.0
LAMBDA = 20.0
MARGIN = 0.2
DESIGN_DT = 1e-3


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


def mass_matrix(robot: Robot, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """M(q) (nv, nv) of ``robot`` for the gain schedule (Pinocchio's CRBA in ``data``, upper
    triangle, or the mimic form), as the schedule has always used it.
    """
    if robot.mimic is not None:
        return robot.mimic.mass_matrix(q)
    return pin.crba(robot.model, data, q)


def reference_map(Lambda: np.ndarray, K: np.ndarray | None) -> tuple[np.ndarray, bool]:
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


def gain_text(matrix: np.ndarray) -> str:
    """A gain in words: its value when all diagonal entries are equal, ``diag(...)``, or
    ``full matrix``.
    """
    diagonal = diagonal_of(matrix)
    if diagonal is None:
        return "full matrix"
    if np.all(diagonal == diagonal[0]):
        return f"{diagonal[0]:g}"
    return "diag(" + ", ".join(f"{d:g}" for d in diagonal) + ")"
