"""``python -m sloshsph``: the ``sloshsph`` command."""

import sys

from sloshsph.cli import main

sys.exit(main())
