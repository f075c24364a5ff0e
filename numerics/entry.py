"""``numerics.solve``: the solver's ``solve``, and the branches by name.

``solver.solve`` solves on the two curves it continues to (``sphere``,
``max_constriction``); a piece of a traced curve by name (``sphere:K``, ``neck:K``,
``isola:J:K``; docs/branch_names.md) is solved by ``branches.named.solve_named``, which
this module imports only when a name asks for it (the branch studies are not loaded by
a plain solve).  It sits above the branch studies, so that nothing below imports them.
"""

from __future__ import annotations

import functools

from . import solver as sv


@functools.wraps(sv.solve)
def solve(constraint: str = "area", cs=0, r0=0.5, dps: int = 30, *, branch: str = "sphere",
          **options):
    if branch in sv.BRANCHES:
        return sv.solve(constraint, cs, r0, dps, branch=branch, **options)
    from .branches import named  # lazy: see the module docstring

    named.parse(branch)  # a name of no curve is an InputError before any work
    return named.solve_named(constraint, cs, r0, dps, branch, **options)


__all__ = ["solve"]
