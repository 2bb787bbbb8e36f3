"""Plans and planning results: immutable values that cross from the planner to the executive."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from kejia_bt.planning.state import WorldState


@dataclass(frozen=True)
class Constraint:
    """A user constraint: an ASP rule over one step ``t`` (``T`` is read as ``t``).

    Attributes:
        rule: the rule text, e.g. ``":- occurs(open(oven),t)."``.
        label: words for explanations (the sentence it came from); the rule text when empty.
        origin: where it was given, for messages about it (``--constraint``, a tree's
            ``file:line: node/path``); not part of its identity.
    """

    rule: str
    label: str = ""
    origin: str = field(default="", compare=False)

    @property
    def name(self) -> str:
        return self.label or self.rule

    def __str__(self) -> str:
        return self.rule


@dataclass(frozen=True)
class PlanStep:
    """One step of a plan: ``occurs(action, index)`` takes ``before`` (s_{i-1}) to ``after`` (s_i)."""

    index: int
    action: str
    before: WorldState
    after: WorldState

    @property
    def added(self) -> frozenset[str]:
        return self.after.fluents - self.before.fluents

    @property
    def removed(self) -> frozenset[str]:
        return self.before.fluents - self.after.fluents

    def __str__(self) -> str:
        return f"occurs({self.action},{self.index})"


class PlanStatus(enum.Enum):
    """Why planning ended."""

    SOLVED = "solved"
    NO_PLAN = "no plan"  # unsatisfiable within the horizon
    TIMEOUT = "timeout"
    INCONSISTENT_STATE = "inconsistent state"


@dataclass(frozen=True)
class Plan:
    """A shortest plan: the paper's sequence s0, a0, s1, ..., a(n-1), sn.

    Attributes:
        initial: s0, the state the plan starts from.
        steps: the actions with the predicted state before and after each.
        goals: the goal fluents the last state satisfies.
        elapsed: seconds spent planning (wall clock; a statistic, never the world's time).
    """

    initial: WorldState
    steps: tuple[PlanStep, ...]
    goals: tuple[str, ...] = ()
    constraints: tuple[Constraint, ...] = ()
    elapsed: float = 0.0
    status: PlanStatus = field(default=PlanStatus.SOLVED)

    ok = True

    @property
    def states(self) -> tuple[WorldState, ...]:
        return (self.initial, *(s.after for s in self.steps))

    @property
    def final(self) -> WorldState:
        return self.steps[-1].after if self.steps else self.initial

    @property
    def actions(self) -> tuple[str, ...]:
        return tuple(s.action for s in self.steps)

    def __len__(self) -> int:
        return len(self.steps)

    def to_asp(self) -> str:
        """The plan as ``occurs(A,T).`` facts."""
        return " ".join(f"{step}." for step in self.steps)


@dataclass(frozen=True)
class NoPlan:
    """Planning ended without a plan; ``explanation`` says why in words.

    Attributes:
        status: NO_PLAN, TIMEOUT or INCONSISTENT_STATE.
        explanation: one sentence for the user.
        horizon: the largest number of steps searched.
        core: the goals/constraints (or, for an inconsistent state, the fluents) that conflict.
    """

    status: PlanStatus
    explanation: str
    horizon: int = 0
    core: tuple[str, ...] = ()
    elapsed: float = 0.0

    ok = False

    def __str__(self) -> str:
        return self.explanation
