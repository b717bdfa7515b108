"""``python -m cmtools`` runs the command-line interface."""

import sys

from cmtools.cli import main

sys.exit(main())
