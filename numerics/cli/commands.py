"""The commands of ``ringvesicle``: each calls one library function and prints.

A command imports the library it needs when it runs (lazily: ``ringvesicle
solve`` does not load the branch studies, the sweep or the benchmark's peers,
0.35 s of start-up).  Exit status: 0 done, 1 not converged or a refinement
failed (the output is still printed), 2 bad input (one line on stderr naming
the argument)."""

from __future__ import annotations

import csv
import io
import json
import math
import pathlib
import re
import sys
import time

from asymptotics.inputs import check_inputs
from asymptotics.predict import predict, validity

from .. import InputError, drawing, solve
from ..profile import ProfileSample
from ..result import QUANTITY_MEANING, format_number
from ..support import cache
from ..support.arguments import EXIT_BAD_INPUT, EXIT_NOT_CONVERGED, EXIT_OK
from ..support.parallel import ParallelError


def progress_printer(ns, command: str):
    """A progress callback printing ``ringvesicle COMMAND: text`` on stderr, at most every
    PROGRESS_INTERVAL seconds (and each new kind of step), or None when progress is off
    (--quiet, or stderr is not a terminal and --progress was not given)."""
    if getattr(ns, "quiet", False) or not (getattr(ns, "progress", False)
                                           or sys.stderr.isatty()):
        return None
    last = {"t": -math.inf, "kind": None}

    def say(text: str) -> None:
        now = time.monotonic()
        kind = re.sub(r"[-+.\de]+", "#", text)  # the same line with other numbers
        if kind != last["kind"] or now - last["t"] >= PROGRESS_INTERVAL:
            sys.stderr.write(f"ringvesicle {command}: {text}\n")
            sys.stderr.flush()
            last["t"], last["kind"] = now, kind
    return say


PROGRESS_INTERVAL = 1.0  # seconds between two progress lines of the same kind
# ``--branch unequal_halves``: the sliding shape whose halves differ (fixed area;
# numerics.branches.sliding_asymmetric), solved and shown with the pinned ring's code
UNEQUAL_HALVES = "unequal_halves"
RING_UNEQUAL = "sliding ring, unequal halves"


def _text(v) -> str:
    """A value as a reader wants it: no Python syntax."""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if v is None:
        return "-"
    return str(v)


def render_shape_text(d: dict) -> str:
    """The solve result for a reader: a head line, the quantities with their meaning, the
    residuals, the notes (``--json`` gives the same as one JSON object)."""
    which = "area (a = 1)" if d["constraint"] == "area" else "volume (v = 1)"
    checked = (f"{d['correct_digits']} of {d['dps']} digits checked" if d["correct_digits"]
               else "digits not checked")
    lines = [f"fixed {which}, c_s = {d['cs']}, r0 = {d['r0']}, branch {d['branch']}: "
             f"{d['status']} ({checked}; working precision {d['working_dps']} digits; "
             f"{d['seconds']} s)", f"  {d['message']}"]
    width = max(len(k) for k in QUANTITY_MEANING)
    vw = max(len(_text(d[k])) for k in QUANTITY_MEANING)
    for k, meaning in QUANTITY_MEANING.items():
        lines.append(f"{k:<{width}}  {_text(d[k]):<{vw}}  {meaning}")
    res = ", ".join(f"{k} {v}" for k, v in d["residuals"].items()) or "none (not converged)"
    lines.append(f"residuals: {res}")
    if d["folds_before"]:
        lines.append(f"the curve turns {d['folds_before']} time(s) before r0: this is its "
                     "first passage")
    lines.append("notes: " + ("; ".join(d["notes"]) if d["notes"] else "none"))
    return "\n".join(lines)


def write_profile_csv(shape, path, samples: int) -> None:
    """The profile at ``samples`` points: ell, r, z, Theta, kappa, k, energy_density."""
    s = shape.profile.sample(samples)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(ProfileSample._fields)
    for row in zip(*s):
        w.writerow([repr(float(v)) for v in row])
    cache.atomic_write(path, buf.getvalue())


def _scale(ns, command):
    """(Scale or None, exit status or None): the physical scale of --kappa/--radius."""
    from ..support import units

    if ns.kappa is None and ns.radius is None:
        if ns.temperature is not None:
            sys.stderr.write(f"ringvesicle {command}: error: argument --temperature: needs "
                             "--kappa and --radius\n")
            return None, EXIT_BAD_INPUT
        return None, None
    for name, value in (("--kappa", ns.kappa), ("--radius", ns.radius)):
        if value is None:
            sys.stderr.write(f"ringvesicle {command}: error: argument {name}: needed with "
                             f"{'--radius' if name == '--kappa' else '--kappa'}\n")
            return None, EXIT_BAD_INPUT
    try:
        t = units.parse_temperature(ns.temperature) if ns.temperature is not None else \
            units.ROOM_TEMPERATURE
    except units.UnitError as exc:
        sys.stderr.write(f"ringvesicle {command}: error: argument --temperature: {exc}\n")
        return None, EXIT_BAD_INPUT
    for name, parse, value in (("--kappa", lambda v: units.parse_energy(v, t), ns.kappa),
                               ("--radius", units.parse_length, ns.radius)):
        try:
            parse(value)
        except units.UnitError as exc:
            sys.stderr.write(f"ringvesicle {command}: error: argument {name}: {exc}\n")
            return None, EXIT_BAD_INPUT
    return units.Scale(units.parse_energy(ns.kappa, t), units.parse_length(ns.radius), t), None


def render_physical(phys: dict) -> str:
    from ..support.units import UNITS

    return "physical units: " + ", ".join(
        f"{UNITS[k][0]} {v:.6g} {UNITS[k][1]}" for k, v in phys.items())


def _cmd_solve(ns) -> int:
    scale, bad = _scale(ns, "solve")
    if bad is not None:
        return bad
    if ns.samples < 2 or ns.samples > 100000:
        sys.stderr.write("ringvesicle solve: error: argument --samples: expected an integer "
                         f"in [2, 100000], got {ns.samples}\n")
        return EXIT_BAD_INPUT
    if ns.plot:
        try:
            drawing.pyplot()
        except ImportError as exc:
            sys.stderr.write(f"ringvesicle solve: error: argument --plot: {exc}\n")
            return EXIT_BAD_INPUT
    if ns.area_fraction is not None or ns.branch == UNEQUAL_HALVES:
        return _solve_pinned(ns, scale)
    try:
        shape = solve(ns.constraint, ns.cs, ns.r0, ns.dps, throw=False,
                      check_digits=not ns.no_check, branch=ns.branch,
                      progress=progress_printer(ns, "solve"))
    except InputError as exc:
        sys.stderr.write(exc.cli_line("solve"))
        return EXIT_BAD_INPUT
    data = shape.to_dict()
    if scale is not None and shape.profile is not None:
        # 4 significant digits (the material constants have no more); the temperature as given
        data["physical"] = {k: v if k == "temperature_K" else float(f"{v:.4g}")
                            for k, v in scale.convert(shape).items()}
    print(json.dumps(data, indent=1) if ns.json else render_shape_text(data))
    if not ns.json and "physical" in data:
        print(render_physical(data["physical"]))
    if shape.profile is not None:  # converged (also when short of digits: it says so)
        if ns.profile:
            write_profile_csv(shape, ns.profile, ns.samples)
            sys.stderr.write(f"wrote {ns.profile} ({ns.samples} points)\n")
        if ns.plot:
            ax = shape.plot(n=ns.samples)
            ax.figure.savefig(ns.plot, dpi=150, bbox_inches="tight")
            drawing.pyplot().close(ax.figure)
            sys.stderr.write(f"wrote {ns.plot}\n")
    elif ns.profile or ns.plot:
        sys.stderr.write("ringvesicle solve: no shape to write (not converged)\n")
    return EXIT_OK if shape.success else EXIT_NOT_CONVERGED


def _two_half_options(ns, command, extra=()) -> str | None:
    """The error line for options a two-half shape (``--area-fraction`` or ``--branch
    unequal_halves``) does not take, or None."""
    unequal = ns.branch == UNEQUAL_HALVES
    what = "--branch unequal_halves" if unequal else "--area-fraction"
    for given, name in ((ns.constraint != "area", "--constraint"),
                        (unequal and ns.area_fraction is not None, "--area-fraction"),
                        (not unequal and ns.branch != "sphere", "--branch"), *extra):
        if given:
            why = {"--constraint": f"fixed area only with {what} " + (
                "(solved as the pinned shape whose tensions agree; at fixed volume the "
                "unequal halves are traced in double precision only, "
                "numerics.branches.asymmetric)" if unequal else
                "(at fixed volume the tension is 0 on both sides, and a pinned ring "
                "holds no more than a sliding one)"),
                   "--area-fraction": f"not with {what} (the fraction is computed)",
                   "--ring": f"not with {what} (the ring is pinned)"}.get(
                       name, f"not with {what} (yet)")
            return f"ringvesicle {command}: error: argument {name}: {why}\n"
    return None


def _solve_two_halves(ns, check_digits, say):
    """The pinned shape at --area-fraction, or the sliding shape with unequal halves."""
    from ..branches import pinned, sliding_asymmetric

    if ns.branch == UNEQUAL_HALVES:
        return sliding_asymmetric.solve_sliding_asymmetric(
            ns.cs, ns.r0, ns.dps, throw=False, check_digits=check_digits, progress=say)
    return pinned.solve_pinned(ns.cs, ns.r0, ns.area_fraction, ns.dps, throw=False,
                               check_digits=check_digits, progress=say)


def _solve_pinned(ns, scale) -> int:
    """``solve --area-fraction``: the pinned ring (``branches.pinned.solve_pinned``);
    ``solve --branch unequal_halves``: the sliding shape whose halves differ
    (``branches.sliding_asymmetric``)."""
    line = _two_half_options(ns, "solve", ((ns.profile, "--profile"),
                                           (scale is not None, "--kappa")))
    if line:
        sys.stderr.write(line)
        return EXIT_BAD_INPUT
    try:
        shape = _solve_two_halves(ns, not ns.no_check, progress_printer(ns, "solve"))
    except InputError as exc:
        sys.stderr.write(exc.cli_line("solve"))
        return EXIT_BAD_INPUT
    except ArithmeticError as exc:  # the double-precision start did not get there
        sys.stderr.write(f"ringvesicle solve: not converged: {exc}\n")
        return EXIT_NOT_CONVERGED
    data = shape.to_dict()
    if ns.branch == UNEQUAL_HALVES:
        data["ring"] = RING_UNEQUAL
    print(json.dumps(data, indent=1) if ns.json else render_pinned_text(data))
    if ns.plot and shape.profiles:
        ax = shape.plot(n=ns.samples)
        ax.figure.savefig(ns.plot, dpi=150, bbox_inches="tight")
        drawing.pyplot().close(ax.figure)
        sys.stderr.write(f"wrote {ns.plot}\n")
    elif ns.plot:
        sys.stderr.write("ringvesicle solve: no shape to write (not converged)\n")
    return EXIT_OK if shape.success else EXIT_NOT_CONVERGED


def render_pinned_text(d: dict) -> str:
    """A pinned-ring result for a reader (the same as ``--json``)."""
    from ..branches.pinned import QUANTITY_MEANING as meaning

    checked = (f"{d['correct_digits']} of {d['dps']} digits checked" if d["correct_digits"]
               else "digits not checked")
    ring = (f"{RING_UNEQUAL}, area fraction {d['area_fraction']} above (computed)"
            if d.get("ring") == RING_UNEQUAL else
            f"pinned ring with area fraction {d['area_fraction']} above")
    lines = [f"fixed area (a = 1), c_s = {d['cs']}, r0 = {d['r0']}, {ring}: "
             f"{d['status']} ({checked}; working "
             f"precision {d['working_dps']} digits; {d['seconds']} s)"]
    width = max(len(k) for k in meaning)
    vw = max(len(_text(d.get(k))) for k in meaning)
    for k, text in meaning.items():
        lines.append(f"{k:<{width}}  {_text(d.get(k)):<{vw}}  {text}")
    res = ", ".join(f"{k} {v}" for k, v in d["residuals"].items()) or "none (not converged)"
    lines.append(f"residuals: {res}")
    lines.append("notes: " + ("; ".join(d["notes"]) if d["notes"] else "none"))
    return "\n".join(lines)


def _cmd_asymptotic(ns) -> int:

    try:
        pred = predict(ns.regime, ns.constraint, ns.cs, ns.r0, ns.dps, order=ns.order)
        valid = validity(ns.regime, ns.constraint, ns.cs, ns.r0, pred.get("rho_D"),
                         order=ns.order)
        if ns.compare:  # the numerics' own range (r0 >= MIN_R0): before anything is computed
            check_inputs(ns.constraint, ns.cs, ns.r0, ns.dps)
    except InputError as exc:
        sys.stderr.write(exc.cli_line("asymptotic"))
        return EXIT_BAD_INPUT
    data = {"regime": ns.regime, "constraint": ns.constraint, "cs": str(ns.cs), "r0": str(ns.r0),
            "dps": ns.dps}
    data.update({k: format_number(v, ns.dps) for k, v in pred.items()})
    data["validity"] = {k: (f"{v:.3g}" if isinstance(v, float) else v)
                        for k, v in valid.items()}
    if not valid["inside"]:
        sys.stderr.write(f"ringvesicle asymptotic: warning: {valid['warning']}\n")
    status = EXIT_OK
    if ns.compare:
        shape = solve(ns.constraint, ns.cs, ns.r0, ns.dps, throw=False, check_digits=False,
                      progress=progress_printer(ns, "asymptotic"))
        data["converged"] = bool(shape.success)
        data["numeric"] = {k: format_number(getattr(shape, k), ns.dps) for k in pred
                           if hasattr(shape, k)}
        data["difference"] = {k: format_number(getattr(shape, k) - v, 6) for k, v in pred.items()
                              if hasattr(shape, k)}
        # beside validity's estimate of the first term left out (a relative size)
        data["relative_difference"] = {
            k: f"{float((getattr(shape, k) - v) / getattr(shape, k)):.3g}"
            for k, v in pred.items() if hasattr(shape, k) and getattr(shape, k) != 0}
        data["seconds"] = f"{shape.seconds:.3f}"
        if not shape.success:
            data["message"] = shape.message
            status = EXIT_NOT_CONVERGED
    if ns.json:
        print(json.dumps(data, indent=1))
    else:
        width = max(len(k) for k in pred)
        print(f"{'quantity':<{width}}  {'asymptotic':<{ns.dps + 8}}" +
              ("  numeric / (difference, relative)" if ns.compare else ""))
        for k in pred:
            line = f"{k:<{width}}  {data[k]:<{ns.dps + 8}}"
            if ns.compare and k in data["numeric"]:
                rel = data["relative_difference"].get(k)
                line += (f"  {data['numeric'][k]}  ({data['difference'][k]}"
                         + (f", {rel})" if rel is not None else ")"))
            print(line)
        print(f"next order: {valid['next_order_is']} = {valid['next_order']:.3g} "
              f"({'inside' if valid['inside'] else 'outside'} the {ns.regime} regime)")
    return status


def _cmd_sweep(ns) -> int:
    from ..tools import sweep as sw  # lazy: see the module docstring

    scale, bad = _scale(ns, "sweep")
    if bad is not None:
        return bad
    if scale is not None and ns.area_fraction is not None:
        sys.stderr.write("ringvesicle sweep: error: argument --kappa: not with "
                         "--area-fraction (yet)\n")
        return EXIT_BAD_INPUT

    out = pathlib.Path(ns.out) if ns.out else None
    fmt = "json" if (out is None or out.suffix.lower() == ".json") else "csv"
    if out is not None and out.suffix.lower() not in (".csv", ".json"):
        sys.stderr.write("ringvesicle sweep: error: argument --out: expected a file name "
                         f"ending in .csv or .json, got {ns.out!r}\n")
        return 2
    if out is not None and not (out.parent.is_dir() and cache.writable_dir(out.parent)):
        sys.stderr.write("ringvesicle sweep: error: argument --out: directory "
                         f"{str(out.parent)!r} does not exist or is not writable\n")
        return 2

    def progress(i, n, r0, row, cached):
        if ns.quiet:
            return
        line = f"[{i}/{n}] r0 = {r0}: {row['status']}{' (cached)' if cached else ''}"
        if row.get("notes"):
            line += "; note: " + "; ".join(row["notes"])
        sys.stderr.write(line + "\n")
        sys.stderr.flush()

    if ns.r0 is not None and (ns.from_ is not None or ns.to is not None or ns.log):
        sys.stderr.write("ringvesicle sweep: error: argument --r0: not allowed with "
                         "--from/--to/--log\n")
        return 2
    if ns.r0 is None and (ns.from_ is None or ns.to is None):
        sys.stderr.write("ringvesicle sweep: error: the arguments --from and --to (or --r0) "
                         "are required\n")
        return 2
    try:
        if ns.plot:
            drawing.pyplot()  # before the work: an ImportError names the extra
        rows = sw.sweep(ns.constraint, ns.cs, ns.from_, ns.to, ns.points, ns.dps, r0=ns.r0,
                        log=ns.log, check_digits=not ns.no_check, cache_dir=ns.cache,
                        progress=progress, branch=ns.branch, workers=ns.workers,
                        scheduler=ns.scheduler,
                        **({} if ns.area_fraction is None else
                           {"area_fraction": ns.area_fraction}))
    except (InputError, ParallelError) as exc:
        return _bad_input("sweep", exc)
    except ImportError as exc:
        sys.stderr.write(f"ringvesicle sweep: error: argument --plot: {exc}\n")
        return EXIT_BAD_INPUT
    if ns.plot:
        drawing.draw_sweep(rows, ns.plot)
        sys.stderr.write(f"wrote {ns.plot}\n")
    if scale is not None:  # beside the reduced values, never in the cache
        from asymptotics.inputs import exact_real

        for row in rows:
            if row["converged"]:
                values = {k: float(row[k]) for k in ("force", "mu", "p", "energy")}
                values["r0"] = float(exact_real("r0", row["r0"]))
                row["physical"] = {k: v if k == "temperature_K" else float(f"{v:.4g}")
                                   for k, v in scale.convert(values).items()}
    text = sw.render(rows, fmt)
    if out is None:
        sys.stdout.write(text)
    else:
        cache.atomic_write(out, text)
        sys.stderr.write(f"wrote {out} ({len(rows)} points)\n")
    return 0 if all(r["converged"] for r in rows) else 1


def _cmd_branches(ns) -> int:
    from .. import branches  # lazy: see the module docstring

    say = progress_printer(ns, "branches")
    steps = [0]

    def progress(r0):
        steps[0] += 1
        if say:
            say(f"continuation step {steps[0]}, r0 = {r0:.6g}")

    try:
        neck = float(ns.neck_threshold)
        if not (math.isfinite(neck) and 0 < neck < 1):
            raise InputError("neck-threshold", "a number in (0, 1)", ns.neck_threshold)
        r0s = ns.search_r0 or (branches.search_grid(ns.constraint, ns.search)
                               if ns.search else None)
        top = branches.SEARCH_TOP[ns.constraint]
        bad = [r for r in r0s or () if not r < top]
        if bad:  # before the trace: nothing is computed for a bad argument
            raise InputError("search-r0", f"values of r0 below {top:.6g}", bad[0])
        data = branches.traced_json(ns.constraint, ns.cs, dps=ns.dps, refine=not ns.no_refine,
                                    options=branches.TraceOptions(neck_threshold=neck),
                                    points=True, cache_dir=ns.cache,
                                    use_cache=not ns.no_cache, progress=progress)
        from ..branches import named

        data["names"] = [p.to_json() for p in named.pieces_of_trace(data)]
        if say:
            say("limit-shape families (closed necks)")
        # the families continue the closing necks; they need the traced points
        data["limit_families"] = branches.limit_families(
            data, dps=None if ns.no_refine else ns.dps)
        if ns.plot:
            drawing.pyplot()  # before the work: an ImportError names the extra
        if ns.stability:
            from ..branches.spectra import branch_spectra

            data["stability"] = branch_spectra(
                data, every=ns.every, progress=(lambda m: say(m)) if say else None)
        if ns.plot:
            drawing.draw_branch_diagram(data, ns.plot)
            sys.stderr.write(f"wrote {ns.plot}\n")
        if not ns.points:  # the points were needed by the stability marks and the plot
            for b in data["branches"]:
                b.pop("points", None)
        if r0s:
            data["search"] = branches.deflation_search(
                ns.constraint, ns.cs, r0s, cache_dir=ns.cache,
                progress=(lambda m: say(m)) if say else None,
                refine_dps=None if ns.no_refine else ns.dps)
            if r0s == branches.search_grid(ns.constraint, named.SEARCH_POINTS):
                # the standard search: its curves are the isolas by name
                own = [c for c in data["search"]["curves"] if c.get("joins_traced_at") is None]
                for j, c in enumerate(own):
                    c["name"] = f"isola:{j}"
    except InputError as exc:
        sys.stderr.write(exc.cli_line("branches"))
        return 2
    except ImportError as exc:
        sys.stderr.write(f"ringvesicle branches: error: argument --plot: {exc}\n")
        return 2
    except OSError as exc:
        sys.stderr.write(f"ringvesicle branches: error: argument --cache: {exc}\n")
        return 2
    family_events = [e for f in data["limit_families"] for e in f["events"]]
    failed = [d for d in data["folds"] + data["events"] + data["crossings"] + family_events
              if d.get("why") and not d.get("in_gap")]
    if ns.json:
        print(json.dumps(data, indent=1))
    else:
        _print_branches(data, ns.dps, ns.no_refine)
    return 1 if failed else 0


def _print_branches(data, dps, no_refine) -> None:
    """``ringvesicle branches`` as text: folds, crossings, events, the limit-shape
    families and the search, each value with its digits or why it was not refined."""
    print(f"constraint {data['constraint']}, cs = {data['cs']}, dps {data['dps']}, "
          f"{data['seconds']} s{' (cached)' if data['cached'] else ''}")
    ends = [e for e in data["events"] if "run" in e]  # where a run stopped, not a result
    events = [e for e in data["events"] if "run" not in e]
    for title, rows, keys in (("folds", data["folds"], ("kind", "r0", "energy", "force")),
                              ("crossings", data["crossings"], ("r0", "energy")),
                              ("events", events, ("kind", "r0"))):
        print(f"{title}:" + ("" if rows else " none"))
        for d in rows:
            # an unrefined value is a double-precision estimate: 6 digits, not 17
            cells = [f"{k} = {d[k]:.6g}" if isinstance(d[k], float) and not d.get("refined")
                     else f"{k} = {d[k]}" for k in keys if k in d]
            note = (f"  [{d['digits']} digits]" if d.get("refined") else
                    f"  [not refined: {d['why']}]" if d.get("why") else
                    "  [double-precision estimate]")
            print("  " + ", ".join(cells) + note)
    print("where the runs stopped (the r0 of the last traced point, not a refined value):")
    for e in ends:
        r0 = e["r0"] if isinstance(e["r0"], str) else (
            f"{e['r0']:.{int(e['digits']) + 1}g}" if "digits" in e else f"{e['r0']:.4g}")
        print(f"  run {e['run']}: {e['kind']} at r0 ~ {r0} ({e['message']})")
    if data.get("names"):
        print("pieces by name (solve --branch NAME; r0 monotone on each; double precision):")
        for p in data["names"]:
            lo, hi = p["r0_range"]
            e0, e1 = p["energy_range"]
            print(f"  {p['name']:<10} r0 {lo:.6g} .. {hi:.6g}, h_B {e0:.6g} .. {e1:.6g}")
    _print_families(data, dps, no_refine)
    if "stability" in data:
        _print_stability(data["stability"])
    if "search" in data:
        _print_search(data["search"])


def _print_stability(st) -> None:
    print(f"stability (m = 0..{st['m_max']}, every {st['every']}th traced point; index = "
          "negative eigenvalues, m > 0 counted twice; the index changes between the r0 "
          "shown):")
    for run in st["runs"]:
        print(f"  {run['label']}:" + ("" if run["pieces"] else " no resolved point"))
        for pc in run["pieces"]:
            what = "stable" if pc["index"] == 0 else (
                f"unstable, index {pc['index']} ({', '.join(pc['negative'])})")
            print(f"    r0 {pc['r0_from']:.6g} .. {pc['r0_to']:.6g}: {what} "
                  f"[{pc['points']} points]")
        bad = [m for m in run["marks"] if m["index"] is None]
        if bad:
            print("    unresolved at r0 = " + ", ".join(f"{m['r0']:.6g}" for m in bad))


def _print_families(data, dps, no_refine) -> None:
    print("limit-shape families (closed necks; traced in double precision, events "
          + ("in double" if no_refine else f"refined at {dps} digits") + "):"
          + ("" if data["limit_families"] else " none"))
    for f in data["limit_families"]:
        lo, hi = f["r0_range"]
        print(f"  from the closing neck of {f['start']}: r0 {lo:.6g} .. {hi:.6g}, "
              f"ends: {f['end']['kind']} ({f['end']['message']})")
        for e in f["events"]:
            what = e["kind"] + (f" with {e['against']}" if "against" in e else "")
            note = (f"  [{e['digits']} digits]" if e.get("refined") else
                    f"  [not refined: {e.get('why')}]")
            r0 = e["r0"] if isinstance(e["r0"], str) else \
                f"{e['r0']:.{int(e.get('digits', 2)) + 1}g}"
            print(f"    {what}, r0 = {r0}" + note)


def _print_search(d) -> None:
    print(f"search for shapes on none of the traced curves ({d['precision']} "
          f"precision, {d['seconds']} s): {d['summary']}")
    for row in d["rows"]:
        for n in row["new"]:
            print(f"  r0 = {row['r0']:.6g}: h_B = {n['energy']:.10g}, "
                  f"theta_dot0 = {n['theta_dot0']:.6g}, neck radius "
                  f"{n['neck_radius']:.3g}"
                  + ("" if n["physical"] else "  [self-touching: not physical]")
                  + (f"  (curve {n['curve']})" if "curve" in n else ""))
    for k, c in enumerate(d.get("curves", [])):
        lo, hi = c["r0_range"]
        folds = ", ".join(f"{f['r0']} [{f['digits']} digits]" if f.get("refined") else
                          f"{f['r0']:.6g}" for f in c["folds"]) or "none"
        ends = " and ".join(f"{e['kind']} at r0 = {e['r0']:.6g}" for e in c["ends"])
        name = f" ({c['name']})" if "name" in c else ""
        print(f"  curve {k}{name}: r0 {lo:.6g} .. {hi:.6g}, folds at r0 = {folds}, ends: "
              f"{ends}; h_B {c['energy_range'][0]:.6g} .. {c['energy_range'][1]:.6g}"
              + (f"; {c['self_touching_points']} self-touching points"
                 if c["self_touching_points"] else "")
              + (f"; passes through a traced shape at r0 = {c['joins_traced_at']:.6g}"
                 " (a traced curve continued past its trace's end)"
                 if c.get("joins_traced_at") is not None else ""))


def _cmd_bench(ns) -> int:
    from ..tools import bench  # lazy: see the module docstring

    opts = dict(bench.QUICK) if ns.quick else {"scenes": None, "dps": bench.FULL_DPS, "repeats": 3,
                                         "methods": None, "odefun_max_dps": 30}
    if ns.scene:
        opts["scenes"] = tuple(ns.scene)
    if ns.dps:
        bad = [d for d in ns.dps if not 15 <= d <= 1000]
        if bad:
            print(f"ringvesicle bench: error: argument --dps: expected 15..1000, got {bad[0]}",
                  file=sys.stderr)
            return 2
        opts["dps"] = tuple(sorted(set(ns.dps)))
    if ns.repeats is not None:
        if ns.repeats < 1:
            print("ringvesicle bench: error: argument --repeats: expected >= 1, got "
                  f"{ns.repeats}", file=sys.stderr)
            return 2
        opts["repeats"] = ns.repeats
    report = bench.run(opts["scenes"], opts["dps"], opts["methods"], opts["repeats"],
                 progress=lambda m: print(m, file=sys.stderr, flush=True),
                 odefun_max_dps=opts["odefun_max_dps"], before=ns.before)
    if ns.stability:
        report["stability"] = bench.stability(quick=ns.quick,
                                        progress=lambda m: print(m, file=sys.stderr, flush=True))
    report["growth"] = bench.growth_exponents(report["rows"], report.get("stability", []))
    if ns.plot:
        if not bench.plot(report, ns.plot):
            print("matplotlib is not installed (pip install 'ringvesicle[plot]'): no plot",
                  file=sys.stderr)
    if ns.json:
        print(json.dumps(report, indent=1, default=str))
    else:
        print(bench.render_table(report))
        if "stability" in report:
            print()
            print(bench.render_stability(report["stability"], report["growth"]))
    return 0


def _bad_input(command: str, exc) -> int:
    """One line on stderr for a bad argument (an InputError names it; a ParallelError is
    about --scheduler, the only parallel option not checked at parsing); exit status 2."""
    if isinstance(exc, ParallelError):
        sys.stderr.write(f"ringvesicle {command}: error: argument --scheduler: {exc}\n")
    else:
        sys.stderr.write(exc.cli_line(command))
    return EXIT_BAD_INPUT


def _claimed(digits_str, digits) -> str:
    """A number given as a string of many digits, to the digits claimed and one guard
    digit (the JSON keeps them all)."""
    import mpmath

    ctx = mpmath.MPContext()
    ctx.dps = len(digits_str) + 5
    return ctx.nstr(ctx.mpf(digits_str), max(1, math.ceil(digits)) + 1, strip_zeros=False)


def _continued_in_cs(name, ns, compute, drawer):
    """Run a folds/events study: its data (None after printing the JSON), or 2 after a bad
    input's one line; the plot drawn when asked, the header line printed."""
    try:
        data = compute()
    except InputError as exc:
        sys.stderr.write(exc.cli_line(name))
        return 2
    if ns.plot:
        getattr(drawing, drawer)(data, ns.plot)  # matplotlib is imported only here
    if ns.json:
        print(json.dumps(data, indent=1))
        return None
    print(f"constraint {data['constraint']}, cs = {data['cs']}, c_s range "
          f"[{data['cs_range'][0]:g}, {data['cs_range'][1]:g}], {data['seconds']} s")
    return data


def _print_refined(wp, dps) -> None:
    """The working-precision line of a turning point or a merge (claimed digits + one
    guard digit), or why it was not refined; nothing when no --dps was given."""
    if wp is None:
        return
    if not wp["refined"]:
        print(f"    at dps {dps}: NOT refined: {wp['why']}")
        return
    extra = f"residual {wp['residual']}, " if "residual" in wp else ""
    print(f"    at dps {wp['dps']} and {wp['dps'] + 10}: c_s = "
          f"{_claimed(wp['cs'], wp['cs_digits'])} [{wp['cs_digits']} digits], r0 = "
          f"{_claimed(wp['r0'], wp['r0_digits'])} [{wp['r0_digits']} digits]; "
          f"{extra}{wp['seconds']} s")


def _cmd_folds(ns) -> int:
    from .. import branches  # lazy: see the module docstring

    say = progress_printer(ns, "folds")

    def progress(point):
        if say:
            say(f"fold curve at c_s = {point.cs:.6g}, r0 = {point.r0:.6g}")

    data = _continued_in_cs("folds", ns, lambda: branches.fold_map(
        ns.constraint, ns.cs, cs_min=ns.cs_from, cs_max=ns.cs_to, progress=progress,
        dps=ns.dps, say=say), "draw_fold_curves")
    if data is None or isinstance(data, int):
        return data or 0
    print("folds at cs:" + ("" if data["folds"] else " none"))
    for f in data["folds"]:
        if f.get("residual") is None:
            print(f"  {f['kind']}: r0 ~ {f['r0']:.6g}: NOT located: {f['error']}")
            continue
        print(f"  {f['kind']}: r0 = {f['r0']:.15g} (residual {f['residual']:.1e})" +
              (f"; its fold curve stopped: {f['error']}" if "error" in f else ""))
    print("turning points of c_s on the fold curves:" +
          ("" if data["turning_points"] else " none in the range"))
    for t in data["turning_points"]:
        # the digits claimed and one guard digit (the JSON has every digit computed)
        print(f"  {t['kind']}: c_s = {t['cs']:.{math.ceil(t['digits']) + 1}g} "
              f"[{t['digits']} digits], r0 = {t['r0']:.{math.ceil(t['r0_digits']) + 1}g} "
              f"[{t['r0_digits']} digits]")
        _print_refined(t.get("working_precision"), data["dps"])
    for c in data["curves"]:
        print(f"  fold curve from c_s = {c['cs'][0]:g}, r0 = {c['r0'][0]:.6g}: "
              f"{len(c['cs'])} points, ends: {c['end']}")
    return 0


def _cmd_events(ns) -> int:
    from .. import branches  # lazy: see the module docstring

    say = progress_printer(ns, "events")
    data = _continued_in_cs("events", ns, lambda: branches.event_map(
        ns.constraint, ns.cs, cs_min=ns.cs_from, cs_max=ns.cs_to, progress=say,
        dps=ns.dps, closing_necks=ns.closing_necks, isolas=ns.isolas), "draw_event_curves")
    if data is None or isinstance(data, int):
        return data or 0
    if "isola_pieces" in data:
        got = data["isola_pieces"]
        print("isola pieces at cs (the deflation search):" + ("" if got else " none found"))
        for p in got:
            print(f"  {p['name']}: r0 {p['r0_range'][0]:.4g} .. {p['r0_range'][1]:.4g}, "
                  f"h_B {p['energy_range'][0]:.6g} .. {p['energy_range'][1]:.6g}")
    print("events at cs:" + ("" if data["events"] else " none"))
    for e in data["events"]:
        between = f", {e['pieces'][0]} and {e['pieces'][1]}" if "pieces" in e else ""
        print(f"  {e['kind']}: r0 ~ {e['r0']:.4g} (on the traced points{between})")
    print("event curves (double precision):")
    for c in data["curves"]:
        if not c["cs"]:
            print(f"  {c['kind']}: {c['end']}")
            continue
        worst = max(c["residual"])
        print(f"  {c['kind']} from c_s = {c['cs'][0]:g}, r0 = {c['r0'][0]:.6g}: "
              f"{len(c['cs'])} points (|E| <= {worst:.0e}), ends: {c['end']}")
    print("where they end on other curves:" +
          ("" if data["meetings"] else " nowhere in the range"))
    for m in data["meetings"]:
        print(f"  {m['kind']}: c_s = {m['cs']:.{math.ceil(m['digits']) + 1}g} "
              f"[{m['digits']} digits], r0 = {m['r0']:.6g}")
        if "refine" in m:
            print(f"    {m['refine']}")
        _print_refined(m.get("working_precision"), data["dps"])
    return 0


def _cmd_phase(ns) -> int:
    from ..branches import phase  # lazy: see the module docstring

    say = progress_printer(ns, "phase")
    if ns.stability and ns.every < 1:
        sys.stderr.write("ringvesicle phase: error: argument --every: expected an integer "
                         f">= 1, got {ns.every}\n")
        return EXIT_BAD_INPUT
    try:
        data = phase.phase_map(ns.constraint, ns.cs_from, ns.cs_to, step=float(ns.cs_step),
                               points=ns.points, workers=ns.workers, scheduler=ns.scheduler,
                               cache_dir=ns.cache, progress=say, events=ns.events,
                               stability_every=ns.every if ns.stability else 0)
    except (InputError, ParallelError) as exc:
        return _bad_input("phase", exc)
    if ns.plot:
        drawing.draw_phase_map(data, ns.plot)
    if ns.json:
        print(json.dumps(data))
    else:
        print(f"constraint {data['constraint']}, c_s {data['cs'][0]:g} .. {data['cs'][-1]:g} "
              f"({len(data['cs'])} columns), {len(data['r0'])} r0 values, "
              f"{data['seconds']} s; covers {data['covers']}")
        print("turning points of c_s on the fold curves:")
        for t in data["turning_points"]:
            print(f"  {t['kind']}: c_s = {t['cs']:.{math.ceil(t['digits']) + 1}g} "
                  f"[{t['digits']} digits], r0 = {t['r0']:.{math.ceil(t['r0_digits']) + 1}g}")
        if "event_meetings" in data:
            print(f"event curves: {len(data['event_curves'])}; where they end on other "
                  "curves:")
            for m in data["event_meetings"]:
                print(f"  {m['kind']}: c_s = {m['cs']:.{math.ceil(m['digits']) + 1}g} "
                      f"[{m['digits']} digits], r0 = {m['r0']:.6g}")
        g = data["grid_check"]
        print(f"grid check: {g['agree']} of {g['columns']} columns have exactly the folds "
              "of the fold curves")
        for c in data["columns"]:
            runs, prev = [], None
            for r0, name in zip(data["r0"], c["lowest"]):
                if name != prev:
                    runs.append(f"{name} from {r0:.3f}")
                    prev = name
            print(f"  c_s = {c['cs']:g}: lowest h_B: " + ", ".join(runs) +
                  f"; up to {max(c['counts'])} smooth shapes")
            if "stability" in c:
                print("    its stability: " + _stability_runs(c["stability"]))
        for f in data["failed_columns"]:
            print(f"  c_s = {f['cs']:g}: FAILED: {f['why']}")
    return 1 if data["failed_columns"] else 0


def _stability_runs(marks) -> str:
    """The marks of a column as runs: "stable from 0.02, index 1 (m = 0 odd) from 0.6"."""
    runs, prev = [], object()
    for mk in marks:
        what = ("undecided" if mk["index"] is None else "stable" if mk["index"] == 0 else
                f"index {mk['index']} ({', '.join(mk['negative'])})")
        if what != prev:
            runs.append(f"{what} from {mk['r0']:.3f}")
            prev = what
    return ", ".join(runs) or "no marks"


def _cmd_stability(ns) -> int:
    from .. import stability  # lazy: see the module docstring

    say = progress_printer(ns, "stability")
    for name, value, lo, hi in (("--m-max", ns.m_max, 0, 20), ("--count", ns.count, 1, 50),
                                ("--max-degree", ns.max_degree, 16, 400)):
        if not lo <= value <= hi:
            sys.stderr.write(f"ringvesicle stability: error: argument {name}: expected an "
                             f"integer in [{lo}, {hi}], got {value}\n")
            return EXIT_BAD_INPUT
    if ns.area_fraction is not None or ns.branch == UNEQUAL_HALVES:
        return _pinned_stability(ns, say)
    try:
        shape = solve(ns.constraint, ns.cs, ns.r0, ns.dps, throw=False, check_digits=False,
                      branch=ns.branch, progress=say)
    except InputError as exc:
        sys.stderr.write(exc.cli_line("stability"))
        return EXIT_BAD_INPUT
    full = shape.to_dict()
    head = {k: full[k] for k in ("constraint", "cs", "r0", "dps", "branch", "status", "energy",
                                 "force", "mu", "p", "z_pole", "notes")}
    if not shape.success:
        print(json.dumps({"shape": head, "stability": None}, indent=1) if ns.json else
              f"the shape did not converge: {shape.message}")
        return EXIT_NOT_CONVERGED
    if say:
        say("second variation: eigenvalues per (m, parity)")
    t0 = time.perf_counter()
    try:
        result = stability.stability(shape, ns.m_max, max_degree=ns.max_degree,
                                     count=ns.count, ring=ns.ring)
    except InputError as exc:  # a pinned ring at fixed volume
        sys.stderr.write(exc.cli_line("stability"))
        return EXIT_BAD_INPUT
    data = {"shape": head, "ring": ns.ring, "stability": result.to_dict(),
            "seconds": f"{time.perf_counter() - t0:.3f}"}
    if ns.json:
        print(json.dumps(data, indent=1))
        return EXIT_OK
    ring = "" if ns.ring == "sliding" else ", pinned ring (each half keeps its area)"
    _print_spectrum(f"fixed {ns.constraint}, c_s = {head['cs']}, r0 = {head['r0']}, branch "
                    f"{ns.branch}{ring}", result, data["seconds"])
    return EXIT_OK


def _pinned_stability(ns, say) -> int:
    """``stability --area-fraction``: a pinned shape's two-half second variation;
    ``stability --branch unequal_halves [--ring pinned]``: the sliding shape with unequal
    halves, the membrane sliding (default) or that shape held by a pinned ring."""
    from ..branches import pinned

    unequal = ns.branch == UNEQUAL_HALVES
    line = _two_half_options(ns, "stability", () if unequal else
                             ((ns.ring != "sliding", "--ring"),))
    if line:
        sys.stderr.write(line)
        return EXIT_BAD_INPUT
    ring = ns.ring if unequal else "pinned"
    try:
        shape = _solve_two_halves(ns, False, say)
    except InputError as exc:
        sys.stderr.write(exc.cli_line("stability"))
        return EXIT_BAD_INPUT
    full = shape.to_dict()
    head = {k: full.get(k) for k in ("constraint", "cs", "r0", "area_fraction", "dps",
                                     "status", "energy", "force", "mu_up", "mu_down",
                                     "theta_ring", "notes")}
    if not shape.success:
        print(json.dumps({"shape": head, "stability": None}, indent=1) if ns.json else
              f"the shape did not converge: {shape.status}; " + "; ".join(shape.notes))
        return EXIT_NOT_CONVERGED
    t0 = time.perf_counter()
    result = pinned.pinned_stability(shape, ns.m_max, max_degree=ns.max_degree,
                                     count=ns.count, ring=ring)
    data = {"shape": head, "ring": ring, "stability": result.to_dict(),
            "seconds": f"{time.perf_counter() - t0:.3f}"}
    if ns.json:
        print(json.dumps(data, indent=1))
        return EXIT_OK
    what = (f"{RING_UNEQUAL} (area fraction {head['area_fraction']} above, computed)"
            + (", held by a pinned ring" if ring == "pinned" else "") if unequal else
            f"pinned ring at area fraction {head['area_fraction']}")
    _print_spectrum(f"fixed area, c_s = {head['cs']}, r0 = {head['r0']}, {what} (no mirror "
                    "symmetry: one sector per m)", result, data["seconds"])
    return EXIT_OK


def _print_spectrum(what, result, seconds) -> None:
    """The verdict line, the eigenvalues per sector and the notes of a spectrum."""
    verdict = {True: "stable", False: "unstable", None: "marginal (undecided)"}[result.stable]
    print(f"{what}: {verdict}, index {result.index} (Legendre degree up to "
          f"{result.degree}; {seconds} s)")
    print("  eigenvalues of the Hessian of E + mu A - p V per unit area (k_B / R_S^4), "
          "lowest first, +- discretisation error")
    d = result.to_dict()
    for sec in d["sectors"]:
        vals = ", ".join(f"{v} +- {e}" for v, e in zip(sec["eigenvalues"], sec["errors"]))
        print(f"  m = {sec['m']} {sec['parity']:<4}  index {sec['index']}  {vals}")
    print("notes: " + ("; ".join(result.notes) if result.notes else "none"))


COMMANDS = {"solve": _cmd_solve, "asymptotic": _cmd_asymptotic, "sweep": _cmd_sweep,
            "branches": _cmd_branches, "folds": _cmd_folds, "events": _cmd_events,
            "phase": _cmd_phase,
            "stability": _cmd_stability, "bench": _cmd_bench}
