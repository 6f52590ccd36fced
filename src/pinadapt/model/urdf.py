"""Read and check a URDF before Pinocchio sees it.

yourdfpy parses the description; the checks below reject what would make Pinocchio fail
obscurely or build a model whose dynamics are meaningless: malformed XML, joints that name
missing links, a link with two parents, floating or planar joints, negative or missing masses
and inertias that are not positive semi-definite. Principal moments that break the triangle
inequality (common in published URDFs) only warn.
"""

from __future__ import annotations

import io
import logging
import math
import warnings
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import PhysicalConsistencyWarning, URDFError

#: URDF joint types pinadapt supports (a fixed-base tree of 1-DOF joints).
SUPPORTED_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed")

# Inertia tolerance [kg m^2]: eigenvalues and triangle inequalities may miss by this much.
_INERTIA_TOLERANCE = 1e-9


@dataclass(frozen=True)
class CheckedURDF:
    """A URDF that passed every check.

    Attributes:
        xml: the URDF text, as given.
        path: the file it came from, or ``"<string>"``.
        urdf: the yourdfpy model (no scene graph, no meshes loaded).

    """

    xml: str
    path: str
    urdf: object


def read_urdf(source: str | Path, xml: str | None = None) -> CheckedURDF:
    """Read a URDF file (or the text ``xml``, then ``source`` only names it) and check it.

    Raises:
        URDFError: naming the file and, where there is one, the element at fault.

    """
    path = str(source)
    if xml is None:
        file = Path(source)
        if not file.is_file():
            raise URDFError(path, "file not found" if not file.exists() else "not a file")
        try:
            xml = file.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as err:
            raise URDFError(path, f"cannot be read: {err}") from err
    try:
        root = ElementTree.fromstring(xml)
    except ElementTree.ParseError as err:
        raise URDFError(path, f"malformed XML: {err}") from err
    if root.tag != "robot":
        raise URDFError(path, f"the root element is <{root.tag}>, a URDF needs <robot>")

    urdf = _parse_with_yourdfpy(path, xml)
    _check_tree(path, urdf.robot)
    for link in urdf.robot.links:
        _check_inertial(path, link)
    return CheckedURDF(xml=xml, path=path, urdf=urdf)


def _parse_with_yourdfpy(path: str, xml: str):
    import yourdfpy

    logger = logging.getLogger("yourdfpy")
    level = logger.level
    logger.setLevel(logging.CRITICAL)  # its parse errors are re-raised below, not logged
    try:
        urdf = yourdfpy.URDF.load(
            io.BytesIO(xml.encode("utf-8")), build_scene_graph=False, load_meshes=False
        )
    except (ValueError, TypeError, AttributeError, KeyError) as err:
        raise URDFError(path, f"yourdfpy cannot parse it: {err}") from err
    finally:
        logger.setLevel(level)
    if not urdf.validate():
        problems = "; ".join(str(e) for e in urdf.errors)
        raise URDFError(path, f"invalid URDF: {problems}")
    return urdf


def _check_tree(path: str, robot) -> None:
    links = [link.name for link in robot.links]
    _check_unique(path, "link", links)
    _check_unique(path, "joint", [joint.name for joint in robot.joints])
    known = set(links)
    parent_of: dict[str, str] = {}
    for joint in robot.joints:
        where = f"joint {joint.name!r}"
        if joint.type in ("floating", "planar"):
            raise URDFError(
                path,
                f"{joint.type} joints are not supported: pinadapt handles fixed-base arms "
                f"of {', '.join(SUPPORTED_JOINT_TYPES)} joints",
                where,
            )
        if joint.type not in SUPPORTED_JOINT_TYPES:
            raise URDFError(path, f"unsupported joint type {joint.type!r}", where)
        for role, link in (("parent", joint.parent), ("child", joint.child)):
            if link not in known:
                raise URDFError(path, f"{role} link {link!r} is not defined", where)
        if joint.child in parent_of:
            raise URDFError(
                path,
                f"link {joint.child!r} is already the child of joint {parent_of[joint.child]!r}",
                where,
            )
        parent_of[joint.child] = joint.name
        if joint.type != "fixed" and joint.axis is not None and not np.linalg.norm(joint.axis) > 0:
            raise URDFError(path, "axis is the zero vector", where)
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        raise URDFError(
            path, f"a URDF needs exactly one root link, found {len(roots)}: {roots[:5]}"
        )
    children: dict[str, list[str]] = {}
    for joint in robot.joints:
        children.setdefault(joint.parent, []).append(joint.child)
    reached, stack = set(), [roots[0]]
    while stack:
        name = stack.pop()
        reached.add(name)
        stack.extend(c for c in children.get(name, []) if c not in reached)
    if len(reached) != len(links):
        unreached = sorted(known - reached)[:5]
        raise URDFError(path, f"links not connected to the root {roots[0]!r}: {unreached}")


def _check_unique(path: str, kind: str, names: list[str]) -> None:
    seen: set[str] = set()
    for name in names:
        if name in seen:
            raise URDFError(path, f"{kind} name {name!r} is used twice")
        seen.add(name)


def _check_inertial(path: str, link) -> None:
    inertial = link.inertial
    if inertial is None:
        return
    where = f"link {link.name!r} <inertial>"
    mass = inertial.mass
    if mass is None or not math.isfinite(mass):
        raise URDFError(path, f"mass must be a finite number, got {mass!r}", where)
    inertia = np.zeros((3, 3)) if inertial.inertia is None else np.asarray(inertial.inertia)
    if not np.all(np.isfinite(inertia)):
        raise URDFError(path, "inertia has non-finite entries", where)
    if mass < 0 or (mass == 0 and np.any(inertia != 0)):
        raise URDFError(
            path,
            f"mass must be positive, got {mass!r} kg (a massless frame needs mass 0 "
            "and a zero inertia)",
            where,
        )
    moments = np.linalg.eigvalsh(inertia)
    tolerance = _INERTIA_TOLERANCE * max(1.0, float(moments[-1]))
    if moments[0] < -tolerance:
        raise URDFError(
            path,
            "inertia is not positive (semi-)definite: smallest principal moment "
            f"{moments[0]:.6g} kg m^2",
            where,
        )
    if moments[0] + moments[1] < moments[2] - tolerance:
        warnings.warn(
            f"{path}: {where}: principal moments {moments.round(9).tolist()} kg m^2 break the "
            "triangle inequality (no rigid body has them); the model is used as given",
            PhysicalConsistencyWarning,
            stacklevel=3,
        )
