"""A branch diagram: h_B against r0 at c_s = 2.8, fixed area, folds and crossings
==============================================================================

Run as ``python examples/branch_diagram.py [--out DIR]``.

Traces the curve in both directions (double-precision continuation), refines
its folds at 15 digits and draws DIR/branches.png.  A trace is cached: a rerun
reads it.
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from numerics import branches  # noqa: E402

ap = argparse.ArgumentParser(description=(__doc__ or "").partition("\n")[0])
ap.add_argument("--out", type=pathlib.Path, default=pathlib.Path("example-output"))
out = ap.parse_args().out
out.mkdir(parents=True, exist_ok=True)

data = branches.traced_json("area", 2.8, dps=15, cache_dir=out / "cache")
fig, ax = plt.subplots(figsize=(5, 3.6))
for b in data["branches"]:
    pts = b["points"]
    ax.plot([p["r0"] for p in pts], [p["energy"] for p in pts], "-",
            label=f"from the {b['start'].replace('_', ' ')} ({'+' if b['direction'] > 0 else '-'})")
for f in data["folds"]:
    digits = f"{f['digits']} digits" if f.get("refined") else "not refined"
    print(f"fold ({f['kind']}): r0 = {f['r0']} ({digits})")
    ax.plot(float(f["r0"]), float(f["energy"]), "ks", ms=5)
for c in data["crossings"]:
    print(f"energy crossing: r0 = {c['r0']}")
    ax.plot(float(c["r0"]), float(c["energy"]), "r*", ms=8)
for e in data["events"]:
    print(f"event {e['kind']}: r0 = {e['r0']}")
ax.set_xlabel("$r_0$")
ax.set_ylabel("$h_B$")
ax.set_title("fixed area, $c_s = 2.8$: squares folds, stars energy crossings", fontsize=9)
ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(out / "branches.png", dpi=150)
print(f"wrote {out / 'branches.png'}")
