"""Units for tests/test_parallel.py: top-level functions a Dask worker imports by name
(the test puts this folder on the workers' PYTHONPATH)."""

import os
import pathlib
import signal

from numerics.support import cache


def square(x):
    return x * x


def fail(text):
    raise ValueError(text)


def write_twice(path, n):
    """Write two different texts to ``path`` n times each, atomically."""
    for i in range(n):
        cache.atomic_write(path, ("a" * 200_000 if i % 2 else "b" * 100) + "\n")
    return os.getpid()


def die_once(marker):
    """The first attempt kills its own worker process; the rescheduled one returns."""
    m = pathlib.Path(marker)
    if not m.exists():
        m.write_text(str(os.getpid()))
        os.kill(os.getpid(), signal.SIGKILL)
    return int(m.read_text()), os.getpid()


def solve_row(constraint, cs, r0, dps):
    """A solve's JSON without its run time (the same inputs give the same digits)."""
    from numerics import solve

    d = solve(constraint, cs, r0, dps).to_dict()
    d.pop("seconds")
    return d
