"""Batch studies: many runs (gain sweeps, Monte Carlo over payloads, friction, noise seeds)
in parallel on the local cores, gathered in one table and one figure.

A sweep is a grid: every combination of the listed values is one case. A case is a plain
dict of settings, so it crosses process boundaries; :func:`run_case` turns it into a run
and a row of measures.
"""

from __future__ import annotations

import csv
import itertools
import os
import time
from collections.abc import Iterable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from functools import lru_cache
from pathlib import Path

import numpy as np

from .errors import InputError, MissingExtraError

#: Settings a case may carry, with their defaults (None: the study's own default).
CASE_KEYS = {
    "robot": None,  # None: the paper's study on two_link; else a robot source
    "law": "exponential",
    "K": None,
    "Lambda": None,
    "payload_mass": None,
    "friction_scale": 1.0,
    "mass_scale": 1.0,
    "noise_position": 0.0,
    "noise_velocity": 0.0,
    "seed": 0,
    "duration": None,
}


def grid(**values: Sequence | object) -> list[dict]:
    """Every combination of the given values (a scalar counts as one value).

    >>> grid(law=["exponential", "slotine-li"], K=[10, 105])  # 4 cases
    """
    unknown = sorted(set(values) - set(CASE_KEYS))
    if unknown:
        raise InputError(f"unknown sweep settings {unknown}; known: {sorted(CASE_KEYS)}")
    axes = {
        k: list(v) if isinstance(v, list | tuple | np.ndarray) else [v] for k, v in values.items()
    }
    return [dict(zip(axes, combo, strict=True)) for combo in itertools.product(*axes.values())]


@lru_cache(maxsize=8)
def _robot(source: str):
    from .robot import load_robot

    return load_robot(source)


def run_case(case: Mapping) -> dict:
    """Run one case and return its row: the settings, status, measures per joint, wall time.

    A case without ``robot`` runs the paper's protocol (two_link, 6-parameter regressor);
    with ``robot`` it runs :class:`~pinadapt.scenario.Scenario` defaults on that robot.
    """
    settings = dict(CASE_KEYS) | dict(case)
    start = time.perf_counter()
    result = _simulate(settings)
    row = {k: settings[k] for k in CASE_KEYS}
    row["status"] = "completed" if result.completed else f"stopped at {result.stopped_at:.4g} s"
    row["message"] = result.message
    for measure, values in result.metrics().items():
        if isinstance(values, list):
            row |= {f"{measure}_{j + 1}": v for j, v in enumerate(values)}
            row[f"{measure}_total"] = float(np.sqrt(np.sum(np.square(values))))
        else:
            row[measure] = values
    row["wall_time_s"] = time.perf_counter() - start
    return row


def _simulate(s: dict):
    from .simulate import MeasurementNoise

    noise = None
    if s["noise_position"] > 0 or s["noise_velocity"] > 0:
        noise = MeasurementNoise(s["noise_position"], s["noise_velocity"], int(s["seed"]))
    if s["robot"] is None:
        from .paper_study import PaperProtocol, run_paper_case

        protocol = PaperProtocol()
        changes = {k: s[k] for k in ("K", "Lambda", "payload_mass", "duration") if s[k] is not None}
        protocol = replace(protocol, **changes)
        scale = float(s["friction_scale"])
        protocol = replace(
            protocol,
            viscous=tuple(scale * v for v in protocol.viscous),
            coulomb=tuple(scale * c for c in protocol.coulomb),
        )
        return run_paper_case(s["law"], protocol=protocol, noise=noise)
    from .scenario import Scenario, run

    scenario = Scenario(
        mass_scale=float(s["mass_scale"]),
        friction_scale=float(s["friction_scale"]),
        noise_position=float(s["noise_position"]),
        noise_velocity=float(s["noise_velocity"]),
        seed=int(s["seed"]),
        **{k: s[k] for k in ("K", "Lambda", "payload_mass", "duration") if s[k] is not None},
    )
    results, _ = run(_robot(str(s["robot"])), [s["law"]], scenario)
    return next(iter(results.values()))


def sweep(
    cases: Iterable[Mapping], workers: int | None = None, progress: bool = True
) -> list[dict]:
    """Run every case, ``workers`` processes at a time (default: the cores), in order.

    Args:
        cases: dicts of settings (see :data:`CASE_KEYS` and :func:`grid`).
        workers: processes; 1 runs in this process.
        progress: show a tqdm progress bar (extra ``sweep``).

    Returns:
        One row per case, in the order of ``cases``.

    """
    cases = [dict(c) for c in cases]
    for case in cases:
        unknown = sorted(set(case) - set(CASE_KEYS))
        if unknown:
            raise InputError(f"unknown sweep settings {unknown}; known: {sorted(CASE_KEYS)}")
    workers = workers or os.cpu_count() or 1
    bar = _progress_bar(len(cases)) if progress else None
    rows: list[dict] = []
    try:
        if workers == 1:
            for case in cases:
                rows.append(run_case(case))
                if bar is not None:
                    bar.update()
        else:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                for row in pool.map(run_case, cases):
                    rows.append(row)
                    if bar is not None:
                        bar.update()
    finally:
        if bar is not None:
            bar.close()
    return rows


def _progress_bar(total: int):
    try:
        from tqdm import tqdm
    except ImportError as err:
        raise MissingExtraError(
            "tqdm", "sweep", "or run without a progress bar: --no-progress"
        ) from err
    return tqdm(total=total, unit="run", desc="sweep")


def write_csv(rows: Sequence[Mapping], path: Path) -> Path:
    """All rows in one CSV table (columns: the union of the rows' keys, first-seen order)."""
    columns = list(dict.fromkeys(key for row in rows for key in row))
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
    return path


def summary_figure(rows: Sequence[Mapping], measure: str = "error_rms_total"):
    """``measure`` against the first setting that varies (other than law), one line per law
    with the min-max band over the other settings.
    """
    from .plots import new_figure

    varying = [k for k in CASE_KEYS if k != "law" and len({str(r[k]) for r in rows}) > 1]
    fig, axes = new_figure(1, height=3.4)
    ax = axes[0, 0]
    laws = list(dict.fromkeys(r["law"] for r in rows))
    x_key = varying[0] if varying else None
    for i, law in enumerate(laws):
        mine = [r for r in rows if r["law"] == law]
        xs = sorted({r[x_key] for r in mine}) if x_key else [0]
        values = [[r[measure] for r in mine if x_key is None or r[x_key] == x] for x in xs]
        mean = [np.mean(v) for v in values]
        ax.plot(xs, mean, "o-", color=f"C{i}", label=law)
        ax.fill_between(
            xs, [min(v) for v in values], [max(v) for v in values], color=f"C{i}", alpha=0.2
        )
    ax.set_xlabel(x_key or "case")
    ax.set_ylabel(measure.replace("_", " "))
    ax.set_yscale("log")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    others = ", ".join(varying[1:]) or "nothing else"
    fig.suptitle(f"{measure} over {len(rows)} runs (band: min-max over {others})")
    return fig
