"""``python -m terrapath``: the ``terrapath`` command (:func:`terrapath.cli.main`)."""

import sys

from terrapath.cli import main

sys.exit(main())
