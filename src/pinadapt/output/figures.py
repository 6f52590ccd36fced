"""Figures of results, with matplotlib imported only here (extra ``plot``).

Every function returns a ``matplotlib.figure.Figure`` built without pyplot (no global
state, no window); save it with ``fig.savefig(path)`` or show it in a notebook.
Results are passed as a mapping {label: Result} where several are compared.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError, MissingExtraError
from ..sim.metrics import effort_integral_series, error_norm_sampled
from .files import file_stem

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..sim.result import Result


def save_png(fig: Figure, path: Path, dpi: int = 110) -> Path:
    """Write ``fig`` to ``path`` as a PNG, whole or not at all; returns the path."""
    from ..atomic import atomic_file

    with atomic_file(path) as file:
        fig.savefig(file, dpi=dpi, format="png")
    return path


def new_figure(rows: int, cols: int = 1, height: float = 2.6, width: float = 7.5, **kwargs):
    """A constrained-layout Figure and its (rows, cols) array of axes; sizes in inches."""
    try:
        from matplotlib.figure import Figure
    except ImportError as err:
        raise MissingExtraError("matplotlib", "plot") from err
    fig = Figure(figsize=(width, max(2.8, height * rows)), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False, **kwargs)
    return fig, axes


def label_of(result: Result) -> str:
    """``"<law>, K = .., Lambda = .."`` from the run's info."""
    info = result.info
    K, Lambda = info.get("K", []), info.get("Lambda", [])
    gains = ""
    if K and Lambda:
        gains = f", K = {_diagonal_text(K)}, Λ = {_diagonal_text(Lambda)}"
    return f"{info.get('law', 'run')}{gains}"


def _diagonal_text(values: Sequence | str) -> str:
    """One number when all are equal, the values up to three joints, else their range; a
    full matrix (rows) is named so; a scheduled gain ("100 M(q)") is shown as it is.
    """
    if isinstance(values, str):
        return values
    if isinstance(values[0], list):
        return "full matrix"
    if len(set(values)) == 1:
        return f"{values[0]:.3g}"
    if len(values) <= 3:
        return "diag(" + ", ".join(f"{v:.3g}" for v in values) + ")"
    return f"diag({min(values):.3g} to {max(values):.3g})"


def _gains_of(results: Mapping[str, Result]) -> str:
    """The gains shared by every result, as ", K = .., Λ = ..", or a note that they differ."""
    labels = {label_of(r).partition(", ")[2] for r in results.values()}
    if len(labels) == 1:
        gains = labels.pop()
        return f", {gains}" if gains else ""
    return ", gains differ (see each run's info)"


def _decorate(ax, fontsize: str = "small", ncol: int = 1) -> None:
    """The grid and legend every time plot here has."""
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=fontsize, ncol=ncol)


def _joints(result: Result, joints: Sequence[int] | None) -> list[int]:
    return list(range(result.error.shape[1])) if joints is None else list(joints)


def _joint_label(result: Result, j: int) -> tuple[str, str]:
    names = result.info.get("joint_names") or [
        f"joint {i + 1}" for i in range(result.error.shape[1])
    ]
    units = result.info.get("joint_units") or ["rad"] * len(names)
    return names[j], units[j]


def tracking(result: Result, joints: Sequence[int] | None = None) -> Figure:
    """Desired and actual position per joint (the paper's Figs. 1-4)."""
    joints = _joints(result, joints)
    fig, axes = new_figure(len(joints))
    nq_equals_nv = result.q.shape[1] == result.error.shape[1]
    for ax, j in zip(axes[:, 0], joints, strict=True):
        name, unit = _joint_label(result, j)
        if nq_equals_nv:
            ax.plot(result.t, result.q_des[:, j], "--", label="desired")
            ax.plot(result.t, result.q[:, j], label="actual")
            ax.set_ylabel(f"{name} [{unit}]")
        else:  # continuous joints: show the error-free reference as q_des - error
            ax.plot(result.t, result.error[:, j], label="q_des - q")
            ax.set_ylabel(f"{name} error [{unit}]")
        _decorate(ax)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"Tracking: {label_of(result)}")
    return fig


def errors(results: Mapping[str, Result], joints: Sequence[int] | None = None) -> Figure:
    """Tracking error q_des - q per joint, every result on shared axes (Figs. 5-6)."""
    first = next(iter(results.values()))
    joints = _joints(first, joints)
    fig, axes = new_figure(len(joints), sharex=True)
    for ax, j in zip(axes[:, 0], joints, strict=True):
        name, unit = _joint_label(first, j)
        for label, result in results.items():
            ax.plot(result.t, result.error[:, j], label=label)
        ax.set_ylabel(f"{name} error [{unit}]")
        _decorate(ax)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"Tracking error q_des - q{_gains_of(results)}")
    return fig


def torques(result: Result) -> Figure:
    """Commanded torque of every joint over time (Fig. 10)."""
    fig, axes = new_figure(1)
    ax = axes[0, 0]
    for j in range(result.tau.shape[1]):
        name, unit = _joint_label(result, j)
        ax.plot(result.t, result.tau[:, j], label=f"τ {name}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("torque [N m] (force [N] for prismatic)")
    _decorate(ax, ncol=2)
    fig.suptitle(f"Control effort: {label_of(result)}")
    return fig


def effort_integral(results: Mapping[str, Result]) -> Figure:
    """integral_0^t tau' tau dt over time, every result (Fig. 9)."""
    fig, axes = new_figure(1)
    ax = axes[0, 0]
    for label, result in results.items():
        ax.plot(result.t, effort_integral_series(result.t, result.tau), label=label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("∫ τᵀτ dt [N² m² s]")
    _decorate(ax)
    fig.suptitle(f"Control effort integral{_gains_of(results)}")
    return fig


def error_norms(results: Mapping[str, Result]) -> Figure:
    """The paper's sampled 2-norm of the error per joint, one bar per result (Figs. 7-8)."""
    first = next(iter(results.values()))
    joints = _joints(first, None)
    fig, axes = new_figure(1, len(joints), width=3.0 * len(joints) + 1.5, height=3.0)
    for ax, j in zip(axes[0], joints, strict=True):
        name, _ = _joint_label(first, j)
        values = [error_norm_sampled(r.error)[j] for r in results.values()]
        ax.bar(range(len(values)), values, color=[f"C{i}" for i in range(len(values))])
        ax.set_xticks(range(len(values)), list(results), rotation=20, fontsize="small")
        ax.set_title(name, fontsize="medium")
        ax.set_ylabel("sqrt(Σ q~²)")
    fig.suptitle(f"2-norm of the sampled tracking error{_gains_of(results)}")
    return fig


def estimates(
    result: Result,
    which: str = "parameters",
    names: Sequence[str] | None = None,
    true: Mapping[str, float] | None = None,
) -> Figure:
    """Estimates over time: ``which`` is ``"parameters"`` or ``"friction"``; ``names`` picks
    some (default: up to 12 that move most); ``true`` draws reference values as dashed lines.
    """
    if which not in ("parameters", "friction"):
        raise InputError(f"which must be 'parameters' or 'friction', got {which!r}")
    series = result.parameter_estimate if which == "parameters" else result.friction_estimate
    all_names = result.info.get(f"{'parameter' if which == 'parameters' else 'friction'}_names")
    all_names = all_names or [f"p{i}" for i in range(series.shape[1])]
    if names is None:
        movement = np.abs(series - series[:1]).max(axis=0)
        order = np.argsort(movement)[::-1][: min(12, series.shape[1])]
        chosen = [all_names[i] for i in sorted(order)]
    else:
        chosen = list(names)
    fig, axes = new_figure(1)
    ax = axes[0, 0]
    for i, name in enumerate(chosen):
        column = series[:, all_names.index(name)]
        ax.plot(result.t, column, color=f"C{i % 10}", label=name)
        if true and name in true:
            ax.axhline(true[name], color=f"C{i % 10}", ls="--", lw=0.8)
    ax.set_xlabel("time [s]")
    unit = "[kg, kg m, kg m²]" if which == "parameters" else "[N m s/rad (Fv), N m (Fc)]"
    ax.set_ylabel(f"estimate {unit}")
    _decorate(ax, fontsize="x-small", ncol=2)
    fig.suptitle(f"{which.capitalize()} estimates: {label_of(result)}")
    return fig


def friction_comparison(
    results: Mapping[str, Result], names: Sequence[str], true: Mapping[str, float] | None = None
) -> Figure:
    """Some friction estimates of several results, one panel per name (Figs. 11-12)."""
    fig, axes = new_figure(len(names), sharex=True)
    for ax, name in zip(axes[:, 0], names, strict=True):
        for label, result in results.items():
            column = result.info["friction_names"].index(name)
            ax.plot(result.t, result.friction_estimate[:, column], label=label)
        if true and name in true:
            ax.axhline(true[name], color="k", ls="--", lw=0.8, label="true value")
        ax.set_ylabel(f"{name} estimate")
        _decorate(ax)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"Friction estimates (Fv [N m s/rad], Fc [N m]){_gains_of(results)}")
    return fig


def comparison(results: Mapping[str, Result]) -> Figure:
    """Errors of every joint and the torque norm of several results on shared time axes."""
    first = next(iter(results.values()))
    nv = first.error.shape[1]
    fig, axes = new_figure(nv + 1, sharex=True, height=1.9)
    for j in range(nv):
        name, unit = _joint_label(first, j)
        for label, result in results.items():
            axes[j, 0].plot(result.t, result.error[:, j], label=label)
        axes[j, 0].set_ylabel(f"{name}\nerror [{unit}]", fontsize="small")
        axes[j, 0].grid(alpha=0.3)
    for label, result in results.items():
        axes[nv, 0].plot(result.t, np.linalg.norm(result.tau, axis=1), label=label)
    axes[nv, 0].set_ylabel("‖τ‖ [N m]", fontsize="small")
    axes[nv, 0].set_xlabel("time [s]")
    axes[nv, 0].grid(alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize="small")
    fig.suptitle(f"Tracking errors and torque norm{_gains_of(results)}")
    return fig


def plot_result(result: Result, kind: str = "tracking", **kwargs) -> Figure:
    """One figure of one result: ``kind`` in tracking, errors, torques, parameters, friction,
    consistency.
    """
    kinds = {
        "tracking": lambda: tracking(result, **kwargs),
        "errors": lambda: errors({label_of(result): result}, **kwargs),
        "torques": lambda: torques(result),
        "parameters": lambda: estimates(result, "parameters", **kwargs),
        "friction": lambda: estimates(result, "friction", **kwargs),
        "consistency": lambda: consistency({label_of(result): result}),
    }
    if kind not in kinds:
        raise InputError(f"unknown plot kind {kind!r}; choose one of {sorted(kinds)}")
    return kinds[kind]()


def consistency(results: Mapping[str, Result]) -> Figure:
    """Per run: the smallest pseudo-inertia eigenvalue over the bodies (symlog; below 0 a
    body is physically inconsistent) and the largest relative parameter change.
    """
    fig, axes = new_figure(2, sharex=True)
    for label, result in results.items():
        eigen, change = result.pseudo_inertia_eigenvalue, result.relative_parameter_change
        if eigen is not None and eigen.shape[1]:
            axes[0, 0].plot(result.t, eigen.min(axis=1), label=label)
        if change is not None:
            axes[1, 0].plot(result.t, change, label=label)
    axes[0, 0].axhline(0.0, color="k", lw=0.8)
    axes[0, 0].set_yscale("symlog", linthresh=1e-6)
    axes[0, 0].set_ylabel("min eig J [kg m²]")
    axes[1, 0].set_yscale("log")
    axes[1, 0].set_ylabel("max |Δθ_i| / l_i")
    axes[1, 0].set_xlabel("time [s]")
    for ax in axes[:, 0]:
        _decorate(ax)
    fig.suptitle(f"Physical consistency and parameter change{_gains_of(results)}")
    return fig


def convergence(results: Mapping[str, Result]) -> Figure:
    """Per run with convergence diagnostics (:mod:`pinadapt.sim.convergence`): the relative
    base-parameter error, the windowed excitation level and the prediction error over time
    (log scales; a run whose parametrisation has no base coordinates shows its excitation
    only).
    """
    fig, axes = new_figure(3, 1, height=2.4, sharex=True)
    error_ax, excitation_ax, prediction_ax = axes[:, 0]
    floor = 1e-12  # log axes: zero shown at the floor
    for label, result in results.items():
        if result.excitation is None:
            continue
        if result.relative_error_base is not None:
            error_ax.semilogy(result.t, np.maximum(result.relative_error_base, floor), label=label)
        if len(result.excitation):
            excitation_ax.semilogy(
                result.excitation_time,
                np.maximum(result.excitation, floor),
                "o-",
                markersize=3,
                label=label,
            )
        if result.prediction_error is not None:
            prediction = np.maximum(result.prediction_error, floor)
            prediction_ax.semilogy(result.t, prediction, label=label)
    error_ax.set_ylabel("||π_b^ - π_b|| / ||π_b||")
    excitation_ax.set_ylabel("min eig of window\nΣ W_b'W_b dt [s]")
    prediction_ax.set_ylabel("||τ_f - W θ^|| [N m]")
    prediction_ax.set_xlabel("time [s]")
    for ax in axes[:, 0]:
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize="small")
    fig.suptitle(f"Do the estimates converge?{_gains_of(results)}")
    return fig


def save_figures(
    results: Mapping[str, Result],
    out: Path,
    friction_names: Sequence[str] = (),
    true_friction: Mapping[str, float] | None = None,
) -> list[Path]:
    """Write the standard set of PNGs for ``results`` into ``out``; returns the paths."""
    out.mkdir(parents=True, exist_ok=True)
    figures = {}
    for name, result in results.items():
        stem = file_stem(name)
        figures[f"tracking-{stem}"] = tracking(result)
        figures[f"torques-{stem}"] = torques(result)
        figures[f"parameter-estimates-{stem}"] = estimates(result, "parameters")
    figures["errors"] = errors(results)
    figures["error-norms"] = error_norms(results)
    figures["effort-integral"] = effort_integral(results)
    figures["comparison"] = comparison(results)
    if any(
        r.pseudo_inertia_eigenvalue is not None and r.pseudo_inertia_eigenvalue.shape[1]
        for r in results.values()
    ):
        figures["consistency"] = consistency(results)
    if any(r.excitation is not None for r in results.values()):
        figures["convergence"] = convergence(results)
    if friction_names:
        figures["friction-estimates"] = friction_comparison(results, friction_names, true_friction)
    paths = []
    for stem, fig in figures.items():
        path = save_png(fig, out / f"{stem}.png")
        paths.append(path)
    return paths


def sweep_figure(rows: Sequence[Mapping], measure: str = "error_rms_total"):
    """``measure`` of a sweep's rows against the first setting that varies (other than law),
    one line per law with the min-max band over the other settings; rows without the
    measure (runs that failed or stopped before it was defined) are left out.
    """
    # A row holds its settings first, then "status" and the measures.
    keys = list(dict.fromkeys(k for row in rows for k in list(row)[: list(row).index("status")]))
    varying = [k for k in keys if k != "law" and len({str(r.get(k)) for r in rows}) > 1]
    fig, axes = new_figure(1, height=3.4)
    ax = axes[0, 0]
    laws = list(dict.fromkeys(r["law"] for r in rows))
    x_key = varying[0] if varying else None
    drawn = 0
    for i, law in enumerate(laws):
        mine = [r for r in rows if r["law"] == law and r.get(measure) is not None]
        xs = sorted({r[x_key] for r in mine}) if x_key else ([0] if mine else [])
        values = [[r[measure] for r in mine if x_key is None or r[x_key] == x] for x in xs]
        if not xs:
            continue
        drawn += len(mine)
        mean = [np.mean(v) for v in values]
        ax.plot(xs, mean, "o-", color=f"C{i}", label=law)
        ax.fill_between(
            xs, [min(v) for v in values], [max(v) for v in values], color=f"C{i}", alpha=0.2
        )
    ax.set_xlabel(x_key or "case")
    ax.set_ylabel(measure.replace("_", " "))
    if drawn:
        ax.set_yscale("log")
        ax.legend()
    else:
        ax.text(0.5, 0.5, f"no run defined {measure}", ha="center", transform=ax.transAxes)
    ax.grid(alpha=0.3, which="both")
    others = ", ".join(varying[1:]) or "nothing else"
    fig.suptitle(f"{measure} over {drawn} of {len(rows)} runs (band: min-max over {others})")
    return fig
