"""``ringvesicle bench``: error against run time beside the peers, and stability.

``peers`` (the other integrators on the same shooting problem), ``report``
(the measurement: scenes, references, errors, times, the summary table),
``stability`` (stiff and extreme cases, growth exponents), ``plot`` (the
figure; matplotlib only there).
"""

from .peers import (
    PEER_TOL_DIGITS,
    heyoka_available,
    run_heyoka,
    run_odefun,
    run_scipy_shooting,
    run_solve_bvp,
    start_point,
)
from .plot import plot
from .report import (  # noqa: F401  (the error measure, tested)
    FULL_DPS,
    MP_METHODS,
    QUANTITIES,
    QUICK,
    SCENES,
    Row,
    _rel_error,
    _values,
    machine,
    reference,
    render_table,
    run,
    run_before,
    summary,
)
from .stability import growth_exponents, render_stability, stability, stability_cases

__all__ = [
    "PEER_TOL_DIGITS", "heyoka_available", "run_heyoka", "run_odefun", "run_scipy_shooting",
    "run_solve_bvp", "start_point", "plot", "FULL_DPS", "MP_METHODS", "QUANTITIES", "QUICK",
    "SCENES", "Row", "machine", "reference", "render_table", "run", "run_before", "summary",
    "growth_exponents", "render_stability", "stability", "stability_cases",
]
