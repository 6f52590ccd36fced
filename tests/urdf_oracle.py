"""An independent reading of what a URDF file means for the dynamics, and its comparison
with the model pinadapt builds: the one URDF oracle of the fuzz suite (tests/fuzzing.py) and
of the fuzz campaign (tools/fuzz_campaign/harness.py, which puts tests/ on its path).

No pinadapt, Pinocchio or yourdfpy code is used here: the XML is read with the standard
library's ElementTree (expat) and every number with a strict grammar. The verdict follows the
loader's documented rules (docs/guide/urdf.md, "What the loader accepts, refuses and warns
about"), not the loader's code:
surrounding spaces of a number, mass 0 with a nonzero inertia, an undeclared namespace prefix
or a default namespace, a ``<limit>`` without effort or velocity, an undefined ``world``
parent and an indefinite inertia that the moving body carrying it makes definite are
accepted (``notes``); magnitudes above 1e9 (except limits and axes), DTD entities and an
indefinite moving body are refused. The reading gives

* ``problems``: why the file must be refused, empty when it must load;
* ``meaning``: what a lenient but unambiguous reader would take it to mean (Python's
  ``float`` for numbers, the first of duplicated elements), or None when there is no such
  meaning (a vector of 2 numbers, a NaN, a missing required element, a broken tree...);
* ``scope``: reasons pinadapt is documented to refuse the file (floating/planar joints,
  no moving joint), so that only a clean error is right.

The meaning is expressed the way Pinocchio builds a fixed-base model, so it can be compared
with ``robot.uncoupled()`` (the model before ``<mimic>`` joints are coupled to their
leaders, which tests/test_mimic.py checks) field by field: bodies attached by fixed joints
are merged into the
moving joint that carries them, joint placements are relative to the parent moving joint.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np

#: A plain ASCII decimal number: what urdfdom's and any C locale parser accept, nothing more.
STRICT_FLOAT = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z", re.ASCII)
XML_SPACE = re.compile(r"[ \t\r\n]+")
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
#: The loader refuses magnitudes above this (masses, inertias, origins, dynamics).
LARGEST = 1e9


class NoMeaning(Exception):
    """The file has no unambiguous meaning (raised internally)."""


@dataclass
class JointMeaning:
    name: str
    kind: str  # revolute | continuous | prismatic
    axis: np.ndarray  # unit (3,)
    placement: np.ndarray  # (4, 4) in the parent moving joint's frame
    parent: str | None  # parent moving joint's name, None = universe
    lower: float | None
    upper: float | None
    effort: float
    velocity: float
    damping: float
    friction: float


@dataclass
class Meaning:
    joints: dict = field(default_factory=dict)  # name -> JointMeaning
    bodies: dict = field(default_factory=dict)  # joint name -> (mass, lever (3,), I_com (3,3))
    nonfinite: bool = False


@dataclass
class Reading:
    problems: list = field(default_factory=list)
    meaning: Meaning | None = None
    scope: list = field(default_factory=list)
    notes: list = field(default_factory=list)

    @property
    def valid(self) -> bool:
        return not self.problems and not self.scope


def rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    """R = Rz(y) Ry(p) Rx(r), the URDF convention (fixed axes x, y, z)."""
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


class _Reader:
    def __init__(self):
        self.r = Reading()
        self.meaningful = True

    def problem(self, text: str, meaningful: bool = True) -> None:
        self.r.problems.append(text)
        if not meaningful:
            self.meaningful = False

    # numbers -------------------------------------------------------------------------
    def scalar(self, raw: str, where: str, bounded: bool = True) -> float:
        stripped = raw.strip(" \t\r\n")
        if stripped != raw:
            self.r.notes.append(f"{where}: {raw!r} has spaces around it (read without them)")
        if STRICT_FLOAT.match(stripped):
            value = float(stripped)
        else:
            self.problem(f"{where}: {raw!r} is not a plain decimal number")
            try:
                value = float(raw)  # lenient: what Python would make of it
            except ValueError:
                self.meaningful = False
                return math.nan
        if not math.isfinite(value):
            self.problem(f"{where}: {raw!r} is not finite", meaningful=False)
        elif bounded and abs(value) > LARGEST:
            self.problem(f"{where}: {raw!r} is above {LARGEST:g} in magnitude")
        return value

    def attr_scalar(self, el, attr: str, where: str, default=None, required=False, bounded=True):
        raw = el.get(attr)
        if raw is None:
            if required:
                self.problem(f"{where}: missing attribute {attr}", meaningful=False)
            return default
        return self.scalar(raw, f"{where} {attr}", bounded)

    def attr_vector(
        self, el, attr: str, where: str, default=(0.0, 0.0, 0.0), required=False, bounded=True
    ):
        raw = el.get(attr)
        if raw is None:
            if required:
                self.problem(f"{where}: missing attribute {attr}", meaningful=False)
            return np.array(default, dtype=float)
        tokens = [t for t in XML_SPACE.split(raw.strip(" \t\r\n")) if t]
        if len(tokens) != 3:
            self.problem(
                f"{where} {attr}: {raw!r} has {len(tokens)} numbers, not 3", meaningful=False
            )
            return np.array(default, dtype=float)
        return np.array([self.scalar(t, f"{where} {attr}", bounded) for t in tokens])

    # elements --------------------------------------------------------------------------
    def one(self, parent, tag: str, where: str):
        found = parent.findall(tag)
        if len(found) > 1:
            self.problem(f"{where}: {len(found)} <{tag}> elements")  # lenient: the first
        return found[0] if found else None

    def origin(self, parent, where: str) -> np.ndarray:
        el = self.one(parent, "origin", where)
        T = np.eye(4)
        if el is None:
            return T
        xyz = self.attr_vector(el, "xyz", f"{where} <origin>")
        rpy = self.attr_vector(el, "rpy", f"{where} <origin>")
        with np.errstate(all="ignore"):
            T[:3, :3] = rpy_matrix(*rpy) if np.all(np.isfinite(rpy)) else np.nan
        T[:3, 3] = xyz
        return T


def read(xml_text: str | bytes) -> Reading:
    """Read a URDF's meaning (see the module docstring)."""
    rd = _Reader()
    text = xml_text.decode("utf-8", "replace") if isinstance(xml_text, bytes) else xml_text
    if "<!ENTITY" in text:
        rd.problem("a DTD entity declaration (refused: Pinocchio does not expand entities)")
    try:
        root = _parse(xml_text, rd)
    except ET.ParseError as err:
        rd.problem(f"not well-formed XML: {err}", meaningful=False)
        return rd.r
    except Exception as err:  # noqa: BLE001 - e.g. a ValueError for bad encodings
        rd.problem(f"cannot be read as XML: {type(err).__name__}: {err}", meaningful=False)
        return rd.r
    if root.tag != "robot":
        if isinstance(root.tag, str) and root.tag.endswith("}robot"):
            # <robot xmlns="..."> puts every element in a namespace; a namespace-blind reader
            # would still see a URDF, so the file is ambiguous: read it without namespaces.
            rd.r.notes.append(f"root element is namespaced: {root.tag}")
            for el in root.iter():
                if isinstance(el.tag, str) and "}" in el.tag:
                    el.tag = el.tag.split("}", 1)[1]
        else:
            rd.problem(f"root element is <{root.tag}>, not <robot>", meaningful=False)
            return rd.r
    if not root.get("name"):
        rd.r.notes.append("<robot> has no name (it has no physical meaning)")

    # links -------------------------------------------------------------------------------
    links: dict[str, object] = dict(_named(rd, root, "link"))
    inertials: dict[str, tuple] = {}
    for name, el in links.items():
        where = f"link {name!r}"
        inertial = rd.one(el, "inertial", where)
        if inertial is None:
            continue
        w = f"{where} <inertial>"
        T = rd.origin(inertial, w)
        mass_el = rd.one(inertial, "mass", w)
        if mass_el is None:
            rd.problem(f"{w}: no <mass>", meaningful=False)
            mass = math.nan
        else:
            mass = rd.attr_scalar(mass_el, "value", f"{w} <mass>", required=True)
        inertia_el = rd.one(inertial, "inertia", w)
        I = np.full((3, 3), math.nan)
        if inertia_el is None:
            rd.problem(f"{w}: no <inertia>", meaningful=False)
        else:
            v = {
                k: rd.attr_scalar(inertia_el, k, f"{w} <inertia>", required=True)
                for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
            }
            if all(x is not None for x in v.values()):
                I = np.array(
                    [
                        [v["ixx"], v["ixy"], v["ixz"]],
                        [v["ixy"], v["iyy"], v["iyz"]],
                        [v["ixz"], v["iyz"], v["izz"]],
                    ],
                    dtype=float,
                )
        if mass is not None and math.isfinite(mass) and np.all(np.isfinite(I)):
            if mass < 0:
                rd.problem(f"{w}: negative mass {mass!r}")
            if mass == 0 and np.any(I != 0):
                rd.r.notes.append(f"{w}: mass 0 with a nonzero inertia")
            with np.errstate(all="ignore"):
                eig = np.linalg.eigvalsh(I) if np.all(np.isfinite(I * 1.0)) else None
            if eig is not None and np.all(np.isfinite(eig)):
                if eig[0] < -1e-9 * max(1.0, abs(eig[-1])):
                    # refused only if the moving body carrying it is indefinite (below)
                    rd.r.notes.append(
                        f"{w}: inertia not positive semi-definite (min eigenvalue {eig[0]:.3g})"
                    )
                if eig[0] + eig[1] < eig[2] - 1e-9 * max(1.0, abs(eig[-1])):
                    rd.r.notes.append(f"{w}: inertia breaks the triangle inequality")
        with np.errstate(all="ignore"):
            R = T[:3, :3]
            inertials[name] = (mass, T[:3, 3].copy(), R @ I @ R.T)
    for name, el in links.items():  # visuals and collisions of every link, inertial or not
        for tag in ("visual", "collision"):
            for vis in el.findall(tag):
                geometry = vis.find("geometry")
                shapes = [] if geometry is None else [c for c in geometry if isinstance(c.tag, str)]
                if len(shapes) != 1:
                    rd.r.notes.append(f"link {name!r} <{tag}>: geometry has {len(shapes)} shapes")

    # joints ------------------------------------------------------------------------------
    joints = []
    for name, el in _named(rd, root, "joint"):
        where = f"joint {name!r}"
        kind = el.get("type")
        if kind not in JOINT_TYPES:
            rd.problem(f"{where}: type {kind!r} is not a URDF joint type", meaningful=False)
            continue
        if kind in ("floating", "planar"):
            rd.r.scope.append(f"{where}: {kind} joints are outside pinadapt's scope")
        parent_el, child_el = rd.one(el, "parent", where), rd.one(el, "child", where)
        parent = parent_el.get("link") if parent_el is not None else None
        child = child_el.get("link") if child_el is not None else None
        if parent == "world" and parent not in links:
            rd.r.notes.append(f"{where}: parent 'world' not defined (the fixed world frame)")
            links["world"] = ET.Element("link", name="world")
        if parent not in links or child not in links:
            rd.problem(
                f"{where}: parent {parent!r} / child {child!r} not defined links", meaningful=False
            )
            continue
        T = rd.origin(el, where)
        axis = np.array([1.0, 0.0, 0.0])
        lower = upper = None
        effort = velocity = math.inf
        damping = friction = 0.0
        if kind in ("revolute", "continuous", "prismatic"):
            axis_el = rd.one(el, "axis", where)
            if axis_el is not None:
                if axis_el.get("xyz") is None:
                    # <axis/> without xyz: invalid; leniently the default of a missing <axis>
                    rd.problem(f"{where} <axis>: no xyz (read as the default 1 0 0)")
                    raw = np.array([1.0, 0.0, 0.0])
                else:
                    raw = rd.attr_vector(
                        axis_el, "xyz", f"{where} <axis>", default=(1.0, 0.0, 0.0), bounded=False
                    )
                if np.all(np.isfinite(raw)):
                    big = np.max(np.abs(raw))
                    if not big > 0:
                        rd.problem(f"{where} <axis>: the zero vector", meaningful=False)
                    else:
                        scaled = raw / big
                        axis = scaled / np.linalg.norm(scaled)
            limit_el = rd.one(el, "limit", where)
            if limit_el is None:
                if kind != "continuous":
                    rd.problem(f"{where}: a {kind} joint needs <limit>", meaningful=False)
            else:
                w = f"{where} <limit>"
                effort = rd.attr_scalar(limit_el, "effort", w, default=math.inf, bounded=False)
                velocity = rd.attr_scalar(limit_el, "velocity", w, default=math.inf, bounded=False)
                if limit_el.get("effort") is None or limit_el.get("velocity") is None:
                    rd.r.notes.append(f"{w}: no effort or velocity (unlimited)")
                if kind != "continuous":
                    lower = rd.attr_scalar(limit_el, "lower", w, default=0.0, bounded=False)
                    upper = rd.attr_scalar(limit_el, "upper", w, default=0.0, bounded=False)
                    if lower is not None and upper is not None and lower > upper:
                        rd.problem(f"{w}: lower {lower!r} > upper {upper!r}")
                for label, value in (("effort", effort), ("velocity", velocity)):
                    if value is not None and value < 0:
                        rd.problem(f"{w}: negative {label} {value!r}")
            dyn = rd.one(el, "dynamics", where)
            if dyn is not None:
                w = f"{where} <dynamics>"
                damping = rd.attr_scalar(dyn, "damping", w, default=0.0)
                friction = rd.attr_scalar(dyn, "friction", w, default=0.0)
                for label, value in (("damping", damping), ("friction", friction)):
                    if value is not None and value < 0:
                        rd.problem(f"{w}: negative {label} {value!r}")
        joints.append(
            dict(
                name=name,
                kind=kind,
                parent=parent,
                child=child,
                T=T,
                axis=axis,
                lower=lower,
                upper=upper,
                effort=effort,
                velocity=velocity,
                damping=damping,
                friction=friction,
            )
        )

    # tree ----------------------------------------------------------------------------------
    parent_of: dict[str, dict] = {}
    for j in joints:
        if j["child"] in parent_of:
            rd.problem(f"link {j['child']!r} has two parent joints", meaningful=False)
        parent_of[j["child"]] = j
    roots = [n for n in links if n not in parent_of]
    if len(roots) != 1:
        rd.problem(f"{len(roots)} root links: {roots[:5]}", meaningful=False)
        return rd.r
    children: dict[str, list] = {}
    for j in joints:
        children.setdefault(j["parent"], []).append(j)
    owner: dict[str, tuple] = {roots[0]: (None, np.eye(4))}
    stack = [roots[0]]
    order = []
    while stack:
        link = stack.pop()
        order.append(link)
        own, T_own_link = owner[link]
        for j in children.get(link, []):
            if j["child"] in owner:
                rd.problem(f"joint {j['name']!r} closes a loop", meaningful=False)
                continue
            with np.errstate(all="ignore"):
                T = T_own_link @ j["T"]
            if j["kind"] == "fixed":
                owner[j["child"]] = (own, T)
            else:
                owner[j["child"]] = (j["name"], np.eye(4))
                j["placement"] = T
                j["parent_moving"] = own
            stack.append(j["child"])
    if len(owner) != len(links):
        rd.problem(f"{len(links) - len(owner)} links not connected to the root", meaningful=False)
    moving = [j for j in joints if j["kind"] in ("revolute", "continuous", "prismatic")]
    if not moving:
        rd.r.scope.append("no moving joint")
    if not rd.meaningful:
        return rd.r

    # meaning -------------------------------------------------------------------------------
    m = Meaning()
    acc: dict[str, tuple | None] = {j["name"]: None for j in moving}
    with np.errstate(all="ignore"):
        for link, (own, T) in owner.items():
            if own is None or link not in inertials:
                continue
            mass, com, I_com = inertials[link]
            R, p = T[:3, :3], T[:3, 3]
            body = (mass, R @ com + p, R @ I_com @ R.T)
            acc[own] = body if acc[own] is None else _add_inertia(acc[own], body)
        for name, body in acc.items():
            mass, lever, I_com = body if body is not None else (0.0, np.zeros(3), np.zeros((3, 3)))
            m.bodies[name] = (mass, lever, I_com)
            if not (
                math.isfinite(mass) and np.all(np.isfinite(lever)) and np.all(np.isfinite(I_com))
            ):
                m.nonfinite = True
            elif np.linalg.eigvalsh(I_com)[0] < -1e-9 * max(1.0, np.abs(I_com).max()):
                rd.problem(f"body of joint {name!r}: inertia not positive semi-definite")
    for j in moving:
        if not np.all(np.isfinite(j["placement"])):
            m.nonfinite = True
        m.joints[j["name"]] = JointMeaning(
            j["name"],
            j["kind"],
            j["axis"],
            j["placement"],
            j["parent_moving"],
            j["lower"],
            j["upper"],
            j["effort"],
            j["velocity"],
            j["damping"],
            j["friction"],
        )
    rd.r.meaning = m
    return rd.r


def _named(rd: _Reader, root, tag: str):
    """(name, element) of each <tag> child of ``root`` that has a name, in file order; a
    missing or repeated name is a problem (the file then has no meaning).
    """
    seen = set()
    for el in root.findall(tag):
        name = el.get("name")
        if not name:
            rd.problem(f"a <{tag}> without a name", meaningful=False)
            continue
        if name in seen:
            rd.problem(f"{tag} name {name!r} used twice", meaningful=False)
        seen.add(name)
        yield name, el


def _parse(xml_text, rd: _Reader):
    """ElementTree's reading; prefixes used without a declaration (``drake:``) are declared
    for the parse and their elements and attributes dropped, as the loader ignores them.
    """
    try:
        return ET.fromstring(xml_text)
    except ET.ParseError as err:
        if "unbound prefix" not in str(err):
            raise
    text = xml_text.decode("utf-8") if isinstance(xml_text, bytes) else xml_text
    text = re.sub(r"<\?xml[^>]*\?>", "", text, count=1)
    prefixes = sorted(
        set(re.findall(r"[<\s/]([A-Za-z_][\w.-]*):[A-Za-z_]", text))
        - {"xml", "xmlns", "http", "https"}
    )
    decl = "".join(f' xmlns:{p}="urn:undeclared:{p}"' for p in prefixes)
    text = re.sub(r"<([A-Za-z_][\w.-]*)", lambda m: f"<{m.group(1)}{decl}", text, count=1)
    root = ET.fromstring(text)
    rd.r.notes.append(f"undeclared namespace prefixes {prefixes} (ignored)")
    for el in list(root.iter()):
        for child in list(el):
            if isinstance(child.tag, str) and child.tag.startswith("{urn:undeclared:"):
                el.remove(child)
        for key in [k for k in el.attrib if k.startswith("{urn:undeclared:")]:
            del el.attrib[key]
    return root


def _add_inertia(a, b):
    """Two rigid bodies as one (mass, COM, inertia about the COM): parallel axes."""
    m1, c1, I1 = a
    m2, c2, I2 = b
    m = m1 + m2
    if not m > 0:
        return m, np.zeros(3), I1 + I2
    c = (m1 * c1 + m2 * c2) / m
    d = c1 - c2
    return m, c, I1 + I2 + (m1 * m2 / m) * (np.dot(d, d) * np.eye(3) - np.outer(d, d))


# --- comparison with a model dump -------------------------------------------------------------

#: The child program that loads ``sys.argv[1]`` with pinadapt and prints ``@@RESULT`` and the
#: JSON dump :func:`compare` reads (or the PinadaptError that refused the file).
PROBE = r"""
import json, sys, warnings
import numpy as np
import pinadapt
warnings.simplefilter("ignore", pinadapt.URDFWarning)  # documented: the file is accepted
path = sys.argv[1]
try:
    robot = pinadapt.load_robot(path)
except pinadapt.PinadaptError as err:
    error = {"kind": "pinadapt-error", "type": type(err).__name__, "message": str(err)}
    print("@@RESULT " + json.dumps(error))
    sys.exit(3)
m, q0 = robot.uncoupled()  # the file's joints; the <mimic> coupling: tests/test_mimic.py
joints, bodies = [], {}
for j in range(1, m.njoints):
    jm = m.joints[j]
    jd = jm.createData()
    iq, iv = m.idx_qs[j], m.idx_vs[j]
    q = np.asarray(q0)[iq:iq + m.nqs[j]]
    jm.calc(jd, q)
    S = np.asarray(jd.S, dtype=float).ravel().tolist() if m.nvs[j] == 1 else []
    joints.append(dict(name=m.names[j], shortname=jm.shortname(), S=S, nq=int(m.nqs[j]),
        placement=np.asarray(m.jointPlacements[j].homogeneous).ravel().tolist(),
        parent=m.names[m.parents[j]], lower=float(m.lowerPositionLimit[iq]),
        upper=float(m.upperPositionLimit[iq]), effort=float(m.effortLimit[iv]),
        velocity=float(m.velocityLimit[iv]), damping=float(m.damping[iv]),
        friction=float(m.friction[iv])))
    I = m.inertias[j]
    bodies[m.names[j]] = dict(mass=float(I.mass), lever=np.asarray(I.lever).tolist(),
                              inertia=np.asarray(I.inertia).ravel().tolist())
finite = {}
try:
    nv = robot.nv
    finite["parameters"] = bool(np.isfinite(robot.parameters()).all())
    Y = robot.regressor(robot.q0, np.zeros(nv), np.ones(nv), np.zeros(nv))
    finite["regressor"] = bool(np.isfinite(Y).all())
    finite["mass_matrix"] = bool(np.isfinite(robot.mass_matrix(robot.q0)).all())
    late = None
except pinadapt.PinadaptError as err:
    late = f"{type(err).__name__}: {err}"
print("@@RESULT " + json.dumps({"kind": "loaded", "joints": joints, "bodies": bodies,
                                "finite": finite, "late_error": late}))
"""


def _kind_of(shortname: str) -> str:
    if "Unbounded" in shortname or shortname.startswith("JointModelRUB"):
        return "continuous"
    if shortname.startswith("JointModelPlanar"):
        return "planar"
    if shortname.startswith("JointModelR"):
        return "revolute"
    if shortname.startswith("JointModelP"):
        return "prismatic"
    return shortname


def _close(a, b, rel=1e-9, abs_=1e-12) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        return False
    same_inf = np.isinf(a) & np.isinf(b) & (np.sign(a) == np.sign(b))
    with np.errstate(all="ignore"):
        ok = np.abs(a - b) <= abs_ + rel * np.maximum(1.0, np.maximum(np.abs(a), np.abs(b)))
    return bool(np.all(ok | same_inf))


def _dynamic_parameters(mass, lever, I_com) -> np.ndarray:
    """[m, m c, I about the frame origin (6)]: what the dynamics see, so that the COM of a
    body of 1e-320 kg does not count.
    """
    with np.errstate(all="ignore"):
        c = np.asarray(lever, dtype=float)
        I = np.asarray(I_com, dtype=float) + mass * (np.dot(c, c) * np.eye(3) - np.outer(c, c))
        return np.concatenate(([mass], mass * c, I[np.triu_indices(3)]))


def compare(meaning: Meaning, dump: dict) -> list[str]:
    """Differences between the file's meaning and the built model (dump of the probe)."""
    diffs = []
    got = {j["name"]: j for j in dump["joints"]}
    if set(got) != set(meaning.joints):
        missing = sorted(set(meaning.joints) - set(got))[:5]
        extra = sorted(set(got) - set(meaning.joints))[:5]
        diffs.append(f"moving joints differ: missing {missing}, extra {extra}")
    for name, want in meaning.joints.items():
        j = got.get(name)
        if j is None:
            continue
        kind = _kind_of(j["shortname"])
        if kind != want.kind:
            diffs.append(f"joint {name}: type {j['shortname']} for a {want.kind} joint")
            continue
        S = np.asarray(j["S"], dtype=float)  # [linear; angular]
        axis = S[:3] if want.kind == "prismatic" else S[3:]
        other = S[3:] if want.kind == "prismatic" else S[:3]
        if not (_close(axis, want.axis, 1e-9) and _close(other, np.zeros(3))):
            diffs.append(
                f"joint {name}: axis {np.round(S, 6).tolist()} for {want.axis.round(6).tolist()}"
            )
        if not _close(np.asarray(j["placement"]).reshape(4, 4), want.placement):
            diffs.append(f"joint {name}: placement differs")
        parent = None if j["parent"] == "universe" else j["parent"]
        if parent != want.parent:
            diffs.append(f"joint {name}: parent {parent!r} for {want.parent!r}")
        checks = [
            ("effort", j["effort"], want.effort),
            ("velocity", j["velocity"], want.velocity),
            ("damping", j["damping"], want.damping),
            ("friction", j["friction"], want.friction),
        ]
        if want.kind != "continuous":
            checks += [("lower", j["lower"], want.lower), ("upper", j["upper"], want.upper)]
        for label, a, b in checks:
            if b is not None and not _close(a, b):
                diffs.append(f"joint {name}: {label} {a!r} for {b!r}")
        body = dump["bodies"].get(name)
        mass, lever, I_com = meaning.bodies[name]
        if body is None:
            diffs.append(f"joint {name}: no body")
            continue
        have = _dynamic_parameters(
            body["mass"], body["lever"], np.asarray(body["inertia"]).reshape(3, 3)
        )
        want_p = _dynamic_parameters(mass, lever, I_com)
        if not _close(have[0], want_p[0]):
            diffs.append(f"body of {name}: mass {body['mass']!r} for {mass!r}")
        elif not _close(have[1:4], want_p[1:4]):
            have_com, want_com = np.round(body["lever"], 9).tolist(), np.round(lever, 9).tolist()
            diffs.append(f"body of {name}: COM {have_com} for {want_com}")
        elif not _close(have[4:], want_p[4:]):
            diffs.append(f"body of {name}: inertia differs")
    return diffs
