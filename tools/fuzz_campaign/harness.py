#!/usr/bin/env python3
"""The fuzz campaign of issue 10: one case = one fresh subprocess with a timeout and a memory cap.

    make fuzz-campaign                            # the whole campaign, one case at a time
    python tools/fuzz_campaign/harness.py --profile fast          # a ~1 minute subset
    python tools/fuzz_campaign/harness.py --family urdf-value     # one family only
    python tools/fuzz_campaign/harness.py --case <ID> -v          # one case, everything shown
    python tools/fuzz_campaign/harness.py --report FILE.jsonl     # the tables again

This is a census, not a test: it counts every case per outcome and per failure class of the
issue (results and the report in .cache/fuzz_campaign/). The pass/fail suite that keeps the
classes fixed is tests/test_fuzz.py (fast profile in ``make test``, ``make fuzz``), with its
own compact judges (tests/fuzzing.py); this campaign keeps the issue's fixed case list and
its finer classes. Both judge a loaded URDF with one oracle, tests/urdf_oracle.py, which
also tells a wrong model from a refusable file.

The pinadapt under test is the one importable by --python (default: this interpreter).
Outcome classes (one per case, first that applies in this order):

    crash            killed by a signal (SIGSEGV, SIGABRT, ...)
    hang             did not finish within the timeout (or ignored SIGINT)
    traceback        a Python traceback / non-pinadapt exception reached the user
    silent-wrong     ran, but the model differs from the file's meaning, or non-finite numbers
                     in parameters/regressor/metrics/outputs, invalid JSON, results lost
    accepted-invalid an invalid value (strictly invalid file, bad option) was accepted silently
    refused-valid    a valid input that must work (listed robot, default run) was refused
    unclear-error    a clean exit/one-line PinadaptError whose message does not name the problem
                     (no hint word, generic text, repeated time, several lines)
    stderr-noise     anything on stderr besides the one error line (Pinocchio's Error: lines,
                     RuntimeWarnings, ...)
    clean-error      exit 2 + one line ``pinadapt: error: ...`` naming the problem (argparse's
                     usage + error also counts), a one-line PinadaptError from the API, or a run
                     that stopped early and said so in one well-formed status line
    ok-equal         ran; for a URDF the Pinocchio model equals the independent reading of the
                     XML (tests/urdf_oracle.py), for API/CLI cases every output is finite and well formed
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
DEFAULT_PYTHON = sys.executable
RESULTS = REPO / ".cache" / "fuzz_campaign"
sys.path.insert(0, str(REPO / "tests"))  # the URDF oracle, shared with the fuzz suite
from urdf_oracle import PROBE, compare, read  # noqa: E402

MEMORY_LIMIT = 4 * 1024**3
FILE_LIMIT = 2 * 1024**3
OUTCOMES = (
    "crash",
    "hang",
    "traceback",
    "silent-wrong",
    "accepted-invalid",
    "refused-valid",
    "unclear-error",
    "stderr-noise",
    "clean-error",
    "ok-equal",
)
FAILURE_CLASSES = {
    1: "checked model is not the built model",
    2: "crash / resource blow-up (segfault, memory, size)",
    3: "hang (unbounded sub-steps, long loops)",
    4: "raw traceback reaches the user",
    5: "invalid value silently accepted",
    6: "non-finite numbers without an error",
    7: "interrupt (Ctrl-C) handling",
    8: "message does not name the problem",
}
#: Text that never names the problem, whatever else the message says.
GENERIC_MESSAGES = (
    "does not contain a valid URDF model",
    "'NoneType'",
    "has no attribute",
    "unsupported operand",
    "not subscriptable",
    "object is not",
    "list index out of range",
    "ufunc",
    "zero-size array",
    "could not broadcast",
)
REPEATED_TIME = re.compile(r"t = [0-9.eE+-]+ s: t = [0-9.eE+-]+ s:")
ONE_LINE_ERROR = re.compile(r"^pinadapt: error: \S.*$")
ARGPARSE_ERROR = re.compile(r"^pinadapt( [a-z]+)?: error: \S.*$")


@dataclass
class Case:
    id: str
    kind: str  # urdf | api | cli | sigint
    family: str
    title: str
    expect: str = "either"  # ok | error | either
    hints: list = field(default_factory=list)  # words a good error message contains (any)
    urdf: str | None = None  # urdf: the XML text (made lazily by `make` when large)
    make: object = None  # callable (tmpdir) -> path of the URDF, for big files
    code: str | None = None  # api: python code that sets `out`
    args: list = field(default_factory=list)  # cli / sigint: arguments of `pinadapt`
    setup: object = None  # callable(tmpdir) run before a cli case (make files)
    check: object = None  # callable(tmpdir, record) -> list of flags (outputs on disk)
    trigger: dict = field(default_factory=dict)  # sigint: {"after": s} or {"stdout": text}
    timeout: float = 60.0
    exclusive: bool = False  # runs alone (uses 2 worker processes itself)
    size: int = 0  # input size for "smallest reproducer"
    reproducer: str = ""  # one line a person can paste


# --- the child programs ---------------------------------------------------------------------


API_PRELUDE = r"""
import json, math, sys
import numpy as np
import pinadapt

def two_link():
    return pinadapt.load_robot("two_link")

def paper_case(law="exponential", **kw):
    from pinadapt.studies.paper import build_paper_case as pc
    return pc(law, **kw)

def _nonfinite(x, path="out", found=None, depth=0):
    found = [] if found is None else found
    if depth > 6 or len(found) > 5:
        return found
    if isinstance(x, bool) or x is None or isinstance(x, str):
        return found
    if isinstance(x, (int, float, np.number)):
        if not math.isfinite(float(x)):
            found.append(f"{path}={x}")
        return found
    if isinstance(x, np.ndarray):
        if x.dtype.kind in "fc" and not np.isfinite(x).all():
            found.append(f"{path} ({int((~np.isfinite(x)).sum())} non-finite of {x.size})")
        return found
    if isinstance(x, dict):
        for k, v in x.items():
            _nonfinite(v, f"{path}[{k!r}]", found, depth + 1)
        return found
    if isinstance(x, (list, tuple)):
        for i, v in enumerate(x[:1000]):
            _nonfinite(v, f"{path}[{i}]", found, depth + 1)
        return found
    if type(x).__name__ == "Result":
        for name in ("t", "q", "dq", "error", "tau", "tau_applied", "parameter_estimate", "friction_estimate"):
            _nonfinite(getattr(x, name), f"{path}.{name}", found, depth + 1)
        _nonfinite(x.metrics(), f"{path}.metrics()", found, depth + 1)
        return found
    for name in ("parameter_estimate", "friction_estimate", "estimate"):
        if hasattr(x, name):
            try:
                _nonfinite(np.asarray(getattr(x, name), dtype=float), f"{path}.{name}", found, depth + 1)
            except Exception:
                pass
    return found

def _describe(x):
    if type(x).__name__ == "Result":
        return {"status": x.status, "completed": x.completed, "samples": int(len(x.t))}
    return repr(x)[:300]

out = None
try:
    exec(compile(CASE_CODE, "<case>", "exec"))
except pinadapt.PinadaptError as err:
    print("@@RESULT " + json.dumps({"kind": "pinadapt-error", "type": type(err).__name__, "message": str(err)}))
    sys.exit(3)
print("@@RESULT " + json.dumps({"kind": "returned", "nonfinite": _nonfinite(out), "value": _describe(out)}, default=str))
"""


def _limits():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    # A background job of a non-interactive shell starts with SIGINT ignored, and Python then
    # installs no KeyboardInterrupt handler: give every case the disposition a terminal gives.
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    resource.setrlimit(resource.RLIMIT_FSIZE, (FILE_LIMIT, FILE_LIMIT))


def _env() -> dict:
    env = dict(os.environ)
    env.update(MPLBACKEND="Agg", PYTHONUNBUFFERED="1", COLUMNS="100")
    env.pop("PYTHONPATH", None)
    return env


def _read(path: Path, limit: int = 40000) -> str:
    try:
        data = path.read_bytes()
    except OSError:
        return ""
    if len(data) > limit:
        data = (
            data[: limit // 2]
            + b"\n[... %d bytes cut ...]\n" % (len(data) - limit)
            + data[-limit // 2 :]
        )
    return data.decode("utf-8", "replace")


def _cpu_seconds(pid: int) -> float:
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return 0.0


def spawn(argv, cwd: Path, timeout: float, sigint: dict | None = None) -> dict:
    """Run argv in its own session with the limits; returns rc, signal, times, output."""
    out_path, err_path = cwd / ".stdout", cwd / ".stderr"
    with open(out_path, "wb") as out, open(err_path, "wb") as err:
        start = time.monotonic()
        proc = subprocess.Popen(
            argv,
            cwd=cwd,
            stdout=out,
            stderr=err,
            stdin=subprocess.DEVNULL,
            env=_env(),
            preexec_fn=_limits,
            start_new_session=True,
        )
        timed_out, sent_at = False, None
        try:
            if sigint:
                deadline = start + sigint.get("max_wait", timeout)
                while proc.poll() is None and time.monotonic() < deadline:
                    ready = False
                    if "stdout" in sigint:
                        ready = sigint["stdout"] in _read(out_path, 10**7)
                    elif "stderr" in sigint:
                        ready = sigint["stderr"] in _read(err_path, 10**7)
                    elif "cpu" in sigint:  # CPU seconds of the leader: independent of the load
                        ready = _cpu_seconds(proc.pid) >= sigint["cpu"]
                    elif time.monotonic() - start >= sigint["after"]:
                        ready = True
                    if ready:
                        time.sleep(sigint.get("delay", 0.0))
                        break
                    time.sleep(0.05)
                if proc.poll() is None:
                    sent_at = time.monotonic()
                    os.killpg(proc.pid, signal.SIGINT)  # like Ctrl-C: the whole foreground group
                    proc.wait(timeout=sigint.get("grace", 30))
                else:
                    proc.wait()
            else:
                proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            timed_out = True
        finally:
            if proc.poll() is None or timed_out:
                try:
                    os.killpg(proc.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                proc.wait()
            else:
                try:  # leftovers of the group (pool workers) after the leader exited
                    os.killpg(proc.pid, signal.SIGKILL)
                except (ProcessLookupError, PermissionError):
                    pass
        end = time.monotonic()
    rc = proc.returncode
    result_line = None
    try:
        with open(out_path, "rb") as f:
            for raw in f:
                if raw.startswith(b"@@RESULT "):
                    result_line = raw.decode("utf-8", "replace").rstrip("\n")
    except OSError:
        pass
    return dict(
        result_line=result_line,
        rc=rc if not timed_out else None,
        signal=-rc if (rc is not None and rc < 0 and not timed_out) else None,
        timed_out=timed_out,
        wall=round(end - start, 3),
        after_sigint=None if sent_at is None else round(end - sent_at, 3),
        stdout=_read(out_path),
        stderr=_read(err_path),
    )


# --- classification --------------------------------------------------------------------------


def _result_line(stdout):
    if isinstance(stdout, dict):  # a run: its full result line
        stdout = stdout.get("result_line") or ""
    for line in stdout.splitlines()[::-1]:
        if line.startswith("@@RESULT "):
            try:
                return json.loads(line[len("@@RESULT ") :])
            except ValueError:
                return None
    return None


def _stderr_lines(stderr: str) -> list[str]:
    """stderr without pinadapt's documented warnings (and their source lines) and progress bars."""
    lines, skip = [], False
    for line in stderr.splitlines():
        if skip and line.startswith("  "):
            skip = False
            continue
        skip = False
        if re.search(
            r"\b(PinadaptWarning|URDFWarning|PhysicalConsistencyWarning|MarginWarning|SimulationWarning|CompiledUnavailableWarning): ",
            line,
        ) or line.startswith("pinadapt: warning:"):
            skip = True  # a documented pinadapt warning (and its source line): not noise
            continue
        if re.search(r"\d+/\d+ \[[0-9:<?]+.*(run/s|s/run|it/s)", line):  # a tqdm progress bar
            continue
        if line.strip():
            lines.append(line)
    return lines


def _message_flags(message: str, case: Case) -> list[str]:
    flags = []
    if "\n" in message.strip():
        flags.append("message-several-lines")
    for text in GENERIC_MESSAGES:
        if text in message:
            flags.append(f"generic-message:{text}")
    if REPEATED_TIME.search(message):
        flags.append("repeated-time")

    def named(h: str) -> bool:
        if len(h) <= 2:
            return re.search(rf"(?<![A-Za-z_]){re.escape(h)}(?![A-Za-z_])", message) is not None
        return h.lower() in message.lower()

    if case.hints and not any(named(h) for h in case.hints):
        flags.append("message-names-none-of:" + "|".join(case.hints))
    return flags


def _traceback_signature(stderr: str) -> str:
    lines = [l for l in stderr.splitlines() if l.strip()]
    last = next(
        (l for l in lines[::-1] if re.match(r"^[\w.]+(Error|Exception|Interrupt|Exit)\b", l)),
        lines[-1] if lines else "",
    )
    frames = re.findall(r'File "([^"]+)", line \d+, in (\S+)', stderr)
    where = ""
    for f, fn in frames[::-1]:
        if "pinadapt" in f or "site-packages" in f:
            where = f"{Path(f).name}:{fn}"
            break
    return f"{last[:160]} @ {where}"


def classify(case: Case, run: dict, extra_flags: list[str]) -> tuple[str, list[str], str]:
    """(outcome, flags, signature) of one finished case."""
    flags = list(extra_flags)
    stderr = run["stderr"]
    noise = _stderr_lines(stderr)
    if any(re.match(r"^Error:\s", l) for l in noise):
        flags.append("pinocchio-error-lines")
    if "RuntimeWarning" in stderr:
        flags.append("runtime-warning")
    if "MemoryError" in stderr or "bad_alloc" in stderr or "Unable to allocate" in stderr:
        flags.append("memory")
    if case.kind == "sigint" and run.get("after_sigint") is None and not run["timed_out"]:
        return "harness-error", flags + ["sigint-not-sent"], "finished before the Ctrl-C was sent"
    if run["signal"] and not (case.kind == "sigint" and run["signal"] == signal.SIGINT):
        return (
            "crash",
            flags + [f"signal:{signal.Signals(run['signal']).name}"],
            f"signal {signal.Signals(run['signal']).name}",
        )
    if case.kind == "sigint" and run["timed_out"] and run.get("after_sigint") is not None:
        return (
            "hang",
            flags + ["ignored-sigint"],
            f"still running {case.trigger.get('grace', 30)} s after Ctrl-C",
        )
    if run["timed_out"]:
        return "hang", flags, f"timeout {case.timeout:g}s"
    if (
        case.kind == "sigint"
        and run.get("after_sigint") is not None
        and run["after_sigint"] > case.trigger.get("grace", 30) - 0.5
    ):
        return "hang", flags + ["ignored-sigint"], "did not stop after SIGINT"
    if "Traceback (most recent call last)" in stderr or (
        re.search(r"^[A-Za-z_][\w.]*(Error|Exception): ", stderr, re.M)
        and not any(ARGPARSE_ERROR.match(l) for l in noise)
    ):
        return "traceback", flags, _traceback_signature(stderr)

    rc = run["rc"]
    if case.kind in ("urdf", "api"):
        res = _result_line(run)
        if res is None:
            return (
                "traceback",
                flags + ["no-result-line"],
                f"rc={rc}, no result ({stderr[-120:]!r})",
            )
        if res["kind"] == "pinadapt-error":
            flags += _message_flags(res["message"], case)
            sig = f"{res['type']}: {_normalise(res['message'])}"
            if case.expect == "ok":
                return "refused-valid", flags, sig
            if any(f.startswith(("generic-message", "repeated-time", "message-")) for f in flags):
                return "unclear-error", flags, sig
            if noise:
                return "stderr-noise", flags, sig + " + stderr: " + noise[0][:100]
            return "clean-error", flags, sig
        if case.kind == "urdf":
            return _classify_loaded_urdf(case, res, flags, noise)
        bad = res.get("nonfinite") or []
        value = res.get("value")
        status = value.get("status", "") if isinstance(value, dict) else ""
        if bad:
            return "silent-wrong", flags + ["nonfinite"], "non-finite: " + _normalise(bad[0])
        if status and REPEATED_TIME.search(status):
            return "unclear-error", flags + ["repeated-time"], "status repeats the time"
        if case.expect == "error":
            return "accepted-invalid", flags, f"accepted: {_normalise(str(value))[:100]}"
        if noise:
            return "stderr-noise", flags, noise[0][:120]
        if status and not value.get("completed", True):
            return "clean-error", flags + ["stopped-early"], _normalise(status)
        return "ok-equal", flags, ""

    # cli and sigint
    if case.kind == "sigint":
        return _classify_sigint(case, run, flags, noise)
    status_lines = [l for l in run["stdout"].splitlines() if "stopped at" in l]
    if any(REPEATED_TIME.search(l) for l in status_lines) or any(
        f == "repeated-time" for f in flags
    ):
        flags.append("repeated-time")
    if rc == 2 and noise:
        last = noise[-1]
        argparse_style = all(
            l.startswith(("usage:", " ")) for l in noise[:-1]
        ) and ARGPARSE_ERROR.match(last)
        if len(noise) == 1 and ONE_LINE_ERROR.match(last) or argparse_style:
            flags += _message_flags(last, case) + (["argparse"] if len(noise) > 1 else [])
            if run["stdout"].strip() and "argparse" not in flags:
                flags.append("error-after-output")
            sig = _normalise(last)
            if case.expect == "ok":
                return "refused-valid", flags, sig
            if any(f.startswith(("generic-message", "repeated-time", "message-")) for f in flags):
                return "unclear-error", flags, sig
            return "clean-error", flags, sig
        return "stderr-noise", flags, noise[0][:120]
    if rc in (0, 1) and any(f.startswith("listed-but-refused") for f in flags):
        return (
            "refused-valid",
            flags,
            "listed but refused: "
            + ", ".join(f.split(":", 1)[1] for f in flags if f.startswith("listed-but-refused")),
        )
    if rc in (0, 1):
        if any(
            f.startswith(("nonfinite", "invalid-json", "missing-output")) for f in flags
        ) or re.search(r"\b(nan|inf)\b", run["stdout"], re.I):
            if re.search(r"\b(nan|inf)\b", run["stdout"], re.I):
                flags.append("nonfinite-stdout")
            return (
                "silent-wrong",
                flags,
                "non-finite or bad output: "
                + ",".join(f for f in flags if f.startswith(("nonfinite", "invalid", "missing")))[
                    :120
                ],
            )
        if case.expect == "error":
            return "accepted-invalid", flags, f"exit {rc}"
        if "repeated-time" in flags:
            return "unclear-error", flags, "status repeats the time"
        if noise:
            return "stderr-noise", flags, noise[0][:120]
        if rc == 1:
            return (
                ("refused-valid" if case.expect == "ok" else "clean-error"),
                flags + ["stopped-early"],
                "run stopped early: " + (_normalise(status_lines[0]) if status_lines else "exit 1"),
            )
        return "ok-equal", flags, ""
    return "stderr-noise", flags, f"exit {rc}: " + (noise[0][:100] if noise else "")


def _classify_loaded_urdf(case: Case, res: dict, flags: list, noise: list):
    reading = read(case.urdf) if case.urdf is not None else case._reading  # type: ignore[attr-defined]
    finite = res.get("finite", {})
    if res.get("late_error"):
        flags.append("error-after-load:" + res["late_error"][:80])
    if reading.meaning is not None:
        diffs = compare(reading.meaning, res)
        if diffs:
            return (
                "silent-wrong",
                flags + ["model-differs"] + diffs[:3],
                "model differs: " + _normalise(diffs[0]),
            )
    if finite and not all(finite.values()):
        return (
            "silent-wrong",
            flags + ["nonfinite"],
            "non-finite " + ",".join(k for k, v in finite.items() if not v),
        )
    if reading.meaning is not None and reading.meaning.nonfinite:
        return "silent-wrong", flags + ["nonfinite"], "loaded a model whose numbers overflow"
    if reading.problems or reading.scope:
        first = (reading.problems + reading.scope)[0]
        return "accepted-invalid", flags + ["strictly-invalid"], "accepted: " + _normalise(first)
    if res.get("late_error"):
        return "unclear-error", flags, "loads, then refuses: " + _normalise(res["late_error"])
    if noise:
        return "stderr-noise", flags, noise[0][:120]
    return "ok-equal", flags, ""


def _classify_sigint(case: Case, run: dict, flags: list, noise: list):
    rc = run["rc"]
    if rc == 0:
        return "silent-wrong", flags + ["exit-0-after-sigint"], "exit 0 after Ctrl-C"
    if any(f.startswith("lost:") or f.startswith("kept-running") for f in flags):
        return (
            "silent-wrong",
            flags,
            ",".join(f for f in flags if f.startswith(("lost:", "kept-running"))),
        )
    if len(noise) > 1:
        return "stderr-noise", flags, noise[0][:120]
    if "repeated-time" in flags or REPEATED_TIME.search(run["stdout"]):
        return "unclear-error", flags + ["repeated-time"], "status repeats the time"
    return "clean-error", flags, f"exit {rc}"


def _normalise(text: str) -> str:
    """A message with paths, numbers and names blurred, for grouping distinct failures."""
    text = re.sub(r"/[\w./\-@]+", "<path>", str(text))
    text = re.sub(r"'[^']{0,60}'", "'<x>'", text)
    text = re.sub(r"[-+]?\d+(\.\d+)?([eE][-+]?\d+)?", "<n>", text)
    return text[:200]


def failure_classes(case: Case, outcome: str, flags: list[str], signature: str) -> list[int]:
    """Which of the issue's failure classes 1-8 a case shows (several may apply)."""
    classes = set()
    fam = case.family
    if outcome == "harness-error":
        return []
    if case.kind == "sigint":
        return ([7] if outcome not in ("clean-error", "ok-equal", "unclear-error") else []) + (
            [8] if "repeated-time" in flags else []
        )
    if outcome == "crash":
        classes.add(2)
    if "memory" in flags or (
        outcome == "hang" and fam.startswith(("urdf-big", "api-size", "cli-size"))
    ):
        classes.add(2)
    elif outcome == "hang":
        classes.add(3)
    if outcome == "traceback":
        classes.add(6 if "zero-size" in signature else 4)
    loaded = outcome in ("silent-wrong", "accepted-invalid", "stderr-noise", "ok-equal")
    if "model-differs" in flags or (
        case.kind == "urdf" and "pinocchio-error-lines" in flags and loaded
    ):
        classes.add(1)
    if outcome == "accepted-invalid":
        classes.add(5)
    if (
        any(f.startswith("nonfinite") for f in flags)
        or "invalid-json" in flags
        or "runtime-warning" in flags
    ):
        classes.add(6)
    if outcome in ("unclear-error", "refused-valid") or "repeated-time" in flags:
        classes.add(8)
    if outcome == "stderr-noise" and case.kind == "urdf" and not classes:
        classes.add(6 if "runtime-warning" in flags else 1)
    if outcome == "silent-wrong" and not classes:
        classes.add(6 if case.kind != "urdf" else 1)
    if outcome == "stderr-noise" and not classes:
        classes.add(4)
    return sorted(classes)


# --- running a case ---------------------------------------------------------------------------


def run_case(case: Case, python: str, workdir: Path, keep: bool = False) -> dict:
    # a neutral name: a message that prints the path must not "name the problem" by accident
    tmp = Path(tempfile.mkdtemp(prefix="c", dir=workdir))
    pinadapt_cmd = str(Path(python).parent / "pinadapt")
    extra: list[str] = []
    try:
        if case.kind == "urdf":
            if case.make is not None:
                path = case.make(tmp)
                case._reading = read(Path(path).read_bytes())  # type: ignore[attr-defined]
                if case.size == 0:
                    case.size = Path(path).stat().st_size
            else:
                path = tmp / "m.urdf"
                path.write_text(case.urdf, encoding="utf-8")
                case.size = case.size or len(case.urdf)
            if case.args:  # a CLI run on the mutant
                argv = [pinadapt_cmd] + [a.replace("{urdf}", str(path)) for a in case.args]
                run = spawn(argv, tmp, case.timeout)
                cli_case = Case(**{**asdict_shallow(case), "kind": "cli"})
                if case.check:
                    extra += case.check(tmp, run)
                extra += check_outputs(tmp)
                outcome, flags, sig = classify(cli_case, run, extra)
            else:
                run = spawn([python, "-c", PROBE, str(path)], tmp, case.timeout)
                outcome, flags, sig = classify(case, run, extra)
        elif case.kind == "api":
            code = API_PRELUDE.replace("CASE_CODE", repr(case.code))
            run = spawn([python, "-c", code], tmp, case.timeout)
            outcome, flags, sig = classify(case, run, extra)
        elif case.kind in ("cli", "sigint"):
            if case.setup:
                case.setup(tmp)
            argv = [pinadapt_cmd] + [a.replace("{tmp}", str(tmp)) for a in case.args]
            run = spawn(
                argv, tmp, case.timeout, sigint=case.trigger if case.kind == "sigint" else None
            )
            if case.check:
                extra += case.check(tmp, run)
            extra += check_outputs(tmp)
            outcome, flags, sig = classify(case, run, extra)
        else:
            raise ValueError(case.kind)
    finally:
        if not keep:
            shutil.rmtree(tmp, ignore_errors=True)
    classes = failure_classes(case, outcome, flags, sig)
    return dict(
        id=case.id,
        kind=case.kind,
        family=case.family,
        title=case.title,
        expect=case.expect,
        outcome=outcome,
        classes=classes,
        flags=flags,
        signature=sig,
        rc=run["rc"],
        signal=run["signal"],
        wall=run["wall"],
        after_sigint=run.get("after_sigint"),
        size=case.size,
        reproducer=case.reproducer,
        result=_result_line(run) if case.kind in ("urdf", "api") and not case.args else None,
        stdout=run["stdout"][-3000:],
        stderr=run["stderr"][-3000:],
    )


def asdict_shallow(case: Case) -> dict:
    return {k: getattr(case, k) for k in Case.__dataclass_fields__}


def check_outputs(tmp: Path) -> list[str]:
    """Flags for files the run left: metrics.json must be strict JSON with finite numbers,
    .npz arrays finite, sweep.csv without nan/inf.
    """
    flags = []
    for path in tmp.rglob("metrics.json"):
        text = path.read_text(errors="replace")
        try:
            json.loads(text, parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))
        except ValueError as err:
            flags.append(f"invalid-json:{str(err)[:40]}")
            continue
        if REPEATED_TIME.search(text):
            flags.append("repeated-time")
    for path in tmp.rglob("*.npz"):
        try:
            import numpy as np

            with np.load(path, allow_pickle=False) as data:
                for name in data.files:
                    a = data[name]
                    if a.dtype.kind == "f" and not np.isfinite(a).all():
                        flags.append(f"nonfinite-npz:{name}")
                        break
        except Exception as err:  # noqa: BLE001
            flags.append(f"unreadable-npz:{type(err).__name__}")
    for path in tmp.rglob("sweep.csv"):
        text = path.read_text(errors="replace")
        if re.search(r"(^|,)(nan|inf|-inf)(,|$)", text, re.M | re.I):
            flags.append("nonfinite-csv")
    return flags


# --- campaign --------------------------------------------------------------------------------


def campaign(
    cases: list[Case], python: str, jobs: int, out: Path, keep: bool, verbose: bool
) -> list[dict]:
    workdir = RESULTS / "work"
    workdir.mkdir(parents=True, exist_ok=True)
    results: list[dict] = []
    lock = threading.Lock()
    start = time.monotonic()
    out.parent.mkdir(parents=True, exist_ok=True)
    sink = open(out, "w")

    def one(case: Case):
        try:
            record = run_case(case, python, workdir, keep)
        except Exception as err:  # a harness bug: say so, do not count it as pinadapt's
            record = dict(
                id=case.id,
                kind=case.kind,
                family=case.family,
                title=case.title,
                expect=case.expect,
                outcome="harness-error",
                classes=[],
                flags=[],
                signature=f"{type(err).__name__}: {err}",
                rc=None,
                signal=None,
                wall=0,
                size=case.size,
                reproducer=case.reproducer,
                stdout="",
                stderr="",
            )
        with lock:
            results.append(record)
            sink.write(json.dumps(record) + "\n")
            sink.flush()
            n = len(results)
            if verbose or n % 25 == 0 or record["outcome"] not in ("clean-error", "ok-equal"):
                print(
                    f"[{n}/{len(cases)} {time.monotonic() - start:6.0f}s] {record['outcome']:16s} {case.id}: {record['signature'][:90]}",
                    flush=True,
                )
        return record

    shared = [c for c in cases if not c.exclusive]
    alone = [c for c in cases if c.exclusive]
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        list(pool.map(one, shared))
    for case in alone:
        one(case)
    sink.close()
    return results


def report(results: list[dict]) -> str:
    from collections import Counter, defaultdict
    from types import SimpleNamespace

    for r in results:  # the rules of failure_classes as they are now
        r["classes"] = failure_classes(
            SimpleNamespace(kind=r["kind"], family=r["family"]),
            r["outcome"],
            r["flags"],
            r["signature"],
        )
    lines = []
    total = len(results)
    by_outcome = Counter(r["outcome"] for r in results)
    lines.append(f"{total} cases\n")
    lines.append("| outcome | cases |\n|---|---|")
    for o in OUTCOMES + ("harness-error",):
        if by_outcome.get(o):
            lines.append(f"| {o} | {by_outcome[o]} |")
    kinds = sorted({r["kind"] for r in results})
    lines.append("\n| outcome | " + " | ".join(kinds) + " |\n|---|" + "---|" * len(kinds))
    for o in OUTCOMES:
        if by_outcome.get(o):
            lines.append(
                f"| {o} | "
                + " | ".join(
                    str(sum(1 for r in results if r["outcome"] == o and r["kind"] == k))
                    for k in kinds
                )
                + " |"
            )
    lines.append("\n| failure class | cases | distinct signatures |\n|---|---|---|")
    groups = defaultdict(list)
    for r in results:
        for c in r["classes"]:
            groups[c].append(r)
    for c, name in FAILURE_CLASSES.items():
        rs = groups.get(c, [])
        lines.append(
            f"| {c}. {name} | {len(rs)} | {len({(r['family'], r['outcome'], r['signature']) for r in rs})} |"
        )
    lines.append("\n## Distinct failures (smallest case of each signature)\n")
    distinct = defaultdict(list)
    for r in results:
        if r["outcome"] in ("clean-error", "ok-equal", "harness-error"):
            continue
        distinct[(r["outcome"], r["signature"])].append(r)
    for (outcome, sig), rs in sorted(
        distinct.items(), key=lambda kv: (OUTCOMES.index(kv[0][0]), -len(kv[1]))
    ):
        best = min(rs, key=lambda r: (r["size"] or 10**9, len(r["id"])))
        lines.append(
            f"- **{outcome}** x{len(rs)} classes {sorted({c for r in rs for c in r['classes']})} `{sig[:150]}`\n  - {best['id']}: {best['title']}"
            + (f"\n  - `{best['reproducer']}`" if best["reproducer"] else "")
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--profile", choices=["fast", "long"], default="fast")
    parser.add_argument(
        "--python", default=DEFAULT_PYTHON, help="interpreter whose pinadapt is tested"
    )
    parser.add_argument("--jobs", type=int, default=2, help="cases in parallel (default 2)")
    parser.add_argument("--family", action="append", help="only these families (prefix match)")
    parser.add_argument("--case", action="append", help="only these case ids")
    parser.add_argument("--out", type=Path, help="results JSONL (default results-<profile>.jsonl)")
    parser.add_argument("--report", type=Path, help="print the report of a results file and exit")
    parser.add_argument("--keep", action="store_true", help="keep each case's work folder")
    parser.add_argument(
        "--ids-from", type=Path, help="only the case ids listed in this file (one a line)"
    )
    parser.add_argument(
        "--merge-into",
        type=Path,
        help="after the run, replace these cases' records in this results file and rewrite its report",
    )
    parser.add_argument("--list", action="store_true", help="list the cases and exit")
    parser.add_argument("-v", "--verbose", action="store_true")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(HERE))
    if args.report:
        results = [json.loads(l) for l in args.report.read_text().splitlines() if l.strip()]
        print(report(results))
        return 0
    from cases import all_cases

    cases = all_cases(args.profile, args.python)
    if args.family:
        cases = [c for c in cases if any(c.family.startswith(f) for f in args.family)]
    if args.case:
        cases = [c for c in cases if c.id in args.case]
    if args.ids_from:
        wanted = set(args.ids_from.read_text().split())
        cases = [c for c in cases if c.id in wanted]
    if args.list:
        for c in cases:
            print(f"{c.id:50s} {c.kind:6s} {c.family:22s} {c.expect:6s} {c.title}")
        print(len(cases), "cases")
        return 0
    subset = args.case or args.family or args.ids_from
    RESULTS.mkdir(parents=True, exist_ok=True)
    out = args.out or RESULTS / (
        f"results-{args.profile}.jsonl" if not subset else "results-subset.jsonl"
    )
    t0 = time.monotonic()
    results = campaign(cases, args.python, args.jobs, out, args.keep, args.verbose)
    if args.merge_into:
        new = {r["id"]: r for r in results}
        old = [json.loads(l) for l in args.merge_into.read_text().splitlines() if l.strip()]
        merged = [new.pop(r["id"], r) for r in old] + list(new.values())
        args.merge_into.write_text("".join(json.dumps(r) + "\n" for r in merged))
        args.merge_into.with_suffix(".md").write_text(report(merged) + "\n")
        print(f"merged {len(results)} records into {args.merge_into}")
        results = merged
        out = args.merge_into
    text = report(results)
    (out.with_suffix(".md")).write_text(text + "\n")
    print(text)
    print(
        f"\nwall time {time.monotonic() - t0:.0f} s; results in {out} and {out.with_suffix('.md')}"
    )
    if args.case and args.verbose:
        for r in results:
            print(json.dumps(r, indent=1)[:6000])
    return 0


if __name__ == "__main__":
    sys.exit(main())
