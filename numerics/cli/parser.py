"""The ``ringvesicle`` argument parser: every command, option and its help text."""

from __future__ import annotations

import argparse

from ..result import QUANTITY_MEANING
from ..support.arguments import (
    OneLineParser,
    count,
    existing_dir,
    integer,
    output_dir,
    output_file,
    positive_reals,
    r0_values,
    real,
    workers,
)
from ..support.version import __version__


def _shape_arguments(parser) -> None:
    """--constraint and --cs, the same for every subcommand that names a shape."""
    parser.add_argument("--constraint", required=True, choices=("area", "volume"),
                        help="fixed area (a = 1, p = 0) or fixed volume (v = 1, mu = 0)")
    parser.add_argument("--cs", required=True, type=real,
                        help="reduced spontaneous curvature c_s = R_S C_s")


QUANTITIES_HELP = "what is printed (lengths in units of R_S, energies in k_B):\n" + "\n".join(
    f"  {k:<21} {v}" for k, v in QUANTITY_MEANING.items()) + (
    "\n  correct_digits        digits that agree with an independent solve at 10 more digits"
    "\n  residuals             the checks passed: matching, constraint, H = 0, the two forces"
    "\n  notes                 what a reader must know (e.g. past self-contact)"
    "\n  status, message       converged, or why not (digits_short, continuation_failed, ...)"
    "\n  branch                the curve or named piece solved on (--branch)"
    "\n  folds_before          folds between the sphere and r0 along the curve (sphere, sphere:K)"
    "\n  first_passage         true for --branch sphere: the first passage through r0"
    "\n  working_dps, seconds  the digits the solve worked at (dps + guard) and its run time")


def _unit_arguments(parser) -> None:
    """--kappa, --radius, --temperature: the physical values beside the reduced ones."""
    g = parser.add_argument_group(
        "physical units (optional; the reduced output is unchanged)",
        "with --kappa and --radius the result also gives the ring's force in pN, the "
        "tension in mN/m, the pressure in Pa, the bending energy in k_B T and the ring "
        "radius in um (numerics/support/units.py)")
    g.add_argument("--kappa", metavar="ENERGY",
                   help="bending rigidity, e.g. 20kT (k_B T at --temperature), 8e-20J, 80pNnm")
    g.add_argument("--radius", metavar="LENGTH",
                   help="R_S, the radius of the sphere of the vesicle's area (fixed area) or "
                   "volume (fixed volume), e.g. 10um, 500nm")
    g.add_argument("--temperature", metavar="T", default=None,
                   help="temperature for kT, e.g. 310K or 37C (default 298.15K)")


def _progress_arguments(parser) -> None:
    g = parser.add_mutually_exclusive_group()
    g.add_argument("--progress", action="store_true",
                   help="report progress on stderr (default: only when stderr is a terminal)")
    g.add_argument("--quiet", action="store_true", help="no progress lines")


def build_parser() -> argparse.ArgumentParser:
    ap = OneLineParser(
        prog="ringvesicle",
        description="Shapes of homogeneous spherical fluid vesicles deformed at the equator "
        "by a rigid ring (reduced units: lengths in units of the sphere radius R_S).",
    )
    ap.add_argument("--version", action="version", version=f"ringvesicle {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    sub.required = True
    _add_solve(sub)
    _add_asymptotic(sub)
    _add_sweep(sub)
    _add_branches(sub)
    _add_folds(sub)
    _add_events(sub)
    _add_phase(sub)
    _add_stability(sub)
    _add_bench(sub)
    return ap


def _add_solve(sub) -> None:
    """``ringvesicle solve``."""
    sp = sub.add_parser(
        "solve",
        help="solve one shape: on the curve through the sphere, or on a branch by name",
        description="Solve for the mirror-symmetric shape with ring radius r0: by default on "
        "the curve through the sphere r0 = 1 (its first passage if it folds), or on the "
        "curve or piece --branch names. "
        "Exit status 0 solved, 1 not converged, 2 bad input, 130 interrupted.",
        epilog=QUANTITIES_HELP, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    _shape_arguments(sp)
    sp.add_argument("--r0", required=True, type=real,
                    help="reduced ring radius r0 = R_0/R_S (0 < r0 < sqrt(2) for fixed area)")
    sp.add_argument("--dps", type=integer, default=30,
                    help="decimal digits wanted, 15..1000 (default 30); the solve adds guard "
                    "digits and checks its digits against a higher-precision solve")
    sp.add_argument("--json", action="store_true",
                    help="print one JSON object (numbers as strings with every digit)")
    sp.add_argument("--no-check", action="store_true",
                    help="skip the higher-precision re-solve that counts correct digits")
    sp.add_argument("--branch", default="sphere", metavar="NAME",
                    help="sphere (default): first passage of the curve through the sphere; "
                    "max_constriction: the curve that reaches r0 -> 0 (for r0 < 1, when the "
                    "sphere's curve folds first: fixed area c_s > 2.7, volume c_s > 2.25); "
                    "a piece of a traced curve by name: sphere:K (K-th piece from the "
                    "sphere towards smaller r0), sphere:+K, neck:K, isola:J:K "
                    "(`ringvesicle branches` lists them; docs/branch_names.md; the trace "
                    "is cached in ./.ringvesicle-cache or $RINGVESICLE_CACHE); "
                    "unequal_halves: the free shape without mirror symmetry at r0 (fixed "
                    "area; the membrane slides through the ring, the halves' tensions agree; "
                    "the smaller half above, its area fraction computed; docs/stability.md)")
    sp.add_argument("--area-fraction", metavar="ALPHA", type=real, default=None,
                    help="a ring that lipids cannot pass, with the fraction ALPHA of the "
                    "area above it (fixed area only; the shape need not be mirror-"
                    "symmetric; docs/pinned_ring.md).  Without it the membrane slides "
                    "through the ring (the paper)")
    sp.add_argument("--plot", metavar="FILE", type=output_file(".png", ".pdf", ".svg"),
                    help="also draw the shape into FILE (.png, .pdf or .svg; needs matplotlib)")
    sp.add_argument("--profile", metavar="FILE", type=output_file(".csv"),
                    help="also write the profile to FILE.csv: columns ell, r, z, Theta, kappa, "
                    "k, energy_density at --samples points (double precision)")
    sp.add_argument("--samples", type=integer, default=400,
                    help="points of --plot and --profile along the meridian (default 400)")
    _unit_arguments(sp)
    _progress_arguments(sp)


def _add_asymptotic(sub) -> None:
    """``ringvesicle asymptotic``."""
    sa = sub.add_parser(
        "asymptotic",
        help="asymptotic prediction (small neck, disc limit or near-sphere) at one point",
        description="Print the asymptotic prediction at (cs, r0) with the keys and number "
        "format of `ringvesicle solve`: regime neck (r0 -> 0: the maximum-constriction limit "
        "and the first-order catenoid; --order 2 one order further, matched to the caps), "
        "disc (fixed area, r0 -> sqrt(2)) "
        "or sphere (r0 -> 1: the sphere's linear response, new, not in the paper). "
        "With --compare, also solve numerically and print the numeric value and the "
        "difference per quantity.  Exit status 0 ok, 1 the numerical solve failed, 2 bad input.",
    )
    sa.add_argument("--regime", required=True, choices=("neck", "disc", "sphere"),
                    help="neck: r0 -> 0 (0 < r0 < 1); disc: r0 -> sqrt(2) (fixed area only); "
                    "sphere: r0 -> 1, the linear response (|r0 - 1| < 0.5; adds the "
                    "stiffness K, f0 = K (r0 - 1))")
    _shape_arguments(sa)
    sa.add_argument("--r0", required=True, type=real, help="reduced ring radius r0")
    sa.add_argument("--dps", type=integer, default=30,
                    help="decimal digits of the printed numbers, 15..1000 (default 30)")
    sa.add_argument("--order", type=integer, default=1, choices=(1, 2, 3),
                    help="neck and sphere regimes: 1 (default) the leading order (neck) or "
                    "the linear response (sphere), 2 one order further (neck: the r0 ln r0 "
                    "and r0 terms of f0, mu or p, the r0^2 ln r0 and r0^2 terms of h_B, "
                    "~0.1 s; sphere: the eps^2 terms and K2, f0 = K eps + K2 eps^2, ~1 s, "
                    "~15 s within 0.025 of c_s = 0, 2 or, at fixed volume, 4); 3 at the "
                    "neck only: with the next order's leading logarithm (f0's r0^2 ln^2 r0 "
                    "term, h_B's r0^3 ln^2 r0)")
    sa.add_argument("--json", action="store_true", help="print one JSON object")
    sa.add_argument("--compare", action="store_true",
                    help="also solve numerically (at --dps, without the digit check) and "
                    "print numeric values and differences")
    _progress_arguments(sa)


def _add_sweep(sub) -> None:
    """``ringvesicle sweep``."""
    sw = sub.add_parser(
        "sweep",
        help="solve at evenly spaced r0, or at listed r0, on one branch "
        "(resumable)",
        description="Solve at --points evenly spaced r0 from --from to --to (--log: evenly "
        "in ln r0), or at each r0 of --r0, on the curve through the sphere or the "
        "branch --branch names, writing every point (CSV or JSON) with a progress line per "
        "point on stderr.  Finished points are cached on disk (atomic writes; --cache, default "
        "./.ringvesicle-cache or $RINGVESICLE_CACHE), so an interrupted sweep resumes where "
        "it stopped.  Exit status 0 all converged, 1 some did not, 2 bad input.",
    )
    _shape_arguments(sw)
    sw.add_argument("--from", dest="from_", type=real, metavar="R0", help="first r0")
    sw.add_argument("--to", type=real, metavar="R0", help="last r0")
    sw.add_argument("--points", type=integer, default=11, help="number of r0 values (default 11)")
    sw.add_argument("--log", action="store_true",
                    help="space the points evenly in ln r0 (the neck limit's scale)")
    sw.add_argument("--r0", type=r0_values, metavar="R0,R0,...|@FILE",
                    help="solve at these r0 instead of --from/--to: a comma list, or @FILE "
                    "(values separated by commas, spaces or lines; # comments)")
    sw.add_argument("--dps", type=integer, default=30, help="decimal digits (default 30)")
    sw.add_argument("--out", type=output_file(".csv", ".json"),
                    help="output file, .csv or .json (default: JSON on stdout)")
    sw.add_argument("--cache", type=output_dir, help="cache directory for finished points")
    sw.add_argument("--no-check", action="store_true",
                    help="skip the higher-precision digit check of each point")
    sw.add_argument("--area-fraction", metavar="ALPHA", type=real, default=None,
                    help="a ring that lipids cannot pass, with the fraction ALPHA of the "
                    "area above it (fixed area; as `solve --area-fraction`)")
    sw.add_argument("--branch", default="sphere", metavar="NAME",
                    help="which curve each point is on, as for `ringvesicle solve --branch` "
                    "(a point a named piece does not reach is a failed row, not_on_branch)")
    sw.add_argument("--plot", metavar="FILE", type=output_file(".png", ".pdf", ".svg"),
                    help="also draw the force-extension curve (f0 and h_B against r0, "
                    "self-contact and the points that did not converge marked) into FILE "
                    "(needs matplotlib)")
    sw.add_argument("--quiet", action="store_true",
                    help="no progress line per point on stderr")
    sw.add_argument("--workers", type=workers, default=1, metavar="N",
                    help="solve the points on a local Dask cluster of N worker processes "
                    "(default 1: in this process; docs/parallel.md)")
    sw.add_argument("--scheduler", metavar="ADDRESS",
                    help="solve the points on an existing Dask cluster (tcp://host:8786); "
                    "--cache must be visible to every worker")
    _unit_arguments(sw)


def _add_branches(sub) -> None:
    """``ringvesicle branches``."""
    sr = sub.add_parser(
        "branches",
        help="trace the solution curve through the sphere: folds, crossings, events",
        description="Follow the curve of shapes through the sphere r0 = 1 in both directions "
        "(double-precision pseudo-arclength continuation) to its limits (r0 -> 0, the disc "
        "limit, self-contact, a closing neck), and the curve that reaches r0 -> 0 when that is "
        "another one; print their folds (turning points in r0), energy crossings "
        "and events (theta_dot0 = 0, self-contact, small or closing necks).  Folds, "
        "theta_dot0 = 0, self-contact and crossings are refined at --dps digits (plus guard "
        "digits).  A finished trace is cached on disk (--cache).  Exit status 0 traced, 1 "
        "some refinement failed, 2 bad input.",
    )
    _shape_arguments(sr)
    sr.add_argument("--dps", type=integer, default=15,
                    help="digits of the refined folds, events and crossings (default 15)")
    sr.add_argument("--json", action="store_true",
                    help="print one JSON object with folds, crossings, events and branches")
    sr.add_argument("--points", action="store_true",
                    help="with --json: include every continuation point (double precision)")
    sr.add_argument("--no-refine", action="store_true",
                    help="skip the working-precision refinement (double-precision estimates)")
    sr.add_argument("--neck-threshold", type=real, default="0.01",
                    help="a neck narrower than this counts as small (default 0.01)")
    sr.add_argument("--cache", type=output_dir,
                    help="cache directory (default ./.ringvesicle-cache or $RINGVESICLE_CACHE)")
    sr.add_argument("--no-cache", action="store_true", help="neither read nor write the cache")
    sr.add_argument("--search", type=count, metavar="N",
                    help="also search for shapes on none of the traced curves at N values of "
                    "r0 spread over the range, by deflated Newton from the traced shapes "
                    "(docs/branches.md, 'Disconnected branches'; double precision, 6-10 s "
                    "per r0)")
    sr.add_argument("--search-r0", type=positive_reals, metavar="R0,R0,...",
                    help="the r0 of the search (instead of --search N)")
    sr.add_argument("--stability", action="store_true",
                    help="also the index of the shapes (negative eigenvalues of the second "
                    "variation, m = 0, 1; docs/stability.md) at every --every-th traced point, "
                    "and the pieces of constant index (each point re-solved at 20 digits: "
                    "~0.8 s a point)")
    sr.add_argument("--every", type=count, default=4,
                    help="with --stability: every how many traced points (default 4)")
    sr.add_argument("--plot", metavar="FILE", type=output_file(".png", ".pdf", ".svg"),
                    help="also draw the branch diagram (h_B against r0, folds marked; with "
                    "--stability stable pieces solid, unstable dashed) into FILE (needs "
                    "matplotlib)")
    _progress_arguments(sr)


def _add_folds(sub) -> None:
    """``ringvesicle folds``."""
    sf = sub.add_parser(
        "folds",
        help="the folds of the curves at c_s continued in c_s: fold curves, cusps, "
        "branch points",
        description="Trace the curves at --cs (as `ringvesicle branches`), locate each fold "
        "(the shooting Jacobian singular: the minimally extended system, double "
        "precision) and continue it in c_s over [--cs-from, --cs-to] (two-parameter "
        "continuation).  Prints the turning points of c_s on the fold curves: a cusp "
        "(two folds of one curve meet) or a branch point (two curves at fixed c_s touch: "
        "an isola is born, or two curves reconnect), each with its c_s, r0 and digits.  "
        "With --dps each turning point is refined at the working precision (its own "
        "extended system; minutes per point).  "
        "docs/branches.md, 'Fold curves'.  Exit status 0, 2 bad input.",
    )
    _continued_in_cs_arguments(
        sf, "every turning point",
        "the folds at cs, every fold curve (c_s, r0, residual) and the turning points",
        "the fold curves")


def _continued_in_cs_arguments(sp, refined, json_what, drawn) -> None:
    """The arguments of the commands that continue what is traced at --cs in c_s (folds,
    events): the shape, the c_s range, --dps for what is refined, --json, --plot."""
    _shape_arguments(sp)
    sp.add_argument("--cs-from", type=real, help="lower end of the c_s range (default cs - 1.5)")
    sp.add_argument("--cs-to", type=real, help="upper end of the c_s range (default cs + 1.5)")
    sp.add_argument("--dps", type=integer,
                    help=f"refine {refined} at this many digits, 15..1000, and again at dps + "
                    "10: the digits claimed are those the two agree to (default: double "
                    "precision only)")
    sp.add_argument("--json", action="store_true", help=f"one JSON object: {json_what}")
    sp.add_argument("--plot", type=output_file(".png", ".pdf", ".svg"),
                    help=f"draw {drawn} in the (c_s, r0) plane into this file")
    _progress_arguments(sp)


def _add_events(sub) -> None:
    """``ringvesicle events``."""
    se = sub.add_parser(
        "events",
        help="the energy crossings and central self-contacts at c_s continued in c_s: event "
        "curves and where they end",
        description="Trace the curves at --cs (as `ringvesicle branches`), take each energy "
        "crossing (two pieces with the same h_B: where the shape of least energy changes) "
        "and each central self-contact (fixed volume: the poles meet) and continue it in "
        "c_s over [--cs-from, --cs-to] (double precision).  Prints each curve's end: on a "
        "fold curve, at a turn where two crossings merge, where a neck closes (the "
        "point on the closing neck located), or the range's end.  docs/event_curves.md.  "
        "Exit status 0, 2 bad input.",
    )
    _continued_in_cs_arguments(
        se, "where two crossings merge and where a crossing ends on a closing neck",
        "the events at cs, every event curve (c_s, r0, h_B, residual, end) and where they "
        "meet other curves", "the event curves")
    se.add_argument("--closing-necks", action="store_true",
                    help="also the closing necks at --cs (the kissing points of the limit-"
                    "shape families: where a smooth branch's neck closes) continued in c_s, "
                    "and where two of them merge (double precision)")
    se.add_argument("--isolas", action="store_true",
                    help="also the energy crossings of the curves on neither traced curve "
                    "(the isolas of the standard deflation search, as `ringvesicle solve "
                    "--branch isola:J:K` names them; 6-10 s per search r0 the first time, "
                    "cached) with every piece, continued in c_s")


def _add_phase(sub) -> None:
    """``ringvesicle phase``."""
    sp = sub.add_parser(
        "phase",
        help="the map over (c_s, r0): how many smooth equilibria, which has the lowest h_B",
        description="Trace every column c_s of a grid over [--cs-from, --cs-to], continue the "
        "folds found in c_s (as `ringvesicle folds`), trace the curves through folds that no "
        "traced curve has (isolas), and read each column off on an r0 grid: the number of "
        "smooth shapes found and the piece of the lowest bending energy (sphere:k, neck:k, "
        "isola:k; k counted from the sphere, from r0 -> 0, from the fold).  Limit shapes with "
        "closed necks are not counted.  The columns run as units (--workers, --scheduler: "
        "docs/parallel.md).  Exit status 0, 1 some column failed, 2 bad input.",
    )
    sp.add_argument("--constraint", choices=("area", "volume"), required=True,
                    help="fixed area (a = 1) or fixed volume (v = 1)")
    sp.add_argument("--cs-from", type=real, required=True, help="lowest c_s")
    sp.add_argument("--cs-to", type=real, required=True, help="highest c_s")
    sp.add_argument("--cs-step", type=real, default="0.05", help="c_s step (default 0.05)")
    sp.add_argument("--points", type=integer, default=200, help="r0 grid points (default 200)")
    sp.add_argument("--events", action="store_true",
                    help="also continue the energy crossings, central self-contacts and "
                    "closing necks of the columns in c_s (as `ringvesicle events "
                    "--closing-necks`) and draw them: the regions' other boundaries as "
                    "curves (minutes more)")
    sp.add_argument("--stability", action="store_true",
                    help="mark the lowest shape at every --every-th r0 of each column stable "
                    "or not (the second variation, m = 0, 1, both parities, the membrane "
                    "sliding through the ring; ~1 s a mark)")
    sp.add_argument("--every", type=integer, default=10,
                    help="with --stability: every how many grid r0 a mark (default 10)")
    sp.add_argument("--json", action="store_true", help="print the map as one JSON object")
    sp.add_argument("--plot", type=output_file(".png", ".pdf", ".svg"),
                    help="draw the map (two panels) into this file")
    sp.add_argument("--cache", type=output_dir,
                    help="cache directory (default ./.ringvesicle-cache or $RINGVESICLE_CACHE)")
    sp.add_argument("--workers", type=workers, default=1, metavar="N",
                    help="run the columns on a local Dask cluster of N processes (default 1)")
    sp.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask cluster")
    _progress_arguments(sp)


def _add_stability(sub) -> None:
    """``ringvesicle stability``."""
    st = sub.add_parser(
        "stability",
        help="the stability of one shape: the spectrum of its second variation",
        description="Solve one shape (as `solve` does) and compute the lowest eigenvalues of "
        "the second variation of the constrained energy for normal displacements psi(ell) "
        "cos(m phi), even and odd about the ring's plane (the membrane slides through the "
        "ring; the halves exchange membrane and volume).  Index: the number of negative "
        "eigenvalues (m > 0 counts twice).  Exit status 0 done, 1 the shape did not "
        "converge, 2 bad input, 130 interrupted.",
    )
    _shape_arguments(st)
    st.add_argument("--r0", required=True, type=real, help="reduced ring radius r0 = R_0/R_S")
    st.add_argument("--branch", default="sphere", metavar="NAME",
                    help="which shape at r0, as for `ringvesicle solve --branch` (a name of "
                    "docs/branch_names.md, or unequal_halves: the free shape without mirror "
                    "symmetry, fixed area, one sector per m)")
    st.add_argument("--dps", type=integer, default=20,
                    help="digits of the shape (default 20; the spectrum is computed in double "
                    "precision from it)")
    st.add_argument("--m-max", type=integer, default=2,
                    help="azimuthal numbers m = 0..M (default 2)")
    st.add_argument("--count", type=integer, default=3,
                    help="eigenvalues per (m, parity) (default 3)")
    st.add_argument("--max-degree", type=integer, default=96,
                    help="highest Legendre degree of the discretisation (default 96)")
    st.add_argument("--area-fraction", metavar="ALPHA", type=real, default=None,
                    help="the shape held by a ring that lipids cannot pass at area fraction "
                    "ALPHA (fixed area; as `solve --area-fraction`): its second variation "
                    "on both halves, one sector per m (no mirror symmetry)")
    st.add_argument("--ring", choices=("sliding", "pinned"), default="sliding",
                    help="sliding (default, the paper's: the membrane slides through the "
                    "ring) or pinned (fixed area: a ring that lipids cannot pass, each half "
                    "keeps its area -- the symmetric shape at area fraction 1/2, or with "
                    "--branch unequal_halves that shape)")
    st.add_argument("--json", action="store_true", help="print one JSON object")
    _progress_arguments(st)


def _add_bench(sub) -> None:
    """``ringvesicle bench``."""
    sb = sub.add_parser(
        "bench",
        help="error against run time of our solver and its peers; stability report",
        description="Benchmark: for reference scenes and dps in {15, 30, 50, 100, 200}, the "
        "error of theta_dot0, theta_ddot0, mu or p, h_B and f0 against a higher-precision "
        "reference, and the wall time (median of repeats after a warm-up), for our Taylor/"
        "mpmath solver, the mpmath.odefun baseline, our compiled DOP853 and scipy's "
        "DOP853/Radau shooting and scipy solve_bvp (heyoka when installed).  The full run "
        "(five dps, with --stability and --before) took 37 minutes on the 2-core machine; "
        "--quick about 12 s.",
    )
    sb.add_argument("--quick", action="store_true",
                    help="small smoke version: one scene, dps 15 and 30, one repeat")
    sb.add_argument("--scene", action="append", choices=("area-0.5", "volume-1.5", "area-1e-3",
                                                         "area-disc-1e-2", "area-1e-6"),
                    help="restrict to a scene (repeatable; area-1e-6, the small neck's speed "
                    "goal, only when named, without odefun)")
    sb.add_argument("--dps", type=integer, action="append",
                    help="restrict to these dps (repeatable; default 15 30 50 100 200)")
    sb.add_argument("--repeats", type=integer, default=None,
                    help="timed repeats after the warm-up (default 3; --quick: 1)")
    sb.add_argument("--stability", action="store_true",
                    help="also the stability report: r0 = 1e-2..1e-6 (both constraints), "
                    "rho_D = 0.1..1e-4 (fixed area), self-contact, the folds at c_s = 3; "
                    "smallest dps converging, nodes, conditioning, time, fitted growth")
    sb.add_argument("--before", metavar="DIR", type=existing_dir,
                    help="also time `solve` (as taylor-mp, up to dps 100) in the checkout "
                    "DIR of an earlier version, in a subprocess: the same solve before a "
                    "change, in the same run")
    sb.add_argument("--json", action="store_true",
                    help="print one JSON object with a list `rows` (scene, method, dps, "
                    "error, seconds)")
    sb.add_argument("--plot", metavar="FILE", type=output_file(".png", ".pdf", ".svg"),
                    help="also draw error against time (log-log) into FILE (needs matplotlib)")
