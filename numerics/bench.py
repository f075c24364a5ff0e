"""``ringvesicle bench``: error against run time beside the peers, and stability.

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

import json
import math
import statistics
import sys
import time
from dataclasses import asdict, dataclass

QUANTITIES = ("theta_dot0", "theta_ddot0", "lam", "energy", "force")
SCENES = {
    "area-0.5": ("area", 0.0, "0.5"),
    "volume-1.5": ("volume", 0.0, "1.5"),
    "area-1e-3": ("area", 0.0, "1e-3"),
    "area-disc-1e-2": ("area", 0.0, repr(math.sqrt(2) - 1e-2)),
}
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
    import mpmath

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


# -- peers ---------------------------------------------------------------------------

def _start(constraint, cs, r0):
    """The double-precision continuation point every method starts from."""
    from . import continuation as co

    cont = co.follow_to(constraint, cs, float(r0))
    if not cont.success:
        raise RuntimeError(cont.message)
    return cont.point


def _quantities_float(system, x, ev, constraint):
    r0 = system.r0
    cs = system.params.cs
    P0, Q0, lam = x[0], x[1], x[2]
    return {"constraint": constraint, "theta_dot0": (P0 - 1) / r0 + cs,
            "theta_ddot0": Q0 / r0, "mu": lam if constraint == "area" else 0.0,
            "p": lam if constraint == "volume" else 0.0, "energy": ev.totals[8],
            "force": -4 * math.pi * Q0}


def run_scipy_shooting(constraint, cs, r0, method, start):
    from . import shooting as sh

    b = sh.FloatBackend(method=method)
    system = sh.ShootingSystem(b, constraint, float(cs), float(r0), start.layout)
    out = sh.newton(system, start.x, PEER_TOL_DIGITS, max_iter=30)
    if not out.converged:
        raise RuntimeError(f"{method} Newton: {out.status}")
    return _quantities_float(system, out.x, out.evaluation, constraint)


def run_solve_bvp(constraint, cs, r0, start, tol=1e-10):
    """Collocation (scipy.solve_bvp) on [0, l_p - s0]; pole series at the right end."""
    import numpy as np
    from scipy.integrate import solve_bvp

    from . import _generated_shape as gen
    from . import problem as pb
    from . import shooting as sh

    fb = sh.FloatBackend()
    r0f, csf = float(r0), float(cs)
    x0 = start.x
    s0 = 1e-2  # pole offset: the series is accurate to ~1e-2^13 there
    q = fb.q
    par_of = pb.Params(constraint, csf)
    # initial mesh and guess from the continuation point's shooting profile
    system = sh.ShootingSystem(fb, constraint, csf, r0f, start.layout)
    L0 = x0[4] - s0
    tau = np.linspace(0, 1, 200)
    ends, segs = {}, {}
    for key in system.segment_keys():
        ends[key], segs[key] = system.run_segment(key, x0, dense=True)
    bounds = [0.0, *start.layout.nodes]
    keys = system.segment_keys()

    def state_at(ell):
        for j, key in enumerate(keys[:-1]):
            if bounds[j] <= ell <= bounds[j + 1]:
                return np.array(segs[key](ell))
        return np.array(segs["pole"](min(ell, x0[4] - start.layout.s0)))

    # running integrals from the equator: segment offsets; on the pole segment
    # the dense integrals are relative to its start at l_p - s0
    offsets, acc = [], np.zeros(9)
    for key in keys[:-1]:
        offsets.append(acc.copy())
        acc = acc + np.array(ends[key])
    at_node_K = acc
    pole_at_K = np.array(ends["pole"])
    cols = []
    for t in tau:
        ell = t * L0
        y = state_at(ell)
        out = y.copy()
        if ell <= bounds[-1]:
            j = max(i for i in range(len(bounds) - 1) if bounds[i] <= ell)
            out[[1, 5, 6, 7, 8]] = y[[1, 5, 6, 7, 8]] + offsets[j][[1, 5, 6, 7, 8]]
        else:
            out[[1, 5, 6, 7, 8]] = at_node_K[[1, 5, 6, 7, 8]] + y[[1, 5, 6, 7, 8]] - \
                pole_at_K[[1, 5, 6, 7, 8]]
        cols.append(out)
    Y = np.array(cols).T

    def fun(t, y, p):
        lam, c_p, L = p
        mu, pp, c = par_of(lam, 0.0)
        dy = np.array(gen.rhs(*y, mu, pp, c, np.sin, np.cos, q), dtype=float)
        return dy * L

    def bc(ya, yb, p):
        lam, c_p, L = p
        par = par_of(lam, 0.0)
        coefs = pb.pole_coefficients(c_p, par, q)
        ys = pb.pole_state(coefs, s0, math.pi)
        # totals: integrals from the equator to l_p - s0 plus the pole cap (relative)
        tot = yb[pb.I_A if constraint == "area" else pb.I_V] - ys[
            pb.I_A if constraint == "area" else pb.I_V]
        return np.array([ya[0] - r0f, ya[1], ya[2] - math.pi / 2, ya[5], ya[6], ya[7], ya[8],
                         yb[0] - ys[0], yb[2] - ys[2], yb[3] - ys[3], yb[4] - ys[4],
                         tot - 1.0])

    sol = solve_bvp(fun, bc, tau, Y, p=np.array([x0[2], x0[3], L0]), tol=tol,
                    max_nodes=200000)
    if not sol.success:
        raise RuntimeError(f"solve_bvp: {sol.message}")
    y0 = sol.sol(0.0)
    lam, c_p, L = sol.p
    coefs = pb.pole_coefficients(c_p, par_of(lam, 0.0), q)
    ys = pb.pole_state(coefs, s0, math.pi)
    energy = sol.sol(1.0)[8] - ys[8]
    Q0 = y0[4]
    P0 = y0[3]
    return {"constraint": constraint, "theta_dot0": (P0 - 1) / r0f + csf,
            "theta_ddot0": Q0 / r0f, "mu": lam if constraint == "area" else 0.0,
            "p": lam if constraint == "volume" else 0.0, "energy": energy,
            "force": -4 * math.pi * Q0}


class OdefunIntegrator:
    """mpmath.odefun behind the TaylorIntegrator interface (the plain-mpmath baseline)."""

    def __init__(self, ctx):
        self.ctx = ctx

    def integrate(self, y0, t0, t1, params, dense=False):
        from . import _generated_shape as gen

        ctx = self.ctx
        q = lambda n, d: ctx.mpf(n) / d  # noqa: E731
        t0, t1 = ctx.mpf(t0), ctx.mpf(t1)
        sgn = 1 if t1 >= t0 else -1

        def f(s, y):  # s runs forward from 0 to |t1 - t0|
            dy = gen.rhs(*y, *params, ctx.sin, ctx.cos, q)
            return [sgn * v for v in dy]

        sol = ctx.odefun(f, 0, list(y0))
        y = sol(abs(t1 - t0))
        return list(y), None, 0


def run_odefun(constraint, cs, r0, dps, start):
    from . import problem as pb
    from . import shooting as sh
    from .solver import _context, _exact, guard_digits

    wp = dps + guard_digits(constraint, float(r0))
    ctx = _context(wp)
    backend = sh.MPBackend(ctx, OdefunIntegrator(ctx))
    csm, r0m = _exact(ctx, cs), _exact(ctx, r0)
    par = pb.Params(constraint, csm)(ctx.mpf(start.x[2]), ctx.zero)
    coefs = pb.pole_coefficients(ctx.mpf(start.x[3]), par, backend.q)
    s0 = pb.pole_offset(coefs, wp + 2, float(start.x[4]))
    layout = sh.Layout(tuple(start.layout.nodes), s0)
    system = sh.ShootingSystem(backend, constraint, csm, r0m, layout)
    fsys = sh.ShootingSystem(sh.FloatBackend(), constraint, float(cs), float(r0), start.layout)
    J0 = fsys.jacobian(start.x, fsys.evaluate(start.x))
    out = sh.newton(system, start.x, dps + 2, J0, max_iter=40)
    if not out.converged:
        raise RuntimeError(f"odefun Newton: {out.status}")
    x, ev = out.x, out.evaluation
    P0, Q0, lam = x[0], x[1], x[2]
    vals = {"theta_dot0": (P0 - 1) / r0m + csm, "theta_ddot0": Q0 / r0m,
            "mu": lam if constraint == "area" else ctx.zero,
            "p": lam if constraint == "volume" else ctx.zero, "energy": ev.totals[pb.I_E],
            "force": -4 * ctx.pi * Q0}
    out_ctx = _context(dps)  # rounded to the digits asked, as solve() rounds
    return {"constraint": constraint, **{k: out_ctx.mpf(v) for k, v in vals.items()}}


class HeyokaBackend:
    """Double-precision shooting with heyoka's Taylor integrator (optional peer).

    The ODE is built by calling the generated right-hand side on heyoka
    expressions (sin/cos/arithmetic), with mu, p, c_s as runtime parameters,
    so it is the same system the other methods integrate.  Compiled once.
    """

    def __init__(self):
        import heyoka as hy

        from . import _generated_shape as gen
        from .shooting import FloatBackend

        self._fb = FloatBackend()
        for name in ("num", "sin", "cos", "pi", "half_pi", "zero", "digits", "q", "solve",
                     "fd_step", "norm", "cond", "residual_scale"):
            setattr(self, name, getattr(self._fb, name))
        xs = hy.make_vars(*gen.STATE_NAMES)
        pars = [hy.par[0], hy.par[1], hy.par[2]]
        rhs = gen.rhs(*xs, *pars, hy.sin, hy.cos, lambda n, d: hy.expression(n / d))
        self._ta = hy.taylor_adaptive(list(zip(xs, rhs)), [0.0] * len(xs), pars=[0.0] * 3)

    def integrate(self, y0, t0, t1, params, dense=False):
        import numpy as np

        ta = self._ta
        ta.state[:] = [float(v) for v in y0]
        ta.time = float(t0)
        ta.pars[:] = [float(v) for v in params]
        out = ta.propagate_until(float(t1), max_steps=20000)
        if not np.all(np.isfinite(ta.state)) or "success" not in str(out[0]).lower() and \
                "time_limit" not in str(out[0]).lower():
            raise ArithmeticError(f"heyoka integration failed: {out[0]}")
        return list(ta.state), None


def run_heyoka(constraint, cs, r0, start):
    from . import shooting as sh

    b = HeyokaBackend()
    system = sh.ShootingSystem(b, constraint, float(cs), float(r0), start.layout)
    out = sh.newton(system, start.x, PEER_TOL_DIGITS, max_iter=30)
    if not out.converged:
        raise RuntimeError(f"heyoka Newton: {out.status}")
    return _quantities_float(system, out.x, out.evaluation, constraint)


def heyoka_available() -> bool:
    try:
        import heyoka  # noqa: F401
    except ImportError:
        return False
    return True


# -- the report -----------------------------------------------------------------------

def reference(scene, dps):
    from .solver import solve

    constraint, cs, r0 = SCENES[scene]
    s = solve(constraint, cs, r0, dps=dps, check_digits=False)
    if not s.success:
        raise RuntimeError(f"reference for {scene} did not converge: {s.message}")
    return _values(s)


MP_METHODS = ("taylor-mp", "odefun-mp")
# Newton tolerance of the double-precision peers: below the continuation start's own
# accuracy (~1e-12), so each peer converges with its own integrator.
PEER_TOL_DIGITS = 13.5


def _one_solve(constraint, cs, r0, method, dps, start):
    """One solve by ``method``; returns the five benchmark values."""
    from .solver import solve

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
    import os
    import subprocess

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
    import functools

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
    scenes = scenes or tuple(SCENES)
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
        start = _start(constraint, cs, r0)
        for method in methods:
            for dps in (dps_list if method in MP_METHODS else (None,)):
                if method == "odefun-mp" and dps > odefun_max_dps:
                    rows.append(Row(scene, method, dps, math.nan, math.nan, False,
                                    f"not run above dps {odefun_max_dps} "
                                    "(42 s at dps 30 on area-0.5, growing fast)"))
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
    import os
    import platform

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


def plot(report, path) -> bool:
    """Error against time, log-log, one curve per method and scene (needs matplotlib)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    fig, ax = plt.subplots(figsize=(7, 4.8))
    series = {}
    for r in report["rows"]:
        if r["ok"] and r["error"] > 0:
            series.setdefault((r["scene"], r["method"]), []).append((r["seconds"], r["error"]))
    methods = sorted({m for _, m in series})
    scenes = sorted({sc for sc, _ in series})
    colors = {m: f"C{i}" for i, m in enumerate(methods)}  # colour: method
    markers = dict(zip(scenes, "osD^v<>"))  # marker: scene
    for (scene, method), pts in sorted(series.items()):
        pts.sort()
        ax.loglog([p[0] for p in pts], [p[1] for p in pts], "-", marker=markers[scene],
                  color=colors[method], alpha=0.85)
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=colors[m], label=m) for m in methods] + \
        [Line2D([], [], color="k", marker=markers[sc], ls="", label=sc) for sc in scenes]
    ax.legend(handles=handles, fontsize=7, ncol=2)
    ax.set_xlabel("wall time per solve [s]")
    ax.set_ylabel("max relative error")
    ax.set_title("error against run time (colour: method; marker: scene)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return True


def main(ns) -> int:
    opts = dict(QUICK) if ns.quick else {"scenes": None, "dps": FULL_DPS, "repeats": 3,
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
    report = run(opts["scenes"], opts["dps"], opts["methods"], opts["repeats"],
                 progress=lambda m: print(m, file=sys.stderr, flush=True),
                 odefun_max_dps=opts["odefun_max_dps"], before=ns.before)
    if ns.stability:
        report["stability"] = stability(quick=ns.quick,
                                        progress=lambda m: print(m, file=sys.stderr, flush=True))
    report["growth"] = growth_exponents(report["rows"], report.get("stability", []))
    if ns.plot:
        if not plot(report, ns.plot):
            print("matplotlib is not installed (pip install 'ringvesicle[plot]'): no plot",
                  file=sys.stderr)
    if ns.json:
        print(json.dumps(report, indent=1, default=str))
    else:
        print(render_table(report))
        if "stability" in report:
            print()
            print(render_stability(report["stability"], report["growth"]))
    return 0


# -- stability on stiff and extreme cases ------------------------------------------------

def stability_cases(quick=False):
    """(label, constraint, cs, r0, x for the growth fit, kind) of the stiff and extreme cases."""
    cases = []
    neck = ("1e-2", "1e-4") if quick else ("1e-2", "1e-3", "1e-4", "1e-5", "1e-6")
    for constraint in ("area", "volume"):
        for r0 in neck:
            cases.append((f"neck {constraint} r0={r0}", constraint, 0.0, r0, "neck"))
    # disc: rho_D ~ (sqrt2 - r0) / (2 (sqrt2 - 1)); sqrt2 - r0 = 2 (sqrt2 - 1) rho_D
    rhos = (0.1, 0.03) if quick else (0.1, 0.03, 0.01, 0.003)
    for rho in rhos:
        r0 = repr(math.sqrt(2) - 2 * (math.sqrt(2) - 1) * rho)
        cases.append((f"disc rho_D~{rho:g}", "area", 0.0, r0, "disc"))
    if not quick:
        # the extremes of issue 13: rho_D = 1e-3 and 1e-4 (r0 = sqrt2 - 8.28e-5)
        for rho in (0.001, 0.0001):
            r0 = repr(math.sqrt(2) - 2 * (math.sqrt(2) - 1) * rho)
            cases.append((f"disc rho_D~{rho:g}", "area", 0.0, r0, "disc"))
        cases.append(("self-contact volume r0=1.66", "volume", 0.0, "1.66", "other"))
        # the sphere's curve turns twice at c_s = 3 and its neck closes at 0.928 before
        # reaching 0.4: the folded case is on the curve from r0 -> 0
        cases.append(("folds area c_s=3 r0=0.4 (curve from r0->0)", "area", 3.0, "0.4",
                      "folds"))
    return cases


def stability(quick=False, dps_ladder=(15, 30, 60), progress=None) -> list:
    """Smallest dps of the ladder at which each case converges, with its diagnostics."""
    import numpy as np

    from . import shooting as sh
    from .solver import solve

    say = progress or (lambda m: None)
    out = []
    for label, constraint, cs, r0, kind in stability_cases(quick):
        say(f"stability: {label}")
        rec = {"case": label, "constraint": constraint, "cs": cs, "r0": r0, "kind": kind,
               "dps": None, "seconds": None, "nodes": None, "residuals": None,
               "cond": None, "correct_digits": None, "statement": ""}
        tried = []
        for dps in dps_ladder:
            t = time.perf_counter()
            branch = "max_constriction" if kind == "folds" else "sphere"
            s = solve(constraint, cs, r0, dps=dps, throw=False, branch=branch)
            secs = time.perf_counter() - t
            tried.append(f"dps {dps}: {s.status}")
            if s.success:
                rec.update(dps=dps, seconds=secs, nodes=s.n_nodes, residuals=s.residuals,
                           correct_digits=s.correct_digits, theta_dot0=float(s.theta_dot0))
                # conditioning: 2-norm condition number of the double-precision
                # shooting Jacobian at the solution (the growth multiple shooting tames)
                from . import continuation as co
                from . import linear

                cont = (co.follow_max_constriction(constraint, cs, float(r0))
                        if branch == "max_constriction" else
                        co.follow_to(constraint, cs, float(r0)))
                fs = sh.ShootingSystem(sh.FloatBackend(), constraint, cs, float(r0),
                                       cont.point.layout)
                J = fs.jacobian(cont.point.x, fs.evaluate(cont.point.x))
                # the 2-norm condition needs an SVD: skipped above 2000 unknowns
                if J.shape[0] <= 2000:
                    rec["cond"] = float(np.linalg.cond(linear.dense(J)))
                rec["statement"] = (f"converges at dps {dps} with {s.n_nodes} nodes, "
                                    f"{s.correct_digits:.0f} digits checked")
                break
        else:
            rec["statement"] = "fails on the whole ladder: " + "; ".join(tried)
        out.append(rec)
    return out


def growth_exponents(rows, stab) -> dict:
    """Fitted exponents: time ~ dps^a (per scene), ~ log(1/r0)^b, ~ (1/rho_D)^c."""
    from .limit_checks import fitted_slope

    fits = {}

    def fit(xs, ys):
        slope = fitted_slope(xs, ys)
        return None if math.isnan(slope) else round(slope, 2)

    for scene in {r["scene"] for r in rows}:
        pts = [(r["dps"], r["seconds"]) for r in rows
               if r["scene"] == scene and r["method"] == "taylor-mp" and r["ok"]]
        if len(pts) >= 2:
            fits[f"time ~ dps^a, {scene}"] = fit(*zip(*pts))
    for constraint in ("area", "volume"):
        pts = [(math.log(1 / float(s["r0"])), s["seconds"]) for s in stab
               if s["kind"] == "neck" and s["constraint"] == constraint and s["seconds"]
               and s["dps"] == 15]
        if len(pts) >= 2:
            fits[f"time ~ log(1/r0)^b, {constraint}, dps 15"] = fit(*zip(*pts))
    pts = [(s["theta_dot0"], s["seconds"]) for s in stab
           if s["kind"] == "disc" and s["seconds"] and s["dps"] == 15]
    if len(pts) >= 2:
        fits["time ~ (1/rho_D)^c, dps 15"] = fit(*zip(*pts))
    return fits


def render_stability(stab, fits) -> str:
    lines = [f"{'case':<30} {'dps':>4} {'nodes':>5} {'cond':>9} {'seconds':>8}  statement"]
    for s in stab:
        cond = f"{s['cond']:.1e}" if s["cond"] else "-"
        secs = f"{s['seconds']:.1f}" if s["seconds"] else "-"
        lines.append(f"{s['case']:<30} {s['dps'] or '-':>4} {s['nodes'] or '-':>5} {cond:>9} "
                     f"{secs:>8}  {s['statement']}")
    lines += [f"{k}: exponent {v}" for k, v in fits.items()]
    return "\n".join(lines)
