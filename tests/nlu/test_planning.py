"""End to end: parsed commands change plans the way their words say."""

from __future__ import annotations

from kejia_bt.nlu import parse_command
from kejia_bt.planning import Plan, Planner

from .conftest import FIXTURES, ROOT, WORLDS


def rooms(plan: Plan) -> list[str]:
    return [a[5:-1] for a in plan.actions if a.startswith("move(")]


def test_dont_enter_the_bedroom_takes_the_other_route():
    domain, instance = WORLDS["household"]
    planner = Planner(domain, instance)
    task = parse_command("bring me the coffee", domain, instance)
    plain = planner.plan(goals=task.goals, constraints=task.constraints)
    command = parse_command("bring me the coffee, but don't enter the bedroom", domain, instance)
    assert command.goals == task.goals == ["delivered(coffee)"]
    avoiding = planner.plan(goals=command.goals, constraints=command.constraints)
    assert isinstance(plain, Plan) and isinstance(avoiding, Plan)
    assert "bedroom" in rooms(plain)  # the short way: living -- bedroom -- dining
    assert "bedroom" not in rooms(avoiding)  # the long way round, through the hallway and the kitchen
    assert "open_door(d5)" in avoiding.actions and len(avoiding) > len(plain)
    assert all("robot_in(bedroom)" not in s.fluents for s in avoiding.states)
    assert avoiding.final.holds("delivered(coffee)")
    assert [c.label for c in avoiding.constraints] == ["don't enter the bedroom"]


def test_a_constraint_said_alone_combines_with_a_task_said_alone():
    domain, instance = WORLDS["household"]
    task = parse_command("grasp the coffee from the dining table for me", domain, instance)
    rule = parse_command("stay out of the bedroom", domain, instance)
    plan = Planner(domain, instance).plan(goals=task.goals, constraints=rule.constraints)
    assert isinstance(plan, Plan) and "bedroom" not in rooms(plan)


def test_kitchen_constraints_are_kept_or_explained():
    domain, instance = WORLDS["popcorn"]
    planner = Planner(domain, instance)
    command = parse_command("heat the popcorn, but don't put the cup on the counter", domain, instance)
    careful = planner.plan(goals=command.goals, constraints=command.constraints)
    assert isinstance(careful, Plan) and careful.final.holds("cooked(corn)")
    assert "place(cup,counter)" not in careful.actions
    # the oven stands at the counter: never going there leaves no plan, and the words say why
    command = parse_command("heat the popcorn but never go to the counter", domain, instance)
    result = planner.plan(goals=command.goals, constraints=command.constraints, horizon=12)
    assert not result.ok and 'constraint "never go to the counter"' in result.explanation


def test_without_opening_the_oven_after_the_user_opened_it():
    domain, instance = WORLDS["popcorn"]
    planner = Planner(domain, instance)
    command = parse_command("the oven door is open. heat the popcorn without opening the oven", domain, instance)
    state = command.apply(planner.initial)
    assert state.holds("door_open(oven)") and not state.holds("door_close(oven)")
    plan = planner.plan(state, goals=command.goals, constraints=command.constraints)
    assert isinstance(plan, Plan) and "open(oven)" not in plan.actions and plan.final.holds("cooked(corn)")
    assert not planner.plan(goals=command.goals, constraints=command.constraints, horizon=12).ok  # from a shut door


def test_a_fact_changes_where_the_robot_goes():
    domain, instance = WORLDS["household"]
    planner = Planner(domain, instance)
    command = parse_command("the coffee is on the counter. bring it to me", domain, instance)
    plan = planner.plan(command.apply(planner.initial), goals=command.goals, constraints=command.constraints)
    assert isinstance(plan, Plan)
    assert "navigate(counter)" in plan.actions and "navigate(dining_table)" not in plan.actions


def test_a_goal_undone_later_is_reached_on_the_way():
    domain, instance = WORLDS["household"]
    command = parse_command("open the fridge, take out the milk and close the fridge", domain, instance)
    assert command.goals == ["inagent(milk)", "shut(fridge)"]
    plan = Planner(domain, instance).plan(goals=command.goals, constraints=command.constraints)
    assert isinstance(plan, Plan)
    actions = list(plan.actions)
    assert actions.index("open(fridge)") < actions.index("take_out(milk,fridge)") < actions.index("close(fridge)")


def test_an_impossible_constraint_is_explained_in_the_users_words():
    domain, instance = WORLDS["household"]
    command = parse_command("bring me the milk but keep the fridge closed", domain, instance)
    result = Planner(domain, instance).plan(goals=command.goals, constraints=command.constraints, horizon=12)
    assert not result.ok
    assert 'constraint "keep the fridge closed"' in result.explanation


def test_a_third_domain_from_its_lexicon_alone():
    domain, instance = ROOT / "tests" / "fixtures" / "lights.lp", ROOT / "tests" / "fixtures" / "lights_instance.lp"
    lexicon = FIXTURES / "lights.lexicon.toml"
    command = parse_command("turn on the attic lamp", domain, instance, lexicon=lexicon)
    assert command.goals == ["on(c)"]
    plan = Planner(domain, instance).plan(goals=command.goals)
    assert isinstance(plan, Plan) and plan.actions == ("fuse_in(attic)", "switch(c)")
    assert parse_command("switch on the hall lamps", domain, instance, lexicon=lexicon).goals == ["on(a)", "on(b)"]
    assert parse_command("the left lamp is lit", domain, instance, lexicon=lexicon).facts == ["on(a)"]
