"""Batch studies as data: a grid of cases, each a plain dict of settings, and the row of
measures one case gives.

A case names a ``robot`` (None: the paper's study on two_link) and a ``law``; every other
key is a field of the study's settings dataclass, :class:`~pinadapt.studies.scenario.Scenario`
for a robot, :class:`~pinadapt.studies.paper.PaperProtocol` for the paper, with that
field's default when absent. Cases cross process boundaries, so they hold only plain values.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import fields
from functools import lru_cache
from typing import Any

import numpy as np

from ..errors import InputError
from ..laws import make_law
from ..validation import MAX_RUNS
from .paper import PaperProtocol, simulate_paper_case
from .scenario import Scenario, simulate_scenario
from .settings import with_changes

#: The keys of a case that are not settings of the study.
CASE_KEYS = ("robot", "law")
#: The ``robot`` of a row of the paper's study (its case has robot None).
PAPER_ROBOT = "two_link (the paper's study)"


def valid_keys(robot: object = None) -> list[str]:
    """The keys a case may carry: :data:`CASE_KEYS` and the fields of the study's settings
    (the paper's protocol when ``robot`` is None, else the robot scenario).
    """
    settings = PaperProtocol if robot is None else Scenario
    return [*CASE_KEYS, *(f.name for f in fields(settings))]


def check_case(case: Mapping) -> None:
    """Raise :class:`~pinadapt.errors.InputError` naming any key ``case`` may not carry, or
    a value its study refuses (the settings' own checks), before any run starts.
    """
    valid = valid_keys(case.get("robot"))
    unknown = sorted(set(case) - set(valid))
    if unknown:
        study = "the paper's study" if case.get("robot") is None else "a robot scenario"
        raise InputError(f"unknown sweep settings {unknown} for {study}; valid: {valid}")
    settings = PaperProtocol() if case.get("robot") is None else Scenario()
    with_changes(settings, {k: v for k, v in case.items() if k not in CASE_KEYS})  # values
    if case.get("law") is not None:
        make_law(case["law"])  # an unknown law or option, before any run


def grid(**values: Sequence | object) -> list[dict]:
    """Every combination of the given values (a scalar counts as one value).

    >>> grid(law=["exponential", "slotine-li"], K=[10, 105])  # 4 cases
    """
    axes = {
        k: list(v) if isinstance(v, list | tuple | np.ndarray) else [v] for k, v in values.items()
    }
    size = math.prod(len(axis) for axis in axes.values())
    if size > MAX_RUNS:
        raise InputError(f"the sweep grid has {size:,} runs, more than the {MAX_RUNS:,} allowed")
    cases = [dict(zip(axes, combo, strict=True)) for combo in itertools.product(*axes.values())]
    for case in cases:
        check_case(case)
    return cases


@lru_cache(maxsize=8)
def _robot(source: str):
    from ..model.loading import load_robot

    return load_robot(source)


def simulate_case(case: Mapping) -> dict:
    """Run one case and return its row: the case's settings, status, measures per joint
    (``<measure>_<joint name>``, and their root sum of squares, ``<measure>_total``), wall
    time. The law may be a spec with options (``slotine-li:gamma=2``).
    """
    check_case(case)
    settings: dict[str, Any] = {k: case.get(k) for k in CASE_KEYS} | dict(case)
    settings["law"] = settings["law"] or "exponential"
    start = time.perf_counter()
    changes = {k: v for k, v in case.items() if k not in CASE_KEYS}
    if settings["robot"] is None:
        protocol = with_changes(PaperProtocol(), changes, "sweep setting")
        result = simulate_paper_case(settings["law"], protocol=protocol)
    else:
        scenario = with_changes(Scenario(), changes, "sweep setting")
        results, _ = simulate_scenario(_robot(str(settings["robot"])), [settings["law"]], scenario)
        result = next(iter(results.values()))
    if result.interrupted:
        raise KeyboardInterrupt  # Ctrl-C: not a finished run, the sweep stops
    row = dict(settings)
    if row["robot"] is None:
        row["robot"] = PAPER_ROBOT
    row["status"] = "completed" if result.completed else f"stopped at {result.stopped_at:.4g} s"
    row["message"] = result.message
    joints = result.info["joint_names"]
    for measure, values in result.metrics().items():
        if isinstance(values, list):
            row |= {f"{measure}_{joint}": v for joint, v in zip(joints, values, strict=True)}
            defined = [v for v in values if v is not None]
            total = (
                float(np.sqrt(np.sum(np.square(defined)))) if len(defined) == len(values) else None
            )
            row[f"{measure}_total"] = total
        else:
            row[measure] = values
    row["wall_time_s"] = time.perf_counter() - start
    return row
