"""What ``kejia run`` shows: a live screen on a terminal, plain event lines otherwise, JSONL logs."""

from __future__ import annotations

import json
import os
import sys
from typing import IO

import py_trees

from kejia_bt.events import (
    BeliefUpdated,
    ConflictDetected,
    Dialogue,
    Disturbance,
    Done,
    Event,
    NoPlanFound,
    PlanMade,
    Replanned,
    StepFinished,
    StepStarted,
)


def describe(event: Event) -> str:
    """One line for the plain event log."""
    head = f"[t={event.time:7.2f}s tick {event.tick:5d}]"
    if isinstance(event, PlanMade):
        return f"{head} plan ({event.reason}, {event.latency_s * 1000:.1f} ms): " + " ".join(f"occurs({a},{i})" for i, a in enumerate(event.actions, 1))
    if isinstance(event, StepStarted):
        return f"{head} {'start':8s}{event.step:02d} {event.action}"
    if isinstance(event, StepFinished):
        return f"{head} {event.status.lower():8s}{event.step:02d} {event.action}"
    if isinstance(event, ConflictDetected):
        detail = "; ".join(x for x in (
            f"expected {', '.join(sorted(event.expected))}" if event.expected else "",
            f"observed {', '.join(sorted(event.unexpected))}" if event.unexpected else "",
            event.reason) if x)
        return f"{head} {event.kind} at {event.step:02d} {event.action}: {detail}"
    if isinstance(event, BeliefUpdated):
        change = " ".join([*(f"-{f}" for f in sorted(event.expected)), *(f"+{f}" for f in sorted(event.unexpected))])
        return f"{head} belief  {event.step:02d} {event.action}: {change} (the plan still holds, {event.latency_s * 1000:.1f} ms)"
    if isinstance(event, Replanned):
        return f"{head} replanned: {event.steps} steps, {event.latency_s * 1000:.1f} ms from detection to the new tree's first tick"
    if isinstance(event, NoPlanFound):
        return f"{head} {event.status}: {event.explanation}"
    if isinstance(event, Disturbance):
        change = " ".join([*(f"+{f}" for f in sorted(event.added)), *(f"-{f}" for f in sorted(event.removed))])
        return f"{head} person: {event.say} ({change})"
    if isinstance(event, Dialogue):
        return f"{head} asked: {event.question} answered: {event.answer or '(nothing)'}"
    if isinstance(event, Done):
        return f"{head} done: {event.outcome.value} ({event.reason}); {event.replans} replans"
    return f"{head} {event.event_type}"


class PlainLog:
    def __init__(self, out: IO[str]) -> None:
        self.out = out

    def __call__(self, event: Event) -> None:
        print(describe(event), file=self.out, flush=True)


class LiveScreen:
    """Redraws the tree's status, the plan, the last conflict and the replans on every tick."""

    def __init__(self, out: IO[str], title: str) -> None:
        self.out = out
        self.title = title
        self.plan: PlanMade | None = None
        self.conflict: ConflictDetected | None = None
        self.replans: list[Replanned] = []
        self.recent: list[str] = []

    def __call__(self, event: Event) -> None:
        if isinstance(event, PlanMade):
            self.plan = event
        elif isinstance(event, ConflictDetected):
            self.conflict = event
        elif isinstance(event, Replanned):
            self.replans.append(event)
        if not isinstance(event, (StepStarted, StepFinished)):
            self.recent = (self.recent + [describe(event)])[-6:]

    def frame(self, root: py_trees.behaviour.Behaviour, world) -> str:
        lines = [f"kejia run {self.title}    world time {world.time:7.2f} s   tick {world.tick}", ""]
        lines.append(py_trees.display.unicode_tree(root, show_status=True))
        if self.plan:
            lines.append("plan: " + "  ".join(f"{i}:{a}" for i, a in enumerate(self.plan.actions, 1)))
        if self.conflict:
            c = self.conflict
            lines.append(f"last conflict ({c.kind}) at {c.step:02d} {c.action}:")
            lines.append(f"  expected  {', '.join(sorted(c.expected)) or '-'}")
            lines.append(f"  observed  {', '.join(sorted(c.unexpected)) or '-'}{'  (' + c.reason + ')' if c.reason else ''}")
        if self.replans:
            lines.append("replans: " + ", ".join(f"{r.latency_s * 1000:.1f} ms" for r in self.replans))
        lines.append("")
        lines.extend(self.recent)
        return "\n".join(lines)

    def draw(self, root, world) -> None:
        self.out.write("\x1b[H\x1b[2J" + self.frame(root, world) + "\n")
        self.out.flush()


class JsonlLog:
    """Every tick (each node's status and feedback) and every event, one JSON object per line;
    the first line (``"event": "Run"``) says what ran: the tree, the world kind, the seed, the
    scenario."""

    def __init__(self, path: str, header: dict | None = None) -> None:
        self.path = path
        self.file = open(path, "w", encoding="utf-8")
        if header is not None:
            self.file.write(json.dumps({"event": "Run", **header}) + "\n")

    def event(self, event: Event) -> None:
        self.file.write(json.dumps(event.to_json()) + "\n")

    def tick(self, root: py_trees.behaviour.Behaviour, world) -> None:
        nodes = {n.name: [n.status.value, n.feedback_message] for n in root.iterate()}
        self.file.write(json.dumps({"event": "Tick", "tick": world.tick, "time": round(world.time, 6), "nodes": nodes}) + "\n")

    def close(self) -> None:
        self.file.close()

    def discard(self) -> None:
        """Close and remove the log: the run it was recording ended in a fault."""
        self.file.close()
        try:
            os.unlink(self.path)
        except OSError:
            pass


def is_terminal(stream=sys.stdout) -> bool:
    return hasattr(stream, "isatty") and stream.isatty()
