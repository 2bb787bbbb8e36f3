"""The ``Plan`` node: a graft point that expands into the compiled plan at run time.

It sits among ordinary nodes of a tree file. When first ticked it asks the executive for a plan
(from the domain's prior state, as Algorithm 1 does) and grafts the compiled sequence in as its
child; when that child fails with a replan request, it asks the executive again. The executive
is the one place that replans; this node only holds the subtree.
"""

from __future__ import annotations

from collections.abc import Sequence

import py_trees
from py_trees.common import Status

from kejia_bt.bt.host import PlanHost
from kejia_bt.bt.requests import ReplanRequest
from kejia_bt.planning.plan import Constraint, Plan
from kejia_bt.planning.state import WorldState


class PlanNode(py_trees.decorators.Decorator):
    """Plans for ``goals`` in ``domain`` and runs the plan, replanning on conflicts.

    Args:
        domain, instance: the ASP files (the instance gives static facts and the prior state).
        goals: goal fluents (the instance's goals when empty).
        constraints: user constraints.
        horizon: the most steps a plan may have.

    Needs ``setup(executive=...)`` (its :class:`~kejia_bt.bt.host.PlanHost`).
    """

    def __init__(self, name: str, domain: str, instance: str | None = None, goals: Sequence[str] = (),
                 constraints: Sequence[Constraint] = (), horizon: int = 30) -> None:
        super().__init__(name=name, child=py_trees.behaviours.Running(name=f"{name} (not planned yet)"))
        self.domain = domain
        self.instance = instance
        self.goals = tuple(goals)
        self.constraints = tuple(constraints)
        self.horizon = horizon
        self.executive: PlanHost | None = None
        self.setup_kwargs: dict = {}
        self.belief: WorldState | None = None  # the predicted state, kept by the executive
        self.plan: Plan | None = None
        self.failed_for_good = False
        # the request whose replan is waiting to be ticked, and the plan's latency
        self.awaiting_first_tick: tuple[ReplanRequest, float] | None = None
        self.request_key = f"/kejia/replan/{self.id.hex}"
        self.origin = ""  # where a tree file declared it (file:line: node/path), for messages

    def setup(self, **kwargs) -> None:
        self.executive = kwargs.get("executive", self.executive)
        self.setup_kwargs = dict(kwargs)
        if self.executive is None:
            raise RuntimeError(f"{self.name}: setup() needs executive=")

    def graft(self, subtree: py_trees.behaviour.Behaviour) -> None:
        """Replace the child (stopping it if it runs) and set the new subtree up."""
        if self.decorated.status == Status.RUNNING:
            self.decorated.stop(Status.INVALID)
        subtree.parent = self
        self.decorated = subtree
        self.children = [subtree]
        for node in subtree.iterate():
            node.setup(**self.setup_kwargs)

    def _host(self) -> PlanHost:
        if self.executive is None:
            raise RuntimeError(f"{self.name}: setup() needs executive=")
        return self.executive

    def initialise(self) -> None:
        self.failed_for_good = False
        self._host().expand(self)

    def tick(self):
        if self.awaiting_first_tick is not None and self.status == Status.RUNNING:
            self._host().first_tick(self, self.awaiting_first_tick)
            self.awaiting_first_tick = None
        yield from super().tick()

    def update(self) -> Status:
        if self.failed_for_good:
            return Status.FAILURE
        child = self.decorated.status
        if child == Status.SUCCESS:
            self.feedback_message = "goal reached"
            return Status.SUCCESS
        if child == Status.RUNNING:
            return Status.RUNNING
        if self._host().replan(self):
            return Status.RUNNING
        return Status.FAILURE
