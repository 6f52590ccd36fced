"""Every notebook runs top to bottom headless, writes nothing beside itself, is stored
without outputs, and says what it shows. What a notebook's results must be is checked here,
in cells the test appends, not in cells a reader runs.
"""

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat", reason="the notebooks extra is not installed")
nbclient = pytest.importorskip("nbclient", reason="the notebooks extra is not installed")

NOTEBOOKS = sorted((Path(__file__).parents[1] / "notebooks").glob("*.ipynb"))

#: Per notebook, what its results must be, in the names its cells define.
CHECKS = {
    "1-paper-reproduced": """
assert effort_gap < 0.01  # the two cases' efforts agree (the paper's differ threefold)
assert results["exponential"].friction_estimate.max() <= 0.5  # the printed law's bound
""",
    "2-ur5-payload-friction": """
assert total["exponential"] < 0.7 * total["none"] and total["slotine-li"] < 0.7 * total["none"]
assert 0 < page.stat().st_size < 3e6 and "slotine-li" in page.read_text()
""",
    "3-bring-your-own-urdf": """
assert np.allclose(Y @ robot.parameters(), M @ ddq_r + C @ dq_r + g, atol=1e-12)
assert robot.nq == 4 and robot.nv == 3
assert all(r.completed for r in results.values())
assert total["exponential"] < 0.7 * total["none"] and total["slotine-li"] < 0.7 * total["none"]
""",
    "4-exponential-law-examined": """
assert increment.max() <= 0.5
assert np.all(e["slotine-li"] < e["none"]) and np.all(e["slotine-li"] < e["exponential"])
assert e["exponential"][0] > e["none"][0]
assert integral[-1, 3] > 2 * np.log(2)
for runs in (paper_gains, low_gains):
    assert runs["exponential"].friction_estimate.max() <= 0.5
worst = {k: max(r.metrics()["max_abs_error"]) for k, r in (("c20", scaled), *low_gains.items())}
assert worst["c20"] < worst["exponential"]
""",
    "7-identify-your-robot-from-a-log": """
assert summary["physically_consistent"]
assert np.linalg.norm(found - truth) / np.linalg.norm(truth) < 0.02
""",
}


def test_notebooks_are_numbered_from_one():
    numbers = [int(p.name.split("-")[0]) for p in NOTEBOOKS]
    assert len(numbers) >= 4 and numbers == sorted(set(numbers)) and numbers[0] == 1


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_is_stored_without_outputs(path):
    notebook = nbformat.read(path, as_version=4)
    for cell in notebook.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_opens_with_what_it_shows_and_names_its_kernel(path):
    notebook = nbformat.read(path, as_version=4)
    first = notebook.cells[0]
    assert first.cell_type == "markdown" and first.source.startswith("# ")
    assert len(first.source.split()) >= 25, "the first cell says what the notebook shows and why"
    assert notebook.metadata["kernelspec"]["name"] == "python3"
    for cell in notebook.cells:
        if cell.cell_type == "code":
            assert "assert " not in cell.source, "checks go to CHECKS, not to a reader's cell"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes(path, tmp_path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    notebook = nbformat.read(path, as_version=4)
    if path.stem in CHECKS:
        notebook.cells.append(nbformat.v4.new_code_cell(CHECKS[path.stem]))
    client = nbclient.NotebookClient(
        notebook,
        timeout=240,
        kernel_name="python3",
        resources={"metadata": {"path": str(tmp_path)}},
    )
    client.execute()  # raises CellExecutionError with the failing cell's traceback
    images = sum(
        "image/png" in output.get("data", {})
        for cell in notebook.cells
        if cell.cell_type == "code"
        for output in cell.outputs
    )
    assert images >= 1, "a notebook that shows its work draws figures"
    assert list(tmp_path.iterdir()) == [], "a notebook writes nothing beside itself"
