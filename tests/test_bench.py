"""The benchmark's smoke version: structure, errors fall with dps, the peers ran."""

import json

import pytest

from numerics import cli


@pytest.fixture(scope="module")
def quick_report():
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = cli.main(["bench", "--quick", "--json"])
    assert rc == 0
    return json.loads(buf.getvalue())


def test_report_structure(quick_report):
    rows = quick_report["rows"]
    assert rows
    for r in rows:
        for k in ("scene", "method", "dps", "error", "seconds"):
            assert k in r
    assert quick_report["machine"]["cpus"] >= 1
    assert any("heyoka" in n for n in quick_report["notes"]) or any(
        r["method"] == "heyoka" for r in rows)


def test_error_falls_as_dps_rises(quick_report):
    ours = sorted((r["dps"], r["error"]) for r in quick_report["rows"]
                  if r["method"] == "taylor-mp" and r["ok"])
    assert len(ours) >= 2
    (d1, e1), (d2, e2) = ours[0], ours[-1]
    assert d2 > d1 and e2 < e1 * 10.0 ** (-(d2 - d1) + 3)
    for d, e in ours:
        assert e < 10.0 ** (-d + 1)  # at least the digits asked, within one


def test_peers_ran(quick_report):
    ran = {r["method"] for r in quick_report["rows"] if r["ok"]}
    assert {"taylor-mp", "odefun-mp", "dop853", "radau", "solve_bvp"} <= ran
    for r in quick_report["rows"]:
        if r["method"] in ("dop853", "radau", "solve_bvp") and r["ok"]:
            assert 1e-16 < r["error"] < 1e-8  # double precision: good, but not better
    summary = quick_report["summary"]
    assert any(s["fastest"] == "taylor-mp" and "dop853" in s["cannot_reach"] for s in summary)


def test_heyoka_peer_when_installed():
    pytest.importorskip("heyoka")
    from numerics.tools import bench

    start = bench.start_point("area", 0.0, "0.5")
    vals = bench._values(bench.run_heyoka("area", 0.0, "0.5", start))
    ref = bench.reference("area-0.5", 30)
    assert bench._rel_error(vals, ref) < 1e-12


def test_the_neck_variable_only_on_the_taylor_tape():
    """The equator segment of a small neck runs in the logarithmic variable on the
    Taylor integrator only: the odefun baseline (the same backend class, another
    integrator) keeps the arc length -- it broke when it did not."""
    import mpmath

    from numerics import backends as bk
    from numerics import shooting as sh
    from numerics.taylor import TaylorIntegrator
    from numerics.tools.bench.peers import OdefunIntegrator

    ctx = mpmath.MPContext()
    ctx.dps = 30
    layout = sh.Layout((0.8583, 1.6093), 0.01)
    for integrator, want in ((TaylorIntegrator(ctx), ctx.mpf("1e-3")),
                             (OdefunIntegrator(ctx), None)):
        system = sh.ShootingSystem(bk.MPBackend(ctx, integrator), "area", ctx.zero,
                                   ctx.mpf("1e-3"), layout)
        assert system.neck("eq") == want
        assert system.neck("pole") is None
