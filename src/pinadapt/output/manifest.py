"""Which files of an output folder one command wrote: ``manifest.json``, and the refusal to
mix two runs' files in one folder.

A command that writes into ``--out`` first claims the folder (:func:`claim`): a folder that
holds another run's files (listed in its manifest, or pinadapt's own documents without one)
is refused, unless ``overwrite``, which removes that run's files first. When the command
ends, however it ends, :func:`record` writes the manifest: the command, the version, the
time and every file it wrote. Files of the user's own in the folder are never touched.
"""

from __future__ import annotations

import datetime
import json
import os
from pathlib import Path

from ..atomic import LOCK_NAME, write_text
from ..errors import InputError
from ..version import __version__

#: The manifest's file name in an output folder.
MANIFEST = "manifest.json"
#: pinadapt's documents: a folder that holds one without a manifest holds a run's files.
DOCUMENTS = ("metrics.json", "identification.json", "excitation.json", "sweep.csv")
#: The file names pinadapt writes (to remove an old run's files when it left no manifest).
PATTERNS = (
    *DOCUMENTS,
    "excitation.csv",
    "excitation.npz",
    "identified.urdf",
    "timeseries-*.npz",
    "*.png",
)


def claim(folder: Path, overwrite: bool) -> set[str]:
    """Make ``folder`` ready for a new run; returns the names of the files it keeps.

    Raises:
        InputError: the folder holds another run's files and ``overwrite`` is False; the
            message names that run.

    """
    previous = _previous_run(folder)
    if previous is not None:
        files, what = previous
        if not overwrite:
            raise InputError(
                f"--out {str(folder)!r} holds the files of another run ({what}): give another "
                "--out, or --overwrite to replace them"
            )
        for name in files:
            path = folder / name
            if path.is_file() and not path.is_symlink():
                path.unlink()
        (folder / MANIFEST).unlink(missing_ok=True)
    return set(_names(folder))


def record(folder: Path, kept: set[str], command: str) -> Path | None:
    """Write ``folder/manifest.json``: the files written since :func:`claim` returned
    ``kept`` (None when there are none).
    """
    files = sorted(set(_names(folder)) - kept - {MANIFEST})
    if not files:
        return None
    document = {
        "command": command,
        "pinadapt": __version__,
        "finished": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "files": files,
    }
    return write_text(folder / MANIFEST, json.dumps(document, indent=1) + "\n")


def _names(folder: Path) -> list[str]:
    """The files of ``folder`` (not its lock, temporary files or sub-folders)."""
    if not folder.is_dir():
        return []
    return [
        entry.name
        for entry in os.scandir(folder)
        if entry.is_file() and entry.name != LOCK_NAME and not entry.name.endswith(".partial")
    ]


def _previous_run(folder: Path) -> tuple[list[str], str] | None:
    """(the files of the run ``folder`` holds, a description of it), or None."""
    manifest = folder / MANIFEST
    if manifest.is_file():
        try:
            document = json.loads(manifest.read_text())
            files = [str(name) for name in document["files"] if "/" not in str(name)]
            return files, f"{document['command']}, {document['finished']}"
        except (OSError, ValueError, KeyError, TypeError):
            return [], "its manifest.json cannot be read"
    documents = [name for name in DOCUMENTS if (folder / name).is_file()]
    if not documents:
        return None
    files = sorted({path.name for pattern in PATTERNS for path in folder.glob(pattern)})
    return files, f"{', '.join(documents)}, without a manifest"
