"""Table 5 reproduced: both cases in the paper's 6 parameters and with Pinocchio's generic
regressor, and the protocol without adaptation, gathered in one JSON-ready document.
"""

from __future__ import annotations

from dataclasses import asdict

from ...errors import Interrupted, stop_words
from ...sim.result import Result
from . import tables
from .protocol import CASES, PaperProtocol, simulate_paper_case

#: Key of metrics.json for the runs with Pinocchio's generic 20-parameter regressor.
GENERIC_KEY = "cases_pinocchio_regressor"


def reproduce(protocol: PaperProtocol | None = None) -> tuple[dict, dict[str, Result]]:
    """Run Table 5's two cases in the paper's 6 parameters and with the generic regressor,
    plus the same protocol without adaptation (``"none"``) as a reference.

    Returns:
        (document, results): ``document`` is what ``metrics.json`` holds; ``results`` maps
        ``"<law>"`` (paper regressor) and ``"<law>/pinocchio"`` to each Result.

    Raises:
        Interrupted: on Ctrl-C; its ``partial`` holds the Results run so far.

    """
    protocol = protocol or PaperProtocol()
    results: dict[str, Result] = {}
    runs = [(law, law, "paper") for law in (*CASES, "none")]
    runs += [(f"{law}/pinocchio", law, "pinocchio") for law in CASES]
    for name, law, regressor in runs:
        results[name] = simulate_paper_case(law, regressor, protocol)
        if results[name].interrupted:
            raise Interrupted(
                f"{stop_words()} in {name} at t = {results[name].stopped_at:.6g} s",
                partial=results,
            )
    document = {
        "cases": {law: results[law].metrics() for law in CASES},
        "paper": {law: dict(tables.TABLE5[law]) for law in CASES},
        GENERIC_KEY: {law: results[f"{law}/pinocchio"].metrics() for law in CASES},
        "no_adaptation": results["none"].metrics(),
        "status": {name: result.status for name, result in results.items()},
        "protocol": asdict(protocol),
        "controllers": {name: result.info["controller"] for name, result in results.items()},
        "final_estimates": {
            law: {
                "parameters": dict(
                    zip(
                        results[law].info["parameter_names"],
                        results[law].parameter_estimate[-1].tolist(),
                        strict=True,
                    )
                ),
                "friction": dict(
                    zip(
                        results[law].info["friction_names"],
                        results[law].friction_estimate[-1].tolist(),
                        strict=True,
                    )
                ),
            }
            for law in CASES
        },
    }
    return document, results
