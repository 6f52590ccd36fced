"""Bad input gives a pinadapt error that names the problem, never a dependency traceback."""

import warnings

import numpy as np
import pytest

import pinadapt
from helpers import chain_urdf
from pinadapt import InputError, PinadaptError, UnknownRobotError, URDFError
from pinadapt.model.files import two_link_urdf


def load_text(write_urdf, text):
    return pinadapt.load_robot(write_urdf(text))


@pytest.mark.parametrize(
    "source", ["http://example.com/arm.urdf", "https:/x/arm.urdf", "package://arm/arm.urdf"]
)
def test_url_is_refused_saying_urls_are_not_fetched(source):
    with pytest.raises(URDFError) as info:
        pinadapt.load_robot(source)
    message = str(info.value)
    assert message.startswith(source + ":")  # the text as given, not Path's "http:/"
    assert "URLs are not fetched" in message


def test_local_path_that_looks_like_a_url_still_loads(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "http:").mkdir()
    (tmp_path / "http:" / "arm.urdf").write_bytes(two_link_urdf().read_bytes())
    assert pinadapt.load_robot("http://arm.urdf").nv == 2


def test_missing_file_names_the_path(tmp_path):
    path = tmp_path / "nowhere" / "arm.urdf"
    with pytest.raises(URDFError, match="file not found") as info:
        pinadapt.load_robot(path)
    assert str(path) in str(info.value)


def test_a_folder_is_not_a_urdf(tmp_path):
    folder = tmp_path / "robot.urdf"
    folder.mkdir()
    with pytest.raises(URDFError, match="is a folder, not a URDF file"):
        pinadapt.load_robot(folder)


def test_unknown_name_lists_the_valid_ones():
    with pytest.raises(UnknownRobotError) as info:
        pinadapt.load_robot("ur55")
    message = str(info.value)
    assert "'ur55'" in message and "ur5" in message and "two_link" in message
    assert "ur5" in info.value.choices


def test_floating_base_name_is_refused_clearly():
    with pytest.raises(UnknownRobotError, match="floating-base"):
        pinadapt.load_robot("solo12")


def test_malformed_xml_says_where(write_urdf):
    text = chain_urdf(["revolute"]).replace("</robot>", "")
    with pytest.raises(URDFError, match=r"malformed XML: .*line \d+"):
        load_text(write_urdf, text)


def test_root_element_must_be_robot(write_urdf):
    with pytest.raises(URDFError, match="<robot>"):
        load_text(write_urdf, "<sdf><model name='x'/></sdf>")


def test_joint_naming_a_missing_link(write_urdf):
    text = chain_urdf(["revolute", "revolute"]).replace(
        '<parent link="link1"/>', '<parent link="link_7"/>'
    )
    with pytest.raises(URDFError, match="joint 'joint2': parent link 'link_7' is not defined"):
        load_text(write_urdf, text)


@pytest.mark.parametrize(
    ("mass", "inertia", "match"),
    [
        (-1.0, (0.1, 0.1, 0.1), "mass must be positive or zero, got -1.0"),
        (1.0, (-0.1, 0.1, 0.1), "not positive \\(semi-\\)definite"),
        ("nan", (0.1, 0.1, 0.1), "'nan' is not a decimal number"),
    ],
)
def test_bad_inertial_names_the_link(write_urdf, mass, inertia, match):
    text = chain_urdf(
        ["revolute", "revolute"], masses=[1.0, mass], inertias=[(0.1, 0.1, 0.1), inertia]
    )
    with pytest.raises(URDFError, match=match) as info:
        load_text(write_urdf, text)
    assert info.value.element == "link 'link2' <inertial>"


def test_triangle_inequality_only_warns(write_urdf):
    text = chain_urdf(["revolute"], inertias=[(0.01, 0.01, 0.5)])
    with pytest.warns(UserWarning, match="triangle inequality"):
        robot = load_text(write_urdf, text)
    assert robot.nv == 1  # loaded all the same
    # (0.01, 0.01, 0.02) is on the boundary (a flat disc): valid, no warning
    valid = chain_urdf(["revolute"], inertias=[(0.01, 0.01, 0.02)])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_text(write_urdf, valid)


def test_non_numeric_mass_is_a_parse_error(write_urdf):
    text = chain_urdf(["revolute"]).replace('<mass value="2.0"/>', '<mass value="heavy"/>')
    with pytest.raises(URDFError, match="<mass value> 'heavy': 'heavy' is not a decimal"):
        load_text(write_urdf, text)


@pytest.mark.parametrize("kind", ["floating", "planar"])
def test_floating_and_planar_joints_are_rejected(write_urdf, kind):
    with pytest.raises(
        URDFError, match=f"{kind} joints are not supported: pinadapt handles fixed-base"
    ):
        load_text(write_urdf, chain_urdf(["revolute", kind]))


def test_unknown_joint_type(write_urdf):
    with pytest.raises(
        URDFError,
        match=r"joint 'joint2': unsupported joint type 'spherical' \(supported: revolute, "
        r"continuous, prismatic, fixed\)",
    ):
        load_text(write_urdf, chain_urdf(["revolute", "spherical"]))


def test_revolute_joint_without_limits(write_urdf):
    text = chain_urdf(["revolute"]).replace(
        '<limit lower="-2" upper="2" effort="100" velocity="5"/>', ""
    )
    with pytest.raises(URDFError, match="<limit>"):
        load_text(write_urdf, text)


def test_two_roots(write_urdf):
    text = chain_urdf(["revolute"]).replace("</robot>", '<link name="stray"/></robot>')
    with pytest.raises(URDFError, match="exactly one root link, found 2"):
        load_text(write_urdf, text)


def test_duplicate_link_names(write_urdf):
    text = chain_urdf(["revolute"]).replace("</robot>", '<link name="link1"/></robot>')
    with pytest.raises(URDFError, match="link name 'link1' is used twice"):
        load_text(write_urdf, text)


def test_a_link_with_two_parents(write_urdf):
    text = chain_urdf(["revolute", "revolute"]).replace(
        '<parent link="link1"/>\n    <child link="link2"/>',
        '<parent link="base"/>\n    <child link="link1"/>',
    )
    with pytest.raises(URDFError, match="link 'link1' is already the child of joint 'joint1'"):
        load_text(write_urdf, text)


def test_no_moving_joint(write_urdf):
    with pytest.raises(URDFError, match="no moving joint"):
        load_text(write_urdf, chain_urdf(["fixed"]))


def test_nothing_is_printed_by_the_parsers(write_urdf, capfd):
    """Neither pinadapt's XML reader nor Pinocchio's URDF parser (run on accepted files and
    on files refused after the model is built) prints to stdout or stderr."""
    with pytest.raises(URDFError):
        load_text(write_urdf, chain_urdf(["revolute"]).replace("</robot>", ""))
    load_text(write_urdf, chain_urdf(["revolute", "prismatic", "continuous"]))
    with pytest.warns(UserWarning):
        load_text(write_urdf, chain_urdf(["revolute"], inertias=[(0.01, 0.01, 0.5)]))
    captured = capfd.readouterr()
    assert captured.out == "" and captured.err == ""


def test_wrong_array_sizes_name_the_argument(ur5):
    z = np.zeros(6)
    with pytest.raises(InputError, match=r"q must have shape \(6,\), got \(3,\)"):
        ur5.regressor(np.zeros(3), z, z, z)
    with pytest.raises(InputError, match="ddq_r must have shape"):
        ur5.regressor(z, z, z, np.zeros((6, 1)))
    with pytest.raises(InputError, match=r"dq has non-finite entries at \[2\]"):
        ur5.regressor(z, np.array([0, 0, np.nan, 0, 0, 0]), z, z)
    with pytest.raises(InputError, match="dq_r must have shape"):
        ur5.friction_regressor(np.zeros(5))


def test_continuous_joint_configuration_of_norm_zero():
    robot = pinadapt.load_robot("double_pendulum_continuous")
    with pytest.raises(InputError, match="norm zero"):
        robot.regressor(np.zeros(4), np.zeros(2), np.zeros(2), np.zeros(2))


def test_bad_payloads(two_link):
    with pytest.raises(InputError, match="no link or frame 'link9'.*link2"):
        two_link.with_payload(1.0, "link9")
    with pytest.raises(InputError, match="payload mass must be a positive number"):
        two_link.with_payload(-1.0, "link2")
    with pytest.raises(InputError, match="fixed to the base"):
        two_link.with_payload(1.0, "base")
    with pytest.raises(InputError, match=r"payload offset must have shape \(3,\)"):
        two_link.with_payload(1.0, "link2", offset=(1, 2))


def test_every_error_is_a_pinadapt_error():
    for cls in (
        URDFError,
        UnknownRobotError,
        InputError,
        pinadapt.SimulationError,
        pinadapt.EstimatorOverflowError,
        pinadapt.MissingExtraError,
    ):
        assert issubclass(cls, PinadaptError)


def test_bytes_that_are_not_utf8_are_named_with_their_line(tmp_path):
    text = two_link_urdf().read_bytes().replace(b"<robot", b"<!-- caf\xe9 -->\n<robot", 1)
    path = tmp_path / "latin.urdf"
    path.write_bytes(text)
    line = text[: text.index(b"\xe9")].count(b"\n") + 1
    with pytest.raises(URDFError, match=rf"byte 0xe9 at line {line} is not UTF-8"):
        pinadapt.load_robot(path)
    declared = text.replace(b'<?xml version="1.0"?>', b'<?xml version="1.0" encoding="latin-1"?>')
    path.write_bytes(declared)
    assert b"latin-1" in declared and pinadapt.load_robot(path).nv == 2
