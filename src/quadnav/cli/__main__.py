"""``python -m quadnav.cli``: the ``quadnav`` command."""

from quadnav.cli import run

run()
