"""A ring that lipids cannot pass: ``python -m derivations.pinned_ring --out DIR`` writes
pinned_ring.json, pinned_ring.md and (with matplotlib) pinned_ring.png.

Fixed area, c_s = 0: the ring's force and the energy against r0 at the area fractions
ALPHAS above the ring (each curve traced from its exact cut sphere, double precision),
the shapes at r0 = SHAPE_R0, a table of the same shapes at 20 digits (each with its
digit check), the law dh_B/d alpha = (mu_down - mu_up)/2, and, at c_s = 1, the
symmetric shape's loss of stability against sliding located from the pinned family
alone (where d^2 h_B / d alpha^2 at alpha = 1/2 vanishes) beside the second
variation's zero of the odd eigenvalue.  About a minute on this machine.
"""

from __future__ import annotations

import mpmath

from derivations._out import parse_out, write_json_md_figure
from numerics.branches import pinned as pn

CS = "0"
ALPHAS = ("0.5", "0.4", "0.3", "0.2", "0.1")
R0_LOW = 0.05  # each trace runs from its sphere down to here and up to near its disc
UP_MARGIN = 0.97  # ... to this fraction of 2 sqrt(min(alpha, 1 - alpha))
FIGURE_STEP = 0.04  # the traces' largest step in eta (ln r0, or -ln(r_max - r0))
SHAPE_R0 = "0.5"
TABLE_ALPHAS = ("0.5", "0.4", "0.3", "0.2", "0.15")
TABLE_DPS = 20
# c_s = 1: the odd m = 0 eigenvalue of the symmetric shape vanishes at r0 = 0.40165172
# (docs/stability.md, 6.6 digits; the two-half sliding branch: 0.401651722)
PITCHFORK_CS, PITCHFORK_BRACKET = "1", ("0.39", "0.41")
PITCHFORK_DELTA = "1e-8"  # alpha = 1/2 + delta for the slope of mu_down - mu_up
PITCHFORK_DPS = 30


def traces(progress=None):
    out = []
    for a in ALPHAS:
        r_max = 2 * min(float(a), 1 - float(a)) ** 0.5
        down, end_d = pn.trace(CS, a, R0_LOW, max_step=FIGURE_STEP, progress=progress)
        up, end_u = pn.trace(CS, a, UP_MARGIN * r_max, max_step=FIGURE_STEP,
                             progress=progress)
        pts = [p.as_dict() for p in reversed(down[1:])] + [p.as_dict() for p in up]
        out.append({"alpha": a, "sphere_r0": pn.sphere_radius(a), "r0_max": r_max,
                    "points": pts, "endings": [end_d, end_u],
                    "max_residual": max(p["residual"] for p in pts)})
    return out


def table(progress=None):
    rows = []
    for a in TABLE_ALPHAS:
        s = pn.solve_pinned(CS, SHAPE_R0, a, TABLE_DPS)
        d = s.to_dict()
        rows.append({k: d[k] for k in ("area_fraction", "force", "energy", "theta_ring",
                                       "mu_up", "mu_down", "z_pole_up", "z_pole_down",
                                       "correct_digits", "status", "seconds")})
        if progress:
            progress(f"alpha = {a}: {d['status']}, {d['correct_digits']} digits")
    return rows


def tension_law():
    """dh_B/d alpha against (mu_down - mu_up)/2 at r0 = SHAPE_R0, alpha = 0.3 (a central
    difference of two 30-digit solves, step 1e-8)."""
    ctx = mpmath.MPContext()
    ctx.dps = 40
    h = ctx.mpf("1e-8")
    e = [pn.solve_pinned(CS, SHAPE_R0, ctx.nstr(ctx.mpf("0.3") + k * h, 30), 30,
                         check_digits=False).energy for k in (-1, 1)]
    s = pn.solve_pinned(CS, SHAPE_R0, "0.3", 30, check_digits=False)
    lhs = (e[1] - e[0]) / (2 * h)
    rhs = (s.mu_down - s.mu_up) / 2
    return {"alpha": "0.3", "r0": SHAPE_R0, "dh_dalpha": ctx.nstr(lhs, 16),
            "half_tension_difference": ctx.nstr(rhs, 16),
            "relative_difference": float(abs(lhs - rhs) / abs(rhs))}


def stiffness_against_sliding(r0, ctx):
    """d(mu_down - mu_up)/d alpha at alpha = 1/2 (= 2 d^2 h_B / d alpha^2), from the
    pinned shape at alpha = 1/2 + delta (mu_down - mu_up is odd about 1/2)."""
    d = ctx.mpf(PITCHFORK_DELTA)
    s = pn.solve_pinned(PITCHFORK_CS, r0, ctx.nstr(ctx.mpf("0.5") + d, 40), PITCHFORK_DPS,
                        check_digits=False)
    return (s.mu_down - s.mu_up) / d


def pitchfork(progress=None):
    """The r0 at which d^2 h_B / d alpha^2 (alpha = 1/2) changes sign at c_s = 1: secant
    in r0 from the bracket to 10 digits."""
    ctx = mpmath.MPContext()
    ctx.dps = 40
    a, b = (ctx.mpf(v) for v in PITCHFORK_BRACKET)
    ga, gb = (stiffness_against_sliding(ctx.nstr(v, 30), ctx) for v in (a, b))
    if ga * gb > 0:
        return {"found": False, "why": "no sign change in the bracket"}
    history = []
    for _ in range(30):
        c = b - gb * (b - a) / (gb - ga)
        gc = stiffness_against_sliding(ctx.nstr(c, 30), ctx)
        history.append(float(c))
        if progress:
            progress(f"pitchfork: r0 = {ctx.nstr(c, 14)}, slope {ctx.nstr(gc, 5)}")
        a, ga, b, gb = b, gb, c, gc
        if abs(b - a) < ctx.mpf("1e-12"):
            break
    return {"found": True, "cs": PITCHFORK_CS, "r0": ctx.nstr(b, 12),
            "last_change": float(abs(b - a)), "slopes_at_bracket": [float(ga), float(gb)],
            "iterations": len(history),
            "odd_eigenvalue_zero": "0.40165172", "two_half_branch": "0.401651722"}


def compute(progress=None):
    say = progress or (lambda text: None)
    return {"cs": CS, "traces": traces(), "table": table(say), "tension_law": tension_law(),
            "pitchfork": pitchfork(say)}


def render_md(data) -> str:
    lines = ["# A ring that lipids cannot pass (fixed area, c_s = 0)", "",
             "Written by `python -m derivations.pinned_ring`; docs/pinned_ring.md says "
             "what is computed.", "",
             f"## The shapes at r0 = {SHAPE_R0}, {TABLE_DPS} digits (each digit-checked)", "",
             "| alpha | f0 | h_B | Theta at the ring | mu up | mu down | digits |",
             "|---|---|---|---|---|---|---|"]
    for r in data["table"]:
        lines.append(f"| {r['area_fraction']} | {r['force']} | {r['energy']} | "
                     f"{r['theta_ring']} | {r['mu_up']} | {r['mu_down']} | "
                     f"{r['correct_digits']} |")
    t = data["tension_law"]
    lines += ["", "## dh_B/d alpha = (mu_down - mu_up)/2", "",
              f"At r0 = {t['r0']}, alpha = {t['alpha']} (central difference of two 30-digit "
              f"solves, step 1e-8): dh_B/d alpha = {t['dh_dalpha']}, (mu_down - mu_up)/2 = "
              f"{t['half_tension_difference']}; relative difference "
              f"{t['relative_difference']:.1e}.", ""]
    p = data["pitchfork"]
    lines += ["## Where the symmetric shape stops resisting sliding (c_s = 1)", ""]
    if p["found"]:
        lines += [f"d^2 h_B / d alpha^2 at alpha = 1/2 changes sign at r0 = {p['r0']} "
                  f"(secant, last change {p['last_change']:.1e}; from the pinned family "
                  f"alone); the second variation's odd eigenvalue vanishes at "
                  f"{p['odd_eigenvalue_zero']} and the two-half sliding branch leaves at "
                  f"{p['two_half_branch']} (docs/stability.md).", ""]
    else:
        lines += [f"not found: {p['why']}", ""]
    lines += ["## The traces (double precision)", "",
              "| alpha | sphere at r0 | r0 range | points | largest residual | endings |",
              "|---|---|---|---|---|---|"]
    for tr in data["traces"]:
        pts = tr["points"]
        lines.append(f"| {tr['alpha']} | {tr['sphere_r0']:.6f} | {pts[0]['r0']:.4g} .. "
                     f"{pts[-1]['r0']:.4g} | {len(pts)} | {tr['max_residual']:.1e} | "
                     f"{'; '.join(tr['endings'])} |")
    return "\n".join(lines) + "\n"


def figure(data, path) -> None:
    from numerics import drawing

    plt = drawing.pyplot()
    fig = plt.figure(figsize=(10.5, 7.2), layout="constrained")
    grid = fig.add_gridspec(2, 3, height_ratios=(1.0, 1.0))
    ax_f, ax_h = fig.add_subplot(grid[0, :2]), fig.add_subplot(grid[0, 2])
    for i, tr in enumerate(data["traces"]):
        r = [p["r0"] for p in tr["points"]]
        col = f"C{i}"
        ax_f.plot(r, [p["force"] for p in tr["points"]], color=col,
                  label=f"$\\alpha = {tr['alpha']}$")
        ax_h.plot(r, [p["energy"] for p in tr["points"]], color=col)
        ax_f.plot([tr["sphere_r0"]], [0], "o", color=col, ms=4)
        ax_h.plot([tr["sphere_r0"]], [1], "o", color=col, ms=4)
    ax_f.set_yscale("symlog", linthresh=50)  # linear over the constricting forces
    ticks = [-60, -40, -20, 0, 20, 40, 100, 300, 1000, 3000]
    ax_f.set_yticks(ticks, [str(t) for t in ticks])
    ax_f.axhline(0, color="0.6", lw=0.6)
    ax_f.set_xlabel("$r_0$")
    ax_f.set_ylabel("ring force $f_0$ (< 0 constricts; linear within $\\pm 50$)")
    ax_f.legend(fontsize=8, title="area fraction above", title_fontsize=8)
    worst = max(tr["max_residual"] for tr in data["traces"])
    ax_f.set_title("Pinned ring, fixed area, $c_s = 0$ (dots: the cut spheres, $f_0 = 0$; "
                   f"double precision, residuals <= {worst:.1e})", fontsize=9)
    ax_h.set_xlabel("$r_0$")
    ax_h.set_ylabel("$h_B$")
    for j, a in enumerate(("0.5", "0.3", "0.15")):
        ax = fig.add_subplot(grid[1, j])
        s = pn.solve_pinned(data["cs"], SHAPE_R0, a, 16, check_digits=False)
        drawing.draw_pinned(s, ax, colorbar=False)
        ax.set_title(f"$r_0 = {SHAPE_R0}$, $\\alpha = {a}$: $f_0$ = {float(s.force):.4g}, "
                     f"$h_B$ = {float(s.energy):.5f}", fontsize=8)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv=None) -> int:
    out = parse_out(__doc__.splitlines()[0], argv)
    data = compute(progress=lambda text: print(text, flush=True))
    return write_json_md_figure(out, "pinned_ring", data, render_md, figure)


if __name__ == "__main__":
    raise SystemExit(main())
