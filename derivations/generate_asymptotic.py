"""Generate ``asymptotics/_generated_asymptotic.py`` from the SymPy derivations.

    python -m derivations.generate_asymptotic [--out PATH]

The module holds the first-order catenoid neck, the maximum-constriction
limits and the disc limit as plain functions of their arguments and of a
numeric namespace ``fn`` (mpmath at the caller's precision, or numpy); it
never imports SymPy.  ``tests/test_asymptotic_predict.py`` regenerates it
and checks it is unchanged.
"""

from __future__ import annotations

import pathlib
import sys

import sympy as sp

from asymptotics import catenoid as ct
from asymptotics import codegen
from asymptotics import disc_limit as dl
from asymptotics import limits as lim
from asymptotics import near_sphere as ns
from asymptotics import neck_next as nn
from derivations._out import module_parser, write_module

DEFAULT_OUT = pathlib.Path(__file__).resolve().parents[1] / "asymptotics" / \
    "_generated_asymptotic.py"
NECK_NAMES = ("R0", "Z0", "Theta0", "K1", "R1", "Z1", "Theta1", "dTheta1", "ddTheta1")
MC_NAMES = ("radius", "k_q", "mu", "p", "force_over_4pi", "area", "volume",
            "total_mean_curvature", "energy", "ell_p")
DISC_NEXT_NAMES = ("mu", "theta_ddot0", "force_over_4pi", "energy")
DISC_SECOND_NAMES = ("mu", "theta_ddot0", "force_over_4pi", "energy", "r0")
PAIR_NAMES = ("area", "volume", "total_mean_curvature", "energy", "ell_p")
SPHERE_NAMES = ("sigma", "theta_dot0_slope", "theta_ddot0_slope", "stiffness", "lambda1",
                "energy_eps2", "A", "c0", "G", "z_pole_slope")
SPHERE_TRIAL_NAMES = ("dr", "energy", "constraint")  # each with its eps^0..eps^3 coefficients
SPHERE_SECOND_NAMES = ("lambda2", "theta_dot0_eps2", "theta_ddot0_eps2", "energy_eps3")
NECK_SECOND_NAMES = ("sigma", "F1L", "F1", "h2L", "h2", "lambda1", "theta_dot0_r0", "F2LL")
DISC_NAMES = ("rho_D", "theta_dot0", "theta_ddot0", "mu", "force_over_4pi", "energy", "ell_p",
              "z_far")


def _plain(expr, names):
    return expr.subs({s: sp.Symbol(n) for s, n in names.items()})


def render() -> str:
    # first: its limits and integrals are slow in a process whose SymPy cache is full
    neck_second = {c: [_plain(sp.sympify(nn.results(c)[n]),
                              {ct.cs: "c_s", nn.aw: "a_w", nn.bw: "b_w", nn.mw: "m_w"})
                       for n in NECK_SECOND_NAMES] for c in ("area", "volume")}
    t, C, cs = sp.Symbol("t"), sp.Symbol("C"), sp.Symbol("c_s")
    z0, fo = ct.zeroth_order(), ct.first_order()
    neck_map = {ct.t: "t", ct.C: "C", ct.cs: "c_s"}
    neck = [_plain({**z0, **fo}[n], neck_map) for n in NECK_NAMES]
    mc = {c: [_plain(sp.sympify(lim.max_constriction(c)[n]), {ct.cs: "c_s"}) for n in MC_NAMES]
          for c in ("area", "volume")}
    lead, rim = dl.leading_order(), dl.rim_profile()
    rho = rim["rho_of_r0"].subs(dl.r0_sym, sp.Symbol("r0"))
    r0 = sp.Symbol("r0")
    disc_exprs = {
        "rho_D": rho,
        "theta_dot0": 1 / dl.rho,
        "theta_ddot0": lead["theta_ddot0"],
        "mu": lead["mu"],
        "force_over_4pi": lead["force_over_4pi"].subs(lead["r0_symbol"], r0),
        "energy": lead["energy"],
        "ell_p": rim["ell_p"].subs(dl.r0_sym, r0),
        "z_far": rim["z_far"],
    }
    disc = [sp.nsimplify(sp.simplify(disc_exprs[n].subs(dl.rho, sp.Symbol("rho_D")))
                         .subs(sp.Symbol("rho_D"), rho)) for n in DISC_NAMES]
    qs = {c: [_plain(r, {ct.cs: "c_s", lim.se.mu: "mu", lim.se.p: "p"})
              for r in lim.free_quasisphere_radii(c)] for c in ("area", "volume")}
    pair = [_plain(lim.sphere_integrals()[n], {lim.Rq: "R", ct.cs: "c_s"}) for n in PAIR_NAMES]
    nxt = dl.next_order()
    disc_next = [_plain(nxt[n], {dl.rho: "rho_D", ct.cs: "c_s"}) for n in DISC_NEXT_NAMES]
    sec = dl.second_order_results()
    sec_map = {dl.rho: "rho_D", ct.cs: "c_s"}
    disc_second = [_plain(sec[n if n != "r0" else "r0_of_rho"], sec_map)
                   for n in DISC_SECOND_NAMES]
    x, rho_of_x = sec["rho_of_r0_minus_sqrt2"]
    disc_rho = [_plain(rho_of_x.subs(x, sp.Symbol("r0") - sp.sqrt(2)), {ct.cs: "c_s"})]
    third = dl.third_order_results()
    disc_third = [_plain(third[n if n != "r0" else "r0_of_rho"], sec_map)
                  for n in DISC_SECOND_NAMES]
    x, rho_of_x = third["rho_of_r0_minus_sqrt2"]
    disc_rho_third = [_plain(rho_of_x.subs(x, sp.Symbol("r0") - sp.sqrt(2)), {ct.cs: "c_s"})]
    sphere = {c: [_plain(sp.sympify(ns.results(c)[n]), {ct.cs: "c_s", ns.p0: "p0", ns.p1: "p1"})
                  for n in SPHERE_NAMES] for c in ("area", "volume")}
    trial_map = {ns.s_sym: "s", ns.T_sym: "T", ns.dT_sym: "dT", ns.l1_sym: "l_1",
                 ct.cs: "c_s", **{r: r.name for r in ns.R_syms}}
    trial = {c: [_plain(e, trial_map) for n in SPHERE_TRIAL_NAMES
                 for e in ns.trial_lagrangian(c)[n]] for c in ("area", "volume")}
    second = {}
    for c in ("area", "volume"):
        sec = ns.second_order_results(c)
        K, dK, K2 = sec["symbols"]
        second[c] = [_plain(sec[n], {K: "K", dK: "dK", K2: "K_2", ct.cs: "c_s"})
                     for n in SPHERE_SECOND_NAMES]
    del t, C, cs
    out = [
        f'"""First-order neck, maximum-constriction and disc limits: generated, do not edit.\n\n'
        f"Generated by `python -m derivations.generate_asymptotic` with SymPy {sp.__version__}\n"
        "from asymptotics/catenoid.py, asymptotics/limits.py, asymptotics/disc_limit.py,\n"
        "asymptotics/near_sphere.py, asymptotics/neck_next.py.\n"
        'Every function takes a numeric namespace ``fn`` (see asymptotics.predict).\n"""\n',
        "# ruff: noqa",
        f"NECK_NAMES = {NECK_NAMES!r}",
        f"MC_NAMES = {MC_NAMES!r}",
        f"NECK_SECOND_NAMES = {NECK_SECOND_NAMES!r}",
        f"DISC_NAMES = {DISC_NAMES!r}",
        f"DISC_NEXT_NAMES = {DISC_NEXT_NAMES!r}",
        f"DISC_SECOND_NAMES = {DISC_SECOND_NAMES!r}",
        f"DISC_DERIVED_DIGITS = {dl.DERIVED_DIGITS}",
        f"DISC_THIRD_ORDER_DIGITS = {dl.THIRD_ORDER_DIGITS}",
        f"PAIR_NAMES = {PAIR_NAMES!r}",
        f"SPHERE_NAMES = {SPHERE_NAMES!r}",
        f"SPHERE_TRIAL_NAMES = {SPHERE_TRIAL_NAMES!r}",
        f"SPHERE_SECOND_NAMES = {SPHERE_SECOND_NAMES!r}",
        "",
        codegen.namespace_function(
            "neck", "t, C, c_s", neck,
            "Catenoid (R0, Z0, Theta0) and first-order terms (per unit r0) at t = ell/r0;\n"
            "    C = k_q - c_s is the far-field K1 (order as in NECK_NAMES)."),
        codegen.namespace_function(
            "neck_second_area", "c_s, a_w, b_w, m_w", neck_second["area"],
            "The neck one order further, fixed area (asymptotics.neck_next.results):\n"
            "    sigma and f0/(4 pi) = F0 + F1L r0 ln r0 + F1 r0, h_B's r0^2 ln r0 and r0^2\n"
            "    terms, mu's r0 term, dotTheta_0's r0 term, and F2LL: the r0^2 ln^2 r0 term of\n"
            "    f0/(4 pi), the next order's leading logarithm (order as in NECK_SECOND_NAMES);\n"
            "    a_w, b_w, m_w: P_nu's logarithmic constants at sigma."),
        codegen.namespace_function(
            "neck_second_volume", "c_s, a_w, b_w, m_w", neck_second["volume"],
            "As neck_second_area, fixed volume (lambda1: of p)."),
        codegen.namespace_function(
            "max_constriction_area", "c_s", mc["area"],
            "Limit r0 -> 0, fixed area (order as in MC_NAMES)."),
        codegen.namespace_function(
            "max_constriction_volume", "c_s", mc["volume"],
            "Limit r0 -> 0, fixed volume (order as in MC_NAMES)."),
        codegen.namespace_function(
            "free_quasisphere_area", "mu, c_s", qs["area"],
            "Radius of a free sphere with multiplier mu (p = 0): (R,)."),
        codegen.namespace_function(
            "free_quasisphere_volume", "p, c_s", qs["volume"],
            "Radii of a free sphere with pressure p (mu = 0): (R regular at p -> 0, the other)."),
        codegen.namespace_function(
            "quasisphere_pair", "R, c_s", pair,
            "a, v, m, h_B and the half-vesicle length of two spheres of radius R\n"
            "    (order as in PAIR_NAMES)."),
        codegen.namespace_function(
            "disc", "r0", disc,
            "Disc limit (fixed area, r0 -> sqrt 2) at leading order, rho_D from r0 at\n"
            "    first order (order as in DISC_NAMES)."),
        codegen.namespace_function(
            "disc_next", "rho_D, c_s", disc_next,
            "Disc limit through the next order in rho_D = 1/dotTheta_0 (errors O(rho_D^0)\n"
            "    for mu, ddotTheta_0, f0/(4 pi); O(rho_D) for h_B; order as in DISC_NEXT_NAMES)."),
        codegen.namespace_function(
            "disc_second", "rho_D, c_s", disc_second,
            "Disc limit one order further (asymptotics.disc_limit.second_order_results):\n"
            "    mu, ddotTheta_0, f0/(4 pi) through O(1), h_B through O(rho_D), r0 through\n"
            "    O(rho_D^3) (order as in DISC_SECOND_NAMES; quadratures of the derivation as\n"
            "    rationals of DISC_DERIVED_DIGITS digits)."),
        codegen.namespace_function(
            "disc_rho", "r0, c_s", disc_rho,
            "rho_D from r0 through O((r0 - sqrt2)^3): the series reversion of r0(rho_D)."),
        codegen.namespace_function(
            "disc_third", "rho_D, c_s", disc_third,
            "Disc limit one order past disc_second (asymptotics.disc_limit.third_order_results):\n"
            "    mu, ddotTheta_0, f0/(4 pi) through O(rho_D), h_B through O(rho_D^2), r0\n"
            "    through O(rho_D^4) -- the terms disc_second leaves out, for their size\n"
            "    (order as in DISC_SECOND_NAMES; quadratures as rationals of\n"
            "    DISC_THIRD_ORDER_DIGITS digits)."),
        codegen.namespace_function(
            "disc_rho_third", "r0, c_s", disc_rho_third,
            "rho_D from r0 through O((r0 - sqrt2)^4) (the reversion of disc_third's r0)."),
        codegen.namespace_function(
            "near_sphere_area", "c_s, p0, p1", sphere["area"],
            "Near-sphere regime r0 = 1 + eps, fixed area: sigma = nu (nu + 1) and the\n"
            "    first-order coefficients (order as in SPHERE_NAMES); p0, p1 = P_nu(0), P_nu'(0)."),
        codegen.namespace_function(
            "near_sphere_volume", "c_s, p0, p1", sphere["volume"],
            "Near-sphere regime r0 = 1 + eps, fixed volume (as near_sphere_area)."),
        codegen.namespace_function(
            "near_sphere_trial_area", "s, T, dT, l_1, R_0, R_1, R_2, R_3, c_s", trial["area"],
            "The first-order trial's densities on s = l/l_p, fixed area\n"
            "    (asymptotics.near_sphere.trial_lagrangian): the eps^0..3 coefficients of\n"
            "    dr/ds, of the energy density and of the constraint density, in that order."),
        codegen.namespace_function(
            "near_sphere_trial_volume", "s, T, dT, l_1, R_0, R_1, R_2, R_3, c_s",
            trial["volume"], "As near_sphere_trial_area, fixed volume."),
        codegen.namespace_function(
            "near_sphere_trial_dr", "s, T, l_1", trial["area"][:4],
            "The eps^0..3 coefficients of dr/ds alone (both constraints): what the radii\n"
            "    R_k = -int_s^1 dr_k come from, before the densities that need them."),
        codegen.namespace_function(
            "near_sphere_second_area", "c_s, K, dK, K_2", second["area"],
            "Second order near the sphere from K, dK/dc_s and K2 (f0 = K eps + K2 eps^2),\n"
            "    fixed area (asymptotics.near_sphere.second_order_results; order as in\n"
            "    SPHERE_SECOND_NAMES; lambda2: of mu)."),
        codegen.namespace_function(
            "near_sphere_second_volume", "c_s, K, dK, K_2", second["volume"],
            "As near_sphere_second_area, fixed volume (lambda2: of p)."),
    ]
    return "\n".join(out)


def main(argv=None) -> int:
    ns = module_parser(__doc__.splitlines()[0], DEFAULT_OUT).parse_args(argv)
    write_module(ns.out, render())
    return 0


if __name__ == "__main__":
    sys.exit(main())
