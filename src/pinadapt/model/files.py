"""Where a robot's files are: a URDF path, ``"two_link"``, or an example-robot-data name."""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from ..errors import UnknownRobotError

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


def locate(source: str | Path) -> RobotFiles:
    """Resolve ``source``: an existing path, ``"two_link"``, or an example-robot-data name.

    Raises:
        UnknownRobotError: a name that is none of these, or a floating-base robot's name.

    """
    text = str(source)
    if text == TWO_LINK:
        return RobotFiles(TWO_LINK, two_link_urdf(), package_dirs=(str(two_link_urdf().parent),))
    path = Path(text)
    if path.suffix.lower() == ".urdf" or path.exists() or "/" in text:
        return RobotFiles(path.stem, path, package_dirs=_package_dirs_for(path))
    loaders = _example_robot_data_loaders()
    loader = loaders.get(text)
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
    folder = path.resolve().parent
    return tuple(str(p) for p in (folder, folder.parent, folder.parent.parent))
