"""Faults of the machine: a full disk, SIGTERM and SIGHUP, two runs into one folder. No
traceback, no half-written file, nothing lost without a word, one line each."""

import errno
import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

import pinadapt
from fuzzing import pinadapt_command, run
from pinadapt.atomic import LOCK_NAME, atomic_file, folder_lock
from pinadapt.cli import main

LONG_RUN = ["run", "--robot", "two_link", "--law", "exponential", "--law", "slotine-li",
            "--duration", "400", "--no-figures", "--out", "o"]  # fmt: skip


def leftovers(folder):
    """Temporary files of writes that did not finish, and the lock file."""
    return sorted(p.name for p in folder.rglob("*") if p.name.endswith(".partial"))


def test_a_full_disk_while_writing_names_the_file_and_keeps_what_was_written(
    tmp_path, monkeypatch, capsys
):
    real = os.fsync
    calls = []

    def full(fd):  # the disk fills while the second file is written
        calls.append(fd)
        if len(calls) == 2:
            raise OSError(errno.ENOSPC, "No space left on device")
        real(fd)

    monkeypatch.setattr(os, "fsync", full)
    out = tmp_path / "o"
    code = main(
        ["run", "--robot", "two_link", "--duration", "0.05", "--no-figures", "--out", str(out)]
    )
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if not line.startswith("pinadapt: warning")]
    assert code == 1 and len(lines) == 1, err
    assert "cannot be written: No space left on device" in lines[0]
    assert "timeseries-exponential.npz" in lines[0]
    assert json.loads((out / "metrics.json").read_text())["cases"]  # the first file is whole
    assert not (out / "timeseries-exponential.npz").exists()
    assert leftovers(out) == [] and not (out / LOCK_NAME).exists()


def test_a_failed_write_keeps_the_file_that_was_there(tmp_path):
    path = tmp_path / "f.txt"
    path.write_text("before")
    with pytest.raises(RuntimeError):
        with atomic_file(path, "w") as file:
            file.write("half")
            raise RuntimeError("stopped")
    assert path.read_text() == "before" and leftovers(tmp_path) == []
    with pytest.raises(pinadapt.errors.OutputError, match="missing/f.txt: cannot be written"):
        with atomic_file(tmp_path / "missing" / "f.txt") as file:
            file.write(b"x")


@pytest.fixture
def tiny_disk(tmp_path):
    """A 200 KiB tmpfs (root only); skipped where it cannot be mounted."""
    folder = tmp_path / "tiny"
    folder.mkdir()
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=200k", "tmpfs", str(folder)], capture_output=True
    )
    if done.returncode != 0:
        pytest.skip("no tmpfs can be mounted here (needs root)")
    yield folder
    subprocess.run(["umount", str(folder)], capture_output=True)


def test_a_run_onto_a_full_disk_is_refused_before_the_work(tiny_disk, tmp_path):
    result = run(pinadapt_command() + ["run", "--robot", "ur5", "--duration", "1", "--out",
                                       str(tiny_disk / "D")], tmp_path)  # fmt: skip
    lines = [line for line in result["stderr"].splitlines() if "warning" not in line]
    assert result["rc"] == 1 and len(lines) == 1, result["stderr"]
    assert "MiB free" in lines[0] and str(tiny_disk / "D") in lines[0]
    assert not (tiny_disk / "D").exists()  # the folder it made for nothing is gone


@pytest.mark.parametrize("signum, code", [(signal.SIGTERM, 143), (signal.SIGHUP, 129)])
def test_sigterm_and_sighup_stop_like_ctrl_c(tmp_path, signum, code):
    result = run(
        pinadapt_command() + LONG_RUN, tmp_path, 90, interrupt_on="running law",
        interrupt_signal=signum,
    )  # fmt: skip
    name = signal.Signals(signum).name
    lines = [
        line
        for line in result["stderr"].splitlines()
        if not line.startswith(("pinadapt: warning", "pinadapt: running"))
    ]
    assert result["rc"] == code, result["stderr"]
    assert len(lines) == 1 and lines[0].startswith(f"pinadapt: terminated ({name}) in law")
    document = json.loads((tmp_path / "o" / "metrics.json").read_text())  # strict, whole
    assert document["status"]["exponential"].endswith(f"terminated ({name})")
    assert leftovers(tmp_path) == [] and not (tmp_path / "o" / LOCK_NAME).exists()
    data = np.load(tmp_path / "o" / "timeseries-exponential.npz")
    assert len(data["t"]) > 1


def test_a_second_run_into_a_folder_in_use_is_refused_by_name(tmp_path):
    first = subprocess.Popen(
        pinadapt_command() + LONG_RUN,
        cwd=tmp_path,
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        for line in first.stderr:  # wait until it runs
            if b"running law" in line:
                break
        second = subprocess.run(
            pinadapt_command() + ["run", "--robot", "two_link", "--duration", "0.1", "--out", "o"],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert second.returncode == 2
        assert f"in use by another pinadapt run (pid {first.pid}, pinadapt run)" in second.stderr
        assert not (tmp_path / "o" / "metrics.json").exists()  # the first run's folder is its own
    finally:
        os.killpg(first.pid, signal.SIGTERM)
        first.wait(timeout=60)
    assert first.returncode == 143
    assert (tmp_path / "o" / "metrics.json").exists() and not (tmp_path / "o" / LOCK_NAME).exists()


def test_a_lock_left_by_a_process_that_died_is_taken_over(tmp_path):
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    (tmp_path / LOCK_NAME).write_text(json.dumps({"pid": gone.pid, "command": "pinadapt run"}))
    with folder_lock(tmp_path) as lock:
        assert json.loads(lock.read_text())["pid"] == os.getpid()
    assert not (tmp_path / LOCK_NAME).exists()
    (tmp_path / LOCK_NAME).write_text('{"pid": ')  # half-written by a process that died
    with folder_lock(tmp_path):
        pass
    with folder_lock(tmp_path):
        with pytest.raises(pinadapt.InputError, match="in use by another pinadapt run"):
            with folder_lock(tmp_path):
                pass


@pytest.mark.parametrize("workers", ["1", "2"])
def test_sigterm_stops_a_sweep_and_keeps_its_finished_rows(tmp_path, workers):
    table = tmp_path / "s" / "sweep.csv"

    def a_row_is_written():
        return table.exists() and len(table.read_text().splitlines()) >= 2

    # 2 x 250 runs: about 16 s on two workers, so the sweep cannot end in the 0.5 s between
    # the first row and the signal (2 x 12 runs took 0.8 s and once finished first)
    command = pinadapt_command() + ["sweep", "--workers", workers, "--seeds", "250",
                                    "--duration", "2", "--no-progress", "--out", "s"]  # fmt: skip
    result = run(command, tmp_path, 120, interrupt_on=a_row_is_written,
                 interrupt_signal=signal.SIGTERM)  # fmt: skip
    lines = [line for line in result["stderr"].splitlines() if "warning" not in line]
    assert result["rc"] == 143, result["stderr"]
    assert len(lines) == 1 and lines[0].startswith("pinadapt: terminated (SIGTERM)"), lines
    rows = table.read_text().splitlines()
    assert 2 <= len(rows) < 1 + 500  # the header and some of the 2 x 250 runs, every row whole
    assert all(row.count(",") == rows[0].count(",") for row in rows)
    assert leftovers(tmp_path) == [] and not (tmp_path / "s" / LOCK_NAME).exists()
