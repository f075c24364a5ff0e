"""The phase maps (new, not in the paper): ``python -m derivations.phase --out DIR``.

For each constraint, the (c_s, r0) map of ``ringvesicle phase`` (numerics/branches/phase.py):
the number of smooth equilibria found and the piece of the lowest bending energy, with
the fold curves and their turning points, and the event curves (energy crossings,
central self-contacts) with where they end.  Writes ``phase_area.png/.pdf/.json`` and
``phase_volume.png/.pdf/.json``.  Ranges: fixed area c_s in [2, 3.2], fixed volume
[2, 3] (below 2 the curves have no fold in these ranges of r0); grid step ``--cs-step``
(default 0.1; the maps in docs/guide.md use 0.05).
"""

from __future__ import annotations

import argparse  # noqa: F401  (OneLineParser is an argparse parser)
import json
import pathlib
import sys

from derivations._out import make_dir, write
from numerics import drawing
from numerics.branches import phase
from numerics.support.arguments import OneLineParser, output_dir

RANGES = {"area": (2.0, 3.2), "volume": (2.0, 3.0)}
STEP, POINTS = 0.1, 120  # the reproduction's grid


def columns(constraint: str, step: float = STEP) -> list:
    """The c_s of the map's columns (each a branch trace the reproduction can run first)."""
    return phase.cs_grid(*RANGES[constraint], step)


def make(constraint: str, out: pathlib.Path, step: float = STEP, points: int = POINTS,
         cache_dir=None) -> list:
    """Compute and draw one constraint's map; the files written."""
    lo, hi = RANGES[constraint]
    data = phase.phase_map(constraint, lo, hi, step=step, points=points, cache_dir=cache_dir,
                           events=True)
    files = []
    for ext in ("png", "pdf"):
        path = out / f"phase_{constraint}.{ext}"
        drawing.draw_phase_map(data, path)
        files.append(path.name)
    write(out / f"phase_{constraint}.json", json.dumps(data))
    return files + [f"phase_{constraint}.json"]


def main(argv=None) -> int:
    ap = OneLineParser(description="The phase maps over (c_s, r0), both constraints "
                       "(new, not in the paper).")
    ap.add_argument("--out", required=True, type=lambda t: pathlib.Path(output_dir(t)),
                    help="directory to write into")
    ap.add_argument("--only", choices=sorted(RANGES), help="one constraint only")
    ap.add_argument("--cs-step", type=float, default=STEP, help=f"c_s step (default {STEP})")
    ns = ap.parse_args(argv)
    if not 0.01 <= ns.cs_step <= 0.5:
        sys.stderr.write(f"error: argument --cs-step: expected 0.01..0.5, got {ns.cs_step}\n")
        return 2
    if not make_dir(ns.out):
        return 2
    for constraint in [ns.only] if ns.only else sorted(RANGES):
        make(constraint, ns.out, ns.cs_step)
    return 0


if __name__ == "__main__":
    sys.exit(main())
