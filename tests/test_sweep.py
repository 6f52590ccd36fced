"""Batch studies: grids, parallel runs equal serial runs, one CSV and one figure."""

import csv

import pytest

from pinadapt import InputError
from pinadapt.cli import main
from pinadapt.studies.executors import run_sweep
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
    assert rows[0]["error_rms_1"] != rows[1]["error_rms_1"]
    quiet = run_sweep(grid(law="slotine-li", seed=[0, 1], duration=0.2), 1, False)
    assert quiet[0]["error_rms_1"] == quiet[1]["error_rms_1"]


def test_a_robot_case_uses_the_default_scenario():
    row = simulate_case(
        {"robot": "ur5", "law": "exponential", "duration": 0.2, "friction_scale": 2.0}
    )
    assert row["status"] == "completed" and "error_rms_6" in row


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
