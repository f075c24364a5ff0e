"""The benchmark: error against run time beside the peers, on one machine.

Methods (all on the same multiple-shooting problem, ``numerics.shooting``,
started from the same double-precision continuation point, so only the
integrator and the precision differ):

* ``taylor-mp``   ours: Taylor series by AD on the generated tape, mpmath
                  precision dps + guard digits (``numerics.solve`` end to end);
* ``odefun-mp``   the plain-mpmath baseline: the same Newton with
                  ``mpmath.odefun`` as the integrator (guard digits as ours);
* ``dop853``, ``radau``   scipy shooting in double precision;
* ``solve_bvp``   scipy collocation in double precision on [0, l_p - s0] with
                  the pole series as boundary condition;
* ``heyoka``      listed when the optional package is installed (it is not a
                  dependency; the report says when it was absent).

Error: the largest relative error of theta_dot0, theta_ddot0, mu (or p),
h_B and f0 against a reference solved by ``taylor-mp`` at 20 more digits
than the largest dps of the run.  Time: median of ``repeats`` runs after one
warm-up (wall clock, one process, this machine).
"""

from __future__ import annotations

import functools
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time
from dataclasses import asdict, dataclass

import mpmath

from ...solver import solve
from .peers import (
    heyoka_available,
    run_heyoka,
    run_odefun,
    run_scipy_shooting,
    run_solve_bvp,
    start_point,
)

QUANTITIES = ("theta_dot0", "theta_ddot0", "lam", "energy", "force")
SCENES = {
    "area-0.5": ("area", 0.0, "0.5"),
    "volume-1.5": ("volume", 0.0, "1.5"),
    "area-1e-3": ("area", 0.0, "1e-3"),
    "area-disc-1e-2": ("area", 0.0, repr(math.sqrt(2) - 1e-2)),
    "area-1e-6": ("area", 0.0, "1e-6"),
}
# The scenes of a run that names none (area-1e-6 only when asked for: the speed goal of
# the small neck, issue 29; odefun is not run there -- see ODEFUN_MAX_DPS_OF_SCENE).
DEFAULT_SCENES = ("area-0.5", "volume-1.5", "area-1e-3", "area-disc-1e-2")
# odefun's dps cap per scene where it is lower than the run's (0: not run): area-1e-6 is
# the small neck's speed goal; odefun took 112 s a solve at r0 = 1e-3, dps 30 (session 21).
ODEFUN_MAX_DPS_OF_SCENE = {"area-1e-6": 0}
FULL_DPS = (15, 30, 50, 100, 200)
QUICK = {"scenes": ("area-0.5",), "dps": (15, 30), "repeats": 1, "odefun_max_dps": 15,
         "methods": ("taylor-mp", "odefun-mp", "dop853-compiled", "dop853", "radau",
                     "solve_bvp")}


@dataclass
class Row:
    scene: str
    method: str
    dps: int | None  # None for double-precision methods
    error: float  # max relative error of QUANTITIES (nan if it failed)
    seconds: float
    ok: bool
    note: str = ""


def _values(shape_like) -> dict:
    """The five benchmark quantities from a Shape or a dict with the same names."""
    get = (shape_like.get if isinstance(shape_like, dict) else
           lambda k: getattr(shape_like, k))
    lam = get("mu") if get("constraint") == "area" else get("p")
    return {"theta_dot0": get("theta_dot0"), "theta_ddot0": get("theta_ddot0"), "lam": lam,
            "energy": get("energy"), "force": get("force")}


def _rel_error(vals, ref) -> float:
    """Max relative error, computed at 300 digits (never at the global precision)."""
    ctx = mpmath.MPContext()
    ctx.dps = 300
    worst = 0.0
    for k in QUANTITIES:
        a, b = ctx.mpf(vals[k]), ctx.mpf(ref[k])
        worst = max(worst, float(abs(a - b) / max(abs(b), 1)))
    return worst


def _timed(fn, repeats):
    """(median seconds, last result) of ``repeats`` runs after one warm-up."""
    fn()
    times, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def reference(scene, dps):
    constraint, cs, r0 = SCENES[scene]
    s = solve(constraint, cs, r0, dps=dps, check_digits=False)
    if not s.success:
        raise RuntimeError(f"reference for {scene} did not converge: {s.message}")
    return _values(s)


MP_METHODS = ("taylor-mp", "odefun-mp")


def _one_solve(constraint, cs, r0, method, dps, start):
    """One solve by ``method``; returns the five benchmark values."""
    if method == "taylor-mp":
        return _values(solve(constraint, cs, r0, dps=dps, check_digits=False))
    if method == "odefun-mp":
        return _values(run_odefun(constraint, cs, r0, dps, start))
    if method in ("dop853", "radau", "dop853-compiled"):
        name = {"dop853": "scipy-DOP853", "radau": "Radau", "dop853-compiled": "DOP853"}
        return _values(run_scipy_shooting(constraint, cs, r0, name[method], start))
    if method == "solve_bvp":
        return _values(run_solve_bvp(constraint, cs, r0, start))
    if method == "heyoka":
        return _values(run_heyoka(constraint, cs, r0, start))
    raise ValueError(f"method: unknown {method!r}")


# Runs ``solve`` in another checkout of the package (``--before PATH``): the same solve
# as ``taylor-mp`` before a change, timed the same way (one warm-up, median of repeats).
_BEFORE_DRIVER = r"""
import json, sys, time
import numerics
from numerics import solve
c, cs, r0, dps, repeats = json.loads(sys.argv[1])
solve(c, cs, r0, dps=dps, check_digits=False)
ts = []
for _ in range(repeats):
    t = time.perf_counter()
    s = solve(c, cs, r0, dps=dps, check_digits=False)
    ts.append(time.perf_counter() - t)
lam = s.mu if c == "area" else s.p
vals = dict(theta_dot0=s.theta_dot0, theta_ddot0=s.theta_ddot0, lam=lam, energy=s.energy,
            force=s.force)
version = getattr(numerics, "__version__", "?")
print(json.dumps({"seconds": sorted(ts)[len(ts) // 2], "version": version,
                  "values": {k: str(v) for k, v in vals.items()}}))
"""


def run_before(path, constraint, cs, r0, dps, repeats):
    """(seconds, values, version) of ``solve`` in the checkout at ``path``."""
    env = dict(os.environ, PYTHONPATH=str(path))
    proc = subprocess.run([sys.executable, "-c", _BEFORE_DRIVER,
                           json.dumps([constraint, cs, r0, dps, repeats])],
                          capture_output=True, text=True, env=env, cwd=str(path), check=False)
    if proc.returncode != 0:
        raise RuntimeError(proc.stderr.strip().splitlines()[-1] if proc.stderr else
                           f"exit status {proc.returncode}")
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    return out["seconds"], out["values"], out["version"]


def _measure_before(scene, path, dps, ref, repeats) -> Row:
    constraint, cs, r0 = SCENES[scene]
    try:
        secs, vals, version = run_before(path, constraint, cs, r0, dps, repeats)
    except Exception as exc:  # reported, not fatal
        return Row(scene, "before", dps, math.nan, math.nan, False,
                   f"{type(exc).__name__}: {exc}"[:160])
    return Row(scene, "before", dps, _rel_error(vals, ref), secs, True,
               f"taylor-mp of version {version} at {path}")


def _measure(scene, method, dps, start, ref, repeats) -> Row:
    constraint, cs, r0 = SCENES[scene]
    fn = functools.partial(_one_solve, constraint, cs, r0, method, dps, start)
    try:
        # odefun takes minutes: one timed run, no warm-up repeats
        secs, vals = _timed(fn, 1 if method == "odefun-mp" else repeats)
    except Exception as exc:  # a peer that fails is reported, not fatal
        return Row(scene, method, dps, math.nan, math.nan, False,
                   f"{type(exc).__name__}: {exc}"[:160])
    return Row(scene, method, dps, _rel_error(vals, ref), secs, True)


def run(scenes=None, dps_list=FULL_DPS, methods=None, repeats=3, progress=None,
        odefun_max_dps=30, before=None, before_max_dps=100) -> dict:
    scenes = scenes or DEFAULT_SCENES
    methods = methods or ("taylor-mp", "odefun-mp", "dop853-compiled", "dop853", "radau",
                          "solve_bvp")
    if heyoka_available() and "heyoka" not in methods:
        methods = (*methods, "heyoka")
    rows: list[Row] = []
    notes = []
    say = progress or (lambda m: None)
    for scene in scenes:
        constraint, cs, r0 = SCENES[scene]
        ref_dps = max(dps_list) + 20
        say(f"{scene}: reference at dps {ref_dps}")
        ref = reference(scene, ref_dps)
        start = start_point(constraint, cs, r0)
        for method in methods:
            for dps in (dps_list if method in MP_METHODS else (None,)):
                cap = min(odefun_max_dps, ODEFUN_MAX_DPS_OF_SCENE.get(scene, odefun_max_dps))
                if method == "odefun-mp" and dps > cap:
                    why = ("(42 s at dps 30 on area-0.5, growing fast)" if cap else
                           "(the small neck's speed scene; 112 s at dps 30 on area-1e-3)")
                    rows.append(Row(scene, method, dps, math.nan, math.nan, False,
                                    f"not run above dps {cap} {why}" if cap else
                                    f"not run {why}"))
                    continue
                say(f"{scene}: {method}" + (f" dps {dps}" if dps else ""))
                rows.append(_measure(scene, method, dps, start, ref, repeats))
        if before:
            for dps in dps_list:
                if dps > before_max_dps:
                    continue
                say(f"{scene}: before ({before}) dps {dps}")
                rows.append(_measure_before(scene, before, dps, ref, repeats))
    if not heyoka_available():
        notes.append("heyoka is not installed: its rows are absent (optional peer: "
                     "pip install 'ringvesicle[heyoka]')")
    else:
        notes.append("heyoka runs in double precision only (real128 and arbitrary "
                     "precision not wired in yet)")
    return {"rows": [asdict(r) for r in rows], "notes": notes, "machine": machine(),
            "summary": summary(rows)}


def summary(rows) -> list:
    """Per scene and accuracy level (10^-k), the fastest method reaching it and time ratios."""
    out = []
    by_scene = {}
    for r in rows:
        if r.ok and math.isfinite(r.error):
            by_scene.setdefault(r.scene, []).append(r)
    for scene, rs in by_scene.items():
        for k in (6, 10, 14, 28, 48, 98, 198):
            tol = 10.0 ** -k
            best = {}
            for r in rs:
                if r.error <= tol and (r.method not in best or r.seconds < best[r.method]):
                    best[r.method] = r.seconds
            if not best:
                continue
            fastest = min(best, key=best.get)
            out.append({"scene": scene, "error_at_most": tol, "fastest": fastest,
                        "ratios": {m: round(t / best[fastest], 2) for m, t in best.items()},
                        "cannot_reach": sorted({r.method for r in rs} - set(best))})
    return out


def machine() -> dict:
    return {"python": platform.python_version(), "cpus": os.cpu_count(),
            "platform": platform.platform(), "processor": platform.processor() or "unknown"}


def render_table(report) -> str:
    lines = [f"{'scene':<16} {'method':<16} {'dps':>4} {'error':>10} {'seconds':>9}  note"]
    for r in report["rows"]:
        dps = "-" if r["dps"] is None else str(r["dps"])
        err = f"{r['error']:.2e}" if r["ok"] else (
            "not run" if r["note"].startswith("not run") else "failed")
        sec = "-" if not r["ok"] else f"{r['seconds']:.3f}"
        lines.append(f"{r['scene']:<16} {r['method']:<16} {dps:>4} {err:>10} {sec:>9}  "
                     f"{r['note']}")
    lines.append("")
    for s in report["summary"]:
        ratios = ", ".join(f"{m} x{v}" for m, v in sorted(s["ratios"].items(),
                                                           key=lambda kv: kv[1]))
        miss = ", ".join(s["cannot_reach"]) or "none"
        lines.append(f"{s['scene']}: error <= {s['error_at_most']:.0e}: fastest "
                     f"{s['fastest']} ({ratios}); cannot reach: {miss}")
    lines += [f"note: {n}" for n in report["notes"]]
    m = report["machine"]
    lines.append(f"machine: Python {m['python']}, {m['cpus']} cpus, {m['platform']}")
    return "\n".join(lines)
