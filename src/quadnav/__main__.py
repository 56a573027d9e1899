"""``python -m quadnav``: the ``quadnav`` command."""

import sys

from quadnav.cli import main

sys.exit(main())
