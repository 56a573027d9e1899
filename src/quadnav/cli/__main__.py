import sys

from quadnav.cli import main

sys.exit(main())
