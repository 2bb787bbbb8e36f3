"""Fig. 5's report: grasp quality against the start's distance from the grasp position, with
(a) and without (b) pretrained weights (the paper: the pretrained network works over a wider range)."""

from __future__ import annotations

from sim.experiments.grasp_quality import GRADED, attempts, failures, levels, median_mm, stacked, within
from sim.experiments.report import Context
from sim.experiments.weights import FINE_TUNE_LR, PRETRAINED_FROM

PANELS = (("pretrained", "(a) pretrained"), ("full", "(b) without pretrained weights"))
TRAINED_RANGE_CM = 5.0  # the data's range (kejia collect --radius 0.05)


def by_distance(rows: list[dict]) -> dict[float, list[dict]]:
    out: dict[float, list[dict]] = {}
    for a in rows:
        d = round(float(a["params"].get("start_m", 0.0)) * 100, 1)
        out.setdefault(d, []).append(a)
    return dict(sorted(out.items()))


def report(records: list[dict], ctx: Context) -> list[str]:
    rows = attempts(records)
    targets = sorted({a["target"] for a in rows if a.get("target")})
    methods = [m for m, _ in PANELS if any(a["method"] == m for a in rows)]
    lines = [GRADED, "",
             f"The {', '.join(targets)}; the hand started exactly d cm from the grasp position (in front of it, in a "
             f"random direction), the gripper camera's mount changed for every attempt. The data's range is "
             f"{TRAINED_RANGE_CM:.0f} cm (in front) and 3.5 cm (across the approach). Without pretraining: the shipped "
             f"weights (3000 pictures, from scratch). Pretrained: the {PRETRAINED_FROM}'s shipped weights fine-tuned "
             f"on the same 3000 pictures at a learning rate of {FINE_TUNE_LR:g} (the paper's 1e-6 leaves Adam's "
             "weights where they were in the two minutes of training here).", "",
             "| start distance | " + " | ".join(dict(PANELS)[m] for m in methods) + " |",
             "|---|" + "---|" * len(methods)]
    panels = {m: by_distance([a for a in rows if a["method"] == m]) for m in methods}
    distances = sorted({d for p in panels.values() for d in p})
    for d in distances:
        cells = []
        for m in methods:
            g = panels[m].get(d, [])
            c = levels(g)
            cells.append(f"{within(g)}/{len(g)} within 5 mm ({c['perfect']} perfect; median {median_mm(g, 'distance_mm')} mm)"
                         if g else "-")
        lines.append(f"| {d:g} cm | " + " | ".join(cells) + " |")
    for m in methods:
        inside = [a for d, g in panels[m].items() if d <= TRAINED_RANGE_CM for a in g]
        outside = [a for d, g in panels[m].items() if d > TRAINED_RANGE_CM for a in g]
        guarded = sum(bool(a.get("guard")) for a in outside)
        lines += ["", f"{dict(PANELS)[m]}: within the trained range {within(inside)}/{len(inside)} within 5 mm, "
                      f"beyond it {within(outside)}/{len(outside)}; of the attempts beyond it, {guarded} ended by the "
                      "confidence guard handing back to planning (most: the hand wandered 6 cm sideways, the guard's "
                      "bound on the trained range)."]
    lines += [""] + failures(rows, records)
    _plot(panels, distances, ctx)
    lines += ["", f"![grasp quality against the start's distance]({ctx.picture.name})"]
    return lines


def _plot(panels: dict[str, dict[float, list[dict]]], distances: list[float], ctx: Context) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, axes = plt.subplots(1, len(panels), figsize=(5.0 * len(panels), 3.8), dpi=110, squeeze=False, sharey=True)
    for ax, (m, groups) in zip(axes[0], panels.items(), strict=True):
        x = np.arange(len(distances))
        stacked(ax, x, [groups.get(d, []) for d in distances], 0.7, labels=ax is axes[0][0])
        ax.set_xticks(x, [f"{d:g}" for d in distances])
        ax.axvline(next((i for i, d in enumerate(distances) if d > TRAINED_RANGE_CM), len(distances)) - 0.5,
                   color="0.3", ls="--", lw=1)
        ax.set_xlabel("start distance (cm); dashed: the data's range")
        ax.set_title(dict(PANELS)[m], fontsize=10)
        ax.set_ylim(0, 1.0)
    axes[0][0].set_ylabel("share of attempts")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="center right")
    fig.suptitle("Fig. 5 in the simulated kitchen" + (" (quick form)" if ctx.quick else ""), fontsize=10)
    fig.tight_layout(rect=(0.0, 0.0, 0.87, 1.0))
    fig.savefig(ctx.picture)
    plt.close(fig)
