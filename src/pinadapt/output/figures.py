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


def _title(fig, text: str) -> None:
    """The figure's title, wrapped to its width."""
    import textwrap

    fig.suptitle(textwrap.fill(text, max(40, int(fig.get_figwidth() * 11))))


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
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize=fontsize, ncol=ncol)


#: The run without adaptation: drawn first, in grey, so that the laws are seen over it.
BASELINE = "none"
#: (line style, width) of the 1st, 2nd, ... law: told apart without colour, and a later
#: (thinner, broken) line never hides an earlier one.
LINES = (("-", 2.4), ("--", 1.8), (":", 2.0), ("-.", 1.4), ((0, (5, 1, 1, 1)), 1.2))


def law_styles(labels: Sequence[str]) -> dict[str, dict]:
    """Matplotlib keyword arguments per law: the baseline grey and solid, each other law its
    own colour and :data:`LINES` entry, in the order given.
    """
    styles, k = {}, 0
    for label in labels:
        if label == BASELINE:
            styles[label] = {"color": "0.55", "ls": "-", "lw": 1.3, "zorder": 1}
            continue
        ls, lw = LINES[k % len(LINES)]
        styles[label] = {"color": f"C{k % 10}", "ls": ls, "lw": lw, "zorder": 2 + k}
        k += 1
    return styles


def _in_drawing_order(results: Mapping[str, Result]) -> list[tuple[str, Result, dict]]:
    """(label, result, style) with the baseline first."""
    styles = law_styles(list(results))
    order = sorted(results, key=lambda label: label != BASELINE)
    return [(label, results[label], styles[label]) for label in order]


def _events(ax, results: Mapping[str, Result], label: bool) -> None:
    """Mark on a time axis what happened: each payload's arrival, each run's stop."""
    first = next(iter(results.values()))
    for payload in first.info.get("payloads") or ():
        ax.axvline(payload["time"], color="k", ls=(0, (2, 2)), lw=0.9, zorder=0)
        if label:
            ax.annotate(
                f"payload {payload['mass']:.3g} kg",
                (payload["time"], 1.0),
                xycoords=("data", "axes fraction"),
                xytext=(3, -3),
                textcoords="offset points",
                va="top",
                fontsize="x-small",
            )
    styles = law_styles(list(results))
    for name, result in results.items():
        if not result.completed and result.stopped_at is not None:
            ax.axvline(result.stopped_at, color=styles[name]["color"], lw=1.0, zorder=0)
            if label:
                ax.annotate(
                    f"{name} stopped at {result.stopped_at:.3g} s",
                    (result.stopped_at, 0.0),
                    xycoords=("data", "axes fraction"),
                    xytext=(-3, 3),
                    textcoords="offset points",
                    ha="right",
                    fontsize="x-small",
                    color=styles[name]["color"],
                )


def _robust_limits(ax, series: Sequence[tuple[Result, np.ndarray]]) -> None:
    """y-limits from every curve but the last tenth of a run that stopped (a divergence
    would flatten the others); what leaves the limits is clipped.
    """
    kept = []
    for result, values in series:
        values = np.asarray(values, dtype=float)
        if not result.completed:
            values = values[: max(1, int(0.9 * len(values)))]
        kept.append(values[np.isfinite(values)])
    if not any(v.size for v in kept):
        return
    low = min(float(v.min()) for v in kept if v.size)
    high = max(float(v.max()) for v in kept if v.size)
    if any(not r.completed for r, _ in series) and high > low:
        pad = 0.08 * (high - low)
        ax.set_ylim(low - pad, high + pad)


def _force_label(result: Result, joints: Sequence[int] | None = None) -> str:
    """The label of a joint effort: torque [N m], force [N] or both, as the joints are."""
    units = result.info.get("joint_units") or ["rad"] * result.tau.shape[1]
    kinds = {units[j] for j in (range(len(units)) if joints is None else joints)}
    if kinds == {"m"}:
        return "force [N]"
    return "torque [N m]" if "m" not in kinds else "torque [N m] / force [N]"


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
            ax.plot(result.t, result.q_des[:, j], "--", color="k", lw=1.0, label="desired")
            ax.plot(result.t, result.q[:, j], color="C0", lw=1.8, label="actual")
            ax.set_ylabel(f"{name} position [{unit}]")
        else:  # continuous joints: show the error-free reference as q_des - error
            ax.plot(result.t, result.error[:, j], label="q_des - q")
            ax.set_ylabel(f"{name} error [{unit}]")
        _events(ax, {label_of(result): result}, label=ax is axes[0, 0])
        _decorate(ax)
    axes[-1, 0].set_xlabel("time [s]")
    _title(fig, f"Desired and actual joint positions: {label_of(result)}")
    return fig


def errors(results: Mapping[str, Result], joints: Sequence[int] | None = None) -> Figure:
    """Tracking error q_des - q per joint, every result on shared axes (Figs. 5-6)."""
    first = next(iter(results.values()))
    joints = _joints(first, joints)
    fig, axes = new_figure(len(joints), sharex=True)
    for ax, j in zip(axes[:, 0], joints, strict=True):
        name, unit = _joint_label(first, j)
        for label, result, style in _in_drawing_order(results):
            ax.plot(result.t, result.error[:, j], label=label, **style)
        _robust_limits(ax, [(r, r.error[:, j]) for r in results.values()])
        _events(ax, results, label=ax is axes[0, 0])
        ax.set_ylabel(f"{name} error [{unit}]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize="small")
    axes[-1, 0].set_xlabel("time [s]")
    _title(fig, f"Tracking error q_des - q of each joint{_gains_of(results)}")
    return fig


def torques(result: Result) -> Figure:
    """Commanded torque of every joint over time (Fig. 10)."""
    fig, axes = new_figure(1)
    ax = axes[0, 0]
    for j in range(result.tau.shape[1]):
        name, unit = _joint_label(result, j)
        ax.plot(result.t, result.tau[:, j], label=name)
    _events(ax, {label_of(result): result}, label=True)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"commanded {_force_label(result)}")
    _decorate(ax, ncol=2)
    _title(fig, f"Commanded joint torques: {label_of(result)}")
    return fig


def effort_integral(results: Mapping[str, Result]) -> Figure:
    """integral_0^t tau' tau dt over time, every result (Fig. 9)."""
    fig, axes = new_figure(1)
    ax = axes[0, 0]
    for label, result, style in _in_drawing_order(results):
        ax.plot(result.t, effort_integral_series(result.t, result.tau), label=label, **style)
    _robust_limits(ax, [(r, effort_integral_series(r.t, r.tau)) for r in results.values()])
    _events(ax, results, label=True)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("control effort ∫ τᵀτ dt [N² m² s]")
    _decorate(ax)
    _title(fig, f"Control effort so far{_gains_of(results)}")
    return fig


def error_norms(results: Mapping[str, Result]) -> Figure:
    """The paper's sampled 2-norm of the error per joint, a group of bars per joint, one
    bar per law (Figs. 7-8).
    """
    first = next(iter(results.values()))
    joints = _joints(first, None)
    styles = law_styles(list(results))
    width = 0.8 / len(results)
    fig, axes = new_figure(
        1, height=3.4, width=min(14.0, max(6.0, 0.45 * len(joints) * len(results) + 2.0))
    )
    ax = axes[0, 0]
    for k, (label, result) in enumerate(results.items()):
        values = error_norm_sampled(result.error)
        ax.bar(
            np.arange(len(joints)) + (k - (len(results) - 1) / 2) * width,
            [values[j] for j in joints],
            width,
            color=styles[label]["color"],
            label=label,
        )
    names = [_joint_label(first, j)[0] for j in joints]
    ax.set_xticks(range(len(joints)), names, rotation=30 if len(joints) > 3 else 0, ha="right")
    units = {_joint_label(first, j)[1] for j in joints}
    ax.set_ylabel(f"sampled 2-norm of the error [{' or '.join(sorted(units))}]")
    if len(results) > 1:
        ax.legend(fontsize="small")
    ax.grid(alpha=0.3, axis="y")
    _title(
        fig, f"Tracking error per joint, sqrt(Σ_k q~(t_k)²): lower is better{_gains_of(results)}"
    )
    return fig


def estimates(
    result: Result,
    which: str = "parameters",
    names: Sequence[str] | None = None,
    true: Mapping[str, float] | None = None,
) -> Figure:
    """Estimates over time: ``which`` is ``"parameters"`` or ``"friction"``; ``names`` picks
    some (default: the up to 12 that move most); the true values are drawn dashed in the
    same colour (``true``, or the run's own record of the plant: a step at each payload).
    """
    if which not in ("parameters", "friction"):
        raise InputError(f"which must be 'parameters' or 'friction', got {which!r}")
    series = result.parameter_estimate if which == "parameters" else result.friction_estimate
    all_names = result.info.get(f"{'parameter' if which == 'parameters' else 'friction'}_names")
    all_names = all_names or [f"p{i}" for i in range(series.shape[1])]
    chosen = list(names) if names is not None else moving_most({"run": result}, which)
    truth = _truth(result, which)
    fig, axes = new_figure(1, height=3.6, width=9.0)
    ax = axes[0, 0]
    colors = _many_colors(len(chosen))
    for color, name in zip(colors, chosen, strict=True):
        i = all_names.index(name)
        ax.plot(result.t, series[:, i], color=color, lw=1.6, label=name)
        if true and name in true:
            ax.axhline(true[name], color=color, ls="--", lw=0.9)
        elif truth is not None:
            times, values = truth
            ax.step(times, values[:, i], where="post", color=color, ls="--", lw=0.9)
    _events(ax, {label_of(result): result}, label=True)
    ax.set_xlabel("time [s]")
    unit = "[kg, kg m, kg m²]" if which == "parameters" else "[N m s/rad (Fv), N m (Fc)]"
    ax.set_ylabel(f"estimate {unit}")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="x-small")
    total = series.shape[1]
    shown = f"{len(chosen)} of {total}" if len(chosen) < total else f"all {total}"
    dashed = ", true values dashed" if (true or truth is not None) else ""
    kind = "parameter" if which == "parameters" else "friction"
    _title(fig, f"{kind.capitalize()} estimates ({shown}{dashed}): {label_of(result)}")
    return fig


def moving_most(
    results: Mapping[str, Result], which: str = "parameters", count: int = 12
) -> list[str]:
    """The names of the (up to ``count``) estimates that move most in any of ``results``,
    in layout order: the same set for every law of a run.
    """
    first = next(iter(results.values()))
    key = "parameter" if which == "parameters" else "friction"
    names = first.info.get(f"{key}_names")
    movement = np.zeros(0)
    for result in results.values():
        series = result.parameter_estimate if which == "parameters" else result.friction_estimate
        series = np.asarray(series, dtype=float).reshape(len(series), -1)
        if len(series):
            moved = np.abs(series - series[:1]).max(axis=0)
            movement = moved if len(movement) == 0 else np.maximum(movement, moved)
    names = names or [f"p{i}" for i in range(len(movement))]
    order = np.argsort(movement)[::-1][: min(count, len(names))]
    return [names[i] for i in sorted(order)]


def _truth(result: Result, which: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(times, values (steps, n)) of the plant's true estimates the run recorded, the last
    step extended to the run's end; None where it recorded none.
    """
    if which == "friction":
        true = result.info.get("true_friction")
        if not true:
            return None
        return np.array([0.0, result.t[-1]]), np.array([true, true])
    steps = result.info.get("true_parameters")
    if not steps:
        return None
    steps = np.array(steps)
    end = float(result.t[-1]) if len(result.t) else 0.0
    times = np.append(steps[:, 0], end)
    return times, np.vstack([steps[:, 1:], steps[-1:, 1:]])


def _many_colors(count: int) -> list:
    """``count`` distinct colours (tab10, then tab20 beyond ten)."""
    from matplotlib import colormaps

    cmap = colormaps["tab10" if count <= 10 else "tab20"]
    return [cmap(i % cmap.N) for i in range(count)]


def friction_comparison(
    results: Mapping[str, Result], names: Sequence[str], true: Mapping[str, float] | None = None
) -> Figure:
    """Some friction estimates of several results, one panel per name (Figs. 11-12)."""
    fig, axes = new_figure(len(names), sharex=True)
    for ax, name in zip(axes[:, 0], names, strict=True):
        for label, result, style in _in_drawing_order(results):
            column = result.info["friction_names"].index(name)
            ax.plot(result.t, result.friction_estimate[:, column], label=label, **style)
        if true and name in true:
            ax.axhline(true[name], color="k", ls="--", lw=0.8, label="true value")
        unit = "N m s/rad" if name.endswith(".Fv") else "N m"
        ax.set_ylabel(f"{name} estimate [{unit}]")
        _events(ax, results, label=ax is axes[0, 0])
        _decorate(ax)
    axes[-1, 0].set_xlabel("time [s]")
    _title(fig, f"Friction estimates against the true values{_gains_of(results)}")
    return fig


def comparison(results: Mapping[str, Result]) -> Figure:
    """Errors of every joint and the torque norm of several results on shared time axes."""
    first = next(iter(results.values()))
    nv = first.error.shape[1]
    fig, axes = new_figure(nv + 1, sharex=True, height=1.9)
    drawn = _in_drawing_order(results)
    for j in range(nv):
        name, unit = _joint_label(first, j)
        for label, result, style in drawn:
            axes[j, 0].plot(result.t, result.error[:, j], label=label, **style)
        _robust_limits(axes[j, 0], [(r, r.error[:, j]) for r in results.values()])
        axes[j, 0].set_ylabel(f"{name}\nerror [{unit}]", fontsize="small")
        axes[j, 0].grid(alpha=0.3)
        _events(axes[j, 0], results, label=j == 0)
    for label, result, style in drawn:
        axes[nv, 0].plot(result.t, np.linalg.norm(result.tau, axis=1), label=label, **style)
    _robust_limits(axes[nv, 0], [(r, np.linalg.norm(r.tau, axis=1)) for r in results.values()])
    _events(axes[nv, 0], results, label=False)
    axes[nv, 0].set_ylabel(f"norm of the\n{_force_label(first)}", fontsize="small")
    axes[nv, 0].set_xlabel("time [s]")
    axes[nv, 0].grid(alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize="small")
    _title(fig, f"Tracking error of each joint, and the torque{_gains_of(results)}")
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
    """Per run: the smallest pseudo-inertia eigenvalue over the bodies (symlog; below 0 an
    estimated body is physically impossible) and the largest relative parameter change.
    A prior that is already inconsistent (a URDF whose own inertias are) is said in the
    title.
    """
    fig, axes = new_figure(2, sharex=True)
    inconsistent_prior = False
    for label, result, style in _in_drawing_order(results):
        eigen, change = result.pseudo_inertia_eigenvalue, result.relative_parameter_change
        if eigen is not None and eigen.shape[1]:
            axes[0, 0].plot(result.t, eigen.min(axis=1), label=label, **style)
            inconsistent_prior |= bool(len(eigen)) and float(eigen[0].min()) < 0
        if change is not None:
            positive = np.where(change > 0, change, np.nan)  # log axis: no change not drawn
            axes[1, 0].plot(result.t, positive, label=label, **style)
    axes[0, 0].axhline(0.0, color="k", lw=0.8)
    axes[0, 0].set_yscale("symlog", linthresh=1e-6)
    axes[0, 0].set_ylabel("least eigenvalue of the\nestimated bodies' J [kg m²]")
    axes[1, 0].set_yscale("log")
    axes[1, 0].set_ylabel("largest parameter change\n(in each one's own scale)")
    axes[1, 0].set_xlabel("time [s]")
    for ax in axes[:, 0]:
        _events(ax, results, label=ax is axes[0, 0])
        _decorate(ax)
    note = (
        "; the start is already inconsistent (the model's own inertias)"
        if inconsistent_prior
        else ""
    )
    _title(
        fig,
        f"Physical consistency (below 0: an impossible body) and parameter drift{note}"
        f"{_gains_of(results)}",
    )
    return fig


def convergence(results: Mapping[str, Result]) -> Figure:
    """Per run with convergence diagnostics (:mod:`pinadapt.sim.convergence`): the relative
    base-parameter error, the windowed excitation level and the prediction error over time
    (log scales, zeros not drawn; a run whose parametrisation has no base coordinates shows
    its excitation only).
    """
    fig, axes = new_figure(3, 1, height=2.4, sharex=True)
    error_ax, excitation_ax, prediction_ax = axes[:, 0]

    def positive(values):
        values = np.asarray(values, dtype=float)
        return np.where(values > 0, values, np.nan)

    for label, result, style in _in_drawing_order(results):
        if result.excitation is None:
            continue
        if result.relative_error_base is not None:
            error_ax.semilogy(result.t, positive(result.relative_error_base), label=label, **style)
        if len(result.excitation):
            excitation_ax.semilogy(
                result.excitation_time, positive(result.excitation), marker="o",
                markersize=3, label=label, **style,
            )  # fmt: skip
        if result.prediction_error is not None:
            prediction_ax.semilogy(
                result.t, positive(result.prediction_error), label=label, **style
            )
    low, high = error_ax.get_ylim()
    error_ax.set_ylim(max(low, 1e-4), max(high, 2e-4))  # an exact start is not the story
    error_ax.set_ylabel("base-parameter error\n(relative to the truth)")
    excitation_ax.set_ylabel("excitation of each\ntenth of the run [s]")
    prediction_ax.set_ylabel("torque prediction\nerror [N m]")
    prediction_ax.set_xlabel("time [s]")
    for ax in axes[:, 0]:
        _events(ax, results, label=ax is error_ax)
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize="small")
    _title(fig, f"Do the estimates learn the plant? Lower is better{_gains_of(results)}")
    return fig


def save_figures(
    results: Mapping[str, Result],
    out: Path,
    friction_names: Sequence[str] = (),
    true_friction: Mapping[str, float] | None = None,
) -> list[Path]:
    """Write the standard set of PNGs for ``results`` into ``out``; returns the paths. The
    run without adaptation (:data:`BASELINE`) is in every comparison, not in the per-law
    figures; every law's parameter figure shows the same parameters.
    """
    out.mkdir(parents=True, exist_ok=True)
    figures = {}
    adaptive = {name: r for name, r in results.items() if name != BASELINE} or results
    shown = moving_most(adaptive)
    for name, result in adaptive.items():
        stem = file_stem(name)
        figures[f"tracking-{stem}"] = tracking(result)
        figures[f"torques-{stem}"] = torques(result)
        figures[f"parameter-estimates-{stem}"] = estimates(result, "parameters", shown)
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
        ax.plot(xs, mean, "o-", color=f"C{i}", label=f"{law} (mean)" if varying[1:] else law)
        ax.fill_between(
            xs, [min(v) for v in values], [max(v) for v in values], color=f"C{i}", alpha=0.2
        )
    ax.set_xlabel(_setting_label(x_key) if x_key else "case")
    ax.set_ylabel(MEASURE_LABELS.get(measure, measure.replace("_", " ")))
    if drawn:
        ax.set_yscale("log")
        ax.legend()
    else:
        ax.text(0.5, 0.5, f"no run defined {measure}", ha="center", transform=ax.transAxes)
    ax.grid(alpha=0.3, which="both")
    others = ", ".join(varying[1:])
    over = f"; line: the mean, band: min to max over {others}" if others else ""
    _title(fig, f"{drawn} of {len(rows)} runs{over}")
    return fig


#: The y-label of a sweep's measure.
MEASURE_LABELS = {
    "error_rms_total": "RMS tracking error, root sum over joints [rad]",
    "max_abs_error_total": "largest tracking error, root sum over joints [rad]",
    "error_norm_sampled_total": "sampled 2-norm of the error, root sum over joints",
    "effort_norm_sampled_total": "sampled 2-norm of the torque, root sum over joints [N m]",
}


def _setting_label(key: str) -> str:
    """A sweep setting as an axis label, with its unit where the settings say it."""
    from ..studies.paper import PaperProtocol
    from ..studies.scenario import Scenario
    from ..studies.settings import fields_of

    for settings in (Scenario, PaperProtocol):
        for field in fields_of(settings):
            if field.name == key:
                unit = field.metadata.get("unit")
                return f"{key.replace('_', ' ')} [{unit}]" if unit else key.replace("_", " ")
    return key.replace("_", " ")
