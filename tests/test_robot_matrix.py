"""A representative subset of the robot matrix (benchmarks/robot_matrix.py): the default
run of ``pinadapt run`` (3 s) completes with both laws, each law's error is at most 0.7 of
no adaptation's, and with a 50 % inertia mismatch and noise no worse than it. ``make
robot-matrix`` runs every arm."""

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
spec = importlib.util.spec_from_file_location(
    "robot_matrix", ROOT / "benchmarks" / "robot_matrix.py"
)
robot_matrix = importlib.util.module_from_spec(spec)
spec.loader.exec_module(robot_matrix)

# A light 7-DOF arm whose wrist diverged at Gamma = 1 in SI units within 25 ms (z1), a heavy
# one that drifted to divergence in 0.8 s (ur10), one whose K = 100 M(q0) was unstable along
# its path and that has continuous joints (kinova), and Panda with its 4 cm fingers.
SUBSET = ["z1", "ur10", "kinova", "panda"]


@pytest.mark.parametrize("name", SUBSET)
def test_the_default_run_holds(name):
    row = robot_matrix.measure((name, name), duration=3.0)
    assert row["load"] == "ok"
    for variant in robot_matrix.VARIANTS:
        cells = row[variant]
        for law in robot_matrix.LAWS:
            assert cells[law]["completed"], (variant, law, cells[law]["message"])
    assert robot_matrix.passes(row), {
        v: {k: row[v][k]["error"] for k in robot_matrix.LAWS} for v in robot_matrix.VARIANTS
    }
