"""The examples a user copies run as written (shortened)."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pinadapt

EXAMPLES = Path(__file__).parents[1] / "examples"


def test_the_mujoco_loop_runs_saves_restores_and_logs(tmp_path):
    pytest.importorskip("mujoco")
    out = tmp_path / "o"
    result = subprocess.run(
        [sys.executable, str(EXAMPLES / "mujoco_loop.py"), "--seconds", "1.5", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    first = float(result.stdout.split("first part ")[1].split(" rad")[0])
    second = float(result.stdout.split("after the restart ")[1].split(" rad")[0])
    assert second < first  # the restored controller goes on from what it learnt
    log = pinadapt.read_log(out / "log.csv")
    assert log.samples == 3000 and np.all(np.diff(log.t) > 0)
    pinadapt.AdaptiveController.load(out / "controller.npz", pinadapt.load_robot("ur5"))


def test_the_driver_loop_runs_twice_and_refuses_the_glitch(tmp_path):
    out = tmp_path / "o"
    command = [sys.executable, str(EXAMPLES / "driver_loop.py"), "--out", str(out)]
    first = subprocess.run(
        command + ["--seconds", "1.6"], capture_output=True, text=True, timeout=300
    )
    assert first.returncode == 0, first.stderr
    assert "measurement refused (q jumped by 0.5" in first.stderr
    log = pinadapt.read_log(out / "log.csv")
    assert np.abs(log.tau).max() <= pinadapt.load_robot("ur5").effort_limit.max()
    again = subprocess.run(
        command + ["--seconds", "0.5"], capture_output=True, text=True, timeout=300
    )
    assert again.returncode == 0, again.stderr
    controller = pinadapt.AdaptiveController.load(
        out / "controller.npz", pinadapt.load_robot("ur5")
    )
    assert controller.time > 2.0  # the second run went on from the first's time
