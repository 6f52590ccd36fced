"""Files of an identification from a log: identification.json, identified.urdf and the
figure of measured against predicted torque on the held-out part.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..atomic import atomic_file
from ..errors import PinadaptError
from .urdf_export import package_folders, write_urdf

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..studies.log_identification import LogIdentification

#: The files written, by role.
JSON, URDF, FIGURE = "identification.json", "identified.urdf", "torques.png"


def export_urdf(study: LogIdentification, path: Path) -> Path:
    """The robot's URDF with the links' inertials and the joints' viscous and Coulomb
    friction of the fit made for a URDF (``study.exported``), written to ``path``.
    """
    from ..studies.physical_fit import physical

    robot = study.robot
    fit = study.exported
    inertials = {link.name: physical(fit.solution.link(i)) for i, link in enumerate(study.links)}
    friction = fit.friction(robot.joint_names)
    dynamics = {
        name: (friction[name]["viscous"], friction[name]["coulomb"]) for name in robot.joint_names
    }
    return write_urdf(
        robot.files.urdf,
        path,
        inertials,
        dynamics,
        study.massless,
        package_folders(robot.files.urdf, robot.files.package_dirs),
    )


def exported_check(study: LogIdentification, path: Path) -> dict:
    """What the written URDF holds, checked: its RMS torque error on the held-out samples
    as Pinocchio alone reads it (rigid body plus ``<dynamics damping friction>``), and the
    largest difference of its parameters, as pinadapt loads it, from those of the fit
    written (relative to the largest).
    """
    from ..model import load_robot
    from ..studies.log_model import rms, urdf_torque

    matched = study.matched
    validation = study.validation
    predicted = urdf_torque(path, study.robot.joint_names, matched.held_positions(), validation)
    loaded = load_robot(path)
    held = [n for n in loaded.joint_names if n not in study.robot.joint_names]
    if held:
        from ..studies.log_matching import held_robot

        positions = {n: matched.positions[n] for n in held if n in matched.positions}
        loaded = held_robot(loaded, held, positions)[0]
    standard = loaded.dynamics_regressor.parameters()[: loaded.dynamics_regressor.n_inertial]
    identified = study.exported.model.standard
    difference = (
        float(np.abs(standard - identified).max() / max(np.abs(identified).max(), 1e-300))
        if standard.shape == identified.shape
        else None
    )
    return {
        "file": path.name,
        "rms_torque": rms(validation.tau - predicted),
        "parameters_read_back_relative_difference": difference,
    }


def torque_figure(study: LogIdentification) -> Figure:
    """Measured torque against the identified model's and the URDF's, per joint, on the
    held-out part.
    """
    from .figures import new_figure

    samples = study.validation
    robot = study.robot
    fig, axes = new_figure(robot.nv, 1, height=1.7, width=9.0, sharex=True)
    identified = study.predict("identified", samples)
    nominal = study.predict("nominal", samples)
    errors = {name: study.held_out_rms(name) or [] for name in ("identified", "nominal")}
    for j, ax in enumerate(axes[:, 0]):
        unit = "N m" if robot.joint_units[j] == "rad" else "N"
        ax.plot(samples.t, samples.tau[:, j], color="0.55", lw=0.8, label="measured")
        ax.plot(samples.t, nominal[:, j], color="tab:orange", lw=1.0, ls="--", label="URDF")
        ax.plot(samples.t, identified[:, j], color="tab:blue", lw=1.0, label="identified")
        ident, urdf = errors["identified"][j], errors["nominal"][j]
        ax.set_ylabel(f"{robot.joint_names[j]}\n[{unit}]", fontsize="small")
        ax.set_title(
            f"RMS error: identified {ident:.3g} {unit}, URDF {urdf:.3g} {unit}",
            fontsize="small",
            loc="right",
        )
        ax.tick_params(labelsize="small")
    axes[0, 0].legend(fontsize="small", ncol=3, loc="upper left")
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"{robot.name}: measured and predicted joint torque on the held-out part")
    return fig


def write_identification(study: LogIdentification, out: Path, figures: bool = True) -> list[Path]:
    """Write identified.urdf, identification.json (with the check of the URDF) and, when
    ``figures`` and there is a held-out part, torques.png into ``out``; each file whole or
    not at all. Returns the files written.
    """
    out.mkdir(parents=True, exist_ok=True)
    document = study.summary()
    written = []
    try:
        urdf = export_urdf(study, out / URDF)
        written.append(urdf)
        document["exported_urdf"] = exported_check(study, urdf)
    except PinadaptError as err:
        document["exported_urdf"] = {"error": str(err)}
    text = json.dumps(document, indent=2, allow_nan=False) + "\n"
    with atomic_file(out / JSON, "w") as file:
        file.write(text)
    written.append(out / JSON)
    if figures and len(study.validation):
        from .figures import save_png

        written.append(save_png(torque_figure(study), out / FIGURE))
    return written
