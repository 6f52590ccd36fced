"""The controller layer: :class:`AdaptiveController` (the only place where a regressor and a
law meet), its gains (:mod:`.gains`), the Python period's arithmetic (:mod:`.period`) and
its input checks and diagnoses (:mod:`.diagnostics`).
"""

from .adaptive import AdaptiveController
from .gains import InertiaScaledGain

__all__ = ["AdaptiveController", "InertiaScaledGain"]
