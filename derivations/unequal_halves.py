"""The free shapes with unequal halves and their stability: ``python -m
derivations.unequal_halves --out DIR`` writes unequal_halves.json, unequal_halves.md and
(with matplotlib) unequal_halves.png.

Fixed area, c_s = 1 and 2, at ring radii below each pitchfork r0* (docs/stability.md):
the shape whose halves differ (``numerics.branches.sliding_asymmetric``, 20 digits,
digit-checked), its lowest eigenvalues with the membrane sliding and with a pinned ring
at its own area fraction, and the mirror-symmetric shape at the same r0 (its energy and
lowest odd m = 0 eigenvalue).  The figure: the energy barrier h_B - h_B(sym) against
r0* - r0 (log-log, slope 2 for a pitchfork's side branch), the two eigenvalues against
r0 (the -2 ratio of the normal form as r0 -> r0*), and the two shapes at the farthest
r0.  About two minutes on this machine.
"""

from __future__ import annotations

import math

from derivations._out import parse_out, write_json_md_figure
from numerics import solve
from numerics.branches import pinned as pn
from numerics.branches import sliding_asymmetric as sa

DPS = 20
# r0* from the two-half branch (docs/symmetry_breaking.md, double precision: a reference
# for the axis only; every number below is computed here)
CASES = (("1", 0.401651722, ("0.36", "0.38", "0.39", "0.395", "0.4")),
         ("2", 0.6124142718, ("0.57", "0.59", "0.6", "0.605", "0.61")))


def row(cs, r0, r0_star, progress=None):
    s = sa.solve_sliding_asymmetric(cs, r0, DPS)
    sliding = pn.pinned_stability(s, 1, ring="sliding")
    pinned = pn.pinned_stability(s, 0, ring="pinned")
    sym = solve("area", cs, r0, DPS)
    spec = sym.stability(m_max=1)
    odd = next(x for x in spec.sectors if x.m == 0 and x.parity == "odd")
    lam = sliding.sectors[0].eigenvalues[0]
    # the shapes are solved from the exact decimal r0; "distance" (to the double r0* of
    # CASES) only places the point on the figure's axis and in the barrier's fit
    out = {"cs": cs, "r0": r0, "distance": r0_star - float(r0),
           "area_fraction": str(s.alpha), "correct_digits": s.correct_digits,
           "status": s.status, "energy": str(s.energy), "force": str(s.force),
           "energy_symmetric": str(sym.energy), "force_symmetric": str(sym.force),
           "energy_gap": float(s.energy - sym.energy),
           "lowest_sliding": lam, "lowest_sliding_error": sliding.sectors[0].errors[0],
           "index_sliding": sliding.index, "index_pinned": pinned.index,
           "symmetric_lowest_odd": odd.eigenvalues[0], "symmetric_index": spec.index,
           "ratio": lam / odd.eigenvalues[0], "seconds": s.seconds}
    if progress:
        progress(f"c_s = {cs}, r0 = {r0}: alpha {out['area_fraction'][:12]}, index "
                 f"{out['index_sliding']}, gap {out['energy_gap']:.3e}")
    return out


def slope(rows):
    """The fitted exponent of the energy gap against r0* - r0 (least squares, log-log)."""
    pts = [(math.log(r["distance"]), math.log(r["energy_gap"])) for r in rows
           if r["distance"] > 0 and r["energy_gap"] > 0]
    n = len(pts)
    mx, my = sum(p[0] for p in pts) / n, sum(p[1] for p in pts) / n
    return sum((x - mx) * (y - my) for x, y in pts) / sum((x - mx) ** 2 for x, _ in pts)


def compute(progress=None):
    cases = []
    for cs, r0_star, r0s in CASES:
        rows = [row(cs, r0, r0_star, progress) for r0 in r0s]
        cases.append({"cs": cs, "r0_star": r0_star, "rows": rows, "gap_slope": slope(rows)})
    return {"dps": DPS, "cases": cases}


def render_md(data) -> str:
    lines = ["# The free shapes with unequal halves and their stability (fixed area)", "",
             "Written by `python -m derivations.unequal_halves`; docs/stability.md says what "
             f"is computed.  Shapes at {data['dps']} digits (digit-checked); eigenvalues of "
             "the second variation (double precision, m = 0, 1), lowest first.", "",
             "| c_s | r0 | alpha | digits | h_B - h_B(sym) | f0 | f0 (sym) | lowest, sliding "
             "| index sliding | index pinned | sym: lowest odd | sym index | ratio |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for case in data["cases"]:
        for r in case["rows"]:
            lines.append(
                f"| {r['cs']} | {r['r0']} | {r['area_fraction'][:14]} | "
                f"{r['correct_digits']:.0f} | {r['energy_gap']:.4e} | {r['force'][:12]} | "
                f"{r['force_symmetric'][:12]} | {r['lowest_sliding']:.6f} | "
                f"{r['index_sliding']} | {r['index_pinned']} | "
                f"{r['symmetric_lowest_odd']:.6f} | {r['symmetric_index']} | "
                f"{r['ratio']:.3f} |")
    lines += ["", "Fitted exponent of h_B - h_B(sym) against r0* - r0 (a pitchfork's side "
              "branch: 2): " + ", ".join(f"c_s = {c['cs']}: {c['gap_slope']:.3f}"
                                         for c in data["cases"]), ""]
    return "\n".join(lines)


def figure(data, path) -> None:
    from numerics import drawing

    plt = drawing.pyplot()
    fig = plt.figure(figsize=(10.5, 7.0), layout="constrained")
    grid = fig.add_gridspec(2, 2)
    ax_g, ax_l = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
    for i, case in enumerate(data["cases"]):
        rows, col = case["rows"], f"C{i}"
        d = [r["distance"] for r in rows]
        ax_g.loglog(d, [r["energy_gap"] for r in rows], "o-", color=col,
                    label=f"$c_s = {case['cs']}$ (slope {case['gap_slope']:.2f})")
        r0 = [float(r["r0"]) for r in rows]
        ax_l.plot(r0, [r["lowest_sliding"] for r in rows], "o-", color=col,
                  label=f"unequal halves, $c_s = {case['cs']}$")
        ax_l.plot(r0, [r["symmetric_lowest_odd"] for r in rows], "s--", color=col,
                  mfc="none", label=f"symmetric (odd), $c_s = {case['cs']}$")
        ax_l.axvline(case["r0_star"], color=col, lw=0.6, ls=":")
    from matplotlib.ticker import NullFormatter

    ax_g.xaxis.set_minor_formatter(NullFormatter())  # the decades only: no overprinting
    ax_g.set_xlabel("$r_0^* - r_0$")
    ax_g.set_ylabel("$h_B - h_B^{\\mathrm{sym}}$ (the barrier to sliding)")
    ax_g.legend(fontsize=8)
    ax_g.set_title("Fixed area: the shapes with unequal halves lie above the symmetric one",
                   fontsize=9)
    ax_l.axhline(0, color="0.6", lw=0.6)
    ax_l.set_xlabel("$r_0$ (dotted: the pitchforks $r_0^*$)")
    ax_l.set_ylabel("lowest $m = 0$ eigenvalue")
    ax_l.legend(fontsize=7)
    ax_l.set_title("Unequal halves: index 1 (saddles); symmetric: stable below $r_0^*$",
                   fontsize=9)
    case = data["cases"][0]
    far = case["rows"][0]
    s = sa.solve_sliding_asymmetric(case["cs"], far["r0"], 16, check_digits=False)
    sym = pn.solve_pinned(case["cs"], far["r0"], "0.5", 16, check_digits=False)
    for j, (shape, what) in enumerate(((s, "unequal halves (saddle)"),
                                      (sym, "symmetric (stable)"))):
        ax = fig.add_subplot(grid[1, j])
        drawing.draw_pinned(shape, ax, colorbar=False)
        ax.set_xlim(-1.6, 1.6)  # the same frame for both: the halves' sizes compare
        ax.set_ylim(-2.2, 2.2)
        ax.set_title(f"$c_s = {case['cs']}$, $r_0 = {far['r0']}$: {what}, area fraction "
                     f"above {float(shape.alpha):.4f}, $h_B$ = {float(shape.energy):.6f}",
                     fontsize=8)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv=None) -> int:
    out = parse_out(__doc__.splitlines()[0], argv)
    data = compute(progress=lambda text: print(text, flush=True))
    return write_json_md_figure(out, "unequal_halves", data, render_md, figure)


if __name__ == "__main__":
    raise SystemExit(main())
