"""``python -m pinadapt``: the same as the ``pinadapt`` command."""

import sys

from .cli import main

sys.exit(main())
