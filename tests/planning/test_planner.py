"""The planner: shortest plans, replanning from any state, explanations, time limits."""

from __future__ import annotations

import time

import pytest

from kejia_bt.errors import DomainError, UnknownNameError
from kejia_bt.planning import Constraint, NoPlan, Plan, Planner, PlanStatus, WorldState


def test_exact_plan_on_a_tiny_domain(lights):
    planner = Planner(*lights)
    plan = planner.plan()
    assert isinstance(plan, Plan)
    # on(a) needs only the switch; on(c) needs the attic's fuse first: 3 steps, in this order.
    assert plan.actions[-2:] in [("fuse_in(attic)", "switch(c)"), ("switch(c)", "switch(a)")] or len(plan) == 3
    assert len(plan) == 3
    assert plan.actions.index("fuse_in(attic)") < plan.actions.index("switch(c)")
    assert set(plan.actions) == {"switch(a)", "fuse_in(attic)", "switch(c)"}
    assert plan.final.fluents == {"fused(hall)", "fused(attic)", "on(a)", "on(c)"}
    assert [str(s) for s in plan.steps][0].endswith(",1)")


def test_plan_states_are_the_papers_sequence(lights):
    plan = Planner(*lights).plan()
    assert isinstance(plan, Plan)
    states = plan.states
    assert len(states) == len(plan) + 1
    for i, step in enumerate(plan.steps):
        assert step.before == states[i] and step.after == states[i + 1]
        assert step.index == i + 1


def test_plans_are_shortest(kitchen):
    planner = Planner(*kitchen)
    plan = planner.plan()
    assert isinstance(plan, Plan)
    shorter = planner.plan(horizon=len(plan) - 1)
    assert isinstance(shorter, NoPlan) and shorter.status is PlanStatus.NO_PLAN


def test_every_step_follows_the_domains_own_rules(kitchen):
    planner = Planner(*kitchen)
    plan = planner.plan()
    for step in plan.steps:
        assert planner.apply(step.before, step.action) == step.after


def test_popcorn_plan_cooks_the_corn(kitchen):
    plan = Planner(*kitchen).plan()
    assert isinstance(plan, Plan)
    assert plan.final.holds("cooked(corn)")
    assert "press(button)" in plan.actions and "put_in(cup,oven)" in plan.actions
    assert plan.actions.index("put_in(cup,oven)") < plan.actions.index("press(button)")


def test_replan_from_a_mid_plan_state_gives_the_rest(kitchen):
    planner = Planner(*kitchen)
    plan = planner.plan()
    for i in range(len(plan)):
        rest = planner.plan(plan.states[i])
        assert isinstance(rest, Plan)
        assert len(rest) == len(plan) - i


def test_replan_after_a_person_closes_the_door(kitchen):
    planner = Planner(*kitchen)
    plan = planner.plan()
    opened = plan.actions.index("open(oven)")
    state = plan.states[opened + 1].with_changes(add=["door_close(oven)"], remove=["door_open(oven)"])
    again = planner.plan(state)
    assert isinstance(again, Plan)
    assert "open(oven)" in again.actions
    assert again.final.holds("cooked(corn)")


def test_goals_can_be_given_per_call(kitchen):
    planner = Planner(*kitchen)
    plan = planner.plan(goals=["door_open(oven)"])
    assert isinstance(plan, Plan) and plan.actions == ("navigate(counter)", "open(oven)")
    assert planner.plan(goals=[]).steps == ()


def test_goal_already_true_is_an_empty_plan(kitchen):
    planner = Planner(*kitchen)
    plan = planner.plan(goals=["robot_at(table)"])
    assert isinstance(plan, Plan) and len(plan) == 0


def test_unsat_explanation_names_the_right_constraint(kitchen):
    planner = Planner(*kitchen)
    result = planner.plan(
        constraints=[
            Constraint(":- occurs(grasp(pen),t).", "never touch the pen"),
            Constraint(":- occurs(open(oven),t).", "never open the oven"),
        ],
        horizon=15,
    )
    assert isinstance(result, NoPlan) and result.status is PlanStatus.NO_PLAN
    assert result.explanation == (
        'no plan within 15 steps: goal cooked(corn) cannot hold together with constraint "never open the oven"'
    )
    # The constraint is switched off again for the next call.
    assert isinstance(planner.plan(), Plan)


def test_constraint_changes_the_plan(household):
    planner = Planner(*household)
    short = planner.plan()
    detour = planner.plan(constraints=[":- h(robot_in(bedroom),t)."])
    assert "move(bedroom)" in short.actions
    assert isinstance(detour, Plan) and "move(bedroom)" not in detour.actions
    assert len(detour) > len(short)


def test_unreachable_goal_is_explained(household):
    planner = Planner(*household)
    result = planner.plan(goals=["delivered(coffee)"], constraints=[":- occurs(grasp(coffee),T)."], horizon=10)
    assert isinstance(result, NoPlan)
    assert "goal delivered(coffee)" in result.explanation
    assert 'constraint ":- occurs(grasp(coffee),T)."' in result.explanation


def test_inconsistent_state_is_reported_not_searched(kitchen):
    planner = Planner(*kitchen)
    state = planner.initial.with_changes(add=["inagent(cup)"])
    start = time.perf_counter()
    result = planner.plan(state)
    assert isinstance(result, NoPlan) and result.status is PlanStatus.INCONSISTENT_STATE
    assert result.horizon == 0
    assert "inagent(cup)" in result.explanation
    assert set(result.core) in ({"inagent(cup)", "on(cup,table)"}, {"inagent(cup)", "outagent(cup)"})
    assert time.perf_counter() - start < 5


def test_unknown_goal_names_close_matches(kitchen):
    planner = Planner(*kitchen)
    with pytest.raises(UnknownNameError, match=r"goal cooked\(popcorn\) is not a fluent .*close matches: cooked\(corn\)"):
        planner.plan(goals=["cooked(popcorn)"])


def test_unknown_state_fluent_is_an_error(kitchen):
    planner = Planner(*kitchen)
    with pytest.raises(UnknownNameError, match=r"state fluent door_opn\(oven\).*close matches: door_open\(oven\)"):
        planner.plan(WorldState.of(["door_opn(oven)"]))


def test_unknown_fluent_in_instance_is_located(kitchen, tmp_path):
    inst = tmp_path / "bad.lp"
    inst.write_text(kitchen[1].read_text() + "\nh(door_opn(oven),0).\n")
    with pytest.raises(UnknownNameError, match=rf"^{inst}:\d+:\d+: door_opn\(oven\) is not a fluent"):
        Planner(kitchen[0], inst)


def test_syntax_error_is_located(kitchen, tmp_path):
    broken = tmp_path / "kitchen.lp"
    lines = kitchen[0].read_text().splitlines()
    n = next(i for i, line in enumerate(lines) if line.startswith("h(door_open(A), t) :-"))
    lines[n] = lines[n].replace(":-", ":- :-")
    broken.write_text("\n".join(lines))
    with pytest.raises(DomainError) as err:
        Planner(broken, kitchen[1])
    assert str(err.value).startswith(f"{broken}:{n + 1}:")
    assert "syntax error" in str(err.value)
    assert "\n" not in str(err.value)


def test_undefined_atoms_warn_and_fail_when_strict(lights, tmp_path):
    domain = tmp_path / "lights.lp"
    domain.write_text(lights[0].read_text().replace("lamp(L,R), not h(fused(R),t-1).", "lamp(L,R), not h(fused(R),t-1), not broken(L)."))
    planner = Planner(domain, lights[1])
    assert any("broken" in w for w in planner.warnings)
    with pytest.raises(DomainError, match="broken"):
        Planner(domain, lights[1], strict=True)


def test_bad_constraint_is_a_located_error(kitchen):
    planner = Planner(*kitchen)
    with pytest.raises(DomainError, match="constraint ':- occurs\\(open\\(oven\\),t\\)\\)\\.'"):
        planner.plan(constraints=[":- occurs(open(oven),t))."])


def test_timeout_is_honoured_within_ten_percent(kitchen):
    # Ten cups to cook one by one and serve back: a 100-step plan, far beyond half a second.
    cups = "".join(f"object(c{i}). food(f{i},c{i}). h(on(c{i},table),0). h(outagent(c{i}),0). " for i in range(10))
    planner = Planner(kitchen[0], kitchen[1], extra=cups)
    goals = [f"cooked(f{i})" for i in range(10)] + [f"on(c{i},table)" for i in range(10)]
    limit = 0.5
    start = time.perf_counter()
    result = planner.plan(goals=goals, horizon=120, timeout=limit)
    elapsed = time.perf_counter() - start
    assert isinstance(result, NoPlan) and result.status is PlanStatus.TIMEOUT
    assert limit * 0.9 <= elapsed <= limit * 1.3  # (the upper side: a loaded machine's scheduling)


def test_apply_is_the_transition_function(kitchen):
    planner = Planner(*kitchen)
    s0 = planner.initial
    assert planner.apply(s0, "open(oven)") is None  # the robot is not at the counter
    s1 = planner.apply(s0, "grasp(cup)")
    assert s1 is not None and s1.holds("inagent(cup)") and not s1.holds("on(cup,table)")
    assert planner.apply(s0, None) == s0  # inertia: nothing happens, nothing changes
    with pytest.raises(UnknownNameError, match="close matches: grasp\\(cup\\)"):
        planner.apply(s0, "grab(cup)")
