"""Plans that prefer what works: action costs optimised after the shortest length, the executive's
skill records fed back as costs, plan stability."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from kejia_bt.errors import DomainError
from kejia_bt.events import Outcome, PlanMade
from kejia_bt.executive import Executive
from kejia_bt.planning import Plan, Planner
from kejia_bt.trees import load_tree
from kejia_bt.worlds.scenario import load_scenario
from kejia_bt.worlds.symbolic import SymbolicWorld

ROOT = Path(__file__).resolve().parents[2]
KITCHEN = ROOT / "domains" / "kitchen.lp"
POPCORN = ROOT / "domains" / "instances" / "popcorn.lp"
HOUSEHOLD = ROOT / "domains" / "household.lp"
COFFEE = ROOT / "domains" / "instances" / "coffee.lp"

# popcorn has two shortest plans of 9 steps: open the oven first (and walk back for the cup), or
# carry the cup to the counter first (and set it down to open the door)
OVEN_FIRST = ("navigate(counter)", "open(oven)", "navigate(table)", "grasp(cup)", "navigate(counter)",
              "put_in(cup,oven)", "close(oven)", "press(button)", "wait(oven)")
CUP_FIRST = ("grasp(cup)", "navigate(counter)", "place(cup,counter)", "open(oven)", "grasp(cup)",
             "put_in(cup,oven)", "close(oven)", "press(button)", "wait(oven)")


def test_the_domains_own_costs_choose_the_plan_with_less_hand_work():
    # kitchen.lp charges grasp, place, put_in and take_out 2, open, close and press 1: the
    # oven-first plan (7) beats the cup-first plan (11), which sets the cup down and grasps it again
    planner = Planner(KITCHEN, POPCORN)
    assert planner.plan().actions == OVEN_FIRST  # type: ignore[union-attr]
    assert planner.plan(costs={"navigate(table)": 3}).actions == OVEN_FIRST  # 10 against 11  # type: ignore[union-attr]


def test_a_domain_without_costs_has_no_preference_and_bad_costs_are_located(tmp_path):
    text = KITCHEN.read_text(encoding="utf-8")
    plain = tmp_path / "kitchen.lp"
    plain.write_text("\n".join(line for line in text.splitlines() if not line.startswith("action_cost(")), encoding="utf-8")
    assert Planner(plain, POPCORN).plan().actions in (OVEN_FIRST, CUP_FIRST)  # type: ignore[union-attr]
    for bad, words in (("action_cost(grasp(O), 16) :- object(O).", "whole number from 0 to 15"),
                       ("action_cost(fly(cup), 2).", "fly(cup) is not an action"),
                       ("action_cost(grasp(cup), 3).", "two costs for one action, 2 and 3")):
        broken = tmp_path / "broken.lp"
        broken.write_text(text + "\n#program base.\n" + bad + "\n", encoding="utf-8")
        with pytest.raises(DomainError, match=r"broken\.lp: action_cost\(.*" + re.escape(words)):
            Planner(broken, POPCORN)


def test_costs_change_the_chosen_plan_among_the_shortest():
    planner = Planner(KITCHEN, POPCORN)
    assert planner.plan(costs={"navigate(table)": 5}).actions == CUP_FIRST  # 12 against 11  # type: ignore[union-attr]
    # a cost in a context: grasping the cup from the counter (the cup-first plan does) costs
    assert planner.plan(costs={("grasp(cup)", "on(cup,counter)"): 5}).actions == OVEN_FIRST  # type: ignore[union-attr]
    # the length comes first: no cost makes a plan longer than the shortest without slack
    assert len(planner.plan(costs={"navigate(counter)": 15})) == 9  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        planner.plan(costs={"grasp(cup)": 16})


def test_slack_lets_a_cheaper_longer_plan_win():
    planner = Planner(HOUSEHOLD, COFFEE)
    short = planner.plan()
    assert isinstance(short, Plan) and len(short) == 8 and "move(bedroom)" in short.actions
    mixed = planner.plan(costs={"move(bedroom)": 5}, slack=2)  # there through the bedroom, back the long way
    assert isinstance(mixed, Plan) and len(mixed) == 10 and mixed.actions.count("move(bedroom)") == 1
    long = planner.plan(costs={"move(bedroom)": 5}, slack=3)
    assert isinstance(long, Plan) and len(long) == 11 and "move(bedroom)" not in long.actions
    assert [s.index for s in long.steps] == list(range(1, 12))
    s = long.initial  # the plan replays through the domain's own rules
    for step in long.steps:
        s = planner.apply(s, step.action)  # type: ignore[arg-type]
        assert s == step.after
    assert s.holds("delivered(coffee)")  # type: ignore[union-attr]


def test_stability_keeps_the_plan_being_replaced_among_equals():
    planner = Planner(KITCHEN, POPCORN)
    for previous in (OVEN_FIRST, CUP_FIRST):  # (the walk back for the cup costing 4: both cost 11)
        assert planner.plan(costs={"navigate(table)": 4}, stable=previous).actions == previous  # type: ignore[union-attr]


def _tree(tmp_path: Path) -> Path:
    tree = tmp_path / "coffee.xml"
    tree.write_text(f'<root BTCPP_format="4"><BehaviorTree ID="Main"><Plan name="bring the coffee" domain="{HOUSEHOLD}" '
                    f'instance="{COFFEE}" goal="delivered(coffee)"/></BehaviorTree></root>')
    return tree


@pytest.mark.parametrize("learn, way", [(True, "the long way"), (False, "the bedroom again")])
def test_a_replan_after_a_failure_takes_another_way_when_one_exists(tmp_path, learn, way):
    scenario = tmp_path / "stuck.toml"
    scenario.write_text('[[failure]]\naction = "move(bedroom)"\ntimes = 1\nreason = "the bedroom door jams"\n')
    root = load_tree(_tree(tmp_path))
    world = SymbolicWorld(HOUSEHOLD, COFFEE, scenario=load_scenario(scenario))
    executive = Executive(world, learn_costs=learn, cost_slack=3)
    result = executive.run(root)
    assert result.outcome is Outcome.SUCCESS and result.replans == 1
    plans = [e.actions for e in result.events if isinstance(e, PlanMade)]
    assert plans[0][0] == "move(bedroom)"
    if learn:
        assert executive.costs() == {("move(bedroom)", None): 2}
        assert "move(bedroom)" not in plans[1] and len(plans[1]) == 11, way
    else:
        assert plans[1][0] == "move(bedroom)", way
