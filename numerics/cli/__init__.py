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

__all__ = ["main", "build_parser"]
EXIT_INTERRUPTED = 130  # as numerics.support.arguments (imported in main, not here)


def build_parser():
    from .parser import build_parser as build

    return build()


def _imports_interruptible():
    """The command table, after the library's imports (numpy, scipy, mpmath, the
    compiled integrator: about a second) with Ctrl-C held until they are done.  Raised
    inside them, KeyboardInterrupt went wrong three ways: an extension module interrupted
    while it initialises raises ImportError (scipy's _highspy: "initialization failed");
    an import with a bare ``except`` swallowed it (the solve then ran to its end); and
    interrupted inside code run by PyRun_String (pybind11), it left CPython's
    "unhandled KeyboardInterrupt" flag set, so that the process, having printed its one
    line, killed itself with SIGINT (exit -2 instead of 130; 4 times in 30).  So the
    handler only notes the signal, and the KeyboardInterrupt is raised here, after the
    imports."""
    from ..support.signals import held_interrupts

    with held_interrupts():  # not when SIGINT is ignored (nohup, &)
        from .commands import COMMANDS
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


def run() -> None:
    """The process entry (``ringvesicle``, ``python -m numerics.cli``): exit with main's
    status.  After Ctrl-C, once its one line is out, by ``os._exit``: a KeyboardInterrupt
    raised inside extension code run through PyRun_String (pybind11; a lazy import in the
    middle of a command) leaves CPython's unhandled-interrupt flag set although the
    package caught it, and the interpreter then kills itself with SIGINT at exit (status
    -2 instead of 130: 1 run in 30 with delays of 0.8-1 s, the other core busy).  The
    commands' own clean-up (parallel workers, caches) has run by then: it is in their
    ``finally`` blocks and context managers."""
    try:
        code = main()
    except KeyboardInterrupt:  # a second Ctrl-C while the first one's line was written
        code = EXIT_INTERRUPTED
    if code == EXIT_INTERRUPTED:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):  # closed, or a pipe gone
                pass
        os._exit(code)
    sys.exit(code)


if __name__ == "__main__":
    run()
