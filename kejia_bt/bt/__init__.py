"""Behaviours: action leaves, condition-check guards, the plan node, world-clock timers."""

from kejia_bt.bt.behaviours import ActionLeaf, GoalCheck, StepGuard
from kejia_bt.bt.plan_node import PlanNode
from kejia_bt.bt.requests import ReplanKind, ReplanRequest
from kejia_bt.bt.timers import WorldTimeout

__all__ = ["ActionLeaf", "GoalCheck", "PlanNode", "ReplanKind", "ReplanRequest", "StepGuard", "WorldTimeout"]
