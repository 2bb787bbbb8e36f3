"""The state constraints hold for every object, not only those a goal makes relevant: the
simulated robot's belief settles what it sees with Planner.consistent / nearest_consistent, and a
bottle believed in two places (no goal mentions it) must be inconsistent (found when the
perception test's scene 2 believed the bottle on the counter while it stood on the table)."""

from __future__ import annotations

from pathlib import Path

from kejia_bt.planning.planner import Planner
from kejia_bt.planning.state import WorldState

ROOT = Path(__file__).resolve().parents[2]
KITCHEN = (str(ROOT / "domains" / "kitchen.lp"), str(ROOT / "domains" / "instances" / "popcorn.lp"))
BASE = ["robot_at(table)", "on(cup,table)", "outagent(cup)", "outagent(bottle)", "on(pen,table)", "outagent(pen)",
        "on(box,table)", "outagent(box)", "door_close(oven)"]


def test_an_object_no_goal_mentions_in_two_places_is_inconsistent():
    p = Planner(*KITCHEN)
    assert p.consistent(WorldState.of([*BASE, "on(bottle,table)"]))
    assert not p.consistent(WorldState.of([*BASE, "on(bottle,table)", "on(bottle,counter)"]))
    assert not p.consistent(WorldState.of([*BASE, "on(bottle,table)", "door_open(oven)"]))


def test_nearest_consistent_keeps_what_was_seen_of_an_irrelevant_object():
    p = Planner(*KITCHEN)
    state = WorldState.of([*BASE, "on(bottle,counter)", "on(bottle,table)"])
    nearest = p.nearest_consistent(state, keep={"on(bottle,table)"})
    assert nearest is not None and nearest.holds("on(bottle,table)") and not nearest.holds("on(bottle,counter)")


def test_consistency_does_not_depend_on_what_was_planned_before():
    p = Planner(*KITCHEN)
    p.plan(p.initial, p.goals)  # a plan first (its grounding restricted to what the goal needs)
    assert not p.consistent(WorldState.of([*BASE, "on(bottle,table)", "on(bottle,counter)"]))
