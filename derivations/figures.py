"""Every computed figure of the paper: ``python -m derivations.figures --out DIR``.

Options ``--only NAME ...`` (fig01 ... fig28) draws only those.

Each figure is drawn from values the package computes (``derivations.figure_data``:
``numerics`` shapes and branch traces, ``asymptotics`` generated functions) and
saved as ``figNN.pdf`` and ``figNN.png`` with its data in ``figNN.json``.  The
paper's figure files are missing; its captions give what each figure shows and at
which r0 (``derivations.captions``).  A panel whose shape the package does not
compute (the limit shapes with a closed neck, docs/branches.md) says so in place
of the shape.

Options: ``--quick`` (a reduced set: fewer panels, c_s = 0 curves only),
``--cache DIR`` (figure data and branch traces; default $RINGVESICLE_CACHE or
./.ringvesicle-cache), ``--no-cache``.  Needs the ``plot`` extra (matplotlib).

Fig. 5 (the schematic of the ring and the contour Gamma) is not a computed figure
and is left out.
"""

from __future__ import annotations

import argparse  # noqa: F401  (OneLineParser is an argparse parser)
import json
import math
import pathlib
import sys
import textwrap
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from derivations import figure_data as fd
from derivations._out import make_dir, write
from derivations.table_columns import _cs_value
from numerics import branches, drawing
from numerics.branches import Kind
from numerics.support import cache
from numerics.support.arguments import OneLineParser, output_dir


def _dir(text: str) -> pathlib.Path:
    """A directory to write into, created and probed at parsing (before computing)."""
    return pathlib.Path(output_dir(text))

SQ2 = math.sqrt(2)
# the doubles nearest to 2 sqrt 2 and 2^(4/3), as derivations.tables reads them (so the
# figures and the tables share their traced runs)
C2 = 2 * SQ2
C43 = float(_cs_value("2**(4/3)", 15))
CS_NAMES = {C2: r"2\sqrt{2}", C43: r"2^{4/3}"}
AREA_CS = [-1.0, 0.0, 1.0, 2.0, 2.7, 2.75, C2, 3.0]
VOLUME_CS = [-1.0, 0.0, 1.0, 2.0, 2.25, 2.4, C43, 2.55]
QUICK_CS = [0.0]


def cs_tex(cs: float) -> str:
    for v, name in CS_NAMES.items():
        if abs(cs - v) < 1e-12:
            return name
    return f"{cs:g}"


def _panels(*items):
    """[(label, spec)] with labels (a), (b), ..."""
    return [(f"({chr(97 + i)})", spec) for i, spec in enumerate(items)]


def _r(*values, **kw):
    return [dict(r0=v, **kw) for v in values]


# -- the figures ------------------------------------------------------------------------
# kind "shapes": constraint, cs, panels [(label, panel spec)]; a panel spec is
#   {r0} (solve on the sphere's curve), {r0, branch} (numerics.solve branch),
#   {r0, run, piece} (a piece of the traced curve), {marker} (a branch marker),
#   {neck: r0} (the neck magnified against the catenoid), optional cs.
# kind "curves": constraint, panels [(quantity, y label)], inset (near r0 -> 0).
# kind "neck_k", "deformed_catenoid", "disc_rim": their own arguments.
FIGURES = {
    "fig01": dict(kind="shapes", constraint="area", cs=0.0, panels=_panels(
        *_r(0.95, 0.845, 0.5, 0.1, 0.01), dict(neck=1e-3))),
    "fig02": dict(kind="shapes", constraint="area", cs=0.0, panels=_panels(
        *_r(1.1, 1.2, 1.3, 1.4))),
    "fig03": dict(kind="shapes", constraint="volume", cs=0.0, panels=_panels(
        *_r(1.1, 1.2, 1.3, 1.4, 1.5, 1.63))),
    "fig04": dict(kind="shapes", constraint="area", cs=C2, panels=_panels(
        *_r(0.313, 0.325, 0.5, 0.78, run="sphere -", piece=2),
        dict(r0=0.85, cs=3.0, run="sphere -", piece=2))),
    "fig06": dict(kind="shapes", constraint="area", cs=0.0, panels=_panels(
        *_r(0.95, 0.845, 0.5, 0.1, 0.01), dict(neck=1e-3))),
    "fig07": dict(kind="shapes", constraint="area", cs=0.0, panels=_panels(
        *_r(1.05, 1.1, 1.2, 1.3, 1.38))),
    "fig08": dict(kind="shapes", constraint="area", cs=C2, panels=_panels(
        dict(marker="r_01"), *_r(0.6, 0.75, 1.0, 1.1, run="sphere -", piece=1),
        dict(marker="r_02"))),
    "fig09": dict(kind="shapes", constraint="area", cs=C2, panels=_panels(
        *_r(1.0, 0.78, 0.5, 0.325, run="sphere -", piece=2), dict(marker="r_03"))),
    "fig10": dict(kind="shapes", constraint="area", cs=3.0, panels=_panels(
        dict(r0=0.77, run="max_constriction +", piece=-1),
        dict(r0=0.85, run="sphere -", piece=2), dict(r0=0.95, run="sphere -", piece=2))),
    "fig11": dict(kind="curves", constraint="area", panels=[
        ("theta_dot0", r"$\dot\Theta_0$"), ("theta_ddot0", r"$\ddot\Theta_0$")]),
    "fig12": dict(kind="curves", constraint="area", panels=[("mu", r"$\mu$")], inset=True),
    "fig13": dict(kind="curves", constraint="area", panels=[
        ("two_ell_p", r"$2\ell_p$"), ("volume", r"$v$")]),
    "fig14": dict(kind="curves", constraint="area", panels=[("energy", r"$h_B$")]),
    "fig15": dict(kind="curves", constraint="area", panels=[("force", r"$f_0$")]),
    "fig16": dict(kind="neck_k", constraint="area", cs=[-1.0, 0.0, 1.0, 2.0], r0=0.01),
    "fig17": dict(kind="deformed_catenoid", constraint="area", cs=0.0, r0=0.05, amplify=4.0),
    "fig18": dict(kind="disc_rim", cs=0.0, r0=1.40),
    "fig19": dict(kind="shapes", constraint="volume", cs=0.0, panels=_panels(
        *_r(0.95, 0.8625, 0.5, 0.1, 0.01))),
    "fig20": dict(kind="shapes", constraint="volume", cs=0.0, panels=_panels(
        *_r(1.05, 1.1, 1.2, 1.3, 1.4, 1.5, 1.63))),
    "fig21": dict(kind="shapes", constraint="volume", cs=C43, panels=_panels(
        dict(marker="r_01"), *_r(0.6, 0.8, 1.0, 1.45, 1.8, run="sphere -", piece=1),
        dict(marker="r_02"))),
    "fig22": dict(kind="shapes", constraint="volume", cs=C43, panels=_panels(
        dict(marker="r_03"), *_r(0.4, 0.6, 0.857, 1.2, 1.5, 1.63, run="max_constriction +",
                                 piece=-1))),
    "fig23": dict(kind="neck_k", constraint="volume", cs=[-1.0, 0.0, 1.0, 2.0], r0=0.01),
    "fig24": dict(kind="curves", constraint="volume", panels=[
        ("theta_dot0", r"$\dot\Theta_0$"), ("theta_ddot0", r"$\ddot\Theta_0$")]),
    "fig25": dict(kind="curves", constraint="volume", panels=[("p", r"$\mathrm{p}$")]),
    "fig26": dict(kind="curves", constraint="volume", panels=[
        ("two_ell_p", r"$2\ell_p$"), ("area", r"$a$")]),
    "fig27": dict(kind="curves", constraint="volume", panels=[("energy", r"$h_B$")]),
    "fig28": dict(kind="curves", constraint="volume", panels=[("force", r"$f_0$")]),
}
#: the reduced set of ``--quick``: figure -> changes to its spec
QUICK = {
    "fig06": dict(panels=_panels(*_r(0.95, 0.5, 0.1))),
    "fig11": {}, "fig14": {}, "fig15": {}, "fig24": {},
    "fig16": dict(cs=[0.0]), "fig17": {}, "fig18": dict(r0=1.38),
}
LEFT_OUT = {"fig05": "a schematic of the ring and the contour Gamma, not a computed figure"}


def spec_of(name: str, quick: bool = False) -> dict:
    spec = dict(FIGURES[name])
    if quick:
        spec.update(QUICK.get(name, {}))
        if spec["kind"] == "curves":
            spec["cs_values"] = QUICK_CS
    if spec["kind"] == "curves" and "cs_values" not in spec:
        spec["cs_values"] = AREA_CS if spec["constraint"] == "area" else VOLUME_CS
    return spec


def traces_of(name: str, quick: bool = False) -> list:
    """[(constraint, c_s)] of the branch traces the figure reads (its curves, or the
    panels placed on a traced curve)."""
    spec = spec_of(name, quick)
    return KINDS[spec["kind"]].traces(spec)


def names(quick: bool = False) -> list:
    return sorted(QUICK) if quick else sorted(FIGURES)


# -- computing a figure's data ----------------------------------------------------------

class Context:
    """Branch traces shared by the figures of one run (each also cached on disk)."""

    def __init__(self, cache_dir=None, use_cache=True):
        self.cache_dir, self.use_cache = cache_dir, use_cache
        self._traces = {}

    def trace(self, constraint, cs):
        key = (constraint, float(cs))
        if key not in self._traces:
            self._traces[key] = fd.trace(constraint, cs, cache_dir=self.cache_dir,
                                         use_cache=self.use_cache)
        return self._traces[key]


def _shape_panel(spec, p, ctx):
    constraint, cs = spec["constraint"], p.get("cs", spec["cs"])
    if "neck" in p:
        return {"neck": True, **fd.neck_shape(constraint, cs, p["neck"])}
    if "marker" in p:
        tr = ctx.trace(constraint, cs)
        marks = [m for m in fd.quantity_curves(tr)["markers"] if m["name"] == p["marker"]]
        if not marks:
            return {"computed": False, "r0": None,
                    "why": f"no {p['marker']} on the traced curves at c_s = {cs:g}"}
        return fd.shape_at_marker(constraint, cs, tr, marks[0])
    if "run" in p:
        tr = ctx.trace(constraint, cs)
        piece = p["piece"]
        if piece < 0:
            piece += len(branches.monotone_pieces(branches.runs_of(tr).get(p["run"], [])))
        d = fd.shape_on_piece(constraint, cs, tr, p["run"], piece, p["r0"])
        if not d["computed"]:
            reason = _closed_neck_reason(tr, p["run"], p["r0"])
            if reason:  # past a closing neck: the limit shape, when a family covers r0
                return fd.limit_shape_at(constraint, cs, tr, p["r0"]) or {**d, "why": reason}
        return d
    return fd.shape_from_solve(constraint, cs, p["r0"], branch=p.get("branch", "sphere"))


def _closed_neck_reason(tr, run, r0):
    """Why r0 has no shape on ``run`` when the neck closes there (docs/branches.md)."""
    closes = {e["run"]: e["r0"] for e in tr["events"] if e["kind"] == Kind.NECK_CLOSES}
    limit = ("there are only limit shapes with a closed neck, which the package does not "
             "compute")
    if len(closes) == 2:
        lo, hi = sorted(closes.values())
        if lo < r0 < hi:
            return (f"r0 lies between the closing necks of the traced curves ({lo:.4f}, "
                    f"{hi:.4f}): {limit}")
    if run in closes and r0 > closes[run]:
        return f"past r0 = {closes[run]:.4f}, where the neck of this branch closes: {limit}"
    return None


def _shapes_data(spec, ctx):
    panels = []
    for label, p in spec["panels"]:
        d = _shape_panel(spec, p, ctx)
        d.update(label=label, cs=p.get("cs", spec["cs"]))
        panels.append(d)
    return {"constraint": spec["constraint"], "panels": panels}


def _curves_data(spec, ctx):
    return {"constraint": spec["constraint"],
            "series": [fd.quantity_curves(ctx.trace(spec["constraint"], cs))
                       for cs in spec["cs_values"]]}


def _neck_k_data(spec, ctx):
    return {"constraint": spec["constraint"],
            "series": [fd.neck_curvature(spec["constraint"], cs, spec["r0"])
                       for cs in spec["cs"]]}


def compute(name: str, spec: dict, ctx: Context) -> dict:
    kind = spec["kind"]
    if kind not in KINDS:
        raise ValueError(f"unknown figure kind {kind!r}")
    return {"figure": name, "kind": kind, **KINDS[kind].compute(spec, ctx)}


def cache_key(name: str, spec: dict) -> str:
    """The figure's spec, the library's code digest (``numerics.support.cache.key``) and
    the figure code itself (this module and figure_data): an edit to any of them
    invalidates the cached figure data even without a version bump."""
    return cache.key("figure", {"figure": name, "spec": spec},
                     sources=(__file__, fd.__file__), length=20)


def figure_data(name: str, quick=False, ctx: Context | None = None, cache_dir=None,
                use_cache=True) -> dict:
    """A figure's data: computed, or read from the on-disk cache (atomic writes, keyed by
    the figure's spec and the package version)."""
    spec = spec_of(name, quick)
    ctx = ctx or Context(cache_dir, use_cache)
    path = cache.root(cache_dir) / "figures" / f"{name}-{cache_key(name, spec)}.json"
    data = cache.read_json(path) if use_cache else None
    if data is not None:
        return data
    data = compute(name, spec, ctx)
    if use_cache:
        path.parent.mkdir(parents=True, exist_ok=True)
        cache.atomic_write(path, json.dumps(data))
    return data


# -- drawing ----------------------------------------------------------------------------

def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _arr(v):
    return np.array([np.nan if t is None else t for t in v], dtype=float)


_colored = drawing.colored_line
_meridian_quadrants = drawing.meridian_quadrants


def _energy_norm(panels):
    vals = [_arr(p["energy_density"]) for p in panels if p.get("computed")]
    return drawing.energy_norm(np.concatenate(vals) if vals else [0.0, 1.0])


def _not_computed(ax, p):
    ax.text(0.5, 0.5, "not computed:\n" + textwrap.fill(p.get("why", ""), 28),
            ha="center", va="center", fontsize=7, transform=ax.transAxes)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_xlim(-1, 1)
    ax.set_ylim(-1, 1)
    ax.set_aspect("equal")


def _constraint_tex(constraint) -> str:
    return "fixed area, $a = 1$" if constraint == "area" else "fixed volume, $v = 1$"


def _panel_title(p):
    if p.get("marker"):
        sub = p["marker"].replace("r_", "")
        return f"{p['label']} $r_{{{sub}}} = {p['r0']:.4g}$"
    r0 = p.get("r0")
    tag = " (limit shape)" if p.get("limit") else ""
    return f"{p['label']} $r_0 = {r0:g}${tag}" if r0 is not None else p["label"]


def draw_shapes(data, plt):
    panels = data["panels"]
    n = len(panels)
    # "compressed": the layout for equal-aspect panels (no empty band above or below them)
    fig, axes = plt.subplots(1, n, figsize=(2.2 * n + 1.2, 3.0), squeeze=False,
                             layout="compressed")
    norm, cmap = _energy_norm(panels), "viridis"
    whole = []  # (axes, extent) of the panels showing a whole shape
    for ax, p in zip(axes[0], panels):
        ax.set_title(_panel_title(p) + (f"\n$c_s = {cs_tex(p['cs'])}$"
                                        if p["cs"] != panels[0]["cs"] else ""), fontsize=8)
        if not p.get("computed"):
            _not_computed(ax, p)
            continue
        r, z, e = _arr(p["r"]), _arr(p["z"]), _arr(p["energy_density"])
        _meridian_quadrants(ax, r, z, e, norm, cmap)
        r0 = p["r0"]
        if p.get("limit"):  # the two free spheres on the closed necks

            R, zc = p["sphere_radius"], p["z_neck"] + p["sphere_radius"]
            phi = np.linspace(0, 2 * np.pi, 200)
            ec = np.full(200, p["sphere_energy_density"])
            for sz in (1, -1):
                _colored(ax, R * np.cos(phi), sz * zc + R * np.sin(phi), ec, norm, cmap)
            z = np.append(z, zc + R)
        if p.get("neck"):
            rc, zc = _arr(p["r_catenoid"]), _arr(p["z_catenoid"])
            for sx in (1, -1):
                for sz in (1, -1):
                    ax.plot(sx * rc, sz * zc, "k--", lw=0.8)
            lim = 3 * r0
            ax.set_xlim(-lim * 1.6, lim * 1.6)
            ax.set_ylim(-lim, lim)
        else:
            drawing.ring(ax, r0, ms=3)
            whole.append((ax, max(float(np.nanmax(r)), float(np.nanmax(np.abs(z)))) * 1.08))
        ax.set_aspect("equal")
        ax.tick_params(labelsize=6)
        ax.set_xlabel("$r$", fontsize=7)
    # one scale for every whole shape, so that the panels compare (the paper's figures
    # differ in size from panel to panel; a magnified neck keeps its own)
    ext = max((e for _ax, e in whole), default=1.0)
    for ax, _e in whole:
        ax.set_xlim(-ext, ext)
        ax.set_ylim(-ext, ext)
    for ax, _e in whole[1:]:
        ax.sharex(whole[0][0])
        ax.sharey(whole[0][0])
    axes[0][0].set_ylabel("$z$", fontsize=7)
    sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sm, ax=axes[0].tolist(), shrink=0.9, pad=0.02,
                 label="energy density $(k-c_s)^2/2$")
    fig.suptitle(f"{_constraint_tex(data['constraint'])}, $c_s = {cs_tex(panels[0]['cs'])}$",
                 fontsize=9)
    return fig


CURVE_QUANTITY = {"two_ell_p": ("ell_p", 2.0)}
MARKERS = {"o": "o", "s": "s", "^": "^", "*": "*", "D": "D"}


def _curve_values(curve, q):
    base, factor = CURVE_QUANTITY.get(q, (q, 1.0))
    return _arr(curve[base]) * factor


def _plot_curve(ax, x, y, small, color, label, past=None):
    """Solid where the neck is open, dashed where it is smaller than SMALL_NECK, dotted
    grey past self-contact (``past``: the profile self-intersects)."""
    style = np.where(past, 2, np.where(small, 1, 0)) if past is not None else \
        np.where(small, 1, 0)
    first = True
    i = 0
    while i < len(x):
        j = i
        while j + 1 < len(x) and style[j + 1] == style[i]:
            j += 1
        k = min(j + 1, len(x) - 1)
        ls, c = {0: ("-", color), 1: ("--", color), 2: (":", "0.55")}[int(style[i])]
        ax.plot(x[i:k + 1], y[i:k + 1], ls, color=c, lw=1.1, label=label if first else None)
        first = False
        i = j + 1
    return np.nanmin(y), np.nanmax(y)


MARKER_MEANING = {"o": "fold $r_{01}$", "s": "fold $r_{02}$", "^": "fold $r_{03}$",
                  "*": "energy crossing", "D": "necks touch"}


def draw_curves(data, spec, plt):
    panels = spec["panels"]
    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels) + 1.8, 4.0),
                             squeeze=False, layout="constrained")
    colors = plt.cm.plasma(np.linspace(0.0, 0.85, max(2, len(data["series"]))))
    area = data["constraint"] == "area"
    used, styles = set(), set()  # what the legend must explain: only what is drawn
    for ax, (q, ylabel) in zip(axes[0], panels):
        lo, hi = [], []
        for color, s in zip(colors, data["series"]):
            for ci, c in enumerate(s["curves"]):
                x, y = _arr(c["r0"]), _curve_values(c, q)
                neck = _arr(c["neck_radius"])
                small = np.where(np.isfinite(neck), neck < fd.SMALL_NECK, False)
                past = np.array(c.get("self_intersecting") or [False] * len(x), dtype=bool)
                styles.update({"dashed"} if small.any() or c.get("limit") else set())
                styles.update({"past"} if past.any() else set())
                if ci == 0:  # a solid legend entry, whatever the curve starts with
                    ax.plot([], [], "-", color=color, label=f"$c_s = {cs_tex(s['cs'])}$")
                _plot_curve(ax, x, y, small, color, None, past)
                keep = (x > 0.08) & (x < (1.3 if area else 2.1)) & np.isfinite(y)
                if keep.any():
                    lo.append(np.percentile(y[keep], 1))
                    hi.append(np.percentile(y[keep], 99))
            for m in s["markers"]:  # above the self-contact crosses (fig. 24: r02 hid there)
                c = s["curves"][m["curve"]]
                ax.plot(c["r0"][m["index"]], _curve_values(c, q)[m["index"]],
                        MARKERS[m["symbol"]], color="k", ms=5, mfc=color, zorder=4)
                used.add(m["symbol"])
            for sc in s.get("self_contacts", []):  # where the poles (or the centre) touch
                c = s["curves"][0]
                x = _arr(c["r0"])
                i = int(np.nanargmin(np.abs(x - sc["r0"])))
                ax.plot(sc["r0"], _curve_values(c, q)[i], "x", color="k", ms=6, mew=1.2,
                        zorder=3)
                used.add("x")
        if lo:
            pad = 0.08 * (max(hi) - min(lo) or 1.0)
            ax.set_ylim(min(lo) - pad, max(hi) + pad)
            _note_clipped(ax, data["series"], q)
        ax.set_xlabel("$r_0$")
        ax.set_ylabel(ylabel)
        ax.set_xlim(0, SQ2 if area else None)
        if spec.get("inset"):
            ins = ax.inset_axes([0.08, 0.55, 0.35, 0.38])
            for color, s in zip(colors, data["series"]):
                for c in s["curves"]:
                    x, y = _arr(c["r0"]), _curve_values(c, q)
                    sel = x < 0.12
                    ins.plot(x[sel], y[sel], color=color, lw=0.9)
            ins.set_xlim(0, 0.12)
            ins.tick_params(labelsize=6)
    from matplotlib.lines import Line2D  # see _plt()

    extra = [Line2D([], [], marker=MARKERS.get(m, m), ls="", color="k", mfc="w",
                    label=MARKER_MEANING.get(m, "self-contact"))
             for m in ("o", "s", "^", "*", "D", "x") if m in used]
    if "dashed" in styles:
        extra.append(Line2D([], [], ls="--", color="k",
                            label=f"neck < {fd.SMALL_NECK} or closed (limit shapes)"))
    if "past" in styles:
        extra.append(Line2D([], [], ls=":", color="0.55",
                            label="past self-contact (self-intersecting)"))
    handles, _labels = axes[0][0].get_legend_handles_labels()
    # below the panels (inside, the legend of eight c_s hid the curves; beside them it
    # pushed the centred title off the panels' centre)
    fig.legend(handles=handles + extra, fontsize=7, loc="outside lower center",
               ncols=min(5, len(handles + extra)), frameon=False)
    fig.suptitle(_constraint_tex(data["constraint"]), fontsize=9)
    return fig


def _note_clipped(ax, series, q):
    """Say where curves leave the frame (the y-limits cut the divergences at r0 -> 0 and
    at the disc limit, which would flatten everything else): at the top and the bottom,
    the r0 where they leave and how far they go."""
    y0, y1 = ax.get_ylim()
    for side, beyond, edge, va, arrow in (("top", lambda y: y > y1, y1, "top", "\u2191"),
                                          ("bottom", lambda y: y < y0, y0, "bottom",
                                           "\u2193")):
        out = []
        for s in series:
            for c in s["curves"]:
                x, y = _arr(c["r0"]), _curve_values(c, q)
                sel = np.isfinite(y) & beyond(np.where(np.isfinite(y), y, 0.0))
                if sel.any():
                    k = int(np.nanargmax(np.abs(np.where(sel, y, 0.0))))
                    out.append((float(x[k]), float(y[k])))
        if not out:
            continue
        for group in _groups(sorted(out)):
            xs, ys = [g[0] for g in group], [g[1] for g in group]
            far = max(ys, key=abs)
            xm = float(np.median(xs))
            lo_x, hi_x = ax.get_xlim()
            where = (xm - lo_x) / (hi_x - lo_x)  # keep the note inside the frame
            ha = "right" if where > 0.85 else "left" if where < 0.15 else "center"
            ax.annotate(f"{arrow} to {far:.3g}", (xm, edge), ha=ha, va=va, fontsize=6,
                        color="0.3", bbox=dict(fc="white", ec="none", alpha=0.8, pad=0.6),
                        xytext=(-3 if ha == "right" else 3 if ha == "left"
                                             else 0, -2 if side == "top" else 2),
                        textcoords="offset points")


def _groups(points, gap=0.25):
    """Points (x, y) sorted by x split where x jumps by more than ``gap``."""
    out = [[points[0]]]
    for p in points[1:]:
        (out[-1].append(p) if p[0] - out[-1][-1][0] <= gap else out.append([p]))
    return out


def draw_neck_k(data, plt):
    fig, ax = plt.subplots(figsize=(5.2, 4.0))
    colors = plt.cm.plasma(np.linspace(0.0, 0.85, max(2, len(data["series"]))))
    for color, s in zip(colors, data["series"]):
        t = _arr(s["t"])
        if s.get("computed"):
            ax.plot(t, _arr(s["k_numerics"]), "-", color=color,
                    label=f"$c_s = {cs_tex(s['cs'])}$, numerics")
        ax.plot(t, _arr(s["k_theory"]), "--", color=color, lw=1.0)
    ax.plot([], [], "--", color="k", lw=1.0, label=r"first-order theory $\tilde k_{(1)}/r_0$")
    ax.set_xlabel(r"$\tilde\ell = \ell / r_0$")
    ax.set_ylabel("$k$")
    r0 = data["series"][0]["r0"]
    ax.set_title(f"neck, $r_0 = {r0:g}$: solid numerics, dashed "
                 r"$\tilde k_{(1)}/r_0$", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def _side_colorbar(fig, ax, mappable):
    """A colour bar as tall as the axes (an equal-aspect axes is shorter than its cell)."""
    from mpl_toolkits.axes_grid1 import make_axes_locatable  # matplotlib's toolkit

    cax = make_axes_locatable(ax).append_axes("right", size="5%", pad=0.08)
    fig.colorbar(mappable, cax=cax, label="energy density $(k-c_s)^2/2$")


def _few_ticks(ax, n=4):
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(n))
    ax.yaxis.set_major_locator(MaxNLocator(n + 1))


def draw_deformed_catenoid(data, plt):
    fig, ax = plt.subplots(figsize=(4.8, 3.7))
    from matplotlib.colors import Normalize

    e = _arr(data["energy_density"])
    norm = Normalize(0.0, float(max(e.max(), 1e-12)))
    for sx in (1, -1):
        lc = _colored(ax, sx * _arr(data["r"]), _arr(data["z"]), e, norm, "viridis")
        ax.plot(sx * _arr(data["r_catenoid"]), _arr(data["z_catenoid"]), "k--", lw=0.9)
    ax.set_aspect("equal")
    ax.autoscale()
    _few_ticks(ax)
    _side_colorbar(fig, ax, lc)
    ax.set_xlabel("$r$")
    ax.set_ylabel("$z$")
    ax.set_title(f"first-order deformed catenoid, $r_0 = {data['r0']:g}$, $c_s = "
                 f"{cs_tex(data['cs'])}$\nperturbation x{data['amplify']:g}; dashed: "
                 "the catenoid", fontsize=8)
    fig.tight_layout()
    return fig


def draw_disc_rim(data, plt):
    from matplotlib.colors import Normalize

    fig, ax = plt.subplots(figsize=(4.8, 3.9))
    if not data.get("computed"):
        _not_computed(ax, data)
        return fig
    r, z, e = _arr(data["r"]), _arr(data["z"]), _arr(data["energy_density"])
    rho, r0 = data["rho_D"], data["r0"]
    sel = r > r0 - 6 * rho
    norm = Normalize(0.0, float(np.nanmax(e[sel])))
    for sz in (1, -1):
        lc = _colored(ax, r[sel], sz * z[sel], e[sel], norm, "viridis", lw=2.5)
    phi = np.linspace(0, 2 * np.pi, 200)
    ax.plot(r0 - rho + rho * np.cos(phi), rho * np.sin(phi), "k--", lw=0.9)
    ax.set_aspect("equal")
    ax.set_xlim(r0 - 5 * rho, r0 + 1.5 * rho)
    ax.set_ylim(-3 * rho, 3 * rho)
    _few_ticks(ax)
    _side_colorbar(fig, ax, lc)
    ax.set_xlabel("$r$")
    ax.set_ylabel("$z$")
    ax.set_title(f"disc limit, $r_0 = {r0:g}$\n$\\rho_D = 1/\\dot\\Theta_0 = {rho:.5f}$ "
                 f"(disc-limit theory {data['rho_D_theory']:.5f}); dashed: the circle of radius "
                 "$\\rho_D$", fontsize=8)
    fig.tight_layout()
    return fig


@dataclass(frozen=True)
class FigureKind:
    """What a kind of figure (``FIGURES[name]["kind"]``) does: ``compute(spec, ctx)`` its
    data, ``draw(data, spec, plt)`` the figure, ``traces(spec)`` the branch traces it
    reads [(constraint, c_s)]."""

    compute: Callable
    draw: Callable
    traces: Callable = lambda spec: []


KINDS = {
    "shapes": FigureKind(
        _shapes_data, lambda data, spec, plt: draw_shapes(data, plt),
        lambda spec: sorted({(spec["constraint"], float(p.get("cs", spec["cs"])))
                             for _label, p in spec["panels"] if "marker" in p or "run" in p})),
    "curves": FigureKind(
        _curves_data, draw_curves,
        lambda spec: [(spec["constraint"], float(cs)) for cs in spec["cs_values"]]),
    "neck_k": FigureKind(_neck_k_data, lambda data, spec, plt: draw_neck_k(data, plt)),
    "deformed_catenoid": FigureKind(
        lambda spec, ctx: fd.deformed_catenoid(spec["constraint"], spec["cs"], spec["r0"],
                                               spec["amplify"]),
        lambda data, spec, plt: draw_deformed_catenoid(data, plt)),
    "disc_rim": FigureKind(lambda spec, ctx: fd.disc_rim(spec["cs"], spec["r0"]),
                           lambda data, spec, plt: draw_disc_rim(data, plt)),
}


def draw(name: str, data: dict, spec: dict):
    plt = _plt()
    # no footer inside the image: the figure's number and caption belong in the document
    # (paper/index.md, docs/figures.md)
    return KINDS[data["kind"]].draw(data, spec, plt), plt


def make(name: str, out: pathlib.Path, quick=False, ctx=None, cache_dir=None,
         use_cache=True) -> list:
    """Compute (or read) and draw one figure; returns the files written."""
    data = figure_data(name, quick, ctx, cache_dir, use_cache)
    fig, plt = draw(name, data, spec_of(name, quick))
    files = []
    for ext in ("pdf", "png"):
        path = out / f"{name}.{ext}"
        tmp = path.with_suffix(".tmp." + ext)
        fig.savefig(tmp, dpi=150 if ext == "png" else None)
        tmp.replace(path)
        files.append(path)
    plt.close(fig)
    write(out / f"{name}.json", json.dumps(data))
    return files + [out / f"{name}.json"]


def main(argv=None) -> int:
    ap = OneLineParser(description="Draw the paper's figures from computed values.")
    ap.add_argument("--out", required=True, type=_dir, help="directory to write into")
    ap.add_argument("--only", nargs="+", metavar="NAME", help="only these figures (fig01 ...)")
    ap.add_argument("--quick", action="store_true", help="a reduced set (about a minute)")
    ap.add_argument("--cache", type=_dir, help="cache directory (default "
                    "$RINGVESICLE_CACHE or ./.ringvesicle-cache)")
    ap.add_argument("--no-cache", action="store_true", help="compute everything afresh")
    ns = ap.parse_args(argv)
    chosen = ns.only or names(ns.quick)
    unknown = [n for n in chosen if n not in FIGURES]
    if unknown:
        sys.stderr.write(f"error: argument --only: unknown figure {unknown[0]!r} "
                         f"(choose from {', '.join(sorted(FIGURES))})\n")
        return 2
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        sys.stderr.write("error: matplotlib is missing: install the plot extra "
                         "(pip install -e \".[plot]\")\n")
        return 2

    if not make_dir(ns.out):
        return 2
    ctx = Context(ns.cache, not ns.no_cache)
    for i, name in enumerate(chosen, 1):
        t0 = time.perf_counter()
        make(name, ns.out, ns.quick, ctx, ns.cache, not ns.no_cache)
        sys.stderr.write(f"[{i}/{len(chosen)}] {name} ({time.perf_counter() - t0:.1f} s)\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
