"""Drawing a shape as the paper's figures do (matplotlib, imported only here and only
when a figure is drawn: the extra ``[plot]``).

The meridian is mirrored into the four quadrants, coloured by the bending
energy density kappa^2 / 2 = (k - c_s)^2 / 2, the ring is two red dots at
(+-r0, 0), the aspect ratio is equal.  Used by ``Shape.plot`` and by the
figure scripts (``derivations.figures``).
"""

from __future__ import annotations

import math

import numpy as np

from asymptotics.inputs import exact_real

from .support.signals import held_interrupts

PLOT_EXTRA = "pip install 'ringvesicle[plot]'"
RING_COLOR = "crimson"
CMAP = "viridis"


def pyplot():
    """matplotlib's pyplot on the non-interactive Agg backend unless one is already chosen
    (an ImportError naming the extra if matplotlib is not installed)."""
    try:  # the optional extra [plot]: imported when a figure is drawn, Ctrl-C held
        with held_interrupts():  # (an interrupted extension module raises ImportError)
            import matplotlib
            import matplotlib.pyplot as plt
    except ImportError as exc:
        raise ImportError(f"drawing needs matplotlib ({PLOT_EXTRA})") from exc
    del matplotlib
    return plt


def colored_line(ax, x, y, c, norm, cmap=CMAP, lw=2.0):
    """A polyline coloured by the values c at its points (the mean of each segment's ends)."""
    from matplotlib.collections import LineCollection  # see pyplot()

    pts = np.column_stack([x, y])
    segs = np.stack([pts[:-1], pts[1:]], axis=1)
    lc = LineCollection(segs, cmap=cmap, norm=norm, linewidths=lw)
    lc.set_array(0.5 * (np.asarray(c[:-1]) + np.asarray(c[1:])))
    ax.add_collection(lc)
    return lc


def meridian_quadrants(ax, r, z, e, norm, cmap=CMAP, lw=2.0):
    """The meridian (r, z) mirrored about the axis and the equator, coloured by e."""
    for sx in (1, -1):
        for sz in (1, -1):
            colored_line(ax, sx * np.asarray(r), sz * np.asarray(z), e, norm, cmap, lw)


def energy_norm(values):
    """Colour scale of the energy density: 0 to its 99th percentile (robust to the pole)."""
    from matplotlib.colors import Normalize  # see pyplot()

    vals = np.asarray(values, dtype=float)
    vals = vals[np.isfinite(vals)]
    top = float(np.percentile(vals, 99)) if vals.size else 1.0
    return Normalize(0.0, top or 1.0)


def ring(ax, r0, ms=4):
    """The ring: two red dots at (+-r0, 0)."""
    ax.plot([r0, -r0], [0, 0], "o", color=RING_COLOR, ms=ms, zorder=3)


def draw_shape(shape, ax=None, n: int = 400, colorbar: bool = True, cmap=CMAP):
    """Draw ``shape`` (a converged ``Shape``) on ``ax`` (a new figure if None); the axes."""
    if shape.profile is None:
        raise ValueError(f"shape: expected a converged shape, got status {shape.status!r}")
    plt = pyplot()
    if ax is None:
        # a layout engine: a plain savefig keeps the axis labels inside the image (without
        # one the z label fell off the left edge)
        _fig, ax = plt.subplots(figsize=(4.6, 4.0), layout="compressed")
    s = shape.profile.sample(n)
    norm = energy_norm(s.energy_density)
    meridian_quadrants(ax, s.r, s.z, s.energy_density, norm, cmap)
    r0 = float(shape.r0)
    ring(ax, r0)
    ext = max(float(np.nanmax(s.r)), float(np.nanmax(np.abs(s.z)))) * 1.08
    ax.set_xlim(-ext, ext)
    ax.set_ylim(-ext, ext)
    ax.set_aspect("equal")
    ax.set_xlabel("$r$")
    ax.set_ylabel("$z$")
    which = "area, $a = 1$" if shape.constraint == "area" else "volume, $v = 1$"
    cs_text, r0_text = (getattr(v, "text", v) for v in (shape.cs, shape.r0))  # as given
    branch = "" if shape.branch == "sphere" else f", branch {shape.branch}"
    ax.set_title(f"fixed {which}, $c_s = {cs_text}$, $r_0 = {r0_text}${branch}", fontsize=9)
    if colorbar:
        sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
        ax.figure.colorbar(sm, ax=ax, shrink=0.8, label="energy density $(k - c_s)^2/2$")
    return ax


def draw_pinned(shape, ax=None, n: int = 400, colorbar: bool = True, cmap=CMAP):
    """Draw a pinned-ring shape (``branches.pinned.PinnedShape``, converged): each half's
    meridian mirrored about the axis, the upper one above the ring's plane and the lower
    one below it, coloured by the energy density; the axes."""
    if not shape.profiles:
        raise ValueError(f"shape: expected a converged shape, got status {shape.status!r}")
    plt = pyplot()
    if ax is None:
        _fig, ax = plt.subplots(figsize=(4.6, 4.0), layout="compressed")
    up, down = (p.sample(n) for p in shape.profiles)
    norm = energy_norm(np.concatenate([up.energy_density, down.energy_density]))
    for s, sz in ((up, 1), (down, -1)):
        for sx in (1, -1):
            colored_line(ax, sx * s.r, sz * s.z, s.energy_density, norm, cmap, 2.0)
    ring(ax, float(shape.r0))
    ext = max(float(np.nanmax(np.concatenate([up.r, down.r]))),
              float(np.nanmax(np.abs(np.concatenate([up.z, down.z]))))) * 1.08
    ax.set_xlim(-ext, ext)
    ax.set_ylim(-ext, ext)
    ax.set_aspect("equal")
    ax.set_xlabel("$r$")
    ax.set_ylabel("$z$")
    cs_text, r0_text, a_text = (getattr(v, "text", v) for v in (shape.cs, shape.r0,
                                                                 shape.alpha))
    ax.set_title(f"fixed area, $c_s = {cs_text}$, $r_0 = {r0_text}$, pinned ring, "
                 f"area fraction {a_text} above", fontsize=9)
    if colorbar:
        sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
        ax.figure.colorbar(sm, ax=ax, shrink=0.8, label="energy density $(k - c_s)^2/2$")
    return ax


def draw_fold_curves(data: dict, path) -> None:
    """The fold curves of ``branches.fold_map`` in the (c_s, r0) plane, with the turning
    points of c_s (cusps, branch points) marked and labelled, into the file ``path``."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.6), layout="constrained")
    for i, c in enumerate(data["curves"]):
        ax.plot(c["cs"], c["r0"], color="C0", lw=1.2, label="fold curves" if i == 0 else None)
    marks = {"cusp": ("v", "C3"), "branch point": ("o", "C2")}
    for kind, (m, col) in marks.items():
        pts = [t for t in data["turning_points"] if t["kind"] == kind]
        if pts:
            ax.plot([t["cs"] for t in pts], [t["r0"] for t in pts], m, color=col, ms=7,
                    label=kind + ("s" if len(pts) > 1 else ""))
        for t in pts:
            ax.annotate(f"  c_s = {t['cs']:.7f}", (t["cs"], t["r0"]), fontsize=8)
    cs0 = float(exact_real("cs", data["cs"]))
    ax.plot([cs0] * len(data["folds"]), [f["r0"] for f in data["folds"]], "ks", ms=5,
            label=f"folds traced at c_s = {cs0:g}")
    ax.set_xlabel("spontaneous curvature $c_s$")
    ax.set_ylabel("equatorial radius $r_0$ at a fold")
    ax.set_title(f"Fold curves, fixed {data['constraint']} (double precision, residuals "
                 f"< {max(max(c['residual']) for c in data['curves']):.0e})", fontsize=9)
    ax.legend(fontsize=8, loc="best")
    fig.savefig(path, dpi=150)
    plt.close(fig)


def draw_event_curves(data: dict, path) -> None:
    """The event curves of ``branches.event_map`` in the (c_s, r0) plane (energy crossings
    solid, central self-contacts dashed), with where they end on other curves marked,
    into the file ``path``."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.6), layout="constrained")
    style = {"crossing": ("C1", "-", "energy crossings"),
             "self_contact": ("C4", "--", "central self-contacts"),
             "closing_neck": ("C6", "-.", "closing necks (kissing points)")}
    seen = set()
    for c in data["curves"]:
        col, ls, label = style[c["kind"]]
        ax.plot(c["cs"], c["r0"], color=col, ls=ls, lw=1.2,
                label=None if c["kind"] in seen else label)
        seen.add(c["kind"])
    marks = {"merge": ("D", "C3", "two events merge (a turn)"),
             "cusp": ("v", "C2", "ends at a cusp of a fold curve"),
             "neck": ("o", "C5", "ends where a neck closes"),
             "fold": ("s", "C0", "meets a fold curve")}
    for m in data["meetings"]:
        kind = m["kind"]
        key = ("merge" if kind.endswith(("merge", "(not confirmed)")) else
               "cusp" if "cusp" in kind else "neck" if "neck" in kind else "fold")
        mk, col, label = marks[key]
        ax.plot(m["cs"], m["r0"], mk, color=col, ms=6,
                label=None if key in seen else label)
        seen.add(key)
        ax.annotate(f"  {m['cs']:.5f}", (m["cs"], m["r0"]), fontsize=8)
    cs0 = float(exact_real("cs", data["cs"]))
    ax.plot([cs0] * len(data["events"]), [e["r0"] for e in data["events"]], "ks", ms=4,
            mfc="w", label=f"events traced at c_s = {cs0:g}")
    ax.set_xlabel("spontaneous curvature $c_s$")
    ax.set_ylabel("equatorial radius $r_0$")
    ax.set_title(f"Event curves, fixed {data['constraint']} (double precision)", fontsize=9)
    ax.legend(fontsize=8, loc="best")
    fig.savefig(path, dpi=150)
    plt.close(fig)


def _point_styles(n, marks):
    """Per traced point: "stable", "unstable" or None (unresolved or not sampled), from
    the marks of ``branches.spectra`` (each point takes the nearest mark's verdict, so
    a change of index is drawn half-way between two marks)."""
    if not marks:
        return [None] * n
    idx = np.array([m["i"] for m in marks])
    out = []
    for i in range(n):
        m = marks[int(np.argmin(np.abs(idx - i)))]
        out.append(None if m["index"] is None else "stable" if m["index"] == 0 else "unstable")
    return out


def draw_sweep(rows: list, path) -> list:
    """The force-extension curve of a sweep (``tools.sweep.sweep`` rows, or
    ``ringvesicle sweep``'s): the ring force f0 and the bending energy h_B against r0,
    into the file ``path``.  Marked: past self-contact (z_pole < 0: the poles have
    crossed; grey), the self-contact itself (z_pole = 0, interpolated between the two rows
    around it), and the rows that did not converge (crosses on the axis, with their
    status: where a neck closes or a fold is passed the smooth branch ends there).  The
    title gives the fewest correct digits of the converged rows.  Returns the r0 of the
    self-contacts marked."""
    plt = pyplot()
    good = [r for r in rows if r.get("converged")]
    bad = [r for r in rows if not r.get("converged")]

    def f(r, k):
        try:
            return float(r[k])
        except (KeyError, TypeError, ValueError):
            return float("nan")

    def r0_of(r):
        v = r["r0"]
        try:
            return float(v)
        except ValueError:  # an expression ("sqrt(2) - 1e-3"): its double, for the plot
            from asymptotics.inputs import exact_real
            return float(exact_real("r0", v))

    good.sort(key=r0_of)
    x = np.array([r0_of(r) for r in good])
    past = np.array([f(r, "z_pole") < 0 for r in good], dtype=bool)
    fig, axes = plt.subplots(2, 1, figsize=(6.4, 6.0), sharex=True, layout="constrained")
    for ax, key, label in zip(axes, ("force", "energy"),
                              ("ring force $f_0$ (< 0: the ring constricts)",
                               "bending energy $h_B$")):
        y = np.array([f(r, key) for r in good])
        if len(x):
            ax.plot(x[~past], y[~past], "o-", color="C0", ms=3, lw=1.2, label="shapes")
            if past.any():
                ax.plot(x[past], y[past], "x:", color="0.55", ms=4,
                        label="past self-contact (not physical)")
        contact = [x[i] - f(good[i], "z_pole") * (x[i + 1] - x[i]) /
                   (f(good[i + 1], "z_pole") - f(good[i], "z_pole"))
                   for i in range(len(good) - 1) if past[i] != past[i + 1]]
        for k, c in enumerate(contact):
            ax.axvline(c, color="k", ls="--", lw=0.8,
                       label=f"self-contact, $r_0 \\approx {c:.4g}$" if k == 0 else None)
        for k, r in enumerate(bad):
            ax.plot(r0_of(r), 0.03, "x", color="C3", ms=7, mew=1.5, clip_on=False,
                    transform=ax.get_xaxis_transform(),
                    label=f"not converged ({r.get('status', '?')})" if k == 0 else None)
        if key == "force":
            ax.axhline(0, color="0.7", lw=0.6)
        ax.set_ylabel(label)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="best")
    axes[-1].set_xlabel("ring radius $r_0$")
    digits = min((f(r, "correct_digits") for r in good), default=float("nan"))
    which = {"area": "fixed area, $a = 1$", "volume": "fixed volume, $v = 1$"}.get(
        (rows[0] if rows else {}).get("constraint"), "")
    cs = (rows[0] if rows else {}).get("cs", "")
    branches = sorted({r.get("branch", "sphere") for r in rows})
    on = "" if branches == ["sphere"] else f", branch {', '.join(branches)}"
    if rows and "area_fraction" in rows[0]:  # a pinned ring's sweep
        on = f", pinned ring, area fraction {rows[0]['area_fraction']} above"
    checked = (f"{len(good)} of {len(rows)} converged, >= {digits:g} digits checked"
               if np.isfinite(digits) else f"{len(good)} of {len(rows)} converged, digits "
               "not checked")
    fig.suptitle(f"{which}, $c_s = {cs}${on}: {checked}", fontsize=9)
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return contact


def draw_branch_diagram(data: dict, path, quantity: str = "energy") -> list:
    """The branch diagram of ``ringvesicle branches`` (``traced_json(points=True)``):
    ``quantity`` (h_B or f0) against r0 for every traced run, the folds marked; with
    ``data["stability"]`` (``branches --stability``) stable pieces solid, unstable dashed,
    unresolved dotted; the limit-shape families, the energy crossings and where a neck
    closes marked, each piece of ``data["names"]`` labelled with its name.  Into
    the file ``path``; returns the piece names drawn."""
    plt = pyplot()
    label = {"energy": "bending energy $h_B$", "force": "ring force $f_0$"}[quantity]
    named = []
    fig, ax = plt.subplots(figsize=(6.4, 4.6), layout="constrained")
    marks = {}
    for run in (data.get("stability") or {}).get("runs", []):
        marks[run["label"]] = run["marks"]
    from .branches.points import run_label  # the run names of the trace

    styles = {"stable": "-", "unstable": "--", None: ":"}
    drawn = set()
    for k, b in enumerate(data["branches"]):
        pts = b.get("points") or []
        if not pts:
            continue
        name = run_label(b["start"], b["direction"])
        r = np.array([p["r0"] for p in pts])
        y = np.array([p[quantity] for p in pts])
        st = _point_styles(len(pts), marks.get(name)) if marks else ["stable"] * len(pts)
        j = 0
        while j < len(pts) - 1:  # runs of one style, each drawn to the next point
            e = j
            while e + 1 < len(pts) - 1 and st[e + 1] == st[j]:
                e += 1
            what = st[j] if marks else None
            drawn.add(what)
            ax.plot(r[j:e + 2], y[j:e + 2], styles[what] if marks else "-", color=f"C{k}",
                    lw=1.4)
            j = e + 1
        ax.plot([], [], color=f"C{k}", lw=3, label=f"run {name}")
    if marks:  # the line styles, in black (the colours are the runs)
        for what, text in (("stable", "stable"), ("unstable", "unstable (a negative "
                                                             "eigenvalue)"),
                           (None, "not resolved")):
            if what in drawn:
                ax.plot([], [], styles[what], color="k", lw=1.4, label=text)
    for k, fam in enumerate(data.get("limit_families") or []):
        c = fam.get("curve")
        if c:  # limit shapes: a ring-held centre and two spheres on closed necks
            ax.plot(c["r0"], c[quantity], "-.", color="0.35", lw=1.2,
                    label="limit shapes (closed necks)" if k == 0 else None)
    folds = [f for f in data.get("folds", []) if quantity in f]
    if folds:
        ax.plot([float(f["r0"]) for f in folds], [float(f[quantity]) for f in folds], "ks",
                ms=5, label="folds")
    crossings = [c for c in data.get("crossings", []) if quantity in c]
    if crossings:
        ax.plot([float(c["r0"]) for c in crossings], [float(c[quantity]) for c in crossings],
                "k*", ms=8, label="energy crossings")
    ends = {"neck_closes": ("D", "a neck closes"), "self_contact": ("X", "self-contact"),
            "branch_end": ("X", "self-contact")}
    shown = set()
    for e in data.get("events", []):  # where a run stopped on an event: its last point
        b = next((b for b in data["branches"] if run_label(b["start"], b["direction"]) ==
                  e.get("run")), None)
        if b is None or not b.get("points") or e["kind"] not in ends:
            continue
        m, text = ends[e["kind"]]
        last = b["points"][-1]
        ax.plot(last["r0"], last[quantity], m, color="k", mfc="w", ms=6,
                label=text if text not in shown else None)
        shown.add(text)
    for piece in data.get("names", []):  # the names solve --branch takes (branches.named)
        at = piece.get("label_at")
        if at and piece["n_points"] >= 3:
            ax.annotate(piece["name"], (at["r0"], at[quantity]), fontsize=7, color="0.2",
                        xytext=(3, 3), textcoords="offset points")
            named.append(piece["name"])
    # the frame: the disc limit's divergence (fixed area) would flatten the rest
    every = [(p["r0"], float(p[quantity])) for b in data["branches"]
             for p in (b.get("points") or [])]  # a non-finite value is JSON text: float()
    ys = [y for r, y in every if r <= 1.3 and math.isfinite(y)]
    top = max((y for _r, y in every if math.isfinite(y)), default=None)
    if ys and top is not None and top > 1.6 * max(ys) > 0:
        lo_y = min(ys)
        hi_y = max(ys) + 0.15 * (max(ys) - lo_y)
        ax.set_ylim(lo_y - 0.05 * (hi_y - lo_y), hi_y)
        ax.annotate(f"\u2191 to {top:.3g} (towards the disc limit)", (1.0, 1.0),
                    xycoords="axes fraction", ha="right", va="top", fontsize=7,
                    color="0.3", xytext=(-4, -4), textcoords="offset points")
    ax.set_xlabel("ring radius $r_0$")
    ax.set_ylabel(label)
    cs = float(exact_real("cs", data["cs"]))
    ax.set_title(f"fixed {data['constraint']}, $c_s = {cs:g}$", fontsize=10)
    ax.legend(fontsize=8, loc="best")
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return named


def _stability_marks(ax, columns) -> None:
    """The lowest shape's stability where the map was asked for it (``phase --stability``):
    black dots stable, white crosses unstable, grey dots undecided."""
    kinds = {"stable": ([], dict(marker=".", color="k", ms=3, ls="none")),
             "unstable": ([], dict(marker="x", color="w", mew=0.9, ms=3.5, ls="none")),
             "undecided": ([], dict(marker=".", color="0.55", ms=3, ls="none"))}
    for c in columns:
        for mk in c.get("stability", []):
            kind = ("undecided" if mk["index"] is None else
                    "stable" if mk["index"] == 0 else "unstable")
            kinds[kind][0].append((c["cs"], mk["r0"]))
    for kind, (pts, style) in kinds.items():
        if pts:
            xs, ys = zip(*pts)
            ax.plot(xs, ys, label=f"lowest shape {kind}", **style)
    if any(pts for pts, _s in kinds.values()):
        ax.legend(fontsize=6, loc="lower left", framealpha=0.6)


def draw_phase_map(data: dict, path) -> None:
    """``branches.phase.phase_map`` as two panels over (c_s, r0): the piece of the lowest
    bending energy among the smooth shapes found, and how many were found; the fold
    curves and their turning points on both.  Into the file ``path``."""
    from matplotlib.colors import BoundaryNorm, ListedColormap

    plt = pyplot()
    names = data["labels"]
    cs, r0 = np.array(data["cs"]), np.array(data["r0"])
    low = np.full((len(r0), len(data["columns"])), np.nan)
    count = np.zeros_like(low)
    for j, c in enumerate(data["columns"]):
        for i, (name, n) in enumerate(zip(c["lowest"], c["counts"])):
            low[i, j] = names.index(name)
            count[i, j] = n
    cols_cs = np.array([c["cs"] for c in data["columns"]])
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), layout="constrained", sharey=True)
    palette = ["#d9d9d9" if n == "none" else plt.get_cmap("tab10")(k % 10)
               for k, n in enumerate(names)]
    cmap = ListedColormap(palette)
    norm = BoundaryNorm(np.arange(len(names) + 1) - 0.5, len(names))
    m = axes[0].pcolormesh(cols_cs, r0, low, cmap=cmap, norm=norm, shading="nearest")
    bar = fig.colorbar(m, ax=axes[0], ticks=range(len(names)), fraction=0.05)
    bar.ax.set_yticklabels(["no smooth shape" if n == "none" else n for n in names],
                           fontsize=7)

    kmax = int(np.nanmax(count)) if count.size else 1
    m2 = axes[1].pcolormesh(cols_cs, r0, count, cmap=plt.get_cmap("viridis", kmax + 1),
                            vmin=-0.5, vmax=kmax + 0.5, shading="nearest")
    fig.colorbar(m2, ax=axes[1], ticks=range(kmax + 1), fraction=0.05,
                 label="smooth equilibria found")
    for ax in axes:
        for c in data["fold_curves"]:
            ax.plot(c["cs"], c["r0"], color="k", lw=0.8)
        for t in data["turning_points"]:
            ax.plot(t["cs"], t["r0"], "v" if t["kind"] == "cusp" else "o", color="w",
                    mec="k", ms=6)
        for c in data.get("event_curves", []):  # crossings, self-contacts, closing necks
            ax.plot(c["cs"], c["r0"], color="w", lw=1.0,
                    ls={"crossing": "-", "closing_neck": "-."}.get(c["kind"], ":"))
        for mt in data.get("event_meetings", []):
            ax.plot(mt["cs"], mt["r0"], "D", color="w", mec="k", ms=4)
        for p in data.get("paper_columns", []):  # the folds at the paper's table columns
            ax.plot([p["cs"]] * len(p["folds"]), p["folds"], "s", color="w", mec="k", ms=4)
        ax.set_xlim(cs[0], cs[-1])
        ax.set_ylim(r0[0], r0[-1])
        ax.set_xlabel("spontaneous curvature $c_s$")
    _stability_marks(axes[0], data["columns"])
    axes[0].set_ylabel("equatorial radius $r_0$")
    # the categories defined in the figure (per column; docs/branch_names.md)
    axes[0].set_title("lowest $h_B$ among the smooth shapes found\n"
                      "sphere:k: the k-th piece of the sphere's curve from the sphere; "
                      "neck:k: of the curve\nfrom $r_0 \\to 0$; isola:k: of a curve "
                      "through a fold of the fold curves", fontsize=7)
    axes[1].set_title("fold curves (black), cusps (v), branch points (o), folds at the "
                      "paper's table c_s (squares)" + (
                          ";\nenergy crossings (white), self-contacts (white dotted),\n"
                          "closing necks (white dash-dot), where they end (diamonds)"
                          if "event_curves" in data else ""),
                      fontsize=8)
    fig.suptitle(f"Phase map, fixed {data['constraint']} (new; limit shapes with closed necks "
                 "not included)", fontsize=10)
    fig.savefig(path, dpi=150)
    plt.close(fig)
