"""The machinery of the fuzz suite (tests/test_fuzz.py): one case in one fresh subprocess
with a timeout and a memory cap, and the judges of its outcome; a URDF's loaded model is
compared with the independent reading of ``urdf_oracle`` (the fuzz campaign's oracle too).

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
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import urdf_oracle

PROFILE = os.environ.get("PINADAPT_FUZZ_PROFILE", "fast")
TIMEOUT = 30.0 if PROFILE == "fast" else 60.0
MEMORY = 4 * 1024**3
GOOD = ("clean-error", "ok-equal")


def _limits() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    # A background job of a non-interactive shell starts with SIGINT ignored, and Python then
    # installs no KeyboardInterrupt handler: give every command the disposition a terminal gives.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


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
    interrupt_on=None,
    interrupt_signal: int = signal.SIGINT,
) -> dict:
    """Run ``argv`` in its own process group; with ``interrupt_after`` [s] of wall time, or
    ``interrupt_cpu`` [s] of the command's own CPU time, or 0.5 s after the command printed
    ``interrupt_on`` on stderr, or after ``interrupt_on()`` holds (a point it announces, or
    a file it has written: independent of the machine's load),
    send ``interrupt_signal`` (Ctrl-C's SIGINT) to the group then. Returns rc, timed_out,
    stdout, stderr, after_sigint [s].
    """
    if interrupt_on is not None:
        return _run_until_announced(argv, cwd, timeout, interrupt_on, interrupt_signal)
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


def _run_until_announced(argv, cwd, timeout: float, announced, signum: int) -> dict:
    """:func:`run` with the signal sent 0.5 s after ``announced`` appears on stderr (a
    string), or after ``announced()`` is true (a callable: e.g. a file it writes).
    """
    import threading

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
    lines: list[bytes] = []
    seen = threading.Event()

    def read() -> None:
        for line in proc.stderr:
            lines.append(line)
            if not callable(announced) and announced.encode() in line:
                seen.set()

    def watch() -> None:  # a file the command writes, instead of a line it prints
        while proc.poll() is None and not seen.is_set():
            if announced():
                seen.set()
            time.sleep(0.05)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    if callable(announced):
        threading.Thread(target=watch, daemon=True).start()
    sent = None
    deadline = time.monotonic() + timeout
    try:
        if seen.wait(timeout):
            time.sleep(0.5)
            if proc.poll() is None:
                os.killpg(proc.pid, signum)
                sent = time.monotonic()
        out = proc.stdout.read() if proc.stdout else b""
        proc.wait(timeout=max(1.0, deadline - time.monotonic()))
        timed_out = False
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        out, timed_out = b"", True
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
    reader.join(timeout=5)
    return dict(
        rc=proc.returncode,
        timed_out=timed_out,
        stdout=out.decode(errors="replace"),
        stderr=b"".join(lines).decode(errors="replace"),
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
from math import inf, nan  # so that the repr of any float is code: inf, nan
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


# --- an independent reading of a URDF (the loader's documented rules, docs/guide/urdf.md) ----

#: A number as the loader reads it: ASCII decimal, surrounding spaces allowed (warned).
STRICT = re.compile(r"\s*[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\s*\Z", re.ASCII)
#: Magnitudes the loader refuses (masses, inertias, origins, dynamics; not limits or axes).
LARGEST = 1e9


def judge_urdf(text: str, cwd: Path, hints=()) -> str:
    """Load ``text`` in a subprocess; its outcome against the oracle's reading
    (:mod:`urdf_oracle`, shared with the fuzz campaign).
    """
    path = cwd / "robot.urdf"
    path.write_text(text, encoding="utf-8")
    result = run([sys.executable, "-c", urdf_oracle.PROBE, str(path)], cwd)
    bad = _process(result)
    if bad:
        return bad
    res = _result(result)
    if res is None:
        return f"no result: {result['stderr'][-200:]}"
    noise = _lines(result["stderr"])
    if res["kind"] == "pinadapt-error":
        if not names_problem(res["message"], hints):
            return f"unclear-error: {res['message'][:200]}"
        return "stderr-noise: " + noise[0][:200] if noise else "clean-error"
    if res["late_error"]:
        return f"unclear-error (loads, then refuses): {res['late_error'][:200]}"
    reading = urdf_oracle.read(text)
    found = [] if reading.meaning is None else urdf_oracle.compare(reading.meaning, res)
    if found:
        return "silent-wrong: " + found[0]
    if not all(res["finite"].values()) or (reading.meaning and reading.meaning.nonfinite):
        return "silent-wrong: non-finite parameters, regressor or mass matrix"
    if not reading.valid:
        return f"accepted-invalid ({(reading.problems + reading.scope)[0]})"
    return "stderr-noise: " + noise[0][:200] if noise else "ok-equal"
