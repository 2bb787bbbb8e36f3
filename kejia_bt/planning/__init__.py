"""The planning layer: ASP domains, the incremental clingo planner, explanations, checks."""

from kejia_bt.planning.plan import Constraint, NoPlan, Plan, PlanStatus, PlanStep
from kejia_bt.planning.planner import DEFAULT_HORIZON, Planner
from kejia_bt.planning.state import WorldState

__all__ = ["Constraint", "DEFAULT_HORIZON", "NoPlan", "Plan", "PlanStatus", "PlanStep", "Planner", "WorldState"]
