"""The world interface the executive runs against: perception, skills, one clock, ``step()``.

Two worlds implement it: :class:`kejia_bt.worlds.symbolic.SymbolicWorld` (pure Python, the
domain's own rules as physics) and ``sim.world.SapienWorld`` (the simulated kitchen).
The world's clock is the only clock: trees, timeouts and logs read :attr:`World.time`.

A world may also offer ``constrain(constraints)``: the executive calls it with the user
constraints in force (the trees' and the spoken ones) before the first tick, so skills can keep
them below the plan's level too (the simulated kitchen's path planner keeps out of a room that
a constraint forbids the robot to be in or go to).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from kejia_bt.planning.state import WorldState
from kejia_bt.skills.base import Skill, SkillRegistry


@runtime_checkable
class World(Protocol):
    """What a world offers the executive.

    Attributes:
        domains: stems of the domain files whose actions this world can execute ("kitchen").
        skills: the registry of skills for those actions.
        dt: seconds of world time per control step (one tick = one step).
        tick: control steps taken since reset.
    """

    domains: tuple[str, ...]
    skills: SkillRegistry
    dt: float
    tick: int

    @property
    def time(self) -> float:
        """World time in seconds (``tick * dt``)."""
        ...

    def perceive(self) -> WorldState:
        """The current percept: the fluents perception reports now (observable ones)."""
        ...

    def skill(self, action: str) -> Skill:
        """A fresh skill instance to execute ``action`` (ASP text) in this world."""
        ...

    def step(self) -> None:
        """Advance the world by one control step (physics, people, scripted disturbances)."""
        ...

    def close(self) -> None:
        """Release what the world holds (a simulator, a renderer)."""
        ...
