"""Units of work run serially or on a local Dask cluster (numerics/support/parallel.py;
docs/parallel.md): the same results, failures reported, a killed worker's task run
again, and the on-disk cache safe with concurrent writers."""

import json
import os
import pathlib
import subprocess
import sys

import parallel_units as pu
import pytest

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


@needs_dask
def test_reproduction_on_two_workers_writes_the_serial_files(tmp_path):
    """The same steps with --workers 2 and --workers 1 (separate caches) write identical
    figure data and tables."""
    steps = ["fig16", "fig24", "errata"]
    data = {}
    for w in ("1", "2"):
        out, cache = tmp_path / f"out{w}", tmp_path / f"cache{w}"
        run = subprocess.run([sys.executable, "-m", "derivations.reproduce", "--quick",
                              "--out", str(out), "--cache", str(cache), "--workers", w,
                              "--only", *steps], capture_output=True, text=True, timeout=600,
                             env={**os.environ, "PYTHONPATH": ROOT})
        assert run.returncode == 0, run.stderr[-3000:]
        assert "trace volume c_s = 0" in run.stderr  # fig24's trace ran as its own unit
        data[w] = {f: json.loads((out / f).read_text()) for f in ("fig16.json", "fig24.json")}
        data[w]["errata.tex"] = (out / "errata.tex").read_text()
        assert (out / ".done" / "fig24.json").is_file()
    assert data["1"] == data["2"]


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


@needs_dask
@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="needs Linux /proc")
def test_ctrl_c_on_two_workers_exits_130_and_leaves_no_worker(tmp_path):
    """SIGINT while units run on a local cluster: one line, exit status 130, no
    traceback, and the worker processes are gone."""
    import signal
    import time

    proc = subprocess.Popen([sys.executable, "-m", "derivations.reproduce", "--quick",
                             "--out", str(tmp_path / "o"), "--cache", str(tmp_path / "c"),
                             "--workers", "2", "--only", "fig24", "fig16", "catenoid"],
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
                            env={**os.environ, "PYTHONPATH": ROOT})
    line = proc.stderr.readline()  # "N units to run on 2 worker processes (Dask)"
    assert "units to run on 2 worker processes" in line, line
    time.sleep(2)
    workers = _descendants(proc.pid)
    assert workers  # the cluster's processes are running
    proc.send_signal(signal.SIGINT)
    rest = proc.stderr.read()
    proc.stderr.close()
    assert proc.wait(timeout=120) == 130, rest
    assert "Traceback" not in rest and rest.strip().splitlines()[-1].startswith("interrupted")
    deadline = time.time() + 30
    while time.time() < deadline and any(os.path.exists(f"/proc/{w}") for w in workers):
        time.sleep(0.5)
    alive = [w for w in workers if os.path.exists(f"/proc/{w}")]
    zombies = []
    for w in alive:
        try:
            with open(f"/proc/{w}/stat") as fh:
                if fh.read().split(")")[-1].split()[0] == "Z":
                    zombies.append(w)
        except OSError:
            pass
    assert set(alive) <= set(zombies), alive
