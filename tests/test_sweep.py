"""Batch studies: grids, parallel runs equal serial runs, one CSV and one figure."""

import csv

import pytest

from pinadapt import InputError
from pinadapt.cli import main
from pinadapt.studies.executors import run_sweep
from pinadapt.studies.scenario import Scenario, simulate_scenario
from pinadapt.studies.sweep import grid, simulate_case


def test_grid_is_the_cartesian_product():
    cases = grid(law=["exponential", "slotine-li"], K=[10, 30, 105], seed=0)
    assert len(cases) == 6
    assert cases[0] == {"law": "exponential", "K": 10, "seed": 0}
    with pytest.raises(InputError, match="unknown sweep settings \\['gain'\\]"):
        grid(gain=[1, 2])


def test_parallel_rows_equal_serial_rows():
    cases = grid(law=["exponential", "slotine-li"], K=[10.0, 105.0], duration=0.3)
    serial = run_sweep(cases, workers=1, progress=False)
    parallel = run_sweep(cases, workers=2, progress=False)
    for a, b in zip(serial, parallel, strict=True):
        assert a["law"] == b["law"] and a["K"] == b["K"]
        assert a["error_rms_total"] == b["error_rms_total"]
        assert a["status"] == b["status"]


def test_seeds_change_the_noisy_runs_only():
    rows = run_sweep(
        grid(law="slotine-li", noise_position=1e-3, seed=[0, 1], duration=0.2), 1, False
    )
    assert rows[0]["error_rms_joint1"] != rows[1]["error_rms_joint1"]
    quiet = run_sweep(grid(law="slotine-li", seed=[0, 1], duration=0.2), 1, False)
    assert quiet[0]["error_rms_joint1"] == quiet[1]["error_rms_joint1"]


def test_a_robot_case_uses_the_default_scenario(ur5):
    row = simulate_case(
        {"robot": "ur5", "law": "exponential", "duration": 0.2, "friction_scale": 2.0}
    )
    assert row["status"] == "completed" and row["robot"] == "ur5"
    # the row holds the measures of the same run made directly, per joint by name
    runs, _ = simulate_scenario(ur5, ["exponential"], Scenario(duration=0.2, friction_scale=2.0))
    metrics = runs["exponential"].metrics()
    for measure in ("max_abs_error", "error_rms", "effort_norm_sampled"):
        for joint, value in zip(ur5.joint_names, metrics[measure], strict=True):
            assert row[f"{measure}_{joint}"] == pytest.approx(value, rel=1e-12)
    default, _ = simulate_scenario(ur5, ["exponential"], Scenario(duration=0.2))
    assert default["exponential"].metrics()["error_rms"][0] != pytest.approx(
        metrics["error_rms"][0], rel=1e-3
    )  # and the friction setting was applied


def test_cli_sweep_writes_one_csv_and_one_figure(tmp_path, capsys):
    status = main(
        [
            "sweep",
            "--K",
            "10,105",
            "--duration",
            "0.2",
            "--workers",
            "2",
            "--no-progress",
            "--out",
            str(tmp_path),
        ]
    )
    assert status == 0
    with (tmp_path / "sweep.csv").open() as file:
        rows = list(csv.DictReader(file))
    assert len(rows) == 4 and {r["law"] for r in rows} == {"exponential", "slotine-li"}
    assert (tmp_path / "sweep.png").stat().st_size > 10_000
    assert "4 runs in" in capsys.readouterr().out


def _without_wall_time(rows):
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


def test_dask_rows_equal_local_rows_and_a_failed_run_is_a_row():
    # (test_parallel_rows_equal_serial_rows: the process pool gives the serial rows)
    pytest.importorskip("distributed", reason="dask.distributed (extra dask) is not installed")
    cases = grid(law="exponential", noise_position=1e-3, duration=0.2, seed=[0, 1, 2])
    cases += grid(robot="two_link", law="none", payload_link="nowhere", duration=0.2)
    pool = run_sweep(cases, workers=1, progress=False)
    streamed = []
    dask = run_sweep(
        cases,
        workers=2,
        progress=False,
        dask="local",
        on_row=lambda index, row: streamed.append(index),
    )
    assert _without_wall_time(dask) == _without_wall_time(pool)
    assert sorted(streamed) == list(range(len(cases)))
    assert pool[-1]["status"] == "error: InputError" and "nowhere" in pool[-1]["message"]
    assert all(r["status"] == "completed" for r in pool[:-1])
    assert len({r["error_rms_joint1"] for r in pool[:-1]}) == 3  # the seeds matter


def test_an_interrupted_sweep_keeps_its_finished_rows(monkeypatch, tmp_path):
    from pinadapt.studies import executors

    calls = []

    def simulate(case):
        calls.append(case)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return simulate_case(case)

    monkeypatch.setattr(executors, "simulate_case", simulate)
    argv = ["sweep", "--K", "10,30,105", "--duration", "0.1", "--workers", "1"]
    assert main([*argv, "--no-progress", "--out", str(tmp_path)]) == 130
    with (tmp_path / "sweep.csv").open() as file:
        rows = list(csv.DictReader(file))
    assert [(r["law"], r["K"]) for r in rows] == [("exponential", "10.0"), ("slotine-li", "10.0")]
    assert all(r["status"] and r["error_rms_joint1"] for r in rows)


def test_ctrl_c_stops_a_process_pool_sweep_with_its_rows_on_disk(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    table = tmp_path / "sweep.csv"
    command = [sys.executable, "-m", "pinadapt", "sweep", "--K", ",".join(["10"] * 40)]
    command += ["--duration", "0.5", "--workers", "2", "--chunk-size", "1", "--no-progress"]
    process = subprocess.Popen(
        [*command, "--out", str(tmp_path)],
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        # a terminal's SIGINT, also when this runs as a background job (SIGINT ignored)
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and (
            not table.exists() or len(table.read_text().splitlines()) < 3
        ):
            time.sleep(0.05)
        os.killpg(process.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole group
        _, err = process.communicate(timeout=60)
    finally:
        process.kill()
    assert process.returncode == 130
    last = err.strip().splitlines()[-1]  # (a warning of pinadapt's may come before it)
    assert last.startswith("pinadapt: interrupted") and "Traceback" not in err
    with table.open() as file:
        rows = list(csv.DictReader(file))
    assert 2 <= len(rows) < 80 and all(r["status"] and r["error_rms_joint1"] for r in rows)
    finished = int(err.split("interrupted (Ctrl-C): ")[1].split(" of")[0])
    assert finished == len(rows)


def test_row_writer_widens_its_header_and_keeps_every_row(tmp_path):
    from pinadapt.output.files import RowWriter

    writer = RowWriter(tmp_path / "t.csv")
    writer.add({"a": 1, "b": 2})
    writer.add({"a": 3, "c": 4})
    writer.add({"b": 5})
    with writer.path.open() as file:
        rows = list(csv.DictReader(file))
    assert rows == [
        {"a": "1", "b": "2", "c": ""},
        {"a": "3", "b": "", "c": "4"},
        {"a": "", "b": "5", "c": ""},
    ]


@pytest.mark.parametrize(
    "option, value, named",
    [
        ("--K", "nan", "K"),
        ("--K", "-1", "K"),
        ("--Lambda", "0", "Lambda"),
        ("--robot", "nope", "nope"),
    ],
)
def test_cli_sweep_refuses_a_bad_setting_before_any_run(tmp_path, capsys, option, value, named):
    out = tmp_path / "s"
    status = main(
        ["sweep", option, value, "--duration", "0.05", "--no-progress", "--out", str(out)]
    )
    assert status == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and error[0].startswith("pinadapt: error: ") and named in error[0]
    assert not (out / "sweep.csv").exists()


def test_cli_sweep_whose_every_run_fails_still_writes_its_rows_and_figure(tmp_path, capsys):
    """--friction-scale 1e9: every run is refused (sub-step cap); each is a row, the figure
    says that no run defined the measure, the command says how many failed."""
    args = ["sweep", "--friction-scale", "1e9", "--duration", "0.05", "--no-progress"]
    assert main([*args, "--workers", "1", "--out", str(tmp_path)]) == 0
    with (tmp_path / "sweep.csv").open() as file:
        rows = list(csv.DictReader(file))
    assert len(rows) == 2 and all(r["status"] != "completed" for r in rows)
    assert (tmp_path / "sweep.png").stat().st_size > 5_000
    assert "2 stopped early or failed" in capsys.readouterr().out


def test_sweep_takes_law_options_as_grid_axes_and_names_settings_by_flag(tmp_path, capsys):
    args = ["sweep", "--law", "slotine-li:gamma=0.5,2", "--duration", "0.05", "--workers", "1",
            "--no-progress", "--out", str(tmp_path / "s")]  # fmt: skip
    assert main(args) == 0
    with (tmp_path / "s" / "sweep.csv").open() as file:
        rows = list(csv.DictReader(file))
    assert [r["law"] for r in rows] == ["slotine-li:gamma=0.5", "slotine-li:gamma=2"]
    assert rows[0]["error_rms_joint1"] != rows[1]["error_rms_joint1"]  # the option acted
    assert {r["robot"] for r in rows} == {"two_link (the paper's study)"}
    capsys.readouterr()
    assert main(["sweep", "--disturbance", "1", "--out", str(tmp_path / "t")]) == 2
    err = capsys.readouterr().err
    assert "--disturbance: not a setting of the paper's study" in err
    assert "--disturbance-angular-frequency" in err and "disturbance_amplitude" not in err
    assert not (tmp_path / "t").exists()  # refused before any folder was made
    assert main(["sweep", "--law", "slotine-li:gama=1", "--out", str(tmp_path / "u")]) == 2
    assert "gama" in capsys.readouterr().err


def test_a_warning_of_many_runs_is_said_once_and_progress_needs_no_tqdm(monkeypatch, capsys):
    import sys
    import warnings

    from pinadapt.model.loading import load_robot
    from pinadapt.studies import sweep

    monkeypatch.setitem(sys.modules, "tqdm", None)  # a plain pip install: no tqdm
    monkeypatch.setattr(sweep, "_robot", load_robot)  # each run loads, as each worker would
    cases = grid(robot="ur3", law="exponential", duration=0.02, seed=[0, 1, 2])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rows = run_sweep(cases, workers=1, progress=True)
    said = [str(w.message) for w in caught if "same model as" in str(w.message)]
    assert len(said) == 1  # ur3 loads ur5's URDF: said once, not once per run
    assert all("_warnings" not in row for row in rows)
    lines = capsys.readouterr().err.splitlines()
    assert lines[-1].startswith("sweep: 3 of 3 runs")


@pytest.mark.parametrize("cases, workers", [(20, 2), (7, 2), (1, 4), (0, 2), (1000, 2), (33, 3)])
def test_tasks_cover_every_case_once_in_sizes_that_finish_together(cases, workers):
    from pinadapt.studies.executors import CHUNKS_PER_WORKER, MAX_CHUNK, chunks

    indexed = list(range(cases))
    tasks = chunks(indexed, workers, None)
    assert [i for task in tasks for i in task] == indexed
    sizes = [len(task) for task in tasks]
    assert all(sizes) and sizes == sorted(sizes, reverse=True)
    if cases:
        assert max(sizes) - min(sizes) <= 1 and max(sizes) <= MAX_CHUNK
        assert len(tasks) >= min(cases, CHUNKS_PER_WORKER * workers)  # the workers balance
    assert [len(t) for t in chunks(indexed, workers, 3)] == [3] * (cases // 3) + (
        [cases % 3] if cases % 3 else []
    )
