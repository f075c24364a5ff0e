"""``python -m numerics.cli``: the same as ``ringvesicle``."""

from . import run

run()
