"""``ringvesicle sweep``: output, bad input, and resumption after SIGKILL (issue 7, part 4)."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

ARGS = ["--constraint", "area", "--cs", "0", "--from", "0.55", "--to", "0.95", "--points",
        "6", "--dps", "15", "--no-check"]


def _sweep(tmp, cache, out, wait=True):
    cmd = [sys.executable, "-m", "numerics.cli", "sweep", *ARGS, "--cache", str(cache),
           "--out", str(out)]
    if not wait:
        return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600)


def _rows(path):
    rows = json.loads(path.read_text())["rows"]
    for r in rows:
        r.pop("seconds")  # wall time differs between runs; everything else must not
    return rows


def test_sweep_killed_midway_resumes_without_recomputing(tmp_path):
    ref = _sweep(tmp_path, tmp_path / "cache_ref", tmp_path / "ref.json")
    assert ref.returncode == 0, ref.stderr
    cache = tmp_path / "cache"
    p = _sweep(tmp_path, cache, tmp_path / "out.json", wait=False)
    deadline = time.time() + 300
    while time.time() < deadline:  # kill once at least two points are finished
        if cache.is_dir() and len(list(cache.glob("*.json"))) >= 2:
            break
        time.sleep(0.05)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    assert p.returncode == -signal.SIGKILL
    finished = {f.name: f.read_text() for f in cache.glob("*.json")}
    assert 2 <= len(finished) < 6
    # a temporary file torn by the kill may remain (.*.tmp): it is never read as a point
    assert not (tmp_path / "out.json").exists()
    again = _sweep(tmp_path, cache, tmp_path / "out.json")
    assert again.returncode == 0, again.stderr
    assert again.stderr.count("(cached)") == len(finished)
    for name, text in finished.items():  # finished points untouched (same writer pid)
        assert (cache / name).read_text() == text
    assert _rows(tmp_path / "out.json") == _rows(tmp_path / "ref.json")


def test_sweep_csv_and_bad_inputs(tmp_path):
    from numerics import cli

    cache = tmp_path / "c"
    out = tmp_path / "s.csv"
    rc = cli.main(["sweep", *ARGS[:6], "--to", "0.6", "--points", "2", "--dps", "15",
                   "--no-check", "--cache", str(cache), "--out", str(out)])
    assert rc == 0
    lines = out.read_text().splitlines()
    assert lines[0].startswith("constraint,cs,r0") and len(lines) == 3


@pytest.mark.parametrize("extra,arg", [
    (["--out", "/nonexistent-dir/x.csv"], "--out"),
    (["--out", "x.txt"], "--out"),
    (["--points", "0"], "--points"),
    (["--cache", "/proc/forbidden"], "--cache"),
    (["--out", "/proc/x.csv"], "--out"),  # permission bits say writable (root): probed
])
def test_sweep_bad_input_one_line(tmp_path, extra, arg):
    cmd = [sys.executable, "-m", "numerics.cli", "sweep", "--constraint", "area", "--cs", "0",
           "--from", "0.5", "--to", "0.6", "--dps", "15", *extra]
    if "--cache" not in extra:
        cmd += ["--cache", str(tmp_path / "c")]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert p.returncode == 2, p.stderr
    assert p.stderr.count("\n") == 1 and arg in p.stderr and "Traceback" not in p.stderr


def test_sweep_from_past_sqrt2_names_the_argument(tmp_path):
    p = subprocess.run([sys.executable, "-m", "numerics.cli", "sweep", "--constraint", "area",
                        "--cs", "0", "--from", "0.5", "--to", "1.5", "--cache",
                        str(tmp_path / "c")], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "argument --to" in p.stderr


def test_failed_points_are_reported_and_not_cached(tmp_path):
    from numerics.tools import sweep

    cache = tmp_path / "c"
    rows = sweep.sweep("area", 0, "0.5", "0.6", 2, 40, check_digits=False, cache_dir=cache)
    assert all(r["converged"] for r in rows) and len(list(cache.glob("*.json"))) == 2
    # a point that fails (past the turn of the branch): in the output, not in the cache
    rows = sweep.sweep("volume", 2.5, "0.01", "0.01", 1, 15, check_digits=False,
                       cache_dir=cache)
    assert rows[0]["converged"] is False and "turns" in rows[0]["message"]
    assert len(list(cache.glob("*.json"))) == 2


def test_a_row_is_the_solve_json_and_keeps_its_notes(tmp_path):
    """Issue 14.1: past self-contact (fixed volume, c_s = 0, r0 = 1.7) `solve` notes that
    the poles have crossed; the sweep's row, its CSV line and its progress line say so."""
    from numerics import solve
    from numerics.tools import sweep

    lines = []
    rows = sweep.sweep("volume", 0, "1.6", "1.7", 2, 15, check_digits=False,
                       cache_dir=tmp_path / "c",
                       progress=lambda i, n, r0, row, cached: lines.append(row["notes"]))
    direct = solve("volume", 0, "1.7", 15, check_digits=False, throw=False).to_dict()
    assert set(rows[1]) == set(direct)  # every key of `solve --json`, c_pole and all
    for k in ("c_pole", "residuals", "working_dps", "notes", "branch"):
        assert rows[1][k] == direct[k], k
    assert not rows[0]["notes"] and any("z_pole < 0" in n for n in rows[1]["notes"])
    assert lines[1] == rows[1]["notes"]
    # CSV: one column per residual, the notes in one column; reads back
    import csv
    import io

    back = list(csv.DictReader(io.StringIO(sweep.render(rows, "csv"))))
    assert "z_pole < 0" in back[1]["notes"] and back[0]["notes"] == ""
    assert float(back[1]["residual_matching"]) == float(direct["residuals"]["matching"])
    assert back[1]["c_pole"] == direct["c_pole"]
    # and the command line's progress line flags it
    p = subprocess.run([sys.executable, "-m", "numerics.cli", "sweep", "--constraint", "volume",
                        "--cs", "0", "--from", "1.7", "--to", "1.7", "--points", "1", "--dps",
                        "15", "--no-check", "--cache", str(tmp_path / "c")],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and "note: z_pole < 0" in p.stderr and "(cached)" in p.stderr


def test_log_grid_is_geometric_to_the_working_digits():
    """--log: the points between the ends are a (b/a)^(i/(n-1)), exact where a short
    decimal is, else to dps + 10 digits (the grid's own claim); the ends as given."""
    import mpmath

    from numerics.tools.sweep import grid

    pts = grid("1e-4", "1e-1", 4, 30, log=True)
    assert pts == ["1e-4", "0.001", "0.01", "1e-1"]
    pts = grid("0.001", "0.5", 7, 30, log=True)
    ctx = mpmath.MPContext()
    ctx.dps = 60
    a, b = ctx.mpf("0.001"), ctx.mpf("0.5")
    for i, text in enumerate(pts):
        exact = a * (b / a) ** (ctx.mpf(i) / 6)
        assert abs(ctx.mpf(text) - exact) <= ctx.mpf(10) ** -39 * exact, (i, text)
    # linear spacing is unchanged by the option
    assert grid("0.5", "0.9", 5, 30) == ["0.5", "0.6", "0.7", "0.8", "0.9"]


def test_sweep_at_chosen_r0_from_numpy_and_its_table(tmp_path, monkeypatch):
    """The library takes any iterable of r0 (a numpy array: each double as its shortest
    decimal, exact) and ``table`` makes columns: a structured array without pandas
    (a DataFrame with it); the same points as the grid sweep give the same rows."""
    import numpy as np

    from numerics.tools import sweep as sw

    rows = sw.sweep("area", 0, r0=np.array([0.5, 0.7]), dps=15, check_digits=False,
                    cache_dir=tmp_path)
    assert [r["r0"] for r in rows] == ["0.5", "0.7"]
    grid_rows = sw.sweep("area", 0, "0.5", "0.7", 2, 15, check_digits=False,
                         cache_dir=tmp_path)
    strip = [{k: v for k, v in r.items() if k != "seconds"} for r in rows]
    assert strip == [{k: v for k, v in r.items() if k != "seconds"} for r in grid_rows]
    monkeypatch.setitem(sys.modules, "pandas", None)  # as where pandas is missing
    t = sw.table(rows)
    assert t.dtype.names == sw.CSV_COLUMNS and t["converged"].all()
    assert np.allclose(t["r0"], [0.5, 0.7])
    assert t["force"][0] == float(rows[0]["force"])
    expr = sw.table([dict(rows[0], r0="2*sqrt(2)/4", cs="2^(4/3)", force=None)])
    assert expr["r0"][0] == 2 ** 0.5 / 2 and abs(expr["cs"][0] - 2 ** (4 / 3)) < 1e-15
    assert np.isnan(expr["force"][0])
    with pytest.raises(sw.pb.InputError, match="r0"):
        sw.sweep("area", 0, r0=[0.5, 1.5], dps=15, cache_dir=tmp_path)
    with pytest.raises(sw.pb.InputError, match="r0"):
        sw.sweep("area", 0, "0.5", "0.7", r0=[0.6], dps=15, cache_dir=tmp_path)
    with pytest.raises(sw.pb.InputError, match="r0"):
        sw.sweep("area", 0, r0="0.5", dps=15, cache_dir=tmp_path)


def test_sweep_command_r0_list_and_file(tmp_path):
    """--r0 as a comma list and as @FILE (comments, spaces, an expression); with
    --from/--to, an empty item or a missing file: one line naming --r0, exit 2."""
    f = tmp_path / "r0.txt"
    f.write_text("0.5  # the first\n0.7, 2*sqrt(2)/4\n")
    base = [sys.executable, "-m", "numerics.cli", "sweep", "--constraint", "area", "--cs",
            "0", "--dps", "15", "--no-check", "--quiet", "--cache", str(tmp_path / "c")]
    run = subprocess.run(base + ["--r0", f"@{f}"], capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr
    assert [r["r0"] for r in json.loads(run.stdout)["rows"]] == ["0.5", "0.7", "2*sqrt(2)/4"]
    for extra in (["--r0", "0.5", "--from", "0.1"], ["--r0", "0.5,,0.6"],
                  ["--r0", f"@{tmp_path / 'missing'}"], ["--r0", "0.5", "--log"], []):
        bad = subprocess.run(base + extra, capture_output=True, text=True, timeout=600)
        assert bad.returncode == 2 and bad.stderr.count("\n") == 1, (extra, bad.stderr)
        assert ("--r0" in bad.stderr) or ("--from" in bad.stderr), bad.stderr
