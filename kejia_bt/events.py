"""Typed events of a run: the live view, the JSONL log and the tests all read these."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any


class Outcome(enum.Enum):
    SUCCESS = "success"  # the goal holds
    NO_PLAN = "no plan"  # the planner explained why there is none
    GAVE_UP = "gave up"  # replan budget or time limit spent
    FAILED = "failed"  # the tree failed for another reason (a fixed node failed)


@dataclass(frozen=True)
class Event:
    tick: int
    time: float

    @property
    def event_type(self) -> str:
        return type(self).__name__

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"event": self.event_type}
        for key, value in self.__dict__.items():
            out[key] = _jsonable(value)
        return out


def _jsonable(value: Any) -> Any:
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, (frozenset, set)):
        return sorted(value)
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    return value


@dataclass(frozen=True)
class PlanMade(Event):
    node: str
    actions: tuple[str, ...]
    latency_s: float
    reason: str = "initial"


@dataclass(frozen=True)
class StepStarted(Event):
    node: str
    step: int
    action: str


@dataclass(frozen=True)
class StepFinished(Event):
    node: str
    step: int
    action: str
    status: str


@dataclass(frozen=True)
class ConflictDetected(Event):
    node: str
    step: int
    action: str
    kind: str
    expected: frozenset[str] = field(default_factory=frozenset)
    unexpected: frozenset[str] = field(default_factory=frozenset)
    reason: str = ""


@dataclass(frozen=True)
class BeliefUpdated(Event):
    """The world differs from the belief, but the rest of the plan is still the shortest way to
    the goal from what was seen: the belief is corrected and the running action goes on."""

    node: str
    step: int
    action: str
    expected: frozenset[str] = field(default_factory=frozenset)
    unexpected: frozenset[str] = field(default_factory=frozenset)
    latency_s: float = 0.0


@dataclass(frozen=True)
class Replanned(Event):
    node: str
    latency_s: float  # from detection to the first tick of the new tree
    plan_latency_s: float  # the planner's share
    steps: int


@dataclass(frozen=True)
class NoPlanFound(Event):
    node: str
    status: str
    explanation: str
    state: frozenset[str] = field(default_factory=frozenset)  # the belief it planned from


@dataclass(frozen=True)
class Dialogue(Event):
    """A question the robot asked back about the user's command, and the answer it got."""

    question: str
    answer: str


@dataclass(frozen=True)
class Disturbance(Event):
    say: str
    added: frozenset[str] = field(default_factory=frozenset)
    removed: frozenset[str] = field(default_factory=frozenset)


@dataclass(frozen=True)
class Done(Event):
    outcome: Outcome
    reason: str
    replans: int
