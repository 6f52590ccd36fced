"""Where a robot's files are: a URDF path, ``"two_link"``, or an example-robot-data name."""

from __future__ import annotations

import errno
import os
import re
import warnings
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from ..errors import InputError, UnknownRobotError, URDFError, URDFWarning
from ..validation import shown

#: Largest URDF file read [bytes]; published arm URDFs are below 200 kB.
MAX_FILE_BYTES = 16 * 1024 * 1024

#: The paper's 2-link arm, shipped with pinadapt (``pinadapt/robots/two_link.urdf``).
TWO_LINK = "two_link"


@dataclass(frozen=True)
class RobotFiles:
    """The files that describe one robot.

    Attributes:
        name: the robot's short name.
        urdf: the URDF file.
        srdf: an SRDF with rotor parameters and reference poses, or None.
        package_dirs: folders where ``package://`` mesh paths are looked up.
        rotor_parameters: whether the SRDF's rotor inertia and gear ratios give the armature.
        reference_pose: the SRDF pose used as home configuration, or None for neutral.

    """

    name: str
    urdf: Path
    srdf: Path | None = None
    package_dirs: tuple[str, ...] = ()
    rotor_parameters: bool = False
    reference_pose: str | None = None


def two_link_urdf() -> Path:
    """Path of the paper's 2-link arm URDF."""
    return Path(str(resources.files("pinadapt") / "robots" / "two_link.urdf"))


def _example_robot_data_loaders() -> dict:
    from example_robot_data.robots_loader import ROBOTS

    return ROBOTS


def robot_names() -> list[str]:
    """Names :func:`pinadapt.load_robot` accepts: ``"two_link"`` and the fixed-base robots of
    example-robot-data (those it loads from a URDF without a free-flyer root joint).
    """
    loaders = _example_robot_data_loaders()
    fixed = [n for n, cls in loaders.items() if cls.urdf_filename and not cls.free_flyer]
    return [TWO_LINK, *sorted(fixed)]


#: A URL or URI such as ``http://...``, ``file:/...``, ``package://...`` (not ``C:/``).
_URL = re.compile(r"([A-Za-z][A-Za-z0-9+.-]+):/")


def locate(source: str | Path) -> RobotFiles:
    """Resolve ``source``: ``"two_link"``, a URDF path, or an example-robot-data name (a name
    stays a name beside a folder of that name: ``--robot ur5 --out ur5``).

    Raises:
        InputError: ``source`` is not a string or a path.
        UnknownRobotError: a name that is none of these, or a floating-base robot's name.
        URDFError: a URL (``http://``, ``file://``, ...) that is not a local path.

    """
    if not isinstance(source, (str, os.PathLike)):
        given = "None" if source is None else f"{shown(source, 60)} ({type(source).__name__})"
        raise InputError(f"the robot must be a URDF path or a robot name (str), got {given}")
    text = os.fspath(source)
    if not isinstance(text, str):
        raise InputError(f"the robot path must be text, got {type(text).__name__}")
    if text == TWO_LINK:
        return RobotFiles(TWO_LINK, two_link_urdf(), package_dirs=(str(two_link_urdf().parent),))
    url = _URL.match(text)
    if url and not os.path.lexists(text):
        raise URDFError(
            text,
            f"file not found, and it looks like a URL ({url.group(1)}:/...): pinadapt reads "
            "local files only (URLs are not fetched; package:// is resolved only inside a "
            "URDF): download the file and give its path",
        )
    path = Path(text)
    if path.suffix.lower() == ".urdf" or "/" in text or os.path.isfile(text):
        return RobotFiles(path.stem, path, package_dirs=_package_dirs_for(path))
    loaders = _example_robot_data_loaders()
    loader = loaders.get(text)
    if loader is None and os.path.lexists(text):  # not a name: the reader says what it is
        return RobotFiles(path.stem, path, package_dirs=_package_dirs_for(path))
    if loader is None:
        raise UnknownRobotError(text, robot_names())
    if loader.free_flyer or not loader.urdf_filename:
        raise UnknownRobotError(
            text,
            robot_names(),
            "is a floating-base robot in example-robot-data (pinadapt handles fixed-base arms)"
            if loader.free_flyer
            else "has no URDF in example-robot-data",
        )
    key = (loader.path, loader.urdf_subpath, loader.urdf_filename)
    twins = [
        other
        for other, entry in loaders.items()
        if other != text and (entry.path, entry.urdf_subpath, entry.urdf_filename) == key
    ]
    if twins and not loader.urdf_filename.startswith(text):  # ur3 loads ur5_robot.urdf
        warnings.warn(
            f"example-robot-data's {text!r} loads {loader.urdf_filename}, the same model as "
            f"{', '.join(repr(t) for t in twins)}",
            URDFWarning,
            stacklevel=3,
        )
    return _example_robot_data_files(text, loader)


def _example_robot_data_files(name: str, loader) -> RobotFiles:
    from example_robot_data.robots_loader import getModelPath

    relative = Path(loader.path) / loader.urdf_subpath / loader.urdf_filename
    model_dir = Path(getModelPath(str(relative))).resolve()
    srdf = None
    if loader.srdf_filename:
        srdf = model_dir / loader.path / loader.srdf_subpath / loader.srdf_filename
    return RobotFiles(
        name=name,
        urdf=model_dir / relative,
        srdf=srdf if srdf is not None and srdf.is_file() else None,
        package_dirs=(str(model_dir.parent.parent), str(model_dir)),
        rotor_parameters=bool(loader.has_rotor_parameters),
        reference_pose=loader.ref_posture,
    )


def _package_dirs_for(path: Path) -> tuple[str, ...]:
    """The URDF's folder and its two parents: where ``package://name/...`` usually resolves."""
    folder = Path(os.path.abspath(path)).parent  # not resolve(): it raises on symlink loops
    return tuple(str(p) for p in (folder, folder.parent, folder.parent.parent))


def read_description(path: Path) -> bytes:
    """The bytes of a URDF file, at most :data:`MAX_FILE_BYTES`.

    Raises:
        URDFError: a missing file, a folder, a symlink loop, an unreadable or too large file.

    """
    try:
        status = path.stat()
    except OSError as err:
        reason = {
            errno.ENOENT: "file not found",
            errno.ENOTDIR: "file not found",
            errno.ELOOP: "symlink loop (too many levels of symbolic links)",
        }.get(err.errno or 0, f"cannot be read: {err.strerror}")
        raise URDFError(str(path), reason) from None
    except ValueError as err:  # a NUL byte in the path
        raise URDFError(str(path), f"not a usable path: {err}") from None
    if not path.is_file():
        kind = "a folder" if path.is_dir() else "not a regular file (a device, a pipe...)"
        raise URDFError(str(path), f"is {kind}, not a URDF file")
    if status.st_size > MAX_FILE_BYTES:
        raise URDFError(
            str(path),
            f"is {status.st_size / 2**20:.1f} MiB; pinadapt reads URDFs of at most "
            f"{MAX_FILE_BYTES // 2**20} MiB (MAX_FILE_BYTES)",
        )
    try:
        with path.open("rb") as file:
            return file.read(MAX_FILE_BYTES + 1)
    except OSError as err:
        raise URDFError(str(path), f"cannot be read: {err.strerror}") from None
