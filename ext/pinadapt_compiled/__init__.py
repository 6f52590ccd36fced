"""pinadapt's compiled control period (optional): see pinadapt.compiled.

The extension is tied to the exact Pinocchio it was built against (``pinocchio_version``);
import pinocchio before it. ``interface`` numbers its bindings: pinadapt uses an extension
whose interface is the one it expects.
"""

import pinocchio  # noqa: F401  (registers the Model converters the extension uses)

from ._period import Period, Rk4Plant, interface, pinocchio_version

__all__ = ["Period", "Rk4Plant", "interface", "pinocchio_version"]
