"""``python -m bench [--json PATH] [--quick]``: see :mod:`bench.run`."""

import sys

from bench.run import main

sys.exit(main())
