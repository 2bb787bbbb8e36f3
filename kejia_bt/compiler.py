"""Compile a plan into a py_trees tree: a sequence of guarded action leaves and a goal check.

The compiler takes a :class:`~kejia_bt.planning.plan.Plan` value and knows nothing of clingo.
"""

from __future__ import annotations

import py_trees

from kejia_bt.bt.behaviours import ActionLeaf, GoalCheck, StepGuard
from kejia_bt.planning.plan import Plan


def step_name(index: int, action: str) -> str:
    """The node name of a plan step, as in ``"03 open(oven)"``."""
    return f"{index:02d} {action}"


def compile_plan(plan: Plan, observable: frozenset[str], request_key: str, name: str = "plan") -> py_trees.composites.Sequence:
    """One guarded subtree per step, then a check that the observable goals hold.

    Args:
        plan: the plan to run.
        observable: the fluents perception reports; the guards compare only these.
        request_key: the blackboard key guards post their replan requests on.
        name: the sequence's name.
    """
    children: list[py_trees.behaviour.Behaviour] = []
    for step in plan.steps:
        label = step_name(step.index, step.action)
        leaf = ActionLeaf(name=step.action, action=step.action)
        children.append(StepGuard(label, leaf, step, observable, request_key))
    children.append(GoalCheck("goal " + " ".join(plan.goals) if plan.goals else "goal", plan.goals, observable, request_key))
    return py_trees.composites.Sequence(name=name, memory=True, children=children)


def render(root: py_trees.behaviour.Behaviour, path_stem: str) -> list[str]:
    """Write the tree as dot/SVG/PNG beside ``path_stem`` (needs graphviz's dot for SVG/PNG)."""
    return list(py_trees.display.render_dot_tree(root, name=path_stem, with_blackboard_variables=False).values())
