"""MeshCat views of a robot: a live viewer, a replay of a Result, a standalone HTML page.

meshcat (the ``viz`` extra) and ``pinocchio.visualize`` are imported when a function here
is called, never with pinadapt. No browser is opened unless ``open=True``.
"""

from __future__ import annotations

import contextlib
import io
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..atomic import write_text
from ..errors import InputError, MissingExtraError

if TYPE_CHECKING:
    from ..model.robot import Robot
    from ..sim.result import Result

#: Root node names of the robot and of its desired-motion ghost in the MeshCat scene.
ROBOT_NODE, GHOST_NODE = "robot", "desired"
#: RGBA of the ghost (the desired motion q_des): light blue, mostly transparent.
GHOST_COLOR = (0.25, 0.6, 1.0, 0.35)


def _meshcat() -> tuple[Any, Any]:
    """(meshcat module, pinocchio's MeshcatVisualizer class), or MissingExtraError."""
    try:
        import meshcat
        import meshcat.animation  # noqa: F401
        from pinocchio.visualize import MeshcatVisualizer
    except ImportError as err:
        raise MissingExtraError("meshcat", "viz") from err
    return meshcat, MeshcatVisualizer


def visual_model(robot: Robot) -> pin.GeometryModel:
    """The robot's URDF ``<visual>`` geometry (meshes found through ``package_dirs``); when
    the URDF has none, or its meshes cannot be loaded, the stick figure of
    :func:`skeleton_model`.
    """
    try:
        geom = pin.buildGeomFromUrdf(
            robot.model,
            str(robot.files.urdf),
            pin.GeometryType.VISUAL,
            package_dirs=list(robot.files.package_dirs),
        )
    except (ValueError, RuntimeError) as err:
        warnings.warn(f"{robot.name}: no URDF visuals ({err}); drawing links", stacklevel=2)
        geom = pin.GeometryModel()
    return geom if geom.ngeoms > 0 else skeleton_model(robot.model)


def skeleton_model(model: pin.Model, radius: float | None = None) -> pin.GeometryModel:
    """A stick figure: a cylinder from each joint to each child joint (a last link: to its
    farthest frame or its centre of mass) and a sphere at each joint. ``radius`` [m]
    defaults to 8 % of the mean segment length, within [0.01, 0.05] m.
    """
    segments = []  # (parent joint, end point in its frame (3,))
    for j in range(model.njoints):
        ends = [model.jointPlacements[c].translation for c in range(1, model.njoints)]
        ends = [p for c, p in enumerate(ends, 1) if model.parents[c] == j]
        if not ends and j > 0:  # a last link: to its farthest frame or its centre of mass
            points = [f.placement.translation for f in model.frames if f.parentJoint == j]
            ends = [max([*points, model.inertias[j].lever], key=np.linalg.norm)]
        segments += [(j, np.array(p)) for p in ends if np.linalg.norm(p) > 1e-6]
    lengths = [float(np.linalg.norm(p)) for _, p in segments] or [0.3]
    r = radius if radius is not None else float(np.clip(0.08 * np.mean(lengths), 0.01, 0.05))
    coal = _coal()
    parts = []  # (name, joint, placement, shape)
    for k, (j, p) in enumerate(segments):
        length = float(np.linalg.norm(p))
        rotation = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), p / length)
        placement = pin.SE3(rotation.toRotationMatrix(), p / 2)
        parts.append((f"segment_{k}", j, placement, coal.Cylinder(r, length)))
    for j in range(1, model.njoints):
        parts.append((f"joint_{j}", j, pin.SE3.Identity(), coal.Sphere(1.5 * r)))
    geom = pin.GeometryModel()
    for part in parts:
        obj = pin.GeometryObject(*part)
        obj.meshColor = np.array([0.85, 0.55, 0.2, 1.0])  # orange
        geom.addGeometryObject(obj)
    return geom


def _coal():
    """The collision-geometry module pinocchio is built with (coal, or hpp-fcl before)."""
    return pin.coal if hasattr(pin, "coal") else pin.hppfcl


def _ghost_model(geom: pin.GeometryModel) -> pin.GeometryModel:
    """A copy whose meshes are drawn from their triangles, so a transparent colour applies
    (MeshCat keeps a Collada file's own material).
    """
    ghost = geom.copy()
    for obj in ghost.geometryObjects:
        if isinstance(obj.geometry, _coal().BVHModelBase):
            obj.meshPath = ""
            obj.meshScale = np.ones(3)  # the triangles are already scaled
        obj.overrideMaterial = True
    return ghost


def _visualizer(robot: Robot, viewer, geom: pin.GeometryModel, root: str, color=None):
    meshcat, MeshcatVisualizer = _meshcat()
    if isinstance(viewer, MeshcatVisualizer):
        viewer = viewer.viewer
    if viewer is None:
        viewer = meshcat.Visualizer()
    elif not isinstance(viewer, meshcat.Visualizer):
        raise InputError(f"viewer must be a meshcat.Visualizer or None, not {type(viewer)}")
    viz = MeshcatVisualizer(robot.model, None, geom)
    viz.initViewer(viewer=viewer)
    viz.loadViewerModel(rootNodeName=root, visual_color=color)
    return viz


#: The camera's vertical field of view [deg] (MeshCat's default perspective camera).
CAMERA_FOV = 75.0
#: Camera elevation [deg]: above CAMERA_FOV / 2, so the floor's horizon stays out of view.
CAMERA_ELEVATION = 45.0
#: Direction from the robot to the camera: a three-quarter view from above.
VIEW_DIRECTION = np.array(
    [
        np.cos(np.radians(CAMERA_ELEVATION)) * np.sqrt(0.5),
        np.cos(np.radians(CAMERA_ELEVATION)) * np.sqrt(0.5),
        np.sin(np.radians(CAMERA_ELEVATION)),
    ]
)
#: Side [m] of MeshCat's floor grid (``THREE.GridHelper(20, 40)``).
GRID_SIZE = 20.0
#: Nodes that MeshCat draws in world coordinates: ours, its floor grid and its axes.
SCENE_NODES = ("/meshcat", "/Grid", "/Axes")


def camera_placement(robot: Robot, configurations: np.ndarray) -> dict[str, Any]:
    """Where the camera looks from and at, and where the floor goes, for a scene that holds
    every joint and frame origin of ``configurations`` (n, nq).

    The camera looks at the centre of the points' bounding box from a three-quarter view
    above (:data:`VIEW_DIRECTION`; a planar motion is seen more from its normal), far
    enough that the bounding sphere (plus a margin for the links' thickness) fits the field
    of view; the floor is at the height of the robot's base (its lowest frame fixed to the
    world), under the target, 3 radii wide: wholly in front of the camera, so that
    renderers that drop lines crossing the camera plane (software WebGL) draw all of it.

    Returns:
        {"target": (3,), "position": (3,), "floor": (3,)} in world coordinates [m] and
        "floor_size", the side of the floor [m].

    """
    model = robot.model
    data = model.createData()
    seen = []
    for q in configurations:
        pin.framesForwardKinematics(model, data, q)
        seen += [m.translation for m in (*data.oMi, *data.oMf)]
    points = np.array(seen)
    low, high = points.min(axis=0), points.max(axis=0)
    target = (low + high) / 2
    radius = 1.1 * max(float(np.linalg.norm(high - low)) / 2, 0.1) + 0.05
    direction = VIEW_DIRECTION.copy()
    _, spread, axes = np.linalg.svd(points - points.mean(axis=0))
    if spread[-1] < 0.05 * spread[0]:  # all in one plane: look more along its normal
        normal = axes[-1] if axes[-1] @ direction > 0 else -axes[-1]
        direction = direction + 1.5 * normal
    distance = radius / np.sin(np.radians(CAMERA_FOV / 2))
    base = [f.placement.translation[2] for f in model.frames if f.parentJoint == 0]
    floor = np.array([target[0], target[1], min(base) if base else 0.0])
    position = target + distance * direction / np.linalg.norm(direction)
    return {"target": target, "position": position, "floor": floor, "floor_size": 3 * radius}


def _frame_camera(viewer, robot: Robot, configurations: np.ndarray) -> None:
    """Aim MeshCat's camera as :func:`camera_placement` says and put the floor at the base.

    MeshCat's orbit controls always look at the world origin, so the scene is moved
    instead: our nodes and the axes by -target, the grid to the floor - target; the camera
    (``/Cameras/default/rotated/<object>``, whose parent is rotated: its (x, y, z) is the
    world's (x, z, -y)) is placed at position - target.
    """
    placement = camera_placement(robot, configurations)
    target = placement["target"]
    origins = (np.zeros(3), placement["floor"], np.zeros(3))
    for node, origin in zip(SCENE_NODES, origins, strict=True):
        transform = pin.SE3(np.eye(3), origin - target).homogeneous
        if node == "/Grid":  # MeshCat's 20 m grid, scaled to the floor's size
            transform[:3, :3] *= placement["floor_size"] / GRID_SIZE
        viewer[node].set_transform(transform)
    x, y, z = placement["position"] - target
    viewer["/Cameras/default/rotated/<object>"].set_property("position", [x, z, -y])


def show(robot: Robot, q=None, viewer=None, open: bool = False):
    """Draw ``robot`` at ``q`` (nq,) (default ``robot.q0``) in MeshCat.

    Args:
        viewer: a ``meshcat.Visualizer`` (or a visualizer returned here); None starts a new
            local MeshCat server (see :func:`close`).
        open: open the viewer's page in a web browser.

    Returns:
        the ``pinocchio.visualize.MeshcatVisualizer``; its ``.viewer`` is the meshcat one.

    """
    q = robot.q0 if q is None else robot.configuration(q)
    viz = _visualizer(robot, viewer, visual_model(robot), ROBOT_NODE)
    _frame_camera(viz.viewer, robot, q[None])
    viz.display(q)
    if open:
        viz.viewer.open()
    return viz


def replay(robot: Robot, result: Result, viewer=None, fps: float = 30.0, ghost: bool = True):
    """Play ``result`` as a MeshCat animation (q, and q_des as a transparent ghost).

    Args:
        result: a closed-loop run of ``robot``: ``t`` (N,) [s], ``q`` and ``q_des`` (N, nq).
        viewer: as in :func:`show`.
        fps: frames per second [1/s]; the run is sampled at the nearest times.
        ghost: also draw the desired motion under the node ``"desired"``.

    Returns:
        the MeshcatVisualizer of the robot (node ``"robot"``).

    """
    meshcat, _ = _meshcat()
    t, q, q_des = _frames(robot, result, fps)
    geom = visual_model(robot)
    viz = _visualizer(robot, viewer, geom, ROBOT_NODE)
    shown = [(viz, q)]
    if ghost:
        ghost_viz = _visualizer(robot, viz.viewer, _ghost_model(geom), GHOST_NODE, GHOST_COLOR)
        shown.append((ghost_viz, q_des))
    _frame_camera(viz.viewer, robot, np.vstack([q, q_des])[:: max(1, len(t) // 20)])
    animation = meshcat.animation.Animation(default_framerate=fps)
    for v, path in shown:
        v.display(path[0])
        live = v.viewer
        for i, q_i in enumerate(path):
            with animation.at_frame(live, i) as frame:
                v.viewer = frame  # display() then records transforms into the frame
                v.display(q_i)
        v.viewer = live
    viz.viewer.set_animation(animation, play=True, repetitions=10**6)
    return viz


def _frames(robot: Robot, result: Result, fps: float) -> tuple[np.ndarray, ...]:
    """Times (n,) [s] and configurations q, q_des (n, nq) of ``result`` at ``fps``."""
    if not (np.isfinite(fps) and fps > 0):
        raise InputError(f"fps must be a positive number, got {fps!r}")
    t = np.asarray(result.t, dtype=float)
    q, q_des = np.asarray(result.q, dtype=float), np.asarray(result.q_des, dtype=float)
    if t.ndim != 1 or len(t) == 0 or q.shape != (len(t), robot.nq) or q_des.shape != q.shape:
        raise InputError(
            f"result does not fit {robot.name}: t {t.shape}, q {q.shape}, q_des "
            f"{q_des.shape}; expected (N,), (N, {robot.nq}), (N, {robot.nq})"
        )
    times = t[0] + np.arange(0.0, t[-1] - t[0] + 0.5 / fps, 1.0 / fps)
    index = np.rint(np.interp(times, t, np.arange(len(t)))).astype(int)
    return times, q[index], q_des[index]


def export_html(
    robot: Robot, result: Result, path: str | Path, fps: float = 30.0, ghost: bool = True
) -> Path:
    """Write ``result`` as a standalone HTML page that plays the run (no server needed).

    Args:
        path: the .html file to write (folders are created).
        fps, ghost: as in :func:`replay`.

    Returns:
        the path written.

    """
    meshcat, _ = _meshcat()
    path = Path(path)
    _frames(robot, result, fps)  # bad arguments fail before a server starts
    with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its server's URL
        viewer = meshcat.Visualizer()
    try:
        replay(robot, result, viewer, fps=fps, ghost=ghost)
        html = viewer.static_html()
    finally:
        close(viewer)
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_text(path, html)


def close(viewer) -> None:
    """Stop the MeshCat server that ``viewer`` (meshcat or pinocchio visualizer) started."""
    _, MeshcatVisualizer = _meshcat()
    window = (viewer.viewer if isinstance(viewer, MeshcatVisualizer) else viewer).window
    proc = getattr(window, "server_proc", None)
    if proc is not None and proc.poll() is None:
        proc.kill()
        proc.wait()
    window.zmq_socket.close(linger=0)
