"""Helpers to unit-test one behaviour or a small tree without the rest of the system.

Example (the README runs this very test)::

    from kejia_bt.testing import ScriptedWorld, tick_until_done
    from kejia_bt.bt import ActionLeaf
    from py_trees.common import Status

    def test_leaf_runs_its_skill_to_success():
        world = ScriptedWorld(outcomes={"open(oven)": ["running", "running", "success"]})
        leaf = ActionLeaf("open", "open(oven)")
        leaf.setup(world=world)
        assert tick_until_done(leaf, world, max_ticks=10) == 3
        assert leaf.status == Status.SUCCESS
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

import py_trees
from py_trees.common import Status

from kejia_bt.planning.plan import NoPlan, Plan
from kejia_bt.planning.state import WorldState
from kejia_bt.skills.base import Skill, SkillRegistry, SkillStatus, parse_action


class TickCapReached(AssertionError):
    """A tree was still running when its tick cap ran out."""


def tick_until_done(root: py_trees.behaviour.Behaviour, world=None, max_ticks: int = 1000) -> int:
    """Tick ``root`` (stepping ``world`` between ticks) until it stops running; return the ticks.

    Raises:
        TickCapReached: still RUNNING after ``max_ticks`` (the cap is asserted, never silent).
    """
    for n in range(1, max_ticks + 1):
        root.tick_once()
        if root.status not in (Status.RUNNING, Status.INVALID):
            return n
        if world is not None:
            world.step()
    raise TickCapReached(f"{root.name} still {root.status.value} after {max_ticks} ticks")


class ScriptedSkill(Skill):
    """A skill whose step results are a script: e.g. ``["running", "success"]``; it repeats the last."""

    def __init__(self, world, script: Sequence[str]) -> None:
        super().__init__(world)
        self.script = [SkillStatus(s) for s in script] or [SkillStatus.SUCCESS]
        self.steps = 0
        self.stopped = False

    def on_step(self) -> SkillStatus:
        status = self.script[min(self.steps, len(self.script) - 1)]
        self.steps += 1
        self.feedback = f"{self.action}: step {self.steps}"
        if status is SkillStatus.FAILURE:
            return self.fail(f"{self.action}: scripted failure")
        return status

    def on_stop(self) -> None:
        self.stopped = True


class ScriptedWorld:
    """A world with a fixed (settable) percept and scripted skills: no planner, no clingo.

    Args:
        percept: what perception reports; change it with :meth:`see`.
        outcomes: action (ASP text or name) -> the script of its skill's step results.
    """

    def __init__(self, percept: Iterable[str] = (), outcomes: dict[str, Sequence[str]] | None = None, dt: float = 0.05) -> None:
        self.state = WorldState.of(percept)
        self.outcomes = dict(outcomes or {})
        self.dt = dt
        self.tick = 0
        self.domains: tuple[str, ...] = ()
        self.skills = SkillRegistry()
        self.created: list[ScriptedSkill] = []

    @property
    def time(self) -> float:
        return self.tick * self.dt

    def see(self, add: Iterable[str] = (), remove: Iterable[str] = ()) -> None:
        self.state = self.state.with_changes(WorldState.of(add).fluents, WorldState.of(remove).fluents)

    def perceive(self) -> WorldState:
        return self.state

    def skill(self, action: str) -> Skill:
        script = self.outcomes.get(action, self.outcomes.get(parse_action(action)[0], ["success"]))
        skill = ScriptedSkill(self, script)
        self.created.append(skill)
        return skill

    def step(self) -> None:
        self.tick += 1

    def close(self) -> None:
        pass


class ScriptedPlanner:
    """Stands in for :class:`~kejia_bt.planning.Planner`: returns the given results in turn."""

    def __init__(self, results: Sequence[Plan | NoPlan], observable: Iterable[str] = (), initial: WorldState | None = None) -> None:
        self.results = list(results)
        self.calls: list[WorldState] = []
        self.observable = frozenset(observable)
        self.initial = initial or WorldState()
        self.goals: tuple[str, ...] = ()

    def plan(self, state=None, goals=None, constraints=(), **_):
        self.calls.append(state)
        return self.results.pop(0) if len(self.results) > 1 else self.results[0]


def symbolic_world(domain: str | Path, state: Iterable[str] | WorldState, **kwargs):
    """A :class:`~kejia_bt.worlds.symbolic.SymbolicWorld` of ``domain`` starting in ``state``
    (the domain needs its static facts: pass ``instance=`` too when they live there)."""
    from kejia_bt.worlds.symbolic import SymbolicWorld

    start = state if isinstance(state, WorldState) else WorldState.of(state)
    return SymbolicWorld(domain, kwargs.pop("instance", None), state=start, **kwargs)
