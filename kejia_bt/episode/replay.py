"""Replay: re-drive the executive from an episode record, without the world that made it.

:class:`ReplayWorld` serves what was recorded, tick by tick: each read of the percept returns
the percept read at that point of the recorded run, each skill step returns the recorded
outcome (status, feedback, failure), and the recorded disturbances are announced again. The
tree, the domain, the planner and the executive are today's: a changed executive or domain
is checked against recorded runs (of the simulated kitchen too) in milliseconds.

:func:`compare` names the first divergence between the recorded run and the replayed one: by
tick, the first node (depth first) whose status differs, or the first decision that differs
(a plan made, a conflict, a belief update, a replan, a step started or finished, the outcome).
Wall-clock quantities (latencies) are not compared.
"""

from __future__ import annotations

import contextlib
import time
from collections import defaultdict
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from kejia_bt.episode.record import Episode, EpisodeError, EpisodeRecorder
from kejia_bt.events import Disturbance
from kejia_bt.planning.state import WorldState
from kejia_bt.skills.base import Skill, SkillRegistry, SkillStatus

#: the events that are decisions, with the fields compared (latencies are wall-clock: left out)
DECISIONS: dict[str, tuple[str, ...]] = {
    "PlanMade": ("node", "actions", "reason"),
    "ConflictDetected": ("node", "step", "action", "kind", "expected", "unexpected", "reason"),
    "BeliefUpdated": ("node", "step", "action", "expected", "unexpected"),
    "Replanned": ("node", "steps"),
    "NoPlanFound": ("node", "status", "explanation"),
    "StepStarted": ("node", "step", "action"),
    "StepFinished": ("node", "step", "action", "status"),
    "Done": ("outcome", "reason", "replans"),
}


class ReplaySkill(Skill):
    """A skill that returns, step by step, what the recorded run's skill returned."""

    name = "replay"

    def on_step(self) -> SkillStatus:
        world: ReplayWorld = self.world  # type: ignore[assignment]
        entry = world.next_skill_step(self.action)
        if entry is None:
            return self.fail(f"replay: the recorded run stepped no skill {self.action} at tick {world.tick}")
        _, status, feedback, failure = entry
        self.feedback = feedback
        if status == "running":
            return SkillStatus.RUNNING
        if status == "success":
            return SkillStatus.SUCCESS
        return self.fail(failure or feedback or "failed (recorded)")


class _AnySkill(SkillRegistry):
    def create(self, action: str, world) -> Skill:  # every action: replayed
        return ReplaySkill(world)

    def __contains__(self, name: Any) -> bool:
        return True


class ReplayWorld:
    """A world that serves an episode record's percepts and skill outcomes (see the module)."""

    def __init__(self, episode: Episode) -> None:
        header = episode.header
        self.episode = episode
        self.domains: tuple[str, ...] = ()
        self.skills: SkillRegistry = _AnySkill()
        self.dt = float(header.get("dt") or 0.05)
        self.tick = 0
        self.listeners: list = []
        self._times: dict[int, float] = {}
        self._reads: dict[int, list[frozenset[str]]] = defaultdict(list)
        self._steps: dict[int, list[list[str]]] = defaultdict(list)
        self._disturbances: dict[int, list[Disturbance]] = defaultdict(list)
        self.misses: list[str] = []  # what the replay asked for that the record does not have
        self.extra_reads = 0
        fluents: frozenset[str] = frozenset()
        for line in episode.lines:
            kind = line["event"]
            if kind == "Tick":
                t = line["tick"]
                self._times[t] = float(line["time"])
                for count, add, remove in line.get("percepts", ()):
                    fluents = (fluents - frozenset(remove)) | frozenset(add)
                    self._reads[t].extend([fluents] * int(count))
                self._steps[t].extend(line.get("skills", ()))
            elif kind == "Disturbance":
                self._disturbances[line["tick"]].append(Disturbance(
                    line["tick"], line["time"], line.get("say", ""), frozenset(line.get("added", ())),
                    frozenset(line.get("removed", ()))))
        self._last: frozenset[str] = frozenset()
        self._read_at = -1
        self._read_index = 0
        self._step_index: dict[int, int] = defaultdict(int)

    @property
    def time(self) -> float:
        return self._times.get(self.tick, round(self.tick * self.dt, 6))

    def perceive(self) -> WorldState:
        if self._read_at != self.tick:
            self._read_at, self._read_index = self.tick, 0
        reads = self._reads.get(self.tick, [])
        if self._read_index < len(reads):
            self._last = reads[self._read_index]
            self._read_index += 1
        else:
            self.extra_reads += 1
        return WorldState(self._last)

    def skill(self, action: str) -> Skill:
        return self.skills.create(action, self)

    def next_skill_step(self, action: str) -> list[str] | None:
        steps = self._steps.get(self.tick, [])
        i = self._step_index[self.tick]
        if i >= len(steps) or steps[i][0] != action:
            self.misses.append(f"tick {self.tick}: skill step {action}"
                               f" (recorded: {steps[i][0] if i < len(steps) else 'none'})")
            return None
        self._step_index[self.tick] = i + 1
        return steps[i]

    def step(self) -> None:
        self.tick += 1
        for event in self._disturbances.get(self.tick, ()):
            for listener in self.listeners:
                listener(event)

    def close(self) -> None:
        pass


# --- comparing two records --------------------------------------------------------------------

@dataclass(frozen=True)
class Divergence:
    """Where a replay first parted from the record."""

    tick: int
    node: str  # the node's path ("" when the divergence is an event of no node)
    recorded: str
    replayed: str

    def __str__(self) -> str:
        where = f"tick {self.tick}" + (f", node {self.node!r}" if self.node else "")
        return f"{where}: recorded {self.recorded}, replayed {self.replayed}"


def node_paths(lines: Iterable[dict[str, Any]]) -> dict[int, str]:
    """id -> the node's path of names from the root (``a/b/c``; ``#2`` on a repeated name)."""
    names: dict[int, tuple[str, int | None]] = {}
    for line in lines:
        if line["event"] == "Tree":
            for node in line["nodes"]:
                names[node["id"]] = (node["name"], node["parent"])
    paths: dict[int, str] = {}
    seen: dict[str, int] = defaultdict(int)
    for ident in sorted(names):
        name, parent = names[ident]
        path = f"{paths[parent]}/{name}" if parent in paths else name
        seen[path] += 1
        paths[ident] = path if seen[path] == 1 else f"{path}#{seen[path]}"
    return paths


def _per_tick(lines: list[dict[str, Any]]) -> tuple[dict[int, dict[str, str]], dict[int, list[tuple]], list[str]]:
    paths = node_paths(lines)
    order = list(paths.values())
    statuses: dict[int, dict[str, str]] = defaultdict(dict)
    decisions: dict[int, list[tuple]] = defaultdict(list)
    last: dict[str, str] = {}
    for line in lines:
        kind = line["event"]
        if kind == "Tick":
            for ident, (status, _feedback) in line["nodes"].items():  # status changes only, not feedback
                path = paths.get(int(ident), f"#{ident}")
                if last.get(path) != status:
                    statuses[line["tick"]][path] = last[path] = status
        elif kind in DECISIONS:
            decisions[line["tick"]].append((kind, *(_key(line.get(f)) for f in DECISIONS[kind])))
    return statuses, decisions, order


def _key(value: Any) -> Any:
    return tuple(value) if isinstance(value, list) else value


def _say(decision: tuple | None) -> str:
    if decision is None:
        return "nothing"
    kind, *values = decision
    fields = DECISIONS[kind]
    return kind + " " + ", ".join(f"{f}={_show(v)}" for f, v in zip(fields, values, strict=False)
                                  if v not in ("", (), None) and f != "node")  # (the node is named apart)


def _show(value: Any) -> str:
    return " ".join(value) if isinstance(value, tuple) else str(value)


def compare(recorded: list[dict[str, Any]], replayed: list[dict[str, Any]]) -> Divergence | None:
    """The first divergence of ``replayed`` from ``recorded`` (None when they make the same decisions)."""
    rec_status, rec_dec, order = _per_tick(recorded)
    rep_status, rep_dec, order2 = _per_tick(replayed)
    rank = {path: i for i, path in enumerate(order + [p for p in order2 if p not in order])}
    for tick in sorted(set(rec_status) | set(rep_status) | set(rec_dec) | set(rep_dec)):
        # within a tick, a differing decision (a plan, a conflict) says more than the statuses it causes
        da, db = rec_dec.get(tick, []), rep_dec.get(tick, [])
        if da != db:
            i = next(i for i in range(max(len(da), len(db))) if i >= len(da) or i >= len(db) or da[i] != db[i])
            x, y = (da[i] if i < len(da) else None), (db[i] if i < len(db) else None)
            return Divergence(tick, _decision_node(x, y, order), _say(x), _say(y))
        a, b = rec_status.get(tick, {}), rep_status.get(tick, {})
        differing = [p for p in set(a) | set(b) if a.get(p) != b.get(p)]
        if differing:
            path = min(differing, key=lambda p: rank.get(p, len(rank)))
            return Divergence(tick, path, a.get(path, "no change"), b.get(path, "no change"))
    return None


def _decision_node(x: tuple | None, y: tuple | None, paths: list[str]) -> str:
    """The path of the node a decision is about: the plan node (by name), or its step's guard."""
    d = x if x is not None else y
    if d is None or DECISIONS[d[0]][0] != "node":
        return ""
    fields = dict(zip(DECISIONS[d[0]], d[1:], strict=False))
    name = str(fields["node"])
    plan = next((p for p in paths if p == name or p.endswith("/" + name)), name)
    if "step" in fields and "action" in fields:
        guard = f"{int(fields['step']):02d} {fields['action']}"
        found = [p for p in paths if p.startswith(plan + "/") and p.endswith("/" + guard)]
        if found:
            return found[-1]
    return plan


# --- replaying ----------------------------------------------------------------------------------

@dataclass
class ReplayResult:
    episode: Episode
    lines: list[dict[str, Any]] = field(default_factory=list)
    divergence: Divergence | None = None
    wall_s: float = 0.0
    ticks: int = 0
    outcome: str = ""
    replans: int = 0
    misses: list[str] = field(default_factory=list)

    @property
    def same(self) -> bool:
        return self.divergence is None

    @property
    def recorded_wall_s(self) -> float | None:
        done = self.episode.done
        return float(done["wall_s"]) if done is not None and "wall_s" in done else None


def _tree_path(episode: Episode, tree: str | None) -> Path:
    given = tree or episode.header.get("tree")
    if not given:
        raise EpisodeError(f"{episode.path}:1: the Run line names no tree (give --tree FILE)")
    path = Path(given)
    if path.exists() or path.is_absolute():
        return path
    for folder in Path(episode.path).resolve().parents:  # a committed record: relative to the repository
        if (folder / path).exists():
            return folder / path
    return path


@contextlib.contextmanager
def fresh_planners() -> Iterator[None]:
    """Plan as a new process would: with no grounding pooled by earlier planners.

    The planner keeps a process-wide pool of groundings (``kejia_bt.planning.planner._POOL``),
    and a pooled grounding (a wider one, say) may break ties between equally short plans
    otherwise than a fresh one: a record made by ``kejia run`` (a new process) is replayed as
    such. The pool is set aside meanwhile and put back after."""
    from kejia_bt.planning import planner as module

    pool = getattr(module, "_POOL", None)
    if not isinstance(pool, dict):
        yield
        return
    saved = dict(pool)
    pool.clear()
    try:
        yield
    finally:
        pool.clear()
        pool.update(saved)


def replay(episode: Episode, *, tree: str | None = None) -> ReplayResult:
    """Run the episode's tree against a :class:`ReplayWorld` of it and compare the decisions
    (with a fresh planner: :func:`fresh_planners`)."""
    with fresh_planners():
        return _replay(episode, tree)


def _replay(episode: Episode, tree: str | None) -> ReplayResult:
    from kejia_bt.executive import Executive
    from kejia_bt.planning.plan import Constraint
    from kejia_bt.trees import load_tree

    header = episode.header
    options = header.get("options") or {}
    path = _tree_path(episode, tree)
    if not path.exists():
        raise EpisodeError(f"{episode.path}:1: the tree {path} it ran is not here (give --tree FILE)")
    root = load_tree(path)
    world = ReplayWorld(episode)
    recorder = EpisodeRecorder(None, {k: v for k, v in header.items()
                                      if k not in ("event", "tick", "time", "format", "version", "started_us")})
    recorded_ticks = max((line["tick"] for line in episode.lines), default=0)
    executive = Executive(recorder.wrap(world), max_replans=int(options.get("max_replans", 10)),
                          time_limit=options.get("time_limit"), max_ticks=recorded_ticks + 5,
                          extra_goals=tuple(options.get("goals", ())), facts=tuple(options.get("facts", ())),
                          extra_constraints=tuple(Constraint(c["rule"], c.get("label", ""))
                                                  for c in options.get("constraints", ())),
                          strict=bool(options.get("strict", False)))
    recorder.attach(root, executive)
    executive.listeners.append(recorder.event)
    world.listeners.extend(executive.listeners)
    start = time.perf_counter()
    result = executive.run(root, on_tick=lambda tree: recorder.tick(tree, world))
    wall = time.perf_counter() - start
    recorded = [line for line in episode.lines if line["event"] != "Dialogue"]
    return ReplayResult(episode, recorder.lines, compare(recorded, recorder.lines), wall, result.ticks,
                        result.outcome.value, result.replans, world.misses)
