"""The state nearest to a belief that the domain allows: what was seen stays, what it excludes goes."""

from __future__ import annotations

from pathlib import Path

import pytest

from kejia_bt.planning.planner import Planner
from kejia_bt.planning.state import WorldState

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def kitchen() -> Planner:
    return Planner(ROOT / "domains" / "kitchen.lp", ROOT / "domains" / "instances" / "popcorn.lp")


def test_what_a_fluent_excludes_gives_way(kitchen):
    s = kitchen.initial
    assert kitchen.consistent(s)
    moved = kitchen.nearest_consistent(s, keep={"on(cup,counter)"})
    assert moved is not None and kitchen.consistent(moved)
    assert s.diff(moved) == (frozenset({"on(cup,table)"}), frozenset({"on(cup,counter)"}))
    opened = kitchen.nearest_consistent(s, keep={"door_open(oven)"})
    assert opened.holds("door_open(oven)") and not opened.holds("door_close(oven)")
    assert opened.fluents - {"door_open(oven)"} == s.fluents - {"door_close(oven)"}


def test_the_domain_s_rules_carry_the_inference(kitchen):
    """Heating (the display glows) with the food's container on the table cannot be: the oven
    heats only with the food inside and the door shut (kitchen.lp's state constraints)."""
    s = kitchen.initial.with_changes(["door_open(oven)"], ["door_close(oven)"])
    heating = kitchen.nearest_consistent(s, keep={"heating(oven)"})
    assert heating.holds("in(cup,oven)") and not heating.holds("on(cup,table)")
    assert heating.holds("door_close(oven)") and not heating.holds("door_open(oven)")
    assert heating.holds("on(pen,table)")  # nothing else changes


def test_what_cannot_hold_together_has_no_nearest_state(kitchen):
    s = kitchen.initial
    assert kitchen.nearest_consistent(s, keep={"door_open(oven)", "door_close(oven)"}) is None
    assert kitchen.nearest_consistent(s, keep={"on(cup,table)"}, drop={"on(cup,table)"}) is None
    assert kitchen.nearest_consistent(s, keep={"on(cup,kitchen_sink)"}) is None  # not a fluent
    assert not kitchen.consistent(WorldState.of(["on(cup,table)", "on(cup,counter)"]))


def test_static_atoms_come_from_the_domain_and_instance(kitchen):
    assert kitchen.static("food", 2) == [("corn", "cup")]
    assert kitchen.static("oven", 1) == [("oven",)]
    assert ("cup",) in kitchen.static("object", 1)
