"""MeshCat views: what the exported page holds, what a real browser shows of it, and the
install hint when meshcat is missing.
"""

import base64
import contextlib
import importlib.util
import io
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import pinadapt
from helpers import chain_urdf
from pinadapt.output import viz
from pinadapt.sim.result import Result
from pinadapt.studies.scenario import Scenario, simulate_scenario

needs_meshcat = pytest.mark.skipif(
    importlib.util.find_spec("meshcat") is None, reason="meshcat (extra viz) is not installed"
)
CHROMIUM = Path("/usr/bin/chromium")
DURATION, FPS = 0.5, 30
#: One drawing command of meshcat's static page: a base64 msgpack blob fed to the viewer.
COMMAND = re.compile(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]*)"\)[^;]*;')
#: MeshCat's default background gradient, top and bottom (RGB in [0, 1]).
SKY_TOP, SKY_BOTTOM = np.array([135, 206, 250]) / 255, np.array([25, 25, 112]) / 255


def _commands(html):
    """(regex match, decoded command dict) for every drawing command of a static page."""
    import umsgpack

    return [(m, umsgpack.unpackb(base64.b64decode(m[1]))) for m in COMMAND.finditer(html)]


def _without(html, roots):
    """The page without the objects and animation tracks under the given node paths."""
    import umsgpack

    def keep(path):
        return not path.startswith(roots)

    def edit(match):
        command = umsgpack.unpackb(base64.b64decode(match[1]))
        if command["type"] == "set_animation":
            command["animations"] = [a for a in command["animations"] if keep(a["path"])]
        elif not keep(command["path"]):
            return ""
        blob = base64.b64encode(umsgpack.packb(command)).decode()
        return match[0].replace(match[1], blob)

    return COMMAND.sub(edit, html)


def _with_hidden(html, path):
    """The page with one more command at its end: hide the node ``path`` (e.g. the floor)."""
    import umsgpack

    last = list(COMMAND.finditer(html))[-1]
    command = {"type": "set_property", "path": path, "property": "visible", "value": False}
    blob = base64.b64encode(umsgpack.packb(command)).decode()
    return html[: last.end()] + "\n" + last[0].replace(last[1], blob) + html[last.end() :]


def _mask(image, reference):
    """Pixels whose colour differs from the reference's by more than 10 %, (h, w) bool."""
    return np.abs(image[..., :3] - reference[..., :3]).max(axis=-1) > 0.1


def _meshcat_servers():
    """Process ids of MeshCat servers that this test process started and that still run."""
    found = []
    for entry in Path("/proc").iterdir():
        try:
            cmdline = (entry / "cmdline").read_bytes()
            status = (entry / "status").read_text()
        except OSError:
            continue
        parent = re.search(r"^PPid:\s*(\d+)", status, re.M)
        if b"meshcat.servers.zmqserver" in cmdline and parent and int(parent[1]) == os.getpid():
            found.append(int(entry.name))
    return found


def _still_result(robot, n=11):
    """A Result that holds the home pose for one second (for argument checks)."""
    t = np.linspace(0.0, 1.0, n)
    q = np.tile(robot.q0, (n, 1))
    zeros = np.zeros((n, robot.nv))
    return Result(t, q, zeros, q.copy(), zeros, zeros, zeros, zeros, np.zeros((n, 1)), zeros)


@pytest.fixture
def viewer():
    """A meshcat.Visualizer with its own server, stopped after the test."""
    import meshcat

    with contextlib.redirect_stdout(io.StringIO()):
        window = meshcat.Visualizer()
    yield window
    viz.close(window)
    assert window.window.server_proc.poll() is not None


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    """{name: (robot, exported page)} for short runs of two_link and ur5."""
    if importlib.util.find_spec("meshcat") is None:
        pytest.skip("meshcat (extra viz) is not installed")
    folder = tmp_path_factory.mktemp("viz")
    out = {}
    for name in ("two_link", "ur5"):
        robot = pinadapt.load_robot(name)
        results, _ = simulate_scenario(robot, ["exponential"], Scenario(duration=DURATION, dt=2e-3))
        path = viz.export_html(robot, results["exponential"], folder / f"{name}.html", fps=FPS)
        out[name] = (robot, path)
    return out


@needs_meshcat
@pytest.mark.parametrize("name", ["two_link", "ur5"])
def test_export_html_holds_the_scene_and_the_animation(pages, name):
    robot, path = pages[name]
    html = path.read_text(encoding="utf-8")
    assert path.stat().st_size > 800_000  # the viewer's JavaScript is inlined: no server
    assert "new MeshCat.Viewer" in html and "http://127.0.0.1" not in html
    commands = [c for _, c in _commands(html)]
    names = [o.name for o in viz.visual_model(robot).geometryObjects]
    objects = {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}
    for root in ("robot", "desired"):
        assert {f"/meshcat/{root}/visuals/{n}" for n in names} <= set(objects)
    ghost_materials = [o["materials"][0] for p, o in objects.items() if "/desired/" in p]
    assert all(m["transparent"] and m["opacity"] < 0.5 for m in ghost_materials)
    if name == "ur5":  # the robot is drawn from its Collada meshes
        robot_objects = [o for p, o in objects.items() if p.startswith("/meshcat/robot/")]
        assert all(o["object"]["format"] == "dae" for o in robot_objects)

    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in animation["animations"]}
    assert len(clips) == 2 * len(names)
    frames = round(DURATION * FPS) + 1
    for clip in clips.values():
        assert clip["fps"] == FPS
        assert sorted(t["name"] for t in clip["tracks"]) == [".position", ".quaternion"]
        assert all(len(t["keys"]) == frames for t in clip["tracks"])
    moving = f"/meshcat/robot/visuals/{names[-1]}"
    quaternions = [k["value"] for k in clips[moving]["tracks"][1]["keys"]]
    assert not np.allclose(quaternions[0], quaternions[-1], atol=1e-4)  # the run moves it


def _screenshot(html_path, png_path):
    """Start headless Chromium on a local page; it writes a 640x480 PNG and exits."""
    profile = png_path.with_suffix(".profile")
    flags = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--use-angle=swiftshader",  # software WebGL
        "--enable-unsafe-swiftshader",
        "--disable-dev-shm-usage",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--disable-quic",
        "--no-first-run",
        "--hide-scrollbars",
        f"--user-data-dir={profile}",
        "--window-size=640,480",
        "--virtual-time-budget=1500",
        f"--screenshot={png_path}",
    ]
    return subprocess.Popen(
        [str(CHROMIUM), *flags, html_path.as_uri()],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def _changed_fraction(image, reference):
    """Share of pixels whose colour differs from the reference's by more than 10 %."""
    return float(np.mean(np.abs(image[..., :3] - reference[..., :3]).max(axis=-1) > 0.1))


def _assert_sky(image, png):
    """The WebGL scene rendered: MeshCat's sky gradient in the left corners."""
    top, bottom = image[5:25, 5:25, :3].mean(axis=(0, 1)), image[-25:-5, 5:25, :3].mean(axis=(0, 1))
    assert np.abs(top - SKY_TOP).max() < 0.08, f"{png}: top-left is {top}, not the sky"
    assert np.abs(bottom - SKY_BOTTOM).max() < 0.08, f"{png}: bottom-left is {bottom}"


@needs_meshcat
@pytest.mark.skipif(
    not CHROMIUM.exists(),
    reason="/usr/bin/chromium is missing (Debian packages chromium and chromium-driver)",
)
def test_chromium_shows_the_robot_in_the_exported_page(pages, tmp_path):
    from matplotlib.image import imread

    scenes = {}  # page name: (html, name of the page without the robot, or None)
    for name, (_, path) in pages.items():
        html = path.read_text(encoding="utf-8")
        empty = _without(html, ("/meshcat/robot", "/meshcat/desired"))
        scenes[f"{name}_empty"] = (empty, None)
        scenes[f"{name}_no_floor"] = (_with_hidden(empty, "/Grid"), None)
        scenes[name] = (html, f"{name}_empty")
    # The robot alone, without the ghost of the desired motion, is visible too.
    full = pages["two_link"][1].read_text(encoding="utf-8")
    scenes["two_link_robot"] = (_without(full, ("/meshcat/desired",)), "two_link_empty")
    pngs = {}
    names = list(scenes)
    for batch in (names[i : i + 2] for i in range(0, len(names), 2)):  # two cores
        jobs = []
        for name in batch:
            html_path = tmp_path / f"{name}.html"
            html_path.write_text(scenes[name][0], encoding="utf-8")
            pngs[name] = tmp_path / f"{name}.png"
            jobs.append(_screenshot(html_path, pngs[name]))
        for job in jobs:
            assert job.wait(timeout=90) == 0
    images = {name: imread(png) for name, png in pngs.items()}
    for name, (_, reference) in scenes.items():
        _assert_sky(images[name], pngs[name])
        if reference is not None:
            changed = _changed_fraction(images[name], images[reference])
            assert 0.002 < changed < 0.5, f"{pngs[name]}: {changed:.4f} of the pixels changed"
    for name in pages:  # the camera frames the robot, the floor is seen from above
        robot = _mask(images[name], images[f"{name}_empty"])
        floor = _mask(images[f"{name}_empty"], images[f"{name}_no_floor"])
        rows, columns = np.nonzero(robot)
        height, width = robot.shape
        centre = (columns.mean() / width, rows.mean() / height)
        assert all(0.3 < c < 0.7 for c in centre), f"{pngs[name]}: robot centred at {centre}"
        edges = (robot[:3], robot[-3:], robot[:, :3], robot[:, -3:])
        assert not any(edge.any() for edge in edges), f"{pngs[name]}: the robot is cut off"
        assert floor.mean() > 0.05, f"{pngs[name]}: the floor covers {floor.mean():.3f}"
        assert np.nonzero(floor)[0].max() > rows.max() + 10, f"{pngs[name]}: no floor below"


@needs_meshcat
def test_show_places_the_robot_at_q(two_link, viewer):
    q = np.array([0.3, -0.7])
    shown = viz.show(two_link, q, viewer=viewer)
    assert shown.viewer is viewer
    transforms = {
        c["path"]: c["matrix"] for _, c in _commands(viewer.static_html()) if "matrix" in c
    }
    drawn = np.array(transforms["/meshcat/robot/visuals/link2_0"])
    geom = viz.visual_model(two_link)
    data, geom_data = two_link.model.createData(), geom.createData()
    pin.forwardKinematics(two_link.model, data, q)
    pin.updateGeometryPlacements(two_link.model, data, geom, geom_data)
    expected = geom_data.oMg[geom.getGeometryId("link2_0")].homogeneous
    np.testing.assert_allclose(drawn.reshape(4, 4).T, expected, atol=1e-6)
    with pytest.raises(pinadapt.InputError):
        viz.show(two_link, [0.0], viewer=viewer)


@needs_meshcat
def test_replay_checks_its_arguments(two_link, viewer):
    result = _still_result(two_link)
    viz.replay(two_link, result, viewer=viewer, fps=10, ghost=False)
    paths = {c["path"] for _, c in _commands(viewer.static_html())}
    assert "/meshcat/robot/visuals/link1_0" in paths
    assert not any(p.startswith("/meshcat/desired") for p in paths)
    with pytest.raises(pinadapt.InputError, match="fps"):
        viz.replay(two_link, result, viewer=viewer, fps=0)
    result.q_des = result.q_des[:, :1]
    with pytest.raises(pinadapt.InputError, match="does not fit"):
        viz.replay(two_link, result, viewer=viewer)
    with pytest.raises(pinadapt.InputError, match="viewer"):
        viz.show(two_link, viewer="http://127.0.0.1:7000")


@needs_meshcat
def test_export_html_stops_its_server(two_link, tmp_path):
    path = viz.export_html(two_link, _still_result(two_link), tmp_path / "deep" / "a.html")
    assert path.is_file()
    assert _meshcat_servers() == []


def test_a_robot_without_visuals_is_drawn_as_sticks(write_urdf):
    robot = pinadapt.load_robot(write_urdf(chain_urdf(["revolute"] * 3)))
    geom = viz.visual_model(robot)
    kinds = sorted(type(o.geometry).__name__ for o in geom.geometryObjects)
    # joint1 -> joint2 -> joint3 -> link3's centre of mass, and a ball per joint
    assert kinds == ["Cylinder"] * 3 + ["Sphere"] * 3
    segment = geom.geometryObjects[geom.getGeometryId("segment_0")]
    np.testing.assert_allclose(2 * segment.placement.translation, [0.0, 0.0, 0.3])
    assert 2 * segment.geometry.halfLength == pytest.approx(0.3)


def test_every_function_names_the_viz_extra_without_meshcat(monkeypatch, two_link, tmp_path):
    monkeypatch.setitem(sys.modules, "meshcat", None)
    result = _still_result(two_link)
    calls = [
        lambda: viz.show(two_link),
        lambda: viz.replay(two_link, result),
        lambda: viz.export_html(two_link, result, tmp_path / "a.html"),
        lambda: viz.close(None),
    ]
    for call in calls:
        with pytest.raises(pinadapt.MissingExtraError, match=r"pinadapt\[viz\]"):
            call()
    assert not (tmp_path / "a.html").exists()


def test_importing_pinadapt_does_not_import_meshcat():
    code = "import sys, pinadapt, pinadapt.output.viz; print('meshcat' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
