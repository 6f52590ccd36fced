"""Figures: every kind draws, with units and the law and gains named; matplotlib is optional."""

import sys

import numpy as np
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


def test_save_figures_writes_each_figure_once_and_the_baseline_only_in_comparisons(runs, tmp_path):
    from matplotlib.image import imread

    results = runs | {"none": simulate_paper_case("none")}
    paths = figures.save_figures(results, tmp_path, friction_names=["joint1.Fc"])
    per_law = ["tracking", "torques", "parameter-estimates"]
    # (no consistency figure: the paper's 6-parameter regressor has no links' inertias)
    shared = ["errors", "error-norms", "effort-integral", "comparison"]
    expected = {f"{kind}-{law}.png" for kind in per_law for law in runs} | {
        f"{name}.png" for name in [*shared, "friction-estimates"]
    }
    assert sorted(p.name for p in paths) == sorted(expected)
    images = {p.name: imread(p)[..., :3] for p in paths}
    for name, image in images.items():
        assert image.shape[0] > 200 and image.shape[1] > 300, name
        assert image.std() > 0.05, f"{name} is blank"  # lines and text on white
    # every file is its own drawing
    drawn = list(images.values())
    for i in range(len(drawn)):
        for j in range(i):
            assert drawn[i].shape != drawn[j].shape or not np.array_equal(drawn[i], drawn[j])


def test_unknown_kind_and_missing_matplotlib(runs, monkeypatch):
    with pytest.raises(InputError, match="unknown plot kind 'bars'"):
        figures.plot_result(runs["exponential"], "bars")
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    with pytest.raises(MissingExtraError, match=r"pip install 'pinadapt\[plot\]'"):
        new_figure(1)


@pytest.fixture(scope="module")
def ur5_runs():
    import warnings

    import pinadapt
    from pinadapt.studies import Scenario, simulate_scenario

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        results, _ = simulate_scenario(
            pinadapt.load_robot("ur5"),
            ["exponential", "slotine-li", "none"],
            Scenario(duration=1.2),
        )
    return results


def _lines(ax):
    return [
        line for line in ax.get_lines() if line.get_label() and not line.get_label().startswith("_")
    ]


def _texts(fig):
    return [t.get_text() for ax in fig.axes for t in ax.texts]


def test_laws_are_told_apart_and_the_baseline_stays_visible(ur5_runs):
    fig = figures.errors(ur5_runs)
    lines = _lines(fig.axes[0])
    assert [line.get_label() for line in lines] == ["none", "exponential", "slotine-li"]
    looks = {(line.get_color(), str(line.get_linestyle()), line.get_linewidth()) for line in lines}
    assert len(looks) == 3  # colour, dash and width differ
    exponential, slotine_li = lines[1], lines[2]
    assert exponential.get_linestyle() != slotine_li.get_linestyle()
    assert exponential.get_zorder() < slotine_li.get_zorder()  # the later, broken line on top
    assert lines[0].get_zorder() < exponential.get_zorder()  # the baseline underneath
    assert not np.array_equal(exponential.get_ydata(), lines[0].get_ydata())


@pytest.mark.parametrize(
    "draw", ["errors", "comparison", "effort_integral", "consistency", "convergence"]
)
def test_the_payload_is_marked_on_every_time_axis(ur5_runs, draw):
    fig = getattr(figures, draw)(ur5_runs)
    payload = ur5_runs["none"].info["payloads"][0]
    for ax in fig.axes:
        assert any(np.allclose(line.get_xdata(), payload["time"]) for line in ax.get_lines()), (
            draw,
            ax.get_ylabel(),
        )
    assert any(f"payload {payload['mass']:.3g} kg" in text for text in _texts(fig))
    assert all(ax.get_ylabel() for ax in fig.axes) and fig.get_suptitle()


def test_every_law_shows_the_same_parameters_with_their_true_values(ur5_runs):
    shown = figures.moving_most(ur5_runs)
    assert 0 < len(shown) <= 12
    names = ur5_runs["exponential"].info["parameter_names"]
    for law in ("exponential", "slotine-li"):
        fig = figures.estimates(ur5_runs[law], "parameters", shown)
        estimates = [line for line in _lines(fig.axes[0]) if line.get_label() in names]
        assert [line.get_label() for line in estimates] == shown
        colours = [line.get_color() for line in estimates]
        assert len(set(map(str, colours))) == len(colours)  # no colour twice
        truth = [
            line
            for line in fig.axes[0].get_lines()
            if line.get_linestyle() == "--" and line.get_color() != "k"  # not the payload mark
        ]
        assert len(truth) == len(shown)
        i = names.index(shown[0])
        true = ur5_runs[law].info["true_parameters"]
        assert truth[0].get_ydata()[0] == pytest.approx(true[0][1 + i])
        assert truth[0].get_ydata()[-1] == pytest.approx(true[-1][1 + i])  # after the payload
        assert "true values dashed" in fig.get_suptitle() and "12 of 60" in fig.get_suptitle()


def test_a_run_that_stops_is_marked_and_does_not_set_the_scale(two_link):
    import warnings

    from pinadapt.studies import Scenario, simulate_scenario

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        results, _ = simulate_scenario(
            two_link, {"diverges": "slotine-li:gamma=100", "none": "none"}, Scenario(duration=0.3)
        )
    assert not results["diverges"].completed
    fig = figures.errors(results)
    assert any("diverges stopped at" in text for text in _texts(fig))
    for ax, j in zip(fig.axes, range(2), strict=True):
        spike = np.abs(results["diverges"].error[:, j]).max()
        kept = np.abs(results["none"].error[:, j]).max()
        low, high = ax.get_ylim()
        assert spike > 10 * kept and max(abs(low), abs(high)) < spike / 2


def test_torque_axes_name_the_kind_of_joint(ur5_runs, write_urdf):
    import pinadapt
    from helpers import chain_urdf
    from pinadapt.studies import Scenario, simulate_scenario

    assert figures.torques(ur5_runs["exponential"]).axes[0].get_ylabel() == (
        "commanded torque [N m]"
    )
    mixed = pinadapt.load_robot(write_urdf(chain_urdf(["revolute", "prismatic"])))
    results, _ = simulate_scenario(mixed, ["none"], Scenario(duration=0.05))
    label = figures.torques(results["none"]).axes[0].get_ylabel()
    assert label == "commanded torque [N m] / force [N]"


def test_error_norms_are_one_panel_grouped_by_joint(ur5_runs):
    fig = figures.error_norms(ur5_runs)
    assert len(fig.axes) == 1
    ax = fig.axes[0]
    assert len(ax.patches) == 6 * 3
    assert [t.get_text() for t in ax.get_xticklabels()][0] == "shoulder_pan_joint"
    assert "[rad]" in ax.get_ylabel()
    width, height = fig.get_size_inches()
    assert width / height < 4.5  # not a 2145 x 330 strip


def test_sweep_figure_states_units_and_what_the_line_is():
    rows = [
        {"robot": "two_link", "law": law, "K": K, "Lambda": L, "status": "completed",
         "error_rms_total": 0.01 * K + L * 1e-3 + (law == "none")}
        for law in ("exponential", "none") for K in (10.0, 105.0) for L in (5.0, 110.0)
    ]  # fmt: skip
    fig = figures.sweep_figure(rows)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "K [N m s/rad]"
    assert ax.get_ylabel() == "RMS tracking error, root sum over joints [rad]"
    assert "mean" in fig.get_suptitle() and "Lambda" in fig.get_suptitle()
    assert [t.get_text() for t in ax.get_legend().get_texts()] == [
        "exponential (mean)",
        "none (mean)",
    ]
