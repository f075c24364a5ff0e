"""Reproduce the paper: ``python -m derivations.reproduce --out DIR [--quick]``.

Makes every derived formula (catenoid, disc limit, limits, errata), every table
(``derivations.tables``) and every computed figure (``derivations.figures``), and
writes ``DIR/index.md``: each figure and table beside the paper's caption, with
what was not computed and why.

Resuming: every step writes its files atomically and then a stamp
``DIR/.done/STEP.json`` (keyed by the package version and the options); a rerun
skips the steps whose stamp and files are there.  The expensive parts (branch
traces, table columns, figure data) are also cached on disk (``--cache``; default
$RINGVESICLE_CACHE or ./.ringvesicle-cache), so an interrupted step loses only
what it had not finished.  ``--quick``: a reduced set (formulas, Tables II and
III at two c_s, eight figures at c_s = 0) in about a minute and a half on 2 cores.
Progress goes to stderr, one line per step.
"""

from __future__ import annotations

import argparse  # noqa: F401  (OneLineParser is an argparse parser)
import importlib
import json
import math
import os
import pathlib
import re
import sys
import time

from derivations import figure_data as fd
from derivations import figures, tables
from derivations import phase as phase_maps
from derivations._out import make_dir, write
from derivations.captions import CAPTIONS
from numerics import __version__
from numerics.support import parallel as par
from numerics.support.arguments import EXIT_INTERRUPTED, OneLineParser, output_dir
from numerics.support.arguments import workers as workers_arg
from numerics.support.cache import CACHE_ENV, DEFAULT_CACHE, atomic_write


def _dir(text: str) -> pathlib.Path:
    """A directory to write into, created and probed at parsing (before computing)."""
    return pathlib.Path(output_dir(text))

FORMULAS = [  # (step, module, files, title)
    ("catenoid", "derivations.catenoid", ["catenoid.tex"],
     "The small neck at first order (catenoid perturbation)"),
    ("disc", "derivations.disc", ["disc.tex"], "The disc limit"),
    ("limits", "derivations.limits", ["limits.tex"], "Maximum-constriction and disc limits"),
    ("errata", "derivations.errata", ["errata.tex"], "Where our derivation corrects the paper"),
    ("sphere", "derivations.sphere", ["sphere.tex"],
     "The near-sphere regime r0 -> 1 (new, not in the paper)"),
]
PHASE_MAPS = [  # (step, title): the full set only (new, not in the paper)
    ("phase_area", "Fixed area: smooth equilibria and the lowest bending energy over (c_s, r0)"),
    ("phase_volume", "Fixed volume: smooth equilibria and the lowest bending energy over "
     "(c_s, r0)"),
]
STUDIES = [  # (step, module, files, title): the full set only (new, not in the paper)
    ("disc_orders", "derivations.disc_orders",
     ["disc_orders.md", "disc_orders.json", "disc_orders.png"],
     "The disc limit's three orders against the numerics (relative errors, fitted slopes)"),
    ("neck", "derivations.neck", ["neck.tex"],
     "The small neck one order further (O(r0 ln r0) and O(r0); matched asymptotics)"),
    ("neck_orders", "derivations.neck_orders",
     ["neck_orders.md", "neck_orders.json", "neck_orders.png"],
     "The small neck's two orders against the numerics (relative errors, fitted slopes)"),
    ("sphere_orders", "derivations.sphere_orders",
     ["sphere_orders.md", "sphere_orders.json", "sphere_orders.png"],
     "The near sphere's two orders against the numerics (relative errors, fitted slopes)"),
    ("pinned_ring", "derivations.pinned_ring",
     ["pinned_ring.md", "pinned_ring.json", "pinned_ring.png"],
     "A ring that lipids cannot pass: the area fraction above it, force and energy"),
    ("unequal_halves", "derivations.unequal_halves",
     ["unequal_halves.md", "unequal_halves.json", "unequal_halves.png"],
     "The free shapes with unequal halves: saddles, the barrier to sliding"),
]
QUICK_TABLES = ["table2", "table3"]  # the tables of the quick set
TABLE_CAPTIONS = {"table1": "TableI", "table2": "TableII", "table3": "TableIII",
                  "table4": "TableIV"}


def steps(quick: bool) -> list:
    """[(step name, callable(out) -> files)] in the order they run."""
    out = []
    for name, module, files, _title in FORMULAS:
        argv_extra = ["--no-numerics"] if (quick and name in ("limits", "sphere")) else []
        out.append((name, _formula(module, files, argv_extra)))
    out.append(("tables", _tables(quick)))
    for fig in figures.names(quick):
        out.append((fig, _figure(fig, quick)))
    if not quick:
        for name, _title in PHASE_MAPS:
            out.append((name, _phase(name.split("_")[1])))
        for name, module, files, _title in STUDIES:
            out.append((name, _formula(module, files, [])))
    return out


def _phase(constraint):
    def run(outdir, cache):
        return phase_maps.make(constraint, outdir, cache_dir=cache)
    return run


def _formula(module, files, extra):
    def run(outdir, cache):
        rc = importlib.import_module(module).main(["--out", str(outdir), *extra])
        if rc:
            raise RuntimeError(f"{module} exited with {rc}")
        produced = list(files)
        if module == "derivations.limits" and not extra:
            produced.append("limit_checks.tex")
        if module == "derivations.sphere" and (outdir / "sphere_stiffness.png").is_file():
            produced.append("sphere_stiffness.png")
        return produced
    return run


def _tables(quick):
    def run(outdir, cache):
        argv = ["--out", str(outdir), "--cache", str(cache / "tables")]
        if quick:
            argv += ["--quick", "--only", *QUICK_TABLES]
        if tables.main(argv):
            raise RuntimeError("derivations.tables failed")
        chosen = QUICK_TABLES if quick else sorted(tables.COLUMNS)
        return ([f"{t}.tex" for t in chosen] + [f"{t}_full.tex" for t in chosen] +
                ["comparison.md", "comparison.tex", "tables.json"])
    return run


def _figure(name, quick):
    def run(outdir, cache):
        return [p.name for p in figures.make(name, outdir, quick, _CTX.get(cache), cache)]
    return run


class _Contexts:
    """One figures.Context per cache directory (traces shared across figure steps)."""

    def __init__(self):
        self._by = {}

    def get(self, cache):
        return self._by.setdefault(str(cache), figures.Context(cache))


_CTX = _Contexts()


def _stamp_key(quick: bool) -> dict:
    return {"version": __version__, "quick": bool(quick)}


def _done(outdir: pathlib.Path, step: str, quick: bool):
    path = outdir / ".done" / f"{step}.json"
    if not path.is_file():
        return None
    try:
        stamp = json.loads(path.read_text())
    except ValueError:
        return None
    if stamp.get("key") != _stamp_key(quick):
        return None
    if not all((outdir / f).is_file() for f in stamp.get("files", [])):
        return None
    return stamp


def _mark(outdir: pathlib.Path, step: str, quick: bool, files, seconds):
    (outdir / ".done").mkdir(exist_ok=True)
    atomic_write(outdir / ".done" / f"{step}.json", json.dumps(
        {"key": _stamp_key(quick), "files": list(files), "seconds": round(seconds, 2)}))


# -- the index ----------------------------------------------------------------------------

def _table_md(rows, table) -> str:
    sel = [r for r in rows if r["table"] == table]
    if not sel:
        return ""
    lines = ["| row | c_s | ours | paper (printed) | status | why |",
             "|---|---|---|---|---|---|"]
    for r in sel:
        lines.append(f"| {r['row']} | {r['cs']} | {r.get('ours') or '—'} | "
                     f"{r.get('paper') or '—'} | {r['status']} | "
                     f"{r.get('why') or r.get('note') or ''} |")
    return "\n".join(lines)


def _figure_notes(outdir: pathlib.Path, name: str) -> list:
    try:
        data = json.loads((outdir / f"{name}.json").read_text())
    except (OSError, ValueError):
        return []
    notes = []
    for p in data.get("panels", []):
        if not p.get("computed"):
            notes.append(f"panel {p['label']}: not computed: {p.get('why', '')}")
        elif p.get("limit"):
            notes.append(f"panel {p['label']}: a limit shape (the central part and two free "
                         f"spheres of radius {p['sphere_radius']:.4f} on closed necks; "
                         "docs/limit_shapes.md)")
        elif p.get("marker"):
            notes.append(f"panel {p['label']}: the traced point nearest to {p['marker']} "
                         f"= {p['marker_r0']:.6g} (r0 = {p['r0']:.6g})")
        for n in p.get("notes", []):  # the solve's own notes (e.g. past self-contact)
            notes.append(f"panel {p['label']}: {n}")
    if data.get("kind") == "deformed_catenoid":
        z, r, r0 = data["z"][-1], data["r"][-1], data["r0"]
        cat = r0 * math.cosh(z / r0)
        notes.append(f"at height z = {z:.4g} the deformed neck has r = {r:.4g}, the "
                     f"catenoid {cat:.4g} (perturbation x{data['amplify']:g}): at equal height "
                     f"the deformed neck is "
                     f"{'narrower' if r < cat else 'wider'} (the paper's text says "
                     "\"slightly wider\"; see docs/figures.md)")
    for s in data.get("series", []):
        if s.get("neck_closes"):
            at = ", ".join(f"{r:.4f}" for r in s["neck_closes"])
            found = "; ".join(f"{e['kind']} at {e['r0']:.6f}" for e in s.get("limit_events", [])
                              if e.get("refined"))
            notes.append(f"c_s = {figures.cs_tex(s['cs'])}: the neck closes at r0 = {at}; "
                         f"beyond, the dashed limit-shape family ({found or 'no events'}; "
                         "docs/limit_shapes.md)")
        if "computed" in s and not s["computed"]:
            notes.append(f"c_s = {s['cs']:g}: numerics not computed: {s.get('why', '')}")
    return notes


# The paper's own macros and marker symbols, as a Markdown viewer shows them: the markers
# as Unicode glyphs, the paper's macros as standard LaTeX (MathJax renders the rest).
_MARKDOWN_TEX = [(r"\medbullet", "●"), (r"\blacksquare", "■"), (r"\blacktriangle", "▲"),
                 (r"\Diamondblack", "◆"), (r"\bfe", r"\mathbf{e}"), (r"\bm{", r"\boldsymbol{"),
                 (r"\mrmp", r"\mathrm{p}")]


def markdown_caption(text: str) -> str:
    """A caption quoted from the paper's LaTeX, readable in a Markdown viewer: marker
    macros become the glyphs they draw (and lose their $...$ when nothing else is
    mathematics), the paper's own macros standard ones, \\ref{fig:N} the number N."""
    for macro, plain in _MARKDOWN_TEX:
        text = text.replace(macro, plain)
    text = re.sub(r"\\ref\{(?:fig|tab):?([^}]*)\}", r"\1", text)

    def unmath(m):
        body = m.group(1)
        return body.replace(",", ", ") if re.fullmatch(r"[\s(),●■▲◆]*", body) else m.group(0)
    return re.sub(r"\$([^$]*)\$", unmath, text)


def write_index(outdir: pathlib.Path, quick: bool, done: dict, seconds: float) -> pathlib.Path:
    lines = ["# The paper reproduced by ringvesicle", "",
             f"ringvesicle {__version__}; {'quick set' if quick else 'full set'}; "
             f"{seconds:.0f} s for the steps run this time.",
             "Captions are quoted from the paper; every number, table and figure below is "
             "computed by the package.", "", "## Derived formulas", ""]
    for step, _module, _files, title in FORMULAS:
        if step in done:
            links = ", ".join(f"[{f}]({f})" for f in done[step]["files"])
            lines.append(f"- {title}: {links}")
    lines += ["", "## Tables", ""]
    if "tables" in done:
        tj = json.loads((outdir / "tables.json").read_text())
        rows = tables.compare(tj)
        for t in sorted(tj):
            num = TABLE_CAPTIONS[t].replace("Table", "")
            caption = markdown_caption(CAPTIONS[TABLE_CAPTIONS[t]])
            lines += [f"### Table {num}", "", f"> {caption}", "",
                      f"LaTeX: [{t}.tex]({t}.tex) (paper rounding), [{t}_full.tex]"
                      f"({t}_full.tex) (all digits).", "", _table_md(rows, t), ""]
        lines += ["Full comparison with the reasons for every difference: "
                  "[comparison.md](comparison.md).", ""]
    lines += ["## Figures", ""]
    for name in figures.names(quick):
        if name not in done:
            continue
        num = int(name[3:])
        lines += [f"### Fig. {num}", "", f"> {markdown_caption(CAPTIONS[f'fig:{num}'])}", "",
                  f"![Fig. {num}]({name}.png)", "",
                  f"[{name}.pdf]({name}.pdf), data: [{name}.json]({name}.json)", ""]
        if quick and figures.QUICK.get(name):
            lines.append(f"- quick set: reduced ({', '.join(figures.QUICK[name])} changed); "
                         "the full run draws the figure as captioned")
        if quick and figures.FIGURES[name]["kind"] == "curves":
            lines.append(f"- quick set: c_s = {', '.join(f'{c:g}' for c in figures.QUICK_CS)}"
                         " only")
        lines += [f"- {n}" for n in _figure_notes(outdir, name)]
        lines.append("")
    maps = [(n, t) for n, t in PHASE_MAPS if n in done]
    if maps:
        lines += ["## New: phase maps (not in the paper)", "",
                  "For each constraint, over (c_s, r0): the piece of the lowest bending energy "
                  "among the smooth shapes found (left) and how many were found (right), with "
                  "the fold curves continued in c_s and their turning points (cusps, branch "
                  "points).  Limit shapes with closed necks are not included.  "
                  "`ringvesicle phase`; docs/branches.md, \"Fold curves\".", ""]
        for name, title in maps:
            data = json.loads((outdir / f"{name}.json").read_text())
            g = data["grid_check"]
            tps = "; ".join(f"{t['kind']} at c_s = {t['cs']:.6f} (r0 = {t['r0']:.3f})"
                            for t in data["turning_points"])
            lines += [f"### {title}", "", f"![{name}]({name}.png)", "",
                      f"[{name}.pdf]({name}.pdf), data: [{name}.json]({name}.json)", "",
                      f"- turning points: {tps or 'none'}",
                      f"- grid check: {g['agree']} of {g['columns']} columns have exactly "
                      "the folds of the fold curves", ""]
    studies = [(n, f, t) for n, _m, f, t in STUDIES if n in done]
    if studies:
        lines += ["## New: the expansions against the numerics, and the pinned ring (not in "
                  "the paper)", ""]
        for name, files, title in studies:
            png = next((f for f in files if f.endswith(".png")), None)
            lines += [f"### {title}", ""] + ([f"![{name}]({png})", ""] if png else []) + [
                ", ".join(f"[{f}]({f})" for f in files), ""]
    for name, why in figures.LEFT_OUT.items():
        num = int(name[3:])
        caption = markdown_caption(CAPTIONS[f"fig:{num}"])
        lines += [f"### Fig. {num}: left out", "", f"> {caption}", "",
                  f"Not drawn: {why}.", ""]
    if quick:
        lines += ["The quick set leaves out Tables I and IV, the figures at c_s != 0 and the "
                  "limit checks' numerics; run without --quick for all of them.", ""]
    path = outdir / "index.md"
    write(path, "\n".join(lines))
    return path


def _use_cache(cache) -> None:
    """Every cache of the run under one directory (branch runs and traces, table columns,
    figure data), so a table column and a figure share the runs they both trace; set in
    each unit, since a unit may run in a Dask worker started before the run."""
    os.environ[CACHE_ENV] = str(cache)


def trace_unit(constraint, cs, cache):
    """Unit: the double-precision branch trace of (constraint, c_s), into the cache."""
    _use_cache(cache)
    fd.trace(constraint, cs, cache_dir=cache)


def column_unit(table, cs_text, cache):
    """Unit: one table column, into the tables' cache (the tables step reads it back)."""
    _use_cache(cache)
    tables.cached_column(cache / "tables", table, cs_text, tables.DEFAULT_DPS)


def step_unit(step, quick, outdir, cache):
    """Unit: one step of the reproduction (its files, written into ``outdir``)."""
    _use_cache(cache)
    return dict(steps(quick))[step](outdir, cache)


def _trace_name(constraint, cs) -> str:
    return f"trace {constraint} c_s = {float(cs):.12g}"


def table_columns(quick: bool) -> list:
    """[(table, c_s text)] of the columns the tables step shows."""
    chosen = QUICK_TABLES if quick else sorted(tables.COLUMNS)
    sets = tables.QUICK if quick else tables.CS_VALUES
    return [(t, c) for t in chosen for c in sets[t]]


# Rough seconds of each kind of unit (the full run of 0.6.0 on this project's 2-core
# machine), so the longest start first; the traces come before all, as they unlock
# the table columns and figures that read them.
SECONDS = {"table1": 22, "table4": 19, "table3": 4, "table2": 2, "figure": 2, "sphere": 22,
           "limits": 17, "disc": 14, "catenoid": 6, "phase_area": 100, "phase_volume": 90,
           "disc_orders": 40, "neck": 30, "neck_orders": 25,
           "sphere_orders": 15, "pinned_ring": 60, "unequal_halves": 120}
TRACE_PRIORITY = 100


def units(chosen_steps, quick: bool, outdir, cache) -> list:
    """The units that make ``chosen_steps``: one per step, one per table column the tables
    step reads, one per branch trace a column or figure reads (docs/parallel.md)."""
    out, traces = [], {}

    def trace(constraint, cs):
        name = _trace_name(constraint, cs)
        traces.setdefault(name, par.Unit(name, trace_unit, (constraint, float(cs), cache),
                                         cost=TRACE_PRIORITY))
        return name

    for step in chosen_steps:
        if step == "tables":
            needs = []
            for table, cs_text in table_columns(quick):
                name = f"column {table} c_s = {cs_text}"
                constraint = tables.TRACED.get(table)
                pre = (trace(constraint, tables.cs_float(cs_text)),) if constraint else ()
                out.append(par.Unit(name, column_unit, (table, cs_text, cache), needs=pre,
                                    cost=SECONDS.get(table, 2)))
                needs.append(name)
            out.append(par.Unit(step, step_unit, (step, quick, outdir, cache),
                                needs=tuple(needs), cost=1))
        elif step in dict(PHASE_MAPS):  # its column traces as units of their own
            constraint = step.split("_")[1]
            pre = tuple(trace(constraint, cs) for cs in phase_maps.columns(constraint))
            out.append(par.Unit(step, step_unit, (step, quick, outdir, cache), needs=pre,
                                cost=SECONDS[step]))
        elif step in figures.FIGURES:
            pre = tuple(trace(c, cs) for c, cs in figures.traces_of(step, quick))
            out.append(par.Unit(step, step_unit, (step, quick, outdir, cache), needs=pre,
                                cost=SECONDS["figure"]))
        else:
            out.append(par.Unit(step, step_unit, (step, quick, outdir, cache),
                                cost=SECONDS.get(step, 1)))
    return list(traces.values()) + out


def main(argv=None) -> int:
    ap = OneLineParser(description="Reproduce the paper's formulas, tables and "
                                 "figures, with an index beside the paper's captions.")
    ap.add_argument("--out", required=True, type=_dir, help="directory to write into")
    ap.add_argument("--quick", action="store_true", help="a reduced set (about 1.5 minutes)")
    ap.add_argument("--only", nargs="+", metavar="STEP", help="only these steps")
    ap.add_argument("--cache", type=_dir, help="cache directory (default "
                    "$RINGVESICLE_CACHE or ./.ringvesicle-cache)")
    ap.add_argument("--redo", action="store_true", help="ignore the stamps of finished steps")
    ap.add_argument("--workers", type=workers_arg, default=None, metavar="N",
                    help="worker processes of a local Dask cluster (default: one per core "
                    "when Dask is installed, else 1); 1 runs every step in this process")
    ap.add_argument("--scheduler", metavar="ADDRESS",
                    help="run on an existing Dask cluster (e.g. tcp://host:8786); the "
                    "--out and --cache directories must be visible to every worker")
    ns = ap.parse_args(argv)
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        sys.stderr.write("error: matplotlib is missing: install the plot extra "
                         "(pip install -e \".[plot]\")\n")
        return 2
    if ns.scheduler and not par.dask_available():
        sys.stderr.write(f"error: argument --scheduler: needs Dask: {par.DASK_EXTRA}\n")
        return 2
    workers = ns.workers or par.default_workers()

    cache = ns.cache or pathlib.Path(os.environ.get(CACHE_ENV) or DEFAULT_CACHE)
    _use_cache(cache)
    all_steps = steps(ns.quick)
    if ns.only:
        known = {s for s, _ in all_steps}
        bad = [s for s in ns.only if s not in known]
        if bad:
            sys.stderr.write(f"error: argument --only: unknown step {bad[0]!r} (choose from "
                             f"{', '.join(s for s, _ in all_steps)})\n")
            return 2
        all_steps = [(s, f) for s, f in all_steps if s in ns.only]

    if not (make_dir(ns.out) and make_dir(cache, "--cache")):
        return 2
    t_start = time.perf_counter()
    done, failed, todo = {}, [], []
    for step, _run in all_steps:
        stamp = None if ns.redo else _done(ns.out, step, ns.quick)
        if stamp is not None:
            done[step] = stamp
        else:
            todo.append(step)
    work = units(todo, ns.quick, ns.out, cache)
    n_kept = len(done)
    n_lines = n_kept + len(work)
    for i, step in enumerate(done, 1):
        sys.stderr.write(f"[{i}/{n_lines}] {step}: done before, kept\n")
    if work:
        where = (f"on the Dask cluster at {ns.scheduler}" if ns.scheduler else
                 f"on {workers} worker processes (Dask)" if workers > 1 else "in this process")
        sys.stderr.write(f"{len(work)} units to run {where}\n")
    sys.stderr.flush()
    is_step = {s for s, _ in all_steps}

    def on_done(o, k, total):
        line = f"[{n_kept + k}/{n_lines}] {o.name}: "
        if o.ok:
            if o.name in is_step:
                _mark(ns.out, o.name, ns.quick, o.value, o.seconds)
                done[o.name] = {"files": o.value, "seconds": o.seconds}
            line += f"{o.seconds:.1f} s"
        else:
            failed.append(o.name)
            line += f"{o.status.upper()}: {o.error}"
        sys.stderr.write(line + f" (total {time.perf_counter() - t_start:.0f} s)\n")
        sys.stderr.flush()

    try:
        par.run(work, workers=workers, scheduler=ns.scheduler, on_done=on_done)
    except par.ParallelError as exc:
        sys.stderr.write(f"error: argument --scheduler: {exc}\n" if ns.scheduler else
                         f"error: {exc}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("interrupted: the finished steps are stamped and kept for a rerun\n")
        return EXIT_INTERRUPTED
    for step, _run in steps(ns.quick):  # steps finished in earlier runs, for the index
        if step not in done:
            stamp = _done(ns.out, step, ns.quick)
            if stamp is not None:
                done[step] = stamp
    index = write_index(ns.out, ns.quick, done, time.perf_counter() - t_start)
    failed_steps = [f for f in failed if f in is_step]
    n_units = f"; {len(work)} units run (the progress lines' count: the steps and the " \
        "traces and table columns they need)" if len(work) != len(todo) else ""
    sys.stderr.write(f"index: {index}; {sum(s in done for s in is_step)} of {len(is_step)} "
                     f"steps done{n_units}, {len(failed_steps)} failed"
                     f"{': ' + ', '.join(failed_steps) if failed_steps else ''}\n")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
