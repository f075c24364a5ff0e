"""``python -m numerics.cli``: the same as ``ringvesicle``."""

import sys

from . import main

sys.exit(main())
