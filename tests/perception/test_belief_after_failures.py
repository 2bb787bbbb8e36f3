"""What the belief holds after a skill found the world not as believed, so that the next plan
differs (no simulator: the belief's memory and the kitchen's planner).

A skill that finds the oven's door too little open for the hand tells the belief, and the next
plan opens the door. In the case study's scenario 3 (a person shuts the door as the robot, cup in hand, is about to put it in),
put_in read the door shut with the carried cup in front of it, a look that does not change the
believed door, so the replan was the refused put_in again and the episode gave up."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np

from kejia_bt.planning.planner import Planner
from kejia_bt.planning.state import WorldState
from sim.belief import Belief, Sightings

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
    b.axes = {}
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


def test_an_object_gone_from_its_place_is_sought_elsewhere_without_its_old_spot():
    """The cup gone from the counter is sought on the table: its last spot, on the counter, is
    forgotten, so a look at the table judges it by the table's top and the grasp there does not
    reach for the counter (the case study's scenario 1, seed 3: "no IK for the pre-grasp from
    37 stances round the table", twice, and the episode gave up)."""
    planner = Planner(*KITCHEN)
    b = _belief(planner)
    b.memory = {"robot_at(counter)", "outagent(cup)", "outagent(bottle)", "on(bottle,counter)", "on(pen,table)",
                "outagent(pen)", "on(box,table)", "outagent(box)", "door_open(oven)"}  # the cup: on nothing now
    b.places = ["table", "counter"]
    b.robot = SimpleNamespace(held=None, holding=lambda: None)
    b.last_percept = SimpleNamespace(seen_places=["counter"])
    b._looked_at, b._search_seen_at, b._place_seen_at = 5.0, None, {}
    b.positions = {"cup": np.array([0.3, -2.1, 0.85]), "pen": np.array([0.1, 1.2, 0.74])}
    b.sightings = Sightings()
    b._search(b.memory)
    assert "on(cup,table)" in b.memory
    assert "cup" not in b.positions and "pen" in b.positions
