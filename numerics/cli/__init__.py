"""Command line: ``ringvesicle solve|asymptotic|sweep|branches|bench ...``
(see ``ringvesicle --help``): a thin face -- the parser (``parser``) and one
function per command (``commands``), each calling the library and printing.

Exit status: 0 solved; 1 did not converge (the JSON is still printed, with
``converged`` false and a message); 2 bad input (one line on stderr naming
the argument); 130 interrupted (Ctrl-C).
"""

from __future__ import annotations

import os
import sys

from ..support.arguments import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_OK
from .commands import COMMANDS
from .parser import build_parser

__all__ = ["main", "build_parser"]


def main(argv=None) -> int:
    ap = build_parser()
    try:
        ns = ap.parse_args(argv)
    except KeyboardInterrupt:  # Ctrl-C while the arguments are read: the same one line
        sys.stderr.write("ringvesicle: interrupted\n")
        return EXIT_INTERRUPTED
    if ns.command in COMMANDS:
        try:
            return COMMANDS[ns.command](ns)
        except KeyboardInterrupt:  # Ctrl-C: one line, the shell's status for SIGINT;
            # caches hold only finished results (atomic writes)
            sys.stderr.write(f"ringvesicle {ns.command}: interrupted\n")
            return EXIT_INTERRUPTED
        except BrokenPipeError:  # the reader went away (e.g. `| head`): no traceback
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return EXIT_OK
    ap.error(f"unknown command {ns.command!r}")  # pragma: no cover
    return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
