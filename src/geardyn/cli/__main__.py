"""``python -m geardyn.cli``: the same as the ``geardyn`` command."""

import sys

from geardyn.cli import main

sys.exit(main())
