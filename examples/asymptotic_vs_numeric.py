"""The small-neck expansion against the numerics: errors and fitted slopes
=======================================================================

Run as ``python examples/asymptotic_vs_numeric.py [--out DIR]``.

For r0 = 1e-2, 1e-3, 1e-4 (fixed volume, c_s = 1): the first-order catenoid
perturbation's dotTheta_0 = -1/r0 + c_s is off by O(r0^2) (a relative error
O(r0^3)); the maximum-constriction limit's p and h_B by relative O(r0).  The
fitted slope of the relative error against r0 on log-log axes says how fast each
falls.  Draws DIR/asymptotics.png.
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from asymptotics.predict import predict, validity  # noqa: E402
from numerics import solve  # noqa: E402
from numerics.tools.limit_checks import fitted_slope  # noqa: E402

ap = argparse.ArgumentParser(description=(__doc__ or "").partition("\n")[0])
ap.add_argument("--out", type=pathlib.Path, default=pathlib.Path("example-output"))
out = ap.parse_args().out
out.mkdir(parents=True, exist_ok=True)

r0s = ["1e-2", "1e-3", "1e-4"]
rel = {"theta_dot0": [], "p": [], "energy": []}
for r0 in r0s:
    s = solve("volume", 1, r0, dps=20)
    a = predict("neck", "volume", 1, r0, dps=20)
    v = validity("neck", "volume", 1, r0)
    print(f"r0 = {r0}: next order ~ {v['next_order']:.2g}; theta_dot0 numeric "
          f"{float(s.theta_dot0):.10g}, asymptotic {float(a['theta_dot0']):.10g}")
    for k in rel:
        rel[k].append(abs(float((getattr(s, k) - a[k]) / getattr(s, k))))
fig, ax = plt.subplots(figsize=(4.5, 3.5))
for k, errs in rel.items():
    slope = fitted_slope(r0s, errs)
    print(f"{k}: relative errors {', '.join(f'{e:.2e}' for e in errs)}; slope {slope:.2f}")
    ax.loglog([float(r) for r in r0s], errs, "o-", label=f"{k} (slope {slope:.2f})")
ax.set_xlabel("$r_0$")
ax.set_ylabel("relative error of the expansion")
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(out / "asymptotics.png", dpi=150)
print(f"wrote {out / 'asymptotics.png'}")
