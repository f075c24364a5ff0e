"""Helpers for the tests that run the command line in a subprocess."""

import signal


def sigint_as_in_a_terminal():
    """``preexec_fn`` of a child that is to be stopped by Ctrl-C: SIGINT back to its
    default.  A suite started in the background by a non-interactive shell (``cmd &``,
    nohup) runs with SIGINT ignored; an ignored signal stays ignored across exec, and
    Python then installs no ``KeyboardInterrupt`` handler, so the child would not stop
    (the Ctrl-C tests failed so, unrelated to the code under test)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
