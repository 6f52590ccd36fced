"""Case generators: URDF mutants (two_link, UR5), API calls, CLI options, Ctrl-C.

Everything is deterministic (seeded), so a case id always names the same input.
"""

from __future__ import annotations

import os
import random
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

from harness import Case

TWO_LINK = Path(__file__).resolve().parents[2] / "src" / "pinadapt" / "robots" / "two_link.urdf"
XMLDECL = '<?xml version="1.0"?>\n'

SCALARS = [
    "10 ",
    " 10",
    "1_0",
    "\u0661\u0660",
    "\uff11\uff10",
    "1e308",
    "-1e308",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "-0",
    "",
    "0x10",
    "1,5",
    "1.5.5",
    "+5",
    ".5",
    "5.",
    "1e-320",
    "1e400",
    "abc",
    "10\t",
    "10\n",
    "1d3",
    "0",
    "-1",
    "1e9",
    "1e-9",
    "&#49;0",
    "1e+02",
    "  ",
    "\u0661",
]
VECTORS = [
    "0",
    "0 0",
    "0 0 0 0",
    "nan 0 0",
    "0 0 inf",
    "1e308 1e308 0",
    "0,0,0",
    "  0  0  0  ",
    "0 0 0\n",
    "a b c",
    "",
    "1_0 0 0",
    "0 0 1e400",
    "1e308 0 0",
    "0\t0\t1",
    "1e-320 0 0",
    "-0 -0 -0",
    "0 1e154 1e154",
    "0 0 0.5 ",
]
AXES = [
    "0 0 0",
    "nan 0 0",
    "1e308 1e308 0",
    "1e-320 0 0",
    "-1 0 0",
    "2 0 0",
    "1 1 0",
    "0 0 -1",
    "0 1 0",
    "1e-300 1e-300 0",
    "inf 0 0",
    "1 0",
    "1 0 0 0",
    "",
    "x y z",
]

SCALAR_SITES = [  # (label, path from the root, attribute, hints)
    ("link1-mass", "link[@name='link1']/inertial/mass", "value", ["mass", "link1"]),
    ("link2-ixx", "link[@name='link2']/inertial/inertia", "ixx", ["ixx", "inertia", "link2"]),
    ("link1-ixy", "link[@name='link1']/inertial/inertia", "ixy", ["ixy", "inertia", "link1"]),
    ("joint1-lower", "joint[@name='joint1']/limit", "lower", ["lower", "limit", "joint1"]),
    ("joint2-upper", "joint[@name='joint2']/limit", "upper", ["upper", "limit", "joint2"]),
    ("joint1-effort", "joint[@name='joint1']/limit", "effort", ["effort", "limit", "joint1"]),
    ("joint2-velocity", "joint[@name='joint2']/limit", "velocity", ["velocity", "limit", "joint2"]),
    (
        "joint1-damping",
        "joint[@name='joint1']/dynamics",
        "damping",
        ["damping", "dynamics", "joint1"],
    ),
    (
        "joint2-friction",
        "joint[@name='joint2']/dynamics",
        "friction",
        ["friction", "dynamics", "joint2"],
    ),
]
VECTOR_SITES = [
    ("joint2-xyz", "joint[@name='joint2']/origin", "xyz", ["origin", "xyz", "joint2"]),
    ("joint1-rpy", "joint[@name='joint1']/origin", "rpy", ["origin", "rpy", "joint1"]),
    ("link1-com", "link[@name='link1']/inertial/origin", "xyz", ["origin", "xyz", "link1"]),
    ("link2-com-rpy", "link[@name='link2']/inertial/origin", "rpy", ["origin", "rpy", "link2"]),
    ("tip-xyz", "joint[@name='tip_joint']/origin", "xyz", ["origin", "xyz", "tip"]),
]


def base_root(text: str) -> ET.Element:
    root = ET.fromstring(text)
    for name in ("joint1", "joint2"):  # give both joints a <dynamics> to mutate
        joint = root.find(f"joint[@name='{name}']")
        if joint.find("dynamics") is None:
            ET.SubElement(joint, "dynamics", damping="0.5", friction="0.1")
    return root


def serialise(root: ET.Element, raw: dict | None = None, prolog: str = "") -> str:
    text = ET.tostring(root, encoding="unicode")
    for token, value in (raw or {}).items():
        text = text.replace(token, value)
    return XMLDECL + prolog + text + "\n"


def set_attr(root, path, attr, value) -> dict:
    """Set an attribute; a value with '&' is put in raw (character or entity references)."""
    el = root.find(path)
    assert el is not None, path
    if "&" in value:
        el.set(attr, "@@RAW@@")
        return {"@@RAW@@": value}
    el.set(attr, value)
    return {}


def urdf_case(cid, family, title, text, hints=(), fast=False, **kw) -> Case:
    c = Case(id=cid, kind="urdf", family=family, title=title, urdf=text, hints=list(hints), **kw)
    c.fast = fast
    c.reproducer = c.reproducer or f"load_robot(two_link.urdf with {title})"
    return c


def two_link_value_cases(base: str) -> list[Case]:
    cases = []
    for label, path, attr, hints in SCALAR_SITES:
        for i, value in enumerate(SCALARS):
            root = base_root(base)
            raw = set_attr(root, path, attr, value)
            text = serialise(root, raw)
            cid = f"tl-{label}-v{i:02d}"
            title = f"{path.split('/')[-1]} {attr}={value!r} ({label})"
            cases.append(
                urdf_case(
                    cid,
                    "urdf-value",
                    title,
                    text,
                    hints,
                    fast=(label == "link1-mass" and value in ("10 ", "nan", "1e308")),
                )
            )
    for label, path, attr, hints in VECTOR_SITES:
        for i, value in enumerate(VECTORS):
            root = base_root(base)
            raw = set_attr(root, path, attr, value)
            cases.append(
                urdf_case(
                    f"tl-{label}-w{i:02d}",
                    "urdf-vector",
                    f"{path.split('/')[-1]} {attr}={value!r} ({label})",
                    serialise(root, raw),
                    hints,
                    fast=(label == "joint1-rpy" and value == "0"),
                )
            )
    for i, value in enumerate(AXES):
        root = base_root(base)
        set_attr(root, "joint[@name='joint1']/axis", "xyz", value)
        cases.append(
            urdf_case(
                f"tl-axis-{i:02d}",
                "urdf-axis",
                f"joint1 <axis xyz={value!r}>",
                serialise(root),
                ["axis", "joint1"],
                fast=value in ("nan 0 0",),
            )
        )
    return cases


def _edit(base, fn):
    root = base_root(base)
    extra = fn(root)
    raw, prolog = extra if isinstance(extra, tuple) else ({}, "")
    return serialise(root, raw, prolog)


def _remove(path):
    def fn(root):
        parent_path, _, tag = path.rpartition("/")
        parent = root.find(parent_path) if parent_path else root
        parent.remove(parent.find(tag))

    return fn


def _dup(path, **attrs):
    def fn(root):
        parent_path, _, tag = path.rpartition("/")
        parent = root.find(parent_path)
        ET.SubElement(parent, tag, **attrs)

    return fn


def _attr(path, attr, value):
    def fn(root):
        el = root.find(path)
        if value is None:
            el.attrib.pop(attr, None)
        else:
            el.set(attr, value)

    return fn


def _chain(*fns):
    def fn(root):
        raw, prolog = {}, ""
        for f in fns:
            r = f(root)
            if r:
                raw.update(r[0])
                prolog += r[1]
        return raw, prolog

    return fn


def _add(path, xml):
    def fn(root):
        root.find(path).append(ET.fromstring(xml)) if path else root.append(ET.fromstring(xml))

    return fn


def _raw_in(path, attr, raw_value, prolog=""):
    def fn(root):
        el = root.find(path) if path else root
        el.set(attr, "@@RAW@@")
        return {"@@RAW@@": raw_value}, prolog

    return fn


def _visual(xml):
    def fn(root):
        link = root.find("link[@name='link1']")
        link.remove(link.find("visual"))
        link.append(ET.fromstring(xml))

    return fn


J1, J2, L1, L2 = (
    "joint[@name='joint1']",
    "joint[@name='joint2']",
    "link[@name='link1']",
    "link[@name='link2']",
)
LIMIT1 = f"{J1}/limit"
LAUGHS = "".join(f'<!ENTITY l{i} "' + f"&l{i - 1};" * 10 + '">' for i in range(1, 10))


def two_link_structure_cases(base: str) -> list[Case]:
    S = []  # (id, title, fn, hints, fast)
    add = lambda cid, title, fn, hints=(), fast=False: S.append((cid, title, fn, list(hints), fast))  # noqa: E731
    add(
        "no-mass",
        "link1 <inertial> without <mass>",
        _remove(f"{L1}/inertial/mass"),
        ["mass", "link1"],
    )
    add(
        "no-inertia",
        "link1 <inertial> without <inertia>",
        _remove(f"{L1}/inertial/inertia"),
        ["inertia", "link1"],
    )
    add("no-inertial", "link1 without <inertial> (valid)", _remove(f"{L1}/inertial"))
    add(
        "no-inertial-origin",
        "link1 <inertial> without <origin> (valid)",
        _remove(f"{L1}/inertial/origin"),
    )
    add(
        "dup-mass",
        "link1 with two <mass> (10, then 20)",
        _dup(f"{L1}/inertial/mass", value="20"),
        ["mass", "link1"],
    )
    add(
        "dup-origin",
        "joint2 with two <origin>",
        _dup(f"{J2}/origin", xyz="0 2 0"),
        ["origin", "joint2"],
    )
    add("dup-axis", "joint1 with two <axis>", _dup(f"{J1}/axis", xyz="0 1 0"), ["axis", "joint1"])
    add(
        "dup-inertial",
        "link1 with two <inertial>",
        _add(
            L1,
            '<inertial><mass value="99"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>',
        ),
        ["inertial", "link1"],
    )
    add(
        "dup-limit",
        "joint1 with two <limit>",
        _dup(LIMIT1, lower="-1", upper="1", effort="1", velocity="1"),
        ["limit", "joint1"],
    )
    add("no-parent", "joint1 without <parent>", _remove(f"{J1}/parent"), ["parent", "joint1"])
    add("no-child", "joint1 without <child>", _remove(f"{J1}/child"), ["child", "joint1"])
    add(
        "parent-undefined",
        "joint1 parent link 'nope'",
        _attr(f"{J1}/parent", "link", "nope"),
        ["nope", "joint1"],
    )
    add(
        "child-undefined",
        "joint2 child link 'nope'",
        _attr(f"{J2}/child", "link", "nope"),
        ["nope", "joint2"],
    )
    add(
        "two-parents",
        "link1 child of joint1 and joint2",
        _attr(f"{J2}/child", "link", "link1"),
        ["link1", "joint2"],
    )
    add(
        "self-loop",
        "joint2 parent = child = link2",
        _attr(f"{J2}/parent", "link", "link2"),
        ["link2", "joint2", "root", "loop"],
    )
    add(
        "cycle",
        "joint3 link2 -> base (no root)",
        _add(
            "",
            '<joint name="joint3" type="fixed"><parent link="link2"/><child link="base"/></joint>',
        ),
        ["root", "base", "joint3"],
    )
    add(
        "two-roots",
        "an extra link with no joint",
        _add("", '<link name="orphan"/>'),
        ["root", "orphan"],
    )
    add("dup-link", "two links named link1", _add("", '<link name="link1"/>'), ["link1", "twice"])
    add("dup-joint", "joint2 renamed joint1", _attr(J2, "name", "joint1"), ["joint1", "twice"])
    add("no-link-name", "a <link> without name", _add("", "<link/>"), ["name", "link"])
    add("no-joint-name", "joint1 without name", _attr(J1, "name", None), ["name", "joint"])
    for t in (
        "floating",
        "planar",
        "spherical",
        "REVOLUTE",
        "",
        "ball",
        "continuous",
        "prismatic",
        "fixed",
        None,
    ):
        add(
            f"type-{t}",
            f"joint1 type={t!r}",
            _attr(J1, "type", t),
            ["type", "joint1", str(t)],
            fast=t == "floating",
        )
    add(
        "all-fixed",
        "both joints fixed",
        _chain(_attr(J1, "type", "fixed"), _attr(J2, "type", "fixed")),
        ["moving", "joint"],
    )
    add("no-limit", "revolute joint1 without <limit>", _remove(LIMIT1), ["limit", "joint1"])
    add(
        "limit-no-effort",
        "<limit> without effort",
        _attr(LIMIT1, "effort", None),
        ["effort", "joint1"],
    )
    add(
        "limit-no-velocity",
        "<limit> without velocity",
        _attr(LIMIT1, "velocity", None),
        ["velocity", "joint1"],
    )
    add(
        "limit-no-bounds",
        "<limit> without lower/upper (valid: 0, 0)",
        _chain(_attr(LIMIT1, "lower", None), _attr(LIMIT1, "upper", None)),
    )
    add(
        "lower-gt-upper",
        "lower=1 > upper=-1",
        _chain(_attr(LIMIT1, "lower", "1"), _attr(LIMIT1, "upper", "-1")),
        ["lower", "upper", "joint1"],
        fast=True,
    )
    add(
        "lower-eq-upper",
        "lower = upper = 0.5 (valid)",
        _chain(_attr(LIMIT1, "lower", "0.5"), _attr(LIMIT1, "upper", "0.5")),
    )
    add("effort-neg", "effort=-1", _attr(LIMIT1, "effort", "-1"), ["effort", "joint1"])
    add("velocity-neg", "velocity=-1", _attr(LIMIT1, "velocity", "-1"), ["velocity", "joint1"])
    add(
        "damping-neg",
        "damping=-1",
        _attr(f"{J1}/dynamics", "damping", "-1"),
        ["damping", "joint1"],
        fast=True,
    )
    add(
        "friction-neg",
        "friction=-1",
        _attr(f"{J1}/dynamics", "friction", "-1"),
        ["friction", "joint1"],
    )
    add(
        "mass0-inertia",
        "link1 mass 0 with its inertia",
        _attr(f"{L1}/inertial/mass", "value", "0"),
        ["mass", "link1"],
    )
    add(
        "mass0-zero-inertia",
        "link2 mass 0, zero inertia (valid)",
        _chain(
            _attr(f"{L2}/inertial/mass", "value", "0"),
            *[_attr(f"{L2}/inertial/inertia", k, "0") for k in ("ixx", "iyy", "izz")],
        ),
    )
    add("mass-neg", "link1 mass -1", _attr(f"{L1}/inertial/mass", "value", "-1"), ["mass", "link1"])
    add(
        "not-psd",
        "link1 ixx=-1",
        _attr(f"{L1}/inertial/inertia", "ixx", "-1"),
        ["inertia", "link1"],
    )
    add(
        "triangle",
        "link2 inertia breaks the triangle inequality (valid, warns)",
        _chain(
            *[
                _attr(f"{L2}/inertial/inertia", k, v)
                for k, v in (("ixx", "0.01"), ("iyy", "0.01"), ("izz", "1"))
            ]
        ),
    )
    add(
        "com-rpy",
        "link1 inertial rpy 0.3 0.2 0.1 (valid)",
        _attr(f"{L1}/inertial/origin", "rpy", "0.3 0.2 0.1"),
        fast=True,
    )
    add(
        "com-xyz-only",
        "link1 inertial origin xyz only (valid)",
        _attr(f"{L1}/inertial/origin", "rpy", None),
    )
    add(
        "joint-rpy",
        "joint2 rpy 0 0 1.5707963 (valid)",
        _attr(f"{J2}/origin", "rpy", "0 0 1.5707963"),
    )
    add("joint2-axis-y", "joint2 axis 0 1 0 (valid)", _attr(f"{J2}/axis", "xyz", "0 1 0"))
    add("no-axis", "joint1 without <axis> (valid: 1 0 0)", _remove(f"{J1}/axis"))
    add(
        "axis-empty-el",
        "joint1 <axis/> without xyz",
        _attr(f"{J1}/axis", "xyz", None),
        ["axis", "joint1"],
        fast=True,
    )
    add("no-origin", "joint2 without <origin> (valid)", _remove(f"{J2}/origin"))
    add(
        "origin-empty",
        "joint2 <origin/> (valid)",
        _chain(_attr(f"{J2}/origin", "xyz", None), _attr(f"{J2}/origin", "rpy", None)),
    )
    add(
        "geom-empty",
        "link1 visual <geometry/>",
        _visual("<visual><geometry/></visual>"),
        ["geometry", "link1", "visual"],
        fast=True,
    )
    add(
        "geom-box-nosize",
        "link1 visual <box/>",
        _visual("<visual><geometry><box/></geometry></visual>"),
        ["box", "size", "link1", "geometry"],
    )
    add(
        "geom-cyl-noattr",
        "link1 visual <cylinder/>",
        _visual("<visual><geometry><cylinder/></geometry></visual>"),
        ["cylinder", "radius", "link1", "geometry"],
    )
    add(
        "geom-sphere-neg",
        "link1 visual sphere radius -1",
        _visual('<visual><geometry><sphere radius="-1"/></geometry></visual>'),
        ["sphere", "radius", "link1"],
    )
    add(
        "geom-mesh-missing",
        "link1 visual mesh nonexistent.stl (valid: meshes not loaded)",
        _visual('<visual><geometry><mesh filename="nonexistent.stl"/></geometry></visual>'),
    )
    add(
        "geom-two",
        "link1 geometry with two shapes",
        _visual('<visual><geometry><box size="1 1 1"/><sphere radius="1"/></geometry></visual>'),
        ["geometry", "link1"],
    )
    add(
        "visual-no-geom",
        "link1 <visual> without <geometry>",
        _visual("<visual/>"),
        ["geometry", "visual", "link1"],
    )
    add(
        "collision-empty",
        "link1 <collision><geometry/></collision>",
        _add(L1, "<collision><geometry/></collision>"),
        ["geometry", "collision", "link1"],
    )
    add(
        "material-rgba3",
        "material rgba with 3 numbers",
        _add(f"{L1}/visual", '<material name="m"><color rgba="1 0 0"/></material>'),
        ["rgba", "color", "material"],
    )
    add(
        "box-size-2",
        "box size with 2 numbers",
        _visual('<visual><geometry><box size="1 1"/></geometry></visual>'),
        ["size", "box", "link1"],
    )
    add("robot-no-name", "<robot> without name", lambda r: r.attrib.pop("name"), ["name", "robot"])
    add(
        "foreign-element",
        "a declared xacro:property element (valid)",
        _add("", '<xacro:property xmlns:xacro="http://wiki.ros.org/xacro" name="a" value="1"/>'),
    )
    add(
        "foreign-attr",
        "mass with a namespaced x:value=20 (valid: mass 10)",
        _raw_in(f"{L1}/inertial/mass", "value", '10" xmlns:x="urn:x" x:value="20'),
    )
    add(
        "foreign-link",
        "an x:link element in another namespace (valid)",
        _add("", '<x:link xmlns:x="urn:x" name="ghost"/>'),
    )
    add(
        "calibration-nan",
        "joint1 <calibration rising='nan'>",
        _add(J1, '<calibration rising="nan"/>'),
        ["calibration", "rising", "joint1"],
    )
    add(
        "safety-abc",
        "joint1 <safety_controller k_velocity='abc'>",
        _add(
            J1, '<safety_controller k_velocity="abc" soft_lower_limit="-1" soft_upper_limit="1"/>'
        ),
        ["safety", "k_velocity", "joint1"],
    )
    add(
        "safety-noattr",
        "joint1 <safety_controller/> without k_velocity",
        _add(J1, "<safety_controller/>"),
        ["safety", "k_velocity", "joint1"],
    )
    add(
        "mimic",
        "joint2 mimics joint1",
        _add(J2, '<mimic joint="joint1" multiplier="1" offset="0"/>'),
        ["mimic", "joint2"],
    )
    add(
        "mimic-missing",
        "joint2 mimics joint 'nope'",
        _add(J2, '<mimic joint="nope"/>'),
        ["mimic", "nope", "joint2"],
    )
    add(
        "transmission",
        "a <transmission> element (valid)",
        _add(
            "",
            '<transmission name="t"><type>transmission_interface/SimpleTransmission</type><joint name="joint1"/></transmission>',
        ),
    )
    add(
        "gazebo",
        "a <gazebo> element (valid)",
        _add("", '<gazebo reference="link1"><material>Gazebo/Red</material></gazebo>'),
    )
    add(
        "unicode-names",
        "link2 and joint2 renamed with non-ASCII (valid)",
        _chain(
            _attr(L2, "name", "\u94fe\u63a52"),
            _attr(f"{J2}/child", "link", "\u94fe\u63a52"),
            _attr("joint[@name='tip_joint']/parent", "link", "\u94fe\u63a52"),
            _attr(J2, "name", "j\u00f8int2"),
        ),
    )
    add(
        "long-name",
        "link2 renamed with 100 000 characters (valid)",
        _chain(
            _attr(L2, "name", "L" * 100000),
            _attr(f"{J2}/child", "link", "L" * 100000),
            _attr("joint[@name='tip_joint']/parent", "link", "L" * 100000),
        ),
    )
    add("space-name", "joint2 named 'joint 2' (valid)", _attr(J2, "name", "joint 2"))
    add(
        "dtd-entity-mass",
        "mass value=&m; with <!ENTITY m '10'>",
        _raw_in(f"{L1}/inertial/mass", "value", "&m;", '<!DOCTYPE robot [<!ENTITY m "10">]>\n'),
        ["mass", "link1", "entity", "DTD", "DOCTYPE"],
        fast=True,
    )
    add(
        "dtd-entity-origin",
        "origin xyz=&o; with <!ENTITY o '0 1 0'>",
        _raw_in(f"{J2}/origin", "xyz", "&o;", '<!DOCTYPE robot [<!ENTITY o "0 1 0">]>\n'),
        ["origin", "joint2", "entity", "DTD", "DOCTYPE"],
    )
    add(
        "dtd-entity-name",
        "joint1 name=&n;",
        _raw_in(J1, "name", "&n;", '<!DOCTYPE robot [<!ENTITY n "joint1">]>\n'),
        ["entity", "DTD", "DOCTYPE", "joint"],
    )
    add(
        "dtd-only",
        "<!DOCTYPE robot> without entities (valid)",
        lambda r: ({}, "<!DOCTYPE robot>\n"),
    )
    add(
        "billion-laughs",
        "billion laughs in the robot name",
        _raw_in("", "name", "&l9;", f'<!DOCTYPE robot [<!ENTITY l0 "ha">{LAUGHS}]>\n'),
        ["entity", "DTD", "XML", "malformed", "amplification"],
    )
    add(
        "xxe",
        "external entity SYSTEM file:///etc/hostname in the name",
        _raw_in(
            "", "name", "&x;", '<!DOCTYPE robot [<!ENTITY x SYSTEM "file:///etc/hostname">]>\n'
        ),
        ["entity", "DTD", "XML", "malformed", "external"],
    )
    add(
        "undefined-entity",
        "mass value=&nope; (undefined entity)",
        _raw_in(f"{L1}/inertial/mass", "value", "&nope;"),
        ["entity", "XML", "malformed", "undefined"],
    )
    add(
        "undeclared-prefix",
        "an element with an undeclared prefix <xacro:foo/>",
        lambda r: ({'<link name="base" />': '<link name="base" /><xacro:foo/>'}, ""),
        ["prefix", "XML", "malformed", "unbound", "xacro"],
    )
    cases = []
    for cid, title, fn, hints, fast in S:
        cases.append(
            urdf_case(f"tl-{cid}", "urdf-structure", title, _edit(base, fn), hints, fast=fast)
        )

    texts = {  # whole-file variants (text)
        "ns-root": (
            base.replace(
                '<robot name="two_link">', '<robot name="two_link" xmlns="http://example.com/urdf">'
            ),
            "root <robot xmlns='http://example.com/urdf'>",
            ["namespace", "robot", "root"],
        ),
        "ns-prefixed-root": (
            '<?xml version="1.0"?>\n<u:robot xmlns:u="urn:u" name="x"><u:link name="a"/></u:robot>',
            "root <u:robot>",
            ["robot", "root"],
        ),
        "wrong-root": (
            '<?xml version="1.0"?>\n<robt name="x"/>',
            "root <robt>",
            ["robot", "root", "robt"],
        ),
        "empty-robot": (
            '<?xml version="1.0"?>\n<robot name="x"/>',
            "<robot/> with no link",
            ["link", "joint", "moving", "empty"],
        ),
        "one-link": (
            '<?xml version="1.0"?>\n<robot name="x"><link name="a"/></robot>',
            "a single link",
            ["joint", "moving"],
        ),
        "empty-file": ("", "an empty file", ["empty", "XML", "malformed"]),
        "spaces-only": ("   \n  ", "whitespace only", ["empty", "XML", "malformed"]),
        "decl-only": ('<?xml version="1.0"?>', "only the XML declaration", ["XML", "malformed"]),
        "truncated": (base[: len(base) // 2], "the file cut in half", ["XML", "malformed"]),
        "comment-dashes": (
            base.replace("<robot name", "<!-- a -- b -->\n<robot name"),
            "a comment with '--' (not well formed)",
            ["XML", "malformed", "comment"],
        ),
        "cdata": (
            base.replace('<link name="base"/>', '<link name="base"/><![CDATA[ <joint> ]]>'),
            "CDATA text in <robot> (valid)",
            [],
        ),
        "pi": (
            base.replace('<link name="base"/>', '<link name="base"/><?foo bar?>'),
            "a processing instruction (valid)",
            [],
        ),
        "no-decl": (base.replace('<?xml version="1.0"?>\n', ""), "no XML declaration (valid)", []),
    }
    for cid, (text, title, hints) in texts.items():
        cases.append(urdf_case(f"tl-{cid}", "urdf-file", title, text, hints, fast=cid == "ns-root"))
    return cases


def _bytes_case(cid, title, data: bytes, hints=(), family="urdf-file", fast=False):
    def make(tmp: Path):
        path = tmp / "m.urdf"
        path.write_bytes(data)
        return path

    c = Case(
        id=cid,
        kind="urdf",
        family=family,
        title=title,
        make=make,
        hints=list(hints),
        size=len(data),
    )
    c.fast = fast
    c.reproducer = f"load_robot(two_link.urdf as {title})"
    return c


def encoding_cases(base: str) -> list[Case]:
    latin = base.replace(
        '<?xml version="1.0"?>', '<?xml version="1.0" encoding="ISO-8859-1"?>'
    ).replace('name="two_link"', 'name="bras_\u00e9"')
    return [
        _bytes_case(
            "tl-bom", "UTF-8 with a byte-order mark (valid XML)", b"\xef\xbb\xbf" + base.encode()
        ),
        _bytes_case(
            "tl-utf16",
            "UTF-16 encoded (valid XML)",
            base.replace('<?xml version="1.0"?>', '<?xml version="1.0" encoding="UTF-16"?>').encode(
                "utf-16"
            ),
            ["UTF", "encod", "read", "decode"],
        ),
        _bytes_case(
            "tl-latin1",
            "ISO-8859-1 declared and used (valid XML)",
            latin.encode("latin-1"),
            ["UTF", "encod", "read", "decode"],
        ),
        _bytes_case(
            "tl-bad-utf8",
            "invalid UTF-8 bytes in a comment",
            base.replace("Section 4", "Section \udcff").encode("utf-8", "surrogateescape"),
            ["UTF", "encod", "decode", "read"],
        ),
        _bytes_case(
            "tl-nul",
            "a NUL byte in the file",
            base.replace('<link name="base"/>', '<link name="base"/>\x00').encode(),
            ["XML", "malformed", "NUL", "invalid"],
        ),
        _bytes_case(
            "tl-binary",
            "1000 random bytes",
            random.Random(1).randbytes(1000),
            ["XML", "malformed", "decode", "read"],
        ),
    ]


def chain_text(n_fixed: int = 0, n_revolute: int = 0, wide: int = 0) -> str:
    """base -fixed-> ... -fixed-> -revolute-> ... ; every link 1 kg."""
    inertial = '<inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>'
    parts = ['<?xml version="1.0"?>\n<robot name="chain">\n<link name="l0"/>\n']
    k = 0
    for kind, count in (("fixed", n_fixed), ("revolute", n_revolute)):
        for _ in range(count):
            k += 1
            limit = (
                '<axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="100" velocity="10"/>'
                if kind == "revolute"
                else ""
            )
            parts.append(
                f'<link name="l{k}">{inertial}</link><joint name="j{k}" type="{kind}"><parent link="l{k - 1}"/><child link="l{k}"/><origin xyz="0 0 0.01"/>{limit}</joint>\n'
            )
    for w in range(wide):
        parts.append(
            f'<link name="w{w}">{inertial}</link><joint name="wj{w}" type="revolute"><parent link="l0"/><child link="w{w}"/><origin xyz="0 0 0.01"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="100" velocity="10"/></joint>\n'
        )
    parts.append("</robot>\n")
    return "".join(parts)


def _text_file_case(
    cid,
    title,
    make_text,
    family="urdf-big",
    hints=(),
    args=(),
    timeout=60.0,
    size=0,
    fast=False,
    expect="either",
):
    def make(tmp: Path):
        path = tmp / "m.urdf"
        path.write_text(make_text())
        return path

    c = Case(
        id=cid,
        kind="urdf",
        family=family,
        title=title,
        make=make,
        hints=list(hints),
        args=list(args),
        timeout=timeout,
        size=size,
        expect=expect,
    )
    c.fast = fast
    c.reproducer = f"load_robot({title})" if not args else f"pinadapt {' '.join(args)} ({title})"
    return c


def big_cases(base: str, profile: str) -> list[Case]:
    cases = [
        _text_file_case(
            "big-fixed-1k",
            "chain of 1000 fixed links then 1 revolute",
            lambda: chain_text(1000, 1),
            size=1000,
        ),
        _text_file_case(
            "big-fixed-10k",
            "chain of 10 000 fixed links then 1 revolute",
            lambda: chain_text(10000, 1),
            size=10000,
        ),
        _text_file_case(
            "big-fixed-3k",
            "chain of 3000 fixed links then 1 revolute",
            lambda: chain_text(3000, 1),
            size=3000,
        ),
        _text_file_case(
            "big-fixed-5k",
            "chain of 5000 fixed links then 1 revolute",
            lambda: chain_text(5000, 1),
            size=5000,
        ),
        _text_file_case(
            "big-fixed-100k",
            "chain of 100 000 fixed links then 1 revolute (10 MB)",
            lambda: chain_text(100000, 1),
            size=100000,
        ),
        _text_file_case(
            "big-rev-300", "chain of 300 revolute joints", lambda: chain_text(0, 300), size=300
        ),
        _text_file_case(
            "big-rev-2000", "chain of 2000 revolute joints", lambda: chain_text(0, 2000), size=2000
        ),
        _text_file_case(
            "big-wide-1000",
            "1000 revolute joints on the base",
            lambda: chain_text(0, 0, 1000),
            size=1000,
        ),
        _text_file_case(
            "big-comment-50mb",
            "two_link plus a 50 MB comment",
            lambda: base.replace("<robot ", "<!-- " + "x" * 50_000_000 + " -->\n<robot ", 1),
            size=50_000_000,
        ),
        _text_file_case(
            "big-materials-50k",
            "two_link plus 50 000 unused <material>",
            lambda: base.replace(
                "</robot>",
                '<material name="m"><color rgba="1 0 0 1"/></material>' * 50000 + "</robot>",
            ),
            size=50000,
        ),
        _text_file_case(
            "run-rev-300",
            "pinadapt run on a 300-revolute chain, 0.2 s",
            lambda: chain_text(0, 300),
            args=["run", "--robot", "{urdf}", "--duration", "0.2"],
            size=300,
            family="urdf-big-run",
        ),
        _text_file_case(
            "run-rev-50",
            "pinadapt run on a 50-revolute chain, 0.05 s",
            lambda: chain_text(0, 50),
            args=["run", "--robot", "{urdf}", "--duration", "0.05"],
            size=50,
            family="urdf-big-run",
        ),
        _text_file_case(
            "run-fixed-10k",
            "pinadapt run on 10 000 fixed links + 1 revolute",
            lambda: chain_text(10000, 1),
            args=["run", "--robot", "{urdf}", "--duration", "0.05"],
            size=10000,
            family="urdf-big-run",
        ),
    ]
    if profile == "fast":
        cases = [c for c in cases if c.id in ("big-fixed-1k", "big-rev-300")]
    return cases


def urdf_run_cases(base: str) -> list[Case]:
    """`pinadapt run` on mutants whose dynamics are extreme."""
    specs = [
        (
            "damping-1e308",
            ("damping", "1e308"),
            ["--friction", "urdf"],
            ["damping", "friction", "stiff", "step"],
        ),
        (
            "damping-1e9",
            ("damping", "1e9"),
            ["--friction", "urdf"],
            ["damping", "friction", "stiff", "step"],
        ),
        (
            "damping-1e5",
            ("damping", "1e5"),
            ["--friction", "urdf"],
            ["damping", "friction", "stiff", "step"],
        ),
        (
            "damping-neg",
            ("damping", "-1"),
            ["--friction", "urdf"],
            ["damping", "joint1", "viscous"],
        ),
        (
            "friction-neg",
            ("friction", "-1"),
            ["--friction", "urdf"],
            ["friction", "joint1", "Coulomb"],
        ),
        ("damping-ok", ("damping", "2"), ["--friction", "urdf"], []),
        ("mass-1e308", ("mass", "1e308"), [], ["mass", "link1", "overflow"]),
        ("mass-1e150", ("mass", "1e150"), [], ["mass", "link1", "overflow"]),
        ("mass-trailing", ("mass", "10 "), [], ["mass", "link1"]),
        ("origin-1e308", ("xyz", "0 1e308 0"), [], ["origin", "joint2", "overflow"]),
        ("origin-1e200", ("xyz", "0 1e200 0"), [], ["origin", "joint2", "overflow"]),
        ("ixx-1e308", ("ixx", "1e308"), [], ["inertia", "link2", "overflow"]),
        (
            "effort-neg-limit",
            ("effort", "-1"),
            ["--torque-limit", "urdf"],
            ["effort", "limit", "torque"],
        ),
        (
            "effort-0-limit",
            ("effort", "0"),
            ["--torque-limit", "urdf"],
            ["effort", "limit", "torque"],
        ),
        ("axis-empty", ("axis", None), [], ["axis", "joint1"]),
        ("lower-gt-upper", ("lower", "1"), [], ["lower", "upper", "joint1"]),
    ]
    where = {
        "damping": (f"{J1}/dynamics", "damping"),
        "friction": (f"{J1}/dynamics", "friction"),
        "mass": (f"{L1}/inertial/mass", "value"),
        "xyz": (f"{J2}/origin", "xyz"),
        "ixx": (f"{L2}/inertial/inertia", "ixx"),
        "effort": (LIMIT1, "effort"),
        "axis": (f"{J1}/axis", "xyz"),
        "lower": (LIMIT1, "lower"),
    }
    cases = []
    for cid, (field, value), options, hints in specs:
        root = base_root(base)
        path, attr = where[field]
        if value is None:
            root.find(path).attrib.pop(attr)
        else:
            root.find(path).set(attr, value)
        text = serialise(root)
        c = Case(
            id=f"urun-{cid}",
            kind="urdf",
            family="urdf-run",
            title=f"pinadapt run on two_link with {attr}={value!r} {' '.join(options)}",
            urdf=text,
            hints=hints,
            args=[
                "run",
                "--robot",
                "{urdf}",
                "--duration",
                "0.05",
                *options,
                "--out",
                "o",
                "--no-figures",
            ],
        )
        c.fast = cid in ("damping-1e308", "mass-1e308")
        c.reproducer = f"pinadapt run --robot <two_link with {attr}={value!r}> --duration 0.05 {' '.join(options)}"
        cases.append(c)
    return cases


def numeric_sites(root: ET.Element):
    """(element, attribute, is_vector) of every number in a URDF tree."""
    sites = []
    for el in root.iter():
        for attr in list(el.attrib):
            if el.tag == "origin" and attr in ("xyz", "rpy") or el.tag == "axis" and attr == "xyz":
                sites.append((el, attr, True))
            elif el.tag in ("mass", "inertia", "limit", "dynamics") and attr != "name":
                sites.append((el, attr, False))
    return sites


def ur5_cases(ur5_text: str, n_random: int, seed: int = 20261214) -> list[Case]:
    rng = random.Random(seed)
    cases = []
    for i in range(n_random):
        root = ET.fromstring(ur5_text)
        sites = numeric_sites(root)
        n_mut = 1 if i % 3 else 2
        titles, raw, hints = [], {}, []
        for k in range(n_mut):
            el, attr, is_vec = sites[rng.randrange(len(sites))]
            if rng.random() < 0.25:  # a random plausible-looking number (or vector)
                mag = 10 ** rng.uniform(-320, 308)
                nums = [
                    f"{rng.choice([-1, 1]) * mag * rng.random():.6g}"
                    for _ in range(3 if is_vec else 1)
                ]
                value = " ".join(nums)
            else:
                value = rng.choice(VECTORS if is_vec else SCALARS)
            owner = next((p for p in root.iter() if el in list(p)), None)
            owner_name = owner.get("name") if owner is not None and owner.get("name") else ""
            if owner is not None and not owner_name:  # <inertial> etc.: use the link
                link = next((p for p in root.iter() if owner in list(p)), None)
                owner_name = link.get("name", "") if link is not None else ""
            if "&" in value:
                token = f"@@RAW{k}@@"
                el.set(attr, token)
                raw[token] = value
            else:
                el.set(attr, value)
            titles.append(f"{owner_name} <{el.tag} {attr}={value!r}>")
            hints += [attr, el.tag, owner_name]
        c = Case(
            id=f"ur5-r{i:03d}",
            kind="urdf",
            family="urdf-ur5-random",
            title="ur5 with " + "; ".join(titles),
            urdf=serialise(root, raw),
            hints=[h for h in hints if h],
        )
        c.fast = i < 3
        c.reproducer = "load_robot(ur5_robot.urdf with " + "; ".join(titles) + ")"
        cases.append(c)
    # a few structural ones on UR5
    structural = [
        ("ur5-copy", "the UR5 URDF copied elsewhere (valid; meshes not found)", lambda r: None, []),
        (
            "ur5-no-limit",
            "shoulder_pan_joint without <limit>",
            lambda r: r.find("joint[@name='shoulder_pan_joint']").remove(
                r.find("joint[@name='shoulder_pan_joint']/limit")
            ),
            ["limit", "shoulder_pan_joint"],
        ),
        (
            "ur5-axis-empty",
            "wrist_3_joint <axis/>",
            lambda r: r.find("joint[@name='wrist_3_joint']/axis").attrib.clear(),
            ["axis", "wrist_3_joint"],
        ),
        (
            "ur5-ee-mass",
            "ee_link gets a 1 kg inertial (merged into wrist_3, valid)",
            lambda r: (
                lambda l: (
                    l.remove(l.find("inertial")) if l.find("inertial") is not None else None,
                    l.append(
                        ET.fromstring(
                            '<inertial><origin xyz="0.1 0 0" rpy="0.1 0.2 0.3"/><mass value="1"/><inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial>'
                        )
                    ),
                )
            )(r.find("link[@name='ee_link']")),
            [],
        ),
        (
            "ur5-continuous",
            "shoulder_pan_joint continuous (valid)",
            lambda r: r.find("joint[@name='shoulder_pan_joint']").set("type", "continuous"),
            [],
        ),
        (
            "ur5-prismatic",
            "elbow_joint prismatic (valid)",
            lambda r: r.find("joint[@name='elbow_joint']").set("type", "prismatic"),
            [],
        ),
        (
            "ur5-floating",
            "wrist_1_joint floating",
            lambda r: r.find("joint[@name='wrist_1_joint']").set("type", "floating"),
            ["floating", "wrist_1_joint"],
        ),
    ]
    for cid, title, fn, hints in structural:
        root = ET.fromstring(ur5_text)
        if root.find("link[@name='ee_link']") is None and cid == "ur5-ee-mass":
            continue
        fn(root)
        c = Case(
            id=cid, kind="urdf", family="urdf-ur5", title=title, urdf=serialise(root), hints=hints
        )
        c.fast = cid == "ur5-copy"
        c.reproducer = f"load_robot(ur5_robot.urdf with {title})"
        cases.append(c)
    return cases


def two_link_random_cases(base: str, n: int, seed: int = 7) -> list[Case]:
    """Random combinations of 2-3 value mutations on two_link."""
    rng = random.Random(seed)
    cases = []
    for i in range(n):
        root = base_root(base)
        sites = numeric_sites(root)
        titles, raw, hints = [], {}, []
        for k in range(rng.choice([2, 3])):
            el, attr, is_vec = sites[rng.randrange(len(sites))]
            value = rng.choice(VECTORS if is_vec else SCALARS)
            if "&" in value:
                token = f"@@RAW{k}@@"
                el.set(attr, token)
                raw[token] = value
            else:
                el.set(attr, value)
            titles.append(f"<{el.tag} {attr}={value!r}>")
            hints += [attr, el.tag]
        c = Case(
            id=f"tl-r{i:03d}",
            kind="urdf",
            family="urdf-random",
            title="two_link with " + "; ".join(titles),
            urdf=serialise(root, raw),
            hints=hints,
        )
        c.fast = False
        c.reproducer = "load_robot(two_link.urdf with " + "; ".join(titles) + ")"
        cases.append(c)
    return cases


# --- API ---------------------------------------------------------------------------------------

SIM = "plant, ctrl, traj = paper_case({law})\nout = pinadapt.simulate(plant, ctrl, traj, duration={duration}, dt={dt})"


def api(cid, family, title, code, expect="either", hints=(), fast=False, timeout=60.0):
    c = Case(
        id=cid,
        kind="api",
        family=family,
        title=title,
        code=code,
        expect=expect,
        hints=list(hints),
        timeout=timeout,
    )
    c.fast = fast
    c.reproducer = "python -c 'import pinadapt; " + code.replace("\n", "; ")[:220] + "'"
    c.size = len(code)
    return c


BAD_NUMBERS = [
    ("0", "error"),
    ("-1", "error"),
    ("float('nan')", "error"),
    ("float('inf')", "error"),
    ("1e308", "either"),
    ("1e-308", "either"),
    ("'1'", "either"),
    ("None", "error"),
    ("[1, 2]", "error"),
    ("True", "either"),
    ("1e300", "either"),
    ("1e-320", "either"),
    ("'abc'", "error"),
    ("object()", "error"),
    ("np.float64(2.0)", "ok"),
    ("2", "ok"),
]


def api_cases() -> list[Case]:
    C = []
    for i, (v, exp) in enumerate(BAD_NUMBERS):
        C.append(
            api(
                f"api-explaw-{i:02d}",
                "api-law",
                f"ExponentialLaw({v}) in a 0.05 s paper run",
                f"law = pinadapt.ExponentialLaw({v})\n"
                + SIM.format(law="law=law", duration=0.05, dt=1e-3),
                exp,
                ["scale", "exponential"],
                fast=v == "1e308",
            )
        )
        C.append(
            api(
                f"api-slaw-{i:02d}",
                "api-law",
                f"SlotineLiLaw({v}) in a 0.05 s paper run",
                f"law = pinadapt.SlotineLiLaw({v})\n"
                + SIM.format(law="law", duration=0.05, dt=1e-3),
                exp,
                ["gamma"],
                fast=v == "1e308",
            )
        )
    for i, (v, exp) in enumerate(
        [
            ("[1.0] * 10", "either"),
            ("[1.0] * 3", "error"),
            ("np.eye(10)", "either"),
            ("-np.eye(10)", "error"),
            ("np.ones((10, 10))", "error"),
            ("[[1, 2], [3, 4]]", "error"),
            ("np.diag([1.0] * 9 + [float('nan')])", "error"),
            ("np.full(10, 1e308)", "either"),
            ("np.arange(10.0)", "error"),
        ]
    ):
        C.append(
            api(
                f"api-slaw-m{i:02d}",
                "api-law",
                f"SlotineLiLaw({v}) in a 0.05 s paper run",
                f"law = pinadapt.SlotineLiLaw({v})\n"
                + SIM.format(law="law", duration=0.05, dt=1e-3),
                exp,
                ["gamma"],
            )
        )
    gains = [
        ("float('nan')", "error"),
        ("float('inf')", "error"),
        ("-1", "error"),
        ("0", "error"),
        ("1e308", "either"),
        ("1e-308", "either"),
        ("[1]", "error"),
        ("[1, 2]", "ok"),
        ("[[1, 2], [2, 1]]", "error"),
        ("[[2, 1], [1, 2]]", "ok"),
        ("'abc'", "error"),
        ("None", "error"),
        ("np.eye(3)", "error"),
        ("[1, float('nan')]", "error"),
        ("True", "either"),
        ("1e-320", "either"),
        ("[[1, 0], [0.5, 1]]", "error"),
    ]
    step = "\nout = ctrl.step([0.1, 0.2], [0, 0], [0.2, 0.3], [0.5, 0.5], [0, 0], dt=1e-3)"
    for i, (v, exp) in enumerate(gains):
        for which in ("K", "Lambda"):
            other = "Lambda=110" if which == "K" else "K=105"
            C.append(
                api(
                    f"api-ctrl-{which}-{i:02d}",
                    "api-controller",
                    f"AdaptiveController({which}={v}) then one step",
                    f"ctrl = pinadapt.AdaptiveController(two_link(), 'exponential', {which}={v}, {other})"
                    + step,
                    exp,
                    [which],
                )
            )
    for i, (kw, exp, hints) in enumerate(
        [
            ("law='bogus'", "error", ["law", "bogus"]),
            ("law=3", "error", ["law"]),
            ("law=None", "error", ["law"]),
            ("initial_parameters=[1e308] * 20", "either", ["initial", "parameter"]),
            ("initial_parameters=[float('nan')] * 20", "error", ["initial_parameters"]),
            ("initial_parameters=[0] * 19", "error", ["initial_parameters"]),
            ("initial_parameters='abc'", "error", ["initial_parameters"]),
            ("initial_friction=[float('inf')] * 4", "error", ["initial_friction"]),
            ("initial_friction=[1] * 3", "error", ["initial_friction"]),
            ("sign_width=0", "error", ["sign_width"]),
            ("sign_width=-1", "error", ["sign_width"]),
            ("sign_width=float('nan')", "error", ["sign_width"]),
            ("sign_width=1e-320", "either", ["sign_width"]),
            ("friction_law='bogus'", "error", ["law", "bogus"]),
            ("adapt_friction='no'", "either", []),
            ("regressor=3", "error", ["regressor"]),
        ]
    ):
        if kw.startswith("law"):
            code = f"ctrl = pinadapt.AdaptiveController(two_link(), {kw}, K=105, Lambda=110)" + step
        else:
            code = (
                f"ctrl = pinadapt.AdaptiveController(two_link(), 'exponential', K=105, Lambda=110, {kw})"
                + step
            )
        C.append(
            api(
                f"api-ctrl-opt-{i:02d}",
                "api-controller",
                f"AdaptiveController({kw}) then one step",
                code,
                exp,
                hints,
            )
        )
    steps = [
        ("q=[float('nan'), 0]", "error", ["q"]),
        ("q=[0]", "error", ["q"]),
        ("q='ab'", "error", ["q"]),
        ("q=None", "error", ["q"]),
        ("dq=[1e308, 1e308]", "either", ["dq"]),
        ("dq=[0, 0, 0]", "error", ["dq"]),
        ("dt=0", "error", ["dt"]),
        ("dt=-1", "error", ["dt"]),
        ("dt=float('nan')", "error", ["dt"]),
        ("dt=float('inf')", "error", ["dt"]),
        ("dt=1e308", "either", ["dt"]),
        ("dt=1e-320", "either", ["dt"]),
        ("q_des=[float('inf'), 0]", "error", ["q_des"]),
        ("ddq_des=[1e308, 0]", "either", ["ddq_des"]),
        ("dq_des='x'", "error", ["dq_des"]),
    ]
    for i, (kw, exp, hints) in enumerate(steps):
        args = dict(
            q="[0.1, 0.2]",
            dq="[0, 0]",
            q_des="[0.2, 0.3]",
            dq_des="[0.5, 0.5]",
            ddq_des="[0, 0]",
            dt="1e-3",
        )
        k, v = kw.split("=", 1)
        args[k] = v
        call = ", ".join(f"{a}={b}" for a, b in args.items())
        C.append(
            api(
                f"api-step-{i:02d}",
                "api-step",
                f"controller.step({kw})",
                f"ctrl = pinadapt.AdaptiveController(two_link(), 'exponential', K=105, Lambda=110)\nout = ctrl.step({call})",
                exp,
                hints,
            )
        )
    durations = [
        ("1e9", "error"),
        ("0", "error"),
        ("-1", "error"),
        ("float('nan')", "error"),
        ("float('inf')", "error"),
        ("1e-12", "error"),
        ("'1'", "either"),
        ("None", "error"),
        ("1e-3", "ok"),
        ("5e-4", "error"),
        ("1e7", "error"),
        ("1e5", "either"),
    ]
    for i, (d, exp) in enumerate(durations):
        C.append(
            api(
                f"api-sim-dur-{i:02d}",
                "api-size" if d in ("1e9", "1e7", "1e5") else "api-simulate",
                f"simulate(duration={d})",
                SIM.format(law="", duration=d, dt=1e-3),
                exp,
                ["duration"],
                fast=d == "1e9",
            )
        )
    dts = [
        ("1e-12", "error"),
        ("0", "error"),
        ("-1", "error"),
        ("float('nan')", "error"),
        ("float('inf')", "error"),
        ("10", "error"),
        ("0.0007", "error"),
        ("1e-320", "error"),
        ("'x'", "error"),
        ("1e-6", "either"),
    ]
    for i, (h, exp) in enumerate(dts):
        C.append(
            api(
                f"api-sim-dt-{i:02d}",
                "api-size" if h in ("1e-12", "1e-6", "1e-320") else "api-simulate",
                f"simulate(duration=0.05, dt={h})",
                SIM.format(law="", duration=0.05, dt=h),
                exp,
                ["dt"],
                fast=h == "1e-12",
            )
        )
    for i, (kw, exp, hints) in enumerate(
        [
            ("position=float('nan')", "error", ["noise"]),
            ("position=float('inf')", "error", ["noise"]),
            ("position=-1", "error", ["noise"]),
            ("position=1e308", "either", ["noise"]),
            ("velocity=-1", "error", ["noise"]),
            ("velocity=float('inf')", "error", ["noise"]),
            ("seed=-1", "error", ["seed"]),
            ("seed='x'", "error", ["seed"]),
            ("position=0.001", "ok", []),
        ]
    ):
        C.append(
            api(
                f"api-noise-{i:02d}",
                "api-simulate",
                f"simulate(noise=MeasurementNoise({kw}))",
                f"plant, ctrl, traj = paper_case()\nout = pinadapt.simulate(plant, ctrl, traj, duration=0.05, noise=pinadapt.MeasurementNoise({kw}))",
                exp,
                hints,
            )
        )
    for i, (st, exp) in enumerate(
        [
            ("([float('nan'), 0], [0, 0])", "error"),
            ("([0, 0], [0])", "error"),
            ("([0, 0], [1e308, 0])", "either"),
            ("'x'", "error"),
        ]
    ):
        C.append(
            api(
                f"api-sim-init-{i:02d}",
                "api-simulate",
                f"simulate(initial_state={st})",
                f"plant, ctrl, traj = paper_case()\nout = pinadapt.simulate(plant, ctrl, traj, duration=0.05, initial_state={st})",
                exp,
                ["initial"],
            )
        )
    C.append(
        api(
            "api-first-sample",
            "api-simulate",
            "a run that stops at its first sample (initial estimate 1e308), then metrics()",
            "plant, ctrl, traj = paper_case(initial_parameters=[1e308] * 6)\nout = pinadapt.simulate(plant, ctrl, traj, duration=0.05)",
            "either",
            [],
            fast=True,
        )
    )
    C.append(
        api(
            "api-second-sample",
            "api-simulate",
            "a run that stops after one sample (K huge), then metrics()",
            "plant, ctrl, traj = paper_case(initial_parameters=[1e200] * 6)\nout = pinadapt.simulate(plant, ctrl, traj, duration=0.05)",
            "either",
            [],
        )
    )
    C.append(
        api(
            "api-one-period",
            "api-simulate",
            "simulate(duration=dt): 2 samples, metrics()",
            "plant, ctrl, traj = paper_case()\nout = pinadapt.simulate(plant, ctrl, traj, duration=1e-3, dt=1e-3)",
            "ok",
            [],
        )
    )
    payloads = [
        ("1.0, None", "error", ["link", "None"]),
        ("1.0, 3", "error", ["link"]),
        ("-1, 'link2'", "error", ["mass"]),
        ("float('nan'), 'link2'", "error", ["mass"]),
        ("float('inf'), 'link2'", "error", ["mass"]),
        ("1e308, 'link2'", "either", ["mass"]),
        ("0, 'link2'", "either", ["mass"]),
        ("1.0, 'nope'", "error", ["nope"]),
        ("1.0, 'base'", "error", ["base"]),
        ("1.0, 'tip'", "ok", []),
        ("1.0, 'link2', offset=(float('nan'), 0, 0)", "error", ["offset"]),
        ("1.0, 'link2', offset=(1, 2)", "error", ["offset"]),
        ("1.0, 'link2', offset='abc'", "error", ["offset"]),
        ("1.0, ''", "error", ["link"]),
        ("'1', 'link2'", "either", []),
        ("1.0, 'link2', offset=(1e308, 0, 0)", "either", ["offset"]),
        ("1.0, ['link2']", "error", ["link"]),
    ]
    for i, (a, exp, hints) in enumerate(payloads):
        C.append(
            api(
                f"api-payload-{i:02d}",
                "api-robot",
                f"Robot.with_payload({a})",
                f"out = two_link().with_payload({a}).parameters()",
                exp,
                hints,
                fast=a == "1.0, None",
            )
        )
    for i, (v, exp) in enumerate(BAD_NUMBERS[:12]):
        C.append(
            api(
                f"api-scale-{i:02d}",
                "api-robot",
                f"Robot.with_scaled_inertia({v})",
                f"out = two_link().with_scaled_inertia({v}).parameters()",
                exp,
                ["factor", "scale"],
            )
        )
    regs = [
        ("[1e308, 0], [0, 0], [1, 1], [0, 0]", "either"),
        ("[0, 0], [1e200, 1e200], [1e200, 1e200], [0, 0]", "either"),
        ("[float('nan'), 0], [0, 0], [1, 1], [0, 0]", "error"),
        ("[0], [0, 0], [1, 1], [0, 0]", "error"),
        ("'ab', [0, 0], [1, 1], [0, 0]", "error"),
        ("None, None, None, None", "error"),
        ("[0, 0], [0, 0], [1, 1], [1e308, 1e308]", "either"),
    ]
    for i, (a, exp) in enumerate(regs):
        C.append(
            api(
                f"api-regressor-{i:02d}",
                "api-robot",
                f"Robot.regressor({a})",
                f"out = two_link().regressor({a})",
                exp,
                ["q", "dq", "ddq"],
            )
        )
    for i, (a, exp, hints) in enumerate(
        [
            ("[float('nan'), 0]", "error", ["q"]),
            ("[0]", "error", ["q"]),
            ("[1e308, 1e308]", "either", ["q"]),
        ]
    ):
        C.append(
            api(
                f"api-mass-{i:02d}",
                "api-robot",
                f"Robot.mass_matrix({a})",
                f"out = two_link().mass_matrix({a})",
                exp,
                hints,
            )
        )
    for i, (a, exp, hints) in enumerate(
        [
            ("[1, 1], sign_width=0", "error", ["sign_width"]),
            ("[1, 1], sign_width=float('nan')", "error", ["sign_width"]),
            ("[1, 1], sign_width=1e-320", "either", ["sign_width"]),
            ("[float('inf'), 1]", "error", ["dq_r"]),
        ]
    ):
        C.append(
            api(
                f"api-fricreg-{i:02d}",
                "api-robot",
                f"Robot.friction_regressor({a})",
                f"out = two_link().friction_regressor({a})",
                exp,
                hints,
            )
        )
    sources = [
        ("None", "error", ["None", "robot", "source"]),
        ("3", "error", ["3", "robot", "source"]),
        ("b'two_link'", "either", ["two_link", "robot"]),
        (f"__import__('pathlib').Path({str(TWO_LINK)!r})", "ok", []),
        ("[]", "error", ["robot", "source"]),
        ("'two_link\\x00'", "error", ["two_link", "robot"]),
        ("'x' * 10000", "error", ["robot", "name", "file"]),
        ("'/etc/passwd'", "error", ["passwd", "XML"]),
        ("'/dev/null'", "error", ["null", "file"]),
        ("'/dev/zero'", "error", ["zero", "file"]),
        ("'/'", "error", ["file", "/"]),
        ("'.'", "error", ["file", "."]),
        ("'http://example.com/a.urdf'", "error", ["http", "file"]),
        ("'ur5 '", "either", ["ur5"]),
        ("'UR5'", "either", ["UR5"]),
        ("'talos'", "error", ["talos", "floating"]),
        ("''", "error", ["name", "robot", "file", "''"]),
        ("'nope'", "error", ["nope"]),
        ("'nope.urdf'", "error", ["nope"]),
        ("'solo12'", "error", ["solo12", "floating"]),
    ]
    for i, (s, exp, hints) in enumerate(sources):
        C.append(
            api(
                f"api-load-{i:02d}",
                "api-load",
                f"load_robot({s})",
                f"out = pinadapt.load_robot({s}).parameters()",
                exp,
                hints,
            )
        )
    C.append(
        api(
            "api-load-symlink-loop",
            "api-load",
            "load_robot('loop.urdf') where loop.urdf -> loop.urdf",
            "import os\nos.symlink('loop.urdf', 'loop.urdf')\nout = pinadapt.load_robot('loop.urdf').parameters()",
            "error",
            ["loop", "symbolic", "symlink"],
            fast=True,
        )
    )
    C.append(
        api(
            "api-load-dir-urdf",
            "api-load",
            "load_robot('d.urdf') where d.urdf is a folder",
            "import os\nos.mkdir('d.urdf')\nout = pinadapt.load_robot('d.urdf').parameters()",
            "error",
            ["d.urdf", "file"],
        )
    )
    C.append(
        api(
            "api-load-unreadable",
            "api-load",
            "load_robot on a FIFO named x.urdf",
            "import os\nos.mkfifo('x.urdf')\nout = pinadapt.load_robot('x.urdf').parameters()",
            "error",
            ["x.urdf", "file"],
            timeout=20,
        )
    )
    return C


def robot_list_cases(python: str) -> list[Case]:
    try:
        names = subprocess.run(
            [str(Path(python).parent / "pinadapt"), "robots"],
            capture_output=True,
            text=True,
            timeout=120,
        ).stdout.split()
    except Exception:  # noqa: BLE001
        names = []
    cases = []
    for name in names:
        c = api(
            f"api-listed-{name}",
            "api-listed",
            f"load_robot({name!r}) of a name `pinadapt robots` lists",
            f"r = pinadapt.load_robot({name!r})\nout = [r.parameters(), r.regressor(r.q0, np.zeros(r.nv), np.ones(r.nv), np.zeros(r.nv))]",
            "ok",
            [name],
            fast=name in ("ur5",),
        )
        cases.append(c)
    return cases


# --- CLI ---------------------------------------------------------------------------------------


def cli(
    cid,
    family,
    title,
    args,
    expect="either",
    hints=(),
    fast=False,
    timeout=60.0,
    setup=None,
    check=None,
    exclusive=False,
):
    c = Case(
        id=cid,
        kind="cli",
        family=family,
        title=title,
        args=list(args),
        expect=expect,
        hints=list(hints),
        timeout=timeout,
        setup=setup,
        check=check,
        exclusive=exclusive,
    )
    c.fast = fast
    c.reproducer = "pinadapt " + " ".join(_q(a) for a in args)
    c.size = len(" ".join(args))
    return c


def _q(a: str) -> str:
    return a if a and all(ch.isalnum() or ch in "-_.,/{}=" for ch in a) else repr(a)


VALUES = [
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "1e308",
    "-1e308",
    "1e-308",
    "1e9",
    "1e-12",
    "abc",
    "",
    "1e400",
    "1,2",
    "1,2,3",
    "-0",
    "0x10",
    "1_0",
]


def _expect_run(opt: str, v: str) -> str:
    text_bad = v in ("abc", "", "0x10", "1,2,3") or (
        v == "1,2" and opt not in ("--K", "--Lambda", "--viscous", "--coulomb")
    )
    if text_bad or v in ("nan", "inf", "-inf", "1e400"):
        return "error" if not (opt == "--payload-time" and v == "inf") else "either"
    x = 1.0 if v == "1,2" else float(v)
    positive = ("--duration", "--dt", "--gamma", "--mass-scale", "--K", "--Lambda")
    nonneg = ("--payload-mass", "--noise-position", "--noise-velocity", "--viscous", "--coulomb")
    if opt in positive and x <= 0:
        return "error"
    if opt in nonneg and x < 0:
        return "error"
    if opt == "--duration" and (x >= 1e7 or x < 1e-3):
        return "error"
    if opt == "--dt" and (x > 0.05 or x < 1e-7):
        return "error"
    return "either"


def cli_cases() -> list[Case]:
    C = []
    base = ["run", "--robot", "two_link", "--duration", "0.05", "--out", "o", "--no-figures"]
    for opt in (
        "--duration",
        "--dt",
        "--amplitude",
        "--payload-mass",
        "--payload-time",
        "--gamma",
        "--mass-scale",
        "--noise-position",
        "--noise-velocity",
        "--K",
        "--Lambda",
        "--viscous",
        "--coulomb",
    ):
        for i, v in enumerate(VALUES):
            args = list(base)
            if opt == "--duration":
                args[3:5] = []
            if opt == "--gamma":
                args += ["--law", "slotine-li"]
            args += [f"{opt}={v}"]
            name = opt.strip("-")
            hints = [name, name.replace("-", " "), name.replace("-", "_")]
            fam = (
                "cli-size"
                if (opt, v) in (("--duration", "1e9"), ("--dt", "1e-12"), ("--duration", "1e308"))
                else "cli-run-number"
            )
            fast = (opt, v) in (
                ("--duration", "1e9"),
                ("--noise-position", "inf"),
                ("--payload-mass", "-1"),
                ("--viscous", "1e9"),
                ("--mass-scale", "1e308"),
            )
            C.append(
                cli(
                    f"cli-run{opt}-{i:02d}",
                    fam,
                    f"run {opt}={v!r}",
                    args,
                    _expect_run(opt, v),
                    hints,
                    fast=fast,
                )
            )
    for i, v in enumerate(["-1", "1.5", "abc", "99999999999999999999", "0", "2**70"]):
        C.append(
            cli(
                f"cli-run--seed-{i:02d}",
                "cli-run-number",
                f"run --seed={v} with noise",
                base + ["--noise-position", "0.001", f"--seed={v}"],
                "either" if v in ("0", "99999999999999999999") else "error",
                ["seed"],
            )
        )
    for i, (v, exp) in enumerate(
        [
            ("nope", "error"),
            ("base", "error"),
            ("", "either"),
            ("tip", "ok"),
            ("link1", "ok"),
            ("joint2", "either"),
            ("universe", "error"),
        ]
    ):
        C.append(
            cli(
                f"cli-run-plink-{i:02d}",
                "cli-run-option",
                f"run --payload-link={v!r}",
                base + [f"--payload-link={v}"],
                exp,
                ["payload", "link", v or "link"],
            )
        )
    extra = [
        (
            "quintic-amp-1e308",
            ["--trajectory", "quintic", "--amplitude", "1e308"],
            "either",
            ["amplitude"],
        ),
        (
            "quintic-amp-nan",
            ["--trajectory", "quintic", "--amplitude", "nan"],
            "error",
            ["amplitude"],
        ),
        ("torque-limit", ["--torque-limit", "urdf"], "either", []),
        ("law-bogus", ["--law", "bogus"], "error", ["law", "bogus"]),
        (
            "law-twice",
            ["--law", "exponential", "--law", "exponential"],
            "error",
            ["law", "exponential"],
        ),
        ("three-laws", ["--law", "exponential", "--law", "slotine-li", "--law", "none"], "ok", []),
        ("K-1e308-pay", ["--K", "1e308"], "either", ["K"]),
        ("no-adapt", ["--no-friction-adaptation"], "ok", []),
        ("payload-time-nan", ["--payload-time", "nan"], "error", ["payload"]),
        ("payload-mass-nan", ["--payload-mass", "nan"], "error", ["payload"]),
        (
            "mass-scale-tiny",
            ["--mass-scale", "1e-300"],
            "either",
            ["mass-scale", "mass scale", "mass_scale"],
        ),
        ("gamma-exp", ["--gamma", "-1"], "error", ["gamma"]),
        (
            "viscous-1e9-figs",
            ["--viscous", "1e9", "--coulomb", "0"],
            "either",
            ["viscous", "friction", "stiff"],
        ),
        ("default", [], "ok", []),
    ]
    for cid, options, exp, hints in extra:
        C.append(
            cli(
                f"cli-run-{cid}",
                "cli-run-option",
                f"run {' '.join(options)}",
                base + options,
                exp,
                hints,
                fast=cid in ("default", "three-laws"),
            )
        )
    C.append(
        cli(
            "cli-run-figures",
            "cli-run-option",
            "run with figures (ok)",
            ["run", "--robot", "two_link", "--duration", "0.05", "--out", "o"],
            "ok",
            [],
        )
    )
    C.append(
        cli(
            "cli-run-ur5",
            "cli-run-option",
            "run --robot ur5 (ok)",
            ["run", "--robot", "ur5", "--duration", "0.05", "--out", "o", "--no-figures"],
            "ok",
            [],
            fast=True,
        )
    )

    # --out / --html targets
    def a_file(tmp):
        (tmp / "f").write_text("x")

    def a_loop(tmp):
        os.symlink("loop", tmp / "loop")

    def a_dir(tmp):
        (tmp / "d").mkdir()
        (tmp / "d" / "old.txt").write_text("x")

    outs = [
        ("file", "f", a_file, "error"),
        ("under-file", "f/sub", a_file, "error"),
        ("devnull", "/dev/null", None, "error"),
        ("loop", "loop", a_loop, "error"),
        ("long", "n" * 300, None, "error"),
        ("existing-dir", "d", a_dir, "ok"),
        ("empty", "", None, "either"),
        ("proc", "/proc/version/x", None, "error"),
    ]
    commands = {
        "run": ["run", "--robot", "two_link", "--duration", "0.05"],
        "reproduce": ["reproduce", "--no-figures"],
        "sweep": [
            "sweep",
            "--duration",
            "0.05",
            "--workers",
            "1",
            "--no-progress",
            "--seeds",
            "1",
            "--law",
            "exponential",
        ],
    }
    for cmd, args in commands.items():
        for cid, target, setup, exp in outs:
            if cmd == "reproduce" and cid in ("long", "empty", "proc"):
                continue
            C.append(
                cli(
                    f"cli-out-{cmd}-{cid}",
                    "cli-out",
                    f"{cmd} --out {target[:20]!r}{' (exists as a file)' if setup is a_file else ''}",
                    args + ["--out", target],
                    exp,
                    ["out", target[:20] or "out", "director", "folder", "file"],
                    setup=setup,
                    fast=(cmd, cid) in (("run", "file"),),
                    timeout=90,
                )
            )
    C.append(
        cli(
            "cli-html-under-file",
            "cli-out",
            "run --html f/x.html (under a file)",
            commands["run"] + ["--html", "f/x.html"],
            "error",
            ["html", "f/x.html"],
            setup=a_file,
        )
    )
    C.append(
        cli(
            "cli-html-dir",
            "cli-out",
            "run --html d (a folder)",
            commands["run"] + ["--html", "d"],
            "error",
            ["html", "d"],
            setup=a_dir,
        )
    )

    # --robot
    def files(tmp):
        (tmp / "empty.urdf").write_text("")
        (tmp / "bin.urdf").write_bytes(random.Random(2).randbytes(500))
        os.symlink("loop.urdf", tmp / "loop.urdf")
        (tmp / "dir.urdf").mkdir()

    robots = [
        ("nope.urdf", "error"),
        ("nope", "error"),
        ("{tmp}", "error"),
        ("/dev/null", "error"),
        ("/dev/zero", "error"),
        ("", "error"),
        ("ur5 ", "either"),
        ("UR5", "either"),
        ("talos", "error"),
        ("solo12", "error"),
        ("double_pendulum", "ok"),
        ("empty.urdf", "error"),
        ("bin.urdf", "error"),
        ("loop.urdf", "error"),
        ("dir.urdf", "error"),
        ("http://example.com/x.urdf", "error"),
        ("r" * 5000, "error"),
        ("-", "error"),
    ]
    for i, (r, exp) in enumerate(robots):
        C.append(
            cli(
                f"cli-robot-{i:02d}",
                "cli-robot",
                f"run --robot {r[:30]!r}",
                ["run", f"--robot={r}", "--duration", "0.05"],
                exp,
                [r.strip()[:20] or "robot", "robot"] + (["folder"] if r == "{tmp}" else []),
                setup=files,
                fast=r == "loop.urdf",
            )
        )

    # sweep
    sw = ["sweep", "--duration", "0.05", "--no-progress", "--out", "s"]
    sweeps = [
        ("workers-neg", ["--workers", "-1"], "error", ["workers"]),
        ("workers-0", ["--workers", "0"], "either", ["workers"]),
        ("workers-abc", ["--workers", "abc"], "error", ["workers"]),
        ("seeds-0", ["--workers", "1", "--seeds", "0"], "error", ["seeds"]),
        ("seeds-neg", ["--workers", "1", "--seeds", "-1"], "error", ["seeds"]),
        (
            "seeds-huge",
            ["--workers", "1", "--seeds", "1000000000"],
            "error",
            ["seeds", "runs", "cases"],
        ),
        ("K-nan", ["--workers", "1", "--K", "nan"], "error", ["K"]),
        ("K-neg", ["--workers", "1", "--K", "-1"], "error", ["K"]),
        ("K-0", ["--workers", "1", "--K", "0"], "error", ["K"]),
        ("K-inf", ["--workers", "1", "--K", "inf"], "error", ["K"]),
        ("K-1e308", ["--workers", "1", "--K", "1e308"], "either", ["K"]),
        ("K-list", ["--workers", "1", "--K", "10,105"], "ok", []),
        ("K-badlist", ["--workers", "1", "--K", "10,,105"], "error", ["K"]),
        ("Lambda-nan", ["--workers", "1", "--Lambda", "nan"], "error", ["Lambda"]),
        ("Lambda-neg", ["--workers", "1", "--Lambda", "-1"], "error", ["Lambda"]),
        ("payload-neg", ["--workers", "1", "--payload-mass", "-1"], "error", ["payload"]),
        ("payload-nan", ["--workers", "1", "--payload-mass", "nan"], "error", ["payload"]),
        ("fscale-neg", ["--workers", "1", "--friction-scale", "-1"], "error", ["friction"]),
        ("fscale-nan", ["--workers", "1", "--friction-scale", "nan"], "error", ["friction"]),
        (
            "fscale-1e9",
            ["--workers", "1", "--friction-scale", "1e9"],
            "either",
            ["friction", "stiff"],
        ),
        ("mscale-0", ["--workers", "1", "--mass-scale", "0"], "error", ["mass"]),
        ("mscale-neg", ["--workers", "1", "--mass-scale", "-1"], "error", ["mass"]),
        ("mscale-nan", ["--workers", "1", "--mass-scale", "nan"], "error", ["mass"]),
        ("mscale-1e308", ["--workers", "1", "--mass-scale", "1e308"], "either", ["mass"]),
        ("noise-neg", ["--workers", "1", "--noise-position", "-1"], "error", ["noise"]),
        ("noise-nan", ["--workers", "1", "--noise-position", "nan"], "error", ["noise"]),
        ("noise-inf", ["--workers", "1", "--noise-position", "inf"], "error", ["noise"]),
        ("dur-0", ["--workers", "1", "--duration", "0"], "error", ["duration"]),
        ("dur-neg", ["--workers", "1", "--duration", "-1"], "error", ["duration"]),
        ("dur-nan", ["--workers", "1", "--duration", "nan"], "error", ["duration"]),
        ("dur-1e9", ["--workers", "1", "--duration", "1e9"], "error", ["duration"]),
        ("dur-tiny", ["--workers", "1", "--duration", "1e-12"], "error", ["duration"]),
        ("robot-nope", ["--workers", "1", "--robot", "nope"], "error", ["nope"]),
        ("robot-two-link", ["--workers", "1", "--robot", "two_link"], "ok", []),
        ("robot-ur5", ["--workers", "1", "--robot", "ur5", "--law", "exponential"], "ok", []),
        ("law-bogus", ["--workers", "1", "--law", "bogus"], "error", ["law"]),
        ("default-1", ["--workers", "1"], "ok", []),
    ]
    for cid, options, exp, hints in sweeps:
        C.append(
            cli(
                f"cli-sweep-{cid}",
                "cli-size" if cid in ("seeds-huge", "dur-1e9") else "cli-sweep",
                f"sweep {' '.join(options)}",
                sw + options,
                exp,
                hints,
                fast=cid in ("workers-neg", "seeds-0"),
                timeout=90,
            )
        )
    C.append(
        cli(
            "cli-sweep-workers-2",
            "cli-sweep",
            "sweep --workers 2 (ok)",
            sw + ["--workers", "2"],
            "ok",
            [],
            exclusive=True,
            timeout=90,
        )
    )
    C.append(
        cli(
            "cli-sweep-workers-1000",
            "cli-sweep",
            "sweep --workers 1000",
            sw + ["--workers", "1000"],
            "either",
            ["workers"],
            exclusive=True,
            timeout=90,
        )
    )
    C.append(
        cli(
            "cli-sweep-progress",
            "cli-sweep",
            "sweep with the progress bar (ok)",
            ["sweep", "--duration", "0.05", "--workers", "1", "--out", "s"],
            "ok",
            [],
        )
    )

    C.append(
        cli(
            "cli-reproduce",
            "cli-reproduce",
            "reproduce --no-figures (ok)",
            ["reproduce", "--no-figures"],
            "ok",
            [],
            timeout=120,
        )
    )
    C.append(
        cli(
            "cli-reproduce-out",
            "cli-reproduce",
            "reproduce --out r (ok, figures)",
            ["reproduce", "--out", "r"],
            "ok",
            [],
            timeout=120,
        )
    )
    C.append(cli("cli-robots", "cli-robots", "robots (ok)", ["robots"], "ok", [], fast=True))
    C.append(
        cli(
            "cli-robots-details",
            "cli-robots",
            "robots --details: every listed robot loads",
            ["robots", "--details"],
            "ok",
            [],
            timeout=300,
            check=lambda tmp, run: [
                f"listed-but-refused:{l.split()[0]}"
                for l in run["stdout"].splitlines()
                if "cannot be loaded" in l
            ],
        )
    )
    C.append(
        cli(
            "cli-robots-bogus",
            "cli-robots",
            "robots --bogus",
            ["robots", "--bogus"],
            "error",
            ["bogus"],
        )
    )
    C.append(
        cli("cli-nothing", "cli-robots", "no subcommand", [], "error", ["command", "required"])
    )
    return C


def _listed_refused(cases):
    return cases


# --- Ctrl-C -----------------------------------------------------------------------------------


def sigint(cid, title, args, trigger, check=None, timeout=120.0, fast=False):
    c = Case(
        id=cid,
        kind="sigint",
        family="sigint",
        title=title,
        args=list(args),
        trigger=dict(trigger),
        check=check,
        timeout=timeout,
        exclusive=True,
        expect="error",
    )
    c.fast = fast
    c.reproducer = "pinadapt " + " ".join(args) + f"  # then Ctrl-C {trigger}"
    return c


def _needs(*names, quick=None, later_laws=False):
    def check(tmp: Path, run: dict) -> list[str]:
        # A Ctrl-C that lands before any work (a one-line "interrupted", no output at all)
        # has nothing to keep; otherwise every named output must be on disk.
        nothing_started = not run["stdout"].strip() and run["stderr"].strip() == (
            "pinadapt: interrupted (Ctrl-C)"
        )
        flags = [] if nothing_started else [f"lost:{n}" for n in names if not list(tmp.rglob(n))]
        if later_laws:  # the interrupt hit the first law: did the others run to the end anyway?
            lines = [
                l for l in run["stdout"].splitlines() if l.startswith(("slotine-li:", "none:"))
            ]
            if any(l.endswith("completed") for l in lines):
                flags.append("kept-running:later laws ran to completion after Ctrl-C")
        if (
            quick is not None
            and run.get("after_sigint") is not None
            and run["after_sigint"] > quick
        ):
            flags.append(f"kept-running:{run['after_sigint']:.1f}s after Ctrl-C")
        return flags

    return check


def sigint_cases() -> list[Case]:
    three = [
        "run",
        "--robot",
        "two_link",
        "--law",
        "exponential",
        "--law",
        "slotine-li",
        "--law",
        "none",
        "--duration",
        "100",
    ]
    sweep = ["sweep", "--duration", "20", "--seeds", "8", "--out", "s"]
    return [
        sigint(
            "int-sweep-w2-mid",
            "Ctrl-C in sweep --workers 2 once 2 of 16 runs are done (the pool reports in pairs)",
            sweep + ["--workers", "2"],
            {"stderr": " 2/16 "},
            _needs("sweep.csv", quick=15),
            fast=True,
        ),
        sigint(
            "int-sweep-w2-early",
            "Ctrl-C in sweep --workers 2 before any run is done (1.5 s)",
            sweep + ["--workers", "2"],
            {"after": 1.5},
            _needs(quick=15),
        ),
        sigint(
            "int-sweep-w1-mid",
            "Ctrl-C in sweep --workers 1 once 3 of 16 runs are done",
            sweep + ["--workers", "1"],
            {"stderr": " 3/16 "},
            _needs("sweep.csv", quick=15),
        ),
        sigint(
            "int-reproduce-figures",
            "Ctrl-C in reproduce --out r while it draws the figures",
            ["reproduce", "--out", "r"],
            {"stdout": "wrote metrics.json", "delay": 0.3},
            _needs("metrics.json", quick=15),
            fast=True,
        ),
        sigint(
            "int-reproduce-sim",
            "Ctrl-C in reproduce --out r during the simulations (1.5 CPU s)",
            ["reproduce", "--out", "r"],
            {"cpu": 1.5},
            _needs(quick=15),
        ),
        sigint(
            "int-run-3laws",
            "Ctrl-C during the first of 3 laws (run --duration 100, 3 CPU s)",
            three + ["--out", "o", "--no-figures"],
            {"cpu": 3.0},
            _needs("metrics.json", quick=15, later_laws=True),
            fast=True,
        ),
        sigint(
            "int-run-1law",
            "Ctrl-C in a single-law run --duration 100 (3 CPU s)",
            ["run", "--robot", "two_link", "--duration", "100", "--out", "o", "--no-figures"],
            {"cpu": 3.0},
            _needs("metrics.json", quick=15),
        ),
        sigint(
            "int-run-figures",
            "Ctrl-C in run --out o while it draws the figures",
            [
                "run",
                "--robot",
                "two_link",
                "--duration",
                "2",
                "--law",
                "exponential",
                "--law",
                "slotine-li",
                "--out",
                "o",
            ],
            {"stdout": "wrote metrics.json", "delay": 0.2},
            _needs("metrics.json", quick=15),
        ),
        sigint(
            "int-robots-details",
            "Ctrl-C in robots --details while it loads the robots",
            ["robots", "--details"],
            {"stdout": "baxter"},
            _needs(quick=15),
        ),
    ]


# --- all --------------------------------------------------------------------------------------


def all_cases(profile: str, python: str) -> list[Case]:
    base = TWO_LINK.read_text()
    try:
        ur5_path = subprocess.run(
            [python, "-c", "import pinadapt; print(pinadapt.load_robot('ur5').files.urdf)"],
            capture_output=True,
            text=True,
            timeout=120,
        ).stdout.strip()
        ur5 = Path(ur5_path).read_text()
    except Exception:  # noqa: BLE001
        ur5 = None
    cases = []
    cases += two_link_value_cases(base)
    cases += two_link_structure_cases(base)
    cases += encoding_cases(base)
    cases += big_cases(base, profile)
    cases += urdf_run_cases(base)
    if ur5:
        cases += ur5_cases(ur5, 150 if profile == "long" else 3)
    cases += two_link_random_cases(base, 60 if profile == "long" else 0)
    cases += api_cases()
    cases += (
        robot_list_cases(python)
        if profile == "long"
        else [c for c in robot_list_cases(python) if c.fast]
    )
    cases += cli_cases()
    cases += sigint_cases()
    ids = [c.id for c in cases]
    assert len(ids) == len(set(ids)), sorted({i for i in ids if ids.count(i) > 1})
    if profile == "fast":
        cases = [c for c in cases if getattr(c, "fast", False)]
        for c in cases:
            c.timeout = min(c.timeout, 20.0)
            if c.kind == "sigint":
                c.trigger["grace"] = 10.0
    return cases
