"""The one result type of a solve, its termination messages, and its error."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import mpmath

# One table of termination messages: status -> message.
MESSAGES = {
    "converged": "Newton converged; residuals below the working precision.",
    "not_converged": "Newton did not converge to the requested digits.",
    "max_iterations": "Newton reached its iteration limit before converging.",
    "line_search_failed": "Newton's damped step could not reduce the residual.",
    "singular_jacobian": "the shooting Jacobian is singular at this precision.",
    "integration_failed": "an integration failed (the shape left the finite range).",
    "continuation_failed": "the double-precision continuation from the sphere did not "
                           "reach r0.",
    "residual_check_failed": "Newton stopped, but the residual checks fail at the "
                             "claimed precision.",
    "digits_short": "converged, but fewer correct digits than requested (see correct_digits).",
}


# The checks every converged result passes (``Shape.residuals``), in a fixed order.
RESIDUAL_NAMES = ("matching", "constraint", "hamiltonian_equator", "hamiltonian_nodes",
                  "force_agreement")
# The real quantities of a shape, in the order the command line prints them.
QUANTITY_KEYS = ("theta_dot0", "theta_ddot0", "mu", "p", "ell_p", "area", "volume",
                 "total_mean_curvature", "energy", "force", "force_scaling", "z_pole", "c_pole")


def format_number(v, digits: int) -> str:
    """A real as text with ``digits`` significant digits (a float or int: its repr)."""
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return repr(v)
    if mpmath.isnan(v):
        return "nan"
    return mpmath.nstr(v, digits, strip_zeros=False, min_fixed=-4, max_fixed=6)


@dataclass(frozen=True)
class Shape:
    """A computed equilibrium shape (one point of the primary branch).

    Numbers are mpmath mpf at the working precision (``working_dps``);
    ``correct_digits`` says how many of them agree with a solve at higher
    precision.  ``profile(ell)`` returns the state (r, z, Theta, P_Theta,
    P_R, area, volume, mean curvature, energy, integrated from the equator)
    at arclength ``ell``; ``profile_quantities(ell)`` adds kappa and the
    bending energy density.
    """

    constraint: str
    cs: Any
    r0: Any
    dps: int
    working_dps: int
    theta_dot0: Any
    theta_ddot0: Any
    mu: Any
    p: Any
    ell_p: Any
    area: Any
    volume: Any
    total_mean_curvature: Any
    energy: Any
    force: Any
    force_scaling: Any
    z_pole: Any
    c_pole: Any
    residuals: dict
    correct_digits: float
    seconds: float
    status: str
    message: str
    success: bool
    first_passage: bool
    folds_before: int
    n_nodes: int
    unknowns: tuple
    profile: Any = field(repr=False, compare=False, default=None)
    notes: tuple = ()
    branch: str = "sphere"

    @property
    def converged(self) -> bool:
        return self.success

    def to_dict(self) -> dict:
        """The keys and values of ``ringvesicle solve --json``: reals as strings with
        ``dps`` significant digits, residuals to 4, notes as a list."""
        d = self.dps
        out = {"constraint": self.constraint, "cs": str(self.cs), "r0": str(self.r0),
               "dps": self.dps, "converged": bool(self.success)}
        for k in QUANTITY_KEYS:
            out[k] = format_number(getattr(self, k), d)
        out["seconds"] = f"{self.seconds:.3f}"
        out["status"] = self.status
        out["message"] = self.message
        cd = self.correct_digits
        out["correct_digits"] = None if (cd != cd) else f"{cd:.1f}"
        out["working_dps"] = self.working_dps
        out["residuals"] = {k: f"{v:.3e}" for k, v in self.residuals.items()}
        out["branch"] = self.branch
        out["folds_before"] = self.folds_before
        out["first_passage"] = self.first_passage
        out["notes"] = list(self.notes)
        return out

    def to_json(self, indent: int | None = 1) -> str:
        """``to_dict()`` as JSON text (what ``ringvesicle solve --json`` prints)."""
        return json.dumps(self.to_dict(), indent=indent)

    def summary(self) -> dict:
        keys = ("constraint", "cs", "r0", "dps", "converged", "theta_dot0", "theta_ddot0",
                "mu", "p", "ell_p", "area", "volume", "total_mean_curvature", "energy",
                "force", "force_scaling", "z_pole", "seconds")
        return {k: getattr(self, k) for k in keys}


class ShootingError(ArithmeticError):
    """A solve that did not converge; ``.result`` holds the failed Shape."""

    def __init__(self, result: Shape):
        self.result = result
        super().__init__(f"{result.status}: {result.message}")
