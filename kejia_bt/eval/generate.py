"""Disturbances generated from the action theory alone, each case an ordinary scenario file.

A suite's ``generate = { n = 100, per_episode = [1, 3], seed = 0 }`` asks for ``n`` cases of a
tree's task. Each case is made by running the tree once in the symbolic world with a scenario
that decides, as the run goes, what a person does (:class:`_Generating`): at random moments it
picks one of

* **a fluent that flips** or **an object that moves**: an observable fluent of the domain is
  made true or false, and the domain's own state constraints (``#program check(t)``) decide
  what else must change with it (:meth:`Planner.nearest_consistent`: putting the cup on the
  counter takes it off the table; taking it away leaves it nowhere);
* **an action that fails**: the running action fails when it ends (a person holds the door).

It fires a change either at a tick (``at_tick``) or while an action runs (``during``, with
``after_ticks``), and only where that trigger cannot have fired earlier in the run, so that
the file written from what happened replays the same run under ``kejia run --scenario FILE``.
Only observable fluents change (what the robot cannot perceive it cannot be asked to repair).

**The expected outcome is the planner's, not that run's.** Right after each change the
planner is asked whether the goal can still be reached from the world's true state (the tree's
first ``<Plan>`` node's goals, constraints and horizon): when it can, the case must end in
success; when it cannot, no further disturbance is made and the case must end ``no plan`` with
the planner's explanation. The generating run is used only to learn the world's state at the
moment of each change (a ``during`` trigger and the literal ``add``/``remove`` lists must be
right for the course the robot takes); its own outcome is never looked at. Cases are
deterministic: case ``i`` of seed ``s`` is the same file on every machine.
"""

from __future__ import annotations

import json
import os
import random
from dataclasses import dataclass, field
from pathlib import Path

import py_trees

from kejia_bt.events import Outcome
from kejia_bt.planning.plan import Plan
from kejia_bt.planning.planner import Planner
from kejia_bt.planning.state import WorldState
from kejia_bt.worlds.scenario import Disturbance, Scenario

TICKS = 3
"""Ticks each action takes in a generated case (written into the file's ``[ticks]``)."""

WEIGHTS = {"during": 0.45, "at_tick": 0.30, "fail": 0.25}
"""How often each kind of disturbance is drawn."""


@dataclass
class Event:
    """One thing that happened in the generating run, as the scenario file will say it."""

    kind: str  # "during", "at_tick", "fail"
    say: str
    add: tuple[str, ...] = ()
    remove: tuple[str, ...] = ()
    tick: int = 0
    action: str = ""
    after_ticks: int = 1
    verdict: str = ""  # the planner's, right after a change


@dataclass
class Case:
    """A generated scenario: its TOML text and what the planner expects of it."""

    index: int
    text: str
    expect_outcome: str
    expect_reason: str
    events: list[Event] = field(default_factory=list)


def fresh_planners() -> None:
    """Empty the process's pool of groundings (``kejia_bt.planning.planner._POOL``): the next
    planners ground afresh, as in a new ``kejia run`` process. A pooled grounding may break ties
    between equally short plans otherwise, and then an episode (and a generated case's
    ``during`` triggers) would not replay alone as it ran here."""
    from kejia_bt.planning import planner as module

    pool = getattr(module, "_POOL", None)
    if isinstance(pool, dict):
        pool.clear()


def _move_of(fluent: str) -> tuple[str, str] | None:
    """``on(cup,table)`` -> ``("on", "cup")``: a fluent's name and first argument (None if it has none)."""
    name, _, rest = fluent.partition("(")
    if not rest:
        return None
    first = rest.rstrip(")").split(",")[0]
    return name, first


class _Generating(Scenario):
    """A scenario that makes its disturbances up as the symbolic world runs (see the module)."""

    def __init__(self, rng: random.Random, world_planner: Planner, oracle: Planner, goals: tuple[str, ...],
                 constraints: tuple, horizon: int, targets: list[int], kinds: list[str]) -> None:
        super().__init__(description="(generating)", ticks={"default": TICKS})
        self.rng = rng
        self.planner = world_planner
        self.oracle = oracle
        self.goals, self.constraints, self.horizon = goals, constraints, horizon
        self.targets = targets  # ticks at or after which the next event is due
        self.kinds = kinds
        self.events: list[Event] = []
        self.world = None  # set once the world exists
        self.seen: set[tuple[str, int]] = set()  # (action, elapsed) the run has passed
        self.completed: set[str] = set()  # actions that have ended (fail_now was asked)
        self.to_fail: str | None = None  # the running action, when it is to fail as it ends
        self.unreachable = ""  # the planner's explanation once the goal cannot be reached
        self.verdict = ""

    def _change(self, state: WorldState) -> tuple[tuple[str, ...], tuple[str, ...]] | None:
        """A consistent change of observable fluents, drawn at random (None if none was found)."""
        observable = sorted(self.planner.observable)
        held = {_move_of(f) for f in state.fluents}
        moves = [f for f in observable if f not in state.fluents and _move_of(f) in held]
        for _ in range(40):
            draw = self.rng.random()
            held_observable = sorted(state.fluents & self.planner.observable)
            if moves and draw < 0.4:
                pool = moves  # an object (or the robot) is somewhere else
            elif held_observable and draw < 0.6:
                pool = held_observable  # something stops holding (a thing taken away)
            else:
                pool = observable  # any fluent flips
            fluent = self.rng.choice(pool)
            if fluent in state.fluents:
                new = self.planner.nearest_consistent(state, drop=[fluent])
            else:
                new = self.planner.nearest_consistent(state, keep=[fluent])
            if new is None or new == state:
                continue
            add, remove = new.fluents - state.fluents, state.fluents - new.fluents
            if (add | remove) - self.planner.observable:
                continue
            return tuple(sorted(add)), tuple(sorted(remove))
        return None

    def _say(self, add: tuple[str, ...], remove: tuple[str, ...]) -> str:
        moved = {_move_of(f) for f in add} & {_move_of(f) for f in remove}
        what = " ".join([*(f"+{f}" for f in add), *(f"-{f}" for f in remove)])
        if moved:
            name, thing = sorted(m for m in moved if m)[0]
            return f"a person moves {thing} ({what})"
        if not add:
            return f"a person takes something away ({what})"
        return f"a person changes the world ({what})"

    def _judge(self, state: WorldState) -> None:
        result = self.oracle.plan(state, self.goals, self.constraints, horizon=self.horizon)
        if isinstance(result, Plan):
            self.verdict = f"the goal is reachable after the last disturbance: {len(result)} steps"
        else:
            self.unreachable = result.explanation
            self.verdict = result.explanation

    def due(self, tick: int, action: str | None, elapsed: int, stage: str | None = None) -> list[Disturbance]:
        passed = (action, elapsed) in self.seen
        if action is not None:
            self.seen.add((action, elapsed))
        if self.unreachable or not self.targets or tick < self.targets[0]:
            return []
        kind = self.kinds[0]
        if kind == "fail":
            if action is None or action in self.completed or self.to_fail is not None:
                return []
            self.to_fail = action
            self._next()
            return []
        if kind == "during" and (action is None or passed or elapsed >= TICKS):
            return []
        assert self.world is not None
        change = self._change(self.world.state)
        if change is None:
            self._next()
            return []
        add, remove = change
        say = self._say(add, remove)
        if kind == "during":
            event = Event("during", say, add, remove, action=action or "", after_ticks=elapsed)
        else:
            event = Event("at_tick", say, add, remove, tick=tick)
        self.events.append(event)
        self._next()
        self._judge(self.world.state.with_changes(add, remove))
        event.verdict = self.verdict
        return [Disturbance(say=say, add=add, remove=remove, happened=1)]

    def _next(self) -> None:
        self.targets.pop(0)
        self.kinds.pop(0)

    def fail_now(self, action: str) -> str | None:
        first = action not in self.completed
        self.completed.add(action)
        if self.to_fail == action and first:
            self.to_fail = None
            self.events.append(Event("fail", "a person gets in the way", action=action))
            return "a person gets in the way (generated)"
        return None


def _toml(value) -> str:
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    return json.dumps(str(value), ensure_ascii=True)


def _text(case_index: int, seed: int, tree: str, domain: str, events: list[Event], outcome: str, reason: str) -> str:
    changes = sum(e.kind != "fail" for e in events)
    fails = len(events) - changes
    lines = [
        f"# Generated by kejia eval from the action theory of {domain} for {tree}: seed {seed}, case {case_index}.",
        "# Replay alone: kejia run TREE --scenario THIS_FILE. The expected outcome is the planner's verdict on",
        "# the world's state right after the last change (reachable: success; unreachable: no plan).",
        f"description = {_toml(f'generated case {case_index} (seed {seed}): {changes} change(s), {fails} failure(s)')}",
        "",
        "[expect]",
        f"outcome = {_toml(outcome)}",
        f"reason = {_toml(reason)}",
        "",
        "[ticks]",
        f"default = {TICKS}",
    ]
    for e in events:
        if e.kind == "fail":
            lines += ["", "[[failure]]", f"action = {_toml(e.action)}", "times = 1",
                      f"reason = {_toml('a person gets in the way (generated)')}"]
            continue
        lines += ["", "[[disturbance]]", f"say = {_toml(e.say)}"]
        if e.kind == "during":
            lines += [f"during = {_toml(e.action)}", f"after_ticks = {e.after_ticks}"]
        else:
            lines += [f"at_tick = {e.tick}"]
        lines += [f"add = {_toml(list(e.add))}", f"remove = {_toml(list(e.remove))}"]
        if e.verdict:
            lines += [f"# the planner, right after: {e.verdict}"]
    return "\n".join(lines) + "\n"


_NOMINAL: dict[tuple, int] = {}


class Generator:
    """Makes the generated cases of one tree (its first ``<Plan>`` node's task).

    Args:
        tree: the tree file.
        seed: the generator's seed (case ``i`` depends on ``seed`` and ``i`` only).
        per_episode: the fewest and most disturbances a case has (changes and failures).
        max_replans, time_limit: the executive's limits in the generating run (as in the episodes).

    Its planners (the world's physics, the state repair, the planner that judges) keep what
    their solvers learned from call to call: make a generator per case (it costs a few ms) so
    that a case depends on its seed and index alone, never on the cases made before it in the
    process, and a long-lived worker's memory does not grow with them.
    """

    def __init__(self, tree: str | Path, *, seed: int = 0, per_episode: tuple[int, int] = (1, 3),
                 max_replans: int = 10, time_limit: float | None = None) -> None:
        from kejia_bt.cli.run_cmd import _plan_nodes
        from kejia_bt.trees import load_tree

        self.tree = os.path.normpath(tree)
        self.seed, self.per_episode = seed, per_episode
        self.max_replans, self.time_limit = max_replans, time_limit
        node = _plan_nodes(load_tree(tree))[0]
        self.domain, self.instance = os.path.normpath(node.domain), node.instance
        self.world_planner = Planner(node.domain, node.instance)
        self.oracle = Planner(node.domain, node.instance)
        self.goals = tuple(node.goals or self.oracle.goals)
        self.constraints = tuple(node.constraints)
        self.horizon = node.horizon

    def _run(self, scenario: Scenario):
        from kejia_bt.executive import Executive
        from kejia_bt.trees import load_tree
        from kejia_bt.worlds.symbolic import SymbolicWorld

        py_trees.blackboard.Blackboard.clear()
        root = load_tree(self.tree)
        world = SymbolicWorld(self.domain, self.instance, scenario=scenario, ticks_per_action=TICKS,
                              planner=self.world_planner)
        fresh_planners()  # the executive must plan as the case's replay will, in a new process
        if isinstance(scenario, _Generating):
            scenario.world = world
        executive = Executive(world, max_replans=self.max_replans, time_limit=self.time_limit)
        try:
            return executive.run(root), world
        finally:
            world.close()

    def nominal_ticks(self) -> int:
        """Ticks of the undisturbed run (the span the disturbances' moments are drawn from; one
        run per tree and limits in a process)."""
        key = (self.tree, self.max_replans, self.time_limit)
        if key not in _NOMINAL:
            result, world = self._run(Scenario(ticks={"default": TICKS}))
            _NOMINAL[key] = max(2, world.tick)
        return _NOMINAL[key]

    def case(self, index: int) -> Case:
        """Case ``index``: the scenario file's text and the planner's expected outcome."""
        rng = random.Random(f"kejia-eval:{self.seed}:{index}")
        low, high = self.per_episode
        count = rng.randint(low, high)
        span = self.nominal_ticks()
        targets = sorted(rng.randint(1, span - 1) for _ in range(count))
        kinds = rng.choices(list(WEIGHTS), weights=list(WEIGHTS.values()), k=count)
        gen = _Generating(rng, self.world_planner, self.oracle, self.goals, self.constraints, self.horizon,
                          targets, kinds)
        self._run(gen)
        if gen.unreachable:
            outcome, reason = Outcome.NO_PLAN.value, gen.unreachable
        else:
            outcome = Outcome.SUCCESS.value
            reason = gen.verdict or "the goal is reachable: only failures, no change of the world"
        text = _text(index, self.seed, self.tree, str(self.domain), gen.events, outcome, reason)
        return Case(index, text, outcome, reason, gen.events)
