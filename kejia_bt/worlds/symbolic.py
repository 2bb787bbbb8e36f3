"""The symbolic world: pure Python, with the domain's own effect rules (through clingo) as physics.

Any domain file runs here with no code: each ASP action becomes a :class:`SymbolicSkill` that
takes a configurable number of ticks and then applies the action by the domain's rules (failing
if its conditions do not hold). A scenario scripts people (fluents added or removed at a tick
or while an action runs) and failures. Perception reports the observable fluents exactly.
"""

from __future__ import annotations

from pathlib import Path

from kejia_bt.errors import close_matches, quoted
from kejia_bt.events import Disturbance as DisturbanceEvent
from kejia_bt.planning.planner import Planner
from kejia_bt.planning.state import WorldState
from kejia_bt.skills.base import Skill, SkillRegistry, SkillStatus, parse_action
from kejia_bt.worlds.scenario import Scenario, ScenarioError, action_matches


class SymbolicSkill(Skill):
    """Any action: wait its ticks, then apply it by the domain's rules."""

    def on_start(self) -> None:
        world: SymbolicWorld = self.world  # type: ignore[assignment]
        self.total = world.ticks_for(self.action)
        self.elapsed = 0
        world.running = self

    def on_step(self) -> SkillStatus:
        world: SymbolicWorld = self.world  # type: ignore[assignment]
        if world.planner.apply(world.state, self.action) is None:
            world.running = None
            return self.fail(f"{self.action}: its conditions do not hold")
        self.elapsed += 1
        self.progress = self.elapsed / self.total
        self.feedback = f"{self.action} {self.elapsed}/{self.total}"
        if self.elapsed < self.total:
            return SkillStatus.RUNNING
        world.running = None
        reason = world.scenario.fail_now(self.action)
        if reason:
            return self.fail(f"{self.action} failed: {reason}")
        after = world.planner.apply(world.state, self.action)
        assert after is not None
        world.state = after
        return SkillStatus.SUCCESS

    def on_stop(self) -> None:
        world: SymbolicWorld = self.world  # type: ignore[assignment]
        if world.running is self:
            world.running = None


class SymbolicWorld:
    """A world for any domain: its state is a set of fluents, its physics the domain's rules.

    Args:
        domain, instance: the ASP files; the instance's ``h(F,0)`` facts are the true start state.
        scenario: scripted disturbances and failures (and the initial differences).
        ticks_per_action: default duration of an action, in ticks.
        dt: seconds of world time per tick.
        state: a start state that replaces the instance's.
    """

    def __init__(self, domain: str | Path, instance: str | Path | None = None, *, scenario: Scenario | None = None,
                 ticks_per_action: int = 3, dt: float = 0.05, state: WorldState | None = None, planner: Planner | None = None) -> None:
        self.planner = planner or Planner(domain, instance)
        self.domains: tuple[str, ...] = (Path(domain).stem,)
        self.scenario = scenario or Scenario()
        self.dt = dt
        self.tick = 0
        self.ticks_per_action = ticks_per_action
        self.running: SymbolicSkill | None = None
        self.listeners: list = []
        start = state if state is not None else self.planner.initial
        sc = self.scenario
        for fluent in (*sc.initial_add, *sc.initial_remove):
            self._known(fluent, f"{sc.at('initial')}: [initial]")
        self.state = start.with_changes(self.scenario.initial_add, self.scenario.initial_remove)
        for d in sc.disturbances:
            for fluent in (*d.add, *d.remove):
                self._known(fluent, f"{sc.at(d.line)}: disturbance {quoted(d.say, 40)}")
            if d.during is not None:
                self._known_action(d.during, f"{sc.at(d.line)}: disturbance {quoted(d.say, 40)}")
        for f in sc.failures:
            self._known_action(f.action, f"{sc.at(f.line)}: failure")
        for name in sc.ticks:
            if name != "default":
                self._known_action(name, f"{sc.at('ticks.' + name)}: [ticks]")
        if (sc.initial_add or sc.initial_remove) and not self.planner.consistent(self.state):
            raise ScenarioError(f"{sc.at('initial')}: [initial]: the world's state it makes breaks the integrity "
                                f"rules of {Path(domain)} (what it adds must replace what it contradicts: remove "
                                "that too)")
        self.skills = SkillRegistry()
        for name in {parse_action(a)[0] for a in self.planner.actions}:
            self.skills.register(name, SymbolicSkill)

    def _known(self, fluent: str, where: str) -> None:
        if WorldState.of([fluent]).fluents - self.planner.fluents:
            raise ScenarioError(f"{where}: {fluent} is not a fluent of the domain{close_matches(fluent, self.planner.fluents)}")

    def _known_action(self, pattern: str, where: str) -> None:
        names = {parse_action(a)[0] for a in self.planner.actions}
        if not any(action_matches(pattern, a) for a in self.planner.actions):
            raise ScenarioError(f"{where}: no action {pattern}{close_matches(pattern, names | set(self.planner.actions))}")

    @property
    def time(self) -> float:
        return self.tick * self.dt

    @property
    def observable(self) -> frozenset[str]:
        return self.planner.observable

    def ticks_for(self, action: str) -> int:
        return max(1, self.scenario.ticks_for(action, self.ticks_per_action))

    def perceive(self) -> WorldState:
        return self.state.restrict(self.planner.observable)

    def skill(self, action: str) -> Skill:
        return self.skills.create(action, self)

    def disturb(self, say: str, add=(), remove=()) -> None:
        """A person changes the world now."""
        self.state = self.state.with_changes(add, remove)
        event = DisturbanceEvent(self.tick, self.time, say, frozenset(add), frozenset(remove))
        for listener in self.listeners:
            listener(event)

    def step(self) -> None:
        self.tick += 1
        running = self.running
        for d in self.scenario.due(self.tick, running.action if running else None, running.elapsed if running else 0):
            # an ``act`` (push the arm, turn a camera, ...) has no symbolic effect here
            self.disturb(d.say, WorldState.of(d.add).fluents, WorldState.of(d.remove).fluents)

    def close(self) -> None:
        self.running = None
