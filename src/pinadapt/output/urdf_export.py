"""The robot's URDF with identified inertials and friction, written with yourdfpy.

The source URDF is read by yourdfpy and written back by its writer; what that writer
leaves out (``<mimic>``, ``<transmission>``, ``<gazebo>``, ...) is copied from the source.
Each identified link's ``<inertial>`` is replaced
(mass, centre of mass as the origin, inertia about it in the link's axes), each joint's
``<dynamics damping friction>`` is set, and mesh paths are made absolute where they
resolve (``package://`` through the robot's package folders, relative paths through the
source's folder), so that the file still finds its meshes from its new folder.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ..atomic import atomic_file
from ..errors import InputError


def resolved_mesh(name: str, source: Path, package_dirs: Sequence[str]) -> str:
    """``name`` (a mesh's filename in ``source``) as an absolute path when the file is found,
    else unchanged.
    """
    if name.startswith("package://"):
        relative = name[len("package://") :]
        for folder in package_dirs:
            candidate = Path(folder) / relative
            if candidate.is_file():
                return str(candidate.resolve())
        return name
    if name.startswith("file://"):
        name = name[len("file://") :]
    path = Path(name)
    if not path.is_absolute():
        path = source.parent / path
    return str(path.resolve()) if path.is_file() else name


def write_urdf(
    source: Path,
    path: Path,
    inertials: Mapping[str, np.ndarray],
    dynamics: Mapping[str, tuple[float, float]],
    massless: Sequence[str] = (),
    package_dirs: Sequence[str] = (),
) -> Path:
    """Write ``source`` to ``path`` with new inertials and joint friction, whole or not at all.

    Args:
        source: the URDF read.
        path: the URDF written.
        inertials: link name -> (10,) mass [kg], centre of mass (3,) [m] and inertia about it
            (Ixx, Ixy, Iyy, Ixz, Iyz, Izz) [kg m^2], in the link's frame.
        dynamics: joint name -> (damping [N m s/rad], friction [N m]).
        massless: links whose ``<inertial>`` is removed (their mass was given to another).
        package_dirs: folders where ``package://`` paths are looked up.

    """
    import yourdfpy  # here, not at import: it loads trimesh (0.7 s)

    try:
        urdf = yourdfpy.URDF.load(
            str(source),
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        )
    except Exception as err:  # yourdfpy raises many kinds; all mean "cannot read"
        raise InputError(f"{source}: yourdfpy cannot read it to write the URDF: {err}") from err
    links = {link.name: link for link in urdf.robot.links}
    joints = {joint.name: joint for joint in urdf.robot.joints}
    unknown = sorted((set(inertials) | set(massless)) - set(links)) + sorted(
        set(dynamics) - set(joints)
    )
    if unknown:
        raise InputError(f"{source}: no links or joints {unknown}")
    for name, values in inertials.items():
        origin = np.eye(4)
        origin[:3, 3] = values[1:4]
        xx, xy, yy, xz, yz, zz = (float(v) for v in values[4:])
        inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        links[name].inertial = yourdfpy.Inertial(
            origin=origin, mass=float(values[0]), inertia=inertia
        )
    for name in massless:
        links[name].inertial = None
    for name, (damping, friction) in dynamics.items():
        joints[name].dynamics = yourdfpy.Dynamics(damping=float(damping), friction=float(friction))
    for link in urdf.robot.links:
        for element in (*link.visuals, *link.collisions):
            mesh = element.geometry.mesh if element.geometry is not None else None
            if mesh is not None and mesh.filename:
                mesh.filename = resolved_mesh(mesh.filename, Path(source), package_dirs)
    tree = urdf.write_xml()
    _restore_dropped(tree.getroot(), Path(source))
    from lxml import etree  # yourdfpy's XML library

    text = etree.tostring(tree, xml_declaration=True, encoding="UTF-8", pretty_print=True)
    with atomic_file(path) as file:
        file.write(text)
    return path


#: What yourdfpy (0.0.60) writes of each element; anything else in the source is copied.
_WRITTEN = {
    "robot": {"link", "joint", "material"},
    "link": {"inertial", "visual", "collision"},
    "joint": {"parent", "child", "origin", "axis", "limit", "dynamics"},
}


def _restore_dropped(written, source: Path) -> None:
    """Copy into ``written`` (the lxml root yourdfpy wrote) what its writer leaves out of
    the source: a joint's ``<mimic>``, ``<calibration>`` and ``<safety_controller>``, and
    any other element of the robot, a link or a joint (``<transmission>``, ``<gazebo>``).
    """
    import copy

    from lxml import etree

    original = etree.parse(str(source), etree.XMLParser(remove_blank_text=True)).getroot()
    for child in original:
        if isinstance(child.tag, str) and child.tag not in _WRITTEN["robot"]:
            written.append(copy.deepcopy(child))
    for kind in ("link", "joint"):
        targets = {element.get("name"): element for element in written.findall(kind)}
        for element in original.findall(kind):
            target = targets.get(element.get("name"))
            if target is None:
                continue
            for child in element:
                if isinstance(child.tag, str) and child.tag not in _WRITTEN[kind]:
                    target.append(copy.deepcopy(child))


def package_folders(urdf: Path, extra: Sequence[str] = ()) -> list[str]:
    """Where ``package://`` paths of ``urdf`` may resolve: ``extra``, then the URDF's folder
    and its parents, and ROS_PACKAGE_PATH.
    """
    folders = list(extra) + [str(p) for p in Path(os.path.abspath(urdf)).parents]
    folders += [p for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    return folders
