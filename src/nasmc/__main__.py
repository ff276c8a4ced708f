"""``python -m nasmc``: the ``nasmc`` command."""

import sys

from .cli import main

sys.exit(main())
