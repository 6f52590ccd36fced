"""What ``pinadapt run`` says on the console: a one-line header, progress on long runs, a
summary per law against no adaptation, and the files it wrote.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

#: The law that is the floor every adaptive law must beat.
BASELINE = "none"
#: Seconds between two progress lines (when no progress bar is drawn).
PROGRESS_EVERY = 10.0


def header(
    robot: Any, laws: Sequence[str], scenario: Any, settings: Mapping[str, Any], out: Path | None
) -> str:
    """One line: the robot, the laws, the scenario in a few words, where the settings are."""
    payload = (
        f"a {settings['payload_mass']:.3g} kg payload on {settings['payload_link']} at "
        f"{settings['payload_time']:.3g} s"
        if settings.get("payload_link")
        else "no payload"
    )
    if scenario.viscous is not None or scenario.coulomb is not None:
        friction = "the friction given"
    elif settings["friction"] == "scaled":
        friction = "friction 0.5 M_ii viscous + 1.0 M_ii Coulomb"
    else:
        friction = "the URDF's friction"
    extra = []
    if settings.get("mass_scale", 1.0) != 1.0:
        extra.append(f"true inertias x {settings['mass_scale']:g}")
    if settings.get("noise_position") or settings.get("noise_velocity"):
        extra.append("measurement noise")
    if settings.get("disturbance"):
        extra.append("a disturbance")
    where = f"; every setting in {out / 'metrics.json'}" if out is not None else ""
    study = "the drift study, " if settings.get("gains_designed_on") else ""
    return (
        f"{robot.name} ({robot.nv} joints): {', '.join(laws)}; {study}{settings['duration']:g} s"
        f" of {settings['trajectory']}, {payload}, {', '.join([friction, *extra])}{where}"
    )


def summary(results: Mapping[str, Any], settings: Mapping[str, Any], baseline: str | None) -> str:
    """A table, one row per law: the error (sum over joints of the sampled 2-norm of q~),
    its ratio to no adaptation's, the worst joint, the margins, how consistent the
    estimates stayed, and how the run ended; then one sentence on what adaptation did.
    """
    totals = {name: _total(result.metrics()) for name, result in results.items()}
    # a run that stopped early has an error over part of the motion: not compared
    completed = {name for name, result in results.items() if result.completed}
    reference = totals.get(baseline) if baseline in completed else None
    head = ["law", "error", *(["vs none"] if reference else []), "max |q~| [rad]"]
    head += ["rho_K / mu", "consistent", "result"]
    rows = [head]
    for name, result in results.items():
        metrics, total = result.metrics(), totals[name]
        worst = metrics["max_abs_error"]
        if worst is None or None in worst:
            worst_cell = "-"
        else:
            j = max(range(len(worst)), key=worst.__getitem__)
            worst_cell = f"{worst[j]:.4g} ({result.info['joint_names'][j]})"
        margins = settings["margins"][name]
        rho = "-" if margins["rho_K"] is None or name == BASELINE else f"{margins['rho_K']:.2g}"
        consistent = metrics.get("consistent_fraction")
        ratio = "-"
        if total is not None and reference is not None and name in completed:
            ratio = f"{total / reference:.2f}"
        rows.append(
            [
                name,
                "-" if total is None else f"{total:.4g}",
                *([ratio] if reference else []),
                worst_cell,
                f"{rho} / {margins['mu']:.2g}",
                "-" if consistent is None else f"{consistent:.0%}",
                "completed"
                if result.completed
                else f"stopped at {result.stopped_at:.4g} s: {result.message}",
            ]
        )
    widths = [max(len(row[i]) for row in rows) for i in range(len(head) - 1)]
    lines = [
        "  ".join(c.ljust(w) for c, w in zip(row[:-1], widths, strict=True)) + "  " + row[-1]
        for row in rows
    ]
    lines.append(
        "error: the sum over joints of the sampled 2-norm of q_des - q [rad] (the paper's "
        '"2 norm")' + ("; vs none: its ratio to no adaptation's" if reference else "")
    )
    adaptive = {
        n: t for n, t in totals.items() if n != baseline and t is not None and n in completed
    }
    if reference and not adaptive and len(results) > 1:
        lines.append("no adaptive law completed the run: nothing to compare")
    elif reference and adaptive:
        best = min(adaptive, key=adaptive.__getitem__)
        ratio_best = adaptive[best] / reference
        lines.append(
            f"adaptation helped: {best}'s error is {ratio_best:.2f} of no adaptation's "
            f"({1 / ratio_best:.3g} times lower)"
            if ratio_best < 1
            else f"adaptation did not help: the best law, {best}, has {ratio_best:.2f} times "
            "no adaptation's error"
        )
    return "\n".join(line.rstrip() for line in lines)


def _total(metrics: Mapping[str, Any]) -> float | None:
    """The sum over joints of the sampled error norm, or None when it is undefined."""
    norms = metrics["error_norm_sampled"]
    return None if norms is None or None in norms else float(sum(norms))


def written(out: Path, paths: Sequence[Path]) -> str:
    """One line naming the files written into ``out``, figures grouped by kind."""
    names = sorted(p.name for p in paths)
    figures = [n for n in names if n.endswith(".png")]
    others = [n for n in names if not n.endswith(".png")]
    text = f"wrote {out}/: {', '.join(others)}"
    if figures:
        text += f"; {len(figures)} figures: {', '.join(figures)}"
    return text


class Progress:
    """Progress of each law's run on stderr: a tqdm bar on a terminal when tqdm is
    installed, else a line when a law starts (runs of at least ``announced`` simulated
    seconds) and at most every :data:`PROGRESS_EVERY` seconds after.
    """

    def __init__(self, duration: float, announced: float):
        self.duration, self.announced = duration, announced
        self.bar: Any = None
        self.last = 0.0
        self.label = ""

    def start(self, label: str) -> None:
        """A law starts its periods."""
        self.close()
        self.label, self.last = label, time.monotonic()
        if self.duration < self.announced:
            return
        print(f"pinadapt: running law {label} ({self.duration:g} s)", file=sys.stderr)
        if sys.stderr.isatty():
            try:
                from tqdm import tqdm
            except ImportError:
                return
            self.bar = tqdm(total=self.duration, desc=label, unit="s", leave=False)

    def update(self, label: str, t: float) -> None:
        """The law ``label`` reached time ``t`` [s]."""
        if self.duration < self.announced:
            return
        if self.bar is not None:
            self.bar.update(t - self.bar.n)
        elif time.monotonic() - self.last >= PROGRESS_EVERY:
            self.last = time.monotonic()
            print(
                f"pinadapt: law {label} at t = {t:.3g} s of {self.duration:g} s",
                file=sys.stderr,
                flush=True,
            )

    def close(self) -> None:
        """Remove the bar, if any."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None
