"""Build the Pinocchio model from a checked :class:`~pinadapt.model.urdf.URDFDescription`.

Pinocchio reads a normalised URDF written from the description (every number as Python's
exact ``repr``, no geometry, no extension), so its conventions (joint order, joint types,
frames, fixed links merged into their moving parent) are kept while the numbers are the ones
that were checked. Its console output is captured at the file-descriptor level (it is C++
output) and the model it builds is compared with the description, body by body and joint by
joint: any difference is refused, naming the element.
"""

from __future__ import annotations

import os
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from xml.sax.saxutils import quoteattr

import numpy as np
import pinocchio as pin

from ..errors import PhysicalConsistencyWarning, URDFError
from .urdf import Joint, Origin, URDFDescription, inertia_tolerance, warn

#: At most this many degrees of freedom: the regressors and full gain matrices grow as nv^2
#: to nv^3 (a 300-DOF chain needs gigabytes for a fraction of a second of simulation).
MAX_DOF = 128

# Indices of xx xy yy xz yz zz in a (3, 3) inertia: Pinocchio's order of dynamic parameters.
_UPPER = (np.array([0, 0, 1, 0, 1, 2]), np.array([0, 1, 1, 2, 2, 2]))
# Relative tolerance of the comparison with what Pinocchio built (rounding of rpy and sums).
_TOLERANCE = 1e-9


def build_model(description: URDFDescription) -> pin.Model:
    """The Pinocchio model of ``description``, checked against it.

    Raises:
        URDFError: no moving joint, more than :data:`MAX_DOF` of them, or a model that
            differs from the description.

    """
    path = description.path
    moving = [j for j in description.joints if j.type != "fixed"]
    if not moving:
        raise URDFError(path, "has no moving joint")
    if len(moving) > MAX_DOF:
        raise URDFError(
            path, f"has {len(moving)} moving joints; pinadapt handles at most {MAX_DOF} (MAX_DOF)"
        )
    xml = to_pinocchio_xml(description)
    error: Exception | None = None
    with captured_output() as output:
        try:
            model = pin.buildModelFromXML(xml)
        except (ValueError, RuntimeError) as err:
            error = err
    if error is not None:
        said = " ".join(output.text.split())[:300]
        raise URDFError(path, f"Pinocchio cannot build a model: {error} {said}".strip())
    _set_limits(model, moving)
    compare(model, description)
    _check_bodies(model, description)
    return model


def _check_bodies(model: pin.Model, description: URDFDescription) -> None:
    """A link whose inertia is not positive semi-definite is refused when the moving body it
    belongs to is not either, and warned about when the body is (or is fixed to the base).
    """
    odd = [
        link
        for link in description.links
        if link.inertial is not None
        and link.inertial.smallest_moment
        < -inertia_tolerance(np.linalg.eigvalsh(link.inertial.inertia))
    ]
    frames = expected_model(description)[2] if odd else {}
    for link in odd:
        inertial = link.inertial
        assert inertial is not None
        where = f"link {link.name!r} <inertial>"
        problem = (
            "inertia is not positive (semi-)definite: smallest principal moment "
            f"{inertial.smallest_moment:.6g} kg m^2 (line {inertial.line})"
        )
        j = model.getJointId(frames[link.name][0])
        moments = np.linalg.eigvalsh(model.inertias[j].inertia)
        if j == 0:
            warn(
                f"{description.path}: {where}: {problem}; the link is fixed to the base, so "
                "it does not enter the dynamics",
                PhysicalConsistencyWarning,
            )
        elif moments[0] < -inertia_tolerance(moments):
            raise URDFError(
                description.path,
                f"{problem}, and so is the body of joint {model.names[j]!r} that carries it",
                where,
            )
        else:
            warn(
                f"{description.path}: {where}: {problem}; the body of joint "
                f"{model.names[j]!r} that carries it is (smallest moment {moments[0]:.6g}), "
                "so it is used as given",
                PhysicalConsistencyWarning,
            )


def to_pinocchio_xml(description: URDFDescription) -> str:
    """A URDF with the description's links and joints only, every number exact."""
    parts = [f"<robot name={quoteattr(description.name)}>"]
    for link in description.links:
        parts.append(f"<link name={quoteattr(link.name)}>")
        inertial = link.inertial
        if inertial is not None:
            i = [float(x) for x in inertial.inertia[np.triu_indices(3)]]  # xx xy xz yy yz zz
            parts.append(
                f'<inertial>{_origin(inertial.origin)}<mass value="{float(inertial.mass)!r}"/>'
                f'<inertia ixx="{i[0]!r}" ixy="{i[1]!r}" ixz="{i[2]!r}" '
                f'iyy="{i[3]!r}" iyz="{i[4]!r}" izz="{i[5]!r}"/></inertial>'
            )
        parts.append("</link>")
    for joint in description.joints:
        parts.append(
            f'<joint name={quoteattr(joint.name)} type="{joint.type}">{_origin(joint.origin)}'
            f"<parent link={quoteattr(joint.parent)}/><child link={quoteattr(joint.child)}/>"
        )
        if joint.type != "fixed":
            x, y, z = joint.axis
            parts.append(f'<axis xyz="{x!r} {y!r} {z!r}"/>')
            lower = 0.0 if joint.lower is None else joint.lower
            upper = 0.0 if joint.upper is None else joint.upper
            # effort and velocity limits are set after the build (they may be infinite)
            parts.append(f'<limit lower="{lower!r}" upper="{upper!r}" effort="0" velocity="0"/>')
            parts.append(f'<dynamics damping="{joint.damping!r}" friction="{joint.friction!r}"/>')
        parts.append("</joint>")
    parts.append("</robot>")
    return "\n".join(parts)


def _origin(origin: Origin) -> str:
    return '<origin xyz="{!r} {!r} {!r}" rpy="{!r} {!r} {!r}"/>'.format(*origin.xyz, *origin.rpy)


class _Output:
    text = ""


@contextmanager
def captured_output() -> Iterator[_Output]:
    """Capture what C++ code writes on file descriptors 1 and 2 (``output.text`` after)."""
    output = _Output()
    sys.stdout.flush()
    sys.stderr.flush()
    with tempfile.TemporaryFile() as sink:
        saved = [os.dup(1), os.dup(2)]
        os.dup2(sink.fileno(), 1)
        os.dup2(sink.fileno(), 2)
        try:
            yield output
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
            sink.seek(0)
            output.text = sink.read().decode("utf-8", errors="replace")


def _set_limits(model: pin.Model, moving: list[Joint]) -> None:
    """Effort and velocity limits from the description (infinite when not given)."""
    effort, velocity = model.effortLimit.copy(), model.velocityLimit.copy()
    for joint in moving:
        index = model.idx_vs[model.getJointId(joint.name)]
        effort[index], velocity[index] = joint.effort, joint.velocity
    model.effortLimit, model.velocityLimit = effort, velocity
    if hasattr(model, "lowerEffortLimit"):  # Pinocchio 4: signed lower and upper limits
        model.upperEffortLimit, model.lowerEffortLimit = effort, -effort
        model.upperVelocityLimit, model.lowerVelocityLimit = velocity, -velocity


def _placement(origin: Origin) -> pin.SE3:
    return pin.SE3(pin.rpy.rpyToMatrix(*origin.rpy), np.array(origin.xyz))


def expected_model(
    description: URDFDescription,
) -> tuple[dict[str, pin.SE3], dict[str, np.ndarray], dict[str, tuple[str, pin.SE3]]]:
    """What the description means in Pinocchio's terms.

    Returns:
        joint placements (moving joint name -> placement in its parent joint's frame),
        body dynamic parameters (moving joint name, or ``"universe"`` -> (10,) in its
        frame, Pinocchio's order), and
        link frames (link name -> (supporting joint name, placement in that joint's frame)).

    """
    children: dict[str, list[Joint]] = {}
    for joint in description.joints:
        children.setdefault(joint.parent, []).append(joint)
    own = link_parameters(description)
    placements: dict[str, pin.SE3] = {}
    inertias: dict[str, pin.Inertia] = {}
    frames: dict[str, tuple[str, pin.SE3]] = {}
    inertias["universe"] = np.zeros(10)
    stack = [(description.root, "universe", pin.SE3.Identity())]
    while stack:
        name, support, placement = stack.pop()
        frames[name] = (support, placement)
        if name in own:
            inertias[support] = inertias[support] + _moved(own[name], placement)
        for joint in children.get(name, []):
            here = placement * _placement(joint.origin)
            if joint.type == "fixed":
                stack.append((joint.child, support, here))
            else:
                placements[joint.name] = here
                inertias.setdefault(joint.name, np.zeros(10))
                stack.append((joint.child, joint.name, pin.SE3.Identity()))
    return placements, inertias, frames


def link_parameters(description: URDFDescription) -> dict[str, np.ndarray]:
    """Each link's dynamic parameters (10,) in its own frame, Pinocchio's order, from its
    ``<inertial>``; links without one are left out.
    """
    found = {}
    for link in description.links:
        inertial = link.inertial
        if inertial is None:
            continue
        rotation = pin.rpy.rpyToMatrix(*inertial.origin.rpy)
        found[link.name] = _parameters(
            inertial.mass, np.array(inertial.origin.xyz), rotation @ inertial.inertia @ rotation.T
        )
    return found


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _parameters(mass: float, com: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    """Dynamic parameters (10,) [m, m c, I about the origin: xx xy yy xz yz zz] of a body of
    mass [kg], COM (3,) [m] and inertia about the COM (3, 3) [kg m^2]; linear, so they add
    (pin.Inertia's sum divides by the mass, which may be zero).
    """
    about_origin = inertia - mass * _skew(com) @ _skew(com)
    return np.concatenate(([mass], mass * com, about_origin[_UPPER]))


def _moved(parameters: np.ndarray, placement: pin.SE3) -> np.ndarray:
    """Dynamic parameters (10,) of a body expressed in a frame, moved by ``placement``."""
    m, R, p = parameters[0], placement.rotation, placement.translation
    h = R @ parameters[1:4]
    xx, xy, yy, xz, yz, zz = parameters[4:]
    inertia = R @ np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]) @ R.T
    inertia = inertia - m * _skew(p) @ _skew(p) - _skew(p) @ _skew(h) - _skew(h) @ _skew(p)
    return np.concatenate(([m], h + m * p, inertia[_UPPER]))


def compare(model: pin.Model, description: URDFDescription) -> None:
    """Refuse any difference between ``model`` and what ``description`` says."""
    path = description.path
    placements, inertias, frames = expected_model(description)
    joints = {joint.name: joint for joint in description.joints}
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))

    def differ(what: str, built, meant, where: str) -> URDFError:
        return URDFError(
            path,
            f"Pinocchio built {what} {np.round(built, 12).tolist()}, the "
            f"file says {np.round(meant, 12).tolist()}",
            where,
        )

    if sorted(model.names[1:]) != sorted(placements):
        raise URDFError(
            path,
            f"Pinocchio built joints {list(model.names[1:])}, the file has "
            f"moving joints {sorted(placements)}",
        )
    for j in range(model.njoints):
        name = model.names[j]
        body = "universe" if j == 0 else name
        built, meant = model.inertias[j].toDynamicParameters(), inertias[body]
        if not _close(built, meant):
            where = f"the links carried by joint {name!r}"
            raise differ("inertial parameters (m, mc, I)", built, meant, where)
        if j == 0:
            continue
        joint, where = joints[name], f"joint {name!r}"
        if not _close_placement(model.jointPlacements[j], placements[name]):
            raise differ(
                "placement",
                model.jointPlacements[j].homogeneous,
                placements[name].homogeneous,
                where,
            )
        subspace = np.asarray(data.joints[j].S).ravel()
        axis = np.array(joint.axis)
        zero = np.zeros(3)
        meant = np.concatenate((axis, zero) if joint.type == "prismatic" else (zero, axis))
        if not _close(subspace, meant) or (model.nqs[j] == 2) != (joint.type == "continuous"):
            raise differ(f"a {model.joints[j].shortname()} joint of motion", subspace, meant, where)
        v = model.idx_vs[j]
        values = [model.damping[v], model.friction[v], model.effortLimit[v], model.velocityLimit[v]]
        meant_values = [joint.damping, joint.friction, joint.effort, joint.velocity]
        if joint.lower is not None:
            q = model.idx_qs[j]
            values += [model.lowerPositionLimit[q], model.upperPositionLimit[q]]
            meant_values += [joint.lower, float(joint.upper or 0.0)]
        if not _close(values, meant_values):
            raise differ(
                "damping, friction, effort, velocity (and position) limits",
                values,
                meant_values,
                where,
            )
    for frame in model.frames:
        if frame.type != pin.FrameType.BODY:
            continue
        support, placement = frames[frame.name]
        if model.names[frame.parentJoint] != support or not _close_placement(
            frame.placement, placement
        ):
            raise URDFError(
                path,
                f"Pinocchio placed it on joint "
                f"{model.names[frame.parentJoint]!r} differently from the file",
                f"link {frame.name!r}",
            )


def _close(built, meant) -> bool:
    built, meant = np.asarray(built, dtype=float), np.asarray(meant, dtype=float)
    finite = np.isfinite(meant)
    if not np.array_equal(built[~finite], meant[~finite]):
        return False
    scale = 1.0 + np.max(np.abs(meant[finite]), initial=0.0)
    return bool(np.all(np.abs(built[finite] - meant[finite]) <= _TOLERANCE * scale))


def _close_placement(built: pin.SE3, meant: pin.SE3) -> bool:
    return _close(built.rotation, meant.rotation) and _close(built.translation, meant.translation)
