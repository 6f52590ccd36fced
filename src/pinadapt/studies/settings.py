"""Settings dataclasses with one home for each default, and the checks every study shares.

A study's settings are a frozen dataclass whose fields are made with :func:`setting`: the
default, a one-line help and the unit live on the field, and the command line
(:mod:`pinadapt.cli`) and the sweep grid (:mod:`pinadapt.studies.sweep`) are derived from
the fields, never written a second time.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from ..errors import InputError


def setting(
    default: Any,
    help: str,  # noqa: A002 - the argparse name
    unit: str = "",
    *,
    choices: tuple[str, ...] | None = None,
    vector: bool = False,
    cli: bool = True,
    default_text: str | None = None,
) -> Any:
    """A dataclass field carrying its help, unit and command-line form.

    Args:
        default: the default value (None: derived from the robot when the run is built).
        help: one line, shown by ``--help``.
        unit: the unit of the value, ``""`` when it has none.
        choices: the allowed strings, for a text setting.
        vector: a number or a per-joint list of numbers (``1,2,3`` on the command line).
        cli: whether ``pinadapt run`` offers it as an option.
        default_text: what a default of None means, for ``--help`` (default: "derived from
            the robot").

    """
    metadata = {
        "help": help,
        "unit": unit,
        "choices": choices,
        "vector": vector,
        "cli": cli,
        "default_text": default_text,
    }
    return dataclasses.field(default=default, metadata=metadata)


def fields_of(cls: type) -> list[dataclasses.Field]:
    """The settings (dataclass fields) of ``cls``, in order."""
    return list(dataclasses.fields(cls))


def with_changes(instance: Any, changes: dict[str, Any], what: str = "setting") -> Any:
    """A copy of the settings ``instance`` with ``changes``; an unknown key is an
    :class:`~pinadapt.errors.InputError` that lists the valid ones.
    """
    valid = [f.name for f in dataclasses.fields(instance)]
    unknown = sorted(set(changes) - set(valid))
    if unknown:
        raise InputError(f"unknown {what}s {unknown}; valid: {valid}")
    return dataclasses.replace(instance, **changes)
