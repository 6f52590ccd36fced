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
from ..laws import REGISTRY, EstimationLaw, make_law, parse_spec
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


def _help(field: dataclasses.Field) -> str:
    """The field's help, its unit and its default, each once."""
    meta = field.metadata
    unit = f" [{meta['unit']}]" if meta.get("unit") else ""
    if field.default is None:
        shown = meta.get("default_text") or "derived from the robot"
    elif meta.get("choices"):
        shown = str(field.default)
    else:
        shown = f"{field.default:g}" if isinstance(field.default, float) else f"{field.default}"
    return f"{meta['help']}{unit}; default {shown}".replace("%", "%%")


def _metavar(field: dataclasses.Field) -> str | None:
    """X for a number, X[,X...] for a per-joint vector, NAME for text (choices: argparse's)."""
    if field.metadata.get("choices"):
        return None
    if field.metadata.get("vector"):
        return "X[,X...]"
    return "NAME" if _value_type(field) is str else "X"


def add_settings(parser, settings: type, only: tuple[str, ...] | None = None) -> None:
    """One option per command-line field of the dataclass ``settings`` (or of its fields
    named in ``only``), default None (the dataclass default applies when not given), on
    ``parser`` (a parser or an argument group).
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
            metavar=_metavar(field),
            help=_help(field),
        )


def add_grid_settings(parser: argparse.ArgumentParser, *studies: type, skip: tuple = ()) -> None:
    """One comma-separated-list option per field of any of ``studies`` (a grid axis); a
    field two studies both have, with different meanings, says both.
    """
    seen: dict[str, list[tuple[type, dataclasses.Field]]] = {}
    for settings in studies:
        for field in fields_of(settings):
            if field.metadata.get("cli", True) and field.name not in skip:
                seen.setdefault(field.name, []).append((settings, field))
    for name, owners in seen.items():
        texts = []
        for settings, field in owners:
            unit = f" [{field.metadata['unit']}]" if field.metadata["unit"] else ""
            texts.append(
                (
                    STUDY_NAMES.get(settings.__name__, settings.__name__),
                    f"{field.metadata['help']}{unit}",
                )
            )
        if len({text for _, text in texts}) == 1:
            described = texts[0][1]
        else:
            described = "; ".join(f"{study}: {text}" for study, text in texts)
        kind = _value_type(owners[0][1])
        parser.add_argument(
            option_name(name),
            dest=name,
            type=(lambda text: text.split(",")) if kind is str else number_list,
            default=None,
            metavar="V[,V...]",
            help=f"{described}; comma-separated values".replace("%", "%%"),
        )


#: How ``--help`` names the study of a settings dataclass.
STUDY_NAMES = {"PaperProtocol": "paper", "Scenario": "--robot"}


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


def add_law_arguments(parser, default: str, options=None) -> None:
    """``--law NAME[:option=value...]`` (repeatable) on ``parser``, and one ``--<option>``
    per law option on ``options`` (a group; default ``parser``), which sets that option of
    every chosen law that takes it (its default is each law's own: ``pinadapt laws``).
    """
    parser.add_argument(
        "--law",
        action="append",
        metavar="NAME[:OPTION=VALUE...]",
        help=f"estimation law, repeat to compare: {', '.join(REGISTRY)}; options after "
        f"colons, e.g. slotine-li:gamma=0.1 (`pinadapt laws` lists them); default {default}",
    )
    for name, laws in law_options().items():
        first = next(o for cls in REGISTRY.values() for o in cls.options if o.name == name)
        unit = f" [{first.unit}]" if first.unit and first.unit != "1" else ""
        (options or parser).add_argument(
            option_name(name),
            dest=f"law_{name}",
            type=str if isinstance(first.default, str) else numbers,
            default=None,
            metavar="NAME" if isinstance(first.default, str) else "X",
            help=f"{first.help}{unit} ({', '.join(laws)})",
        )


def laws_from(args: argparse.Namespace, default: str) -> dict[str, EstimationLaw]:
    """The laws a command line asks for, by label (the text given to ``--law``); an option
    flag (``--gamma``) that none of them takes is an error naming the laws that take it.
    """
    shared = {
        name: getattr(args, f"law_{name}")
        for name in law_options()
        if getattr(args, f"law_{name}", None) is not None
    }
    specs = args.law or default.split(",")
    if len(set(specs)) != len(specs):
        raise InputError(f"the laws of a run must differ, got {specs}")
    unused = set(shared)
    laws = {}
    for spec in specs:
        name, options = parse_spec(spec, shared)
        unused -= set(options)
        laws[spec] = make_law(name, **options)
    for name in sorted(unused):
        raise InputError(
            f"{option_name(name)} is an option of {', '.join(law_options()[name])}; "
            f"none of this run's laws ({', '.join(specs)}) takes it"
        )
    return laws
