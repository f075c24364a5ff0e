"""The one result type of a solve, its termination messages, and its error."""

from __future__ import annotations

import html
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
    "not_on_branch": "the named branch has no traced piece at this r0 (the message lists "
                     "the pieces that have one).",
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


# What each quantity is (lengths in units of R_S, the radius of the undeformed sphere:
# of equal area at fixed area, of equal volume at fixed volume; energies in k_B).
QUANTITY_MEANING = {
    "theta_dot0": "dTheta/dl at the ring (l: arclength from the equator); 1 for the sphere",
    "theta_ddot0": "d^2 Theta/dl^2 at the ring; phi0 = -2 theta_ddot0 is its force per length",
    "mu": "tension mu = R_S^2 sigma/k_B, the multiplier of the area (0 at fixed volume)",
    "p": "pressure p = R_S^3 P/k_B, the multiplier of the volume (0 at fixed area)",
    "ell_p": "arclength l_p from the equator to the pole; pi/2 for the sphere",
    "area": "a = A/(4 pi R_S^2); 1 at fixed area",
    "volume": "v = V/(4 pi R_S^3/3); 1 at fixed volume",
    "total_mean_curvature": "m = M/(8 pi R_S); 1 for the sphere",
    "energy": "h_B = H_B/(8 pi k_B); (1 - c_s/2)^2 for the sphere",
    "force": "f0 = R_S F/k_B = -4 pi r0 theta_ddot0, the ring's total force (< 0 constricts)",
    "force_scaling": "f0 from the scaling relation (Eq. eq:phif0); agrees with force",
    "z_pole": "height of the pole above the ring's plane (< 0: the poles have crossed)",
    "c_pole": "curvature dTheta/dl at the pole; 1 for the sphere",
}


def format_number(v, digits: int) -> str:
    """A real as text with ``digits`` significant digits (a float or int: its repr)."""
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return repr(v)
    if mpmath.isnan(v):
        return "nan"
    return mpmath.nstr(v, digits, strip_zeros=False, min_fixed=-4, max_fixed=6)


@dataclass(frozen=True)
class Shape:
    """A computed equilibrium shape (one point of a branch; ``branch`` says which).

    The real quantities are mpmath numbers rounded to ``dps`` digits (computed at
    ``working_dps``); ``correct_digits`` says how many agree with an independent solve
    at higher precision, ``residuals`` the checks it passed, ``notes`` what a reader
    must know (e.g. past self-contact the profile self-intersects).  Quantities (units:
    the sphere radius R_S, the bending rigidity k_B): theta_dot0, theta_ddot0 (the first
    two derivatives of Theta at the ring), mu or p (the multiplier of the constraint),
    ell_p (the pole's arclength), area, volume, total_mean_curvature (a, v, m: 1 for
    the sphere), energy (h_B, 1 for the sphere), force and force_scaling (the ring
    force f0 by its two expressions), z_pole, c_pole (the pole's curvature).

    ``profile(ell)`` is the state at arclength ell (``numerics.profile``:
    ``ProfileState`` with fields r, z, Theta, P_Theta, P_R, area, volume,
    mean_curvature, energy); ``profile.quantities(ell)`` adds kappa = k - c_s, the mean
    curvature k and the energy density kappa^2 / 2; ``profile.sample(n)`` gives numpy
    arrays, ``profile.outline(n)`` the closed outline.  ``to_dict()`` / ``to_json()``:
    the keys of ``ringvesicle solve --json``; ``plot(ax=None)`` draws it (matplotlib).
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

    def __repr__(self) -> str:
        which = "area" if self.constraint == "area" else "volume"
        head = f"Shape(fixed {which}, c_s = {self.cs}, r0 = {self.r0}, dps {self.dps}: "
        if not self.success:
            return head + f"{self.status}: {self.message})"
        cd = self.correct_digits
        checked = "not checked" if cd != cd else f"{cd:.1f} digits checked"
        lam = ("mu", self.mu) if self.constraint == "area" else ("p", self.p)
        vals = ", ".join(f"{k} = {format_number(v, 10)}" for k, v in (
            ("theta_dot0", self.theta_dot0), lam, ("energy", self.energy),
            ("force", self.force)))
        notes = len(self.notes)
        return (head + f"{self.status}, {checked}; {vals}"
                + (f"; {notes} note{'s' if notes > 1 else ''}" if notes else "") + ")")

    def _repr_html_(self) -> str:
        """A small table for Jupyter: inputs, status, the quantities, residuals, notes."""
        d = self.to_dict()
        esc = html.escape
        rows = [(k, d[k]) for k in ("constraint", "cs", "r0", "dps", "branch", "status",
                                    "correct_digits", "working_dps", "seconds")]
        rows += [(k, d[k]) for k in QUANTITY_KEYS]
        rows += [(f"residual {k}", v) for k, v in d["residuals"].items()]
        body = "".join(f"<tr><td>{esc(str(k))}</td><td><code>{esc(str(v))}</code></td></tr>"
                       for k, v in rows)
        notes = "".join(f"<li>{esc(n)}</li>" for n in self.notes) or "<li>none</li>"
        return (f"<div><b>{esc(repr(self))}</b><table>{body}</table>"
                f"<p>notes:</p><ul>{notes}</ul></div>")

    def plot(self, ax=None, **kwargs):
        """Draw the shape as the paper's figures do: the meridian in four quadrants
        coloured by the energy density (k - c_s)^2 / 2, the ring as two red dots, equal
        aspect (``numerics.drawing.draw_shape``; needs matplotlib).  Returns the axes."""
        # plotting sits on top of the library (numerics.drawing); this is the one call down
        # into it from the core, lazy (import-linter: an ignored import, pyproject.toml)
        from . import drawing

        return drawing.draw_shape(self, ax, **kwargs)

    def stability(self, m_max: int = 2, **kwargs):
        """The spectrum of the second variation about this shape per (m, parity), its
        index and whether it is stable (``numerics.stability.stability``)."""
        from . import stability  # a layer above (import-linter: an ignored import)

        return stability.stability(self, m_max, **kwargs)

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
