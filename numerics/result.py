"""The one result type of a solve, its termination messages, and its error."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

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

    @property
    def converged(self) -> bool:
        return self.success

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
