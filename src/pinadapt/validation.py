"""Checks at the public boundary: shapes, finiteness, positive definite gains."""

from __future__ import annotations

import numpy as np

from .errors import InputError


def vector(value, size: int, name: str) -> np.ndarray:
    """``value`` as a finite float array of shape (size,), a new copy.

    Raises:
        InputError: naming ``name``, the expected and the given shape, or the bad entries.

    """
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise InputError(f"{name} must be numbers of shape ({size},): {err}") from err
    if array.shape != (size,):
        raise InputError(f"{name} must have shape ({size},), got {array.shape}")
    if not np.isfinite(array).all():
        bad = np.flatnonzero(~np.isfinite(array)).tolist()
        raise InputError(f"{name} has non-finite entries at {bad}: {array[bad].tolist()}")
    return array


def per_joint(value, size: int, name: str) -> np.ndarray:
    """A scalar (the same for every joint) or a (size,) vector, as a finite (size,) array."""
    if np.ndim(value) == 0:
        return vector(np.full(size, value, dtype=float), size, name)
    return vector(value, size, name)


def positive_scalar(value, name: str) -> float:
    """``value`` as a finite float > 0."""
    try:
        number = float(value)
    except (TypeError, ValueError) as err:
        raise InputError(f"{name} must be a positive number, got {value!r}") from err
    if not np.isfinite(number) or number <= 0:
        raise InputError(f"{name} must be a positive number, got {value!r}")
    return number


def gain_matrix(value, size: int, name: str) -> np.ndarray:
    """A positive definite (size, size) gain from a scalar, a (size,) diagonal or a matrix.

    Raises:
        InputError: wrong shape, non-finite, not symmetric, or not positive definite.

    """
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise InputError(f"{name} must be a number, ({size},) or ({size}, {size}): {err}") from err
    if array.ndim == 0:
        array = array * np.eye(size)
    elif array.shape == (size,):
        array = np.diag(array)
    elif array.shape != (size, size):
        raise InputError(
            f"{name} must be a scalar, shape ({size},) or ({size}, {size}), got {array.shape}"
        )
    if not np.all(np.isfinite(array)):
        raise InputError(f"{name} has non-finite entries")
    if not np.allclose(array, array.T, rtol=1e-12, atol=1e-12 * np.abs(array).max()):
        raise InputError(f"{name} must be symmetric")
    smallest = np.linalg.eigvalsh(array)[0]
    if smallest <= 0:
        raise InputError(
            f"{name} must be positive definite, its smallest eigenvalue is {smallest:.6g}"
        )
    return array


def diagonal_of(matrix: np.ndarray) -> np.ndarray | None:
    """The diagonal (n,) of a diagonal matrix (a copy), else None."""
    diagonal = np.diag(matrix).copy()
    return diagonal if np.array_equal(matrix, np.diag(diagonal)) else None


def gain_to_json(matrix: np.ndarray) -> list:
    """A gain matrix as JSON: its diagonal (nv,) when it is diagonal, else its rows."""
    diagonal = diagonal_of(matrix)
    return (matrix if diagonal is None else diagonal).tolist()


def gain_diagonal(value, size: int, name: str) -> np.ndarray | None:
    """The (size,) diagonal of a gain given as a scalar or a (size,) vector, each entry
    finite and > 0; None when ``value`` is a matrix (check it with :func:`gain_matrix`).
    """
    if np.ndim(value) == 2:
        return None
    diagonal = (
        np.broadcast_to(np.asarray(value, dtype=float), (size,))
        if np.ndim(value) == 0
        else np.asarray(value, dtype=float)
    )
    if diagonal.shape != (size,):
        raise InputError(
            f"{name} must be a scalar, shape ({size},) or ({size}, {size}), got {diagonal.shape}"
        )
    if not (np.all(np.isfinite(diagonal)) and np.all(diagonal > 0)):
        bad = diagonal[~(np.isfinite(diagonal) & (diagonal > 0))]
        raise InputError(
            f"{name} must be positive definite: finite diagonal entries > 0, got {bad[:5].tolist()}"
        )
    return diagonal.copy()
