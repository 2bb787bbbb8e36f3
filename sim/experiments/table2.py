"""Table 2's report: presses of the heat button per method and condition, beside the paper's."""

from __future__ import annotations

from collections import Counter

from kejia_bt.eval.report import replay_command, wilson
from sim.experiments.report import Context, count

CONDITIONS = ("undisturbed", "pushed", "cameras")
CONDITION_WORDS = {"undisturbed": "first 15: undisturbed", "pushed": "second 15: the arm pushed (gear backlash)",
                   "cameras": "third 15: cameras turned"}
#: the paper's methods (Section 7.2), by our trial's method names, and its successes of 15
PAPER = {
    "open_loop": ("Open-loop (depth camera -> computed pose)", (15, 3, 7)),
    "marker": ("Closed-loop (a marker on the gripper, hand-eye calibrated)", (14, 15, 12)),
    "levine": ("End-to-end (Levine et al.'s network, the same minute of data)", None),  # "-": it did not grasp at all
    "end_to_end": ("Ours (the end-to-end layer, Algorithm 3)", (15, 14, 15)),
}


GUARDED = {"end_to_end": "Ours", "levine": "Levine et al.'s network"}  # (the methods with a confidence guard)


def report(records: list[dict], ctx: Context) -> list[str]:
    by = {(r.get("method"), r.get("condition")): [] for r in records}
    for r in records:
        by[(r.get("method"), r.get("condition"))].append(r)
    methods = [m for m in PAPER if any(k[0] == m for k in by)] + sorted({k[0] for k in by} - set(PAPER))
    conditions = [c for c in CONDITIONS if any(k[1] == c for k in by)]
    lines = ["Success: the oven heats after the press (the simulator's display, as the paper judged it by the "
             "oven's screen). Each cell: ours as successes/attempts (95 % interval), then the paper's of 15.", "",
             "| method | " + " | ".join(CONDITION_WORDS[c] for c in conditions) + " | all |",
             "|---|" + "---|" * (len(conditions) + 1)]
    for m in methods:
        words, paper = PAPER.get(m, (m, None))
        cells = []
        for c in conditions:
            p = "-" if paper is None else str(paper[CONDITIONS.index(c)])
            cells.append(f"{count(by.get((m, c), []))}; paper {p}")
        mine = [r for r in records if r.get("method") == m]
        total = "-" if paper is None else str(sum(paper[CONDITIONS.index(c)] for c in conditions))
        lines.append(f"| {words} | " + " | ".join(cells) + f" | {count(mine)}; paper {total} |")
    from kejia_bt.eval.trials import trial_kind

    built = trial_kind("press").methods
    for words, which in (("Not built yet (the press trial has no such method)", [m for m in PAPER if m not in built]),
                         ("Not in this run", [m for m in PAPER if m in built and m not in methods])):
        if which:
            lines += ["", f"{words}: " + "; ".join(
                f"{PAPER[m][0]}, paper {'/'.join(map(str, PAPER[m][1])) if PAPER[m][1] else '-'}" for m in which) + "."]
    for m in ("end_to_end", "levine"):
        guard = [r for r in records if r.get("method") == m]
        if guard:
            fired = [r.get("trial", {}).get("guard_fired", 0) for r in guard]
            lines += ["", f"{GUARDED[m]}: the end-to-end layer's confidence guard fired in "
                          f"{sum(f > 0 for f in fired)} of {len(guard)} presses ({sum(fired)} times in all), each time "
                          "handing back to planning with a fresh look."]
    marked = [r for r in records if r.get("method") == "marker"]
    if marked:
        seen = sum(r.get("trial", {}).get("marker_seen", 0) for r in marked)
        missed = sum(r.get("trial", {}).get("marker_missed", 0) for r in marked)
        lines += ["", f"Closed-loop: the marker was found in {seen} of the head camera's {seen + missed} pictures "
                      f"during the approaches ({sum(r.get('trial', {}).get('marker_missed', 0) > 0 for r in marked)} "
                      f"of {len(marked)} presses lost it at least once)."]
    false = [r for r in records if r.get("trial", {}).get("false_success")]
    lines += ["", f"False successes (the skill said it pressed, the oven does not heat): {len(false)}."]
    fails = [r for r in records if r.get("outcome") != "success"]
    if fails:
        lines += ["", "## Failures", ""]
        causes = Counter((r.get("method"), (r.get("reason") or r.get("status") or "")[:120]) for r in fails)
        for (m, why), n in causes.most_common():
            lines.append(f"- {m}, {n}x: {why}")
        lines += ["", "Each alone: " + "; ".join(f"`{replay_command(r)}`" for r in fails[:6])
                  + (" ..." if len(fails) > 6 else "")]
    _plot(by, methods, conditions, ctx)
    lines += ["", f"![presses per method and condition]({ctx.picture.name})"]
    return lines


def _plot(by: dict, methods: list[str], conditions: list[str], ctx: Context) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(7.5, 4.0), dpi=110)
    width = 0.8 / max(1, len(methods))
    x = np.arange(len(conditions))
    drawn = False  # (the paper's marker labelled once)
    for i, m in enumerate(methods):
        words, paper = PAPER.get(m, (m, None))
        rates, lo, hi = [], [], []
        for c in conditions:
            rows = by.get((m, c), [])
            k, n = sum(r.get("outcome") == "success" for r in rows), len(rows)
            a, b = wilson(k, n)
            rates.append(k / n if n else 0.0)
            lo.append(max(0.0, rates[-1] - a))  # (the interval's rounding may put its end past the rate)
            hi.append(max(0.0, b - rates[-1]))
        pos = x - 0.4 + width * (i + 0.5)
        ax.bar(pos, rates, width * 0.9, yerr=[lo, hi], capsize=3, ecolor="0.45", label=words.split(" (")[0])
        if paper is not None:
            ax.scatter(pos, [paper[CONDITIONS.index(c)] / 15 for c in conditions], marker="D", s=40, c="crimson",
                       edgecolors="white", zorder=3, label="the paper" if not drawn else None)
            drawn = True
    ax.set_xticks(x, [c for c in conditions])
    ax.set_ylim(0, 1.08)
    ax.set_ylabel("presses that heat the oven")
    ax.set_title("Table 2 in the simulated kitchen" + (" (quick form)" if ctx.quick else ""))
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(ctx.picture)
    plt.close(fig)
