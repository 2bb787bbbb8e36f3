"""The skill interface: ``start``, one bounded ``step`` per tick, ``stop`` to cancel.

An ASP action ``open(oven)`` runs as the skill registered for the name ``open`` with the
arguments ``("oven",)``. A skill never blocks: each :meth:`Skill.step` does one control step's
worth of work and says whether it is still running; :meth:`Skill.stop` cancels (the behaviour
tree calls it when the leaf is terminated with INVALID).
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import clingo

from kejia_bt.errors import KejiaError, close_matches, quoted

if TYPE_CHECKING:
    from kejia_bt.world import World


class SkillStatus(enum.Enum):
    RUNNING = "running"
    SUCCESS = "success"
    FAILURE = "failure"


def parse_action(action: str) -> tuple[str, tuple[str, ...]]:
    """``"put_in(cup,oven)"`` -> ``("put_in", ("cup", "oven"))``."""
    from kejia_bt.planning.state import normalise

    try:
        symbol = clingo.parse_term(normalise(action))
    except (ValueError, RuntimeError):
        raise KejiaError(f"action {quoted(action)} is not a ground ASP term") from None
    return symbol.name, tuple(str(a) for a in symbol.arguments)


class Skill:
    """Base class of skills. Subclasses override :meth:`on_start`, :meth:`on_step`, :meth:`on_stop`.

    Attributes:
        name: the ASP action name this skill serves.
        feedback: a short text for the live view ("opening the door: 40 deg").
        progress: 0..1 when the skill can tell.
        failure: why it failed, when it did.
        phase: the stage it is in, for skills that have stages ("approach"; "" otherwise):
            scenario files can time a disturbance by it.
    """

    name = "skill"

    def __init__(self, world: World) -> None:
        self.world = world
        self.action = ""
        self.args: tuple[str, ...] = ()
        self.feedback = ""
        self.progress = 0.0
        self.failure = ""
        self.phase = ""
        self.running = False

    def start(self, action: str) -> None:
        """Begin executing ``action`` (ASP text); does no waiting."""
        self.action = action
        _, self.args = parse_action(action)
        self.feedback, self.progress, self.failure = "", 0.0, ""
        self.running = True
        self.on_start()

    def step(self) -> SkillStatus:
        """One bounded slice of work (one control step)."""
        status = self.on_step()
        if status is not SkillStatus.RUNNING:
            self.running = False
        return status

    def stop(self) -> None:
        """Cancel: leave the robot safe (stop moving, hold what it holds)."""
        if self.running:
            self.running = False
            self.on_stop()

    def fail(self, why: str) -> SkillStatus:
        self.failure = why
        self.feedback = why
        return SkillStatus.FAILURE

    # hooks
    def on_start(self) -> None:
        """Start the work (send a goal to a controller)."""

    def on_step(self) -> SkillStatus:
        raise NotImplementedError

    def on_stop(self) -> None:
        """Cancel what on_start started."""


SkillFactory = Callable[["World"], Skill]


@dataclass
class SkillRegistry:
    """Maps ASP action names to skill factories. One registry per world kind."""

    factories: dict[str, SkillFactory] = field(default_factory=dict)

    def register(self, name: str, factory: SkillFactory) -> None:
        self.factories[name] = factory

    def names(self) -> frozenset[str]:
        return frozenset(self.factories)

    def create(self, action: str, world: World) -> Skill:
        name, _ = parse_action(action)
        factory = self.factories.get(name)
        if factory is None:
            raise KejiaError(
                f"no skill for action {action} in {type(world).__name__}{close_matches(name, self.factories)}"
            )
        return factory(world)

    def missing(self, action_names: Iterable[str]) -> list[str]:
        return sorted(set(action_names) - set(self.factories))

    def __contains__(self, name: Any) -> bool:
        return name in self.factories
