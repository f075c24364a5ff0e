"""Units of work run serially or on a local Dask cluster (numerics/support/parallel.py;
docs/parallel.md): the same results, failures reported, a killed worker's task run
again, and the on-disk cache safe with concurrent writers."""

import os
import pathlib
import queue
import re
import signal
import subprocess
import sys
import threading
import time

import parallel_units as pu
import pytest
from processes import sigint_as_in_a_terminal

from numerics.support import parallel as par

HERE = pathlib.Path(__file__).resolve().parent
ROOT = str(HERE.parent)
needs_dask = pytest.mark.skipif(not par.dask_available(), reason="Dask is not installed")


@pytest.fixture
def worker_path(monkeypatch):
    """Dask's worker processes import the test units by name."""
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(HERE), ROOT]))


def test_order_respects_needs_then_cost():
    us = [par.Unit("b", pu.square, (2,), needs=("a",), cost=9), par.Unit("a", pu.square, (1,)),
          par.Unit("c", pu.square, (3,), cost=5)]
    assert [u.name for u in par.order(us)] == ["c", "a", "b"]
    with pytest.raises(par.ParallelError, match="cycle"):
        par.order([par.Unit("a", pu.square, needs=("b",)), par.Unit("b", pu.square, needs=("a",))])
    with pytest.raises(par.ParallelError, match="'x', which is not a unit"):
        par.order([par.Unit("a", pu.square, needs=("x",))])
    with pytest.raises(par.ParallelError, match="workers"):
        par.run(us, workers=0)


def _units():
    return [par.Unit("sq", pu.square, (7,)), par.Unit("bad", pu.fail, ("no",)),
            par.Unit("after bad", pu.square, (1,), needs=("bad",)),
            par.Unit("sphere", pu.solve_row, ("area", "0", "1", 20), cost=3),
            par.Unit("stretched", pu.solve_row, ("volume", "1", "1.3", 20), needs=("sq",))]


def _summary(results):
    return {k: (o.status, o.value, o.error) for k, o in results.items()}


def test_serial_run_reports_a_failure_and_skips_what_needs_it():
    seen = []
    out = par.run(_units(), workers=1, on_done=lambda o, i, n: seen.append((o.name, i, n)))
    assert out["sq"].value == 49 and out["sq"].ok
    assert out["bad"].status == "failed" and "ValueError: no" in out["bad"].error
    assert out["after bad"].status == "skipped" and "needs bad, which failed" in \
        out["after bad"].error
    assert out["sphere"].value["converged"] and out["stretched"].value["converged"]
    assert [i for _n, i, _t in seen] == [1, 2, 3, 4, 5] and {t for *_x, t in seen} == {5}


@needs_dask
def test_two_workers_give_the_serial_results(worker_path):
    serial = par.run(_units(), workers=1)
    parallel = par.run(_units(), workers=2)
    assert _summary(parallel) == _summary(serial)


@needs_dask
def test_a_killed_worker_is_replaced_and_its_task_run_again(worker_path, tmp_path):
    marker = tmp_path / "first-attempt"
    out = par.run([par.Unit("dies once", pu.die_once, (str(marker),)),
                   par.Unit("other", pu.square, (3,))], workers=2)
    assert out["dies once"].ok, out["dies once"].error
    killed_pid, pid = out["dies once"].value
    assert killed_pid != pid  # the second attempt ran in another process
    assert out["other"].value == 9


def test_concurrent_writers_never_leave_a_partial_file(tmp_path):
    """Two processes write one key 200 times each (two texts of very different sizes)
    while this one reads it: every read is one whole text."""
    path = tmp_path / "key.json"
    path.write_text("b" * 100 + "\n")
    code = ("import sys; sys.path[:0] = [sys.argv[1], sys.argv[2]]; import parallel_units as "
            "pu; pu.write_twice(sys.argv[3], 200)")
    writers = [subprocess.Popen([sys.executable, "-c", code, str(HERE), ROOT, str(path)])
               for _ in range(2)]
    reads = 0
    while any(w.poll() is None for w in writers):
        text = path.read_text()
        assert text in ("a" * 200_000 + "\n", "b" * 100 + "\n"), len(text)
        reads += 1
    assert all(w.returncode == 0 for w in writers)
    assert reads > 10
    assert not [p for p in tmp_path.iterdir() if p.name != "key.json"]  # no temporary left


def test_bad_worker_counts_are_refused_in_one_line(tmp_path):
    for bad in ("0", "x", "-2"):
        run = subprocess.run([sys.executable, "-m", "derivations.reproduce", "--out",
                              str(tmp_path), "--workers", bad], capture_output=True, text=True,
                             env={**os.environ, "PYTHONPATH": ROOT})
        assert run.returncode == 2 and run.stderr.count("\n") == 1, run.stderr
        assert "--workers" in run.stderr


@needs_dask
def test_sweep_on_two_workers_gives_the_serial_rows(tmp_path):
    """`ringvesicle sweep --workers 2`: the rows of the serial sweep (but run times), in
    the order of r0, one progress line per point; a rerun reads every point back."""
    from numerics.tools import sweep as sw

    kw = dict(points=4, dps=20)
    serial = sw.sweep("area", "0", "0.6", "0.9", cache_dir=tmp_path / "a", **kw)
    lines = []
    parallel = sw.sweep("area", "0", "0.6", "0.9", cache_dir=tmp_path / "b", workers=2,
                        progress=lambda i, n, r0, row, cached: lines.append((i, r0, cached)),
                        **kw)

    def strip(rows):
        return [{k: v for k, v in r.items() if k != "seconds"} for r in rows]
    assert strip(parallel) == strip(serial)
    assert sorted(i for i, _r0, _c in lines) == [1, 2, 3, 4]
    again = sw.sweep("area", "0", "0.6", "0.9", cache_dir=tmp_path / "b", workers=2, **kw)
    assert again == parallel


def _descendants(pid):
    """The process ids below ``pid`` (Linux /proc)."""
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        try:
            tasks = os.listdir(f"/proc/{p}/task")
        except OSError:
            continue
        for t in tasks:
            try:
                with open(f"/proc/{p}/task/{t}/children") as fh:
                    kids = [int(k) for k in fh.read().split()]
            except OSError:
                continue
            out += kids
            todo += kids
    return out


def _group_members(pgid):
    """The live (not zombie) processes of process group ``pgid`` (Linux /proc)."""
    out = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat") as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":  # state, ppid, pgrp
            out.append(int(d))
    return out


def _lines_until(stream, pattern, timeout):
    """Lines read from ``stream`` until one contains ``pattern`` (a reader thread, so a
    command that never says it fails the test after ``timeout`` s instead of hanging)."""
    q: queue.Queue = queue.Queue()

    def read():
        with stream:
            for ln in iter(stream.readline, ""):
                q.put(ln)
        q.put(None)

    threading.Thread(target=read, daemon=True).start()
    seen = []
    while True:
        ln = q.get(timeout=timeout)
        assert ln is not None, f"ended before {pattern!r}: {''.join(seen)[-3000:]}"
        seen.append(ln)
        if pattern in ln:
            return seen, q


# Each command with a first progress line that says the cluster is up and computing,
# and far more work after it (a sweep point, a column, the first of several units).
CTRL_C_COMMANDS = {
    "reproduce": (["-m", "derivations.reproduce", "--quick", "--out", "{tmp}/o", "--cache",
                   "{tmp}/c", "--workers", "2", "--only", "fig16", "fig24", "catenoid",
                   "disc"], "[1/"),
    "sweep": (["-m", "numerics.cli", "sweep", "--constraint", "area", "--cs", "0", "--from",
               "0.2", "--to", "0.9", "--points", "40", "--dps", "40", "--cache", "{tmp}/c",
               "--workers", "2", "--out", "{tmp}/rows.json"], "[1/40]"),
    "phase": (["-m", "numerics.cli", "phase", "--constraint", "area", "--cs-from", "0",
               "--cs-to", "3", "--workers", "2", "--progress", "--cache", "{tmp}/c",
               "--json"], "[1/61]"),
}
PROGRESS_LINE = r"^(ringvesicle \w+: )?\[\d+/\d+\] |^wrote "


@needs_dask
@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="needs Linux /proc")
@pytest.mark.parametrize("command", [
    pytest.param(c, marks=pytest.mark.slow) if c == "reproduce" else c  # 14 s; sweep, phase
    for c in sorted(CTRL_C_COMMANDS)])
def test_ctrl_c_on_two_workers_exits_130_and_leaves_no_worker(tmp_path, command):
    """Ctrl-C as a terminal sends it, SIGINT to the whole process group (the cluster's
    worker processes too), once the command computes: exit status 130, one line (after
    the progress lines printed before it), no traceback (issue 24.6: there were 30-75
    lines of the workers'), and no process of the group left."""
    args, ready = CTRL_C_COMMANDS[command]
    proc = subprocess.Popen([sys.executable, *[a.format(tmp=tmp_path) for a in args]],
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
                            env={**os.environ, "PYTHONPATH": ROOT}, cwd=tmp_path,
                            start_new_session=True,  # its own group, as a shell's job
                            preexec_fn=sigint_as_in_a_terminal)
    pgid = proc.pid
    try:
        before, lines = _lines_until(proc.stderr, ready, timeout=600)  # generous: load
        workers = _descendants(proc.pid)
        assert len(workers) >= 2, workers  # the cluster's processes are running
        os.killpg(pgid, signal.SIGINT)
        assert proc.wait(timeout=300) == 130, "".join(before)[-3000:]
        rest = []
        while (ln := lines.get(timeout=60)) is not None:
            rest.append(ln.rstrip("\n"))
    finally:
        if proc.poll() is None:
            os.killpg(pgid, signal.SIGKILL)
            proc.wait()
    text = "\n".join(rest)
    assert "Traceback" not in text, text[-3000:]
    assert rest and "interrupted" in rest[-1], text[-3000:]
    assert sum("interrupted" in ln for ln in rest) == 1
    # only progress lines that raced the signal before it
    assert all(re.match(PROGRESS_LINE, ln) for ln in rest[:-1]), rest
    deadline = time.time() + 60
    while time.time() < deadline:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            break
        if not _group_members(pgid):  # zombies only, waiting to be reaped
            break
        time.sleep(0.2)
    assert not _group_members(pgid), _group_members(pgid)


@needs_dask
def test_workers_ignore_sigint_and_so_does_a_replacement():
    """The mechanism of the test above: the worker processes of a local cluster ignore
    SIGINT from the start, and a worker that replaces a killed one does too; this
    process's own handler is as it was."""
    here = signal.getsignal(signal.SIGINT)
    with par.Session(2) as s:
        assert signal.getsignal(signal.SIGINT) is here
        handlers = s.client.run(signal.getsignal, signal.SIGINT)
        assert len(handlers) == 2 and set(handlers.values()) == {signal.SIG_IGN}, handlers
        pids = s.client.run(os.getpid)
        killed = next(iter(pids.values()))
        os.kill(killed, signal.SIGKILL)
        deadline, now = time.time() + 120, pids
        while time.time() < deadline:
            time.sleep(0.2)
            try:
                now = s.client.run(os.getpid)
            except OSError:  # the killed worker's connection, before the scheduler knows
                continue
            if len(now) == 2 and killed not in now.values():
                break
        assert len(now) == 2 and killed not in now.values(), now
        handlers = s.client.run(signal.getsignal, signal.SIGINT)
        assert set(handlers.values()) == {signal.SIG_IGN}, handlers
    assert signal.getsignal(signal.SIGINT) is here


@pytest.mark.skipif(threading.current_thread() is not threading.main_thread()
                    or signal.getsignal(signal.SIGINT) is not signal.default_int_handler,
                    reason="Python handles signals in the main thread only; Ctrl-C is"
                           " not KeyboardInterrupt here")
def test_a_ctrl_c_while_a_cluster_starts_is_held_then_raised():
    """``_sigint_held``: a SIGINT inside does not interrupt the block (a cluster half
    started), it is raised as KeyboardInterrupt when the block is done."""
    done = []
    with pytest.raises(KeyboardInterrupt):
        with par._sigint_held():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.2)
            done.append(True)
    assert done == [True]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
