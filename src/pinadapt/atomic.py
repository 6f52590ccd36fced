"""Files written whole or not at all: a temporary file in the same folder, then a rename."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO


@contextmanager
def atomic_file(path: str | os.PathLike, mode: str = "wb") -> Iterator[IO]:
    """A file object whose content replaces ``path`` only when the block ends without an
    error: it is written to a temporary file beside ``path``, flushed to the disk, then
    renamed onto ``path``. On any error (a full disk, Ctrl-C) the temporary file is removed
    and ``path`` keeps what it held before.

    Args:
        path: the file to write.
        mode: ``"wb"`` (bytes) or ``"w"`` (text, UTF-8, ``newline=""``).

    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode must be 'w' or 'wb', got {mode!r}")
    target = Path(path)
    descriptor, temporary = tempfile.mkstemp(
        dir=target.parent, prefix=f".{target.name}.", suffix=".partial"
    )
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
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise


def _umask() -> int:
    """The process's file-creation mask (read by setting it and putting it back)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask
