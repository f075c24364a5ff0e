"""The numbers behind the figures: shapes, quantity curves, necks and the disc rim.

Everything here is computed by the package (``numerics`` shapes and branch traces,
``asymptotics`` generated functions) and returned as plain JSON-ready dicts of
lists, so a figure can be cached, compared and redrawn without recomputing.  No
matplotlib here (``derivations.figures`` draws).

A shape on a chosen part of a folded solution curve is found from the traced
curve (``numerics.branches.traced_json``): the curve is cut into pieces on which
r0 is monotone, counted from the start of a run (``"sphere -"``, the run from the
sphere towards smaller r0 first; ``"sphere +"``; ``"max_constriction +"``, the
curve from r0 -> 0 upwards).  The two trace points bracketing r0 on that piece
give the start of a double-precision Newton solve at r0 (``newton.newton``).
"""

from __future__ import annotations

import math

import numpy as np

from asymptotics import _generated_asymptotic as gen
from asymptotics.predict import _mc, neck_profile, numpy_functions, predict
from numerics import backends as bk
from numerics import branches, solve
from numerics import newton as nt
from numerics import problem as pb
from numerics import shooting as sh
from numerics.branches import Kind
from numerics.branches import limit_shapes as ls

#: samples per shooting segment of a drawn profile
SAMPLES = 160
#: a neck narrower than this (the branch tracer's small-neck threshold) is drawn dashed
SMALL_NECK = 0.01


def _finite(a):
    """A float list for JSON (non-finite values as None)."""
    return [float(v) if math.isfinite(v) else None for v in np.asarray(a, dtype=float)]


# -- profiles ---------------------------------------------------------------------------

def meridian(constraint, cs, r0, x, layout, samples=SAMPLES) -> dict:
    """The profile (ell, r, z, mean curvature k, energy density) of the converged shape
    with head/node unknowns ``x`` on ``layout``, from the equator (ell = 0, z = 0) to
    the pole, by dense double-precision integration of each shooting segment.

    Energy density: (k - c_s)^2 / 2, the bending energy per unit area in units of
    k_B / R_S^2 (Eq. eq:HBscl).
    """
    system = sh.ShootingSystem(bk.FloatBackend(), constraint, cs, r0, layout)
    keys = system.segment_keys()
    runs = {k: system.run_segment(k, x, dense=True) for k in keys}
    shift, parts = 0.0, []
    for key in keys[:-1]:
        parts.append((runs[key][1], shift))
        shift += runs[key][0][pb.I_Z]
    z_pole = shift - runs["pole"][0][pb.I_Z]
    parts.append((runs["pole"][1], z_pole))
    ells, rs, zs, kap = [], [], [], []
    for seg, z0 in parts:
        if seg is None:
            continue
        lo, hi = sorted((seg.t_min, seg.t_max))
        t = np.linspace(lo, hi, samples)
        if lo == 0.0 and r0 < 0.2:  # resolve a narrow neck at the ring
            t = np.unique(np.concatenate([t, np.geomspace(r0 * 1e-3, hi, samples)]))
        y = np.asarray(seg(t))
        ells.append(t)
        rs.append(y[pb.I_R])
        zs.append(y[pb.I_Z] + z0)
        kap.append(y[pb.I_P] / y[pb.I_R])
    ell, r, z, kappa = (np.concatenate(v) for v in (ells, rs, zs, kap))
    order = np.argsort(ell, kind="stable")
    ell, r, z, kappa = ell[order], r[order], z[order], kappa[order]
    # the pole itself (the series covers the last s0 of arclength): kappa = 2 c_p - c_s
    kp = 2 * float(x[3]) - cs
    ell, r = np.append(ell, float(x[4])), np.append(r, 0.0)
    z, kappa = np.append(z, z_pole), np.append(kappa, kp)
    return {"ell": _finite(ell), "r": _finite(r), "z": _finite(z),
            "k": _finite(kappa + cs), "energy_density": _finite(kappa**2 / 2),
            "ell_p": float(x[4]), "z_pole": float(z_pole)}


def _summary(s) -> dict:
    """The shape's ``to_dict()`` without its wall time (figure data are reproducible)."""
    return {k: v for k, v in s.to_dict().items() if k != "seconds"}


def shape_from_solve(constraint, cs, r0, branch="sphere", dps=15) -> dict:
    """A shape by ``numerics.solve`` (the sphere's curve, or the one from r0 -> 0)."""
    s = solve(constraint, cs, r0, dps=dps, check_digits=False, throw=False, branch=branch)
    if not s.success:
        return {"r0": float(r0), "computed": False, "why": s.message, "solve": _summary(s)}
    layout = s.profile.system.layout
    x = [float(v) for v in s.profile.x]
    out = meridian(constraint, cs, float(r0), x, layout)
    # ``solve``: the shape's summary with the keys of `ringvesicle solve --json` and its
    # notes (e.g. past self-contact), shown beside the figure
    return {"r0": float(r0), "computed": True, "how": f"solve(branch={branch!r})",
            "energy": float(s.energy), "force": float(s.force),
            "theta_dot0": float(s.theta_dot0), "notes": list(s.notes), "solve": _summary(s),
            **out}


def shape_on_piece(constraint, cs, trace, run, piece, r0) -> dict:
    """The shape at r0 on piece number ``piece`` of ``run`` (see the module docstring)."""
    pts = branches.runs_of(trace).get(run, [])
    pcs = branches.monotone_pieces(pts) if pts else []
    where = f"piece {piece} of run {run!r}"
    if piece >= len(pcs):
        return {"r0": float(r0), "computed": False,
                "why": f"the traced curve has no {where} ({len(pcs)} pieces)"}
    seq = pcs[piece]
    lo, hi = min(p["r0"] for p in seq), max(p["r0"] for p in seq)
    if not lo <= r0 <= hi:
        return {"r0": float(r0), "computed": False,
                "why": f"r0 = {r0:g} is outside {where}: [{lo:.4f}, {hi:.4f}]"}

    try:
        x, layout = branches.solve_between(
            lambda r, L: sh.ShootingSystem(bk.FloatBackend(), constraint, cs, r, L), seq,
            float(r0), tol_digits=11)
    except ArithmeticError as exc:
        return {"r0": float(r0), "computed": False,
                "why": f"Newton from the trace did not converge on {where}: {exc}"}
    return {"r0": float(r0), "computed": True, "how": f"{where}, double-precision Newton",
            "energy": None, **meridian(constraint, cs, float(r0), x, layout)}


def shape_at_marker(constraint, cs, trace, marker) -> dict:
    """The shape at a branch marker.  At a fold r0 cannot be held fixed, so the converged
    trace point nearest to it is drawn; at an event (a self-contact, dotTheta_0 = 0, a
    crossing) the shape is solved at the marker's r0 from that point."""
    pts = branches.curves_of(trace)[marker["curve"]]
    p = pts[marker["index"]]
    if not marker.get("fold", True):
        layout = sh.Layout(tuple(p["nodes"]), p["s0"])
        system = sh.ShootingSystem(bk.FloatBackend(), constraint, cs, marker["r0"], layout)
        out = nt.newton(system, p["x"], tol_digits=11)
        if out.converged:
            x = [float(v) for v in out.x]
            return {"r0": marker["r0"], "computed": True, "marker": marker["name"],
                    "marker_r0": marker["r0"], "how": "solved at the marker's r0",
                    "energy": None, **meridian(constraint, cs, marker["r0"], x, layout)}
    layout = sh.Layout(tuple(p["nodes"]), p["s0"])
    return {"r0": float(p["r0"]), "computed": True, "marker": marker["name"],
            "marker_r0": marker["r0"], "how": "the traced point nearest to the marker",
            "energy": p["energy"], **meridian(constraint, cs, float(p["r0"]), p["x"], layout)}


# -- quantity curves --------------------------------------------------------------------

QUANTITIES = ("theta_dot0", "theta_ddot0", "mu", "p", "ell_p", "area", "volume", "energy",
              "force", "neck_radius")


def trace(constraint, cs, cache_dir=None, use_cache=True) -> dict:
    """The double-precision branch trace (cached by ``numerics.branches``)."""
    return branches.traced_json(constraint, cs, refine=False, points=True,
                                cache_dir=cache_dir, use_cache=use_cache)


_FAMILIES: dict = {}


def families_of(tr: dict):
    """[(family, its refined events)] of a trace, computed once per trace and process."""
    key = (tr["constraint"], pb.exact_real("cs", tr["cs"]).key, tuple(
        (b["start"], b["direction"], len(b.get("points", [])), b["end"].get("r0"))
        for b in tr["branches"]))
    if key not in _FAMILIES:
        _FAMILIES[key] = [(f, ls.family_events(f, tr)) for f in ls.families(tr)]
    return _FAMILIES[key]


def quantity_curves(tr: dict) -> dict:
    """Every quantity along every curve of a trace, the limit-shape families that continue
    its closing necks (``numerics.branches.limit_shapes``; flagged ``limit``), and the paper's
    markers."""
    curves = []
    for k, pts in enumerate(branches.curves_of(tr)):
        if k == 0:
            pts = _near_sphere_densified(tr, pts)
        curves.append({"r0": _finite([p["r0"] for p in pts]),
                       **{q: _finite([p.get(q, math.nan) if p.get(q) is not None else math.nan
                                      for p in pts]) for q in QUANTITIES},
                       # past self-contact (z < 0 somewhere): not a physical vesicle
                       "self_intersecting": [bool((p.get("z_contact") or 0.0) < 0)
                                             for p in pts]})
    markers = paper_markers(tr, curves)
    limit_events = []
    for fam, events in families_of(tr):
        curves.append({"r0": _finite([p.r0 for p in fam.points]), "limit": True,
                       **{q: _finite([p.q.get(q, math.nan) for p in fam.points])
                          for q in QUANTITIES}})
        ci = len(curves) - 1
        for e in events:
            limit_events.append(e)
            sym = {Kind.CROSSING: ("*", "r_04" if tr["constraint"] == "area"
                                            else "r_06"),
                   Kind.SELF_CONTACT: ("D", "r_04")}.get(e["kind"])
            if sym and e.get("refined"):
                i = _value_near(curves, ci, e["r0"], "any")
                markers.append({"symbol": sym[0], "name": sym[1], "r0": e["r0"], "curve": ci,
                                "index": i, "fold": False, "limit": True})
    contacts = [{"r0": float(e["r0"]), "where": e.get("where", ""),
                 "refined": bool(e.get("refined"))}
                for e in tr["events"] if e["kind"] == Kind.SELF_CONTACT]
    return {"constraint": tr["constraint"], "cs": float(pb.exact_real("cs", tr["cs"])),
            "curves": curves,
            "markers": markers, "limit_events": limit_events, "self_contacts": contacts,
            "neck_closes": sorted(e["r0"] for e in tr["events"] if e["kind"] == Kind.NECK_CLOSES)}


# Extra shapes solved on each side of the sphere: the tracer's first steps from r0 = 1
# are 0.05 long, and h_B, which has a minimum there at c_s < 2 (f0 = 8 pi dh_B/dr0 = 0 at
# the sphere), looked kinked at r0 = 1 in figs 14 and 15.
NEAR_SPHERE_EXTRA = 8


def _near_sphere_densified(tr, pts) -> list:
    """The sphere's curve with NEAR_SPHERE_EXTRA more shapes between the sphere and each
    of its neighbours on the curve (double-precision Newton from the two traced points,
    ``branches.solve_between``; every quantity computed, none interpolated)."""
    i = next((j for j, p in enumerate(pts) if p["r0"] == 1.0), None)
    if i is None:
        return pts
    cs = float(pb.exact_real("cs", tr["cs"]))

    def system_of(r, layout):
        return sh.ShootingSystem(bk.FloatBackend(), tr["constraint"], cs, r, layout)

    def between(a, b):
        new = []
        for r in np.linspace(a["r0"], b["r0"], NEAR_SPHERE_EXTRA + 2)[1:-1]:
            try:
                x, lay = branches.solve_between(system_of, sorted((a, b), key=lambda p:
                                                                  p["r0"]), float(r))
                q = branches.point_quantities(tr["constraint"], cs, float(r), x, lay)
            except (ArithmeticError, ValueError):
                continue  # the curve keeps its traced points only here
            new.append({"r0": float(r), **q})
        return new
    out = list(pts[:i])
    if i > 0:
        out += between(pts[i - 1], pts[i])
    out.append(pts[i])
    if i + 1 < len(pts):
        out += between(pts[i], pts[i + 1])
    return out + list(pts[i + 1:])


def limit_shape_at(constraint, cs, trace, r0) -> dict | None:
    """The limit shape at r0 (central part plus two spheres) when a limit-shape family of
    the trace covers r0; None otherwise."""
    for fam, _events in families_of(trace):
        rs = [p.r0 for p in fam.points]
        if min(rs) <= r0 <= max(rs):
            q = ls.family_at(fam, r0)
            x, layout = branches.solve_between(
                lambda r, L, root=fam.root: ls.LimitSystem(bk.FloatBackend(), constraint, cs, r,
                                                           L, root), fam.points, r0)
            m = meridian(constraint, cs, float(r0), x, layout)
            R = q["sphere_radius"]
            return {"r0": float(r0), "computed": True, "limit": True,
                    "how": "limit shape: the central part and two free spheres "
                           "(numerics.branches.limit_shapes)",
                    "energy": q["energy"], **m, "sphere_radius": R, "z_neck": q["z_neck"],
                    "sphere_energy_density": (2 / R - cs) ** 2 / 2}
    return None


def _value_near(curves, ci, r0, kind):
    """Index of the point of curve ``ci`` nearest to r0 at an extremum (fold) or anywhere."""
    c = curves[ci]["r0"]
    idx = range(1, len(c) - 1) if kind == "fold" else range(len(c))
    if kind == "fold":
        idx = [i for i in idx if (c[i] - c[i - 1]) * (c[i + 1] - c[i]) <= 0] or list(idx)
    return min(idx, key=lambda i: abs(c[i] - r0), default=None)


def paper_markers(tr: dict, curves) -> list:
    """The paper's branch symbols, chosen as in ``derivations.tables`` (Tables I, IV):
    fixed area: circle r_01 (the largest minimum-of-r0 fold below r_02), square r_02
    (the largest maximum), triangle r_03 (the S-bend maximum below r_01, else
    dotTheta_0 = 0 below r_01), star r_04 (an energy crossing between r_01 and r_02);
    fixed volume: circle r_01, square r_02 (the central self-contact), triangle r_03
    (the maximum where the second branch begins), star r_06 (a crossing above r_03)."""
    folds = tr["folds"]
    maxs = sorted((f for f in folds if f["kind"] == Kind.FOLD_MAX), key=lambda f: -f["r0"])
    out = []

    def add(symbol, name, item, ci, kind="fold"):
        i = _value_near(curves, ci, float(item["r0"]), kind)
        if i is not None:
            out.append({"symbol": symbol, "name": name, "r0": float(item["r0"]), "curve": ci,
                        "index": i, "fold": kind == "fold"})

    if tr["constraint"] == "area":
        r02 = maxs[0] if maxs else None
        mins = sorted((f for f in folds if f["kind"] == Kind.FOLD_MIN and (
            r02 is None or f["r0"] < r02["r0"])), key=lambda f: -f["r0"])
        if not (r02 and mins):
            return out
        r01 = mins[0]
        add("o", "r_01", r01, r01.get("curve", 0))
        add("s", "r_02", r02, r02.get("curve", 0))
        bend = [f for f in maxs if f["r0"] < r01["r0"]]
        zeros = [e for e in tr["events"] if e["kind"] == Kind.THETA_DOT0_ZERO and
                 "curve" in e and e["r0"] < r01["r0"]]
        if bend:
            add("^", "r_03", bend[0], bend[0].get("curve", 0))
        elif zeros:
            add("^", "r_03", zeros[0], zeros[0]["curve"], "any")
        for c in tr["crossings"]:
            if r01["r0"] < c["r0"] < r02["r0"] and not c.get("in_gap"):
                add("*", "r_04", c, 0, "any")
        return out
    mins0 = sorted((f for f in folds if f.get("curve", 0) == 0 and
                    f["kind"] == Kind.FOLD_MIN), key=lambda f: -f["r0"])
    if not mins0:
        return out
    add("o", "r_01", mins0[0], 0)
    for e in tr["events"]:
        if e["kind"] == Kind.SELF_CONTACT and e.get("where") == "central region" and \
                e.get("curve") == 0:
            add("s", "r_02", e, 0, "any")
            break
    second = [f for f in maxs if f.get("curve", 0) == 1 or f["r0"] < mins0[0]["r0"]]
    if second:
        add("^", "r_03", second[0], second[0].get("curve", 0))
        for c in tr["crossings"]:
            if c["r0"] > second[0]["r0"] and not c.get("in_gap"):
                add("*", "r_06", c, 0, "any")
    return out


# -- the neck and the disc rim ----------------------------------------------------------

def neck_curvature(constraint, cs, r0, t_max=8.0, n=120) -> dict:
    """Mean curvature k along ell/r0 near the neck: numerics (``solve``) against the
    first-order theory k = k1/r0 (``asymptotics.predict.neck_profile``)."""
    s = solve(constraint, cs, r0, dps=15, check_digits=False, throw=False)
    t = np.linspace(0.0, t_max, n)
    theory = neck_profile(constraint, cs, r0, t, fn=numpy_functions())
    out = {"cs": float(cs), "r0": float(r0), "t": _finite(t), "k_theory": _finite(theory["k"])}
    if not s.success:
        return {**out, "computed": False, "why": s.message}
    k = [float(s.profile.quantities(r0 * float(tv))["k"]) for tv in t]
    return {**out, "computed": True, "k_numerics": _finite(k)}


def neck_shape(constraint, cs, r0, t_max=3.0, n=121) -> dict:
    """The neck profile of a solved shape at small r0 against the catenoid r = r0 cosh(z/r0)."""
    s = solve(constraint, cs, r0, dps=15, check_digits=False, throw=False)
    if not s.success:
        return {"r0": float(r0), "computed": False, "why": s.message}
    r, z, e = [], [], []
    for tv in np.linspace(0.0, t_max, n):
        q = s.profile.quantities(r0 * float(tv))
        r.append(float(q["r"]))
        z.append(float(q["z"]))
        e.append(float(q["energy_density"]))
    zc = np.linspace(0.0, max(z), 80)
    return {"r0": float(r0), "computed": True, "r": _finite(r), "z": _finite(z),
            "energy_density": _finite(e), "z_catenoid": _finite(zc),
            "r_catenoid": _finite(r0 * np.cosh(zc / r0))}


def deformed_catenoid(constraint, cs, r0, amplify=1.0, t_max=2.5, n=121) -> dict:
    """First-order deformed catenoid against the catenoid (theory only), the perturbation
    multiplied by ``amplify`` for visibility (as the paper does in Fig. 17)."""
    fn = numpy_functions()
    t = np.linspace(-t_max, t_max, n)
    k_q = _mc(constraint, float(cs), fn)["k_q"]
    tt = np.abs(t)
    v = dict(zip(gen.NECK_NAMES, gen.neck(tt, k_q - cs, float(cs), fn)))
    sign = np.sign(t)
    r = r0 * (v["R0"] + amplify * r0 * v["R1"])
    z = sign * r0 * (v["Z0"] + amplify * r0 * v["Z1"])
    k = v["K1"] + cs
    return {"cs": float(cs), "r0": float(r0), "amplify": float(amplify), "t": _finite(t),
            "r": _finite(r), "z": _finite(z), "r_catenoid": _finite(r0 * v["R0"]),
            "z_catenoid": _finite(sign * r0 * v["Z0"]), "k": _finite(k),
            "energy_density": _finite((k - cs) ** 2 / 2)}


def disc_rim(cs, r0) -> dict:
    """The equatorial region near the disc limit with its osculating circle: radius
    rho_D = 1/dotTheta_0 of the numerical shape, and the disc-limit prediction."""
    shp = shape_from_solve("area", cs, r0)
    if not shp["computed"]:
        return shp
    rho_num = 1 / shp["theta_dot0"]
    rho_theory = float(predict("disc", "area", cs, r0, dps=15)["rho_D"])
    return {**shp, "rho_D": rho_num, "rho_D_theory": rho_theory}
