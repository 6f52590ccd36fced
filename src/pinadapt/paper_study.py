"""The paper's simulation study (Section 4, PAPER-NOTES section 6), as data and one function.

Protocol: cubic from (0, 0) to (2.5, 2.5) rad in 3 s, 1 ms period, disturbance
5 sin(200 t) N m on both joints, +5 kg at link 2's centre of mass from t = 1 s, true friction
Fv = diag(11, 1), Fc = diag(5, 1) unknown to the controller (beta_hat(0) = 0),
K = diag(105, 105), Lambda = diag(110, 110). Case 1: exponential law; Case 2: Slotine-Li.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

from . import paper
from .controller import AdaptiveController
from .errors import InputError
from .friction import JointFriction
from .plant import Payload, Plant, SineDisturbance
from .report import format_comparison, write_outputs
from .result import Result
from .robot import Robot, load_robot
from .simulate import MeasurementNoise, simulate
from .trajectory import cubic

#: The two cases of Table 5, by law name.
CASES = {"exponential": "Case 1 (exponential law)", "slotine-li": "Case 2 (Slotine-Li)"}


@dataclass(frozen=True)
class PaperProtocol:
    """The settings of the paper's study; the defaults are the paper's."""

    duration: float = 3.0
    dt: float = 1e-3
    goal: tuple[float, float] = (2.5, 2.5)
    K: float = 105.0
    Lambda: float = 110.0
    disturbance_amplitude: float = 5.0
    disturbance_frequency: float = 200.0
    payload_mass: float = 5.0
    payload_time: float = 1.0
    payload_link: str = "link2"
    payload_offset: tuple[float, float, float] = (0.0, 0.5, 0.0)  # link 2's COM
    viscous: tuple[float, float] = paper.TABLE3_VISCOUS
    coulomb: tuple[float, float] = paper.TABLE3_COULOMB
    substeps: int = 1


def paper_case(
    law,
    regressor: str = "paper",
    protocol: PaperProtocol | None = None,
    robot: Robot | None = None,
    **controller_options,
):
    """(plant, controller, trajectory) of one case.

    Args:
        law: ``"exponential"``, ``"slotine-li"``, ``"none"`` or a law object.
        regressor: ``"paper"`` (the 6-parameter closed form, Table 2 start) or ``"pinocchio"``
            (the generic 20-parameter regressor, start at the URDF's nominal parameters).
        controller_options: passed on to :class:`~pinadapt.controller.AdaptiveController`.

    """
    protocol = protocol or PaperProtocol()
    robot = robot or load_robot("two_link")
    plant = Plant(
        robot,
        friction=JointFriction(protocol.viscous, protocol.coulomb),
        disturbance=SineDisturbance(protocol.disturbance_amplitude, protocol.disturbance_frequency),
        payloads=[
            Payload(
                protocol.payload_time,
                protocol.payload_mass,
                protocol.payload_link,
                protocol.payload_offset,
            )
        ],
        substeps=protocol.substeps,
    )
    if regressor not in ("paper", "pinocchio"):
        raise InputError(f"regressor must be 'paper' or 'pinocchio', got {regressor!r}")
    controller = AdaptiveController(
        robot,
        law,
        K=protocol.K,
        Lambda=protocol.Lambda,
        regressor=paper.TwoLinkPaperRegressor() if regressor == "paper" else None,
        **controller_options,
    )
    trajectory = cubic((0.0, 0.0), protocol.goal, protocol.duration)
    return plant, controller, trajectory


def run_paper_case(
    law,
    regressor: str = "paper",
    protocol: PaperProtocol | None = None,
    noise: MeasurementNoise | None = None,
    **controller_options,
) -> Result:
    """Simulate one case of the study and return its :class:`~pinadapt.result.Result`."""
    protocol = protocol or PaperProtocol()
    plant, controller, trajectory = paper_case(law, regressor, protocol, **controller_options)
    result = simulate(plant, controller, trajectory, protocol.duration, protocol.dt, noise=noise)
    result.info["regressor"] = regressor
    return result


#: Key of metrics.json for the runs with Pinocchio's generic 20-parameter regressor.
GENERIC_KEY = "cases_pinocchio_regressor"


def reproduce(
    out: Path | None = None, figures: bool = True, protocol: PaperProtocol | None = None
) -> tuple[dict, dict[str, Result]]:
    """Run Table 5's two cases in the paper's 6 parameters and with the generic regressor,
    plus the same protocol without adaptation (``"none"``) as a reference.

    Returns:
        (document, results): ``document`` is what ``metrics.json`` holds; ``results`` maps
        ``"<law>"`` (paper regressor) and ``"<law>/pinocchio"`` to each Result.
        With ``out``, writes metrics.json, timeseries-<law>.npz and (``figures``) the PNGs
        of :func:`save_paper_figures` there.

    """
    protocol = protocol or PaperProtocol()
    results: dict[str, Result] = {}
    for law in (*CASES, "none"):
        results[law] = run_paper_case(law, "paper", protocol)
    for law in CASES:
        results[f"{law}/pinocchio"] = run_paper_case(law, "pinocchio", protocol)
    document = {
        "cases": {law: results[law].metrics() for law in CASES},
        "paper": {law: dict(paper.TABLE5[law]) for law in CASES},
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
    if out is not None:
        write_outputs(out, document, {law: results[law] for law in CASES})
        if figures:
            save_paper_figures(results, out, protocol)
    return document, results


def save_paper_figures(
    results: dict[str, Result], out: Path, protocol: PaperProtocol | None = None
) -> list[Path]:
    """The paper's figures (tracking, errors, effort, friction estimates) of the two cases
    of :func:`reproduce`'s results as PNGs in ``out`` (extra ``plot``).
    """
    from .plots import save_figures

    protocol = protocol or PaperProtocol()
    cases = {law: results[law] for law in CASES}
    names = cases["exponential"].info["friction_names"]
    true = dict(zip(names, (*protocol.viscous, *protocol.coulomb), strict=True))
    return save_figures(cases, out, friction_names=("joint1.Fc", "joint2.Fv"), true_friction=true)


def format_table5(document: dict) -> str:
    """Table 5, ours beside the paper's, for both regressors."""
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
