"""benchmarks/consistency_matrix.py takes its laws as ``pinadapt run --law`` does, options
included, labelled by their text."""

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))  # it imports robot_matrix beside it
spec = importlib.util.spec_from_file_location(
    "consistency_matrix", ROOT / "benchmarks" / "consistency_matrix.py"
)
consistency_matrix = importlib.util.module_from_spec(spec)
spec.loader.exec_module(consistency_matrix)


def test_a_law_option_reaches_the_run():
    laws = ("slotine-li", "barrier", "barrier:barrier=1")
    row = consistency_matrix.measure(("two_link", "two_link"), 0.5, 0.0, laws)
    cells = row["default"]
    assert list(cells) == list(laws)
    for law in laws:
        assert cells[law]["completed"], law
    for law in laws[1:]:
        assert cells[law]["consistent_fraction"] == 1.0, law
    # a hundred times the barrier's weight changes the run (an ignored option would not)
    assert cells["barrier:barrier=1"]["error"] != pytest.approx(cells["barrier"]["error"], rel=1e-3)
    assert "ratio barrier:barrier=1" in consistency_matrix.markdown([row])


def test_a_law_that_does_not_parse_is_refused_before_any_robot(capsys):
    with pytest.raises(SystemExit) as stop:
        consistency_matrix.main(["--only", "two_link", "--laws", "slotine-li,barrier:weight=2"])
    assert stop.value.code == 2
    assert "weight" in capsys.readouterr().err
