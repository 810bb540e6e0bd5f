"""``python -m bt_clutter`` is the ``bt-clutter`` command."""

import sys

from bt_clutter.programs.cli import main

sys.exit(main())
