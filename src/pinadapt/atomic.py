"""Files written whole or not at all, and one run at a time in an output folder.

:func:`atomic_file` writes to a temporary file beside the target, flushes it to the disk
and renames it onto the target; on any failure (a full disk, a stop) the temporary file is
removed and the target keeps what it held. A system error is an
:class:`~pinadapt.errors.OutputError` naming the file and the cause. :func:`folder_lock`
keeps a second pinadapt run out of a folder while one writes there.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

from .errors import InputError, OutputError

#: The lock file of an output folder in use.
LOCK_NAME = ".pinadapt.lock"


@contextmanager
def atomic_file(path: str | os.PathLike, mode: str = "wb") -> Iterator[IO]:
    """A file object whose content replaces ``path`` only when the block ends without an
    error (see the module).

    Args:
        path: the file to write.
        mode: ``"wb"`` (bytes) or ``"w"`` (text, UTF-8, ``newline=""``).

    Raises:
        OutputError: the system refused (full disk, read-only or vanished folder, no
            permission), naming ``path`` and the cause.

    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode must be 'w' or 'wb', got {mode!r}")
    target = Path(path)
    try:
        descriptor, temporary = tempfile.mkstemp(
            dir=target.parent, prefix=f".{target.name}.", suffix=".partial"
        )
    except OSError as err:
        raise OutputError(target, err.strerror or str(err)) from None
    try:
        if mode == "w":
            file: IO = os.fdopen(descriptor, "w", encoding="utf-8", newline="")
        else:
            file = os.fdopen(descriptor, "wb")
        with file:
            yield file
            file.flush()
            os.fsync(file.fileno())
        os.chmod(temporary, 0o666 & ~_umask())
        os.replace(temporary, target)
    except OSError as err:
        _remove(temporary)
        raise OutputError(target, err.strerror or str(err)) from None
    except BaseException:
        _remove(temporary)
        raise


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` whole or not at all."""
    with atomic_file(path) as file:
        file.write(data)
    return Path(path)


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` whole or not at all."""
    with atomic_file(path, "w") as file:
        file.write(text)
    return Path(path)


def _remove(path: str) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def _umask() -> int:
    """The process's file-creation mask (read by setting it and putting it back)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def folder_lock(folder: str | os.PathLike, command: str = "pinadapt") -> Iterator[Path]:
    """Hold ``folder`` (which exists) for this process: a lock file with its process id,
    removed when the block ends. A lock left by a process that no longer runs is taken over.

    Raises:
        InputError: another running process holds the folder (its pid and command named).

    """
    lock = Path(folder) / LOCK_NAME
    mine = json.dumps({"pid": os.getpid(), "command": command, "since": time.time()})
    for _ in range(2):
        try:
            descriptor = os.open(lock, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        except FileExistsError:
            holder = _holder(lock)
            if holder is not None:
                raise InputError(
                    f"{folder}: in use by another pinadapt run (pid {holder['pid']}, "
                    f"{holder.get('command', '?')}): wait for it to end, or give another "
                    "--out"
                ) from None
            _remove(str(lock))  # stale: its process is gone
            continue
        except OSError as err:
            raise OutputError(lock, err.strerror or str(err)) from None
        with os.fdopen(descriptor, "w") as file:
            file.write(mine)
        break
    else:  # another run took it between our two tries
        raise InputError(f"{folder}: in use by another pinadapt run: give another --out")
    try:
        yield lock
    finally:
        _remove(str(lock))


def _holder(lock: Path) -> dict | None:
    """The lock's holder when its process still runs, else None (a stale lock)."""
    try:
        holder = json.loads(lock.read_text())
        pid = int(holder["pid"])
    except (OSError, ValueError, KeyError, TypeError):
        return None  # unreadable: half-written by a process that died as it wrote
    if pid == os.getpid():
        return holder  # this process holds it already (a nested lock is a bug)
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return None
    except PermissionError:
        return holder  # a process of another user: alive
    return holder
