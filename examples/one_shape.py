"""One shape: solve it, print it, draw it, write its profile
=========================================================

Run as ``python examples/one_shape.py [--out DIR]``.

Writes DIR/shape.png (the shape coloured by its bending energy density, the ring
in red) and DIR/shape.csv (ell, r, z, Theta, kappa, k, energy_density along the
meridian), and prints the result with its checked digits.
"""

import argparse
import pathlib

from numerics import solve

ap = argparse.ArgumentParser(description=(__doc__ or "").partition("\n")[0])
ap.add_argument("--out", type=pathlib.Path, default=pathlib.Path("example-output"))
out = ap.parse_args().out
out.mkdir(parents=True, exist_ok=True)

# fixed area, no spontaneous curvature, a ring of half the sphere's radius, 30 digits
s = solve("area", cs=0, r0="0.5", dps=30)
print(repr(s))
print("h_B =", s.energy, " f0 =", s.force, " residuals:", s.residuals)

samples = s.profile.sample(400)  # numpy arrays over [0, l_p]
with open(out / "shape.csv", "w") as fh:
    fh.write(",".join(samples._fields) + "\n")
    for row in zip(*samples):
        fh.write(",".join(repr(float(v)) for v in row) + "\n")

ax = s.plot()  # needs matplotlib: pip install 'ringvesicle[plot]'
ax.figure.savefig(out / "shape.png", dpi=150, bbox_inches="tight")
print(f"wrote {out / 'shape.png'} and {out / 'shape.csv'}")
