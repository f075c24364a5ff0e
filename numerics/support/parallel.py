"""Independent units of work, run serially in this process or as tasks on Dask.

A unit is a name, a top-level function with its arguments (Dask sends it to a worker
by reference), the names of the units it needs and a rough cost (larger runs first).
Its return value should be small: the results proper go to the on-disk cache
(``numerics.support.cache``), which is also how a unit reads what a needed unit made.

``run(units, workers=1)`` runs them in this process in dependency order;
``workers=N`` on a local Dask cluster of N single-threaded worker processes, started
and closed here; ``scheduler="tcp://host:8786"`` on an existing cluster (the cache
and output directories must then be on a filesystem every worker sees).

A unit's exception is caught where it ran and reported as its failure; the units that
need it are skipped, the others go on.  Dask's own rescheduling is left for a worker
that dies mid-task: the scheduler runs the task again on another worker (up to
``distributed.scheduler.allowed-failures`` times).  Design: docs/parallel.md.

Ctrl-C: a terminal sends SIGINT to the whole process group, the local cluster's worker
processes too.  They ignore it (started with SIGINT ignored, ``_start_without_sigint``;
a worker started later, in place of a dead one, by a plugin), so only this process sees
it: its ``KeyboardInterrupt`` closes the cluster (``Session``) and the command says one
line, with no worker's traceback.

Dask (``dask.distributed``) is an optional dependency, imported only for N > 1 or a
scheduler (``pip install -e ".[parallel]"``).
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import signal
import threading
import time
import traceback
import uuid
from collections.abc import Callable, Iterable
from typing import Any

DASK_EXTRA = 'pip install -e ".[parallel]"'


@dataclasses.dataclass(frozen=True)
class Unit:
    name: str
    fn: Callable
    args: tuple = ()
    needs: tuple = ()
    cost: float = 1.0


@dataclasses.dataclass
class Outcome:
    name: str
    status: str  # "ok", "failed" or "skipped"
    value: Any = None
    error: str = ""
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return self.status == "ok"


class ParallelError(RuntimeError):
    """The units cannot be run as asked (a cycle, an unknown need, no Dask, no cluster)."""


def dask_available() -> bool:
    try:
        import distributed  # noqa: F401  (optional: only to know whether it is there)
    except ImportError:
        return False
    return True


def cores() -> int:
    """The cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def default_workers() -> int:
    """One worker per core when Dask is installed, else 1 (serial)."""
    return cores() if dask_available() else 1


def order(units: Iterable[Unit]) -> list[Unit]:
    """The units in an order that respects their needs: among those ready, the costliest
    first (then by name, so the order is reproducible)."""
    units = list(units)
    by_name = {u.name: u for u in units}
    if len(by_name) != len(units):
        raise ParallelError("two units have the same name")
    for u in units:
        for n in u.needs:
            if n not in by_name:
                raise ParallelError(f"unit {u.name!r} needs {n!r}, which is not a unit")
    done: set = set()
    out = []
    while len(out) < len(units):
        ready = [u for u in units if u.name not in done and all(n in done for n in u.needs)]
        if not ready:
            raise ParallelError("the units' needs form a cycle")
        ready.sort(key=lambda u: (-u.cost, u.name))
        out.append(ready[0])
        done.add(ready[0].name)
    return out


def attempt(fn, args, names=(), *needed) -> tuple:
    """Run one unit where it was sent: (status, value or error text, seconds).  Never
    raises for the unit's own errors (Dask's retry is for dead workers, not for bugs)."""
    for name, got in zip(names, needed):
        if got[0] != "ok":
            return ("skipped", f"needs {name}, which {got[0]}", 0.0)
    t0 = time.perf_counter()
    try:
        value = fn(*args)
    except Exception as exc:  # reported as the unit's failure, the others go on
        where = traceback.extract_tb(exc.__traceback__)[-1]
        text = f"{type(exc).__name__}: {exc} ({os.path.basename(where.filename)}:{where.lineno})"
        return ("failed", text, time.perf_counter() - t0)
    return ("ok", value, time.perf_counter() - t0)


def _outcome(name, got) -> Outcome:
    status, value, seconds = got
    if status == "ok":
        return Outcome(name, "ok", value=value, seconds=seconds)
    return Outcome(name, status, error=value, seconds=seconds)


def run(units: Iterable[Unit], *, workers: int = 1, scheduler: str | None = None,
        on_done: Callable[[Outcome, int, int], None] | None = None) -> dict[str, Outcome]:
    """Run every unit; {name: Outcome}.  ``on_done(outcome, finished, total)`` is called
    here, in the calling process, as each unit finishes (progress, stamps)."""
    with Session(workers, scheduler) as session:
        return session.run(units, on_done)


class Session:
    """Where units run, for several ``run`` calls in turn (one cluster started once):
    ``with Session(workers, scheduler) as s: s.run(units); s.run(more)``."""

    def __init__(self, workers: int = 1, scheduler: str | None = None):
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ParallelError(f"workers must be a positive integer, got {workers!r}")
        self.workers, self.scheduler = workers, scheduler
        self.client = self.cluster = None

    def __enter__(self):
        if self.workers > 1 or self.scheduler is not None:
            self.client, self.cluster = client_for(self.workers, self.scheduler)
        return self

    def __exit__(self, *exc):
        _close(self.client, self.cluster)
        return False

    def run(self, units, on_done=None) -> dict[str, Outcome]:
        units = order(units)
        if self.client is None:
            return _run_here(units, on_done)
        return _run_on_dask(self.client, units, on_done)


def _run_here(units, on_done):
    results: dict = {}
    for i, u in enumerate(units, 1):
        needed = [(results[n].status, None, 0.0) for n in u.needs]
        results[u.name] = _outcome(u.name, attempt(u.fn, u.args, u.needs, *needed))
        if on_done:
            on_done(results[u.name], i, len(units))
    return results


def client_for(workers: int, scheduler: str | None):
    """(client, cluster or None): a client of the cluster at ``scheduler``, or of a local
    cluster of ``workers`` single-threaded processes started for this run."""
    try:
        import logging

        from distributed import Client, LocalCluster
    except ImportError:
        raise ParallelError(f"parallel runs need Dask: {DASK_EXTRA}") from None
    # the scheduler's and the workers' own log lines (a restarted worker, a lost
    # connection) are not this run's progress; errors still show
    for name in ("distributed", "tornado"):
        logging.getLogger(name).setLevel(logging.ERROR)
    if scheduler is not None:
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, TimeoutError, ValueError) as exc:
            raise ParallelError(f"cannot connect to the Dask scheduler at {scheduler}: "
                                f"{type(exc).__name__}") from None
    # no dashboard; the scheduler's HTTP endpoint on a free port (the default 8787 may be
    # taken by another run, which distributed reports as a warning)
    cluster = _start_without_sigint(workers, lambda: LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
        scheduler_kwargs={"dashboard": False}, silence_logs=logging.CRITICAL))  # a closing
    # cluster's workers log lost heartbeats as errors; a unit's own errors are outcomes
    client = None
    try:
        with _sigint_held():
            client = Client(cluster)
            # a worker started later (one that replaces a dead worker) ignores it too
            client.register_plugin(_ignore_sigint_plugin())
    except BaseException:  # an error, or the KeyboardInterrupt of a Ctrl-C held meanwhile
        _close(client, cluster)
        raise
    return client, cluster


def _close(client, cluster) -> None:
    if client is not None:
        client.close()
    if cluster is not None:
        cluster.close()


def _start_without_sigint(n: int, make):
    """``make()``, a local cluster of n worker processes, started so that they ignore
    SIGINT for their whole life: this process ignores it until they exist (an ignored
    signal stays ignored across fork and exec, and Python then installs no
    ``KeyboardInterrupt`` handler, nor does asyncio), then holds it until the cluster
    is up (then closes it and raises).  ``make`` runs in a helper thread meanwhile, so
    that a Ctrl-C is lost only while the processes are spawned (0.1 s on 2 busy cores),
    not in the seconds the workers take to start."""
    if not _may_set_sigint():
        return make()  # the workers get only the plugin
    try:
        import psutil  # a dependency of distributed
    except ImportError:  # pragma: no cover
        psutil = None

    def spawned():  # the worker processes started here (multiprocessing's spawn)
        out = set()
        if psutil is None:  # then SIGINT is ignored until the cluster is up
            return out
        for child in psutil.Process().children():
            with contextlib.suppress(psutil.Error):
                if "spawn_main" in " ".join(child.cmdline()):
                    out.add(child.pid)
        return out

    box: dict = {}

    def target():
        try:
            box["cluster"] = make()
        except BaseException as exc:  # given back to the main thread
            box["error"] = exc

    before = spawned()
    helper = threading.Thread(target=target, name="ringvesicle: starting the cluster",
                              daemon=True)
    with _sigint_ignored():
        helper.start()
        while helper.is_alive() and len(spawned() - before) < n:
            time.sleep(0.01)
    try:
        with _sigint_held():
            helper.join()
            if "error" in box:
                raise box["error"]
    except BaseException:
        helper.join()
        if "cluster" in box:
            box["cluster"].close()
        raise
    return box["cluster"]


def _may_set_sigint() -> bool:
    """Whether this thread may set the SIGINT handler and put the old one back: the main
    thread, with a handler set from Python (``getsignal`` gives None for one that was
    not, which could not be put back)."""
    return (threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGINT) is not None)


def _ignore_sigint() -> None:
    """SIGINT ignored in this process, if this thread may set it."""
    if _may_set_sigint():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def _ignore_sigint_plugin():
    """A Dask worker plugin that runs ``_ignore_sigint`` on every worker that joins (in the
    worker's event loop: its main thread)."""
    from distributed import WorkerPlugin

    class IgnoreSigint(WorkerPlugin):
        name = "ringvesicle-ignore-sigint"
        idempotent = True

        def setup(self, worker):
            _ignore_sigint()

    return IgnoreSigint()


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored while inside (a Ctrl-C then is lost), if this thread may set it."""
    if not _may_set_sigint():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@contextlib.contextmanager
def _sigint_held():
    """SIGINT inside is held: on leaving, the previous handler is back and, if a SIGINT
    came, it is called (the default raises ``KeyboardInterrupt``, in place of an error
    the body raised), if this thread may set it; else a no-op."""
    if not _may_set_sigint():
        yield
        return
    came: list = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: came.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if came:
            if previous is signal.default_int_handler:
                raise KeyboardInterrupt
            if previous == signal.SIG_DFL:
                signal.raise_signal(signal.SIGINT)
            elif callable(previous):
                previous(signal.SIGINT, None)


def _run_on_dask(client, units, on_done):
    """The units as Dask tasks (each needed unit's future an argument of the tasks that
    need it); results gathered as they finish."""
    from distributed import as_completed

    tag = uuid.uuid4().hex[:8]
    futures, names = {}, {}
    for u in units:
        fut = client.submit(attempt, u.fn, u.args, u.needs, *(futures[n] for n in u.needs),
                            key=f"{u.name}-{tag}", priority=int(round(u.cost)), pure=False)
        futures[u.name] = fut
        names[fut.key] = u.name
    results: dict = {}
    for fut in as_completed(list(futures.values())):
        name = names[fut.key]
        try:
            results[name] = _outcome(name, fut.result())
        except Exception as exc:  # the task itself was lost (e.g. its workers kept dying)
            results[name] = Outcome(name, "failed", error=f"{type(exc).__name__}: {exc}")
        if on_done:
            on_done(results[name], len(results), len(units))
    return results
