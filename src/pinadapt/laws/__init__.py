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
    "describe_laws",
    "make_law",
    "register",
    "stack",
]


def make_law(law: str | EstimationLaw, **options: Any) -> EstimationLaw:
    """A law object from its registered name and options, or ``law`` itself when it is one.

    A modifier (:mod:`pinadapt.laws.robust`) passes the options that are not its own to its
    ``base`` law, which checks them.

    Raises:
        InputError: an unknown name or option (the message lists the valid ones).

    """
    if isinstance(law, EstimationLaw):
        if options:
            raise InputError(f"options {sorted(options)} given with a law object")
        return law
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
