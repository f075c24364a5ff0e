"""Limit shapes with a closed neck: a ring-held central part and two free quasispheres.

Where a traced branch ends because its neck closes (``branches``: ``neck_closes``,
docs/branches.md), the vesicle has become a central part, held at its equator by the
ring, joined through vanishing necks to two free spheres, one above and one below.
Such a limit shape is computed here as

* the central part: the usual mirror-symmetric shooting problem (``shooting``), from the
  ring to a regular pole on the axis (the neck point), with the same multiplier mu (fixed
  area) or p (fixed volume) as the spheres;
* the spheres: free spheres of radius R sharing that multiplier (``asymptotics.limits.
  free_quasisphere_radii``, generated into ``asymptotics._generated_asymptotic``);
* the constraint on the whole: a_central + a_pair = 1 (or v), with the pair's integrals
  from ``quasisphere_pair``.

That is as many equations as unknowns, so limit shapes form a one-parameter family in r0
at fixed c_s.  The family starts at the closure point of the smooth branch (from its last
traced point) and is followed in r0 (``continuation.Tracker``) until

* ``kissing``: k_central(pole) + k_sphere - 2 c_s changes sign.  Smooth shapes end on the
  family only where this vanishes (the kissing condition of Juelicher and Lipowsky for a
  free neck; it is measured here, not imposed: at the start it is ~1e-5), so a second zero
  is where another smooth branch ends (fixed area, c_s = 3: from 0.9280 down to 0.7809);
* ``self_contact``: fixed volume, the central pole reaches the equatorial plane (the two
  necks touch: the paper's r^v_04);
* ``stalled`` / ``range``: the continuation stops, with its message.

Force and energy: the spheres are free (the scaling relation's pair terms vanish by the
sphere relation), so f0 is the central part's and both force expressions are checked on
it; h_B adds the pair's energy (the vanishing necks carry none).  Double precision.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from asymptotics import _generated_asymptotic as gen
from asymptotics.predict import numpy_functions

from .. import backends as bk
from .. import continuation as co
from .. import newton as nt
from .. import problem as pb
from .. import shooting as sh
from .. import solver as sv
from . import points as br
from . import refine as rf
from . import stops as st


def _fn():
    return numpy_functions()


def sphere_radius(constraint, cs, lam, root=0, fn=None):
    """Radius of a free sphere with the vesicle's multiplier lam (mu or p); ``fn``: the
    generated functions' namespace (default numpy, double precision; ``CtxFunctions``
    for a working-precision context)."""
    fn = fn or _fn()
    if constraint == "area":
        (R,) = gen.free_quasisphere_area(lam, cs, fn)
    else:
        if cs * (cs**3 - 8 * lam) < 0:
            raise ArithmeticError(f"no free sphere: c_s (c_s^3 - 8 p) < 0 at "
                                  f"p = {float(lam):.6g}")
        R = gen.free_quasisphere_volume(lam, cs, fn)[root]
    Rf = float(R)
    if not (math.isfinite(Rf) and Rf > 0):
        raise ArithmeticError(f"no free sphere of positive radius (R = {Rf:.6g})")
    return R if isinstance(fn, CtxFunctions) else Rf


def pair(cs, R, fn=None) -> dict:
    """a, v, m, h_B and the half-vesicle length of the pair of free spheres."""
    vals = gen.quasisphere_pair(R, cs, fn or _fn())
    return dict(zip(gen.PAIR_NAMES, vals if isinstance(fn, CtxFunctions) else
                    (float(v) for v in vals)))


class CtxFunctions:
    """The generated closed forms' namespace on one mpmath context (the working
    precision of a shooting system; only what the free-sphere forms use)."""

    def __init__(self, ctx):
        self.ctx, self.pi, self.sqrt = ctx, ctx.pi, ctx.sqrt

    def q(self, n, d):
        return self.ctx.mpf(n) / d


class LimitSystem(sh.ShootingSystem):
    """The central part's shooting system with the constraint on the whole limit shape
    (any backend: the pair's closed forms at the backend's precision)."""

    def __init__(self, backend, constraint, cs, r0, layout, root=0):
        super().__init__(backend, constraint, cs, r0, layout)
        self.cs_float, self.root = float(cs), root
        ctx = getattr(backend, "ctx", None)
        self.fn = CtxFunctions(ctx) if ctx is not None else None

    def with_backend(self, backend):
        num = backend.num
        return LimitSystem(backend, self.constraint, num(self.params.cs), num(self.r0),
                           self.layout, self.root)

    def assemble(self, x, ends):
        res, totals = super().assemble(x, ends)
        res[-1] = res[-1] + self._pair_constraint(x[pb.X_LAM])
        return res, totals

    def pair_of(self, lam) -> dict:
        cs = self.params.cs if self.fn is not None else self.cs_float
        lam = lam if self.fn is not None else float(lam)
        return pair(cs, sphere_radius(self.constraint, cs, lam, self.root, self.fn), self.fn)

    def _pair_constraint(self, lam):
        return self.pair_of(lam)["area" if self.constraint == "area" else "volume"]

    def adjust_linearisation(self, x, add, index):
        # the pair's share of the constraint depends on the multiplier only, in closed
        # form: its derivative by a central difference (no integration involved), in
        # double; at the working precision d digits, at 2 d + 5 digits with the step
        # 10^-(d + 2) (truncation ~10^-(2 d), rounding ~10^-(d + 3))
        if self.fn is None:
            lam = float(x[pb.X_LAM])
            h = 1e-6 * max(1.0, abs(lam))
            add(self.n - 1, 2, (self._pair_constraint(lam + h)
                                - self._pair_constraint(lam - h)) / (2 * h))
            return
        ctx = self.b.ctx
        d = ctx.dps
        with ctx.workdps(2 * d + 5):
            lam = +x[pb.X_LAM]
            h = ctx.mpf(10) ** -(d + 2) * max(1, abs(lam))
            slope = (self._pair_constraint(lam + h) - self._pair_constraint(lam - h)) / (2 * h)
        add(self.n - 1, 2, +slope)


class LimitTracker(co.Tracker):
    def __init__(self, *args, root=0, **kw):
        super().__init__(*args, **kw)
        self.root = root

    def system(self, eta, layout=None):
        r0, cs = self.chart.params(eta)
        return LimitSystem(self.b, self.constraint, cs, r0, layout or self.layout, self.root)


def quantities(constraint, cs, r0, x, layout, root=0) -> dict:
    """Every quantity of a limit shape (the totals include the pair of spheres)."""
    q = br.point_quantities(constraint, cs, r0, x, layout, with_neck=False)
    lam = x[pb.X_LAM]
    R = sphere_radius(constraint, cs, lam, root)
    pr = pair(cs, R)
    k_central = 2 * x[pb.X_CP]  # mean curvature at the central pole (kappa = 2 c_p - c_s)
    out = dict(q)
    out.update({
        "area": q["area"] + pr["area"], "volume": q["volume"] + pr["volume"],
        "total_mean_curvature": q["total_mean_curvature"] + pr["total_mean_curvature"],
        "energy": q["energy"] + pr["energy"], "ell_p": x[pb.X_ELL] + pr["ell_p"],
        "central_area": q["area"], "central_volume": q["volume"], "central_energy": q["energy"],
        "sphere_radius": R, "k_central": k_central, "k_sphere": 2 / R,
        "kissing": k_central + 2 / R - 2 * cs,
        "z_neck": q["z_pole"], "z_pole": q["z_pole"] + 2 * R,
        "neck_radius": 0.0, "z_contact": q["z_pole"],
    })
    return out


def _sphere_root(constraint, cs, lam, R_seen):
    if constraint == "area":
        return 0
    radii = []
    for k in (0, 1):
        try:
            radii.append(abs(sphere_radius(constraint, cs, lam, k) - R_seen))
        except ArithmeticError:
            radii.append(math.inf)
    return int(np.argmin(radii))


def start_at_closure(constraint, cs, point: dict):
    """(x, layout, root) of the limit shape at the closure point of a smooth branch, from
    its last traced point (``figure_data``-style dict with r0, x, nodes, s0)."""
    r0 = point["r0"]
    layout = sh.Layout(tuple(point["nodes"]), point["s0"])
    system = sh.ShootingSystem(bk.FloatBackend(), constraint, cs, r0, layout)
    # one dense integration serves the neck search and the states read off below
    runs = {k: system.run_segment(k, point["x"], dense=True) for k in system.segment_keys()}
    radius, ell_n, _z = br.profile_features(system, point["x"], runs=runs)
    if not (radius < 1e-3 and math.isfinite(ell_n)):
        raise ArithmeticError(f"no closing neck at the start (neck radius {radius:.3g})")
    bounds = [0.0, *layout.nodes]
    keys = system.segment_keys()

    def state(ell):
        for j, key in enumerate(keys[:-1]):
            if bounds[j] <= ell <= bounds[j + 1]:
                return runs[key][1](ell)
        return runs["pole"][1](ell)

    # curvature of the central part just below the neck (a few hundred neck radii away)
    below = state(ell_n - max(1e-3, 1e3 * radius))
    k_central = below[pb.I_P] / below[pb.I_R] + cs
    above = state(ell_n + max(1e-3, 1e3 * radius))
    R_seen = 2 / (above[pb.I_P] / above[pb.I_R] + cs)
    x = [point["x"][0], point["x"][1], point["x"][2], k_central / 2, ell_n]
    keep = [v for v in layout.nodes if v < 0.85 * ell_n]
    nodes = tuple(keep[:-1]) + (keep[-1],) if keep else (0.6 * ell_n,)
    for v in nodes[:-1]:
        s = state(v)
        x.extend(s[i] for i in pb.DYNAMIC)
    root = _sphere_root(constraint, cs, point["x"][2], R_seen)
    lay = sh.Layout(nodes, min(layout.s0, 0.05 * ell_n))
    ls = LimitSystem(bk.FloatBackend(), constraint, cs, r0, lay, root)
    out = nt.newton(ls, x, tol_digits=11)
    if not out.converged:
        raise ArithmeticError(f"the limit shape at r0 = {r0:.7g} did not converge "
                              f"({out.status})")
    xn, lay = co.relayout(ls, [float(v) for v in out.x], co.BASE_FRACTIONS)
    out = nt.newton(LimitSystem(bk.FloatBackend(), constraint, cs, r0, lay, root), xn,
                    tol_digits=11)
    if not out.converged:
        raise ArithmeticError(f"the limit shape at r0 = {r0:.7g} did not converge after "
                              f"moving its nodes ({out.status})")
    return [float(v) for v in out.x], lay, root


@dataclass
class Family:
    constraint: str
    cs: float
    start: str  # the run whose closing neck it starts from
    root: int
    points: list = field(default_factory=list)  # BranchPoint
    end: dict = field(default_factory=dict)


def trace_family(constraint, cs, start_run: str, point: dict, direction: int, *,
                 ds_max=br.TRACE_DS_MAX, max_steps=600) -> Family:
    """Follow the limit-shape family from a closure point in the direction of r0 the
    smooth run was going (``direction``: +1 increasing r0)."""
    x, layout, root = start_at_closure(constraint, cs, point)
    r_start = point["r0"]
    fam = Family(constraint, cs, start_run, root)
    chart = co.Chart("r0", cs=cs, side=-1)
    tr = LimitTracker(constraint, chart, x, layout, chart.eta(r_start), float(direction),
                      steps=co.StepOptions(ds_max=ds_max), root=root)
    first = br.BranchPoint(r_start, list(x), layout,
                           quantities(constraint, cs, r_start, x, layout, root))
    stops = [st.Kissing()]
    if constraint == "volume":
        stops.append(st.NecksTouch())
    stops.append(st.LeavesRange(br.DEFAULT_R_MIN, pb.SQRT2 if constraint == "area" else
                                pb.MAX_R0_VOLUME, "r0 left the range"))
    fam.points, fam.end = st.follow_points(
        tr, first, lambda r0, xs, lay: quantities(constraint, cs, r0, xs, lay, root), stops,
        max_steps=max_steps, errors=(ArithmeticError,),
        error_message="no free sphere or integration failed: ",
        stalled=lambda pts, ending: {"kind": br.Kind.STALLED, "r0": pts[-1].r0,
                                     "message": ending.message})
    return fam


def families(trace: dict, ds_max=br.TRACE_DS_MAX) -> list:
    """Every limit-shape family that starts where a run of ``trace`` (``branches.
    traced_json``) ends with a closing neck; a family already reached from another
    closure (its ``kissing`` end) is not traced twice."""
    constraint, cs = trace["constraint"], pb.exact_real("cs", trace["cs"])  # every digit
    out = []
    for b in trace["branches"]:
        if b["end"]["kind"] != br.Kind.NECK_CLOSES or len(b.get("points", [])) < 2:
            continue
        pts = b["points"]
        if any(f.end.get("kind") == br.Kind.KISSING and abs(f.end["r0"] - pts[-1]["r0"]) < 1e-3
               for f in out):
            continue
        direction = 1 if pts[-1]["r0"] > pts[-2]["r0"] else -1
        label = br.run_label(b["start"], b["direction"])
        out.append(trace_family(constraint, cs, label, pts[-1], direction, ds_max=ds_max))
    return out


# -- events on a family, refined in double precision -------------------------------------

DOUBLE_DIGITS = 8.0


def family_solution(fam: Family, r0):
    """(x, layout) of the family's limit shape at r0 (double precision)."""
    def system_of(r, layout):
        return LimitSystem(bk.FloatBackend(), fam.constraint, fam.cs, r, layout, fam.root)

    return br.solve_between(system_of, fam.points, r0)


def family_at(fam: Family, r0):
    """Quantities of the family's limit shape at r0."""
    x, lay = family_solution(fam, r0)
    return quantities(fam.constraint, fam.cs, r0, x, lay, fam.root)


def smooth_at(constraint, cs, pts, r0):
    """Quantities of the smooth shape at r0 on a monotone piece of traced points."""
    def system_of(r, layout):
        return sh.ShootingSystem(bk.FloatBackend(), constraint, cs, r, layout)

    x, lay = br.solve_between(system_of, pts, r0)
    return br.point_quantities(constraint, cs, r0, x, lay, with_neck=False)


def _secant_root(g, a, b, ga, gb, tol=1e-12, max_iter=40):
    """Illinois regula falsi on [a, b] with g(a) g(b) < 0 (``refine.illinois``);
    (root, |last step|)."""
    root, _g, other, _it = rf.illinois(
        g, a, b, ga, gb, lambda a_, b_, gc: abs(b_ - a_) < tol * max(1.0, abs(b_)) or gc == 0,
        max_iter)
    return root, abs(root - other)


def _refined(kind, g, pts_r, vals, **extra):
    """Events where ``vals`` (g at the path points pts_r) changes sign, refined."""
    out = []
    for i in range(len(vals) - 1):
        if vals[i] * vals[i + 1] < 0:
            try:
                r, step = _secant_root(g, pts_r[i], pts_r[i + 1], vals[i], vals[i + 1])
                # the secant's last step, capped at 8: the shapes are double-precision
                # solves (rtol 1e-12, finite-difference Jacobians)
                digits = round(min(DOUBLE_DIGITS, -math.log10(max(step, 1e-16))), 1)
                out.append({"kind": kind, "r0": float(r), "digits": digits, "refined": True,
                            **extra})
            except ArithmeticError as exc:
                out.append({"kind": kind, "r0": 0.5 * (pts_r[i] + pts_r[i + 1]),
                            "refined": False, "why": str(exc), **extra})
    return out


def family_events(fam: Family, trace: dict) -> list:
    """The family's kissing points (its ends on smooth branches), the necks' self-contact
    (fixed volume) and its energy crossings with the original sequence (the run from the
    sphere towards smaller r0, before its first fold), each refined in double precision (digits: the
    secant's last step, capped at ``DOUBLE_DIGITS``)."""
    rs = [p.r0 for p in fam.points]
    # a kissing zero next to the start is the closure point itself, refined (the traced
    # run only creeps up to it); another one is where a second smooth branch ends
    events = _refined(br.Kind.KISSING, lambda r: family_at(fam, r)["kissing"], rs,
                      [p.q["kissing"] for p in fam.points])
    for e in events:
        e["at"] = "start" if abs(e["r0"] - rs[0]) < abs(e["r0"] - rs[-1]) else "end"
    if fam.constraint == "volume":
        events += _refined(br.Kind.SELF_CONTACT, lambda r: family_at(fam, r)["z_neck"], rs,
                           [p.q["z_neck"] for p in fam.points], where="necks")
    down = br.runs_of(trace).get("sphere -", [])
    piece = [down[0]] if down else []
    for p in down[1:]:  # the original sequence: from the sphere to its first fold
        if p["r0"] > piece[-1]["r0"]:
            break
        piece.append(p)
    return events + _crossing_events(fam, piece,
                                     "the original sequence (sphere -, piece 0)",
                                     run="sphere -", piece=0)


def _crossing_events(fam: Family, seq_points: list, against: str, **where) -> list:
    """Energy crossings of the family with one monotone piece of smooth shapes (secant in
    r0 on h_B(limit) - h_B(smooth), each value two double-precision solves)."""
    if len(seq_points) <= 2:
        return []
    lo, hi = sorted((seq_points[0]["r0"], seq_points[-1]["r0"]))
    inside = [p for p in fam.points if lo < p.r0 < hi]
    if len(inside) < 2:
        return []
    seq = sorted(seq_points, key=lambda p: p["r0"])

    def gap(r):
        return family_at(fam, r)["energy"] - smooth_at(fam.constraint, fam.cs, seq,
                                                       r)["energy"]
    vals = [p.q["energy"] - smooth_at(fam.constraint, fam.cs, seq, p.r0)["energy"]
            for p in inside]
    return _refined(br.Kind.CROSSING, gap, [p.r0 for p in inside], vals, against=against, **where)


def all_crossings(fam: Family, trace: dict) -> list:
    """Energy crossings of the family with every monotone piece of every traced run of
    ``trace`` (``against`` names the run and its piece, counted from the run's start)."""
    out = []
    for label, pts in br.runs_of(trace).items():
        for k, piece in enumerate(br.monotone_pieces(pts)):
            name = f"{label}, piece {k}" + (" (the original sequence)"
                                             if (label, k) == ("sphere -", 0) else "")
            out += _crossing_events(fam, piece, name, run=label, piece=k)
    return out


def family_json(fam: Family, events: list) -> dict:
    """A family, its ends and events, JSON-ready (double precision; ``digits`` per event)."""
    rs = [p.r0 for p in fam.points]
    return {"start": fam.start, "sphere_root": fam.root, "n_points": len(fam.points),
            "r0_range": [min(rs), max(rs)], "end": fam.end, "precision": "double",
            "events": events,
            # the curve itself, for a branch diagram (double precision, as traced)
            "curve": {"r0": [float(r) for r in rs],
                      "energy": [float(p.q["energy"]) for p in fam.points],
                      "force": [float(p.q["force"]) for p in fam.points]}}


# -- events on a family at the working precision ----------------------------------------

class _WorkingPrecision:
    """Limit shapes of a family at fixed r0, solved at dps + guard digits on one node
    layout (Newton from the last solution, chord Jacobian from double precision)."""

    def __init__(self, fam: Family, r0: float, dps: int):
        x, lay = family_solution(fam, r0)
        self.fam, self.dps = fam, dps
        self.wp = dps + sv.guard_digits(fam.constraint, r0)
        ctx, base = sv.mp_system(fam.constraint, fam.cs, r0, x, lay.nodes, self.wp)
        self.ctx = ctx
        self.system = LimitSystem(base.b, fam.constraint, base.params.cs, base.r0,
                                  base.layout, fam.root)
        double = LimitSystem(bk.FloatBackend(), fam.constraint, fam.cs, r0, lay, fam.root)
        self.J = double.jacobian(x, double.evaluate(x))
        self.x = x

    def at(self, r0) -> dict:
        """Quantities of the limit shape at r0 (mpf): the central part's (``solver``) with
        the pair's area, volume and energy added, the kissing function and z_neck."""
        ctx, system = self.ctx, self.system
        system.r0 = ctx.mpf(r0)
        out = nt.newton(system, self.x, self.dps + 2, self.J, max_iter=30)
        if not out.converged:
            raise rf.RefineError(f"limit shape at r0 = {float(r0):.12g}: {out.status}")
        self.x = list(out.x)
        return working_quantities(ctx, system, out)


def working_quantities(ctx, system: LimitSystem, out) -> dict:
    """Quantities (mpf) of a limit shape solved at the working precision (``out``: the
    Newton outcome on ``system``): the central part's (``solver``) with the pair's area,
    volume and energy added, the kissing function and z_neck, as ``quantities``."""
    q = dict(sv.shape_quantities(ctx, system, out.x, out.evaluation))
    lam = out.x[pb.X_LAM]
    pr = system.pair_of(lam)
    R = sphere_radius(system.constraint, system.params.cs, lam, system.root, system.fn)
    cs = system.params.cs
    z_neck = out.evaluation.totals[pb.I_Z]
    # the totals as in ``quantities``: the whole limit shape, pole on the top sphere
    q.update({"area": q["area"] + pr["area"], "volume": q["volume"] + pr["volume"],
              "energy": q["energy"] + pr["energy"], "ell_p": q["ell_p"] + pr["ell_p"],
              "central_energy": q["energy"], "sphere_radius": R,
              "kissing": 2 * out.x[pb.X_CP] + 2 / R - 2 * cs,  # k_central + k_sphere - 2 c_s
              "z_neck": z_neck, "z_pole": z_neck + 2 * R})
    return q


def refine_family_event(fam: Family, event: dict, trace: dict, dps: int) -> dict:
    """A double-precision event of ``family_events`` / ``all_crossings`` refined at the
    working precision: the secant method in r0 on its function -- the kissing function
    k_central + k_sphere - 2 c_s, the neck height z_neck (fixed volume: the necks touch),
    or the energy difference with the smooth piece it crosses (solved at the working
    precision too).  ``digits``: -log10 of the last change of r0, capped at dps;
    ``residual``: the function at the result."""
    kind = event["kind"]
    try:
        wp = _WorkingPrecision(fam, event["r0"], dps)
        ctx = wp.ctx
        last = {}
        if kind == br.Kind.CROSSING:
            seq = sorted(br.monotone_pieces(br.runs_of(trace)[event["run"]])[event["piece"]],
                         key=lambda p: p["r0"])
            pts = [br.BranchPoint(p["r0"], p["x"], sh.Layout(tuple(p["nodes"]), p["s0"]), p)
                   for p in seq]
            smooth = {}

            def g(r):
                q = wp.at(r)
                _ctx, qs = rf.solve_at(fam.constraint, fam.cs, dps, pts, (0, len(pts) - 1),
                                        r, smooth)
                last["q"] = q
                return q["energy"] - qs["energy"]
        else:
            key = {br.Kind.KISSING: "kissing", br.Kind.SELF_CONTACT: "z_neck"}[kind]

            def g(r):
                last["q"] = wp.at(r)
                return last["q"][key]

        a = ctx.mpf(repr(float(event["r0"])))
        root, change, it, value = rf.secant(g, a * (1 - ctx.mpf("1e-8")), a,
                                             ctx.mpf(10) ** (-(dps + 1)), 30)
        if abs(value) > ctx.mpf(10) ** (-(dps - 2)):
            raise rf.RefineError(f"the {kind} function did not vanish "
                                 f"({ctx.nstr(value, 3)})")
        q = last["q"]
        out = rf.refined_result(ctx, q, root, dps, change, it, {
            "residual": value, "precision": "working", "sphere_radius": q["sphere_radius"],
            "z_neck": q["z_neck"], "kissing": q["kissing"]})
        return {**{k: v for k, v in event.items() if k in ("at", "where", "against", "run",
                                                             "piece")},
                "kind": kind, "double_r0": event["r0"], **out}
    except (rf.RefineError, ArithmeticError, ValueError, ZeroDivisionError) as exc:
        return {**event, "refined_wp": False, "why": str(exc)}
