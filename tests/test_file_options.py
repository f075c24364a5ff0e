"""Every file option of every command and derivation script is checked before computing
(issue 14.2): a missing, unwritable, non-directory or odd path is bad input -- one line
naming the option, exit status 2, no traceback, nothing computed."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

CLI = [sys.executable, "-m", "numerics.cli"]
SHAPE = ["--constraint", "area", "--cs", "0"]
# (command, the option, "file" or "dir"); every command would compute for a long time
OPTIONS = [
    (CLI + ["solve", *SHAPE, "--r0", "1e-4", "--dps", "300"], "--plot", "file"),
    (CLI + ["solve", *SHAPE, "--r0", "1e-4", "--dps", "300"], "--profile", "file"),
    (CLI + ["sweep", *SHAPE, "--from", "0.5", "--to", "0.9", "--points", "50"], "--out",
     "file"),
    (CLI + ["sweep", *SHAPE, "--from", "0.5", "--to", "0.9", "--points", "50"], "--cache",
     "dir"),
    (CLI + ["branches", *SHAPE, "--dps", "30"], "--cache", "dir"),
    (CLI + ["folds", *SHAPE], "--plot", "file"),
    (CLI + ["phase", "--constraint", "area", "--cs-from", "2", "--cs-to", "3"], "--plot", "file"),
    (CLI + ["phase", "--constraint", "area", "--cs-from", "2", "--cs-to", "3"], "--cache", "dir"),
    (CLI + ["bench"], "--plot", "file"),
    (CLI + ["bench"], "--before", "existing dir"),
    ([sys.executable, "-m", "derivations.tables"], "--out", "dir"),
    ([sys.executable, "-m", "derivations.tables", "--out", "{tmp}/t"], "--cache", "dir"),
    ([sys.executable, "-m", "derivations.figures"], "--out", "dir"),
    ([sys.executable, "-m", "derivations.figures", "--out", "{tmp}/f"], "--cache", "dir"),
    ([sys.executable, "-m", "derivations.reproduce"], "--out", "dir"),
    ([sys.executable, "-m", "derivations.reproduce", "--out", "{tmp}/r"], "--cache", "dir"),
    ([sys.executable, "-m", "derivations.limits"], "--out", "dir"),
    ([sys.executable, "-m", "derivations.phase"], "--out", "dir"),
    ([sys.executable, "-m", "derivations.catenoid"], "--out", "dir"),
    ([sys.executable, "-m", "derivations.generate_shape"], "--out", "file"),
    ([sys.executable, "-m", "derivations.generate_asymptotic"], "--out", "file"),
]
SUFFIX = {"--plot": ".png", "--profile": ".csv", "--out": ".csv"}


def bad_values(option, kind, tmp):
    afile = tmp / "a-file"
    afile.write_text("")
    ext = {"derivations.generate_shape": ".py"}.get(option, SUFFIX.get(option, ".py"))
    if kind == "file":
        return [f"/nonexistent-dir/x{ext}", f"/proc/x{ext}", str(afile) + f"/x{ext}",
                str(tmp), ""]
    if kind == "existing dir":
        return ["/nonexistent-dir", str(afile), ""]
    return ["/proc/ringvesicle-x", str(afile), str(afile) + "/sub", ""]


@pytest.mark.parametrize("argv, option, kind", OPTIONS,
                         ids=[f"{' '.join(a[2:4])} {o}" for a, o, _ in OPTIONS])
def test_bad_path_is_refused_before_computing(tmp_path, argv, option, kind, capsys,
                                             monkeypatch):
    """The first bad value through a real process (``python -m ...``: the exit status and
    the stream a user sees), the others through the same ``main(argv)`` in this process
    (a process start costs about a second, 0.1 s of such runs per value here)."""
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    module, args = argv[2], argv[3:]
    main = importlib.import_module(module).main
    monkeypatch.chdir(tmp_path)
    for k, value in enumerate(bad_values(option, kind, tmp_path)):
        if "generate_" in module and value.endswith(".csv"):
            value = value[:-4] + ".py"
        if k == 0:
            p = subprocess.run(argv + [option, value], capture_output=True, text=True,
                               timeout=60, cwd=tmp_path)
            code, out, err = p.returncode, p.stdout, p.stderr
        else:
            try:
                code = main(args + [option, value])
            except SystemExit as exc:
                code = exc.code
            out, err = capsys.readouterr()
        assert code == 2, (value, err[-500:])
        assert err.count("\n") == 1 and f"argument {option}" in err, (value, err)
        assert "Traceback" not in err and out == "", value


def test_odd_but_valid_paths_work(tmp_path):
    """Spaces, non-ASCII letters, a relative name: written as asked."""
    odd = tmp_path / "dir with space é"
    odd.mkdir()
    p = subprocess.run(CLI + ["solve", *SHAPE, "--r0", "0.7", "--dps", "15", "--no-check",
                              "--profile", str(odd / "shape ü.csv"), "--samples", "5"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert (odd / "shape ü.csv").read_text().count("\n") == 6
    rel = subprocess.run(CLI + ["sweep", *SHAPE, "--from", "0.7", "--to", "0.7", "--points",
                                "1", "--dps", "15", "--no-check", "--cache", "c",
                                "--out", "rows.json"],
                         capture_output=True, text=True, timeout=120, cwd=odd)
    assert rel.returncode == 0, rel.stderr
    assert (odd / "rows.json").is_file() and (odd / "c").is_dir()
