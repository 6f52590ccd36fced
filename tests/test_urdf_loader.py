"""The URDF loader: refusals name file, element and value; wild files load with a warning;
the loaded model is what the file says; limits are enforced fast; nothing reaches stderr.
"""

import os
import re
import subprocess
import sys
import warnings
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import pinadapt
from helpers import chain_urdf
from pinadapt import InputError, PinadaptWarning, URDFError
from pinadapt.model.building import MAX_DOF, build_model, captured_output, compare
from pinadapt.model.files import MAX_FILE_BYTES
from pinadapt.model.urdf import MAX_LINKS, read_urdf

DATA = Path(__file__).parent / "data" / "urdfs"
BASE = chain_urdf(["revolute", "revolute"])
LINK1 = "link 'link1' <inertial>"

#: Under mutmut (`make mutation`) a trampoline's frame sits between the caller and pinadapt:
#: a warning cannot point at this file there.
UNDER_MUTMUT = "mutmut" in sys.modules
needs_plain_stack = pytest.mark.skipif(UNDER_MUTMUT, reason="mutmut adds a frame to the stack")


def sub(old, new, count=1):
    """A mutation of BASE replacing the first ``count`` occurrences of ``old``."""
    assert old in BASE, old
    return lambda text: text.replace(old, new, count)


MASS = '<mass value="2.0"/>'
ORIGIN = '<origin xyz="0 0 0" rpy="0 0 0"/>'  # joint1's origin
AXIS = '<axis xyz="0 0 1"/>'  # joint1's axis
LIMIT = '<limit lower="-2" upper="2"'
DYNAMICS = '<dynamics damping="0.0" friction="0.0"/>'
IXX = 'ixx="0.02"'

# (id, mutation of BASE, element, pattern the message must contain)
BROKEN = [
    ("mass 1_0", sub(MASS, '<mass value="1_0"/>'), LINK1, "'1_0' is not a decimal number"),
    ("mass arabic digits", sub(MASS, '<mass value="\u0661\u0660"/>'), LINK1, "not a decimal"),
    ("mass fullwidth", sub(MASS, '<mass value="\uff11\uff10"/>'), LINK1, "not a decimal"),
    ("mass nan", sub(MASS, '<mass value="nan"/>'), LINK1, "'nan' is not a decimal number"),
    ("mass empty", sub(MASS, '<mass value=""/>'), LINK1, "needs 1 number, got ''"),
    ("mass hex", sub(MASS, '<mass value="0x10"/>'), LINK1, "'0x10' is not a decimal"),
    (
        "mass negative",
        sub(MASS, '<mass value="-1"/>'),
        LINK1,
        "mass must be positive or zero, got -1.0",
    ),
    (
        "mass 1e308",
        sub(MASS, '<mass value="1e308"/>'),
        LINK1,
        "'1e308' exceeds the largest magnitude",
    ),
    ("mass 1e400", sub(MASS, '<mass value="1e400"/>'), LINK1, "'1e400' overflows double"),
    ("mass missing", sub(MASS, ""), LINK1, "has no <mass> element"),
    ("mass no value", sub(MASS, "<mass/>"), LINK1, "<mass> has no value"),
    (
        "inertia missing",
        sub('<inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.04"/>', ""),
        LINK1,
        "has no <inertia> element",
    ),
    ("ixx 1e308", sub(IXX, 'ixx="1e308"'), LINK1, "'1e308' exceeds"),
    ("ixx missing", sub(IXX, ""), LINK1, "<inertia> lacks ixx"),
    ("inertia not psd", sub(IXX, 'ixx="-0.5"'), LINK1, "not positive \\(semi-\\)definite"),
    (
        "com 1 number",
        sub('<origin xyz="0.1 0.05 0.2"', '<origin xyz="0.1"'),
        LINK1,
        "<origin xyz> needs 3 numbers, got '0.1'",
    ),
    ("com nan", sub('<origin xyz="0.1 0.05 0.2"', '<origin xyz="nan 0 0"'), LINK1, "'nan'"),
    (
        "rpy 1 number",
        sub(ORIGIN, '<origin xyz="0 0 0" rpy="0"/>'),
        "joint 'joint1'",
        "<origin rpy> needs 3 numbers, got '0'",
    ),
    (
        "xyz 4 numbers",
        sub(ORIGIN, '<origin xyz="0 0 0 0"/>'),
        "joint 'joint1'",
        "needs 3 numbers, got '0 0 0 0'",
    ),
    ("xyz 1e308", sub(ORIGIN, '<origin xyz="1e308 0 0"/>'), "joint 'joint1'", "'1e308' exceeds"),
    ("axis without xyz", sub(AXIS, "<axis/>"), "joint 'joint1'", "<axis> has no xyz"),
    ("axis zero", sub(AXIS, '<axis xyz="0 0 0"/>'), "joint 'joint1'", "'0 0 0' is the zero vector"),
    ("axis nan", sub(AXIS, '<axis xyz="nan 0 0"/>'), "joint 'joint1'", "'nan' is not a decimal"),
    ("axis overflow", sub(AXIS, '<axis xyz="1e400 0 0"/>'), "joint 'joint1'", "overflows"),
    (
        "lower > upper",
        sub(LIMIT, '<limit lower="3" upper="2"'),
        "joint 'joint1'",
        "lower 3.0 > upper 2.0",
    ),
    (
        "negative damping",
        sub(DYNAMICS, '<dynamics damping="-1" friction="0"/>'),
        "joint 'joint1'",
        "<dynamics damping> must be >= 0, got -1.0",
    ),
    (
        "negative friction",
        sub(DYNAMICS, '<dynamics damping="0" friction="-0.5"/>'),
        "joint 'joint1'",
        "<dynamics friction> must be >= 0, got -0.5",
    ),
    (
        "negative effort",
        sub('effort="100"', 'effort="-1"'),
        "joint 'joint1'",
        "<limit effort> must be >= 0",
    ),
    (
        "no limit",
        sub('<limit lower="-2" upper="2" effort="100" velocity="5"/>', ""),
        "joint 'joint1'",
        "has no <limit> element",
    ),
    (
        "two inertials",
        sub("<inertial>", "<inertial/><inertial>"),
        "link 'link1'",
        "2 <inertial> elements",
    ),
    (
        "spherical",
        sub('type="revolute"', 'type="spherical"'),
        "joint 'joint1'",
        "unsupported joint type 'spherical'",
    ),
    (
        "floating",
        sub('type="revolute"', 'type="floating"'),
        "joint 'joint1'",
        "floating joints are not supported",
    ),
    ("no parent", sub('<parent link="base"/>', ""), "joint 'joint1'", "has no <parent>"),
    (
        "missing link",
        sub('<parent link="link1"/>', '<parent link="link_7"/>'),
        "joint 'joint2'",
        "parent link 'link_7' is not defined",
    ),
    (  # no warning about the padded mass before the refusal
        "padded mass, indefinite inertia",
        lambda t: t.replace(MASS, '<mass value="10 "/>', 1).replace(IXX, 'ixx="-0.5"', 1),
        LINK1,
        "not positive \\(semi-\\)definite",
    ),
    ("unnamed link", sub('<link name="base"/>', "<link/>"), None, "a <link> has no name"),
]


@pytest.mark.parametrize(
    ("mutate", "element", "pattern"), [c[1:] for c in BROKEN], ids=[c[0] for c in BROKEN]
)
def test_broken_urdf_is_refused_naming_element_and_value(write_urdf, mutate, element, pattern):
    path = write_urdf(mutate(BASE))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a refusal, not a warning
        with pytest.raises(URDFError) as info:
            pinadapt.load_robot(path)
    message = str(info.value)
    assert re.search(pattern, message), message
    assert message.startswith(f"{path}: ") and "\n" not in message
    assert info.value.element == element
    if element is not None:
        assert re.search(r"\(line \d+\)", message)


def test_dtd_entities_are_refused(write_urdf):
    text = BASE.replace(
        '<?xml version="1.0"?>', '<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY m "10">]>'
    ).replace(MASS, '<mass value="&m;"/>')
    with pytest.raises(URDFError, match="DTD entity declaration 'm'"):
        pinadapt.load_robot(write_urdf(text))


def test_xacro_is_refused_with_the_fix(write_urdf):
    text = BASE.replace("</robot>", '<xacro:macro name="x"/></robot>')
    with pytest.raises(URDFError, match="is a xacro file .*expand it first"):
        pinadapt.load_robot(write_urdf(text))


def test_joint_loop_is_refused(write_urdf):
    text = BASE.replace('<parent link="base"/>', '<parent link="link2"/>').replace(
        '<link name="base"/>', ""
    )
    with pytest.raises(URDFError, match="exactly one root link, found 0.*loop"):
        pinadapt.load_robot(write_urdf(text))


@pytest.mark.parametrize("source", [3, None, 1.5, ["ur5"], b"ur5"])
def test_wrong_argument_types(source):
    with pytest.raises(InputError, match="URDF path or a robot name"):
        pinadapt.load_robot(source)


def test_symlink_loop(tmp_path):
    (tmp_path / "a.urdf").symlink_to(tmp_path / "b.urdf")
    (tmp_path / "b.urdf").symlink_to(tmp_path / "a.urdf")
    with pytest.raises(URDFError, match="symlink loop"):
        pinadapt.load_robot(tmp_path / "a.urdf")


# What Pinocchio alone gets wrong silently, loaded as the file means it.
@pytest.mark.parametrize(
    ("mutate", "check"),
    [
        (sub(MASS, '<mass value="10 "/>'), lambda m: m.inertias[1].mass == 10.0),
        (sub(MASS, '<mass value="\n 10\t"/>'), lambda m: m.inertias[1].mass == 10.0),
        (sub(AXIS, '<axis xyz="0 0 2"/>'), lambda m: m.joints[1].shortname() == "JointModelRZ"),
        (
            sub(AXIS, '<axis xyz="0 0 1e-300"/>'),
            lambda m: m.joints[1].shortname() == "JointModelRZ",
        ),
        (sub(AXIS, ""), lambda m: m.joints[1].shortname() == "JointModelRX"),  # URDF default
        (sub("<inertial>", "<visual><geometry/></visual><inertial>"), lambda m: m.nv == 2),
        (
            sub(
                "<inertial>",
                '<collision><geometry><capsule radius="1" length="2"/></geometry>'
                "</collision><inertial>",
            ),
            lambda m: m.nv == 2,
        ),
    ],
    ids=[
        "mass with trailing space",
        "mass with XML spaces",
        "axis of norm 2",
        "tiny axis",
        "no axis",
        "empty geometry",
        "capsule",
    ],
)
def test_what_pinocchio_misreads_loads_as_meant(write_urdf, mutate, check, request):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = pinadapt.load_robot(write_urdf(mutate(BASE)))
    assert check(robot.model)
    padded = "spaces around it, read without the spaces: link 'link1' <inertial> <mass value>"
    told = any(padded in str(w.message) for w in caught)
    assert told == request.node.callspec.id.startswith("mass with")


# -- wild files: load, warn ---------------------------------------------------------------

WILD = [
    (
        "pybullet/kuka_iiwa.urdf",
        "link 'lbr_iiwa_link_0' <inertial>.*mass 0 kg with a nonzero inertia.*used as given",
    ),
    ("pybullet/franka_panda.urdf", "link 'panda_link8' <inertial>.*mass 0 kg"),
    ("airo-models/ur5e.urdf", "undeclared XML namespace prefix 'drake:' \\(line 166\\)"),
    ("drake/Acrobot.urdf", "parent link 'world', which is not defined: assumed to be the fixed"),
    (
        "mani-skill/follower_arm_v1.1.urdf",
        "joint 'joint_1' <limit> .*no effort and no velocity: assumed unlimited",
    ),
]


@pytest.mark.parametrize(("file", "pattern"), WILD, ids=[w[0] for w in WILD])
def test_wild_urdfs_load_with_a_warning(file, pattern):
    path = DATA / file
    with pytest.warns(PinadaptWarning, match=pattern):
        robot = pinadapt.load_robot(path)
    assert robot.nv > 0
    assert_model_matches_file(robot.model, path)


def test_massless_link_keeps_its_inertia(write_urdf):
    text = BASE.replace(MASS, '<mass value="0"/>', 2)
    with pytest.warns(pinadapt.URDFWarning, match="link 'link1' <inertial>"):
        robot = pinadapt.load_robot(write_urdf(text))
    assert robot.model.inertias[1].mass == 0
    np.testing.assert_allclose(np.diag(robot.model.inertias[1].inertia), [0.02, 0.03, 0.04])


def test_limit_without_effort_is_unlimited(write_urdf):
    text = BASE.replace('effort="100" velocity="5"', 'velocity="5"')
    with pytest.warns(PinadaptWarning, match="has no effort: assumed unlimited"):
        robot = pinadapt.load_robot(write_urdf(text))
    assert robot.effort_limit.tolist() == [np.inf, np.inf]
    assert robot.model.velocityLimit.tolist() == [5.0, 5.0]


# -- the loaded model is what the file says -------------------------------------------------


def _numbers(text, count):
    values = [float(x) for x in text.split()]
    assert len(values) == count
    return values


def _file_view(path):
    """An independent reading of the file: per link (mass, first moment, inertia about the link
    origin) and per joint (type, origin, axis, limits, damping, friction).
    """
    text = re.sub(r"(</?|\s)(\w+):(?!//)", r"\1\2_", Path(path).read_text())  # no namespaces
    root = ElementTree.fromstring(text)
    links = {}
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            links[link.get("name")] = (0.0, np.zeros(3), np.zeros((3, 3)))
            continue
        origin = inertial.find("origin")
        xyz = _numbers(origin.get("xyz", "0 0 0"), 3) if origin is not None else [0.0] * 3
        rpy = _numbers(origin.get("rpy", "0 0 0"), 3) if origin is not None else [0.0] * 3
        e = {k: float(v) for k, v in inertial.find("inertia").attrib.items()}
        inertia = np.array(
            [
                [e["ixx"], e["ixy"], e["ixz"]],
                [e["ixy"], e["iyy"], e["iyz"]],
                [e["ixz"], e["iyz"], e["izz"]],
            ]
        )
        R = pin.rpy.rpyToMatrix(*rpy)
        links[link.get("name")] = (
            float(inertial.find("mass").get("value")),
            np.array(xyz),
            R @ inertia @ R.T,
        )
    joints = {}
    for joint in root.findall("joint"):
        origin = joint.find("origin")
        xyz = _numbers(origin.get("xyz", "0 0 0"), 3) if origin is not None else [0.0] * 3
        rpy = _numbers(origin.get("rpy", "0 0 0"), 3) if origin is not None else [0.0] * 3
        axis = joint.find("axis")
        limit, dynamics = joint.find("limit"), joint.find("dynamics")
        joints[joint.get("name")] = {
            "type": joint.get("type"),
            "parent": joint.find("parent").get("link"),
            "child": joint.find("child").get("link"),
            "origin": pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.array(xyz)),
            "axis": np.array(_numbers(axis.get("xyz"), 3) if axis is not None else [1, 0, 0]),
            "limit": {} if limit is None else {k: float(v) for k, v in limit.attrib.items()},
            "dynamics": {}
            if dynamics is None
            else {k: float(v) for k, v in dynamics.attrib.items()},
        }
    return links, joints


def assert_model_matches_file(model, path):
    """Every body's inertia, joint type, axis, placement, limits, damping and friction of
    ``model`` equal what the file says (read independently of pinadapt).
    """
    links, joints = _file_view(path)
    data = model.createData()
    q = pin.neutral(model)
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    # body inertias: each link's mass, first moment and inertia about its joint's origin,
    # the link placed by the model's own frame of that link
    total = np.zeros((model.njoints, 10))
    for name, (mass, com, inertia) in links.items():
        frame = model.frames[model.getFrameId(name, pin.FrameType.BODY)]
        c = frame.placement.act(com)  # COM in the joint frame
        R = frame.placement.rotation
        about = R @ inertia @ R.T + mass * (c @ c * np.eye(3) - np.outer(c, c))
        total[frame.parentJoint] += np.r_[
            mass, mass * c, about[[0, 0, 1, 0, 1, 2], [0, 1, 1, 2, 2, 2]]
        ]
    for j in range(model.njoints):
        np.testing.assert_allclose(
            model.inertias[j].toDynamicParameters(), total[j], rtol=1e-9, atol=1e-9
        )
    # link placements: the file's joint origins composed along the tree
    for name, joint in joints.items():
        parent = data.oMf[model.getFrameId(joint["parent"], pin.FrameType.BODY)]
        child = data.oMf[model.getFrameId(joint["child"], pin.FrameType.BODY)]
        meant = parent * joint["origin"]
        np.testing.assert_allclose(child.homogeneous, meant.homogeneous, atol=1e-9)
        if joint["type"] == "fixed":
            assert not model.existJointName(name)
            continue
        j = model.getJointId(name)
        axis = joint["axis"] / np.linalg.norm(joint["axis"])
        S = np.asarray(data.joints[j].S).ravel()
        meant_s = np.r_[axis, 0, 0, 0] if joint["type"] == "prismatic" else np.r_[0, 0, 0, axis]
        np.testing.assert_allclose(S, meant_s, atol=1e-12)
        assert (model.nqs[j] == 2) == (joint["type"] == "continuous")
        v, limit, dynamics = model.idx_vs[j], joint["limit"], joint["dynamics"]
        assert model.effortLimit[v] == limit.get("effort", np.inf)
        assert model.velocityLimit[v] == limit.get("velocity", np.inf)
        assert model.damping[v] == dynamics.get("damping", 0.0)
        assert model.friction[v] == dynamics.get("friction", 0.0)
        if joint["type"] in ("revolute", "prismatic"):
            iq = model.idx_qs[j]
            assert model.lowerPositionLimit[iq] == limit.get("lower", 0.0)
            assert model.upperPositionLimit[iq] == limit.get("upper", 0.0)


@pytest.mark.parametrize("name", pinadapt.robot_names())
def test_every_listed_robot_loads_as_its_file_says(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PinadaptWarning)
        robot = pinadapt.load_robot(name)
    assert_model_matches_file(robot.uncoupled()[0], robot.files.urdf)


@pytest.mark.parametrize("name", ["two_link", "ur5", "panda", "baxter", "talos_arm"])
def test_same_model_as_pinocchio_on_clean_files(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PinadaptWarning)
        robot = pinadapt.load_robot(name)
    with captured_output() as output:
        direct = pin.buildModelFromUrdf(str(robot.files.urdf))
    assert "Error" not in output.text
    model = robot.uncoupled()[0]  # the joints as the file has them, mimic joints free
    assert list(model.names) == list(direct.names)
    assert [f.name for f in model.frames] == [f.name for f in direct.frames]
    for j in range(model.njoints):
        np.testing.assert_allclose(
            model.inertias[j].toDynamicParameters(),
            direct.inertias[j].toDynamicParameters(),
            rtol=0,
            atol=1e-12,
        )
        np.testing.assert_allclose(
            model.jointPlacements[j].homogeneous, direct.jointPlacements[j].homogeneous, atol=1e-12
        )
    for field in (
        "damping",
        "friction",
        "effortLimit",
        "velocityLimit",
        "lowerPositionLimit",
        "upperPositionLimit",
    ):
        np.testing.assert_array_equal(getattr(model, field), getattr(direct, field))
    if robot.mimic is not None:
        assert_same_dynamics_as_pinocchio_mimic(robot)


def assert_same_dynamics_as_pinocchio_mimic(robot, states=5):
    """The robot's coupled model moves as Pinocchio's own mimic model of the file
    (``buildModelFromUrdf(mimic=True)``): M(q) and the inverse dynamics at random states,
    without armature (the SRDF's is not in the file).
    """
    with captured_output():
        direct = pin.buildModelFromUrdf(str(robot.files.urdf), mimic=True)
    assert (robot.nq, robot.nv) == (direct.nq, direct.nv)
    assert robot.joint_names == [direct.names[j] for j in range(1, direct.njoints) if direct.nvs[j]]
    free, q0 = robot.uncoupled()
    free.armature = np.zeros(free.nv)
    bare = pinadapt.Robot(robot.name, free, robot.files, q0, robot.couplings)
    rng = np.random.default_rng(3)
    for _ in range(states):
        q = pin.integrate(direct, pin.neutral(direct), rng.uniform(-1, 1, direct.nv))
        v, a = rng.normal(size=(2, direct.nv))
        # a fresh Data each call: Pinocchio's mimic CRBA drifts on a reused one
        np.testing.assert_allclose(
            bare.mass_matrix(q), pin.crba(direct, direct.createData(), q), rtol=0, atol=1e-12
        )
        np.testing.assert_allclose(
            bare.mass_matrix(q) @ a + bare.mimic.bias(q, v),
            pin.rnea(direct, direct.createData(), q, v, a),
            atol=1e-10,
        )


# -- limits and silence, in subprocesses (a crash must fail the test, not kill pytest) -------


def run_python(code, timeout=60):
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout
    )


def chain_text(n_links, moving=1):
    """A chain of ``n_links`` links, the first ``moving`` on revolute joints, the rest fixed."""
    parts = ['<robot name="c"><link name="l0"/>']
    body = (
        '<inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" '
        'izz="1"/></inertial><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
    )
    for i in range(1, n_links + 1):
        revolute = i <= moving
        link = body.split("<axis")[0] if revolute else ""
        parts.append(
            f'<link name="l{i}">{link}</link><joint name="j{i}" '
            f'type="{"revolute" if revolute else "fixed"}"><parent link="l{i - 1}"/>'
            f'<child link="l{i}"/><origin xyz="0 0 0.1"/>'
            f"{'<axis' + body.split('<axis')[1] if revolute else ''}</joint>"
        )
    return "\n".join(parts) + "</robot>"


@pytest.mark.parametrize(
    ("make", "pattern"),
    [
        (lambda: chain_text(100_000), f"more than {MAX_LINKS} <link> elements.*MAX_LINKS"),
        (lambda: chain_text(MAX_DOF + 1, moving=MAX_DOF + 1), f"at most {MAX_DOF} \\(MAX_DOF\\)"),
        (
            lambda: chain_text(2) + "<!--" + "x" * MAX_FILE_BYTES + "-->",
            f"at most {MAX_FILE_BYTES // 2**20} MiB \\(MAX_FILE_BYTES\\)",
        ),
        (lambda: "<robot>" + "<a>" * 200 + "</a>" * 200 + "</robot>", "nested more than 100"),
    ],
    ids=["100k fixed links", "too many joints", "file too large", "deep XML"],
)
def test_limits_refuse_fast_in_a_subprocess(tmp_path, make, pattern):
    path = tmp_path / "big.urdf"
    path.write_text(make())
    result = run_python(
        "import pinadapt\n"
        f"try:\n    pinadapt.load_robot({str(path)!r})\n"
        "except pinadapt.URDFError as err:\n    print(err)\n"
    )
    assert result.returncode == 0, result.stderr[-500:]
    assert re.search(pattern, result.stdout), result.stdout


def test_parsers_print_nothing(tmp_path):
    cases = [
        BASE.replace(MASS, '<mass value="10 "/>'),  # Pinocchio alone prints "Error:" lines
        BASE.replace("</robot>", ""),
        BASE.replace(AXIS, "<axis/>"),
        BASE.replace('<parent link="base"/>', '<parent link="world"/>').replace(
            '<link name="base"/>', ""
        ),
        (DATA / "airo-models" / "ur5e.urdf").read_text(),
        (DATA / "mani-skill" / "follower_arm_v1.1.urdf").read_text(),
    ]
    paths = []
    for i, text in enumerate(cases):
        paths.append(str(tmp_path / f"case{i}.urdf"))
        Path(paths[-1]).write_text(text)
    result = run_python(
        "import warnings, pinadapt\nwarnings.simplefilter('ignore')\n"
        f"for path in {paths!r}:\n"
        "    try:\n        pinadapt.load_robot(path)\n"
        "    except pinadapt.PinadaptError:\n        pass\n"
        "pinadapt.load_robot('talos_arm')\n"
    )
    assert result.returncode == 0
    assert result.stdout == "" and result.stderr == ""


def test_robot_without_name_warns(write_urdf):
    with pytest.warns(PinadaptWarning, match="<robot> has no name: called 'robot'"):
        robot = pinadapt.load_robot(write_urdf(BASE.replace(' name="test_arm"', "")))
    assert robot.model.name == "robot"


def _warnings_of(text):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        read_urdf("arm.urdf", text)
    return [str(w.message) for w in caught]


def test_padded_numbers_are_counted_in_the_warning():
    one = BASE.replace(MASS, '<mass value=" 2.0"/>', 1)
    assert any("1 number with spaces around it, read" in m for m in _warnings_of(one))
    two = one.replace(IXX, 'ixx="0.02 "', 1)
    assert any("2 numbers with spaces around them, read" in m for m in _warnings_of(two))
    three = two.replace(MASS, '<mass value="2.0 "/>', 1)
    (said,) = [m for m in _warnings_of(three) if "spaces around" in m]
    assert said.startswith("arm.urdf: 3 numbers") and "; ..." not in said and said.count(";") == 2
    four = three.replace('iyy="0.03"', 'iyy=" 0.03"', 1)
    (said,) = [m for m in _warnings_of(four) if "spaces around" in m]
    assert said.startswith("arm.urdf: 4 numbers") and said.count(";") == 3 and "; ... (" in said
    # a valid <mimic> is modelled (tests/test_mimic.py), so it says nothing
    mimic = '<mimic joint="joint1"/>'
    one = BASE.replace(DYNAMICS, DYNAMICS + mimic, 2).replace(DYNAMICS + mimic, DYNAMICS, 1)
    assert not any("mimic" in m for m in _warnings_of(one))


def test_the_largest_magnitude_itself_is_accepted():
    at = BASE.replace(DYNAMICS, '<dynamics damping="1e9" friction="0.0"/>', 1)
    assert read_urdf("arm.urdf", at).joints[0].damping == 1e9
    beyond = BASE.replace(DYNAMICS, '<dynamics damping="1.000001e9" friction="0.0"/>', 1)
    with pytest.raises(URDFError, match="'1.000001e9' exceeds the largest magnitude"):
        read_urdf("arm.urdf", beyond)


def test_an_origin_with_only_xyz_or_only_rpy_defaults_the_other_to_zero(write_urdf):
    text = BASE.replace(ORIGIN, '<origin rpy="0 0 0.5"/>', 1).replace(
        '<origin xyz="0 0 0.3" rpy="0 0 0"/>', '<origin xyz="0 0 0.3"/>', 1
    )
    model = pinadapt.load_robot(write_urdf(text)).model
    first, second = model.jointPlacements[1], model.jointPlacements[2]
    np.testing.assert_allclose(first.translation, np.zeros(3))
    np.testing.assert_allclose(first.rotation, pin.rpy.rpyToMatrix(0, 0, 0.5), atol=1e-15)
    np.testing.assert_allclose(second.translation, [0, 0, 0.3])
    np.testing.assert_allclose(second.rotation, np.eye(3))


def test_odd_moments_warn_only_on_bodies_that_can_have_them():
    """A massless rod (one zero moment) still gets the massless warning; a body with a
    negative moment gets no triangle warning here (the building refuses it)."""
    rod = BASE.replace(MASS, '<mass value="0"/>', 1).replace(IXX, 'ixx="0"', 1)
    assert any("mass 0 kg with a nonzero inertia" in m for m in _warnings_of(rod))
    negative = BASE.replace(IXX, 'ixx="-0.5"', 1)
    assert not any("triangle" in m for m in _warnings_of(negative))


def test_inertia_warnings_give_the_moments_to_nine_decimals_and_only_when_due():
    """(0.0123456789123, 0.05, 0.07) breaks the triangle inequality with m0 != m1; a
    massless link with an all-zero inertia (a frame) is not odd."""
    odd = BASE.replace(IXX, 'ixx="0.0123456789123"', 1).replace('izz="0.04"', 'izz="0.07"', 1)
    odd = odd.replace('iyy="0.03"', 'iyy="0.05"', 1)
    (said,) = [m for m in _warnings_of(odd) if "triangle" in m]
    assert "principal moments [0.012345679, 0.05, 0.07] kg m^2" in said
    rod = BASE.replace(MASS, '<mass value="0"/>', 1).replace(IXX, 'ixx="0.0123456789123"', 1)
    (said,) = [m for m in _warnings_of(rod) if "mass 0 kg" in m]
    assert "(principal moments [0.012345679, 0.03, 0.04] kg m^2)" in said
    frame = BASE.replace(MASS, '<mass value="0"/>', 1).replace(
        '<inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.04"/>',
        '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>',
        1,
    )
    assert _warnings_of(frame) == []


def test_a_fixed_joint_is_described_with_its_documented_defaults():
    text = chain_urdf(["revolute", "fixed"], damping=0.5, friction=0.25)
    fixed = read_urdf("arm.urdf", text).joints[1]
    assert fixed.type == "fixed" and fixed.axis == (1.0, 0.0, 0.0)
    assert (fixed.lower, fixed.upper, fixed.effort, fixed.velocity) == (None, None, np.inf, np.inf)
    assert (fixed.damping, fixed.friction) == (0.0, 0.0)  # its <dynamics> moves nothing


def test_position_limits_may_exceed_the_largest_magnitude():
    """lower="-1e16" upper="1e16" (how many URDFs write an unlimited revolute joint) load."""
    text = BASE.replace(LIMIT, '<limit lower="-1e16" upper="1e16"', 1)
    joint = read_urdf("arm.urdf", text).joints[0]
    assert (joint.lower, joint.upper) == (-1e16, 1e16)


def test_limit_defaults_large_efforts_and_the_line_of_a_negative_one():
    """lower and upper default to 0 (the URDF spec); effort and velocity have no magnitude
    bound; a negative effort is refused naming the <limit>'s own line."""
    bare = BASE.replace('<limit lower="-2" upper="2" effort="100"', '<limit effort="1e12"', 1)
    joint = read_urdf("arm.urdf", bare).joints[0]
    assert (joint.lower, joint.upper, joint.effort, joint.velocity) == (0.0, 0.0, 1e12, 5.0)
    negative = BASE.replace('effort="100"', 'effort="-1"', 1)
    line = negative[: negative.index('effort="-1"')].count("\n") + 1
    with pytest.raises(URDFError, match=rf"<limit effort> must be >= 0, got -1.0 \(line {line}\)"):
        read_urdf("arm.urdf", negative)


def test_a_huge_axis_is_normalised_without_overflow():
    text = BASE.replace(AXIS, '<axis xyz="1e300 0 -1e300"/>', 1)
    axis = read_urdf("arm.urdf", text).joints[0].axis
    np.testing.assert_allclose(axis, [2**-0.5, 0.0, -(2**-0.5)], rtol=1e-15)


@needs_plain_stack
def test_a_urdf_warning_points_at_the_callers_line(write_urdf):
    path = write_urdf(BASE.replace(MASS, '<mass value=" 2.0"/>', 1))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        line = sys._getframe().f_lineno + 1
        pinadapt.load_robot(path)
    (padded,) = [w for w in caught if "spaces around" in str(w.message)]
    assert (padded.filename, padded.lineno) == (__file__, line)


def test_tree_errors_list_at_most_five_links():
    """Seven links beside the chain: eight roots, five of them named."""
    extra = "".join(f'  <link name="loose{i}"/>\n' for i in range(7))
    with pytest.raises(
        URDFError, match=r"found 8: \['base', 'loose0', 'loose1', 'loose2', 'loose3'\]$"
    ):
        read_urdf("arm.urdf", BASE.replace("</robot>", extra + "</robot>"))


def test_links_in_a_loop_beside_the_tree_are_named_as_not_connected():
    """A ring of seven links beside the tree: not connected, the first five (sorted) named."""
    ring = "".join(
        f'  <link name="r{i}"/>\n  <joint name="j{i}" type="fixed"><parent link="r{i}"/>'
        f'<child link="r{(i + 1) % 7}"/></joint>\n'
        for i in range(7)
    )
    with pytest.raises(
        URDFError, match=r"not connected to the root 'base': \['r0', 'r1', 'r2', 'r3', 'r4'\]$"
    ):
        read_urdf("arm.urdf", BASE.replace("</robot>", ring + "</robot>"))


def test_inertia_tolerance_is_relative_above_one_kg_m2():
    from pinadapt.model.urdf import inertia_tolerance

    assert inertia_tolerance(np.array([0.1, 0.2, 0.3])) == 1e-9
    assert inertia_tolerance(np.array([0.0, 1.5, 1.5])) == pytest.approx(1.5e-9, rel=1e-15)
    assert inertia_tolerance(np.array([0.0, 1.0, 10.0])) == pytest.approx(1e-8, rel=1e-15)


def test_xml_depth_and_top_level_counts_are_limited_exactly():
    """MAX_XML_DEPTH nested elements parse, one more is refused; max_top (tag, n, name)
    lets n such children of the root through and refuses the (n + 1)-th, naming it."""
    from pinadapt.model.xmltree import MAX_XML_DEPTH, XMLRefused, parse_xml

    def nested(depth):
        return ("<a>" * depth + "</a>" * depth).encode()

    parse_xml(nested(MAX_XML_DEPTH))
    with pytest.raises(XMLRefused, match=f"nested more than {MAX_XML_DEPTH} deep"):
        parse_xml(nested(MAX_XML_DEPTH + 1))
    limit = ("link", 2, "MAX_TEST")
    parse_xml(b"<robot><link/><joint/><link/></robot>", max_top=limit)
    with pytest.raises(
        XMLRefused, match=r"more than 2 <link> elements \(line 1\); pinadapt loads at most 2 \(MAX"
    ):
        parse_xml(b"<robot><link/><link/><link/></robot>", max_top=limit)
    # Prefixes: declared ones (xmlns:name) are not reported, used undeclared ones are.
    text = b'<robot xmlns:xacro="x">\n<xacro:macro/><b:thing/></robot>'
    assert parse_xml(text).undeclared_prefixes == {"b": 2}


def test_bytes_that_are_not_utf8_are_named_unless_another_encoding_is_declared():
    from pinadapt.model.xmltree import XMLRefused, parse_xml

    latin = '<robot name="caf\xe9">\n<link name="\xe9"/></robot>'.encode("latin-1")
    with pytest.raises(XMLRefused, match=r"byte 0xe9 at line 1 is not UTF-8: save the file"):
        parse_xml(latin)
    with pytest.raises(XMLRefused, match=r"byte 0xe9 at line 2 is not UTF-8"):
        parse_xml(b"\n" + latin)  # a first line that is empty counts
    declared = b'<?xml version="1.0" encoding="utf-8"?>\n' + latin
    with pytest.raises(XMLRefused, match=r"byte 0xe9 at line 2 is not UTF-8"):
        parse_xml(declared)
    other = b'<?xml version="1.0" encoding="ISO-8859-1"?>\n' + latin
    assert parse_xml(other).root.attrib["name"] == "caf\xe9"  # declared: read as such
    no_hint = [
        "<robot>\n<é\x01/></robot>".encode(),  # an invalid token, but valid UTF-8
        b"<robot><a></robot>\n<!-- \xe9 -->",  # a mismatched tag comes first
        b'<?xml version="1.0" encoding="ISO-8859-1"?>\n<robot>\x01</robot>',  # declared
    ]
    for text in no_hint:
        with pytest.raises(XMLRefused) as info:
            parse_xml(text)
        message = str(info.value)
        assert "not UTF-8" not in message and not message.endswith("None"), message


ODD_TIP = """<?xml version="1.0"?>
<robot name="odd">
  <link name="base"/>
  <link name="link1">
    <inertial><origin xyz="0 0 0"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.02"/></inertial>
  </link>
  <link name="tip">
    <inertial><origin xyz="0 0 0"/><mass value="0"/>
      <inertia ixx="-0.01" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <link name="rod">
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="joint1" type="revolute"><parent link="base"/><child link="link1"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="fix" type="fixed"><parent link="link1"/><child link="tip"/></joint>
  <joint name="joint2" type="revolute"><parent link="link1"/><child link="rod"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""


def test_an_indefinite_link_on_a_singular_but_semidefinite_body_is_used_as_given(write_urdf):
    """link1 + tip has the moments (0, 0.01, 0.02): semi-definite, so the tip is warned
    about, with the body's smallest moment, not refused; the point mass 'rod' (all moments
    0) is not indefinite and says nothing. The warning points at this file.
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = pinadapt.load_robot(write_urdf(ODD_TIP))
    said = [w for w in caught if issubclass(w.category, PinadaptWarning)]
    assert len(said) == 1, [str(w.message) for w in said]
    message = str(said[0].message)
    assert "link 'tip' <inertial>: inertia is not positive (semi-)definite" in message
    assert "carries it is (smallest moment 0), so it is used as given" in message
    assert UNDER_MUTMUT or said[0].filename == __file__
    np.testing.assert_allclose(
        np.linalg.eigvalsh(robot.model.inertias[1].inertia), [0, 0.01, 0.02], atol=1e-15
    )


def test_exactly_max_dof_moving_joints_load(write_urdf):
    robot = pinadapt.load_robot(write_urdf(chain_text(MAX_DOF, moving=MAX_DOF)))
    assert robot.nv == MAX_DOF


def test_captured_output_takes_both_descriptors_exactly_and_leaves_them(capfd):
    """What C++ would write on descriptors 1 and 2 ends in output.text, in order, bytes that
    are not UTF-8 replaced, and nothing reaches the terminal; the descriptors work after.
    """
    with captured_output() as output:
        os.write(1, b"out ")
        os.write(2, b"err \xff")
    assert output.text == "out err \ufffd"
    os.write(1, b"after")
    os.write(2, b"after too")
    assert capfd.readouterr() == ("after", "after too")


def test_signed_effort_and_velocity_limits_are_the_files(write_urdf):
    robot = pinadapt.load_robot(write_urdf(BASE))
    model = robot.model
    np.testing.assert_array_equal(model.upperEffortLimit, [100, 100])
    np.testing.assert_array_equal(model.lowerEffortLimit, [-100, -100])
    np.testing.assert_array_equal(model.upperVelocityLimit, [5, 5])
    np.testing.assert_array_equal(model.lowerVelocityLimit, [-5, -5])


def test_a_built_model_that_differs_from_its_file_is_refused(write_urdf):

    description = read_urdf(write_urdf(BASE), warn_now=False)
    model = build_model(description)
    heavier = model.copy()
    heavier.inertias[1] = pin.Inertia(9.0, heavier.inertias[1].lever, heavier.inertias[1].inertia)
    with pytest.raises(URDFError, match="Pinocchio built .* the file says"):
        compare(heavier, description)


def _tampered(model, how):
    """A copy of ``model`` with one thing changed (see the test's cases)."""
    model = model.copy()
    if how == "mass":
        i = model.inertias[1]
        model.inertias[1] = pin.Inertia(i.mass + 3.5e-9, i.lever, i.inertia)
    elif how == "placement":
        placement = model.jointPlacements[2].copy()
        placement.translation = placement.translation + np.array([0.0, 0.0, 1.6e-9])
        model.jointPlacements[2] = placement
    elif how == "damping":
        model.damping = np.array([0.0, 1e-3])
    elif how == "effort":
        model.effortLimit = np.array([100.0, 5.0])
    elif how == "frame":
        frame = next(i for i, f in enumerate(model.frames) if f.name == "link2")
        moved = model.frames[frame].placement.copy()
        moved.translation = moved.translation + np.array([1e-6, 0.0, 0.0])
        model.frames[frame].placement = moved
    return model


@pytest.mark.parametrize(
    "how, pattern",
    [
        ("mass", "inertial parameters"),  # 3.5e-9 kg on a 2 kg link: above 1e-9 (1 + 2)
        ("placement", "built placement"),  # 1.6e-9 m on 0.3 m: above 1e-9 (1 + 0.3)
        ("damping", "damping, friction, effort"),
        ("effort", "damping, friction, effort"),  # 5 N m where the file says unlimited
        ("frame", "placed it on joint 'joint2' differently"),
    ],
)
def test_each_difference_between_the_built_model_and_its_file_is_refused(write_urdf, how, pattern):
    # joint2's <limit> without effort: unlimited (inf) in the file
    text = BASE.replace('effort="100" velocity="5"', 'velocity="5"').replace(
        'velocity="5"', 'effort="100" velocity="5"', 1
    )
    description = read_urdf(write_urdf(text), warn_now=False)  # joint2: no effort (inf)
    model = build_model(description)
    compare(model, description)  # as built: the same
    with pytest.raises(URDFError, match=pattern):
        compare(_tampered(model, how), description)


def test_a_joint_axis_other_than_the_files_is_refused(write_urdf):
    from dataclasses import replace

    description = read_urdf(write_urdf(BASE), warn_now=False)
    model = build_model(description)
    turned = replace(description.joints[0], axis=(0.0, 1.0, 0.0))
    other = replace(description, joints=(turned, *description.joints[1:]))
    with pytest.raises(URDFError, match="joint of motion"):
        compare(model, other)


def test_a_model_with_other_joints_is_refused_with_their_names(write_urdf):
    description = read_urdf(write_urdf(BASE), warn_now=False)
    single = read_urdf(write_urdf(chain_urdf(["revolute"]), "one.urdf"), warn_now=False)
    with pytest.raises(URDFError, match=r"built joints \['joint1'\], the file has moving joints"):
        compare(build_model(single), description)


def test_a_difference_within_the_tolerance_is_accepted(write_urdf):
    """2e-9 kg on the 2 kg link: within 1e-9 (1 + 2) of the file, so the same model."""
    description = read_urdf(write_urdf(BASE), warn_now=False)
    model = build_model(description).copy()
    i = model.inertias[1]
    model.inertias[1] = pin.Inertia(i.mass + 2e-9, i.lever, i.inertia)
    compare(model, description)


@needs_plain_stack
@pytest.mark.parametrize("package", ["neighbour", "pinadapt_compiled"])
def test_a_urdf_warning_points_at_a_caller_beside_the_package(write_urdf, package):
    """'Outside pinadapt' is outside the package's own directory, not its parent's, nor a
    directory whose name begins with 'pinadapt': a caller in a neighbouring package of the
    same site-packages (here a function compiled with such a file name) is the one warned."""
    path = write_urdf(BASE.replace(MASS, '<mass value=" 2.0"/>', 1))
    neighbour = str(Path(pinadapt.__file__).resolve().parents[1] / package / "caller.py")
    scope: dict = {"load_robot": pinadapt.load_robot}
    exec(compile("def call(path):\n    return load_robot(path)\n", neighbour, "exec"), scope)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        scope["call"](path)
    (padded,) = [w for w in caught if "spaces around" in str(w.message)]
    assert (padded.filename, padded.lineno) == (neighbour, 2)
