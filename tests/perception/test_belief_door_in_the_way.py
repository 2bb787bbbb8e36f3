"""A skill that finds the oven's door too little open for the hand tells the belief, and the next
plan opens the door (no simulator: the belief's memory and the kitchen's planner). In the case
study's scenario 3 (a person shuts the door as the robot, cup in hand, is about to put it in),
put_in read the door shut with the carried cup in front of it, a look that does not change the
believed door, so the replan was the refused put_in again and the episode gave up."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

from kejia_bt.planning.planner import Planner
from kejia_bt.planning.state import WorldState
from sim.belief import Belief

ROOT = Path(__file__).resolve().parents[2]
KITCHEN = (str(ROOT / "domains" / "kitchen.lp"), str(ROOT / "domains" / "instances" / "popcorn.lp"))
HOLDING_CUP_AT_THE_OPEN_OVEN = ["robot_at(counter)", "inagent(cup)", "outagent(bottle)", "on(bottle,counter)",
                                "on(pen,table)", "outagent(pen)", "on(box,table)", "outagent(box)", "door_open(oven)"]


def _belief(planner: Planner) -> Belief:
    b = Belief.__new__(Belief)  # (what the update reads: the memory, the planner, the hand)
    b.planner = planner
    b.memory = set(HOLDING_CUP_AT_THE_OPEN_OVEN)
    b.objects = [o for (o,) in planner.static("object", 1)]
    b.oven_name = "oven"
    b.robot = SimpleNamespace(holding=lambda: "cup")
    b._door_pending = {"door_open(oven)"}
    return b


def test_a_door_in_the_way_is_believed_shut_and_the_next_plan_opens_it():
    planner = Planner(*KITCHEN)
    b = _belief(planner)
    assert planner.consistent(WorldState.of(b.memory))
    b.door_in_the_way()
    assert "door_close(oven)" in b.memory and "door_open(oven)" not in b.memory
    assert "inagent(cup)" in b.memory  # what the hand holds stays
    assert b._door_pending == set()  # (a read pending against the old belief is dropped)
    plan = planner.plan(WorldState.of(b.memory), planner.goals)
    actions = list(plan.actions)
    assert "open(oven)" in actions
    assert actions.index("open(oven)") < actions.index("put_in(cup,oven)")
