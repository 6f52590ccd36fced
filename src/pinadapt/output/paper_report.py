"""The paper's study as a reader sees it: Table 5 beside the printed numbers, the figures."""

from __future__ import annotations

from pathlib import Path

from ..sim.result import Result
from ..studies.paper import CASES, GENERIC_KEY, PaperProtocol
from .tables import format_comparison


def format_table5(document: dict) -> str:
    """Table 5, ours beside the paper's, for both regressors, and without adaptation."""
    first = format_comparison(
        document["cases"],
        document["paper"],
        "Table 5, paper's 6-parameter regressor: ours vs printed",
    )
    second = format_comparison(
        document[GENERIC_KEY],
        document["paper"],
        "Table 5, Pinocchio's generic regressor (20 parameters)",
    )
    third = format_comparison(
        {"none": document["no_adaptation"]},
        None,
        "Same protocol without adaptation (estimates fixed)",
    )
    return "\n\n".join((first, second, third))


def format_plants(cases: dict[str, dict], internal: dict[str, dict], plant: str) -> str:
    """Table 5 on ``plant`` beside the internal plant's, and the ratio of the max errors.

    Args:
        cases, internal: {law: metrics} of the two cases on ``plant`` and on the internal
            plant (paper's regressor).

    """
    columns = {}
    for law, name in CASES.items():
        short = name.split(" (")[0]
        columns[f"{short} internal"] = internal[law]
        columns[f"{short} {plant}"] = cases[law]
    table = format_comparison(columns, None, f"Table 5 on {plant} beside the internal plant", "")
    ratios = [
        f"{CASES[law].split(' (')[0]} joint {j + 1}: {ours / theirs:.4f}"
        for law in CASES
        for j, (ours, theirs) in enumerate(
            zip(cases[law]["max_abs_error"], internal[law]["max_abs_error"], strict=True)
        )
    ]
    return f"{table}\nmax |q~| {plant} / internal: " + ", ".join(ratios)


def save_paper_figures(
    results: dict[str, Result], out: Path, protocol: PaperProtocol | None = None
) -> list[Path]:
    """The paper's figures (tracking, errors, effort, friction estimates) of the two cases
    of :func:`~pinadapt.studies.paper.reproduce`'s results as PNGs in ``out`` (extra
    ``plot``); the run without adaptation is in the comparisons.
    """
    from .figures import BASELINE, save_figures

    protocol = protocol or PaperProtocol()
    cases = {law: results[law] for law in (*CASES, BASELINE) if law in results}
    names = cases["exponential"].info["friction_names"]
    true = dict(zip(names, (*protocol.viscous, *protocol.coulomb), strict=True))
    return save_figures(cases, out, friction_names=("joint1.Fc", "joint2.Fv"), true_friction=true)
