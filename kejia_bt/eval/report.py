"""The end of a suite: a Markdown table and a PNG (success with 95 % confidence intervals,
replans, time), and the soak's memory growth, from the records of ``results.jsonl``."""

from __future__ import annotations

import json
import math
import statistics
import time
from collections import Counter, defaultdict
from pathlib import Path


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of ``k`` successes in ``n`` trials (95 % by default)."""
    if n == 0:
        return 0.0, 1.0
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def _mean(values) -> float | None:
    values = [v for v in values if v is not None]
    return sum(values) / len(values) if values else None


def _fmt(value: float | None, digits: int = 2) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def groups(records: list[dict]) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = defaultdict(list)
    for r in records:
        out[r.get("group") or r["id"].rsplit("/", 1)[0]].append(r)
    return dict(out)


def memory_growth(records: list[dict], window: int = 10) -> list[dict]:
    """Per long-lived worker (process) with enough episodes: its resident memory after the
    episodes, early (the median over episodes 2 to ``window`` + 1, after the first one warmed it
    up) and late (the median over the last ``window``), and the growth between them. A worker
    with fewer than ``2 * window + 1`` episodes gets windows of half its episodes after the first
    (7 episodes at least: the soak's 20 simulated ones, 9 and 9)."""
    by_worker: dict[tuple, list[dict]] = defaultdict(list)
    for r in records:
        if r.get("memory", {}).get("after_mb") is not None and r.get("pid") is not None:
            by_worker[(r.get("host", ""), r["pid"])].append(r)
    out = []
    for (_host, pid), rows in sorted(by_worker.items()):
        run = ", ".join(sorted({r["run"] for r in rows}))
        rows.sort(key=lambda r: (r.get("worker_episode", 0), r.get("started", 0)))
        w = min(window, (len(rows) - 1) // 2)  # (the soak's 20 simulated episodes: 9 early, 9 late)
        if w < 3:
            continue
        after = [r["memory"]["after_mb"] for r in rows]
        early, late = statistics.median(after[1:w + 1]), statistics.median(after[-w:])
        half = len(after) // 2
        middle = statistics.median(after[max(1, half - w):half])
        out.append({"run": run, "pid": pid, "episodes": len(rows), "first_mb": after[0], "early_mb": early,
                    "middle_mb": middle, "late_mb": late, "last_mb": after[-1],
                    "growth_pct": 100 * (late - early) / early, "second_half_pct": 100 * (late - middle) / middle,
                    "growth_first_last_pct": 100 * (after[-1] - after[1]) / after[1]})
    return out


def table(records: list[dict]) -> str:
    """The Markdown table: one row per group (run, tree, world, scenario), then the total."""
    head = ("| episodes | n | success (95 % CI) | scored correct | no plan | gave up | failed | crash | hang | leak "
            "| replans (mean) | world s (mean) | wall s (mean) | peak MB (max) |")
    lines = [head, "|" + "---|" * 14]

    def row(name: str, rows: list[dict]) -> str:
        n = len(rows)
        ok = sum(r.get("outcome") == "success" for r in rows)
        lo, hi = wilson(ok, n)
        correct = sum(bool(r.get("correct")) for r in rows)
        count = {k: sum(r.get("outcome") == k for r in rows) for k in ("no plan", "gave up", "failed")}
        status = {k: sum(r.get("status") == k for r in rows) for k in ("crash", "hang", "leak")}
        peaks = [r.get("memory", {}).get("peak_mb") for r in rows]
        peak = max((p for p in peaks if p is not None), default=None)
        return (f"| {name} | {n} | {100 * ok / n:.1f} % ({100 * lo:.1f}-{100 * hi:.1f}) | {correct}/{n} "
                f"({100 * correct / n:.1f} %) | {count['no plan']} | {count['gave up']} | {count['failed']} | "
                f"{status['crash']} | {status['hang']} | {status['leak']} | "
                f"{_fmt(_mean(r.get('replans') for r in rows))} | {_fmt(_mean(r.get('world_time_s') for r in rows))} | "
                f"{_fmt(_mean(r.get('wall_s') for r in rows), 3)} | {_fmt(peak, 0)} |")

    for name, rows in groups(records).items():
        lines.append(row(name.replace("|", "/"), rows))
    if len(groups(records)) > 1:
        lines.append(row("**all**", records))
    return "\n".join(lines)


def replay_command(r: dict) -> str:
    """The command that runs a record's episode again alone."""
    if r.get("trial_kind"):
        params = "".join(f" --param {k}={v}" for k, v in sorted((r.get("params") or {}).items()))
        return (f"kejia trial {r['trial_kind']} --method {r.get('method')} --condition {r.get('condition')} "
                f"--seed {r['seed']}{params}")
    return (f"kejia run {r['tree']} --world {r['world']} --seed {r['seed']}"
            + (f" --scenario {r['scenario']}" if r.get("scenario") else ""))


def provenance(records: list[dict]) -> str:
    """Which code ran the episodes and when: a rerun resumes, so one file may hold episodes of
    several commits (or of code from before records carried one) and several days."""
    if not records:
        return "No episodes recorded."
    commits = Counter(r.get("commit") or "unrecorded" for r in records)
    started = sorted(r["started"] for r in records if r.get("started") is not None)
    when = ""
    if started:
        first, last = (time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(t)) for t in (started[0], started[-1]))
        when = f", started {first} to {last}"
    code = "; ".join(f"{c} ({n})" for c, n in commits.most_common())
    return f"The episodes ran at commit {code}{when}."


def write_report(records: list[dict], out: Path, *, title: str, command: str) -> tuple[Path, Path | None]:
    """``OUT/report.md`` (the table, the soak's memory, the worst episodes) and ``OUT/report.png``."""
    growth = memory_growth(records)
    md = [f"# {title}", "", f"`{command}`", "", provenance(records), "", table(records), ""]
    if growth:
        md += ["Memory of each long-lived worker (resident MB after each episode, once the allocator's free "
               "pages are handed back (malloc_trim); early = median of episodes 2-11, middle = median of the 10 "
               "before the halfway point, late = median of the last 10):", "",
               "| run | pid | episodes | first MB | early MB | middle MB | late MB | last MB | growth early -> late "
               "| growth middle -> late (second half) |",
               "|---|---|---|---|---|---|---|---|---|---|"]
        for g in growth:
            md.append(f"| {g['run']} | {g['pid']} | {g['episodes']} | {g['first_mb']:.1f} | {g['early_mb']:.1f} | "
                      f"{g['middle_mb']:.1f} | {g['late_mb']:.1f} | {g['last_mb']:.1f} | {g['growth_pct']:+.2f} % | "
                      f"{g['second_half_pct']:+.2f} % |")
        md.append("")
    wrong = [r for r in records if not r.get("correct")]
    if wrong:
        md += [f"Episodes not as expected ({len(wrong)}; first 20):", ""]
        for r in wrong[:20]:
            expected = r.get("expected", {}).get("outcome", "success")
            md.append(f"- `{r['id']}`: {r.get('status')} / {r.get('outcome')} (expected {expected}): "
                      f"{(r.get('reason') or '')[:200]} — replay: `{replay_command(r)}`")
        md.append("")
    picture = _plot(records, out / "report.png", title)
    if picture:
        md += [f"![success, replans and time]({picture.name})", ""]
    path = out / "report.md"
    path.write_text("\n".join(md), encoding="utf-8")
    (out / "summary.json").write_text(json.dumps(summary(records), indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return path, picture


def summary(records: list[dict]) -> dict:
    n = len(records)
    return {
        "episodes": n,
        "success": sum(r.get("outcome") == "success" for r in records),
        "correct": sum(bool(r.get("correct")) for r in records),
        **{k: sum(r.get("status") == k for r in records) for k in ("crash", "hang", "leak")},
        "memory_growth": memory_growth(records),
    }


def _plot(records: list[dict], path: Path, title: str) -> Path | None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    names = list(groups(records))
    rows = [groups(records)[k] for k in names]
    rates, lows, highs = [], [], []
    for rs in rows:
        ok = sum(r.get("outcome") == "success" for r in rs)
        lo, hi = wilson(ok, len(rs))
        rate = ok / len(rs)
        rates.append(100 * rate)
        lows.append(max(0.0, 100 * (rate - lo)))
        highs.append(max(0.0, 100 * (hi - rate)))
    replans = [_mean(r.get("replans") for r in rs) or 0 for rs in rows]
    wall = [_mean(r.get("wall_s") for r in rs) or 0 for rs in rows]
    world = [_mean(r.get("world_time_s") for r in rs) or 0 for rs in rows]
    height = max(3.0, 0.45 * len(names) + 1.5)
    fig, axes = plt.subplots(1, 3, figsize=(15, height), sharey=True)
    y = list(range(len(names)))
    axes[0].barh(y, rates, xerr=[lows, highs], color="#4c72b0", capsize=3)
    correct = [100 * sum(bool(r.get("correct")) for r in rs) / len(rs) for rs in rows]
    axes[0].plot(correct, y, "D", color="black", markersize=5, label="scored correct %")
    axes[0].legend(fontsize=8, loc="lower left")
    axes[0].set_xlim(0, 105)
    axes[0].set_xlabel("success % (95 % Wilson CI)")
    axes[0].set_yticks(y, [n if len(n) < 60 else n[:57] + "..." for n in names], fontsize=8)
    axes[0].invert_yaxis()
    axes[1].barh(y, replans, color="#dd8452")
    axes[1].set_xlabel("replans per episode (mean)")
    axes[2].barh([v - 0.2 for v in y], world, height=0.4, color="#55a868", label="world time")
    axes[2].barh([v + 0.2 for v in y], wall, height=0.4, color="#c44e52", label="wall time")
    axes[2].set_xlabel("seconds per episode (mean)")
    axes[2].legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
