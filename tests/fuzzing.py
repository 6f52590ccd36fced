"""The machinery of the fuzz suite (tests/test_fuzz.py): one case in one fresh subprocess
with a timeout and a memory cap, the judges of its outcome, and an independent reading of a
URDF to compare the loaded model with.

A case passes when it ends in one of two outcomes:

    clean-error  CLI: exit 2 and one stderr line ``pinadapt: error: ...`` naming the problem
                 (argparse's usage + error also passes); API: a one-line PinadaptError naming
                 it; nothing else on stderr
    ok-equal     ran; a URDF's model equals the independent reading of the file; API / CLI:
                 every number finite, metrics.json strict JSON, a stopped run said so once

Anything else is a failure, named: hang (timeout), crash (a signal), traceback,
stderr-noise, unclear-error, accepted-invalid, silent-wrong.

Adapted from the fuzz campaign's harness (1,366 cases, issue 10).
"""

from __future__ import annotations

import json
import math
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import textwrap
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

PROFILE = os.environ.get("PINADAPT_FUZZ_PROFILE", "fast")
TIMEOUT = 30.0 if PROFILE == "fast" else 60.0
MEMORY = 4 * 1024**3
GOOD = ("clean-error", "ok-equal")


def _limits() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))


def _cpu_seconds(pid: int) -> float:
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return 0.0


def run(
    argv,
    cwd,
    timeout: float = TIMEOUT,
    interrupt_after: float | None = None,
    interrupt_cpu: float | None = None,
) -> dict:
    """Run ``argv`` in its own process group; with ``interrupt_after`` [s] of wall time, or
    ``interrupt_cpu`` [s] of the command's own CPU time (independent of the machine's load),
    send Ctrl-C (SIGINT to the group) then. Returns rc, timed_out, stdout, stderr,
    after_sigint [s].
    """
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        argv,
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        stdin=subprocess.DEVNULL,
        env=env,
        preexec_fn=_limits,
        start_new_session=True,
    )
    sent = None
    try:
        if interrupt_after is not None:
            try:
                proc.wait(timeout=interrupt_after)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGINT)
                sent = time.monotonic()
        elif interrupt_cpu is not None:
            deadline = time.monotonic() + timeout
            while proc.poll() is None and time.monotonic() < deadline:
                if _cpu_seconds(proc.pid) >= interrupt_cpu:
                    os.killpg(proc.pid, signal.SIGINT)
                    sent = time.monotonic()
                    break
                time.sleep(0.02)
        out, err = proc.communicate(timeout=timeout)
        timed_out = False
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        timed_out = True
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # pool workers left behind
        except (ProcessLookupError, PermissionError):
            pass
    return dict(
        rc=proc.returncode,
        timed_out=timed_out,
        stdout=out.decode(errors="replace"),
        stderr=err.decode(errors="replace"),
        after_sigint=None if sent is None else time.monotonic() - sent,
    )


def pinadapt_command() -> list[str]:
    """The ``pinadapt`` command of this interpreter."""
    exe = shutil.which("pinadapt", path=str(Path(sys.executable).parent))
    if exe:
        return [exe]
    return [sys.executable, "-c", "import sys, pinadapt.cli; sys.exit(pinadapt.cli.main())"]


def names_problem(message: str, hints) -> bool:
    """Whether ``message`` is specific: no generic text, no repeated time, and one of
    ``hints`` (short hints as whole words) when any are given.
    """
    generic = ("does not contain a valid URDF model", "NoneType", "has no attribute", "zero-size")
    if any(g in message for g in generic) or re.search(r"t = \S+ s: t = ", message):
        return False
    if not hints:
        return True
    for hint in hints:
        if len(hint) <= 2:
            if re.search(rf"(?<![A-Za-z_]){re.escape(hint)}(?![A-Za-z_])", message):
                return True
        elif hint.lower() in message.lower():
            return True
    return False


def _process(result) -> str | None:
    if result["timed_out"]:
        return "hang"
    if result["rc"] is not None and result["rc"] < 0:
        return f"crash (signal {-result['rc']})"
    if "Traceback (most recent call last)" in result["stderr"]:
        return "traceback: " + result["stderr"].strip().splitlines()[-1][:200]
    return None


def _lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.strip()]


def judge_cli(result, expect: str, hints=()) -> str:
    """The outcome of a ``pinadapt`` command; ``expect`` "error" or "either"."""
    bad = _process(result)
    if bad:
        return bad
    noise = [line for line in _lines(result["stderr"]) if not line.startswith("pinadapt: warning")]
    if result["rc"] == 2:
        one = len(noise) == 1 and re.match(r"^pinadapt: error: \S", noise[0])
        usage = (
            noise
            and all(line.startswith(("usage:", " ")) for line in noise[:-1])
            and re.match(r"^pinadapt( \w+)?: error: \S", noise[-1])
        )
        if not (one or usage):
            return "stderr-noise: " + " | ".join(noise)[:200]
        return "clean-error" if names_problem(noise[-1], hints) else f"unclear-error: {noise[-1]}"
    if result["rc"] in (0, 1):
        if re.search(r"\b(nan|inf)\b", result["stdout"], re.I):
            return "silent-wrong (non-finite output)"
        if expect == "error":
            return "accepted-invalid"
        if noise:
            return "stderr-noise: " + noise[0][:200]
        if re.search(r"t = \S+ s: t = ", result["stdout"]):
            return "unclear-error (status repeats the time)"
        return "ok-equal"
    return f"exit {result['rc']}: {result['stderr'][-200:]}"


def strict_json(path: Path) -> str | None:
    """None when ``path`` holds strict JSON (no NaN, no infinity), else what is wrong."""

    def refuse(constant):
        raise ValueError(f"non-finite {constant}")

    try:
        json.loads(path.read_text(), parse_constant=refuse)
    except (OSError, ValueError) as err:
        return str(err)
    return None


API_CHILD = r"""
import json, math, sys, warnings
import numpy as np
import pinadapt
from pinadapt.studies.paper import build_paper_case as paper_case

def _bad(x, path="out", found=None):
    found = [] if found is None else found
    if isinstance(x, (bool, str)) or x is None:
        return found
    if isinstance(x, (int, float, np.number)):
        if not math.isfinite(float(x)):
            found.append(path)
    elif isinstance(x, np.ndarray):
        if x.dtype.kind == "f" and not np.isfinite(x).all():
            found.append(path)
    elif isinstance(x, dict):
        for k, v in x.items():
            _bad(v, f"{path}[{k!r}]", found)
    elif isinstance(x, (list, tuple)):
        for i, v in enumerate(x):
            _bad(v, f"{path}[{i}]", found)
    elif isinstance(x, pinadapt.Result):
        for name in ("q", "dq", "error", "tau", "parameter_estimate", "friction_estimate"):
            _bad(getattr(x, name), f"{path}.{name}", found)
        metrics = x.metrics()
        _bad(metrics, f"{path}.metrics()", found)
        json.dumps(metrics, allow_nan=False)
        if re.search(r"t = \S+ s: t = ", x.status):
            found.append("status repeats the time")
    return found

import re
out = None
warnings.simplefilter("ignore", pinadapt.PinadaptWarning)
try:
    exec(compile(CODE, "<case>", "exec"))
except pinadapt.PinadaptError as err:
    print("@@RESULT " + json.dumps({"kind": "error", "message": str(err)})); sys.exit(3)
print("@@RESULT " + json.dumps({"kind": "returned", "nonfinite": _bad(out)}))
"""


def _result(result) -> dict | None:
    for line in result["stdout"].splitlines()[::-1]:
        if line.startswith("@@RESULT "):
            return json.loads(line[9:])
    return None


def run_api(code: str, cwd) -> dict:
    """Run ``code`` (which sets ``out``) in a fresh interpreter; see :data:`API_CHILD`."""
    child = API_CHILD.replace("CODE", repr(textwrap.dedent(code)))
    return run([sys.executable, "-c", child], cwd)


def judge_api(result, expect: str, hints=()) -> str:
    """The outcome of :func:`run_api`; ``expect`` "error" or "either"."""
    bad = _process(result)
    if bad:
        return bad
    res = _result(result)
    if res is None:
        return f"no result: {result['stderr'][-200:]}"
    noise = _lines(result["stderr"])
    if res["kind"] == "error":
        message = res["message"].strip()
        if "\n" in message or not names_problem(message, hints):
            return f"unclear-error: {message[:200]}"
        return "stderr-noise: " + noise[0][:200] if noise else "clean-error"
    if res["nonfinite"]:
        return f"silent-wrong (non-finite: {res['nonfinite'][0]})"
    if expect == "error":
        return "accepted-invalid"
    return "stderr-noise: " + noise[0][:200] if noise else "ok-equal"


# --- an independent reading of a URDF (the loader's documented rules, README) ---------------

#: A number as the loader reads it: ASCII decimal, surrounding spaces allowed (warned).
STRICT = re.compile(r"\s*[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\s*\Z", re.ASCII)
#: Magnitudes the loader refuses (masses, inertias, origins, dynamics; not limits or axes).
LARGEST = 1e9


class Invalid(Exception):
    """The file is not one the loader must accept."""


def _num(raw, where, bounded: bool = True) -> float:
    if raw is None or not STRICT.match(raw):
        raise Invalid(f"{where}: {raw!r}")
    value = float(raw)
    if not math.isfinite(value) or (bounded and abs(value) > LARGEST):
        raise Invalid(f"{where}: {raw!r}")
    return value


def _vec(el, attr, where, bounded: bool = True) -> np.ndarray:
    raw = None if el is None else el.get(attr)
    if raw is None:
        return np.zeros(3)
    tokens = raw.split()
    if len(tokens) != 3:
        raise Invalid(f"{where} {attr}: {raw!r}")
    return np.array([_num(t, f"{where} {attr}", bounded) for t in tokens])


def _rpy(r, p, y) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _origin(parent, where) -> np.ndarray:
    found = parent.findall("origin")
    if len(found) > 1:
        raise Invalid(f"{where}: two <origin>")
    el = found[0] if found else None
    T = np.eye(4)
    T[:3, :3] = _rpy(*_vec(el, "rpy", where))
    T[:3, 3] = _vec(el, "xyz", where)
    return T


def _bodies(links) -> dict:
    bodies = {}
    for name, el in links.items():
        inertials = el.findall("inertial")
        if len(inertials) > 1:
            raise Invalid(f"link {name}: two <inertial>")
        if not inertials:
            continue
        where = f"link {name}"
        T = _origin(inertials[0], where)
        masses, inertias = inertials[0].findall("mass"), inertials[0].findall("inertia")
        if len(masses) != 1 or len(inertias) != 1:
            raise Invalid(f"{where}: <mass>/<inertia>")
        m = _num(masses[0].get("value"), f"{where} mass")
        keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        v = {k: _num(inertias[0].get(k), f"{where} {k}") for k in keys}
        inertia = np.array(
            [
                [v["ixx"], v["ixy"], v["ixz"]],
                [v["ixy"], v["iyy"], v["iyz"]],
                [v["ixz"], v["iyz"], v["izz"]],
            ]
        )
        if m < 0:
            raise Invalid(f"{where}: negative mass")
        bodies[name] = (m, T[:3, 3], T[:3, :3] @ inertia @ T[:3, :3].T)
    return bodies


def _joint(el, links) -> dict:
    name, kind = el.get("name"), el.get("type")
    if not name or kind not in ("revolute", "continuous", "prismatic", "fixed"):
        raise Invalid(f"joint {name}: type {kind}")
    where = f"joint {name}"
    parent = (el.find("parent") if el.find("parent") is not None else {}).get("link")
    child = (el.find("child") if el.find("child") is not None else {}).get("link")
    if parent not in links or child not in links:
        raise Invalid(f"{where}: parent/child")
    axis, limits = np.array([1.0, 0, 0]), {}
    if kind != "fixed":
        axes = el.findall("axis")
        if len(axes) > 1:
            raise Invalid(f"{where}: two <axis>")
        if axes:
            if axes[0].get("xyz") is None:
                raise Invalid(f"{where}: <axis> without xyz")
            raw = _vec(axes[0], "xyz", where, bounded=False)
            if not np.max(np.abs(raw)) > 0:
                raise Invalid(f"{where}: zero axis")
            raw = raw / np.max(np.abs(raw))  # no overflow in the norm of 1e308 1e308 0
            axis = raw / np.linalg.norm(raw)
        found = el.findall("limit")
        if len(found) > 1 or (kind != "continuous" and not found):
            raise Invalid(f"{where}: <limit>")
        if found:
            limit = found[0]
            for key in ("effort", "velocity"):
                if limit.get(key) is not None:
                    limits[key] = _num(limit.get(key), f"{where} {key}", bounded=False)
                    if limits[key] < 0:
                        raise Invalid(f"{where}: negative {key}")
            if kind != "continuous":
                limits["lower"] = _num(limit.get("lower", "0"), f"{where} lower", bounded=False)
                limits["upper"] = _num(limit.get("upper", "0"), f"{where} upper", bounded=False)
                if limits["lower"] > limits["upper"]:
                    raise Invalid(f"{where}: lower > upper")
        dynamics = el.findall("dynamics")
        if len(dynamics) > 1:
            raise Invalid(f"{where}: two <dynamics>")
        if dynamics:
            for key, attr in (("damping", "damping"), ("friction", "friction")):
                limits[key] = _num(dynamics[0].get(attr, "0"), f"{where} {attr}")
                if limits[key] < 0:
                    raise Invalid(f"{where}: negative {attr}")
    return dict(
        name=name,
        kind=kind,
        parent=parent,
        child=child,
        T=_origin(el, where),
        axis=axis,
        limits=limits,
    )


def read_urdf(text: str) -> tuple[dict, dict]:
    """({joint: (type, axis, placement, parent joint, limits)}, {joint: (mass, com, inertia)}
    of the moving bodies (fixed joints merged); raises Invalid for a file the loader must
    refuse.
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError as err:
        raise Invalid(f"XML: {err}") from None
    if root.tag != "robot":
        raise Invalid("root")
    links = {}
    for el in root.findall("link"):
        if not el.get("name") or el.get("name") in links:
            raise Invalid("link name")
        links[el.get("name")] = el
    bodies = _bodies(links)
    joints = [_joint(el, links) for el in root.findall("joint")]
    parent_of = {}
    for joint in joints:
        if joint["child"] in parent_of:
            raise Invalid(f"link {joint['child']}: two parents")
        parent_of[joint["child"]] = joint["name"]
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        raise Invalid("roots")
    owner, stack, moving = {roots[0]: (None, np.eye(4))}, [roots[0]], {}
    while stack:
        link = stack.pop()
        own, T_link = owner[link]
        for joint in (j for j in joints if j["parent"] == link):
            T = T_link @ joint["T"]
            if joint["kind"] == "fixed":
                owner[joint["child"]] = (own, T)
            else:
                owner[joint["child"]] = (joint["name"], np.eye(4))
                moving[joint["name"]] = (joint["kind"], joint["axis"], T, own, joint["limits"])
            stack.append(joint["child"])
    if len(owner) != len(links) or not moving:
        raise Invalid("tree")
    merged: dict = {}
    for link, (own, T) in owner.items():
        if own is None or link not in bodies:
            continue
        m, c, inertia = bodies[link]
        body = (m, T[:3, :3] @ c + T[:3, 3], T[:3, :3] @ inertia @ T[:3, :3].T)
        if own in merged:
            (m1, c1, I1), (m2, c2, I2) = merged[own], body
            mm = m1 + m2
            d = c1 - c2
            body = (
                mm,
                (m1 * c1 + m2 * c2) / mm if mm > 0 else np.zeros(3),
                I1 + I2 + (m1 * m2 / mm if mm > 0 else 0) * (d @ d * np.eye(3) - np.outer(d, d)),
            )
        merged[own] = body
    for own, (_, _, inertia) in merged.items():
        if np.linalg.eigvalsh(inertia)[0] < -1e-9 * max(1.0, np.abs(inertia).max()):
            raise Invalid(f"body of {own}: indefinite inertia")
    return moving, merged


PROBE = r"""
import json, sys, warnings
import numpy as np
import pinadapt
warnings.simplefilter("ignore", pinadapt.URDFWarning)  # documented: the file is accepted
try:
    robot = pinadapt.load_robot(sys.argv[1])
except pinadapt.PinadaptError as err:
    print("@@RESULT " + json.dumps({"kind": "error", "message": str(err)})); sys.exit(3)
m = robot.model
joints = {}
for j in range(1, m.njoints):
    jm, iq, iv = m.joints[j], m.idx_qs[j], m.idx_vs[j]
    jd = jm.createData()
    jm.calc(jd, np.asarray(robot.q0)[iq:iq + m.nqs[j]])
    I = m.inertias[j]
    joints[m.names[j]] = dict(
        S=np.asarray(jd.S).ravel().tolist(),
        T=np.asarray(m.jointPlacements[j].homogeneous).tolist(),
        parent=m.names[m.parents[j]], lower=float(m.lowerPositionLimit[iq]),
        upper=float(m.upperPositionLimit[iq]), effort=float(m.effortLimit[iv]),
        velocity=float(m.velocityLimit[iv]), damping=float(m.damping[iv]),
        friction=float(m.friction[iv]), mass=float(I.mass), com=np.asarray(I.lever).tolist(),
        inertia=np.asarray(I.inertia).tolist())
nv = robot.nv
Y = robot.regressor(robot.q0, np.zeros(nv), np.ones(nv), np.zeros(nv))
finite = bool(np.isfinite(robot.parameters()).all() and np.isfinite(Y).all())
print("@@RESULT " + json.dumps({"kind": "loaded", "joints": joints, "finite": finite}))
"""


def _close(a, b) -> bool:
    return np.allclose(np.asarray(a, float), np.asarray(b, float), rtol=1e-9, atol=1e-12)


def differences(moving: dict, merged: dict, dump: dict) -> list[str]:
    """Where the loaded model (``dump`` of :data:`PROBE`) differs from the reading."""
    if set(moving) != set(dump["joints"]):
        return [f"joints {sorted(dump['joints'])} for {sorted(moving)}"]
    found = []
    for name, (kind, axis, T, parent, limits) in moving.items():
        joint = dump["joints"][name]
        S = np.asarray(joint["S"])
        if S.size != 6 or not _close(S[:3] if kind == "prismatic" else S[3:], axis):
            found.append(f"{name}: axis {joint['S']} for {axis.tolist()}")
        if not _close(joint["T"], T):
            found.append(f"{name}: placement")
        if (None if joint["parent"] == "universe" else joint["parent"]) != parent:
            found.append(f"{name}: parent")
        for key, value in limits.items():
            if not _close(joint[key], value):
                found.append(f"{name}: {key} {joint[key]} for {value}")
        m, c, inertia = merged.get(name, (0.0, np.zeros(3), np.zeros((3, 3))))
        have = _dynamic(joint["mass"], joint["com"], joint["inertia"])
        if not _close(have, _dynamic(m, c, inertia)):
            found.append(f"{name}: body (mass {joint['mass']}, COM {joint['com']}) for ({m}, {c})")
    return found


def _dynamic(mass, com, inertia) -> np.ndarray:
    """(m, m c, I about the joint origin): what the dynamics see (a massless body's COM
    does not count)."""
    c, inertia = np.asarray(com, float), np.asarray(inertia, float)
    with np.errstate(all="ignore"):
        about_origin = inertia + mass * (c @ c * np.eye(3) - np.outer(c, c))
        return np.concatenate(([mass], mass * c, about_origin.ravel()))


def judge_urdf(text: str, cwd: Path, hints=()) -> str:
    """Load ``text`` in a subprocess; its outcome against :func:`read_urdf`."""
    path = cwd / "robot.urdf"
    path.write_text(text, encoding="utf-8")
    result = run([sys.executable, "-c", PROBE, str(path)], cwd)
    bad = _process(result)
    if bad:
        return bad
    res = _result(result)
    if res is None:
        return f"no result: {result['stderr'][-200:]}"
    noise = _lines(result["stderr"])
    if res["kind"] == "error":
        if not names_problem(res["message"], hints):
            return f"unclear-error: {res['message'][:200]}"
        return "stderr-noise: " + noise[0][:200] if noise else "clean-error"
    try:
        moving, merged = read_urdf(text)
    except Invalid as err:
        return f"accepted-invalid ({err})"
    found = differences(moving, merged, res)
    if found:
        return "silent-wrong: " + found[0]
    if not res["finite"]:
        return "silent-wrong: non-finite parameters or regressor"
    return "stderr-noise: " + noise[0][:200] if noise else "ok-equal"
