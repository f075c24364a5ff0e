"""The dumbbell's membrane transfer at r0 -> 0 (issue 26): is the symmetric shape stable?

As r0 -> 0 the vesicle is two spheres (radii R1, R2) joined by the catenoid neck in the
ring; the membrane slides through the ring, so the halves can exchange area (fixed area:
R1^2 + R2^2 = 2 R^2) or volume (fixed volume: R1^3 + R2^3 = 2 R^3), R the symmetric
radius of ``limits.max_constriction``.  The energy of that family, to O(r0):

    h_B = sum_i (2 - c_s R_i)^2/4 + r0 sum_i e(R_i),   e(R) = -(2/R - c_s)/4.

The first sum is the pair of spheres (``limits.sphere_integrals``, each sphere's own
radius); the second is each cap's O(r0) response to the catenoid's tail
(``neck_next``): h_B = h0 + (F0/2) r0 with F0 = -(2/R - c_s) for equal caps, and the
caps interact only through the neck, whose leading order (the catenoid) is the same on
both sides -- so each cap contributes half of F0/2 at its own radius.  (That locality is
the one step not derived here; the numerics test it: at c_s = 0 the whole effect is this
term's curvature in R.)

The transfer mode is the dilation of each sphere about the point where they touch
(the neck stays in the ring): a normal displacement psi_i = R_i'(x) (1 + cos theta_i),
theta_i from the far pole, with int psi^2 dA = (16 pi/3) sum_i R_i^2 R_i'^2.  Its
Rayleigh quotient, with E = 8 pi h_B (energies in k_B, as ``numerics.stability``),

    lambda_transfer = 8 pi h_B''(0) / int psi^2 dA,

bounds the lowest odd m = 0 eigenvalue from above (to the order computed): negative
means unstable.  At c_s = 0, where the pair's energy does not depend on the split,
the O(1) Hessian is degenerate on this mode and lambda_transfer is the eigenvalue's
leading term: -9 sqrt2 r0 (fixed area), -6 2^(2/3) r0 (fixed volume).  It changes sign
at c_s* = 3 r0 (fixed area) and 2^(2/3) r0 (fixed volume) + O(r0^2): below, the
symmetric dumbbell is unstable against the transfer.
"""

from __future__ import annotations

import functools

import sympy as sp

from . import limits as lim

cs = lim.se.cs
x = sp.Symbol("x", real=True)  # transfer: R1 = R + x
r0 = sp.Symbol("r_0", positive=True)
theta = sp.Symbol("theta", real=True)


@functools.cache
def transfer(constraint: str) -> dict:
    """h_B along the transfer family, its second derivative at x = 0 (split into the
    pair's O(1) part and the neck's O(r0) part) and the transfer mode's Rayleigh
    quotient lambda_transfer(c_s, r0)."""
    R = lim.max_constriction(constraint)["radius"]
    n = 2 if constraint == "area" else 3
    R1 = R + x
    R2 = (2 * R**n - R1**n) ** sp.Rational(1, n)
    Rs = sp.Symbol("R_s", positive=True)
    e_pair = sp.simplify(lim.sphere_integrals(Rs)["energy"] / 2)  # one sphere
    assert sp.simplify(e_pair - (2 - cs * Rs) ** 2 / 4) == 0
    # each cap's O(r0) term at its own radius: at equal radii the two make the derived
    # h1 = F0/2 (neck_next: f0 = 8 pi dh_B/dr0, f0/(4 pi) = F0 + ...)
    F0 = lim.max_constriction(constraint)["force_over_4pi"]  # -(2/R - c_s)
    e_neck = -(2 / Rs - cs) / 4
    assert sp.simplify(2 * e_neck.subs(Rs, R) - F0 / 2) == 0
    h = sum(e_pair.subs(Rs, Ri) + r0 * e_neck.subs(Rs, Ri) for Ri in (R1, R2))
    d2 = sp.simplify(sp.diff(h, x, 2).subs(x, 0))
    d2_pair, d2_neck = sp.simplify(d2.subs(r0, 0)), sp.simplify(sp.diff(d2, r0))
    # the mode: psi_i = R_i' (1 + cos theta_i) on a sphere of radius R
    psi2 = sp.integrate((1 + sp.cos(theta)) ** 2 * 2 * sp.pi * R**2 * sp.sin(theta),
                        (theta, 0, sp.pi))
    assert sp.simplify(psi2 - sp.Rational(16, 3) * sp.pi * R**2) == 0
    dR = [sp.simplify(sp.diff(Ri, x).subs(x, 0)) for Ri in (R1, R2)]
    norm = sp.simplify(sum(psi2 * d**2 for d in dR))
    lam = sp.simplify(8 * sp.pi * d2 / norm)
    # where the transfer quotient changes sign, to first order in r0 (c_s ~ r0): the
    # boundary of the symmetric dumbbell's stability near the origin of (c_s, r0)
    slope = sp.Symbol("k")
    lin = sp.series(lam.subs(cs, slope * r0), r0, 0, 2).removeO()
    (k,) = sp.solve(sp.expand(lin / r0), slope)
    return {"h": h, "d2_pair": d2_pair, "d2_neck": d2_neck, "norm": norm,
            "lambda_transfer": sp.expand(lam),
            "lambda_cs0_per_r0": sp.nsimplify(sp.simplify(lam.subs(cs, 0) / r0)),
            "critical_cs_per_r0": sp.nsimplify(k)}
