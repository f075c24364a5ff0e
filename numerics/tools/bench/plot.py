"""The benchmark's figure: error against run time, log-log (matplotlib, imported here
only: the benchmark itself runs without it)."""

from __future__ import annotations


def plot(report, path) -> bool:
    """Error against time, log-log, one curve per method and scene (needs matplotlib)."""
    try:  # matplotlib is the optional extra [plot]: imported when a figure is drawn
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.lines import Line2D
    except ImportError:
        return False
    fig, ax = plt.subplots(figsize=(7, 4.8))
    series = {}
    for r in report["rows"]:
        if r["ok"] and r["error"] > 0:
            series.setdefault((r["scene"], r["method"]), []).append((r["seconds"], r["error"]))
    methods = sorted({m for _, m in series})
    scenes = sorted({sc for sc, _ in series})
    colors = {m: f"C{i}" for i, m in enumerate(methods)}  # colour: method
    markers = dict(zip(scenes, "osD^v<>"))  # marker: scene
    for (scene, method), pts in sorted(series.items()):
        pts.sort()
        ax.loglog([p[0] for p in pts], [p[1] for p in pts], "-", marker=markers[scene],
                  color=colors[method], alpha=0.85)
    handles = [Line2D([], [], color=colors[m], label=m) for m in methods] + \
        [Line2D([], [], color="k", marker=markers[sc], ls="", label=sc) for sc in scenes]
    ax.legend(handles=handles, fontsize=7, ncol=2)
    ax.set_xlabel("wall time per solve [s]")
    ax.set_ylabel("max relative error")
    ax.set_title("error against run time (colour: method; marker: scene)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return True
