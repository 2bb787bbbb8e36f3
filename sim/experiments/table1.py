"""Table 1's report: the end-to-end layer's grasp quality by method (the full one and three
ablations), beside the paper's 200 attempts in Gazebo."""

from __future__ import annotations

from sim.experiments.grasp_quality import (
    COLOURS,
    GRADED,
    LEVEL_NAMES,
    attempts,
    failures,
    finish,
    levels,
    median_mm,
    quartiles,
    stacked,
    within,
)
from sim.experiments.report import Context

#: the paper's rows (Section 7.1): method -> (its words, [perfect, good, not bad, pass], total of 200)
PAPER = {
    "full": ("Full method", (112, 3, 63, 22), 200),
    "full_argmax": ("Full method, moving by the most likely move (the paper's Algorithm 3)", (112, 3, 63, 22), 200),
    "no_background": ("Without background randomization", (101, 0, 0, 92), 193),
    "no_gripper_view": ("Without gripper in the field of view", (0, 0, 1, 41), 42),
    "no_camera": ("Without camera randomization", (0, 0, 88, 86), 174),
}


SHORT = {"full": "full", "full_argmax": "full,\nargmax moves", "no_background": "without\nbackground rand.",
         "no_gripper_view": "without the\ngripper in view", "no_camera": "without\ncamera rand."}  # (the figure's labels)


def report(records: list[dict], ctx: Context) -> list[str]:
    rows = attempts(records)
    methods = [m for m in PAPER if any(a["method"] == m for a in rows)] + sorted(
        {a["method"] for a in rows} - set(PAPER))
    targets = sorted({a["target"] for a in rows if a.get("target")})
    conditions = sorted({a["condition"] for a in rows})
    lines = [GRADED, "",
             f"Each method's attempts: {', '.join(targets)} in turn by kitchen (seed), the hand started uniformly "
             "within 5 cm of the grasp position (in front of it, at most 3.5 cm off its axis: the trained range), "
             + ("the gripper camera's mount changed for every attempt (up to 3 degrees and 4 mm per axis)"
                if conditions == ["camera_moved"] else f"conditions {', '.join(conditions)}")
             + ". The loop moves by the network's expected move (every move's step weighted by its probability); "
               "the full method's second row moves by the most likely one, as the paper's Algorithm 3 does. "
               "Each method runs its own weights, trained as the full method's (3000 pictures, the same seed) on "
               "data with its factor removed; without the gripper in view, the hand is hidden from the gripper camera "
               "in the data and in the trial.", "",
             "| method | perfect [0,2) mm | good [2,3) | not bad [3,4) | pass [4,5) | within 5 mm | the paper (of 200) |",
             "|---|---|---|---|---|---|---|"]
    for m in methods:
        mine = [a for a in rows if a["method"] == m]
        c = levels(mine)
        words, paper, total = PAPER.get(m, (m, None, None))
        p = "-" if paper is None else " / ".join(map(str, paper)) + f"; {total}"
        lines.append(f"| {words} | " + " | ".join(str(c[n]) for n in LEVEL_NAMES[:-1])
                     + f" | **{within(mine)}/{len(mine)}** | {p} |")
    lines += ["", "Per object (within 5 mm / attempts; the median distance across the approach, mm):", "",
              "| method | " + " | ".join(targets) + " |", "|---|" + "---|" * len(targets)]
    for m in methods:
        cells = []
        for t in targets:
            mine = [a for a in rows if a["method"] == m and a["target"] == t]
            cells.append(f"{within(mine)}/{len(mine)} ({median_mm(mine, 'distance_mm')})" if mine else "-")
        lines.append(f"| {PAPER.get(m, (m,))[0]} | " + " | ".join(cells) + " |")
    lines += ["", "Along the approach and the loop (all attempts of a method):", "",
              "| method | stop by depth / contact / none | error along the approach, mm: median (quartiles; + short) "
              "| moves, median | guard fired | starts drawn again (the open hand touched the object) |",
              "|---|---|---|---|---|---|"]
    for m in methods:
        mine = [a for a in rows if a["method"] == m]
        stops = {k: sum(a.get("stop") == k for a in mine) for k in ("reached", "contact", "none")}
        lines.append(f"| {PAPER.get(m, (m,))[0]} | {stops['reached']} / {stops['contact']} / {stops['none']} | "
                     f"{quartiles(mine, 'forward_mm')} | {median_mm(mine, 'moves')} | "
                     f"{sum(bool(a.get('guard')) for a in mine)} | {sum(a.get('redraws', 0) for a in mine)} |")
    vals = {m: {a["target"]: a["val_accuracy"] for a in rows if a["method"] == m and a.get("val_accuracy") is not None}
            for m in methods if not m.endswith("_argmax")}
    lines += ["", "The weights' validation accuracy (held-out kitchens of their own data): "
              + "; ".join(f"{PAPER.get(m, (m,))[0]}: " + ", ".join(f"{t} {v:.1%}" for t, v in sorted(vals[m].items()))
                          for m in vals if vals[m]) + "."]
    lines += [""] + failures(rows, records)
    _plot(rows, methods, ctx)
    lines += ["", f"![grasp quality per method]({ctx.picture.name})"]
    return lines


def _plot(rows: list[dict], methods: list[str], ctx: Context) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(9.0, 4.2), dpi=110)
    x = np.arange(len(methods))
    groups = [[a for a in rows if a["method"] == m] for m in methods]
    stacked(ax, x - 0.18, groups, 0.34)
    papers = [PAPER.get(m) for m in methods]
    bottom = np.zeros(len(methods))
    for k, _name in enumerate(LEVEL_NAMES[:-1]):  # the paper's levels, beside ours, hatched
        share = np.array([p[1][k] / 200 if p else 0.0 for p in papers])
        ax.bar(x + 0.18, share, 0.34, bottom=bottom, color=COLOURS[LEVEL_NAMES[k]], edgecolor="0.3", hatch="//",
               linewidth=0.5)
        bottom += share
    ax.set_xticks(x, [SHORT.get(m, m) for m in methods], fontsize=8)
    finish(fig, ax, "Table 1 in the simulated kitchen: ours (left bars) and the paper's (hatched)", ctx, "outside")
