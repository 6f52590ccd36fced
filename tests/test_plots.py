"""Figures: every kind draws, with units and the law and gains named; matplotlib is optional."""

import sys

import pytest

from pinadapt import InputError, MissingExtraError
from pinadapt.output import figures
from pinadapt.output.figures import new_figure
from pinadapt.studies.paper import simulate_paper_case

pytest.importorskip("matplotlib", reason="the plot extra is not installed")


@pytest.fixture(scope="module")
def runs():
    return {law: simulate_paper_case(law) for law in ("exponential", "slotine-li")}


@pytest.mark.parametrize("kind", ["tracking", "errors", "torques", "parameters", "friction"])
def test_every_kind_of_result_plot(runs, kind):
    fig = figures.plot_result(runs["exponential"], kind)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert all(labels) and any("[" in label for label in labels)  # units in brackets
    assert "time [s]" in [ax.get_xlabel() for ax in fig.axes]


def test_comparisons_name_the_laws_and_their_shared_gains(runs):
    fig = figures.errors(runs)
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert legend == ["exponential", "slotine-li"]
    assert "K = 105, Λ = 110" in fig.get_suptitle()
    assert "K = 105" in figures.label_of(runs["slotine-li"])


def test_save_figures_writes_pngs(runs, tmp_path):
    paths = figures.save_figures(runs, tmp_path, friction_names=["joint1.Fc"])
    assert len(paths) == 11 and all(p.stat().st_size > 5_000 for p in paths)


def test_unknown_kind_and_missing_matplotlib(runs, monkeypatch):
    with pytest.raises(InputError, match="unknown plot kind 'bars'"):
        figures.plot_result(runs["exponential"], "bars")
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    with pytest.raises(MissingExtraError, match=r"pip install 'pinadapt\[plot\]'"):
        new_figure(1)
