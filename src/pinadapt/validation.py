"""Checks at the public boundary: shapes, finiteness, positive definite gains, counts, the
size of a run and output folders; the API and the command line use the same ones.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from .errors import InputError


def vector(value, size: int, name: str) -> np.ndarray:
    """``value`` as a finite float array of shape (size,), a new copy.

    Raises:
        InputError: naming ``name``, the expected and the given shape, or the bad entries.

    """
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{name} must be numbers of shape ({size},), got {shown(value)}") from None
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


def shown(value, limit: int = 120) -> str:
    """``repr(value)`` on one line, cut to ``limit`` characters (an error message's value)."""
    text = " ".join(repr(value).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def gain_matrix(value, size: int, name: str) -> np.ndarray:
    """A positive definite (size, size) gain from a scalar, a (size,) diagonal or a matrix.

    Raises:
        InputError: wrong shape, non-finite, not symmetric, or not positive definite.

    """
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise InputError(
            f"{name} must be a number, ({size},) or ({size}, {size}), got {shown(value)}"
        ) from None
    if not np.all(np.isfinite(array)):
        where = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
        raise InputError(
            f"{name} has non-finite entries (shape {array.shape}; at {list(where)}: "
            f"{float(array[where])!r})"
        )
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


def number(value, name: str, minimum: float | None = None, strict: bool = False) -> float:
    """``value`` as a finite float, ``>= minimum`` (``> minimum`` when ``strict``).

    Raises:
        InputError: naming ``name`` and the value (not a number, NaN, infinite, too small).

    """
    bound = "" if minimum is None else f" {'>' if strict else '>='} {minimum:g}"
    if isinstance(value, bool) or isinstance(value, str):
        raise InputError(f"{name} must be a finite number{bound}, got {value!r}")
    try:
        result = float(value)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{name} must be a finite number{bound}, got {value!r}") from None
    if not np.isfinite(result):
        raise InputError(f"{name} must be a finite number{bound}, got {value!r}")
    if minimum is not None and (result <= minimum if strict else result < minimum):
        raise InputError(f"{name} must be a finite number{bound}, got {value!r}")
    return result


def count(value, name: str, minimum: int = 1, maximum: int | None = None) -> int:
    """``value`` as an int ``>= minimum`` (a float must be whole), at most ``maximum``."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InputError(f"{name} must be a whole number >= {minimum}, got {value!r}")
    if isinstance(value, float | np.floating) and not (math.isfinite(value) and value.is_integer()):
        raise InputError(f"{name} must be a whole number >= {minimum}, got {value!r}")
    if value < minimum:
        raise InputError(f"{name} must be a whole number >= {minimum}, got {value!r}")
    if maximum is not None and value > maximum:
        raise InputError(f"{name} must be at most {maximum:,}, got {value!r}")
    return int(value)


#: The most runs one sweep may hold (its rows are kept in memory).
MAX_RUNS = 1_000_000


#: The most samples (rows) one run may hold: the series of a run are kept in memory.
MAX_SAMPLES = 10_000_000


def periods(duration, dt) -> int:
    """The number of control periods in ``duration`` [s] at ``dt`` [s], checked.

    Raises:
        InputError: duration or dt not positive and finite, duration not a whole number of
            periods, or more than :data:`MAX_SAMPLES` samples.

    """
    duration = positive_scalar(duration, "duration")
    dt = positive_scalar(dt, "dt")
    ratio = duration / dt
    if ratio >= MAX_SAMPLES:
        raise InputError(
            f"duration {duration:g} s at dt = {dt:g} s is {ratio:.3g} periods, more than the "
            f"{MAX_SAMPLES:.3g} samples a run may hold: shorten the duration or raise dt"
        )
    count = int(round(ratio))
    if count < 1 or abs(count * dt - duration) > 1e-9 * duration:
        raise InputError(f"duration {duration} s must be a whole number of periods dt = {dt} s")
    return count


def output_folder(path) -> Path:
    """``path`` as a folder that exists (created when missing) and can be written, checked
    before any work so that a run never ends unable to save its results.

    Raises:
        InputError: naming the path: it is a file, lies under a file, or cannot be created
            or written.

    """
    folder = Path(path)
    try:
        for part in (folder, *folder.parents):
            if part.exists() and not part.is_dir():
                what = "is" if part == folder else f"lies under {str(part)!r}, which is"
                raise InputError(f"output folder {str(folder)!r} {what} not a folder")
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise InputError(
            f"output folder {str(folder)!r} cannot be created: {err.strerror}"
        ) from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"output folder {str(folder)!r} cannot be written")
    return folder


def free_space(folder: Path, needed: float, what: str) -> None:
    """Refuse before the work when ``folder``'s disk has less than ``needed`` bytes free
    for ``what``.

    Raises:
        OutputError: naming the folder, what needs the space, and how much is free.

    """
    import shutil

    from .errors import OutputError

    free = shutil.disk_usage(folder).free
    if free < needed:
        raise OutputError(
            folder,
            f"{what} need about {needed / 2**20:.3g} MiB and its disk has "
            f"{free / 2**20:.3g} MiB free",
        )


def noise_amplitude(value, name: str) -> float:
    """A noise amplitude a >= 0 whose draws U(-a, a) stay finite (2a finite).

    Raises:
        InputError: naming ``name`` and the value.

    """
    amplitude = number(value, name, minimum=0.0)
    if not np.isfinite(2.0 * amplitude):
        raise InputError(
            f"{name} {amplitude:g} is beyond double precision (noise draws U(-a, a) need 2a finite)"
        )
    return amplitude


def check_numbers(
    settings,
    positive: tuple[str, ...] = (),
    nonnegative: tuple[str, ...] = (),
    finite: tuple[str, ...] = (),
    optional_nonnegative: tuple[str, ...] = (),
    gains: tuple[str, ...] = (),
) -> None:
    """Check the named numeric fields of a settings object (a dataclass's ``__post_init__``).

    ``gains`` are None or a gain as :func:`gain_matrix` takes it: every entry finite, a
    scalar or a vector's entries > 0 (a matrix's definiteness is checked with its robot).

    Raises:
        InputError: naming the first field that is not a finite number of its kind.

    """
    for name in gains:
        value = getattr(settings, name)
        if value is None:
            continue
        try:
            array = np.array(value, dtype=float)
        except (TypeError, ValueError, OverflowError):
            raise InputError(f"{name} must be a number or numbers, got {shown(value)}") from None
        if not np.all(np.isfinite(array)) or (array.ndim < 2 and not np.all(array > 0)):
            raise InputError(f"{name} must be finite and > 0, got {shown(value)}")
    for name in positive:
        number(getattr(settings, name), name, minimum=0.0, strict=True)
    for name in nonnegative:
        number(getattr(settings, name), name, minimum=0.0)
    for name in finite:
        number(getattr(settings, name), name)
    for name in optional_nonnegative:
        if getattr(settings, name) is not None:
            number(getattr(settings, name), name, minimum=0.0)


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
