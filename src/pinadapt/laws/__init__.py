"""Estimation laws: how the parameter estimate moves with u = Y' sigma.

One file per law; each registers itself (see :mod:`pinadapt.laws.law` and
``CONTRIBUTING.md``, "adding a law"). :func:`make_law` builds one by name with options,
:func:`describe_laws` lists them for ``pinadapt laws``.
"""

from __future__ import annotations

from typing import Any

from ..errors import InputError
from .barrier import BarrierLaw
from .barrier_natural import BarrierNaturalLaw
from .composite import CompositeLaw
from .exponential import ExponentialLaw, PrintedExponentialLaw
from .fixed import FixedLaw
from .law import (
    REGISTRY,
    AdaptationScaling,
    EstimationLaw,
    LawOption,
    ParameterLayout,
    register,
)
from .natural import NaturalLaw
from .robust import DeadZoneLaw, LeakLaw, Modifier, ProjectionLaw
from .slotine_li import SlotineLiLaw
from .stacked import StackedLaw, stack

__all__ = [
    "REGISTRY",
    "AdaptationScaling",
    "BarrierLaw",
    "BarrierNaturalLaw",
    "CompositeLaw",
    "DeadZoneLaw",
    "EstimationLaw",
    "ExponentialLaw",
    "FixedLaw",
    "LawOption",
    "LeakLaw",
    "Modifier",
    "NaturalLaw",
    "ParameterLayout",
    "PrintedExponentialLaw",
    "ProjectionLaw",
    "SlotineLiLaw",
    "StackedLaw",
    "accepted_options",
    "describe_laws",
    "make_law",
    "parse_spec",
    "register",
    "stack",
]


def accepted_options(name: str, base: object = None) -> list[LawOption]:
    """The options the law ``name`` takes: its own, and for a modifier its ``base`` law's
    (default the modifier's default base).
    """
    if name not in REGISTRY:
        raise InputError(f"unknown law {name!r}; choose one of {list(REGISTRY)}")
    accepted = list(REGISTRY[name].options)
    if getattr(REGISTRY[name], "forwards_options", False):
        if base is None:
            base = next(o.default for o in accepted if o.name == "base")
        if base in REGISTRY:
            accepted += list(REGISTRY[str(base)].options)
    return accepted


def parse_spec(spec: str, shared: dict[str, Any] | None = None) -> tuple[str, dict[str, Any]]:
    """The law name and options of ``NAME[:OPTION=VALUE...]`` (``slotine-li:gamma=0.5``):
    a numeric option's value is a number or a comma-separated list of numbers (a vector),
    a textual one (``units``, ``base``) is kept as text. ``shared`` options are added where
    the law takes them; the spec's own win.

    Raises:
        InputError: an unknown law, a pair that is not OPTION=VALUE, a number that is not.

    """
    name, *pairs = str(spec).split(":")
    given = dict(pair.partition("=")[::2] for pair in pairs)
    accepted = accepted_options(name, given.get("base", (shared or {}).get("base")))
    takes = {option.name for option in accepted}
    options = {k: v for k, v in (shared or {}).items() if k in takes}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep:
            raise InputError(f"law option {pair!r} of {spec!r} must be OPTION=VALUE")
        textual = any(o.name == key and isinstance(o.default, str) for o in accepted)
        if textual:
            options[key] = value
            continue
        try:
            numbers = [float(v) for v in value.split(",")]
        except ValueError:
            raise InputError(
                f"law option {key} of {spec!r}: not a number or comma-separated numbers: {value!r}"
            ) from None
        options[key] = numbers[0] if len(numbers) == 1 else numbers
    return name, options


def make_law(law: str | EstimationLaw, **options: Any) -> EstimationLaw:
    """A law object from its registered name (or a ``NAME:OPTION=VALUE`` spec, see
    :func:`parse_spec`) and options, or ``law`` itself when it is one.

    A modifier (:mod:`pinadapt.laws.robust`) passes the options that are not its own to its
    ``base`` law, which checks them.

    Raises:
        InputError: an unknown name or option (the message lists the valid ones).

    """
    if isinstance(law, EstimationLaw):
        if options:
            raise InputError(f"options {sorted(options)} given with a law object")
        return law
    if isinstance(law, str) and ":" in law:
        law, given = parse_spec(law)
        options = given | options
    cls = REGISTRY.get(law) if isinstance(law, str) else None
    if cls is None:
        raise InputError(f"unknown law {law!r}; choose one of {list(REGISTRY)} or an EstimationLaw")
    known = [option.name for option in cls.options]
    unknown = sorted(set(options) - set(known))
    if unknown and not getattr(cls, "forwards_options", False):
        raise InputError(f"law {law!r} has no option {unknown}; its options: {known}")
    return cls(**options)


def describe_laws() -> list[dict[str, Any]]:
    """Every registered law as a JSON-ready dict: name, summary, bounded,
    physically_consistent, and options (name, default, unit, help).
    """
    return [
        {
            "name": cls.name,
            "summary": cls.summary,
            "bounded": cls.bounded,
            "physically_consistent": cls.physically_consistent,
            "options": [
                {"name": o.name, "default": o.default, "unit": o.unit, "help": o.help}
                for o in cls.options
            ],
        }
        for cls in REGISTRY.values()
    ]
