"""MeshCat views of a robot: a live viewer, a replay of runs, a standalone HTML page.

meshcat (the ``viz`` extra) and ``pinocchio.visualize`` are imported when a function here
is called, never with pinadapt (:func:`require_viz` checks that they import). No browser
is opened unless ``open=True``.

A replay (:func:`replay`, :func:`export_html`) draws one robot per law, all at the same
place, under ``/meshcat/robot/<law>``; one is visible at a time (the page's overlay has a
button per law, keys 1-9; MeshCat's control panel can show several). The desired motion
q_des is a transparent blue ghost under ``/meshcat/desired``, drawn only when the tracking
error can be seen (:data:`GHOST_THRESHOLD`). Meshes are sent as triangles (float32
vertices, 16-bit indices), merged on a grid (:func:`cluster_mesh`) when a page would hold
more than :data:`TRIANGLE_BUDGET` triangles, and animated by float32 keyframes.
"""

from __future__ import annotations

import contextlib
import html
import io
import json
import re
import uuid
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..atomic import write_text
from ..errors import InputError, MissingExtraError

if TYPE_CHECKING:
    from ..model.robot import Robot
    from ..sim.result import Result

#: Root node names of the robots and of the desired-motion ghost in the MeshCat scene.
ROBOT_NODE, GHOST_NODE = "robot", "desired"
#: RGBA of the ghost (the desired motion q_des): light blue, mostly transparent.
GHOST_COLOR = (0.25, 0.6, 1.0, 0.35)
#: RGBA of robot parts that have no colour of their own (pinocchio's default grey,
#: :data:`DEFAULT_COLOR`, e.g. Collada meshes): orange, as the stick figure.
ROBOT_COLOR = (0.85, 0.55, 0.2, 1.0)
#: The colour pinocchio gives a visual without a URDF ``<material>``.
DEFAULT_COLOR = (0.9, 0.9, 0.9, 1.0)
#: With ``ghost=None`` the ghost is drawn when a joint or frame origin (links, tool) of q is
#: farther than this from the same origin at q_des at some sample of some run [m].
GHOST_THRESHOLD = 0.01
#: Triangles a replay holds in all (every law's robot and the ghost each draw the meshes);
#: above it the meshes are merged on a grid (:func:`cluster_mesh`); ~16 bytes of page each.
TRIANGLE_BUDGET = 100_000


def require_viz() -> None:
    """Check that the ``viz`` extra is installed (before a long run whose page is wanted).

    Raises:
        MissingExtraError: meshcat (or pinocchio's MeshCat visualizer) does not import; the
            message names the extra: ``pip install 'pinadapt[viz]'``.

    """
    _meshcat()


def _meshcat() -> tuple[Any, Any]:
    """(meshcat module, pinocchio's MeshcatVisualizer class), or MissingExtraError."""
    try:
        import meshcat
        import meshcat.animation  # noqa: F401
        import umsgpack  # noqa: F401  (meshcat's encoder)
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


def _visualizer(robot: Robot, viewer, geom: pin.GeometryModel, root: str, color=None):
    _, MeshcatVisualizer = _meshcat()
    viz = MeshcatVisualizer(robot.model, None, geom)
    viz.initViewer(viewer=_viewer(viewer))
    viz.loadViewerModel(rootNodeName=root, visual_color=color)
    return viz


def _viewer(viewer):
    """``viewer`` as a meshcat.Visualizer (None: a new one, with its own server)."""
    meshcat, MeshcatVisualizer = _meshcat()
    if isinstance(viewer, MeshcatVisualizer):
        viewer = viewer.viewer
    if viewer is None:
        viewer = meshcat.Visualizer()
    elif not isinstance(viewer, meshcat.Visualizer):
        raise InputError(f"viewer must be a meshcat.Visualizer or None, not {type(viewer)}")
    return viewer


#: The camera's vertical field of view [deg] (MeshCat's default perspective camera).
CAMERA_FOV = 75.0
#: Camera elevation [deg] above the horizontal.
CAMERA_ELEVATION = 30.0
#: Azimuth [deg] of the camera from the normal of the motion's widest horizontal axis: a
#: three-quarter view of the side the robot reaches to.
CAMERA_AZIMUTH = 20.0
#: Share of the view's half-height (or half-width) that the scene's points (the visuals'
#: boxes along the motion) fill.
VIEW_FILL = 0.8
#: The narrowest view (width / height) framed whole: a narrower window cuts the sides.
VIEW_ASPECT = 4 / 3
#: Side [m] of MeshCat's floor grid (``THREE.GridHelper(20, 40)``).
GRID_SIZE = 20.0
#: Nodes that MeshCat draws in world coordinates: ours, its floor grid and its axes.
SCENE_NODES = ("/meshcat", "/Grid", "/Axes")


def camera_placement(
    robot: Robot, configurations: np.ndarray, geom: pin.GeometryModel | None = None
) -> dict[str, Any]:
    """Where the camera looks from and at, and where the floor goes, for a scene that holds
    ``robot`` at every row of ``configurations`` (n, nq).

    The scene's points are every joint and frame origin and, given ``geom``, the corners
    of each visual's bounding box. The camera looks from :data:`CAMERA_ELEVATION` above,
    at :data:`CAMERA_AZIMUTH` from the normal of the points' widest horizontal axis, on the
    side the robot reaches to (a planar motion is seen more from its normal), at the
    distance where the points fill :data:`VIEW_FILL` of a view of :data:`CAMERA_FOV`
    (vertical) and :data:`VIEW_ASPECT`, their projection centred. The floor is at the
    height of the robot's base (its lowest frame fixed to the world), under the target, 3
    radii wide at most and wholly in front of the camera, so that renderers that drop lines
    crossing the camera plane (software WebGL) draw all of it.

    Returns:
        {"target": (3,), "position": (3,), "floor": (3,)} in world coordinates [m] and
        "floor_size", the side of the floor [m].

    """
    model = robot.model
    points = _scene_points(model, np.atleast_2d(configurations), geom)
    low, high = points.min(axis=0), points.max(axis=0)
    radius = max(float(np.linalg.norm(high - low)) / 2, 0.1)
    base = [f.placement.translation for f in model.frames if f.parentJoint == 0]
    base_height = min(p[2] for p in base) if base else 0.0
    direction = _view_direction(points, np.mean(base, axis=0) if base else np.zeros(3))
    right = np.cross(-direction, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, -direction)
    slope = np.tan(np.radians(CAMERA_FOV / 2)) * VIEW_FILL
    target = (low + high) / 2
    for _ in range(4):  # centre the projection (perspective moves it off the box centre)
        relative = points - target
        along, x, y = relative @ direction, relative @ right, relative @ up
        scale = np.maximum(np.abs(x) / VIEW_ASPECT, np.abs(y))
        distance = max(float(np.max(along + scale / slope)), float(np.max(along)) + 0.1 * radius)
        depth = distance - along
        u, v = x / depth, y / depth
        target = target + distance * (right * (u.max() + u.min()) + up * (v.max() + v.min())) / 2
    relative = points - target
    along = relative @ direction
    scale = np.maximum(np.abs(relative @ right) / VIEW_ASPECT, np.abs(relative @ up))
    distance = max(float(np.max(along + scale / slope)), float(np.max(along)) + 0.1 * radius)
    position = target + distance * direction
    floor = np.array([target[0], target[1], base_height])
    # the floor's corners stay 5 % of the distance in front of the camera plane
    ahead = float((floor - position) @ -direction) - 0.05 * distance
    size = min(3 * radius, 2 * ahead / (abs(direction[0]) + abs(direction[1]) + 1e-9))
    size = max(size, 1e-3)
    return {"target": target, "position": position, "floor": floor, "floor_size": size}


def _scene_points(
    model: pin.Model, configurations: np.ndarray, geom: pin.GeometryModel | None
) -> np.ndarray:
    """(m, 3) world points [m]: joint and frame origins and the corners of each visual's
    bounding box, at each configuration.
    """
    data = model.createData()
    boxes = []  # (geometry index, corners (8, 3) in its frame)
    if geom is not None:
        for k, obj in enumerate(geom.geometryObjects):
            try:
                obj.geometry.computeLocalAABB()
                low, high = obj.geometry.aabb_local.min_, obj.geometry.aabb_local.max_
            except (AttributeError, RuntimeError):
                continue
            if np.all(np.isfinite([low, high])) and np.linalg.norm(high - low) < 1e3:
                corners = np.array([[a, b, c] for a in (0, 1) for b in (0, 1) for c in (0, 1)])
                boxes.append((k, np.where(corners, high, low)))
        geom_data = geom.createData()
    seen = []
    for q in configurations:
        pin.framesForwardKinematics(model, data, q)
        seen += [m.translation for m in (*data.oMi, *data.oMf)]
        if boxes:
            pin.updateGeometryPlacements(model, data, geom, geom_data)
            for k, corners in boxes:
                placement = geom_data.oMg[k]
                seen += list(corners @ placement.rotation.T + placement.translation)
    return np.array(seen)


def _view_direction(points: np.ndarray, base: np.ndarray) -> np.ndarray:
    """Unit vector from the scene to the camera (see :func:`camera_placement`)."""
    centred = points - points.mean(axis=0)
    _, _, axes = np.linalg.svd(centred[:, :2], full_matrices=False)
    side = np.array([-axes[0][1], axes[0][0]])  # normal of the widest horizontal axis
    reach = points[:, :2].mean(axis=0) - base[:2]
    sign = side @ reach if abs(side @ reach) > 0.1 * np.linalg.norm(reach) else side.sum()
    side = side if sign >= 0 else -side
    turn = np.radians(CAMERA_AZIMUTH)
    side = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]]) @ side
    elevation = np.radians(CAMERA_ELEVATION)
    direction = np.array([*(np.cos(elevation) * side), np.sin(elevation)])
    _, spread, axes = np.linalg.svd(centred, full_matrices=False)
    if spread[-1] < 0.05 * spread[0]:  # all in one plane: look more along its normal
        normal = axes[-1] if axes[-1] @ direction > 0 else -axes[-1]
        direction = direction + 1.5 * normal
        if direction[2] < 0.2 * np.linalg.norm(direction):  # never from below the floor
            direction[2] = 0.2 * np.linalg.norm(direction)
    return direction / np.linalg.norm(direction)


def _frame_camera(
    viewer, robot: Robot, configurations: np.ndarray, geom: pin.GeometryModel | None = None
) -> None:
    """Aim MeshCat's camera as :func:`camera_placement` says and put the floor at the base.

    MeshCat's orbit controls always look at the world origin, so the scene is moved
    instead: our nodes and the axes by -target, the grid to the floor - target; the camera
    (``/Cameras/default/rotated/<object>``, whose parent is rotated: its (x, y, z) is the
    world's (x, z, -y)) is placed at position - target.
    """
    placement = camera_placement(robot, configurations, geom)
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
    geom = visual_model(robot)
    viz = _visualizer(robot, viewer, geom, ROBOT_NODE)
    _frame_camera(viz.viewer, robot, q[None], geom)
    viz.display(q)
    if open:
        viz.viewer.open()
    return viz


# -- replays -------------------------------------------------------------------------------


def largest_displacement(robot: Robot, result: Result) -> float:
    """The largest distance [m] between a joint or frame origin (links, tool) at q and the
    same origin at q_des, over the samples of ``result`` (Pinocchio forward kinematics).

    The samples are visited from the largest bound down (each joint's error times the
    longest chain below it), stopping where the bound falls under the largest distance
    found: the maximum over every sample, in a few forward kinematics when the errors are
    small. A model with mimic joints (no velocity of their own) visits every sample.
    """
    model = robot.model
    data = model.createData()
    points = {}  # (joint, local point rounded): local point (3,)
    for j in range(1, model.njoints):
        points[(j, (0.0, 0.0, 0.0))] = np.zeros(3)
    for frame in model.frames:
        if frame.parentJoint > 0:
            p = np.array(frame.placement.translation)
            points[(frame.parentJoint, tuple(np.round(p, 9)))] = p
    _, q, q_des = _series(robot, result)
    if not points:
        return 0.0
    joints = np.array([j for j, _ in points])
    local = np.array(list(points.values()))

    def places(configuration: np.ndarray) -> np.ndarray:
        pin.forwardKinematics(model, data, configuration)
        placements = np.array([m.homogeneous for m in data.oMi])[joints]
        return np.einsum("kij,kj->ki", placements[:, :3, :3], local) + placements[:, :3, 3]

    def gap(i: int) -> float:
        return float(np.linalg.norm(places(q[i]) - places(q_des[i]), axis=1).max())

    bound = _displacement_bound(model, joints, local, q, q_des)
    largest = 0.0
    for i in np.argsort(-bound, kind="stable"):
        if bound[i] <= largest:
            break
        largest = max(largest, gap(int(i)))
    return largest


def _displacement_bound(
    model: pin.Model, joints: np.ndarray, local: np.ndarray, q: np.ndarray, q_des: np.ndarray
) -> np.ndarray:
    """Per sample (N,), an upper bound [m] of the points' displacement between q and q_des:
    sum over joints of |error| times the longest chain from the joint to a point below it
    (revolute), 1 (prismatic) or 1 + that chain (other joints); infinite everywhere when a
    joint has no velocity of its own (a mimic joint).
    """
    if any(model.joints[j].nv == 0 for j in range(1, model.njoints)):
        return np.full(len(q), np.inf)
    chain = np.zeros(model.njoints)  # longest path length from the root to each joint [m]
    for j in range(1, model.njoints):
        chain[j] = chain[model.parents[j]] + np.linalg.norm(model.jointPlacements[j].translation)
    ends = chain[joints] + np.linalg.norm(local, axis=1)
    subtree = [model.subtrees[j] for j in range(model.njoints)]
    weights = np.zeros(model.nv)
    for j in range(1, model.njoints):
        below = np.isin(joints, list(subtree[j]))
        reach = float(ends[below].max() - chain[j]) if below.any() else 0.0
        kind = model.joints[j].shortname().removeprefix("JointModel")
        prismatic = kind.startswith("P") and not kind.startswith("Planar")
        lever = 1.0 if prismatic else reach if kind.startswith("R") else 1.0 + reach
        start, width = model.joints[j].idx_v, model.joints[j].nv
        weights[start : start + width] = lever
    if model.nq == model.nv:
        error = q_des - q
    else:
        error = np.array([pin.difference(model, a, b) for a, b in zip(q, q_des, strict=True)])
    return np.abs(error) @ weights


def replay(
    robot: Robot,
    results: Result | Mapping[str, Result],
    viewer=None,
    fps: float = 30.0,
    ghost: bool | None = None,
):
    """Play runs of ``robot`` as a MeshCat animation: one robot per law (the first visible),
    and the desired motion as a transparent ghost.

    Args:
        results: law name -> run (``t`` (N,) [s], ``q`` and ``q_des`` (N, nq)), or one run
            (named by its ``info["law"]``). The ghost follows the longest run's q_des (the
            runs of one scenario share it); a run that stopped early holds its last pose.
        viewer: as in :func:`show`.
        fps: frames per second [1/s]; the runs are sampled at the nearest times.
        ghost: draw the desired motion under ``"desired"``; None: only when some run's
            :func:`largest_displacement` exceeds :data:`GHOST_THRESHOLD`.

    Returns:
        the ``meshcat.Visualizer`` drawn into.

    """
    _meshcat()
    scene = _Scene(robot, _runs(results), fps, ghost)
    viewer = _viewer(viewer)
    scene.draw(viewer)
    return viewer


def export_html(
    robot: Robot,
    results: Result | Mapping[str, Result],
    path: str | Path,
    fps: float = 30.0,
    ghost: bool | None = None,
) -> Path:
    """Write runs as one standalone HTML page that plays them (no server or network needed).

    The page is MeshCat's static page with a title naming the robot and the run and an
    overlay (bottom left) that tells the robot (solid) from the desired motion (the ghost, or
    why it is not drawn), shows the time, has a pause button and a button per law (keys
    1-9) that makes that law's robot the visible one; the laws play in step.

    Args:
        results, fps, ghost: as in :func:`replay`.
        path: the .html file to write (folders are created).

    Returns:
        the path written.

    """
    meshcat, _ = _meshcat()
    path = Path(path)
    runs = _runs(results)
    scene = _Scene(robot, runs, fps, ghost)  # bad arguments fail before a server starts
    with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its server's URL
        viewer = meshcat.Visualizer()
    try:
        scene.draw(viewer)
        page = scene.page(viewer.static_html())
    finally:
        close(viewer)
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_text(path, page)


def _runs(results) -> dict[str, Result]:
    """``results`` as {law name: Result}, checked."""
    from ..sim.result import Result

    if isinstance(results, Result):
        results = {str(results.info.get("law") or "run"): results}
    if not isinstance(results, Mapping) or not results:
        got = "an empty mapping" if isinstance(results, Mapping) else type(results).__name__
        raise InputError(f"results must be a Result or a non-empty mapping law -> Result: {got}")
    for name, result in results.items():
        if not isinstance(result, Result):
            raise InputError(f"results[{name!r}] is a {type(result).__name__}, not a Result")
    return {str(name): result for name, result in results.items()}


def _series(robot: Robot, result: Result, name: str = "result") -> tuple[np.ndarray, ...]:
    """t (N,), q, q_des (N, nq) of ``result``, checked against ``robot``; a run whose q or
    q_des stops being finite (it diverged) ends at its last finite sample.
    """
    t = np.asarray(result.t, dtype=float)
    q, q_des = np.asarray(result.q, dtype=float), np.asarray(result.q_des, dtype=float)
    if t.ndim != 1 or len(t) == 0 or q.shape != (len(t), robot.nq) or q_des.shape != q.shape:
        raise InputError(
            f"{name} does not fit {robot.name}: t {t.shape}, q {q.shape}, q_des "
            f"{q_des.shape}; expected (N,), (N, {robot.nq}), (N, {robot.nq})"
        )
    if not (np.all(np.isfinite(t)) and np.all(np.diff(t) >= 0)):
        raise InputError(f"{name}: t must be finite and non-decreasing")
    finite = np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(q_des), axis=1)
    if not finite.all():
        end = int(np.argmin(finite))
        if end == 0:
            raise InputError(f"{name}: q or q_des is not finite at its first sample")
        t, q, q_des = t[:end], q[:end], q_des[:end]
    return t, q, q_des


def _nearest(t: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Index of the sample of ``t`` nearest each of ``times`` (the ends beyond them)."""
    if len(t) == 1:
        return np.zeros(len(times), dtype=int)
    return np.rint(np.interp(times, t, np.arange(len(t)))).astype(int)


def cluster_mesh(
    vertices: np.ndarray, triangles: np.ndarray, cell: float
) -> tuple[np.ndarray, np.ndarray]:
    """A coarser mesh: the vertices (n, 3) [m] in each cube of side ``cell`` [m] merged
    into their mean, the triangles (m, 3) that collapse or repeat dropped.

    Returns:
        (vertices (n', 3), triangles (m', 3)) with every vertex used.

    """
    vertices = np.asarray(vertices, dtype=float)
    triangles = np.asarray(triangles, dtype=np.int64)
    _, inverse, counts = np.unique(_cells(vertices, cell), return_inverse=True, return_counts=True)
    merged = np.zeros((len(counts), 3))
    np.add.at(merged, inverse, vertices)
    merged /= counts[:, None]
    kept = _kept(inverse[triangles])
    used, index = np.unique(kept, return_inverse=True)
    return merged[used], index.reshape(-1, 3)


def _cells(vertices: np.ndarray, cell: float) -> np.ndarray:
    """One int64 key per vertex (n,): the grid cube of side ``cell`` [m] it falls in."""
    grid = np.floor((vertices - vertices.min(axis=0)) / cell).astype(np.int64)
    span = grid.max(axis=0) + 1
    return (grid[:, 0] * span[1] + grid[:, 1]) * span[2] + grid[:, 2]


def _kept(triangles: np.ndarray) -> np.ndarray:
    """The triangles (m, 3) whose three vertices differ, each set of three once (in order)."""
    a, b, c = triangles.T
    triangles = triangles[(a != b) & (b != c) & (a != c)]
    if len(triangles) == 0:
        return triangles
    ordered = np.sort(triangles, axis=1)
    span = int(ordered.max()) + 1
    keys = (ordered[:, 0] * span + ordered[:, 1]) * span + ordered[:, 2]
    _, first = np.unique(keys, return_index=True)
    return triangles[np.sort(first)]


def _count(meshes: list[tuple[np.ndarray, np.ndarray]], cell: float) -> int:
    """Triangles the meshes keep once clustered with ``cell``."""
    total = 0
    for vertices, triangles in meshes:
        _, inverse = np.unique(_cells(vertices, cell), return_inverse=True)
        total += len(_kept(inverse[triangles]))
    return total


def _budget_cell(meshes: list[tuple[np.ndarray, np.ndarray]], budget: int) -> float | None:
    """The smallest grid cell [m] (within 5 %) that leaves at most ``budget`` triangles to
    the meshes together, or None when they have no more than that already.
    """
    if sum(len(t) for _, t in meshes) <= budget:
        return None
    extent = max(float(np.ptp(v, axis=0).max()) for v, _ in meshes if len(v))
    small, large = extent * 1e-5, extent
    while large / small > 1.05:
        cell = float(np.sqrt(small * large))
        small, large = (cell, large) if _count(meshes, cell) > budget else (small, cell)
    return large


def _triangles(geometry) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (n, 3) [m], triangles (m, 3)) of a coal BVH mesh (already scaled)."""
    vertices = np.array(geometry.vertices(), dtype=float).reshape(-1, 3)
    triangles = [geometry.tri_indices(k) for k in range(geometry.num_tris)]
    faces = np.array([[t[0], t[1], t[2]] for t in triangles], dtype=np.int64).reshape(-1, 3)
    return vertices, faces


class _Command:
    """A MeshCat command given as its dict (what meshcat's command classes lower to)."""

    def __init__(self, data: dict):
        self.data = data

    def lower(self) -> dict:
        return self.data


def _packed(array: np.ndarray, item: int) -> dict:
    """A three.js buffer attribute of ``array`` (float32, uint16 or uint32), as meshcat's."""
    import umsgpack

    codes = {np.float32: ("Float32Array", 0x17), np.uint16: ("Uint16Array", 0x14)}
    codes[np.uint32] = ("Uint32Array", 0x16)
    name, code = codes[array.dtype.type]
    data = umsgpack.Ext(code, np.ascontiguousarray(array).tobytes())
    return {"itemSize": item, "type": name, "array": data, "normalized": False}


def _rgb(color) -> int:
    """RGBA in [0, 1] as three.js's 0xRRGGBB."""
    r, g, b = (int(round(255 * float(np.clip(c, 0, 1)))) for c in color[:3])
    return (r << 16) + (g << 8) + b


class _Scene:
    """What a replay draws: the parts' shapes, each law's and the ghost's keyframes."""

    def __init__(self, robot: Robot, runs: dict[str, Result], fps: float, ghost: bool | None):
        if not (np.isfinite(fps) and fps > 0):
            raise InputError(f"fps must be a positive number, got {fps!r}")
        if ghost not in (None, True, False):
            raise InputError(f"ghost must be True, False or None (automatic), got {ghost!r}")
        self.robot, self.runs, self.fps = robot, runs, float(fps)
        series = {name: _series(robot, r, f"results[{name!r}]") for name, r in runs.items()}
        self.start = min(float(t[0]) for t, _, _ in series.values())
        self.end = max(float(t[-1]) for t, _, _ in series.values())
        step = 1.0 / self.fps
        self.times = self.start + np.arange(0.0, self.end - self.start + 0.5 * step, step)
        self.q = {n: q[_nearest(t, self.times)] for n, (t, q, _) in series.items()}
        longest = max(series, key=lambda n: float(series[n][0][-1]))
        t, _, q_des = series[longest]
        self.q_des = q_des[_nearest(t, self.times)]
        self.displacement = {n: largest_displacement(robot, r) for n, r in runs.items()}
        self.automatic = ghost is None
        self.ghost = max(self.displacement.values()) > GHOST_THRESHOLD if ghost is None else ghost
        self.nodes = self._nodes(list(runs))
        self.geom = visual_model(robot)
        self.parts = self._parts(len(runs) + int(self.ghost))

    @staticmethod
    def _nodes(names: list[str]) -> dict[str, str]:
        """A MeshCat node name per law (no ``/``), distinct."""
        nodes: dict[str, str] = {}
        for name in names:
            node = name.replace("/", "_") or "run"
            while node in nodes.values():
                node += "_"
            nodes[name] = node
        return nodes

    def _parts(self, copies: int) -> list[tuple[str, Any]]:
        """(geometry name, shape) per visual: (vertices, triangles, clustered) for meshes,
        a meshcat geometry for primitives; meshes clustered so that the ``copies`` drawn
        hold at most :data:`TRIANGLE_BUDGET` triangles.
        """
        coal = _coal()
        meshes = {}
        for obj in self.geom.geometryObjects:
            if isinstance(obj.geometry, coal.BVHModelBase) and obj.geometry.num_tris > 0:
                meshes[obj.name] = _triangles(obj.geometry)
        cell = _budget_cell(list(meshes.values()), TRIANGLE_BUDGET // max(copies, 1))
        primitives = None
        parts = []
        for obj in self.geom.geometryObjects:
            if obj.name in meshes:
                vertices, triangles = meshes[obj.name]
                if cell is not None:
                    vertices, triangles = cluster_mesh(vertices, triangles, cell)
                parts.append((obj.name, (vertices, triangles, cell is not None)))
                continue
            if primitives is None:
                _, MeshcatVisualizer = _meshcat()
                primitives = MeshcatVisualizer(self.robot.model, None, self.geom)
            shape = primitives.loadPrimitive(obj)
            if shape is not None:
                parts.append((obj.name, shape))
        return parts

    def _object(self, shape, color, key: str) -> dict:
        """The three.js JSON of one part drawn in ``color`` (RGBA)."""
        import meshcat.geometry as mg

        alpha = float(color[3])
        ids = [str(uuid.uuid5(uuid.NAMESPACE_URL, f"{key}#{kind}")) for kind in "gmo"]
        material = mg.MeshPhongMaterial(color=_rgb(color), opacity=alpha)
        material.uuid = ids[1]
        matrix = np.eye(4)
        if isinstance(shape, tuple):
            vertices, triangles, clustered = shape
            index = triangles.astype(np.uint16 if len(vertices) < 2**16 else np.uint32)
            geometry = {
                "uuid": ids[0],
                "type": "BufferGeometry",
                "data": {
                    "attributes": {"position": _packed(vertices.astype(np.float32), 3)},
                    "index": _packed(index.ravel(), 1),
                },
            }
            if clustered:  # the merged vertices' normals would round the edges
                material.properties["flatShading"] = True
        else:
            shape.uuid = ids[0]
            geometry = shape.lower({})
            matrix = shape.intrinsic_transform()
        return {
            "metadata": {"version": 4.5, "type": "Object"},
            "geometries": [geometry],
            "materials": [material.lower({})],
            "object": {
                "uuid": ids[2],
                "type": "Mesh",
                "geometry": ids[0],
                "material": ids[1],
                "matrix": [float(x) for x in np.asarray(matrix).T.ravel()],
            },
        }

    def _poses(self, configurations: np.ndarray) -> np.ndarray:
        """(frames, parts, 7): each part's position (3,) [m] and quaternion (x, y, z, w)."""
        model, geom = self.robot.model, self.geom
        data, geom_data = model.createData(), geom.createData()
        ids = [geom.getGeometryId(name) for name, _ in self.parts]
        poses = np.empty((len(configurations), len(ids), 7))
        for i, q in enumerate(configurations):
            pin.forwardKinematics(model, data, q)
            pin.updateGeometryPlacements(model, data, geom, geom_data)
            for k, g in enumerate(ids):
                placement = geom_data.oMg[g]
                quaternion = pin.Quaternion(placement.rotation).coeffs()
                poses[i, k] = [*placement.translation, *quaternion]
        return poses

    def draw(self, viewer) -> None:
        """Send the scene to ``viewer`` (a meshcat.Visualizer): objects, visibility, the
        first frame's transforms, one animation of every law and the ghost, the camera.
        """
        colors = self._colors()
        drawn: list[tuple[str, np.ndarray, tuple | None]] = [
            (f"/meshcat/{ROBOT_NODE}/{self.nodes[n]}", self.q[n], None) for n in self.runs
        ]
        if self.ghost:
            drawn.append((f"/meshcat/{GHOST_NODE}", self.q_des, GHOST_COLOR))
        animations = []
        frames = np.arange(len(self.times), dtype=np.float32)  # in frames: clip fps scales
        for k, (root, configurations, color) in enumerate(drawn):
            poses = self._poses(configurations)
            for p, (name, shape) in enumerate(self.parts):
                path = f"{root}/{name}"
                obj = self._object(shape, color or colors[name], path)
                viewer.window.send(_Command({"type": "set_object", "path": path, "object": obj}))
                start = pin.XYZQUATToSE3(poses[0, p]).homogeneous
                matrix = [float(x) for x in start.T.ravel()]
                viewer.window.send(
                    _Command({"type": "set_transform", "path": path, "matrix": matrix})
                )
                tracks = [
                    (".position", "vector3", poses[:, p, :3]),
                    (".quaternion", "quaternion", poses[:, p, 3:]),
                ]
                clip = {
                    "fps": self.fps,
                    "name": "default",
                    "tracks": [
                        {
                            "name": track,
                            "type": kind,
                            "times": _packed(frames, 1)["array"],
                            "values": _packed(values.astype(np.float32).ravel(), 1)["array"],
                        }
                        for track, kind, values in tracks
                    ],
                }
                animations.append({"path": path, "clip": clip})
            if 0 < k < len(self.runs):  # the other laws' robots start hidden
                hide = {"type": "set_property", "path": root, "property": "visible"}
                viewer.window.send(_Command(hide | {"value": False}))
        options = {"play": True, "repetitions": 10**6}
        command = {"type": "set_animation", "path": "", "animations": animations}
        viewer.window.send(_Command(command | {"options": options}))
        sampled = np.vstack([c[:: max(1, len(c) // 20)] for _, c, _ in drawn] + [self.q_des])
        _frame_camera(viewer, self.robot, sampled, self.geom)

    # -- the page ------------------------------------------------------------------------

    def title(self) -> str:
        """The page's title: robot, duration, laws."""
        laws = ", ".join(self.runs)
        return f"pinadapt replay: {self.robot.name}, {self.end - self.start:.3g} s run, {laws}"

    def ghost_words(self) -> str:
        """What the overlay says of the ghost: drawn or not, and why."""
        largest = f"{1e3 * max(self.displacement.values()):.3g} mm"
        limit = f"{1e3 * GHOST_THRESHOLD:g} mm"
        if self.ghost and self.automatic:
            return f"drawn: the robot is up to {largest} away (more than {limit})"
        if self.ghost:
            return f"drawn on request; the robot is up to {largest} away"
        if self.automatic:
            return f"not drawn: the robot stays within {largest} of it (drawn above {limit})"
        return f"not drawn (ghost=False); the robot is up to {largest} away"

    def page(self, static_html: str) -> str:
        """MeshCat's static page with our title and the overlay (see ``_OVERLAY``)."""
        laws = [
            {
                "name": name,
                "node": self.nodes[name],
                "words": f"{result.status}; up to {1e3 * self.displacement[name]:.3g} mm "
                "from q_des",
            }
            for name, result in self.runs.items()
        ]
        info = {"laws": laws, "start": self.start, "root": ["meshcat", ROBOT_NODE]}
        buttons = "".join(
            f'<button type="button" data-law="{k}" title="key {k + 1}"'
            f"{' class=on' if k == 0 else ''}>{html.escape(law['name'])}</button>"
            for k, law in enumerate(laws)
        )
        colors = list(dict.fromkeys(f"#{_rgb(c):06x}" for c in self._colors().values()))
        swatch = colors[0] if len(colors) == 1 else f"linear-gradient(90deg, {', '.join(colors)})"
        ghost_rgb = ", ".join(str(round(255 * c)) for c in GHOST_COLOR[:3])
        overlay = _OVERLAY.format(
            title=html.escape(self.title()),
            buttons=buttons,
            law=html.escape(laws[0]["name"]),
            words=html.escape(laws[0]["words"]),
            robot_color=swatch if colors else f"#{_rgb(ROBOT_COLOR):06x}",
            ghost_color=f"rgba({ghost_rgb}, 0.6)",
            ghost=html.escape(self.ghost_words()),
            start=f"{self.start:.2f}",
            end=f"{self.end:.2f}",
            info=json.dumps(info).replace("</", "<\\/"),
        )
        title = f"<title>{html.escape(self.title())}</title>"
        page = re.sub(r"<title>.*?</title>", lambda _: title, static_html, count=1, flags=re.S)
        at = page.rfind("</body>")
        return page + overlay if at < 0 else page[:at] + overlay + page[at:]

    def _colors(self) -> dict[str, tuple]:
        """RGBA per part: its URDF colour, or :data:`ROBOT_COLOR` for pinocchio's default."""
        colors = {}
        for name, _ in self.parts:
            own = self.geom.geometryObjects[self.geom.getGeometryId(name)].meshColor
            default = np.allclose(own, DEFAULT_COLOR)
            colors[name] = ROBOT_COLOR if default else tuple(float(c) for c in own)
        return colors


# The overlay of an exported page, bottom left (filled by :meth:`_Scene.page`): the title,
# a button per law, which body is the robot and which the desired motion, the time; its
# script shows the chosen law's robot only (buttons, keys 1-9) and plays or pauses.
_OVERLAY = """
<div id="pinadapt-overlay">
<div class="pa-title">{title}</div>
<div>law: {buttons}</div>
<div><span class="pa-swatch" style="background: {robot_color}"></span>
robot (solid): measured motion q, law <b id="pa-law">{law}</b>:
<span id="pa-words">{words}</span></div>
<div><span class="pa-swatch" style="background: {ghost_color}"></span>
ghost (transparent blue): desired motion q_des, <span id="pa-ghost">{ghost}</span></div>
<div><span id="pa-time">t = {start} s</span> of {end} s
<button type="button" id="pa-play">pause</button></div>
</div>
<style>
#pinadapt-overlay {{position: fixed; bottom: 6px; left: 6px; max-width: min(380px, 60vw);
  padding: 4px 7px; background: rgba(255, 255, 255, 0.85); color: #111;
  border-radius: 4px; font: 11px/1.3 sans-serif; z-index: 10;}}
#pinadapt-overlay div {{margin-top: 2px;}}
#pinadapt-overlay .pa-title {{font-weight: bold; margin: 0;}}
#pinadapt-overlay .pa-swatch {{display: inline-block; width: 10px; height: 10px;
  border: 1px solid #444; vertical-align: -1px;}}
#pinadapt-overlay button {{font: inherit; padding: 0 4px; margin: 0 2px 0 0;}}
#pinadapt-overlay button.on {{font-weight: bold; background: #ffd27f;}}
</style>
<script>
(function () {{
  var info = {info};
  var buttons = document.querySelectorAll("#pinadapt-overlay button[data-law]");
  function choose(k) {{
    info.laws.forEach(function (law, i) {{
      viewer.set_property(info.root.concat([law.node]), "visible", i === k);
      buttons[i].className = i === k ? "on" : "";
    }});
    document.getElementById("pa-law").textContent = info.laws[k].name;
    document.getElementById("pa-words").textContent = info.laws[k].words;
    viewer.set_dirty();
  }}
  buttons.forEach(function (b) {{
    b.addEventListener("click", function () {{ choose(Number(b.dataset.law)); }});
  }});
  document.addEventListener("keydown", function (e) {{
    var k = Number(e.key) - 1;
    if (k >= 0 && k < info.laws.length) {{ choose(k); }}
  }});
  var play = document.getElementById("pa-play");
  play.addEventListener("click", function () {{
    if (viewer.animator.playing) {{ viewer.animator.pause(); }} else {{ viewer.animator.play(); }}
  }});
  var time = document.getElementById("pa-time");
  function tick() {{
    time.textContent = "t = " + (info.start + (viewer.animator.time || 0)).toFixed(2) + " s";
    play.textContent = viewer.animator.playing ? "pause" : "play";
    requestAnimationFrame(tick);
  }}
  tick();
}})();
</script>
"""


def close(viewer) -> None:
    """Stop the MeshCat server that ``viewer`` (meshcat or pinocchio visualizer) started."""
    _, MeshcatVisualizer = _meshcat()
    window = (viewer.viewer if isinstance(viewer, MeshcatVisualizer) else viewer).window
    proc = getattr(window, "server_proc", None)
    if proc is not None:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        for pipe in (proc.stdin, proc.stdout, proc.stderr):
            if pipe is not None:
                pipe.close()
    window.zmq_socket.close(linger=0)
