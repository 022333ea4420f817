"""``python -m nogo``: the same as the ``nogo`` command."""

import sys

from nogo.cli import main

sys.exit(main())
