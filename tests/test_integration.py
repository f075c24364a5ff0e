"""The end-to-end runs of the reproduction, each once: a serial run killed by SIGKILL
after its first figure and resumed, and a run of the same steps on two Dask workers;
the resumed files must equal the two-worker ones (both equal an uninterrupted serial
run: the figure data are deterministic).  Each run is a real process with its own
cache."""

from __future__ import annotations

import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

from numerics.support import parallel as par

ROOT = str(pathlib.Path(__file__).resolve().parents[1])
STEPS = ["catenoid", "fig16", "fig17", "fig24"]  # a formula, three figures (fig24 a trace)


def _reproduce(out, cache, workers):
    return [sys.executable, "-m", "derivations.reproduce", "--quick", "--out", str(out),
            "--cache", str(cache), "--workers", workers, "--only", *STEPS]


def _env(cache):
    return {**os.environ, "RINGVESICLE_CACHE": str(cache), "PYTHONPATH": ROOT}


def _results(out):
    files = {f"{s}.json": json.loads((out / f"{s}.json").read_text()) for s in STEPS[1:]}
    files["catenoid.tex"] = (out / "catenoid.tex").read_text()
    return files


@pytest.mark.slow  # 50-70 s: the default run's longest test (resuming is also tested on
# the sweep and the branch trace, two workers against serial in test_parallel.py)
@pytest.mark.skipif(not par.dask_available(), reason="Dask is not installed")
def test_killed_serial_reproduction_resumes_to_the_two_worker_files(tmp_path):
    out, cache = tmp_path / "serial", tmp_path / "cache-serial"
    proc = subprocess.Popen(_reproduce(out, cache, "1"), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, env=_env(cache))
    stamp = out / ".done" / "fig16.json"
    t0 = time.time()
    while not stamp.is_file() and time.time() - t0 < 300 and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert stamp.is_file()
    assert not (out / ".done" / "fig24.json").is_file(), "killed too late to test resuming"
    mtime = stamp.stat().st_mtime_ns
    rerun = subprocess.run(_reproduce(out, cache, "1"), capture_output=True, text=True,
                           timeout=600, env=_env(cache))
    assert rerun.returncode == 0, rerun.stderr[-2000:]
    assert "fig16: done before, kept" in rerun.stderr
    assert stamp.stat().st_mtime_ns == mtime  # the finished step was not redone

    two, cache2 = tmp_path / "two", tmp_path / "cache-two"
    run = subprocess.run(_reproduce(two, cache2, "2"), capture_output=True, text=True,
                         timeout=600, env=_env(cache2))
    assert run.returncode == 0, run.stderr[-3000:]
    assert "trace volume c_s = 0" in run.stderr  # fig24's trace ran as its own unit
    assert (two / ".done" / "fig24.json").is_file()
    assert _results(out) == _results(two)
