"""Figures of the identification study: do the estimates converge? (matplotlib, extra plot)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .figures import convergence, new_figure, save_png

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..studies.identify import Identification


def convergence_figure(study: Identification) -> Figure:
    """Relative base-parameter error, excitation level and prediction error over time, for
    each online law (:func:`pinadapt.output.figures.convergence`), with the offline
    least-squares error as a line.
    """
    fig = convergence(study.results)
    error_ax = fig.axes[0]
    offline = study.summary()["methods"]["least-squares"]["relative_error_base"]
    error_ax.axhline(offline, color="k", linestyle="--", label="least squares (offline)")
    error_ax.legend(fontsize="small")
    s = study.settings
    error_ax.set_title(
        f"{study.robot.name}: mass scale {s.mass_scale:g}, "
        f"noise {s.noise_position:g} rad / {s.noise_velocity:g} rad/s, "
        f"cond {study.excitation.condition_number:.3g}",
        fontsize="medium",
    )
    return fig


def friction_figure(study: Identification) -> Figure:
    """Final friction estimates of every method against the truth, per joint."""
    nv = study.robot.nv
    r = len(study.names) - 2 * nv
    fig, axes = new_figure(1, 2, height=3.0, width=9.0)
    for side, (ax, title) in enumerate(zip(axes[0], ("viscous Fv", "Coulomb Fc"), strict=True)):
        part = slice(r + side * nv, r + (side + 1) * nv)
        joints = np.arange(nv)
        ax.plot(joints, study.truth[part], "ks", label="true", markersize=7)
        for k, (method, theta) in enumerate(study.estimates.items()):
            ax.plot(joints + 0.1 * (k + 1), theta[part], "o", label=method, markersize=4)
        ax.set_xticks(joints, study.robot.joint_names, rotation=60, fontsize="x-small")
        ax.set_title(title, fontsize="medium")
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize="small")
    return fig


def save_identification_figures(study: Identification, out: Path) -> list[Path]:
    """convergence.png and friction.png in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for stem, fig in (
        ("convergence", convergence_figure(study)),
        ("friction", friction_figure(study)),
    ):
        paths.append(save_png(fig, out / f"{stem}.png"))
    return paths
