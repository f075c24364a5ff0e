"""Ctrl-C held while extension modules load: ``held_interrupts``.

A KeyboardInterrupt raised while an extension module initialises or while compiled code
calls back into Python goes wrong in ways no ``except`` can mend: scipy's ``_highspy``
raises ImportError ("initialization failed"), an import with a bare ``except`` swallows
it, llvmlite's object-cache callback (a ctypes callback, numba loading a cached kernel)
prints "Exception ignored" and drops it, and inside code run through PyRun_String
(pybind11) it leaves CPython's unhandled-interrupt flag set.  Each was seen on the
command line (``tests/test_cli.py``, ``tests/test_reliability.py``).  So the heavy
imports and the compiled kernels' first calls run with SIGINT only noted, and the
KeyboardInterrupt is raised when they are done.  Standard library only.
"""

from __future__ import annotations

import signal
import threading


class held_interrupts:  # noqa: N801  (used as a context manager, like contextlib's)
    """Hold Ctrl-C for the block; raise KeyboardInterrupt after it if one came.

    Holds only in the main thread and only when Python's own handler is installed (not
    when SIGINT is ignored, under ``nohup`` or ``&``, nor inside an outer hold, which
    then raises it).  A held Ctrl-C wins over an ordinary exception leaving the block
    (else a caller that catches ``Exception`` -- a sweep's unit -- would lose it); a
    second Ctrl-C during the hold is raised at once (the way out of a long compile)."""

    def __init__(self):
        self.hit, self.previous = [], None

    def _note(self, signum, frame):
        self.hit.append(signum)
        if len(self.hit) >= 2:  # asked twice: no more holding
            self._restore()
            raise KeyboardInterrupt

    def _restore(self):
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)
            self.previous = None

    def __enter__(self):
        if threading.current_thread() is threading.main_thread() and \
                signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            self.previous = signal.signal(signal.SIGINT, self._note)
        return self

    def __exit__(self, kind, exc, tb):
        self._restore()
        if len(self.hit) == 1 and (kind is None or issubclass(kind, Exception)):
            raise KeyboardInterrupt from exc
        return False
