"""``python -m jetcore`` runs the ``jetcore`` command."""

import sys

from jetcore.cli import main

sys.exit(main())
