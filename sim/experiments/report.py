"""What every experiment's report has: the header (command, commit, machine, time), counts
with their confidence intervals, and the common look of the figures."""

from __future__ import annotations

import os
import platform
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

from kejia_bt.eval.report import wilson
from sim.experiments import ROOT


@dataclass
class Context:
    """What a report is written with."""

    title: str
    command: str
    suite: Path
    quick: bool
    out: Path  # the report's Markdown file
    picture: Path  # its figure (PNG)
    records_path: Path  # the episodes' results.jsonl


def commit() -> str:
    """HEAD's short hash (``+dirty`` with local changes under the code's folders), or ''."""
    try:
        head = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                              timeout=5).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "kejia_bt", "sim", "domains", "trees", "scenarios"],
                               cwd=ROOT, capture_output=True, text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""
    return head + ("+dirty" if dirty and head else "")


def header(ctx: Context, records: list[dict]) -> list[str]:
    seeds = sorted({r["seed"] for r in records})
    status = {k: sum(r.get("status") == k for r in records) for k in ("crash", "hang", "leak")}
    quick = (" **The quick form**: a reduced suite for a check, not the experiment; read its counts so."
             if ctx.quick else "")
    ran = sorted({r.get("commit") or "" for r in records})
    if ran == [""]:
        at = f"the episodes' commit not in their records, the report written at {commit() or 'an unknown commit'}"
    else:
        at = "the episodes run at " + ", ".join(c or "a commit not recorded" for c in ran)
    return [f"# {ctx.title}", "",
            f"`{ctx.command}` (suite `{_relative(ctx.suite)}`), {at}, "
            f"{time.strftime('%Y-%m-%d', time.gmtime())}, on {os.cpu_count()} CPU cores ({platform.machine()}, "
            f"no GPU used): {len(records)} episodes, {span_s(records) / 60:.0f} min of wall time from the first one's "
            f"start to the last one's end "
            f"(seeds {_ranges(seeds)}; {status['crash']} crashed, {status['hang']} hung, {status['leak']} leaked). "
            f"Each episode's record: `{_relative(ctx.records_path)}`.{quick}", ""]


def span_s(records: list[dict]) -> float:
    """Seconds from the first episode's start to the last one's end (a resumed run: with the gap)."""
    started = [r["started"] for r in records if r.get("started") is not None]
    ended = [r["started"] + (r.get("wall_s") or 0.0) for r in records if r.get("started") is not None]
    return max(ended) - min(started) if started else 0.0


def count(rows: list[dict]) -> str:
    """``k/n`` with the 95 % Wilson interval."""
    n = len(rows)
    k = sum(r.get("outcome") == "success" for r in rows)
    if n == 0:
        return "-"
    lo, hi = wilson(k, n)
    return f"{k}/{n} ({100 * lo:.0f}-{100 * hi:.0f} %)"


def _ranges(values: list[int]) -> str:
    out, start = [], None
    for i, v in enumerate(values):
        if start is None:
            start = v
        if i + 1 == len(values) or values[i + 1] != v + 1:
            out.append(f"{start}" if start == v else f"{start}-{v}")
            start = None
    return ", ".join(out) or "none"


def _relative(path: Path) -> str:
    try:
        return str(Path(path).resolve().relative_to(ROOT))
    except ValueError:
        return str(path)
