"""``python -m planargrasp``: run the command line (:func:`planargrasp.cli.main`)."""

import sys

from planargrasp.cli import main

sys.exit(main())
