"""The compiled plan's behaviours: the action leaf and its condition-check guard.

A plan step ``occurs(a, i)`` with predicted states s(i-1) -> s(i) becomes::

    StepGuard "0i a"          checks s(i-1) against the percept before a starts and on every
      └── ActionLeaf "a"      tick while a runs (ignoring what a itself changes); after a
                              succeeds checks a's predicted effects are seen.

Any mismatch or failure fails the step and posts a :class:`ReplanRequest` on the blackboard.
"""

from __future__ import annotations

import time

import py_trees
from py_trees.common import Access, Status

from kejia_bt.bt.host import NO_HOST, GuardHost
from kejia_bt.bt.requests import ReplanKind, ReplanRequest
from kejia_bt.errors import KejiaError
from kejia_bt.planning.plan import PlanStep
from kejia_bt.planning.state import WorldState
from kejia_bt.skills.base import Skill, SkillStatus
from kejia_bt.world import World


class ActionLeaf(py_trees.behaviour.Behaviour):
    """Runs one skill without blocking: start in ``initialise``, one slice per ``update``,
    cancel in ``terminate(INVALID)``. Needs ``setup(world=...)``.
    """

    def __init__(self, name: str, action: str) -> None:
        super().__init__(name=name)
        self.action = action
        self.origin = ""  # where a tree file declared it (file:line: node/path), for messages
        self.world: World = None  # type: ignore[assignment]  # (set by setup())
        self.skill: Skill | None = None
        self.ticks = 0

    def setup(self, **kwargs) -> None:
        self.world = kwargs.get("world", self.world)
        if self.world is None:
            raise RuntimeError(f"{self.name}: setup() needs world=")

    def initialise(self) -> None:
        try:
            self.skill = self.world.skill(self.action)
        except KejiaError as exc:  # no such skill: located at the tree's node, when it has one
            if not self.origin:
                raise
            raise type(exc)(f"{self.origin}: {exc}") from None
        self.ticks = 0
        self.skill.start(self.action)

    def update(self) -> Status:
        assert self.skill is not None
        self.ticks += 1
        result = self.skill.step()
        self.feedback_message = self.skill.feedback
        if result is SkillStatus.RUNNING:
            return Status.RUNNING
        return Status.SUCCESS if result is SkillStatus.SUCCESS else Status.FAILURE

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self.skill is not None:
            self.skill.stop()

    @property
    def failure(self) -> str:
        """Why the skill last failed (``""`` when it has not run or did not fail)."""
        return self.skill.failure if self.skill is not None else ""


class StepGuard(py_trees.decorators.Decorator):
    """The condition-check decorator of one plan step (the paper's continuous monitor).

    Args:
        step: the plan step it guards.
        observable: the fluents perception can report; only these are compared.
        request_key: the blackboard key to post a :class:`ReplanRequest` on.

    Needs ``setup(world=...)`` (for the percept and the clock); ``setup(executive=...)`` (or
    ``host=``) names its :class:`~kejia_bt.bt.host.GuardHost`, :data:`~kejia_bt.bt.host.NO_HOST`
    otherwise.
    """

    def __init__(self, name: str, child: ActionLeaf, step: PlanStep,
                 observable: frozenset[str], request_key: str) -> None:
        super().__init__(name=name, child=child)
        self.leaf = child
        self.host: GuardHost = NO_HOST
        self.step = step
        self.observable = observable
        self.expected_before = step.before.fluents & observable
        changing = step.added | step.removed
        # While the action runs, what it changes may be half-done: do not flag those.
        self.monitored = observable - changing
        self.effects_added = step.added & observable
        self.effects_removed = step.removed & observable
        self.world: World = None  # type: ignore[assignment]  # (set by setup())
        self.request_key = request_key
        self.blackboard = self.attach_blackboard_client(name=f"guard {name}")
        self.blackboard.register_key(key=request_key, access=Access.WRITE)
        self.request: ReplanRequest | None = None

    def setup(self, **kwargs) -> None:
        self.world = kwargs.get("world", self.world)
        host = kwargs.get("host", kwargs.get("executive"))
        if host is not None:
            self.host = host
        if self.world is None:
            raise RuntimeError(f"{self.name}: setup() needs world=")

    def _notify(self, status: Status | None) -> None:
        self.host.on_step(self, status)

    def initialise(self) -> None:
        self._notify(None)

    def terminate(self, new_status: Status) -> None:
        if new_status in (Status.SUCCESS, Status.FAILURE):
            self._notify(new_status)

    def _post(self, kind: ReplanKind, expected=frozenset(), unexpected=frozenset(), reason="") -> Status:
        self.request = ReplanRequest(
            self.step.index, self.step.action, kind, frozenset(expected), frozenset(unexpected),
            self.world.tick, time.perf_counter(), reason,
        )
        self.blackboard.set(self.request_key, self.request)
        self.feedback_message = self.request.describe()
        return Status.FAILURE

    def _conflict(self, percept: frozenset[str], universe: frozenset[str]) -> tuple[frozenset[str], frozenset[str]]:
        believed = self.expected_before & universe
        seen = percept & universe
        return believed - seen, seen - believed

    def tick(self):
        # Check before the child starts or continues (the Decorator ticks the child first).
        if self.status != Status.RUNNING:
            self.request = None
        percept = self.world.perceive().fluents
        universe = self.observable if self.decorated.status != Status.RUNNING else self.monitored
        missing, extra = self._conflict(percept, universe)
        if (missing or extra) and self._absorb(missing, extra):
            missing = extra = frozenset()
        if missing or extra:
            if self.status != Status.RUNNING:
                self.initialise()
            if self.decorated.status == Status.RUNNING:
                self.decorated.stop(Status.INVALID)
            self._post(ReplanKind.CONFLICT, missing, extra)
            self.stop(Status.FAILURE)
            self.status = Status.FAILURE
            yield self
            return
        yield from super().tick()

    def _absorb(self, missing: frozenset[str], extra: frozenset[str]) -> bool:
        """Ask the host whether the rest of the plan still holds from what was seen; if so
        correct this step's (and the later steps') expectations and go on (the running action is
        not interrupted)."""
        seen = WorldState((self.step.before.fluents - missing) | extra)
        if not self.host.still_on_plan(self, seen, missing, extra):
            return False
        self.expected_before = (self.expected_before - missing) | extra
        # later steps of this plan expect the old values too, where no step in between changes them
        touched: frozenset[str] = frozenset()
        parent = self.parent
        if parent is not None:
            after = False
            for sibling in parent.children:
                if sibling is self:
                    after = True
                    touched = self.step.added | self.step.removed
                    continue
                if after and isinstance(sibling, StepGuard):
                    keep = (missing | extra) - touched
                    sibling.expected_before = (sibling.expected_before - (missing & keep)) | (extra & keep)
                    touched = touched | sibling.step.added | sibling.step.removed
        return True

    def update(self) -> Status:
        child = self.decorated.status
        if child == Status.RUNNING:
            self.feedback_message = self.decorated.feedback_message
            return Status.RUNNING
        if child == Status.FAILURE:
            reason = self.leaf.failure or "the skill failed"
            return self._post(ReplanKind.ACTION_FAILED, reason=reason)
        percept = self.world.perceive().fluents
        missing = self.effects_added - percept
        lingering = self.effects_removed & percept
        if missing or lingering:
            return self._post(ReplanKind.EFFECT_MISSING, missing, lingering)
        self.feedback_message = "done"
        return Status.SUCCESS


class GoalCheck(py_trees.behaviour.Behaviour):
    """The last leaf of a compiled plan: the observable goals hold in the percept."""

    def __init__(self, name: str, goals: tuple[str, ...], observable: frozenset[str], request_key: str) -> None:
        super().__init__(name=name)
        self.goals = frozenset(goals) & observable
        self.world: World = None  # type: ignore[assignment]  # (set by setup())
        self.request_key = request_key
        self.blackboard = self.attach_blackboard_client(name=f"goal {name}")
        self.blackboard.register_key(key=request_key, access=Access.WRITE)

    def setup(self, **kwargs) -> None:
        self.world = kwargs.get("world", self.world)

    def update(self) -> Status:
        missing = self.goals - self.world.perceive().fluents
        if missing:
            request = ReplanRequest(0, "goal", ReplanKind.CONFLICT, missing, frozenset(), self.world.tick, time.perf_counter())
            self.blackboard.set(self.request_key, request)
            self.feedback_message = request.describe()
            return Status.FAILURE
        self.feedback_message = "goals hold"
        return Status.SUCCESS
