"""MeshCat views: what the exported page holds (title, overlay, every law, the ghost's rule,
its size), what a real browser shows of it, and the install hint when meshcat is missing.
"""

import base64
import contextlib
import html
import importlib.util
import io
import json
import lzma
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import pinadapt
from helpers import chain_urdf
from pinadapt.cli import main
from pinadapt.output import viz
from pinadapt.sim.result import Result
from pinadapt.studies.scenario import Scenario, simulate_scenario

needs_meshcat = pytest.mark.skipif(
    importlib.util.find_spec("meshcat") is None, reason="meshcat (extra viz) is not installed"
)
CHROMIUM = Path("/usr/bin/chromium")
DURATION, FPS = 0.5, 30
#: The run of the size bound: 3 s of UR5 under three laws.
LAWS, UR5_DURATION = ["exponential", "slotine-li", "none"], 3.0
#: The page's size bound for that run [bytes].
MAX_PAGE_BYTES = 3_000_000
#: pybullet 3.2.7's xarm6 (pybullet_data/xarm): the URDF as shipped, its visual meshes
#: xz-compressed (2.6 MB as STL); sha256 of the URDF and of each mesh once decompressed.
XARM = Path(__file__).parent / "data" / "urdfs" / "pybullet" / "xarm"
XARM_SHA256 = {
    "xarm6_robot.urdf": "75cb499d5b5c9cfce0d89c8430b391fca88abd9d95037706853a5bea69722ac2",
    "base.stl": "d3d61f2888bc39eecb8583babc7dddccb92f2ccd55aa32cd6f1dce6193feb3b6",
    "link1.stl": "103a81f9f00c217247f8b6c8f19b3afcbc9288852082389044d88a4a321cd8cd",
    "link2.stl": "20ef55e34f8a63bb65108ed3134c4b22d911b55cd496ca5562b3978cba88ac77",
    "link3.stl": "f1503bc0c1fe8d39f4c509dba7288d9130954a35a1bcbaa0fca95d083fed3ffe",
    "link4.stl": "2a9952085fef91045380dac9825d9ad5a75867196933bc2cb1c3a635c23b0b7e",
    "link5.stl": "bfca01aae4255803ba2f5391c93836b91e1761e069275e38a9656ff2d53f45a4",
    "link6.stl": "b90cb1b373e65c035d7965bde92f4e2aedacdbbd57785a9018cd996b6b0b688e",
}
#: One drawing command of meshcat's static page: a base64 msgpack blob fed to the viewer.
COMMAND = re.compile(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]*)"\)[^;]*;')
#: MeshCat's default background gradient, top and bottom (RGB in [0, 1]).
SKY_TOP, SKY_BOTTOM = np.array([135, 206, 250]) / 255, np.array([25, 25, 112]) / 255
#: A style that hides the page's overlay (screenshots that compare the 3D scene alone).
NO_OVERLAY = "<style>#pinadapt-overlay {display: none !important;}</style>"
#: A pixel of the sky's colour in the top-left corner that flickers by a few per cent (a
#: CSS animation): headless Chromium takes its screenshot on a new frame, which a still
#: page (animation paused, overlay hidden) may never draw.
TICK = (
    "<style>@keyframes tick {from {opacity: 1;} to {opacity: 0.9;}}</style>"
    '<div style="position: fixed; left: 0; top: 0; width: 1px; height: 1px; '
    'background: #87cefa; animation: tick 0.1s infinite alternate"></div>'
)


def _commands(html):
    """(regex match, decoded command dict) for every drawing command of a static page."""
    import umsgpack

    return [(m, umsgpack.unpackb(base64.b64decode(m[1]))) for m in COMMAND.finditer(html)]


def _without(html, roots):
    """The page without the objects, properties and animation tracks under the given node
    paths (a page of the scene without those bodies).
    """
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


def _paused(html):
    """The page with its animation loaded paused (at its first frame): a still scene that
    software WebGL draws once, not at every frame.
    """
    import umsgpack

    def edit(match):
        command = umsgpack.unpackb(base64.b64decode(match[1]))
        if command["type"] != "set_animation":
            return match[0]
        command["options"]["play"] = False
        return match[0].replace(match[1], base64.b64encode(umsgpack.packb(command)).decode())

    return COMMAND.sub(edit, html)


def _with(html, extra):
    """The page with ``extra`` (a style or a script) added at the end of its body."""
    at = html.rindex("</body>")
    return html[:at] + extra + html[at:]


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


def _overlay(html_text):
    """The overlay's text (tags removed, spaces collapsed) and its script's data."""
    block = re.search(r'<div id="pinadapt-overlay">(.*?)</div>\s*<style>', html_text, re.S)
    text = " ".join(html.unescape(re.sub(r"<[^>]+>", "", block[1])).split())
    info = json.loads(re.search(r"var info = (\{.*?\});\n", html_text)[1])
    return text, info


def _triangle_count(objects):
    """Triangles of the meshes sent as triangles (indexed BufferGeometry) in ``objects``."""
    total = 0
    for obj in objects.values():
        for geometry in obj["geometries"]:
            if geometry["type"] == "BufferGeometry":
                index = geometry["data"]["index"]
                total += len(index["array"].data) // {"Uint16Array": 2}.get(index["type"], 4) // 3
    return total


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
    """{name: (robot, results, exported page)}: two_link badly tracked (law none, plant 5
    times heavier: the ghost is drawn), and the 3 s UR5 run of three laws (well tracked).
    """
    if importlib.util.find_spec("meshcat") is None:
        pytest.skip("meshcat (extra viz) is not installed")
    folder = tmp_path_factory.mktemp("viz")
    out = {}
    runs = {
        "two_link": (["none"], Scenario(duration=DURATION, dt=2e-3, mass_scale=5.0)),
        "ur5": (LAWS, Scenario(duration=UR5_DURATION)),
    }
    for name, (laws, scenario) in runs.items():
        robot = pinadapt.load_robot(name)
        results, _ = simulate_scenario(robot, laws, scenario)
        path = viz.export_html(robot, results, folder / f"{name}.html", fps=FPS)
        out[name] = (robot, results, path)
    return out


@needs_meshcat
@pytest.mark.parametrize("name", ["two_link", "ur5"])
def test_export_html_holds_every_law_and_its_animation(pages, name):
    robot, results, path = pages[name]
    html_text = path.read_text(encoding="utf-8")
    assert path.stat().st_size > 800_000  # the viewer's JavaScript is inlined: no server
    assert "new MeshCat.Viewer" in html_text and "http://127.0.0.1" not in html_text
    commands = [c for _, c in _commands(html_text)]
    names = [o.name for o in viz.visual_model(robot).geometryObjects]
    objects = {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}
    laws = {law: f"/meshcat/robot/{law}" for law in results}
    for root in laws.values():
        assert {f"{root}/{n}" for n in names} <= set(objects)
        materials = [o["materials"][0] for p, o in objects.items() if p.startswith(root + "/")]
        assert all(m["opacity"] == 1 and not m["transparent"] for m in materials)
    hidden = {c["path"] for c in commands if c.get("property") == "visible" and not c["value"]}
    assert hidden == set(list(laws.values())[1:])  # one law's robot visible at a time
    assert _triangle_count(objects) <= viz.TRIANGLE_BUDGET

    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in animation["animations"]}
    ghost = name == "two_link"  # the badly tracked run shows its desired motion
    roots = [*laws.values(), *(["/meshcat/desired"] if ghost else [])]
    assert set(clips) == {f"{root}/{n}" for root in roots for n in names}
    frames = round(results[next(iter(results))].t[-1] * FPS) + 1
    for clip in clips.values():
        assert clip["fps"] == FPS
        assert [t["name"] for t in clip["tracks"]] == [".position", ".quaternion"]
        for track, width in zip(clip["tracks"], (3, 4), strict=True):
            times = np.frombuffer(track["times"].data, dtype=np.float32)
            np.testing.assert_array_equal(times, np.arange(frames))
            assert len(track["values"].data) == 4 * width * frames
    for root in roots:  # each law's robot moves, and along that law's own run
        moving = f"{root}/{names[-1]}"
        values = clips[moving]["tracks"][1]["values"].data
        quaternions = np.frombuffer(values, dtype=np.float32).reshape(-1, 4)
        assert not np.allclose(quaternions[0], quaternions[-1], atol=1e-4)
        np.testing.assert_allclose(np.linalg.norm(quaternions, axis=1), 1, atol=1e-6)
    law = next(iter(results))
    last = clips[f"/meshcat/robot/{law}/{names[-1]}"]["tracks"][0]["values"].data
    geom = viz.visual_model(robot)
    data, geom_data = robot.model.createData(), geom.createData()
    pin.forwardKinematics(robot.model, data, results[law].q[-1])
    pin.updateGeometryPlacements(robot.model, data, geom, geom_data)
    expected = geom_data.oMg[geom.getGeometryId(names[-1])].translation
    drawn = np.frombuffer(last, dtype=np.float32).reshape(-1, 3)[-1]
    np.testing.assert_allclose(drawn, expected, atol=1e-5)

    ghosts = [p for p in objects if p.startswith("/meshcat/desired")]
    assert len(ghosts) == (len(names) if ghost else 0)
    for p in ghosts:
        (material,) = objects[p]["materials"]
        assert material["transparent"] and material["opacity"] < 0.5


@needs_meshcat
def test_the_page_names_the_robot_the_run_the_laws_and_the_time(pages):
    robot, results, path = pages["ur5"]
    html_text = path.read_text(encoding="utf-8")
    (title,) = re.findall(r"<title>(.*?)</title>", html_text, re.S)
    assert "MeshCat" not in title
    assert "ur5" in title and "3 s run" in title and all(law in title for law in LAWS)
    text, info = _overlay(html_text)
    assert "robot (solid): measured motion q, law exponential: completed" in text
    assert "ghost (transparent blue): desired motion q_des, not drawn" in text
    assert f"(drawn above {1e3 * viz.GHOST_THRESHOLD:g} mm)" in text
    assert "t = 0.00 s of 3.00 s" in text
    buttons = re.findall(r'<button type="button" data-law="(\d)"[^>]*>([^<]*)</button>', html_text)
    assert buttons == [(str(k), law) for k, law in enumerate(LAWS)]
    assert [law["name"] for law in info["laws"]] == LAWS
    assert [law["node"] for law in info["laws"]] == LAWS  # the nodes the buttons show
    for law in info["laws"]:
        largest = 1e3 * viz.largest_displacement(robot, results[law["name"]])
        assert law["words"] == f"completed; up to {largest:.3g} mm from q_des"
    assert "viewer.set_property(info.root.concat([law.node])" in html_text
    assert info["root"] == ["meshcat", "robot"]


@needs_meshcat
def test_a_3_s_ur5_page_of_three_laws_is_at_most_3_mb(pages):
    robot, results, path = pages["ur5"]
    assert list(results) == LAWS and results["none"].t[-1] == pytest.approx(UR5_DURATION)
    assert path.stat().st_size <= MAX_PAGE_BYTES  # 12.2 MB for one law before


@needs_meshcat
def test_the_ghost_is_drawn_when_the_error_can_be_seen(pages, tmp_path):
    robot, results, _ = pages["ur5"]  # its page has no ghost (the test above)
    assert all(viz.largest_displacement(robot, r) < viz.GHOST_THRESHOLD for r in results.values())
    two_link, bad, _ = pages["two_link"]
    assert viz.largest_displacement(two_link, bad["none"]) > 2 * viz.GHOST_THRESHOLD
    # the largest displacement is the maximum over every sample of every origin
    model = two_link.model
    data = model.createData()
    gaps = []
    for q, q_des in zip(bad["none"].q, bad["none"].q_des, strict=True):
        places = []
        for configuration in (q, q_des):
            pin.framesForwardKinematics(model, data, configuration)
            places.append(np.array([m.translation for m in (*data.oMi, *data.oMf)]))
        gaps.append(np.linalg.norm(places[0] - places[1], axis=1).max())
    assert viz.largest_displacement(two_link, bad["none"]) == pytest.approx(max(gaps), rel=1e-12)

    def ghost(robot, results, **options):
        path = viz.export_html(robot, results, tmp_path / "page.html", fps=5, **options)
        html_text = path.read_text(encoding="utf-8")
        paths = {c.get("path", "") for _, c in _commands(html_text)}
        text, _ = _overlay(html_text)
        return any(p.startswith("/meshcat/desired/") for p in paths), text

    well, _ = simulate_scenario(two_link, ["exponential"], Scenario(duration=DURATION, dt=2e-3))
    assert viz.largest_displacement(two_link, well["exponential"]) < viz.GHOST_THRESHOLD / 2
    drawn, text = ghost(two_link, well)
    assert not drawn and "desired motion q_des, not drawn: the robot stays within" in text
    drawn, text = ghost(two_link, well, ghost=True)
    assert drawn and "desired motion q_des, drawn on request" in text
    drawn, text = ghost(two_link, bad)
    assert drawn and f"away (more than {1e3 * viz.GHOST_THRESHOLD:g} mm)" in text
    drawn, text = ghost(two_link, bad, ghost=False)
    assert not drawn and "not drawn (ghost=False)" in text


@needs_meshcat
@pytest.mark.parametrize("flag, drawn", [(None, False), ("--ghost", True), ("--no-ghost", False)])
def test_run_draws_the_ghost_as_asked(tmp_path, flag, drawn, capsys):
    # two_link tracks to well under 1 cm: no ghost unless asked for
    page = tmp_path / "run.html"
    args = ["run", "--robot", "two_link", "--duration", "0.2", "--law", "slotine-li"]
    assert main([*args, "--html", str(page), *([flag] if flag else [])]) == 0
    objects = {c["path"] for _, c in _commands(page.read_text(encoding="utf-8"))}
    assert any(path.startswith(f"/meshcat/{viz.GHOST_NODE}/") for path in objects) == drawn
    assert any(path.startswith("/meshcat/robot/none/") for path in objects)  # the baseline


@needs_meshcat
def test_export_html_takes_one_result_and_checks_its_arguments(two_link, tmp_path):
    result = _still_result(two_link)
    result.info["law"] = "slotine-li"
    path = viz.export_html(two_link, result, tmp_path / "one.html", fps=5)
    html_text = path.read_text(encoding="utf-8")
    assert "/meshcat/robot/slotine-li/link1_0" in {c["path"] for _, c in _commands(html_text)}
    text, info = _overlay(html_text)
    assert [law["name"] for law in info["laws"]] == ["slotine-li"]
    assert "not drawn: the robot stays within 0 mm of it" in text
    cases = [
        ({}, "non-empty mapping"),
        ({"a": "not a result"}, r"results\['a'\] is a str, not a Result"),
        ([result], "mapping law -> Result"),
    ]
    for results, message in cases:
        with pytest.raises(pinadapt.InputError, match=message):
            viz.export_html(two_link, results, tmp_path / "bad.html")
    with pytest.raises(pinadapt.InputError, match="ghost must be"):
        viz.export_html(two_link, result, tmp_path / "bad.html", ghost="yes")
    with pytest.raises(pinadapt.InputError, match="fps"):
        viz.export_html(two_link, {"a": result}, tmp_path / "bad.html", fps=0)
    assert not (tmp_path / "bad.html").exists()


def test_cluster_mesh_merges_vertices_within_a_cell():
    # a fine grid of 2 x 40 x 40 triangles on the unit square, slightly wavy
    side = np.linspace(0.0, 1.0, 41)
    x, y = np.meshgrid(side, side)
    vertices = np.column_stack([x.ravel(), y.ravel(), 0.01 * np.sin(6 * x.ravel())])
    corner = (np.arange(40)[:, None] * 41 + np.arange(40)[None, :]).ravel()
    triangles = np.vstack(
        [
            np.column_stack([corner, corner + 1, corner + 42]),
            np.column_stack([corner, corner + 42, corner + 41]),
        ]
    )
    merged, kept = viz.cluster_mesh(vertices, triangles, 0.1)
    assert 50 < len(kept) < len(triangles) / 10
    assert kept.min() == 0 and kept.max() == len(merged) - 1  # every vertex is used
    assert len(np.unique(np.sort(kept, axis=1), axis=0)) == len(kept)  # no repeats
    assert np.all((kept[:, 0] != kept[:, 1]) & (kept[:, 1] != kept[:, 2]))  # none collapsed
    nearest = np.linalg.norm(merged[:, None, :] - vertices[None, :, :], axis=2).min(axis=1)
    assert nearest.max() < 0.1 * np.sqrt(3)  # each merged vertex stays in its cell
    normals = np.cross(*(merged[kept[:, i]] - merged[kept[:, 0]] for i in (1, 2)))
    assert np.all(normals[:, 2] > 0)  # the triangles keep their orientation
    same, all_kept = viz.cluster_mesh(vertices, triangles, 1e-3)
    np.testing.assert_allclose(same[all_kept], vertices[triangles])  # a finer cell: the same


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
        "--virtual-time-budget=500",  # virtual ms: the page loads, then plays a little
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


@pytest.fixture(scope="module")
def xarm6(tmp_path_factory):
    """pybullet's xarm6 URDF beside its visual meshes (decompressed), or a skip."""
    import hashlib

    if not (XARM / "xarm6_robot.urdf").is_file():
        pytest.skip(f"{XARM} is missing (pybullet 3.2.7's pybullet_data/xarm)")
    folder = tmp_path_factory.mktemp("xarm")
    shutil.copy(XARM / "xarm6_robot.urdf", folder)
    meshes = Path("xarm_description", "meshes", "xarm6", "visual")
    (folder / meshes).mkdir(parents=True)
    for packed in sorted((XARM / meshes).glob("*.stl.xz")):
        (folder / meshes / packed.stem).write_bytes(lzma.decompress(packed.read_bytes()))
    files = {p.name: p for p in [folder / "xarm6_robot.urdf", *(folder / meshes).iterdir()]}
    assert set(files) == set(XARM_SHA256)
    for name, file in files.items():
        assert hashlib.sha256(file.read_bytes()).hexdigest() == XARM_SHA256[name], name
    return folder / "xarm6_robot.urdf"


needs_chromium = pytest.mark.skipif(
    not CHROMIUM.exists(),
    reason="/usr/bin/chromium is missing (Debian packages chromium and chromium-driver)",
)


def _scenes(name, path, floor=False):
    """{scene: (html, name of the scene without the robot, or None)} of an exported page:
    the page, the page without its robots and ghost, and (``floor``) that without the floor
    too; the overlay hidden (the 3D scene alone is compared).
    """
    html_text = path.read_text(encoding="utf-8")
    empty = _with(_without(html_text, ("/meshcat/robot", "/meshcat/desired")), NO_OVERLAY)
    scenes = {f"{name}_empty": (empty, None), name: (_with(html_text, NO_OVERLAY), f"{name}_empty")}
    if floor:
        scenes[f"{name}_no_floor"] = (_with_hidden(empty, "/Grid"), None)
    return scenes


def _render(scenes, folder):
    """{scene: (image (480, 640, 4), PNG path)}: each scene, its animation paused at the
    first frame (with :data:`TICK`), screenshot by headless Chromium, two at a time (two
    cores); every scene with a reference changed it, and (overlay hidden) shows MeshCat's
    sky.
    """
    from matplotlib.image import imread

    pngs = {}
    names = list(scenes)
    for batch in (names[i : i + 2] for i in range(0, len(names), 2)):
        jobs = []
        for name in batch:
            html_path = folder / f"{name}.html"
            html_path.write_text(_with(_paused(scenes[name][0]), TICK), encoding="utf-8")
            pngs[name] = folder / f"{name}.png"
            jobs.append(_screenshot(html_path, pngs[name]))
        try:
            for job in jobs:
                assert job.wait(timeout=60) == 0
        finally:
            for job in jobs:
                if job.poll() is None:  # a browser that hangs is stopped, not left behind
                    job.kill()
                    job.wait()
    images = {name: (imread(png), png) for name, png in pngs.items()}
    for name, (html_text, reference) in scenes.items():
        image, png = images[name]
        if NO_OVERLAY in html_text:
            _assert_sky(image, png)
        if reference is not None:
            changed = _changed_fraction(image, images[reference][0])
            assert 0.002 < changed < 0.6, f"{png}: {changed:.4f} of the pixels changed"
    return images


def _assert_framed(images, name, sticks=False):
    """The camera frames the robot of scene ``name``: centred, whole, filling the view (at
    least 55 % of its width or height, and 8 % of its pixels for a robot of meshes); with
    a scene without the floor, the floor is seen below it. Returns the robot's mask.
    """
    image, png = images[name]
    robot = _mask(image, images[f"{name}_empty"][0])
    rows, columns = np.nonzero(robot)
    height, width = robot.shape
    centre = (columns.mean() / width, rows.mean() / height)
    assert all(0.3 < c < 0.7 for c in centre), f"{png}: robot centred at {centre}"
    edges = (robot[:3], robot[-3:], robot[:, :3], robot[:, -3:])
    assert not any(edge.any() for edge in edges), f"{png}: the robot is cut off"
    span = max(np.ptp(rows) / height, np.ptp(columns) / width)
    assert span > 0.55, f"{png}: the robot spans {span:.2f} of the view"
    assert sticks or robot.mean() > 0.08, f"{png}: the robot covers {robot.mean():.3f}"
    if f"{name}_no_floor" in images:
        floor = _mask(images[f"{name}_empty"][0], images[f"{name}_no_floor"][0])
        assert floor.mean() > 0.05, f"{png}: the floor covers {floor.mean():.3f}"
        assert np.nonzero(floor)[0].max() > rows.max() + 10, f"{png}: no floor below"
    return robot


@needs_meshcat
@needs_chromium
def test_chromium_shows_the_robot_in_the_exported_page(pages, tmp_path):
    robot = pinadapt.load_robot("panda")
    results, _ = simulate_scenario(robot, ["exponential"], Scenario(duration=DURATION))
    panda = viz.export_html(robot, results, tmp_path / "panda.html", fps=FPS)
    scenes = {
        **_scenes("two_link", pages["two_link"][2], floor=True),
        **_scenes("ur5", pages["ur5"][2], floor=True),
        **_scenes("panda", panda),
    }
    # The robot alone, without the ghost of the desired motion, is visible too.
    full = pages["two_link"][2].read_text(encoding="utf-8")
    robot_alone = _with(_without(full, ("/meshcat/desired",)), NO_OVERLAY)
    scenes["two_link_robot"] = (robot_alone, "two_link_empty")
    # The overlay is drawn, and its second button shows the second law's robot (the
    # first law's is left out of this page).
    click = "document.querySelector('#pinadapt-overlay button[data-law=\"1\"]').click()"
    chosen = _without(pages["ur5"][2].read_text(encoding="utf-8"), (f"/meshcat/robot/{LAWS[0]}",))
    script = f"<script>setInterval(() => {click}, 200)</script>"
    scenes["ur5_second_law"] = (_with(chosen, script), None)
    images = _render(scenes, tmp_path)
    _assert_framed(images, "two_link", sticks=True)
    _assert_framed(images, "ur5")
    _assert_framed(images, "panda")
    # the second law's robot, shown by its button, where the first law's was; the overlay
    # (bottom left, 380 px wide at most) is drawn on a light background
    second, png = images["ur5_second_law"]
    height, width = second.shape[:2]
    overlay = np.zeros((height, width), dtype=bool)
    overlay[height // 2 :, : int(0.65 * width)] = True
    empty = images["ur5_empty"][0]
    shown = [_mask(images[n][0], empty) & ~overlay for n in ("ur5", "ur5_second_law")]
    assert shown[1].sum() > 0.7 * shown[0].sum(), f"{png}: no robot"
    inside = second[height - 100 : height - 20, 20:300, :3]
    assert inside.mean() > 0.7, f"{png}: the overlay is not drawn"


@needs_meshcat
@needs_chromium
@pytest.mark.filterwarnings("ignore::pinadapt.URDFWarning")  # xarm6's link3 inertia
def test_chromium_shows_the_xarm6_robot(xarm6, tmp_path):
    robot = pinadapt.load_robot(xarm6)
    results, _ = simulate_scenario(robot, ["exponential"], Scenario(duration=DURATION))
    page = viz.export_html(robot, results, tmp_path / "xarm6.html", fps=FPS)
    images = _render(_scenes("xarm6", page), tmp_path)
    robot_mask = _assert_framed(images, "xarm6")
    colours = images["xarm6"][0][robot_mask][:, :3]  # its URDF's red, yellow, blue, green
    assert np.ptp(colours, axis=0).min() > 0.5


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
    assert viz.replay(two_link, result, viewer=viewer, fps=10, ghost=False) is viewer
    paths = {c["path"] for _, c in _commands(viewer.static_html())}
    assert "/meshcat/robot/run/link1_0" in paths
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
        viz.require_viz,
        lambda: viz.show(two_link),
        lambda: viz.replay(two_link, result),
        lambda: viz.export_html(two_link, result, tmp_path / "a.html"),
        lambda: viz.close(None),
    ]
    for call in calls:
        with pytest.raises(pinadapt.MissingExtraError, match=r"pinadapt\[viz\]"):
            call()
    assert not (tmp_path / "a.html").exists()


@needs_meshcat
def test_require_viz_passes_with_meshcat():
    viz.require_viz()  # meshcat is installed: no error


def test_importing_pinadapt_does_not_import_meshcat():
    code = "import sys, pinadapt, pinadapt.output.viz; print('meshcat' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
