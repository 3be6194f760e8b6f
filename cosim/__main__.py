"""``python -m cosim``: the command-line interface."""

import sys

from cosim.cli import main

sys.exit(main())
