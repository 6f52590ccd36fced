"""The pinadapt command end to end, called in-process."""

import json

import numpy as np
import pytest

from pinadapt.cli import main


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    return main(["reproduce", "--out", str(out)]), out


def test_reproduce_writes_metrics_in_the_documented_shape(reproduced, capsys):
    status, out = reproduced
    assert status == 0
    document = json.loads((out / "metrics.json").read_text())
    for block in ("cases", "paper", "cases_pinocchio_regressor"):
        assert set(document[block]) == {"exponential", "slotine-li"}
    for measure in ("max_abs_error", "error_norm_sampled", "error_rms", "effort_norm_sampled"):
        for law in ("exponential", "slotine-li"):
            assert len(document["cases"][law][measure]) == 2
    assert "error_rms" not in document["paper"]["exponential"]
    assert document["paper"]["slotine-li"]["max_abs_error"] == [0.0976, 0.0346]


def test_reproduce_writes_time_series_and_figures(reproduced):
    _, out = reproduced
    for law in ("exponential", "slotine-li"):
        with np.load(out / f"timeseries-{law}.npz") as data:
            for name in ("t", "q", "q_des", "tau", "parameter_estimate", "friction_estimate"):
                assert data[name].shape[0] == 3001
            assert data["parameter_estimate"].shape == (3001, 6)
            assert data["friction_estimate"].shape == (3001, 4)
    for png in ("tracking-exponential", "errors", "effort-integral", "friction-estimates"):
        assert (out / f"{png}.png").stat().st_size > 10_000


def test_reproduce_prints_the_table(capsys):
    assert main(["reproduce"]) == 0
    text = capsys.readouterr().out
    assert "Table 5" in text and "exponential (paper)" in text and "0.0202" in text


@pytest.mark.parametrize("robot", ["ur5", "double_pendulum_continuous"])
def test_run_any_robot(robot, tmp_path, capsys):
    status = main(
        [
            "run",
            "--robot",
            robot,
            "--law",
            "exponential",
            "--law",
            "none",
            "--duration",
            "0.3",
            "--out",
            str(tmp_path),
            "--no-figures",
        ]
    )
    assert status == 0
    document = json.loads((tmp_path / "metrics.json").read_text())
    assert set(document["cases"]) == {"exponential", "none"}
    assert document["scenario"]["robot"] == robot
    assert (tmp_path / "timeseries-exponential.npz").exists()
    assert "completed" in capsys.readouterr().out


def test_run_a_user_urdf_with_options(two_link, tmp_path, capsys):
    status = main(
        [
            "run",
            "--robot",
            str(two_link.files.urdf),
            "--duration",
            "0.2",
            "--K",
            "50,20",
            "--Lambda",
            "10",
            "--payload-mass",
            "1",
            "--payload-link",
            "tip",
            "--viscous",
            "1",
            "--coulomb",
            "0.5",
            "--noise-position",
            "1e-4",
            "--out",
            str(tmp_path),
        ]
    )
    assert status == 0
    assert "a 1 kg payload on tip at 0.0667 s, the friction given" in capsys.readouterr().out
    settings = json.loads((tmp_path / "metrics.json").read_text())["scenario"]
    assert settings["K"] == [50.0, 20.0] and settings["viscous"] == [1.0, 1.0]


def test_robots_lists_names(capsys):
    assert main(["robots"]) == 0
    names = capsys.readouterr().out.split()
    assert "two_link" in names and "ur5" in names


def test_errors_are_one_line_with_status_2(capsys):
    assert main(["run", "--robot", "no_such_robot", "--duration", "0.1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pinadapt: error: 'no_such_robot' is not") and err.count("\n") == 1


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--viscous", "1,2"], r"viscous must have shape \(6,\), got \(2,\)"),
        (["--K", "1,2"], r"K must be a scalar, shape \(6,\) or \(6, 6\), got \(2,\)"),
        (["--Lambda", "-3"], "Lambda must be finite and > 0"),
        (["--payload-link", "nope"], "no link or frame 'nope' in ur5"),
        (["--duration", "0.0105"], "whole number of periods"),
    ],
)
def test_run_rejects_bad_options_in_one_line(args, message, capsys):
    import re

    assert main(["run", "--robot", "ur5", "--duration", "0.1", *args]) == 2
    err = capsys.readouterr().err
    assert re.search(message, err) and err.count("\n") == 1


CTRL_C_DURING_IMPORT = """
import builtins, os, signal, sys
signal.signal(signal.SIGINT, signal.default_int_handler)  # a terminal's, if the harness ignores it
import pinadapt.cli
assert "pinocchio" not in sys.modules, "pinadapt.cli must start without Pinocchio"
real_import = builtins.__import__
def ctrl_c_at_pinocchio(name, *args, **kwargs):
    if name == "pinocchio":
        os.kill(os.getpid(), signal.SIGINT)  # as a terminal's Ctrl-C while Pinocchio loads
    return real_import(name, *args, **kwargs)
builtins.__import__ = ctrl_c_at_pinocchio
sys.exit(pinadapt.cli.main(["robots"]))
"""


def test_ctrl_c_while_the_command_starts_prints_one_line_and_exits_130():
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, "-c", CTRL_C_DURING_IMPORT], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 130, done.stderr
    assert done.stderr.strip().splitlines() == ["pinadapt: interrupted (Ctrl-C)"]
    assert done.stdout == ""


BLAS_THREADS = """
import ctypes, sys
import pinadapt.cli
assert "numpy" not in sys.modules
pinadapt.cli.main(["laws"])
import numpy
try:
    maps = [line.split()[-1] for line in open("/proc/self/maps")]
except OSError:  # not Linux: the library cannot be found this way
    maps = []
names = sorted({p for p in maps if "numpy" in p and "openblas" in p.lower() and ".so" in p})
lib = ctypes.CDLL(names[0]) if names else None
getter = next((getattr(lib, n) for n in ("scipy_openblas_get_num_threads64_",
               "openblas_get_num_threads64_", "openblas_get_num_threads") if hasattr(lib, n)), None)
print("threads", getter() if getter else "unknown")
"""


@pytest.mark.parametrize("given, threads", [(None, "1"), ("2", "2")])
def test_the_command_runs_blas_on_one_thread_unless_told(given, threads):
    """numpy is loaded by the command, after it has set OPENBLAS_NUM_THREADS (and MKL's,
    OpenMP's) to 1 where the environment does not set it; a value given is kept. Read from
    numpy's own OpenBLAS (skipped where numpy has another BLAS)."""
    import os
    import subprocess
    import sys

    from pinadapt.cli import ONE_THREAD

    env = {k: v for k, v in os.environ.items() if k not in ONE_THREAD}
    if given is not None:
        env["OPENBLAS_NUM_THREADS"] = given
    result = subprocess.run(
        [sys.executable, "-c", BLAS_THREADS], env=env, capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 0, result.stderr
    reported = result.stdout.split()[-1]
    if reported == "unknown":
        pytest.skip("numpy's BLAS is not OpenBLAS")
    assert reported == threads


def test_ctrl_c_while_files_are_written_waits_until_every_file_is_whole(tmp_path, monkeypatch):
    """SIGINT during the first time series' write: the KeyboardInterrupt comes after the
    last file, and every file reads back whole."""
    import os
    import signal

    from pinadapt.output.files import write_outputs
    from pinadapt.sim import simulate
    from pinadapt.sim.result import Result
    from pinadapt.studies.paper import build_paper_case

    result = simulate(*build_paper_case("slotine-li"), 0.05, 1e-3)
    original = Result.to_npz
    sent = []

    def interrupting(self, path):
        if not sent:
            sent.append(path)
            os.kill(os.getpid(), signal.SIGINT)
        return original(self, path)

    monkeypatch.setattr(Result, "to_npz", interrupting)
    with pytest.raises(KeyboardInterrupt):
        write_outputs(tmp_path, {"cases": {}}, {"a": result, "b": result})
    assert len(sent) == 1
    assert json.loads((tmp_path / "metrics.json").read_text()) == {"cases": {}}
    for name in ("a", "b"):
        back = Result.from_npz(tmp_path / f"timeseries-{name}.npz")
        np.testing.assert_array_equal(back.q, result.q)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_run_ctrl_c_after_a_laws_periods_writes_it_and_exits_130(tmp_path, monkeypatch, capsys):
    """Ctrl-C in the first law's convergence diagnostics (after its periods): the command
    writes that law, says where it stopped in one line and exits 130; the second law is not
    run."""
    import pinadapt.sim.convergence as convergence

    def interrupted(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr(convergence, "run_convergence", interrupted)
    out = tmp_path / "o"
    argv = ["run", "--robot", "two_link", "--law", "slotine-li", "--law", "none"]
    code = main([*argv, "--duration", "0.05", "--out", str(out), "--no-figures"])
    assert code == 130
    document = json.loads((out / "metrics.json").read_text())
    assert list(document["cases"]) == ["slotine-li"]
    assert document["status"]["slotine-li"] == "stopped at t = 0.05 s: interrupted (Ctrl-C)"
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert err == [
        f"pinadapt: interrupted (Ctrl-C) in law slotine-li at t = 0.05 s; kept 1 run(s) in {out}"
    ]


def test_help_is_grouped_short_and_says_each_default_once(capsys):
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = capsys.readouterr().out
    flat = " ".join(text.split())  # the columns argparse wraps to
    assert len(text.splitlines()) <= 125
    for group in ("robot and output:", "laws:", "law options:", "scenario:", "examples:"):
        assert group in text
    assert "exit status: 0 done; 1 a run stopped early" in text
    assert "[N m s/rad]; default from --friction" in flat  # once, after the unit
    assert "(default K_bandwidth" not in text and "derived from the robot" not in text
    assert "--payload-mass X payload [kg]; default 20 % of the robot's mass" in flat
    assert "--rate X" in text and "default 1.0" not in text  # leak's rate is 0.2: not one


def test_a_misspelt_option_is_answered_in_three_lines(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["run", "--robot", "ur5", "--duraton", "3"])
    assert stop.value.code == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 3 and lines[0].startswith("usage: pinadapt run --robot ROBOT")
    assert lines[1].endswith("unrecognized arguments: --duraton 3 (did you mean --duration?)")
    with pytest.raises(SystemExit):
        main(["run", "--robot", "ur5", "--trajectory", "nope"])
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 3 and "invalid choice: 'nope'" in lines[1] and "did you" not in lines[1]
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0 and capsys.readouterr().out.startswith("pinadapt 0.")


def test_an_option_no_chosen_law_takes_is_an_error(capsys):
    assert main(["run", "--robot", "two_link", "--rate", "0.5", "--duration", "0.01"]) == 2
    err = capsys.readouterr().err
    assert "--rate is an option of natural, leak" in err
    assert "none of this run's laws (exponential, slotine-li) takes it" in err


def test_a_robot_name_stays_a_name_beside_a_folder_of_that_name(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--robot", "two_link", "--duration", "0.05", "--no-figures",
                 "--out", "two_link"]) == 0  # fmt: skip
    assert main(["check", "--robot", "two_link"]) == 0  # the folder two_link/ is there
    (tmp_path / "ur5").mkdir()
    assert main(["check", "--robot", "ur5"]) == 0
    assert "Robot('ur5'" in capsys.readouterr().out


def test_an_out_folder_of_another_run_is_refused_unless_overwrite(tmp_path, capsys):
    out = tmp_path / "o"
    base = ["run", "--duration", "0.05", "--no-figures", "--out", str(out)]
    assert main([*base, "--robot", "ur5"]) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["command"].startswith("pinadapt run --duration 0.05")
    assert set(manifest["files"]) == {p.name for p in out.iterdir()} - {"manifest.json"}
    (out / "notes.txt").write_text("mine")
    capsys.readouterr()
    assert main([*base, "--robot", "two_link", "--no-baseline"]) == 2
    assert "holds the files of another run (pinadapt run" in capsys.readouterr().err
    assert (out / "timeseries-none.npz").exists()  # untouched
    assert main([*base, "--robot", "two_link", "--no-baseline", "--overwrite"]) == 0
    names = {p.name for p in out.iterdir()}
    assert "timeseries-none.npz" not in names  # the earlier run's, removed
    assert "notes.txt" in names  # the user's own, kept
    assert json.loads((out / "metrics.json").read_text())["scenario"]["robot"] == "two_link"
    assert main(["run", "--robot", "nope", "--out", str(tmp_path / "new")]) == 2
    assert not (tmp_path / "new").exists()  # no empty folder left by a refused run


def test_robots_details_counts_warnings_in_one_line_each(monkeypatch, capsys):
    import pinadapt.model

    monkeypatch.setattr(pinadapt.model, "robot_names", lambda: ["two_link", "ur3"])
    assert main(["robots", "--details"]) == 0
    captured = capsys.readouterr()
    lines = captured.out.splitlines()
    assert len(lines) == 2 and lines[1].startswith("ur3") and "warnings=1" in lines[1]
    assert "site-packages" not in captured.out + captured.err and captured.err == ""


def test_run_says_per_law_how_it_compares_with_no_adaptation(tmp_path, capsys):
    assert main(["run", "--robot", "ur5", "--duration", "1", "--no-figures", "--out",
                 str(tmp_path)]) == 0  # fmt: skip
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("ur5 (6 joints): exponential, slotine-li, none; 1 s of excitation")
    assert out[1].split()[:3] == ["law", "error", "vs"]
    cases = json.loads((tmp_path / "metrics.json").read_text())["cases"]
    total = {law: sum(m["error_norm_sampled"]) for law, m in cases.items()}
    for line, law in zip(out[2:5], ("exponential", "slotine-li", "none"), strict=True):
        cells = line.split()
        assert cells[0] == law and float(cells[1]) == pytest.approx(total[law], rel=1e-3)
        assert float(cells[2]) == pytest.approx(total[law] / total["none"], abs=0.006)
        assert cells[-1] == "completed"
    best = min(("exponential", "slotine-li"), key=total.get)
    assert f"adaptation helped: {best}'s error is" in out[6]
    assert out[-1].startswith(f"wrote {tmp_path}/: metrics.json, timeseries-exponential.npz")


def test_a_law_that_stopped_is_not_compared_with_no_adaptation(capsys):
    # its error covers 3 ms of the motion: no ratio, no verdict from it
    status = main(["run", "--robot", "ur5", "--law", "exponential:gamma=1e5", "--duration", "0.5"])
    captured = capsys.readouterr()
    assert status == 1 and "exponential:gamma=1e5 stopped early" in captured.err
    row = next(line for line in captured.out.splitlines() if line.startswith("exponential"))
    assert row.split()[2] == "-" and "stopped at" in row
    assert "adaptation helped" not in captured.out
    assert "no adaptive law completed the run: nothing to compare" in captured.out
