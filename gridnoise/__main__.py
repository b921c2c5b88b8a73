"""``python -m gridnoise ...``: the ``gridnoise`` command (:func:`gridnoise.cli.main`)."""

import sys

from gridnoise.cli import main

sys.exit(main())
