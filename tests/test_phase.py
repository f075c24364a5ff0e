"""The phase map over (c_s, r0) (numerics/branches/phase.py): counts and lowest-energy pieces
per column, the isola found from the fold curves, the grid check."""

import json
import subprocess
import sys

import pytest

from numerics import branches
from numerics.branches import phase, refine

MAP_ARGS = ("area", 2.6, 2.8)
MAP_OPTIONS = {"step": 0.1, "points": 60}


@pytest.fixture(scope="module")
def map_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("phase")


@pytest.fixture(scope="module")
def area_map(map_cache):
    return phase.phase_map(*MAP_ARGS, **MAP_OPTIONS, cache_dir=map_cache)


def _without_times(data):
    """The map without its timings (``seconds`` of the map and of each column)."""
    out = {k: v for k, v in data.items() if k != "seconds"}
    out["columns"] = [{k: v for k, v in c.items() if k != "seconds"} for c in data["columns"]]
    return out


def test_grid_check_every_column_has_the_folds_of_the_fold_curves(area_map):
    """The traced columns (on every curve found) and the continued fold curves agree: each
    fold traced lies on a fold curve and each crossing of a fold curve was traced."""
    assert area_map["grid_check"] == {"columns": 3, "agree": 3}
    assert not area_map["failed_columns"]
    # the fold curves are followed 0.2 beyond the range: the merger and the cusp
    kinds = [(t["kind"], round(t["cs"], 5)) for t in area_map["turning_points"]]
    assert kinds == [("branch point", 2.73013), ("cusp", 2.82741)], kinds


def test_the_fold_curves_give_the_table_folds_at_cs_2_75(area_map, shared_trace):
    """Table I's column c_s = 2.75 lies on the map: the fold curves cross it at the four
    folds of the traced curves there (located from the trace independently)."""
    from numerics.branches import fold_curves as fc

    (col,) = area_map["paper_columns"]
    assert col["cs"] == 2.75 and len(col["folds"]) == 4
    bs = shared_trace("area", 2.75)
    traced = sorted(fc.locate_fold("area", 2.75, bs.all_points[f["index"]]).r0
                    for f in bs.folds)
    assert max(abs(a - b) for a, b in zip(col["folds"], traced)) < 1e-10


def test_the_isola_is_counted_and_holds_the_lowest_energy_at_cs_2_6(area_map):
    """c_s = 2.6: the sphere's curve has no fold, the isola (traced from the fold curves'
    crossings) adds two shapes between its folds, and its lower piece has the lowest h_B
    for r0 in about (0.47, 0.60)."""
    col = area_map["columns"][0]
    assert col["cs"] == 2.6 and col["curves_from_folds"] == 1
    assert col["folds_traced"] and len(col["folds_of_fold_curves"]) == 2
    r0s = area_map["r0"]
    isola_low = [r for r, name in zip(r0s, col["lowest"]) if name.startswith("isola")]
    assert isola_low and 0.44 < min(isola_low) < 0.5 and 0.57 < max(isola_low) < 0.63
    inside = [n for r, n in zip(r0s, col["counts"]) if 0.45 < r < 1.05]
    assert set(inside) == {3}
    assert set(n for r, n in zip(r0s, col["counts"]) if r < 0.38 or r > 1.15) == {1}


@pytest.mark.slow  # 44 s
def test_isola_energy_below_the_sphere_curve_at_working_precision(shared_trace):
    """The claim behind the label, checked at 20 and 30 digits: at c_s = 2.6, r0 = 0.5 the
    isola's lower shape has h_B = 0.1215164111940, the sphere's curve 0.1286533712324
    (measured), and the isola shape does not touch itself."""
    from numerics import shooting as sh
    from numerics.branches import fold_curves as fc

    start = shared_trace("area", 3.0)
    curves = [fc.follow_fold("area", fc.locate_fold("area", 3.0, start.all_points[f["index"]]),
                             -1.0, cs_min=2.5, cs_max=3.5) for f in start.folds]
    seeds = phase._crossings_of(curves, 2.6, "area")
    r0, x, nodes, s0 = max(seeds)
    run = branches.trace_run("area", 2.6, -1, start=(r0, x, sh.Layout(tuple(nodes), s0)),
                             label="isola", options=branches.ISOLA_RUN)
    pts, closed = branches.until_closed(run.points)
    assert closed
    assert min(p.q["z_contact"] for p in pts) > 0  # no self-contact along the isola
    main = branches.trace_branches("area", 2.6, refine=False).all_points
    h = {}
    for name, P in (("isola", pts), ("sphere", main)):
        for a, b in branches.pieces(P) or [(0, len(P) - 1)]:
            if min(P[a].r0, P[b].r0) <= 0.5 <= max(P[a].r0, P[b].r0):
                vals = [refine.solve_at("area", 2.6, d, P, (a, b), 0.5, {})[1]["energy"]
                        for d in (20, 30)]
                assert abs(vals[0] - vals[1]) < 1e-18
                h.setdefault(name, []).append(float(vals[1]))
    assert len(h["isola"]) == 2 and len(h["sphere"]) == 1
    assert min(h["isola"]) < h["sphere"][0] - 5e-3
    assert abs(min(h["isola"]) - 0.1215164111940) < 1e-12
    assert abs(h["sphere"][0] - 0.1286533712324) < 1e-12


def test_phase_command_line(tmp_path, area_map, map_cache):
    """``ringvesicle phase`` prints the library's map (on the module's run cache: the
    column traces are read back, the fold curves and the columns computed again) and
    draws it; a reversed range is one line naming the option."""
    bad = subprocess.run([sys.executable, "-m", "numerics.cli", "phase", "--constraint",
                          "area", "--cs-from", "3", "--cs-to", "2"], capture_output=True,
                         text=True)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "cs-to" in bad.stderr
    constraint, lo, hi = MAP_ARGS
    run = subprocess.run([sys.executable, "-m", "numerics.cli", "phase", "--constraint",
                          constraint, "--cs-from", str(lo), "--cs-to", str(hi), "--cs-step",
                          str(MAP_OPTIONS["step"]), "--points", str(MAP_OPTIONS["points"]),
                          "--json", "--cache", str(map_cache), "--plot",
                          str(tmp_path / "p.png")], capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    assert _without_times(json.loads(run.stdout)) == _without_times(area_map)
    assert (tmp_path / "p.png").stat().st_size > 10_000


def test_shapes_traced_twice_count_once():
    """Two curves on the same shapes (equal h_B) count once, under the sphere's label;
    distinct shapes stay distinct."""
    cand = [(0.30, "neck:2", 2.24), (0.30 + 2e-6, "sphere:0", 2.2401), (0.25, "isola:1", 1.0)]
    assert [c[1] for c in phase._distinct(cand)] == ["sphere:0", "isola:1"]
    # equal energy, different shapes (a crossing): both stay
    assert len(phase._distinct([(0.30, "sphere:0", 2.24), (0.30, "neck:0", 0.46)])) == 2
    assert len(phase._distinct([(0.30, "sphere:0", 2.24), (0.31, "neck:0", 2.24)])) == 2


@pytest.mark.slow  # ~2 min
def test_the_lowest_piece_changes_only_on_event_or_fold_curves(map_cache):
    """With ``events=True`` the map's energy crossings are continued curves.  In every
    column, each change of the lowest piece between two neighbouring r0 of the grid (read
    off the traced pieces by interpolation) lies on a crossing curve, a fold curve, or a
    self-contact curve passing between them (one grid spacing of slack): the grid and the
    continued curves agree.  (The crossings start at c_s = 2.8, where the sphere's curve
    has its folds, and reach 2.6 through the branch point as crossings with the isola.)"""
    data = phase.phase_map(*MAP_ARGS, **MAP_OPTIONS, cache_dir=map_cache, events=True)
    assert data["event_curves"], "no event curves"
    curves = [(c["cs"], c["r0"]) for c in data["event_curves"] + data["fold_curves"]]
    assert _changes_lie_on(data, "lowest", curves) >= 3


@pytest.mark.slow  # ~1 min
def test_the_isolas_crossings_are_curves_on_the_map(tmp_path):
    """Fixed area, c_s = 2.55 .. 2.8: the columns below the branch point 2.7301345 (where
    the isola joins the sphere's curve) trace the isola from the fold curves' folds, and
    its crossings with the sphere's curve start event curves there (``column_unit``'s
    "isola_starts"; before, the map's crossing curves started only at 2.75, on the
    sphere's curve).  They merge at c_s = 2.578245029643, the turn ``events`` finds from
    c_s = 2.75 and from the isola at 2.6, to 1e-9; each change of the lowest piece lies on
    one of the map's curves."""
    data = phase.phase_map("area", 2.55, 2.8, step=0.05, points=40, cache_dir=tmp_path,
                           events=True)
    assert all("isola_starts" not in c for c in data["columns"])
    crossings = [c for c in data["event_curves"] if c["kind"] == "crossing" and c["cs"]]
    assert any(c["cs"][0] < 2.73 for c in crossings), [c["cs"][:1] for c in crossings]
    merges = [m for m in data["event_meetings"] if m["kind"] == "crossings merge"]
    assert merges and all(abs(m["cs"] - 2.578245029643) < 1e-9 for m in merges), merges
    curves = [(c["cs"], c["r0"]) for c in data["event_curves"] + data["fold_curves"]]
    assert _changes_lie_on(data, "lowest", curves) >= 2


def _changes_lie_on(data, key, curves) -> int:
    """How often a column's ``key`` (per grid r0) changes between two neighbouring r0,
    each change asserted to lie within one grid spacing of a curve (c_s, r0 polyline,
    interpolated at the column's c_s) passing there."""
    r0s = data["r0"]
    dr = r0s[1] - r0s[0]
    changes = 0
    for col in data["columns"]:
        cs, vals = col["cs"], col[key]
        at = []
        for c_cs, c_r0 in curves:
            for (ca, ra), (cb, rb) in zip(zip(c_cs, c_r0), zip(c_cs[1:], c_r0[1:])):
                if (ca - cs) * (cb - cs) <= 0 and ca != cb:
                    at.append(ra + (rb - ra) * (cs - ca) / (cb - ca))
        for i in range(len(vals) - 1):
            if vals[i] != vals[i + 1]:
                changes += 1
                assert any(r0s[i] - dr <= r <= r0s[i + 1] + dr for r in at), \
                    (cs, r0s[i], vals[i], vals[i + 1], sorted(at))
    return changes


def _mark_against_a_solve(cs, mark):
    """The mark's index against the second variation of the first-passage ``solve`` at the
    mark's r0 (another path to the shape: the sphere's curve continued to r0, not the
    traced point re-solved)."""
    import numerics as rv
    from numerics import stability as st

    shape = rv.solve("area", cs, repr(mark["r0"]), 20, check_digits=False)
    s = st.stability(shape, phase.MARK_M_MAX, max_degree=phase.MARK_MAX_DEGREE, count=1)
    return s.index if s.stable is not None else None


def test_stability_marks_agree_with_a_solve(area_map, map_cache):
    """``phase --stability``: a column's marks (the lowest piece's traced point nearest
    each grid r0, re-solved) give the index of the shape ``solve`` finds there; at
    c_s = 2.7 the stretched shapes are stable and the constricted one at 0.8 slides (odd
    m = 0: the membrane through the ring)."""
    col = phase.column_unit("area", 2.7, [0.8, 1.2], [], map_cache, stability_every=1)
    marks = col["stability"]
    assert [m["piece"] for m in marks] == ["sphere:0", "sphere:0"]
    assert [m["index"] for m in marks] == [1, 0] and marks[0]["negative"] == ["m = 0 odd"]
    for m in marks:
        assert abs(m["r0"] - {0: 0.8, 1: 1.2}[marks.index(m)]) < 0.05
        assert _mark_against_a_solve(2.7, m) == m["index"]


@pytest.mark.slow  # ~40 s: a column trace of its own
def test_stability_marks_follow_the_symmetry_breaking_scan(tmp_path):
    """At c_s = 2 the marks change where the scan of the odd eigenvalue along the first
    passage found its zeros (docs/stability.md: 0.2318 and 0.4432 zero-force crossings,
    the pitchfork 0.6124, the sphere 1): index 0, 3 (odd m = 0 and the tilts), 0, 1, 0."""
    col = phase.column_unit("area", 2.0, [0.15, 0.35, 0.52, 0.8, 1.2], [], tmp_path,
                            stability_every=1)
    assert [m["index"] for m in col["stability"]] == [0, 3, 0, 1, 0]


@pytest.mark.slow  # ~1 min
def test_the_count_changes_on_fold_or_closing_neck_curves(tmp_path):
    """Over c_s = 2.95 .. 3.05 (fixed area) the number of smooth equilibria a column finds
    changes between two neighbouring grid r0 only where a fold curve or a continued
    closing-neck curve passes between them (one grid spacing of slack): there a smooth
    branch ends on the limit-shape family, and the grid (per column) and the curves
    (continued in c_s) are two constructions that agree.  Inside the closing necks'
    parabola the count is one lower."""
    data = phase.phase_map("area", 2.95, 3.05, step=0.05, points=40, cache_dir=tmp_path,
                           events=True)
    curves = [(c["cs"], c["r0"]) for c in data["fold_curves"]] + [
        (c["cs"], c["r0"]) for c in data["event_curves"] if c["kind"] == "closing_neck"]
    assert any(c["kind"] == "closing_neck" for c in data["event_curves"])
    # two a column on the fold curves, and the parabola's
    assert _changes_lie_on(data, "counts", curves) >= 8
