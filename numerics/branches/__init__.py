"""Branch studies: the curves of shapes through the sphere, their folds, events and
energy crossings, refined at the working precision, and the limit shapes.

Modules, lowest first: ``points`` (a traced point and its quantities),
``refine`` (folds, events, crossings at the working precision), ``trace``
(the continuation runs and what is found along them), ``limit_shapes`` (the
family with closed necks), ``fold_curves`` (folds continued in c_s, their
turning points), ``turning`` (those turning points at the working precision),
``event_curves`` (energy crossings and self-contacts continued in c_s), ``store``
(traces on disk; ``fold_map``, ``event_map``).  The names below are
the public face (``from numerics import branches``; ``branches.traced_json``).
"""

from . import deflation, event_curves, fold_curves, limit_shapes, refine, turning
from .named import event_map  # studies.event_map, and the isolas' crossings
from .points import (
    DEFAULT_DISC_GAP,
    DEFAULT_NECK_THRESHOLD,
    DEFAULT_R_MIN,
    DEFAULT_TRACE,
    ISOLA_RUN,
    QUANTITY_KEYS,
    TRACE_DS_MAX,
    Branch,
    BranchPoint,
    BranchSet,
    Kind,
    TraceOptions,
    curves_of,
    monotone_pieces,
    monotone_ranges,
    pieces,
    point_quantities,
    profile_features,
    run_label,
    runs_of,
    solve_between,
)
from .store import RunCache, cache_key, shared_runs, traced_json
from .studies import (
    SEARCH_TOP,
    deflation_search,
    fold_curves_from,
    fold_map,
    limit_families,
    search_grid,
)
from .trace import (
    CLOSURE_SAFETY_DIGITS,
    MC_START,
    came_back,
    closure_digits,
    find_events,
    gaps,
    trace_branches,
    trace_run,
    until_closed,
)

__all__ = [
    "DEFAULT_DISC_GAP", "DEFAULT_NECK_THRESHOLD", "DEFAULT_R_MIN", "QUANTITY_KEYS",
    "TRACE_DS_MAX", "TraceOptions", "DEFAULT_TRACE", "ISOLA_RUN",
    "Branch", "BranchPoint", "BranchSet", "Kind", "point_quantities",
    "profile_features", "solve_between", "run_label", "runs_of", "curves_of",
    "monotone_pieces", "monotone_ranges", "RunCache", "cache_key", "shared_runs",
    "traced_json", "CLOSURE_SAFETY_DIGITS", "MC_START", "closure_digits", "find_events",
    "gaps", "pieces", "trace_branches", "trace_run", "came_back", "until_closed",
    "limit_shapes", "refine",
    "fold_curves", "fold_map", "event_map", "event_curves", "turning", "fold_curves_from",
    "limit_families",
    "deflation", "deflation_search", "search_grid", "SEARCH_TOP",
]
