"""``python -m quadnav``: the ``quadnav`` command."""

from quadnav.cli import run

run()
