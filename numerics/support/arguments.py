"""Argument parsing shared by ``ringvesicle`` and ``python -m derivations.*``.

``OneLineParser`` reports a usage error as one line on stderr and exit
status 2; the value types keep a real number as the text the user typed (its
decimal digits are exact) and name what was expected.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import re
import sys

from asymptotics.inputs import ExactReal, InputError, exact_real

from .cache import writable_dir

EXIT_OK, EXIT_NOT_CONVERGED, EXIT_BAD_INPUT = 0, 1, 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT


class OneLineParser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line and exit status 2.

    Negative numbers in exponent notation (``--cs -1e-3``) are values, not
    options (argparse's own pattern only knows ``-1`` and ``-1.5``).
    """

    def __init__(self, *args, **kwargs):
        if "prog" not in kwargs and not args:  # a derivation script: the command typed
            parts = os.path.normpath(os.path.abspath(sys.argv[0])).split(os.sep)
            if len(parts) >= 2 and parts[-2] == "derivations" and parts[-1].endswith(".py"):
                kwargs["prog"] = f"python -m derivations.{parts[-1][:-3]}"
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")

    def error(self, message):
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        sys.exit(EXIT_BAD_INPUT)


def real(text: str) -> ExactReal:
    """A real number given as text: a decimal of any length or an expression of the
    paper's constants (``2*sqrt(2)``, ``2^(4/3)``; ``asymptotics.inputs``), kept exact
    (an ``ExactReal``: its double view where a double is used, every digit elsewhere)."""
    try:
        return exact_real("value", text)
    except InputError as exc:
        raise argparse.ArgumentTypeError(f"expected {exc.expected}, got {text!r}") from None


def integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def positive_reals(text: str) -> list:
    """A comma-separated list of positive real numbers (e.g. values of r0)."""
    out = []
    for item in text.split(","):
        x = real(item)
        if not x > 0:
            raise argparse.ArgumentTypeError(f"expected positive numbers, got {item.strip()!r}")
        out.append(x)
    return out


def r0_values(text: str) -> list:
    """Values of r0: a comma-separated list, or ``@FILE`` -- a file of values separated by
    commas, spaces or new lines (``#`` starts a comment)."""
    if text.startswith("@"):
        try:
            body = pathlib.Path(text[1:]).read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise argparse.ArgumentTypeError(
                f"cannot read {text[1:]!r}: {getattr(exc, 'strerror', None) or exc}") from None
        items = [w for line in body.splitlines()
                 for w in line.split("#")[0].replace(",", " ").split()]
    else:
        items = [w.strip() for w in text.split(",")]
    if not items or any(not w for w in items):
        raise argparse.ArgumentTypeError(f"expected values of r0 separated by commas, got "
                                         f"{text!r}")
    return positive_reals(",".join(items))


def count(text: str) -> int:
    """A number of points: 1 to 1000."""
    n = integer(text)
    if not 1 <= n <= 1000:
        raise argparse.ArgumentTypeError(f"expected 1..1000, got {n}")
    return n


def workers(text: str) -> int:
    """A number of worker processes: 1 (this process) up to 256; above 1 needs Dask."""
    from . import parallel

    n = integer(text)
    if not 1 <= n <= 256:
        raise argparse.ArgumentTypeError(f"expected 1..256 workers, got {n}")
    if n > 1 and not parallel.dask_available():
        raise argparse.ArgumentTypeError(f"{n} workers need Dask: {parallel.DASK_EXTRA}")
    return n


def existing_dir(text: str) -> str:
    if not os.path.isdir(text):
        raise argparse.ArgumentTypeError(f"expected an existing directory, got {text!r}")
    return os.path.abspath(text)


def output_file(*suffixes: str):
    """An argparse type for a file to write: its name ends in one of ``suffixes`` and its
    directory exists and takes a new file (checked at parsing, before any computing)."""
    def check(text: str) -> str:
        if not text or text.endswith(os.sep) or os.path.isdir(text):
            raise argparse.ArgumentTypeError(f"expected a file name, got {text!r}")
        if suffixes and not text.lower().endswith(suffixes):
            raise argparse.ArgumentTypeError(
                f"expected a file name ending in {' or '.join(suffixes)}, got {text!r}")
        parent = os.path.dirname(os.path.abspath(text))
        if not os.path.isdir(parent):
            raise argparse.ArgumentTypeError(f"directory {parent!r} does not exist")
        if not writable_dir(parent):
            raise argparse.ArgumentTypeError(f"directory {parent!r} is not writable")
        return text
    check.__name__ = "output file"
    return check


def output_dir(text: str) -> str:
    """An argparse type for a directory to write into: created if missing (with its
    parents) and probed with a file (checked at parsing, before any computing)."""
    if not text:
        raise argparse.ArgumentTypeError("expected a directory, got ''")
    if os.path.exists(text) and not os.path.isdir(text):
        raise argparse.ArgumentTypeError(f"expected a directory, got the file {text!r}")
    try:
        os.makedirs(text, exist_ok=True)
    except OSError as exc:
        raise argparse.ArgumentTypeError(
            f"cannot create {text!r}: {exc.strerror or exc}") from None
    if not writable_dir(text):
        raise argparse.ArgumentTypeError(f"directory {text!r} is not writable")
    return text
