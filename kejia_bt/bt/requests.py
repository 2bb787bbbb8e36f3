"""Replan requests: what a guard posts on the blackboard when belief and percept part ways."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field


class ReplanKind(enum.Enum):
    CONFLICT = "conflict"  # the percept contradicts the predicted state (before or while acting)
    ACTION_FAILED = "action_failed"  # the skill reported failure
    EFFECT_MISSING = "effect_missing"  # the skill succeeded but its predicted effects are not seen


@dataclass(frozen=True)
class ReplanRequest:
    """Why a plan step failed.

    Attributes:
        step: the plan step's index (1-based, as in ``occurs(A,step)``).
        action: the step's action.
        kind: conflict, action_failed or effect_missing.
        expected: believed fluents that perception does not report.
        unexpected: reported fluents the belief does not hold.
        tick: the world tick at which it was detected.
        detected_at: wall-clock ``perf_counter`` at detection (for latency statistics only).
        reason: the skill's words for a failure.
    """

    step: int
    action: str
    kind: ReplanKind
    expected: frozenset[str] = field(default_factory=frozenset)
    unexpected: frozenset[str] = field(default_factory=frozenset)
    tick: int = 0
    detected_at: float = 0.0
    reason: str = ""

    def describe(self) -> str:
        parts = [f"step {self.step} {self.action}: {self.kind.value}"]
        if self.expected:
            parts.append(f"expected {', '.join(sorted(self.expected))}")
        if self.unexpected:
            parts.append(f"observed {', '.join(sorted(self.unexpected))}")
        if self.reason:
            parts.append(self.reason)
        return "; ".join(parts)
