"""Byte-identical outputs before and after a refactoring (issue 25's rule).

    python dev/same_outputs.py capture OUT [--parts solve,branches,quick,tables]
    python dev/same_outputs.py compare OLD NEW

``capture`` runs, with the ``numerics`` and ``derivations`` found first on the path
(``PYTHONPATH=OLD_CHECKOUT`` for an old tree), every output the rule names and
writes them under OUT with their timings removed:

* ``solve/``: ``ringvesicle solve --json`` at five scenes (both constraints, both
  sides, a stiff disc-side and a small-neck one), without ``seconds``;
* ``branches/``: ``ringvesicle branches --json --points`` at three c_s (a plain
  curve, folds and a closing neck, fixed volume with self-contact), without
  ``seconds``, with its own empty cache;
* ``quick/``: ``python -m derivations.reproduce --quick`` (index.md without its
  timing lines, no stamps; figure files compared by their data, not their metadata);
* ``tables/``: ``python -m derivations.tables`` at dps 15 (the full set, 2 workers).

``compare`` lists every file that differs (exit 1) or says all are identical.
Developer tooling: not part of the installed package.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import time

SOLVES = [  # (name, arguments)
    ("area_0_0.5_dps30", ["--constraint", "area", "--cs", "0", "--r0", "0.5", "--dps", "30"]),
    ("area_3_1.3_dps20", ["--constraint", "area", "--cs", "3", "--r0", "1.3", "--dps", "20"]),
    ("area_0_1.41_dps20", ["--constraint", "area", "--cs", "0", "--r0", "1.41", "--dps", "20"]),
    ("volume_2_0.3_dps20", ["--constraint", "volume", "--cs", "2", "--r0", "0.3", "--dps", "20"]),
    ("volume_-1_1.5_dps25", ["--constraint", "volume", "--cs", "-1", "--r0", "1.5",
                             "--dps", "25"]),
    ("area_0_1e-3_dps20", ["--constraint", "area", "--cs", "0", "--r0", "1e-3", "--dps", "20"]),
]
BRANCHES = [
    ("area_0", ["--constraint", "area", "--cs", "0"]),
    ("area_3", ["--constraint", "area", "--cs", "3"]),
    ("volume_2.5", ["--constraint", "volume", "--cs", "2.5"]),
]
TIMING_KEYS = {"seconds", "elapsed", "wall_seconds"}


def _strip(obj):
    if isinstance(obj, dict):
        return {k: _strip(v) for k, v in obj.items() if k not in TIMING_KEYS}
    if isinstance(obj, list):
        return [_strip(v) for v in obj]
    return obj


def _run(args, env, log):
    t0 = time.perf_counter()
    out = subprocess.run(args, capture_output=True, text=True, env=env)
    log.append(f"{time.perf_counter() - t0:8.1f} s  {' '.join(args[1:])}  (exit {out.returncode})")
    print(log[-1], file=sys.stderr, flush=True)
    if out.returncode != 0:
        raise SystemExit(f"failed: {' '.join(args)}\n{out.stderr[-2000:]}")
    return out.stdout


def _json_out(path: pathlib.Path, text: str):
    path.write_text(json.dumps(_strip(json.loads(text)), indent=1, sort_keys=True) + "\n")


def _image_digest(path: pathlib.Path) -> str:
    """The pixels of a PNG (matplotlib writes its version into the metadata) or the
    drawing of a PDF/SVG without its creation date."""
    if path.suffix == ".png":
        import matplotlib.image as mpimg  # noqa: PLC0415  (only when figures are compared)
        return hashlib.sha256(mpimg.imread(path).tobytes()).hexdigest()
    data = path.read_bytes()
    data = re.sub(rb"/CreationDate \([^)]*\)|<dc:date>[^<]*</dc:date>", b"", data)
    return hashlib.sha256(data).hexdigest()


def capture(out: pathlib.Path, parts):
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    cache = pathlib.Path(tempfile.mkdtemp(prefix="same-outputs-cache-"))
    env["RINGVESICLE_CACHE"] = str(cache)
    py = sys.executable
    log = []
    if "solve" in parts:
        (out / "solve").mkdir(exist_ok=True)
        for name, args in SOLVES:
            _json_out(out / "solve" / f"{name}.json",
                      _run([py, "-m", "numerics.cli", "solve", *args, "--json"], env, log))
    if "branches" in parts:
        (out / "branches").mkdir(exist_ok=True)
        for name, args in BRANCHES:
            _json_out(out / "branches" / f"{name}.json", _run(
                [py, "-m", "numerics.cli", "branches", *args, "--dps", "15", "--json",
                 "--points", "--cache", str(cache / "branches")], env, log))
    if "quick" in parts:
        q = out / "quick"
        shutil.rmtree(q, ignore_errors=True)
        _run([py, "-m", "derivations.reproduce", "--out", str(q), "--quick",
              "--cache", str(cache / "quick")], env, log)
        _normalise_tree(q)
    if "tables" in parts:
        t = out / "tables"
        shutil.rmtree(t, ignore_errors=True)
        _run([py, "-m", "derivations.tables", "--out", str(t), "--dps", "15",
              "--workers", "2", "--cache", str(cache / "tables")], env, log)
        _normalise_tree(t)
    (out / "timings.txt").write_text("\n".join(log) + "\n")
    shutil.rmtree(cache, ignore_errors=True)


def _normalise_tree(root: pathlib.Path):
    shutil.rmtree(root / ".done", ignore_errors=True)
    for p in sorted(root.rglob("*")):
        if p.is_dir():
            continue
        if p.suffix in (".png", ".pdf", ".svg"):
            p.with_name(p.name + ".digest").write_text(_image_digest(p) + "\n")
            p.unlink()
        elif p.suffix == ".json":
            try:
                _json_out(p, p.read_text())
            except json.JSONDecodeError:
                pass
        elif p.suffix == ".md":
            lines = [ln for ln in p.read_text().splitlines()
                     if not re.search(r"\d+(\.\d+)? ?(s|seconds|minutes)\b", ln)]
            p.write_text("\n".join(lines) + "\n")


def compare(a: pathlib.Path, b: pathlib.Path) -> int:
    def files(root):
        return {p.relative_to(root) for p in root.rglob("*") if p.is_file()
                and p.name != "timings.txt"}
    fa, fb = files(a), files(b)
    parts = {p.parts[0] for p in fa} & {p.parts[0] for p in fb}
    for part in sorted({p.parts[0] for p in fa | fb} - parts):
        print(f"{part}: captured on one side only, not compared")
    fa = {p for p in fa if p.parts[0] in parts}
    fb = {p for p in fb if p.parts[0] in parts}
    bad = sorted(str(p) + " (only in " + (str(a) if p in fa else str(b)) + ")"
                 for p in fa ^ fb)
    for p in sorted(fa & fb):
        if (a / p).read_bytes() != (b / p).read_bytes():
            bad.append(f"{p} differs")
    for line in bad:
        print(line)
    print(f"{len(fa & fb)} files compared, {len(bad)} differences")
    return 1 if bad else 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("capture")
    c.add_argument("out", type=pathlib.Path)
    c.add_argument("--parts", default="solve,branches,quick,tables")
    d = sub.add_parser("compare")
    d.add_argument("old", type=pathlib.Path)
    d.add_argument("new", type=pathlib.Path)
    ns = ap.parse_args(argv)
    if ns.cmd == "capture":
        capture(ns.out, set(ns.parts.split(",")))
        return 0
    return compare(ns.old, ns.new)


if __name__ == "__main__":
    raise SystemExit(main())
