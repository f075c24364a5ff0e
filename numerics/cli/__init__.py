"""Command line: ``ringvesicle solve|asymptotic|sweep|branches|bench ...``
(see ``ringvesicle --help``): a thin face -- the parser (``parser``) and one
function per command (``commands``), each calling the library and printing.

Exit status: 0 solved; 1 did not converge (the JSON is still printed, with
``converged`` false and a message); 2 bad input (one line on stderr naming
the argument); 130 interrupted (Ctrl-C).
"""

from __future__ import annotations

import os
import signal
import sys

__all__ = ["main", "build_parser"]
EXIT_INTERRUPTED = 130  # as numerics.support.arguments (imported in main, not here)


def build_parser():
    from .parser import build_parser as build

    return build()


def _imports_interruptible():
    """The command table, after the library's imports (numpy, scipy, mpmath, the
    compiled integrator: about a second) with Ctrl-C noted: an extension module
    interrupted while it initialises raises ImportError, not KeyboardInterrupt (scipy's
    _highspy: "initialization failed"), and an import with a bare ``except`` swallows
    it (measured: Ctrl-C at 0.3 s went unnoticed and the solve ran to its end), so a
    flag says whether SIGINT came."""
    hit = []

    def on_sigint(signum, frame):
        hit.append(signum)
        raise KeyboardInterrupt
    previous = signal.getsignal(signal.SIGINT)
    if previous is signal.default_int_handler:  # not when SIGINT is ignored (nohup, &)
        signal.signal(signal.SIGINT, on_sigint)
    try:
        from .commands import COMMANDS
    except ImportError:
        if hit:
            raise KeyboardInterrupt from None
        raise
    finally:
        if previous is signal.default_int_handler:
            signal.signal(signal.SIGINT, previous)
    if hit:  # an import swallowed the KeyboardInterrupt (a bare except): still Ctrl-C
        raise KeyboardInterrupt
    return COMMANDS


def main(argv=None) -> int:
    try:  # the imports and the arguments: a Ctrl-C here is the same one line
        COMMANDS = _imports_interruptible()
        from ..support.arguments import EXIT_BAD_INPUT, EXIT_OK

        ap = build_parser()
        ns = ap.parse_args(argv)
    except KeyboardInterrupt:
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
