"""Read a URDF into a checked description: the one source of truth the model is built from.

Every number is read strictly (ASCII decimal, finite, the right count), every element the
dynamics need is checked, and the result is a :class:`URDFDescription` of links and joints.
What cannot be simulated is refused with a :class:`~pinadapt.errors.URDFError` naming the
file, the element and the reason; what is unusual but simulable (a massless link with
rotational inertia, an undeclared namespace prefix, a joint to an undefined ``world`` link, a
limit without effort) is accepted with a :class:`~pinadapt.errors.URDFWarning` saying what
was assumed. Visual and collision geometry is not read: the dynamics do not use it.
"""

from __future__ import annotations

import math
import os
import re
import sys
import warnings
from dataclasses import dataclass, replace
from pathlib import Path
from types import FrameType

import numpy as np

from ..errors import PhysicalConsistencyWarning, URDFError, URDFWarning
from .files import read_description
from .mimic import Coupling
from .xmltree import Element, XMLRefused, parse_xml

#: URDF joint types pinadapt supports (a fixed-base tree of 1-DOF joints).
SUPPORTED_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed")
#: At most this many links: Pinocchio's build time grows faster than linearly (and its
#: recursive parser overflows the stack on chains of ~100 000 links).
MAX_LINKS = 1000
#: Largest magnitude accepted for a length, angle, mass, inertia, damping or friction: larger
#: numbers overflow the regressors (which multiply up to four of them).
MAX_MAGNITUDE = 1e9

# Inertia tolerance [kg m^2]: eigenvalues and triangle inequalities may miss by this much.
_INERTIA_TOLERANCE = 1e-9
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?", re.ASCII)
_XML_SPACE = " \t\n\r"
_XML_SPACES = re.compile("[ \t\n\r]+")
_INERTIA_NAMES = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


@dataclass(frozen=True)
class Origin:
    """A placement: translation xyz (3,) [m] and roll-pitch-yaw rpy (3,) [rad]."""

    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Inertial:
    """Mass [kg], centre-of-mass frame, and inertia (3, 3) [kg m^2] about the COM in it.

    ``smallest_moment`` [kg m^2] is the smallest principal moment; a negative one is checked
    on the moving body the link belongs to (:mod:`pinadapt.model.building`).
    """

    mass: float
    origin: Origin
    inertia: np.ndarray
    smallest_moment: float
    line: int


@dataclass(frozen=True)
class Link:
    """A URDF link: its name, inertial (None: massless) and the line it starts on."""

    name: str
    inertial: Inertial | None
    line: int


@dataclass(frozen=True)
class Joint:
    """A URDF joint, with the values the dynamics use.

    Attributes:
        axis: unit vector (3,) in the joint frame (``(1, 0, 0)`` for fixed joints).
        lower, upper: position limits [rad or m] (revolute and prismatic; else None).
        effort: torque/force limit [N m or N], ``inf`` when not given.
        velocity: velocity limit [rad/s or m/s], ``inf`` when not given.
        damping: viscous friction [N m s/rad]; friction: Coulomb friction [N m].
        mimic: its ``<mimic>`` as written (follower: this joint), or None.

    """

    name: str
    type: str
    parent: str
    child: str
    origin: Origin
    axis: tuple[float, float, float]
    lower: float | None
    upper: float | None
    effort: float
    velocity: float
    damping: float
    friction: float
    line: int
    mimic: Coupling | None = None


@dataclass(frozen=True)
class URDFDescription:
    """A checked URDF: links and joints in file order, the root link's name, and the
    mimic joints that are modelled as such (each resolved to a leader that follows none).
    """

    path: str
    name: str
    links: tuple[Link, ...]
    joints: tuple[Joint, ...]
    root: str
    warnings: tuple[tuple[str, type[Warning]], ...] = ()
    couplings: tuple[Coupling, ...] = ()

    def give_warnings(self) -> None:
        """Give the warnings about this file (what was unusual, what was assumed)."""
        for message, category in self.warnings:
            warn(message, category)


def read_urdf(
    source: str | Path, data: bytes | str | None = None, warn_now: bool = True
) -> URDFDescription:
    """Read and check a URDF file (or the text ``data``; ``source`` then only names it).

    The warnings are given when ``warn_now``; else kept in the description's ``warnings``
    (for :meth:`URDFDescription.give_warnings` once the model is built).

    Raises:
        URDFError: naming the file and, where there is one, the element at fault.

    """
    path = str(source)
    if data is None:
        data = read_description(Path(source))
    if isinstance(data, str):
        data = data.encode("utf-8")
    try:
        document = parse_xml(data, ("link", MAX_LINKS, "MAX_LINKS"))
    except XMLRefused as err:
        raise URDFError(path, str(err)) from None
    root = document.root
    if root.tag != "robot":
        raise URDFError(path, f"the root element is <{root.tag}>, a URDF needs <robot>")
    reader = _Reader(path)
    if document.undeclared_prefixes:
        listed = ", ".join(f"'{p}:' (line {n})" for p, n in document.undeclared_prefixes.items())
        reader.warn(
            f"undeclared XML namespace prefix {listed}: the prefixed elements and attributes "
            "are extensions of other tools and are ignored"
        )
    _refuse_xacro(path, root)
    links = [reader.link(e) for e in root.findall("link")]
    joints = [reader.joint(e) for e in root.findall("joint")]
    if reader.padded:
        reader.warn(
            f"{len(reader.padded)} number{'s' * (len(reader.padded) > 1)} with spaces around "
            f"{'them' if len(reader.padded) > 1 else 'it'}, read without the spaces: "
            f"{'; '.join(reader.padded[:3])}{'; ...' if len(reader.padded) > 3 else ''} "
            "(Pinocchio's own URDF reader drops such values)"
        )
    links = _implicit_world(reader, links, joints)
    name = root.attrib.get("name", "").strip()
    if not name:
        reader.warn("<robot> has no name: called 'robot'")
    description = URDFDescription(path, name or "robot", tuple(links), tuple(joints), "")
    description = _check_tree(description)
    couplings = _couplings(reader, description.joints)
    description = replace(description, couplings=couplings, warnings=tuple(reader.warnings))
    if warn_now:
        description.give_warnings()
    return description


def _refuse_xacro(path: str, root: Element) -> None:
    stack = [root]
    while stack:
        element = stack.pop()
        if element.tag.startswith("xacro:") or any("${" in v for v in element.attrib.values()):
            raise URDFError(
                path,
                f"is a xacro file (<{element.tag}> at line {element.line}): expand it first "
                "(xacro file.urdf.xacro > file.urdf)",
            )
        stack.extend(element.children)


def _implicit_world(reader: _Reader, links: list[Link], joints: list[Joint]) -> list[Link]:
    """Add the ``world`` link that Drake and Gazebo files use without defining it."""
    if any(link.name == "world" for link in links):
        return links
    uses = [j for j in joints if j.parent == "world"]
    if not uses:
        return links
    reader.warn(
        f"joint {uses[0].name!r} (line {uses[0].line}) has parent link 'world', which is not "
        "defined: assumed to be the fixed world frame (the Drake/Gazebo convention)"
    )
    return [Link("world", None, 0), *links]


class _Reader:
    """Strict readers of URDF elements for one file; warnings name the file."""

    def __init__(self, path: str):
        self.path = path
        self.padded: list[str] = []  # numbers with spaces around them, told in one warning
        self.warnings: list[tuple[str, type[Warning]]] = []

    def warn(self, message: str, category: type[Warning] = URDFWarning) -> None:
        """Keep a warning, given once the whole file is accepted (none before a refusal)."""
        self.warnings.append((f"{self.path}: {message}", category))

    def refuse(self, where: str, problem: str, line: int) -> URDFError:
        return URDFError(self.path, f"{problem} (line {line})", where)

    # -- numbers -------------------------------------------------------------------------

    def numbers(
        self,
        element: Element,
        attr: str,
        count: int,
        where: str,
        bound: float | None = MAX_MAGNITUDE,
    ) -> tuple[float, ...]:
        """``count`` numbers from attribute ``attr`` of ``element``."""
        text = element.attrib[attr]
        stripped = text.strip(_XML_SPACE)
        if count == 1 and stripped != text and stripped:
            self.padded.append(f"{where} <{element.tag} {attr}> {text!r} (line {element.line})")
        words = _XML_SPACES.split(stripped) if stripped else []
        label = f"<{element.tag} {attr}>"
        if len(words) != count:
            raise self.refuse(
                where,
                f"{label} needs {count} number{'s' * (count > 1)}, got {text!r}",
                element.line,
            )
        values = []
        for word in words:
            if not _NUMBER.fullmatch(word):
                raise self.refuse(
                    where, f"{label} {text!r}: {word!r} is not a decimal number", element.line
                )
            value = float(word)
            if not math.isfinite(value):
                raise self.refuse(
                    where, f"{label} {text!r}: {word!r} overflows double precision", element.line
                )
            if bound is not None and abs(value) > bound:
                raise self.refuse(
                    where,
                    f"{label} {text!r}: {word!r} exceeds the largest magnitude "
                    f"pinadapt accepts, {bound:g} (larger values overflow the regressors)",
                    element.line,
                )
            values.append(value)
        return tuple(values)

    def number(
        self, element: Element, attr: str, where: str, bound: float | None = MAX_MAGNITUDE
    ) -> float:
        return self.numbers(element, attr, 1, where, bound)[0]

    def optional_number(
        self,
        element: Element | None,
        attr: str,
        where: str,
        default: float,
        bound: float | None = MAX_MAGNITUDE,
    ) -> float:
        if element is None or attr not in element.attrib:
            return default
        return self.number(element, attr, where, bound)

    def one(self, parent: Element, tag: str, where: str, required: bool = False) -> Element | None:
        found = parent.findall(tag)
        if len(found) > 1:
            raise self.refuse(
                where, f"has {len(found)} <{tag}> elements, at most one is allowed", found[1].line
            )
        if required and not found:
            raise self.refuse(where, f"has no <{tag}> element", parent.line)
        return found[0] if found else None

    def name(self, element: Element, kind: str) -> str:
        name = element.attrib.get("name", "")
        if not name.strip():
            raise URDFError(self.path, f"a <{kind}> has no name (line {element.line})")
        return name

    def origin(self, parent: Element, where: str) -> Origin:
        element = self.one(parent, "origin", where)
        if element is None:
            return Origin()
        xyz = self.numbers(element, "xyz", 3, where) if "xyz" in element.attrib else (0.0,) * 3
        rpy = self.numbers(element, "rpy", 3, where) if "rpy" in element.attrib else (0.0,) * 3
        return Origin(xyz, rpy)  # type: ignore[arg-type]

    # -- links ---------------------------------------------------------------------------

    def link(self, element: Element) -> Link:
        name = self.name(element, "link")
        where = f"link {name!r} <inertial>"
        inertial_element = self.one(element, "inertial", f"link {name!r}")
        if inertial_element is None:
            return Link(name, None, element.line)
        origin = self.origin(inertial_element, where)
        mass_element = self.one(inertial_element, "mass", where, required=True)
        assert mass_element is not None
        if "value" not in mass_element.attrib:
            raise self.refuse(where, "<mass> has no value", mass_element.line)
        mass = self.number(mass_element, "value", where)
        inertia_element = self.one(inertial_element, "inertia", where, required=True)
        assert inertia_element is not None
        missing = [n for n in _INERTIA_NAMES if n not in inertia_element.attrib]
        if missing:
            raise self.refuse(where, f"<inertia> lacks {', '.join(missing)}", inertia_element.line)
        ixx, ixy, ixz, iyy, iyz, izz = (
            self.number(inertia_element, n, where) for n in _INERTIA_NAMES
        )
        inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        line = inertial_element.line
        moments = self.check_inertia(where, mass, inertia, line)
        return Link(name, Inertial(mass, origin, inertia, float(moments[0]), line), element.line)

    def check_inertia(self, where: str, mass: float, inertia: np.ndarray, line: int) -> np.ndarray:
        """The principal moments (3,), after warning about what is odd in them."""
        if mass < 0:
            raise self.refuse(where, f"mass must be positive or zero, got {mass!r} kg", line)
        moments = np.linalg.eigvalsh(inertia)
        tolerance = inertia_tolerance(moments)
        if moments[0] < -tolerance:
            return moments  # judged on the moving body it belongs to
        if mass == 0 and np.any(inertia != 0):
            self.warn(
                f"{where} (line {line}): mass 0 kg with a nonzero inertia "
                f"(principal moments {moments.round(9).tolist()} kg m^2): used as given, a "
                "body with rotational inertia and no mass (its centre of mass has no effect)"
            )
        if moments[0] + moments[1] < moments[2] - tolerance:
            self.warn(
                f"{where} (line {line}): principal moments {moments.round(9).tolist()} kg m^2 "
                "break the triangle inequality (no rigid body has them); used as given",
                PhysicalConsistencyWarning,
            )
        return moments

    # -- joints --------------------------------------------------------------------------

    def joint(self, element: Element) -> Joint:
        name = self.name(element, "joint")
        where = f"joint {name!r}"
        kind = element.attrib.get("type", "")
        if kind in ("floating", "planar"):
            raise self.refuse(
                where,
                f"{kind} joints are not supported: pinadapt handles fixed-base arms of "
                f"{', '.join(SUPPORTED_JOINT_TYPES)} joints",
                element.line,
            )
        if kind not in SUPPORTED_JOINT_TYPES:
            raise self.refuse(
                where,
                f"unsupported joint type {kind!r} (supported: {', '.join(SUPPORTED_JOINT_TYPES)})",
                element.line,
            )
        links = []
        for role in ("parent", "child"):
            link = self.one(element, role, where, required=True)
            assert link is not None
            if not link.attrib.get("link", "").strip():
                raise self.refuse(where, f"<{role}> has no link attribute", link.line)
            links.append(link.attrib["link"])
        origin = self.origin(element, where)
        if kind == "fixed":  # its axis, limits and dynamics mean nothing: not read
            return Joint(
                name,
                kind,
                links[0],
                links[1],
                origin,
                (1.0, 0.0, 0.0),
                None,
                None,
                math.inf,
                math.inf,
                0.0,
                0.0,
                element.line,
            )
        axis = self.axis(element, where)
        limit = self.one(element, "limit", where, required=kind in ("revolute", "prismatic"))
        lower = upper = None
        if kind in ("revolute", "prismatic"):
            assert limit is not None
            lower = self.optional_number(limit, "lower", where, 0.0, bound=None)
            upper = self.optional_number(limit, "upper", where, 0.0, bound=None)
            if lower > upper:
                raise self.refuse(where, f"<limit> lower {lower!r} > upper {upper!r}", limit.line)
        effort, velocity = (
            self.optional_number(limit, attr, where, math.inf, bound=None)
            for attr in ("effort", "velocity")
        )
        for attr, value in (("effort", effort), ("velocity", velocity)):
            if value < 0:
                raise self.refuse(
                    where,
                    f"<limit {attr}> must be >= 0, got {value!r}",
                    limit.line if limit is not None else element.line,
                )
        missing = [a for a in ("effort", "velocity") if limit is not None and a not in limit.attrib]
        if missing:
            assert limit is not None
            self.warn(
                f"{where} <limit> (line {limit.line}) has no {' and no '.join(missing)}: "
                "assumed unlimited"
            )
        dynamics = self.one(element, "dynamics", where)
        damping, friction = (
            self.optional_number(dynamics, attr, where, 0.0) for attr in ("damping", "friction")
        )
        for attr, value in (("damping", damping), ("friction", friction)):
            if value < 0:
                assert dynamics is not None
                raise self.refuse(
                    where, f"<dynamics {attr}> must be >= 0, got {value!r}", dynamics.line
                )
        mimic = self.mimic(element, name, where)
        return Joint(
            name,
            kind,
            links[0],
            links[1],
            origin,
            axis,
            lower,
            upper,
            effort,
            velocity,
            damping,
            friction,
            element.line,
            mimic,
        )

    def mimic(self, element: Element, name: str, where: str) -> Coupling | None:
        mimic = self.one(element, "mimic", where)
        if mimic is None:
            return None
        leader = mimic.attrib.get("joint", "").strip()
        if not leader:
            self.warn(
                f"{where} has a <mimic> without a joint attribute (line {mimic.line}): ignored, "
                f"{name!r} is an independent joint"
            )
            return None
        return Coupling(
            name,
            leader,
            self.optional_number(mimic, "multiplier", where, 1.0),
            self.optional_number(mimic, "offset", where, 0.0),
        )

    def axis(self, element: Element, where: str) -> tuple[float, float, float]:
        axis_element = self.one(element, "axis", where)
        if axis_element is None:
            return (1.0, 0.0, 0.0)  # the URDF default
        if "xyz" not in axis_element.attrib:
            raise self.refuse(where, "<axis> has no xyz attribute", axis_element.line)
        axis = np.array(self.numbers(axis_element, "xyz", 3, where, bound=None))
        largest = np.max(np.abs(axis))
        if largest == 0:
            raise self.refuse(
                where,
                f"<axis xyz> {axis_element.attrib['xyz']!r} is the zero "
                "vector: the joint would move nothing",
                axis_element.line,
            )
        axis = axis / largest
        axis = axis / np.linalg.norm(axis)
        return (float(axis[0]), float(axis[1]), float(axis[2]))


def warn(message: str, category: type[Warning] = URDFWarning) -> None:
    """warnings.warn, pointing at the first caller outside pinadapt."""
    package = str(Path(__file__).resolve().parents[1]) + os.sep  # not pinadapt_x/ beside it
    frame: FrameType | None = sys._getframe(1)
    level = 2
    while frame is not None and frame.f_code.co_filename.startswith(package):
        frame, level = frame.f_back, level + 1
    warnings.warn(message, category, stacklevel=level)


def _couplings(reader: _Reader, joints: tuple[Joint, ...]) -> tuple[Coupling, ...]:
    """The ``<mimic>`` couplings that can be modelled, each follower's chain resolved to a
    leader that follows none (q = a1 (a2 q_l + b2) + b1); the others are warned about and
    their joints left independent.
    """
    by_name = {joint.name: joint for joint in joints}
    usable: dict[str, Coupling] = {}
    for joint in joints:
        mimic = joint.mimic
        if mimic is None:
            continue
        target = by_name.get(mimic.leader)
        if target is None:
            reason = f"joint {mimic.leader!r} is not in the file"
        elif target is joint:
            reason = "it names the joint itself"
        elif "fixed" in (joint.type, target.type):
            reason = f"{'it' if joint.type == 'fixed' else repr(target.name)} is a fixed joint"
        elif "continuous" in (joint.type, target.type):
            reason = "Pinocchio couples revolute and prismatic joints, not continuous ones"
        else:
            usable[joint.name] = mimic
            continue
        reader.warn(
            f"<mimic> of joint {joint.name!r} (line {joint.line}) ignored: {reason}; "
            f"{joint.name!r} is an independent joint"
        )
    resolved = []
    for name, mimic in usable.items():
        a, b, leader, chain = mimic.multiplier, mimic.offset, mimic.leader, [name]
        while leader in usable and leader not in chain:
            chain.append(leader)
            up = usable[leader]
            a, b, leader = a * up.multiplier, a * up.offset + b, up.leader
        if leader in chain:
            reader.warn(
                f"<mimic> of joint {name!r} (line {by_name[name].line}) ignored: the mimic "
                f"joints {' -> '.join(map(repr, chain))} -> {leader!r} form a loop; "
                f"{name!r} is an independent joint"
            )
            continue
        resolved.append(Coupling(name, leader, a, b))
    return tuple(resolved)


def _check_tree(description: URDFDescription) -> URDFDescription:
    """Names unique, one root, every link reached once; returns the description with its root."""
    path = description.path
    links = [link.name for link in description.links]
    _check_unique(path, "link", links)
    _check_unique(path, "joint", [joint.name for joint in description.joints])
    known = set(links)
    parent_of: dict[str, str] = {}
    for joint in description.joints:
        where = f"joint {joint.name!r}"
        for role, link in (("parent", joint.parent), ("child", joint.child)):
            if link not in known:
                raise URDFError(
                    path, f"{role} link {link!r} is not defined (line {joint.line})", where
                )
        if joint.child in parent_of:
            raise URDFError(
                path,
                f"link {joint.child!r} is already the child of joint {parent_of[joint.child]!r} "
                f"(line {joint.line})",
                where,
            )
        parent_of[joint.child] = joint.name
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        raise URDFError(
            path,
            f"a URDF needs exactly one root link, found {len(roots)}: {roots[:5]}"
            + (" (the joints form a loop)" if not roots else ""),
        )
    children: dict[str, list[str]] = {}
    for joint in description.joints:
        children.setdefault(joint.parent, []).append(joint.child)
    reached, stack = {roots[0]}, [roots[0]]
    while stack:
        for child in children.get(stack.pop(), []):
            if child not in reached:
                reached.add(child)
                stack.append(child)
    if len(reached) != len(links):
        unreached = sorted(known - reached)[:5]
        raise URDFError(path, f"links not connected to the root {roots[0]!r}: {unreached}")
    return URDFDescription(path, description.name, description.links, description.joints, roots[0])


def _check_unique(path: str, kind: str, names: list[str]) -> None:
    seen: set[str] = set()
    for name in names:
        if name in seen:
            raise URDFError(path, f"{kind} name {name!r} is used twice")
        seen.add(name)


def inertia_tolerance(moments: np.ndarray) -> float:
    """How far [kg m^2] principal moments (3,) may miss positivity or the triangle inequality."""
    return _INERTIA_TOLERANCE * max(1.0, float(np.max(moments)))
