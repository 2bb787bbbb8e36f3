"""What the compiled plan's nodes ask of whatever runs them: the seam between behaviours and host.

A :class:`~kejia_bt.bt.behaviours.StepGuard` tells its :class:`GuardHost` when its step starts
and finishes and asks it whether a difference it sees still leaves the rest of the plan valid;
a :class:`~kejia_bt.bt.plan_node.PlanNode` asks its :class:`PlanHost` for plans. The
:class:`~kejia_bt.executive.Executive` is both, for every node it sets up; a guard ticked on its
own (a unit test) has :data:`NO_HOST`, which hears nothing and absorbs nothing.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

from py_trees.common import Status

from kejia_bt.planning.state import WorldState

if TYPE_CHECKING:
    from kejia_bt.bt.behaviours import StepGuard
    from kejia_bt.bt.plan_node import PlanNode
    from kejia_bt.bt.requests import ReplanRequest


class GuardHost(Protocol):
    """What a guard needs from its host."""

    def on_step(self, guard: StepGuard, status: Status | None) -> None:
        """The guard's step started (``status`` None) or finished (SUCCESS or FAILURE)."""
        ...

    def still_on_plan(self, guard: StepGuard, seen: WorldState, missing: frozenset[str], extra: frozenset[str]) -> bool:
        """True when the rest of the plan still holds from ``seen`` (the guard's predicted state
        less ``missing`` plus ``extra``): the guard then corrects its expectations and goes on."""
        ...


class PlanHost(Protocol):
    """What a plan node needs from its host."""

    def expand(self, node: PlanNode) -> bool:
        """Plan for the node for the first time and graft the plan in; False if there is none."""
        ...

    def replan(self, node: PlanNode) -> bool:
        """The node's plan failed: replan and graft; False when it cannot go on."""
        ...

    def first_tick(self, node: PlanNode, pending: tuple[ReplanRequest, float]) -> None:
        """The replanned tree is ticked for the first time (``pending``: the request, plan latency)."""
        ...


class NoHost:
    """The host of a guard with none: hears nothing; every difference is a conflict."""

    def on_step(self, guard: StepGuard, status: Status | None) -> None:
        return None

    def still_on_plan(self, guard: StepGuard, seen: WorldState, missing: frozenset[str], extra: frozenset[str]) -> bool:
        return False


NO_HOST: GuardHost = NoHost()
