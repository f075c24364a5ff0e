"""The paper's Tables I-IV, every cell computed by the package.

    python -m derivations.tables --out DIR [--dps N] [--check] [--workers N]
                                 [--quick] [--only table1 ...]

writes ``table1.tex`` ... ``table4.tex`` (the paper's rounding), ``table1_full.tex`` ...
(every computed digit, with the digit estimate of each cell), and ``comparison.md`` /
``comparison.tex``: each cell beside the paper's printed value, flagged where they
differ beyond the printed rounding, with the reason.

How each cell is computed (fixed area: Tables I, II; fixed volume: III, IV):

* folds (r^a_01, r^a_02, r^v_01, r^v_03): turning points of r0 along the traced
  curves (``numerics.branches``), refined at the working precision;
* r^a_03: dotTheta_0 = 0 on the curve from maximum constriction, where the neck of the
  second branch merges into the equatorial waist -- our reading of the paper's "the
  second branch merges with the original sequence" (the paper gives no criterion);
* r^v_02: the central region of the first branch touches its mirror image (z = 0 and
  dz/dl = 0 at an interior point, refined at the working precision); r^v_sc: the poles
  touch (z(l_p) = 0);
* closing necks (r^v_05 and Table I's last two rows): the limit of a closing neck is
  the kissing point of the limit-shape family (k_central + k_sphere = 2 c_s), refined
  at the working precision and checked against the traced closure (5-7 digits);
* energy crossings (r^a_04, r^v_06) where two computed pieces have equal h_B; when the
  crossing lies in the interval where the smooth branch has pinched off (closed necks,
  the paper's "vanishingly small necks"), on the family of limit shapes
  (``numerics.branches.limit_shapes``), refined at the working precision; r^v_04 (the
  necks touch) also lies on that family;
* maximum-constriction values: the closed forms (``asymptotics.limits``) beside the
  numerics at r0 = 1e-5 on the curve that reaches r0 -> 0 (``solve(branch=
  "max_constriction")``), which differ from the limit by O(r0 ln r0).

Finished columns are cached on disk (atomic writes, keyed by table, c_s, dps and the
package version), so an interrupted run resumes where it stopped.

``--check`` (the default above dps 15) computes every column a second time at
dps + CHECK_EXTRA digits (every refinement redone at the higher precision) and claims
for each cell no more digits than the two agree to (``digits_claimed``: the
refinement's own estimate; ``digits_checked``: the agreement).  ``--workers N``
computes the columns on N Dask worker processes (``numerics.support.parallel``; the
traces first, then the columns, then their checks).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import sys
import time

import mpmath

from derivations import figure_data as fd
from derivations import table_columns
from derivations._out import make_dir, write
from derivations.paper_tables import (  # noqa: F401  (the tables' layout, re-exported)
    CAPTIONS,
    CS_LATEX,
    CS_VALUES,
    PAPER,
    PAPER_NOTE,
    QUICK,
    REASONS,
    ROWS,
)
from derivations.table_columns import (  # noqa: F401  (the columns, re-exported)
    COLUMNS,
    DEFAULT_DPS,
    TRACED,
    column_table1,
    column_table2,
    column_table3,
    column_table4,
    cs_float,
)
from numerics.support import cache as cachelib
from numerics.support import parallel as par
from numerics.support.arguments import OneLineParser, output_dir, workers
from numerics.support.cache import CACHE_ENV, DEFAULT_CACHE


def _dir(text: str) -> pathlib.Path:
    """A directory to write into, created and probed at parsing (before computing)."""
    return pathlib.Path(output_dir(text))

def cached_column(cache: pathlib.Path, table, cs_text, dps):
    """One column of a table: read from the cache, or computed and cached."""
    return _cached(cache, table, cs_text, dps, COLUMNS[table])


def _cached(cache: pathlib.Path, table, cs_text, dps, compute):
    name = f"{table}-{cs_text}-{dps}".replace("/", "_").replace("*", "x")
    key = cachelib.key("table column", {"table": table, "cs": cs_text, "dps": dps},
                       sources=(__file__, table_columns.__file__, fd.__file__), length=16)
    path = cache / f"{name}-{key}.json"
    col = cachelib.read_json(path)
    if col is not None:
        return col
    col = compute(cs_text, dps)
    cache.mkdir(parents=True, exist_ok=True)
    cachelib.atomic_write(path, json.dumps(col, indent=1))
    return col


def _rounded(value: str | None, like: str) -> str:
    """Our value at the paper's printed number of decimals."""
    if value is None:
        return "--"
    decimals = len(like.split(".")[1]) if "." in like else 0
    text = f"{float(value):.{max(decimals, 2)}f}"
    # a value that rounds to zero is printed 0.00, not -0.00 (a closed form that vanishes,
    # e.g. p^v_mc at c_s = 2^(4/3), comes out as -7e-25 at the working precision)
    return text[1:] if text.startswith("-") and float(text) == 0 else text


def _latex(table, cols, full: bool) -> str:
    cs_list = list(cols)
    head = " & ".join(CS_LATEX.get(c, f"${c}$") for c in cs_list)
    lines = [r"\begin{tabular}{||l|" + "c|" * len(cs_list) + "|}", r"\hline\hline",
             rf"$c_s$ & {head} \\", r"\hline\hline"]
    for key, label in ROWS[table]:
        cells = []
        for c in cs_list:
            cell = cols[c].get(key, {"value": None})
            like = _paper_value(table, key, c) or "0.00"
            if cell["value"] is None:
                cells.append("--")
            elif full:
                cells.append(f"{cell['value']} [{cell['digits']:.0f}]")
            else:
                cells.append(_rounded(cell["value"], like))
        lines.append(f"{label} & " + " & ".join(cells) + r" \\ \hline")
    lines.append(r"\hline\end{tabular}")
    what = "every computed digit [correct-digit estimate]" if full else "the paper's rounding"
    return ("% generated by python -m derivations.tables -- do not edit\n"
            f"% {CAPTIONS[table]} ({what})\n" + "\n".join(lines) + "\n")


def _paper_value(table, key, cs_text):
    paper = PAPER[table]
    names = {"2*sqrt(2)": "2 sqrt2", "2**(4/3)": "2^(4/3)"}
    name = names.get(cs_text, cs_text)
    if key not in paper or name not in paper["cs"]:
        return None
    return paper[key][paper["cs"].index(name)]


def agreement(ours: float, printed: str) -> str:
    """How our value meets a printed one: "agrees" (rounds to it), "agrees truncated"
    (the print cut the digits off instead of rounding), "one unit" (within one unit of
    its last printed digit) or "DIFFERS".  A 0 printed without decimals means
    "vanishes" (checked to 5e-3)."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    unit = 10.0 ** (-decimals)
    value = float(printed)
    if printed.lstrip("-") == "0":
        return "agrees" if abs(ours) < 5e-3 else "DIFFERS"
    diff = abs(ours - value)
    if diff <= 0.5 * unit * (1 + 1e-9):
        return "agrees"
    if math.trunc(ours / unit * (1 + 1e-12)) == round(value / unit):
        return "agrees truncated"
    if diff <= 1.5 * unit:
        return "one unit"
    return "DIFFERS"


def compare(tables: dict) -> list[dict]:
    rows = []
    for table, cols in tables.items():
        for key, _label in ROWS[table]:
            for c, col in cols.items():
                cell = col.get(key)
                if cell is None:
                    continue
                printed = _paper_value(table, key, c)
                ours = cell["value"]
                row = {"table": table, "row": key, "cs": c, "ours": ours, "paper": printed,
                       "note": cell.get("note", "")}
                if printed is None:
                    row["status"] = "ours only"
                elif ours is None:
                    row["status"] = "not computed"
                else:
                    row["status"] = agreement(float(ours), printed)
                    row["difference"] = f"{float(ours) - float(printed):+.3g}"
                reason = REASONS.get((table, key, c)) or REASONS.get((table, key))
                if reason and row["status"] not in ("agrees", "agrees truncated"):
                    row["why"] = reason
                elif row["status"] in ("DIFFERS", "one unit"):
                    row["why"] = ("within one unit of the printed last digit" if
                                  row["status"] == "one unit" else "not explained yet")
                rows.append(row)
    return rows


def _comparison_md(rows) -> str:
    lines = ["# Tables I-IV: computed cells against the paper's printed values", "",
             PAPER_NOTE, "",
             "| table | row | c_s | ours | paper | status | why |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        ours = r["ours"] if r["ours"] is not None else "--"
        # a cell's own note repeats the reason for cells that are not computed
        note = "" if r["status"] == "not computed" and r.get("why") else r["note"]
        why = "; ".join(t for t in (r.get("why", ""), note) if t)
        lines.append(f"| {r['table']} | {r['row']} | {r['cs']} | {ours} | {r['paper'] or '--'} "
                     f"| {r['status']} | {why} |")
    return "\n".join(lines) + "\n"


def _comparison_tex(rows) -> str:
    def esc(t):
        return (t or "--").replace("_", r"\_").replace("^", r"\^{}").replace("->", "$\\to$")

    lines = ["% generated by python -m derivations.tables -- do not edit",
             r"\begin{longtable}{llllll}", r"table & row & $c_s$ & ours & paper & status \\",
             r"\hline"]
    for r in rows:
        ours = r["ours"][:12] if r["ours"] else "--"
        lines.append(f"{esc(r['table'])} & {esc(r['row'])} & {esc(r['cs'])} & {esc(ours)} & "
                     f"{esc(r['paper'])} & {esc(r['status'])} \\\\")
    lines.append(r"\end{longtable}")
    return "\n".join(lines) + "\n"


CHECK_EXTRA = 10  # digits the checking refinement runs above --dps


def agreement_digits(a: str, b: str, cap: float) -> float:
    """Digits to which a printed value ``a`` agrees with a more precise ``b``: ``cap`` when
    ``a`` is ``b`` correctly rounded to as many significant digits as ``a`` shows, else
    -log10 |a - b| / max(1, |b|), at most cap."""
    ctx = mpmath.MPContext()
    ctx.dps = int(cap) + 30
    x, y = ctx.mpf(a), ctx.mpf(b)
    shown = len(a.lstrip("+-").split("e")[0].replace(".", "").lstrip("0")) or 1
    if x == y or x == ctx.mpf(ctx.nstr(y, shown)):
        return float(cap)
    return round(min(float(cap), max(0.0, float(-ctx.log10(abs(x - y) / max(1, abs(y)))))),
                 1)


def checked_column(col: dict, ref: dict, dps: int) -> dict:
    """``col`` with each cell's digits capped by its agreement with ``ref`` (the same
    column at a higher precision)."""
    out = {}
    for key, cell in col.items():
        other = ref.get(key) if isinstance(cell, dict) else None
        if not isinstance(cell, dict) or other is None or cell.get("value") is None \
                or other.get("value") is None:
            out[key] = cell
            continue
        agree = agreement_digits(cell["value"], other["value"], dps)
        out[key] = dict(cell, digits_claimed=cell["digits"], digits_checked=agree,
                        digits=min(float(cell["digits"]), agree))
    return out


def _column_unit(table, cs_text, dps, tables_cache, root):
    """Unit: one column into the tables' cache (every cache under ``root``, set in the
    unit: it may run in a worker process started before this run)."""
    os.environ[CACHE_ENV] = str(root)
    return _cached(pathlib.Path(tables_cache), table, cs_text, dps, COLUMNS[table])


def _trace_unit(constraint, cs_text, root):
    """Unit: the double-precision trace a column reads (its runs into the run cache)."""
    os.environ[CACHE_ENV] = str(root)
    fd.trace(constraint, cs_float(cs_text), cache_dir=root)


def compute_columns(chosen, quick, dps, check, cache, workers=1, scheduler=None) -> dict:
    """{table: {cs_text: column}} (checked when ``check``), on ``workers`` processes."""
    root = pathlib.Path(os.environ.get(CACHE_ENV) or DEFAULT_CACHE).resolve()
    cache = pathlib.Path(cache).resolve()
    units, traced = [], set()
    for table in chosen:
        for cs_text in (QUICK if quick else CS_VALUES)[table]:
            pre = ()
            if table in TRACED:
                name = f"trace {TRACED[table]} {cs_text}"
                if name not in traced:
                    traced.add(name)
                    units.append(par.Unit(name, _trace_unit, (TRACED[table], cs_text, root),
                                          cost=60))
                pre = (name,)
            cost = SECONDS_PER_COLUMN.get(table, 10) * (dps / DEFAULT_DPS)
            units.append(par.Unit(f"{table} {cs_text} {dps}", _column_unit,
                                  (table, cs_text, dps, str(cache), root), needs=pre,
                                  cost=cost))
            if check:
                units.append(par.Unit(f"{table} {cs_text} {dps + CHECK_EXTRA}", _column_unit,
                                      (table, cs_text, dps + CHECK_EXTRA, str(cache), root),
                                      needs=(f"{table} {cs_text} {dps}",), cost=cost * 1.5))

    def done(outcome, finished, total):
        sys.stderr.write(f"[{finished}/{total}] {outcome.name}: {outcome.status}"
                         f"{' ' + outcome.error if outcome.error else ''} "
                         f"({outcome.seconds:.0f} s)\n")
        sys.stderr.flush()

    results = par.run(units, workers=workers, scheduler=scheduler, on_done=done)
    failed = [o for o in results.values() if not o.ok]
    if failed:
        raise RuntimeError(f"{len(failed)} unit(s) failed, first: {failed[0].name}: "
                           f"{failed[0].error}")
    tables = {}
    for table in chosen:
        cols = {}
        for cs_text in (QUICK if quick else CS_VALUES)[table]:
            col = results[f"{table} {cs_text} {dps}"].value
            if check:
                col = checked_column(col, results[f"{table} {cs_text} "
                                                  f"{dps + CHECK_EXTRA}"].value, dps)
            cols[cs_text] = col
        tables[table] = cols
    return tables


# seconds a column takes at dps 15 on this machine (ordering work, not a promise)
SECONDS_PER_COLUMN = {"table1": 35, "table2": 3, "table3": 8, "table4": 45}


def main(argv=None) -> int:
    ap = OneLineParser(description="Compute the paper's Tables I-IV and compare "
                                 "them with its printed values.")
    ap.add_argument("--out", required=True, type=_dir, help="directory to write into")
    ap.add_argument("--dps", type=int, default=DEFAULT_DPS, help="digits of the refined cells (15)")
    ap.add_argument("--quick", action="store_true",
                    help="one or two c_s columns per table (a few minutes)")
    ap.add_argument("--only", nargs="+", choices=sorted(COLUMNS), help="only these tables")
    ap.add_argument("--cache", type=_dir, help="cache directory (default "
                    "$RINGVESICLE_CACHE or ./.ringvesicle-cache)/tables")
    ap.add_argument("--check", action=argparse.BooleanOptionalAction, default=None,
                    help=f"compute every column again at dps + {CHECK_EXTRA} and claim for "
                    "each cell only the digits the two agree to (default: on above dps "
                    f"{DEFAULT_DPS})")
    ap.add_argument("--workers", type=workers, default=1,
                    help="compute the columns on N Dask worker processes (default 1: here)")
    ap.add_argument("--scheduler", metavar="ADDRESS",
                    help="compute the columns on an existing Dask cluster")
    ns = ap.parse_args(argv)
    if not 15 <= ns.dps <= 60:
        sys.stderr.write(f"error: argument --dps: expected 15..60, got {ns.dps}\n")
        return 2

    if not make_dir(ns.out):
        return 2

    cache = ns.cache or pathlib.Path(os.environ.get(CACHE_ENV) or DEFAULT_CACHE) / "tables"
    chosen = ns.only or sorted(COLUMNS)
    check = ns.dps > DEFAULT_DPS if ns.check is None else ns.check
    t_start = time.perf_counter()
    try:
        tables = compute_columns(chosen, ns.quick, ns.dps, check, cache, ns.workers,
                                 ns.scheduler)
    except KeyboardInterrupt:
        sys.stderr.write("interrupted: finished columns are cached; run again to resume\n")
        return 130
    except par.ParallelError as exc:  # an unreachable --scheduler: a bad argument
        sys.stderr.write(f"error: argument --scheduler: {exc}\n")
        return 2
    except (RuntimeError, OSError) as exc:
        sys.stderr.write(f"error: {exc}\n")
        return 1
    for table in chosen:
        cols = tables[table]
        write(ns.out / f"{table}.tex", _latex(table, cols, full=False))
        write(ns.out / f"{table}_full.tex", _latex(table, cols, full=True))
    rows = compare(tables)
    write(ns.out / "comparison.md", _comparison_md(rows))
    write(ns.out / "comparison.tex", _comparison_tex(rows))
    write(ns.out / "tables.json", json.dumps(tables, indent=1))
    counts = {k: sum(r["status"] == k for r in rows) for k in (
        "agrees", "agrees truncated", "one unit", "DIFFERS", "not computed", "ours only")}
    print(f"{len(rows)} cells: " + ", ".join(f"{v} {k}" for k, v in counts.items()) +
          f"; {time.perf_counter() - t_start:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
