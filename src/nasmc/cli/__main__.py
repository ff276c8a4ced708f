"""``python -m nasmc.cli``: the ``nasmc`` command."""

import sys

from . import main

sys.exit(main())
