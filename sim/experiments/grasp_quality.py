"""What the reports of Table 1 and Figs. 4-5 share: the grasp trials' attempts, their quality
levels counted, and the stacked bars of the figures."""

from __future__ import annotations

import statistics
from collections import Counter

from kejia_bt.eval.report import replay_command
from sim.trials.grasp import FAIL, LEVELS

LEVEL_NAMES = (*(name for name, _ in LEVELS), FAIL)
LEVEL_WORDS = {"perfect": "perfect < 2 mm", "good": "good 2-3 mm", "not bad": "not bad 3-4 mm", "pass": "pass 4-5 mm",
               FAIL: "fail > 5 mm"}
COLOURS = {"perfect": "#1a9850", "good": "#91cf60", "not bad": "#d9ef8b", "pass": "#fee08b", FAIL: "#d73027"}
GRADED = ("The distance graded is the hand's working point (the pads' centre) from the grasp position *across* "
          "the approach, measured by the simulator (the paper's motion capture) when the loop stops: the part the "
          "network steers; along the approach the loop is stopped by the gripper camera's depth (the cup, the "
          "bottle) or by the contact (the pen), and that error is given beside it. An attempt whose loop handed "
          "back (its confidence guard fired) or never stopped is a fail.")


def attempts(records: list[dict]) -> list[dict]:
    """Every attempt of the records, with its episode's method (``full_argmax``: the full method
    under the paper's argmax control), condition, params, target, seed and weights (a crashed
    episode: no attempts)."""
    out = []
    for r in records:
        t = r.get("trial") or {}
        for a in t.get("attempts", []):
            method = r.get("method")
            if t.get("control", "expected") != "expected":  # (the paper's argmax: a row of its own)
                method = f"{method}_{t['control']}"
            out.append({**a, "method": method, "condition": r.get("condition"), "seed": r.get("seed"),
                        "params": r.get("params") or {}, "target": t.get("target"), "images": t.get("images"),
                        "val_accuracy": t.get("val_accuracy"), "shown": t.get("shown"), "record": r})
    return out


def levels(rows: list[dict]) -> Counter:
    return Counter(a.get("level", FAIL) for a in rows)


def within(rows: list[dict]) -> int:
    """Attempts ending within 5 mm (every level but fail)."""
    return sum(a.get("level", FAIL) != FAIL for a in rows)


def median_mm(rows: list[dict], key: str) -> str:
    values = [a[key] for a in rows if a.get(key) is not None]
    if not values:
        return "-"
    return f"{statistics.median(values):.1f}"


def quartiles(rows: list[dict], key: str) -> str:
    values = sorted(a[key] for a in rows if a.get(key) is not None)
    if len(values) < 2:
        return median_mm(rows, key)
    q = statistics.quantiles(values, n=4)
    return f"{q[1]:.1f} ({q[0]:.1f} to {q[2]:.1f})"


def failures(rows: list[dict], records: list[dict], limit: int = 6) -> list[str]:
    """The failures' causes counted, and replay lines for the first episodes with one."""
    bad = [a for a in rows if a.get("level", FAIL) == FAIL]
    crashed = [r for r in records if r.get("status") in ("crash", "hang", "leak")]
    if not bad and not crashed:
        return []
    lines = ["## Failures", ""]
    causes = Counter()
    for a in bad:
        if a.get("reason"):
            causes[(a["method"], a["reason"][:100])] += 1
        else:
            causes[(a["method"], f"stopped ({a.get('stop')}) more than 5 mm off across the approach")] += 1
    for (m, why), n in causes.most_common(12):
        lines.append(f"- {m}, {n}x: {why}")
    for r in crashed:
        lines.append(f"- episode {r.get('id')}: {r.get('status')}: {(r.get('reason') or '')[:160]}")
    episodes = []
    for a in bad:
        if a["record"] not in episodes:
            episodes.append(a["record"])
    lines += ["", "Each episode alone: " + "; ".join(f"`{replay_command(r)}`" for r in episodes[:limit])
              + (" ..." if len(episodes) > limit else "")]
    return lines


def stacked(ax, positions, groups: list[list[dict]], width: float, labels: bool = True) -> None:
    """Stacked bars of the quality levels' shares (perfect at the bottom), one per group."""
    import numpy as np

    bottom = np.zeros(len(groups))
    for name in LEVEL_NAMES:
        share = np.array([levels(g)[name] / len(g) if g else 0.0 for g in groups])
        ax.bar(positions, share, width, bottom=bottom, color=COLOURS[name], edgecolor="white", linewidth=0.5,
               label=LEVEL_WORDS[name] if labels else None)
        bottom += share


def finish(fig, ax, title: str, ctx, legend: str) -> None:
    """The shares' axis, the title (the quick form said), the legend; the figure written to
    the report's picture and closed. ``legend``: a matplotlib location, or "outside" (right of the axes)."""
    import matplotlib.pyplot as plt

    ax.set_ylim(0, 1.0)
    ax.set_ylabel("share of attempts")
    ax.set_title(title + (" (quick form)" if ctx.quick else ""), fontsize=10)
    if legend == "outside":
        ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    else:
        ax.legend(fontsize=7, loc=legend)
    fig.tight_layout()
    fig.savefig(ctx.picture)
    plt.close(fig)
