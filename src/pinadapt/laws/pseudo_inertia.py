"""The pseudo-inertia J of a rigid body and its link to the 10 inertial parameters.

For a body of density rho, J = integral [x; 1][x; 1]' rho dV (4, 4) [kg m^2, kg m, kg]:

    J = [[Sigma, h], [h', m]],   Sigma = tr(I) / 2 * 1 - I,   I = tr(Sigma) * 1 - Sigma

with m the mass, h = m c the first moment and I the inertia about the frame origin, all in
Pinocchio's ``toDynamicParameters()`` order [m, hx, hy, hz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz].
J > 0 is the physical-consistency condition of Wensing, Kim & Slotine (RA-L 2018): it
implies m > 0, I_c > 0 and the triangle inequalities. J is linear in the parameters pi,
so u' d pi = tr(U J(d pi)) defines, for each u (10,), one symmetric U (4, 4): :func:`dual`.
Every function works on stacks (..., 10) / (..., 4, 4).
"""

from __future__ import annotations

import numpy as np

#: (row, column) of I's six entries in the parameter order Ixx, Ixy, Iyy, Ixz, Iyz, Izz.
_ROWS = np.array([0, 0, 1, 0, 1, 2])
_COLS = np.array([0, 1, 1, 2, 2, 2])


def _symmetric(six: np.ndarray) -> np.ndarray:
    out = np.zeros((*six.shape[:-1], 3, 3))
    out[..., _ROWS, _COLS] = six
    out[..., _COLS, _ROWS] = six
    return out


def _trace_swap(S: np.ndarray) -> np.ndarray:
    """tr(S) 1 - S, the map that takes Sigma to I (and W to U_Sigma in :func:`dual`)."""
    return np.trace(S, axis1=-2, axis2=-1)[..., None, None] * np.eye(3) - S


def pseudo_inertia(pi: np.ndarray) -> np.ndarray:
    """J (..., 4, 4) of parameters pi (..., 10)."""
    pi = np.asarray(pi, dtype=float)
    inertia = _symmetric(pi[..., 4:])
    J = np.zeros((*pi.shape[:-1], 4, 4))
    J[..., :3, :3] = 0.5 * np.trace(inertia, axis1=-2, axis2=-1)[..., None, None] * np.eye(3)
    J[..., :3, :3] -= inertia
    J[..., :3, 3] = pi[..., 1:4]
    J[..., 3, :3] = pi[..., 1:4]
    J[..., 3, 3] = pi[..., 0]
    return J


def parameters(J: np.ndarray) -> np.ndarray:
    """pi (..., 10) of pseudo-inertias J (..., 4, 4) (symmetrised)."""
    J = 0.5 * (J + np.swapaxes(J, -1, -2))
    inertia = _trace_swap(J[..., :3, :3])
    return np.concatenate((J[..., 3:, 3], J[..., :3, 3], inertia[..., _ROWS, _COLS]), axis=-1)


#: dJ / d pi_k, the pseudo-inertia of each unit parameter vector, (10, 4, 4) (J is linear).
BASIS = pseudo_inertia(np.eye(10))


def dual(u: np.ndarray) -> np.ndarray:
    """The symmetric U (..., 4, 4) with tr(U J(d pi)) = u' d pi for every d pi.

    From tr(U J) = U_33 m + 2 U_k3 h_k + tr(U_S Sigma) and tr(U_S Sigma) = tr(W I) with
    W = tr(U_S) / 2 * 1 - U_S: U_33 = u_m, U_k3 = u_hk / 2, U_S = tr(W) 1 - W, where W is
    the symmetric matrix with W_ii = u_Iii and W_ij = u_Iij / 2 off the diagonal.
    """
    u = np.asarray(u, dtype=float)
    halves = np.where(_ROWS == _COLS, 1.0, 0.5)
    W = _symmetric(u[..., 4:] * halves)
    U = np.zeros((*u.shape[:-1], 4, 4))
    U[..., :3, :3] = _trace_swap(W)
    U[..., :3, 3] = 0.5 * u[..., 1:4]
    U[..., 3, :3] = 0.5 * u[..., 1:4]
    U[..., 3, 3] = u[..., 0]
    return U


def smallest_eigenvalue(pi: np.ndarray) -> np.ndarray:
    """The smallest eigenvalue of each body's J, (...,) [kg m^2 with lengths in m]: > 0 for a
    physically consistent body, 0 for a massless frame or a point mass.
    """
    return np.linalg.eigvalsh(pseudo_inertia(pi))[..., 0]


def lifted(J: np.ndarray, mass: np.ndarray, radius2: np.ndarray, floor: float) -> np.ndarray:
    """J (nb, 4, 4) with each body's normalised smallest eigenvalue at least ``floor``: J +
    (floor - lambda) D^-2 where lambda is the smallest eigenvalue of D J D, D = diag(1 / (r
    sqrt(m)) x3, 1 / sqrt(m)) from each body's mass scale ``mass`` (nb,) [kg] and squared
    radius ``radius2`` (nb,) [m^2]; bodies already above it are unchanged.
    """
    inverse = np.stack((*(3 * [mass * radius2]), mass), axis=-1)  # D^-2 (nb, 4)
    d = 1.0 / np.sqrt(inverse)
    smallest = np.linalg.eigvalsh(d[:, :, None] * J * d[:, None, :])[:, 0]
    lift = np.maximum(floor - smallest, 0.0)
    return J + (lift[:, None] * inverse)[:, :, None] * np.eye(4)
