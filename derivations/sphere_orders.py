"""The near sphere order by order against the numerics: ``python -m derivations.sphere_orders
--out DIR`` writes sphere_orders.json, sphere_orders.md and (with matplotlib)
sphere_orders.png.

Fixed area at c_s = 0.5 and fixed volume at c_s = 1, eps = r0 - 1 = +-1e-1 .. +-1e-3: the
relative error of the first order (the linear response, ``asymptotics.near_sphere``) and
of the second (``predict(..., order=2)``) in f0, h_B and the multiplier, the slopes fitted
over |eps| <= 1e-2, and the second order's force error over eps^2.  Numerics at 20
digits.  About 40 s on 2 cores (the same study as ``derivations.neck_orders``).
"""

from __future__ import annotations

from fractions import Fraction

from derivations import neck_orders

UP = ("1.1", "1.03", "1.01", "1.003", "1.001")
DOWN = ("0.9", "0.97", "0.99", "0.997", "0.999")
STUDY = {
    "name": "sphere_orders", "regime": "sphere",
    "title": "The near sphere order by order",
    "cases": (("area", "0.5", UP, ", eps > 0"), ("area", "0.5", DOWN, ", eps < 0"),
              ("volume", "1", UP, ", eps > 0"), ("volume", "1", DOWN, ", eps < 0")),
    "points": UP, "x": lambda r0: float(Fraction(r0) - 1),  # eps exact, then a double
    "x_label": r"$|\varepsilon| = |r_0 - 1|$",
    "x_name": "eps", "fit_below": 1e-2,
    "orders": "leading = the linear response (`order=1`), next = `predict(..., order=2)` "
              "(asymptotics.near_sphere.second_order_results)",
    "remainder": ("force_next_over_eps_sq", "eps^2", lambda x: x * x),
    "slopes_note": "first order: f0 O(eps), h_B O(eps^3), the multiplier O(eps^2); second: "
                   "one power more each",
    "suptitle": "The near sphere: first order (dashed) and second (solid)",
}


def main(argv=None) -> int:
    return neck_orders.run(STUDY, argv, __doc__)


if __name__ == "__main__":
    raise SystemExit(main())
