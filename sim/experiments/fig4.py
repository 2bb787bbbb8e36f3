"""Fig. 4's report: grasp quality against the number of training pictures (the paper: high
feasibility at 3000 pictures)."""

from __future__ import annotations

from kejia_bt.eval.report import wilson
from sim.experiments.grasp_quality import (
    GRADED,
    LEVEL_NAMES,
    attempts,
    failures,
    finish,
    levels,
    median_mm,
    stacked,
    within,
)
from sim.experiments.report import Context

FULL_IMAGES = 3000  # the full method's (the shipped weights') pictures


def by_images(rows: list[dict]) -> dict[int, list[dict]]:
    """The attempts by the number of pictures their weights were trained on (their provenance)."""
    out: dict[int, list[dict]] = {}
    for a in rows:
        out.setdefault(int(a.get("images") or 0), []).append(a)
    return dict(sorted(out.items()))


def report(records: list[dict], ctx: Context) -> list[str]:
    rows = attempts(records)
    groups = by_images(rows)
    targets = sorted({a["target"] for a in rows if a.get("target")})
    full_n = FULL_IMAGES if FULL_IMAGES in groups else max(groups, default=0)  # the full method's (the shipped weights)
    full = groups.get(full_n, [])
    reference = within(full) / len(full) if full else 0.0
    lines = [GRADED, "",
             f"The {', '.join(targets)}; the hand started uniformly within 5 cm of the grasp position (in front of it, "
             "at most 3.5 cm off its axis), the gripper camera's mount changed for every attempt. Every point's weights "
             "are trained alike (kejia train's defaults, the same seed, as many pictures shown as the full method's 30 "
             "epochs of 3000: `--epochs` 90000/N, at least 30, with a time limit that does not cut it short) on the first "
             "N pictures of "
             "one collection (`kejia collect bottle --images 5000 --seed 0`; 3000: the shipped weights, the same "
             "pictures).", "",
             "| pictures | perfect | good | not bad | pass | fail | within 5 mm (95 % interval) | median distance, mm "
             "| validation accuracy | pictures shown in training |", "|---|---|---|---|---|---|---|---|---|---|"]
    for n, g in groups.items():
        c = levels(g)
        lo, hi = wilson(within(g), len(g))
        val = sorted({a.get("val_accuracy") for a in g if a.get("val_accuracy") is not None})
        lines.append(f"| {n} | " + " | ".join(str(c[k]) for k in LEVEL_NAMES) + f" | **{within(g)}/{len(g)}** "
                     f"({100 * lo:.0f}-{100 * hi:.0f} %) | {median_mm(g, 'distance_mm')} | "
                     + (", ".join(f"{v:.1%}" for v in val) or "-") + " | "
                     + (", ".join(f"{v:,}" for v in sorted({a["shown"] for a in g if a.get("shown")})) or "-") + " |")
    enough = [n for n, g in groups.items() if g and within(g) / len(g) >= reference - 1e-9]
    if groups:
        most = groups[max(groups)]
        lines += ["", f"The full method's weights ({full_n} pictures) bring {within(full)}/{len(full)} within 5 mm; the "
                      f"fewest pictures that reach that share: {min(enough) if enough else '-'} (the issue's target: "
                      f"<= 1000); the most ({max(groups)}) bring {within(most)}/{len(most)}. "
                      "The paper: high feasibility at 3000 pictures."]
    lines += [""] + failures(rows, records)
    _plot(groups, ctx)
    lines += ["", f"![grasp quality against the number of training pictures]({ctx.picture.name})"]
    return lines


def _plot(groups: dict[int, list[dict]], ctx: Context) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(8.5, 4.0), dpi=110)
    x = np.arange(len(groups))
    stacked(ax, x, list(groups.values()), 0.6)
    ax.set_xticks(x, [str(n) for n in groups])
    ax.set_xlabel("training pictures")
    finish(fig, ax, "Fig. 4 in the simulated kitchen: grasp quality against the number of pictures", ctx, "outside")
