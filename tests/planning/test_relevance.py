"""Relevance (kejia_bt.planning.relevance): grounding only what can matter never loses a shortest
plan, and the grounding widens when a thing that did not matter starts to."""

from __future__ import annotations

import random
from pathlib import Path

import pytest

from kejia_bt.planning import Plan, Planner, WorldState

ROOT = Path(__file__).resolve().parents[2]
KITCHEN = ROOT / "domains" / "kitchen.lp"
POPCORN = ROOT / "domains" / "instances" / "popcorn.lp"
HOUSEHOLD = ROOT / "domains" / "household.lp"
COFFEE = ROOT / "domains" / "instances" / "coffee.lp"
LARGE = ROOT / "domains" / "instances" / "household_large.lp"


def _answer(result) -> int | str:
    return len(result) if isinstance(result, Plan) else result.status.value


def _random_cases(full: Planner, n: int, seed: int, walk: int, extra_goals: list[str]):
    """Random reachable states (random walks through the domain's own rules) and 1-2 random goals."""
    rng = random.Random(seed)
    actions = sorted(full.actions)
    goals = sorted(full.fluents)
    for _ in range(n):
        state = full.initial
        for _ in range(rng.randint(0, walk)):
            for action in rng.sample(actions, len(actions)):
                after = full.apply(state, action)
                if after is not None:
                    state = after
                    break
        wanted = rng.sample(goals, rng.randint(1, 2)) if rng.random() < 0.6 else rng.sample(extra_goals, 1)
        yield state, wanted


@pytest.mark.parametrize("domain, instance, extra_goals, horizon", [
    (KITCHEN, POPCORN, ["cooked(corn)", "on(pen,counter)", "in(bottle,oven)", "on(box,counter)"], 11),
    (HOUSEHOLD, COFFEE, ["delivered(coffee)", "delivered(milk)", "on(book,sofa)", "on(milk,shelf)"], 9),
])
def test_relevance_never_loses_a_shortest_plan(domain, instance, extra_goals, horizon):
    full = Planner(domain, instance, relevance=False)
    restricted = Planner(domain, instance)
    assert restricted._dropped  # it does leave something out on the initial task
    for state, goals in _random_cases(full, 18, seed=15, walk=10, extra_goals=extra_goals):
        want = full.plan(state, goals=goals, horizon=horizon)
        got = restricted.plan(state, goals=goals, horizon=horizon)
        assert _answer(got) == _answer(want), (goals, state)
        if isinstance(got, Plan):  # the plan is a plan of the whole world: replay it there
            s: WorldState | None = state
            for step in got.steps:
                assert s == step.before
                s = full.apply(s, step.action)
                assert s == step.after, step
            assert all(g in s.fluents for g in goals)  # type: ignore[union-attr]


def test_the_large_household_loses_no_shortest_plan():
    full = Planner(HOUSEHOLD, LARGE, relevance=False)
    restricted = Planner(HOUSEHOLD, LARGE)
    assert len(restricted._dropped) >= 40
    objects = [o for (o,) in full.static("object", 1)]
    rng = random.Random(3)
    for _ in range(4):
        goals = [f"delivered({rng.choice(objects)})"]
        assert _answer(restricted.plan(goals=goals, horizon=16)) == _answer(full.plan(goals=goals, horizon=16)), goals


def test_a_replan_widens_the_grounding_when_an_irrelevant_object_starts_to_matter():
    from kejia_bt.planning import planner as planner_module

    planner_module._POOL.clear()  # (a pooled grounding another test widened would keep the bottle)
    planner = Planner(KITCHEN, POPCORN)
    assert {"bottle", "pen"} <= planner._dropped
    first = planner.plan()
    assert isinstance(first, Plan) and len(first) == 9
    # the frozen things ride along in every predicted state (the monitor compares them)
    assert all("on(pen,table)" in s.fluents for s in first.states)
    # a person opens the oven and puts the bottle in: it now blocks the cup (capacity 1)
    state = first.initial.with_changes(["door_open(oven)", "in(bottle,oven)"], ["door_close(oven)", "on(bottle,counter)"])
    replan = planner.plan(state)
    full = Planner(KITCHEN, POPCORN, relevance=False).plan(state)
    assert "bottle" in planner._kept and planner.rebuilds == 1
    assert isinstance(replan, Plan) and len(replan) == len(full)  # type: ignore[arg-type]
    assert any("take_out(bottle,oven)" == a for a in replan.actions)
    # a person hands the robot the pen: the gripper is not empty any more
    held = first.initial.with_changes(["inagent(pen)"], ["on(pen,table)", "outagent(pen)"])
    again = planner.plan(held)
    assert "pen" in planner._kept and isinstance(again, Plan)
    assert len(again) == len(Planner(KITCHEN, POPCORN, relevance=False).plan(held))  # type: ignore[arg-type]


def test_extra_objects_are_left_out_until_a_goal_names_one():
    extra = " ".join(f"object(o{i}). place(p{i}). h(on(o{i},p{i}),0). h(outagent(o{i}),0)." for i in range(1, 21))
    planner = Planner(KITCHEN, POPCORN, extra=extra)
    assert {f"o{i}" for i in range(1, 21)} <= planner._dropped
    assert len(planner.plan()) == 9  # type: ignore[arg-type]
    plan = planner.plan(goals=["on(o3,table)"])
    assert isinstance(plan, Plan) and plan.actions == ("navigate(p3)", "grasp(o3)", "navigate(table)", "place(o3,table)")
    assert "o3" in planner._kept and "o4" in planner._dropped
    # the whole instance's vocabulary is still there for the executive and the checks
    assert "on(o20,p1)" in planner.fluents and "grasp(o20)" in planner.actions


def test_a_bad_state_fluent_is_still_refused():
    from kejia_bt.errors import UnknownNameError

    planner = Planner(KITCHEN, POPCORN)
    with pytest.raises(UnknownNameError):
        planner.plan(WorldState.of([*planner.initial.fluents, "flying(pen)"]))
    with pytest.raises(UnknownNameError):
        planner.plan(WorldState.of([*planner.initial.fluents, "on(unicorn,table)"]))


def test_groundings_are_paid_once_across_planners_in_a_process():
    with Planner(KITCHEN, POPCORN) as first:
        first.plan()
        ctl = first._ctl
    second = Planner(KITCHEN, POPCORN)
    assert second._ctl is ctl  # taken from the pool, not grounded again
    assert len(second.plan()) == 9  # type: ignore[arg-type]


def test_an_instance_fault_about_a_thing_left_out_is_still_located(tmp_path):
    from kejia_bt.planning.planner import InconsistentInstanceError

    instance = tmp_path / "pen_twice.lp"
    instance.write_text("place(table). place(counter).\noven(oven). located(oven,counter). button(button,oven).\n"
                        "object(cup). food(corn,cup). object(pen).\nh(robot_at(table),0). h(on(cup,table),0). "
                        "h(outagent(cup),0).\nh(on(pen,table),0). h(on(pen,counter),0). h(outagent(pen),0).\n"
                        "h(door_close(oven),0).\ngoal(cooked(corn)).\n")
    with pytest.raises(InconsistentInstanceError, match=r"pen_twice\.lp:5:1: .*on\(pen,counter\), on\(pen,table\)"):
        Planner(KITCHEN, instance).plan()
