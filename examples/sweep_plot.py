"""A sweep along the branch from the sphere: h_B and f0 against r0
===============================================================

Run as ``python examples/sweep_plot.py [--out DIR]``.

Solves at 12 ring radii from 0.3 to 1.35 (fixed area, c_s = 0, 15 digits, each
checked), caches the points (rerun: nothing recomputed) and draws the bending
energy h_B and the ring force f0 against r0 into DIR/sweep.png.
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from numerics.tools.sweep import sweep  # noqa: E402

ap = argparse.ArgumentParser(description=(__doc__ or "").partition("\n")[0])
ap.add_argument("--out", type=pathlib.Path, default=pathlib.Path("example-output"))
out = ap.parse_args().out
out.mkdir(parents=True, exist_ok=True)

rows = sweep("area", 0, "0.3", "1.35", points=12, dps=15, cache_dir=out / "cache",
             progress=lambda i, n, r0, row, cached: print(f"[{i}/{n}] r0 = {r0}: "
                                                           f"{row['status']}"))
good = [r for r in rows if r["converged"]]
for r in rows:
    if not r["converged"] or r["notes"]:
        print(f"r0 = {r['r0']}: {r['status']}; {'; '.join(r['notes'])}")
r0 = [float(r["r0"]) for r in good]
fig, (a1, a2) = plt.subplots(1, 2, figsize=(8, 3.2))
a1.plot(r0, [float(r["energy"]) for r in good], "o-")
a1.set_xlabel("$r_0$")
a1.set_ylabel("$h_B$ (1 for the sphere)")
a2.plot(r0, [float(r["force"]) for r in good], "o-", color="C1")
a2.axhline(0, color="k", lw=0.5)
a2.set_xlabel("$r_0$")
a2.set_ylabel("$f_0$ (< 0: the ring constricts)")
fig.suptitle("fixed area, $c_s = 0$: every point converged and passed its digit check"
             if len(good) == len(rows) else "fixed area, $c_s = 0$", fontsize=9)
fig.tight_layout()
fig.savefig(out / "sweep.png", dpi=150)
print(f"wrote {out / 'sweep.png'}")
