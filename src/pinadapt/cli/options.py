"""Command-line options derived from the registries and the settings dataclasses.

Nothing here lists a default, a law or a choice by hand: settings come from the fields of
:class:`~pinadapt.studies.scenario.Scenario` (or the paper's protocol), laws and their
options from :data:`pinadapt.laws.REGISTRY`.
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

from ..errors import InputError
from ..laws import REGISTRY, EstimationLaw, make_law
from ..studies.settings import fields_of


def numbers(text: str) -> float | list[float]:
    """A number, or a comma-separated list of numbers (a per-joint vector)."""
    values = number_list(text)
    return values[0] if len(values) == 1 else values


def number_list(text: str) -> list[float]:
    """A comma-separated list of numbers."""
    try:
        return [float(v) for v in text.split(",")]
    except ValueError as err:
        raise argparse.ArgumentTypeError(
            f"not a number or comma-separated numbers: {text!r}"
        ) from err


def option_name(field_name: str) -> str:
    """``--payload-mass`` for ``payload_mass`` (``--K``, ``--Lambda`` keep their case)."""
    return "--" + field_name.replace("_", "-")


def _value_type(field: dataclasses.Field):
    meta = field.metadata
    if meta.get("choices") or "str" in str(field.type):
        return str
    if meta.get("vector"):
        return numbers
    return int if str(field.type) == "int" else float


def _help(field: dataclasses.Field, default: object = dataclasses.MISSING) -> str:
    meta = field.metadata
    unit = f" [{meta['unit']}]" if meta.get("unit") else ""
    default = field.default if default is dataclasses.MISSING else default
    shown = (
        (meta.get("default_text") or "derived from the robot") if default is None else f"{default}"
    )
    return f"{meta['help']}{unit} (default {shown})".replace("%", "%%")


def add_settings(
    parser: argparse.ArgumentParser, settings: type, only: tuple[str, ...] | None = None
) -> None:
    """One option per command-line field of the dataclass ``settings`` (or of its fields
    named in ``only``), default None (the dataclass default applies when not given).
    """
    for field in fields_of(settings):
        if not field.metadata.get("cli", True) or (only is not None and field.name not in only):
            continue
        parser.add_argument(
            option_name(field.name),
            dest=field.name,
            type=_value_type(field),
            choices=field.metadata.get("choices"),
            default=None,
            help=_help(field),
        )


def add_grid_settings(parser: argparse.ArgumentParser, *studies: type, skip: tuple = ()) -> None:
    """One comma-separated-list option per field of any of ``studies`` (a grid axis)."""
    seen: dict[str, dataclasses.Field] = {}
    for settings in studies:
        for field in fields_of(settings):
            if field.metadata.get("cli", True) and field.name not in skip:
                seen.setdefault(field.name, field)
    for name, field in seen.items():
        kind = _value_type(field)
        parser.add_argument(
            option_name(name),
            dest=name,
            type=(lambda text: text.split(",")) if kind is str else number_list,
            default=None,
            help=field.metadata["help"]
            + (f" [{field.metadata['unit']}]" if field.metadata["unit"] else "")
            + ": comma-separated values",
        )


def given_settings(args: argparse.Namespace, settings: type) -> dict[str, Any]:
    """The fields of ``settings`` the user gave on the command line."""
    names = {f.name for f in fields_of(settings)}
    return {k: v for k, v in vars(args).items() if k in names and v is not None}


def law_options() -> dict[str, list[str]]:
    """Every law option name, with the laws that take it."""
    owners: dict[str, list[str]] = {}
    for cls in REGISTRY.values():
        for option in cls.options:
            owners.setdefault(option.name, []).append(cls.name)
    return owners


def add_law_arguments(parser: argparse.ArgumentParser, default: str) -> None:
    """``--law NAME[:option=value...]`` (repeatable) and one ``--<option>`` per law option."""
    parser.add_argument(
        "--law",
        action="append",
        metavar="NAME[:OPTION=VALUE...]",
        help=f"estimation law, one of {', '.join(REGISTRY)}; options after colons, e.g. "
        f"slotine-li:gamma=0.1; repeat to compare (default {default}; `pinadapt laws` lists them)",
    )
    for name, laws in law_options().items():
        first = next(o for cls in REGISTRY.values() for o in cls.options if o.name == name)
        unit = f" [{first.unit}]" if first.unit else ""
        parser.add_argument(
            option_name(name),
            dest=f"law_{name}",
            type=str if isinstance(first.default, str) else numbers,
            default=None,
            help=f"{first.help}{unit}, for every law of the run that takes it "
            f"({', '.join(laws)}; default {first.default})",
        )


def laws_from(args: argparse.Namespace, default: str) -> dict[str, EstimationLaw]:
    """The laws a command line asks for, by label (the text given to ``--law``)."""
    shared = {
        name: getattr(args, f"law_{name}")
        for name in law_options()
        if getattr(args, f"law_{name}", None) is not None
    }
    specs = args.law or [default]
    if len(set(specs)) != len(specs):
        raise InputError(f"the laws of a run must differ, got {specs}")
    laws = {}
    for spec in specs:
        name, *pairs = spec.split(":")
        if name not in REGISTRY:
            raise InputError(f"unknown law {name!r}; choose one of {list(REGISTRY)}")
        accepted = list(REGISTRY[name].options)
        if getattr(REGISTRY[name], "forwards_options", False):  # a modifier: its base's too
            given = dict(pair.partition("=")[::2] for pair in pairs)
            base = given.get("base", shared.get("base", "slotine-li"))
            if base in REGISTRY:
                accepted += list(REGISTRY[str(base)].options)
        takes = {o.name for o in accepted}
        options = {k: v for k, v in shared.items() if k in takes}
        for pair in pairs:
            key, sep, value = pair.partition("=")
            if not sep:
                raise InputError(f"law option {pair!r} of {spec!r} must be OPTION=VALUE")
            textual = any(o.name == key and isinstance(o.default, str) for o in accepted)
            try:
                options[key] = value if textual else numbers(value)
            except argparse.ArgumentTypeError as err:
                raise InputError(f"law option {key} of {spec!r}: {err}") from None
        laws[spec] = make_law(name, **options)
    return laws
