"""The paper's case study (Section 7.3), symbolically, with exact expectations on the replans."""

from __future__ import annotations

from pathlib import Path

import pytest

from kejia_bt.cli import main
from kejia_bt.events import ConflictDetected, Outcome, PlanMade, Replanned
from kejia_bt.executive import Executive
from kejia_bt.trees import load_tree
from kejia_bt.worlds.scenario import load_scenario
from kejia_bt.worlds.symbolic import SymbolicWorld

ROOT = Path(__file__).resolve().parents[2]
TREE = ROOT / "trees" / "popcorn.xml"
SCENARIOS = ROOT / "scenarios"


def run(scenario: str | None = None, **kwargs):
    root = load_tree(TREE)
    node = next(n for n in root.iterate() if type(n).__name__ == "PlanNode")
    world = SymbolicWorld(node.domain, node.instance, scenario=load_scenario(SCENARIOS / scenario) if scenario else None)
    result = Executive(world, **kwargs).run(root)
    plans = [e.actions for e in result.events if isinstance(e, PlanMade)]
    conflicts = [e for e in result.events if isinstance(e, ConflictDetected)]
    return result, world, plans, conflicts


def test_undisturbed_popcorn_finishes_without_replanning():
    result, world, plans, conflicts = run()
    assert result.outcome is Outcome.SUCCESS
    assert len(plans) == 1 and not conflicts
    assert world.state.holds("cooked(corn)")


def test_scenario1_world_differs_before_the_first_action():
    result, world, plans, conflicts = run("scenario1_cup_moved.toml")
    assert result.outcome is Outcome.SUCCESS and result.replans == 1
    (c,) = conflicts
    assert (c.tick, c.step, c.kind) == (0, 1, "conflict")  # before the first action ran
    assert c.expected == {"on(cup,table)"} and c.unexpected == {"on(cup,counter)"}
    assert plans[1] == ("navigate(counter)", "open(oven)", "grasp(cup)", "put_in(cup,oven)",
                        "close(oven)", "press(button)", "wait(oven)")
    assert world.state.holds("cooked(corn)")


def test_scenario3_door_closed_with_full_gripper_places_opens_grasps_again():
    result, world, plans, conflicts = run("scenario3_door_closed_before_put_in.toml")
    assert result.outcome is Outcome.SUCCESS and result.replans == 1
    (c,) = conflicts
    assert c.action == "put_in(cup,oven)" and c.kind == "conflict"
    assert c.expected == {"door_open(oven)"} and c.unexpected == {"door_close(oven)"}
    assert plans[1][:3] == ("place(cup,counter)", "open(oven)", "grasp(cup)")
    assert plans[1][3:] == ("put_in(cup,oven)", "close(oven)", "press(button)", "wait(oven)")
    assert world.state.holds("cooked(corn)")


def test_scenario4_person_opens_the_door_robot_closes_it_again():
    result, world, plans, conflicts = run("scenario4_door_opened.toml")
    assert result.outcome is Outcome.SUCCESS and result.replans == 1
    assert conflicts[0].unexpected == {"door_open(oven)"}
    assert plans[1] == ("close(oven)", "press(button)", "wait(oven)")


def test_scenario6_failed_open_is_tried_again():
    result, world, plans, conflicts = run("scenario6_open_fails.toml")
    assert result.outcome is Outcome.SUCCESS and result.replans == 1
    (c,) = conflicts
    assert c.kind == "action_failed" and c.action == "open(oven)" and "holds the door shut" in c.reason
    assert plans[1][0] == "open(oven)"


def test_a_skill_that_fails_the_same_way_twice_ends_with_its_reason():
    result, world, plans, conflicts = run("skill_fails_always.toml", max_replans=10)
    assert result.outcome is Outcome.GAVE_UP and result.replans == 1
    assert result.reason == "grasp(cup) failed twice in a row the same way: grasp(cup) failed: the fingers do not close"
    assert len(conflicts) == 2 and all(c.kind == "action_failed" for c in conflicts)


def test_a_skill_that_fails_differently_each_time_spends_the_replan_budget(tmp_path):
    reasons = ["the fingers slip", "the cup tips over", "the wrist stalls", "the cup is wet", "the hand shakes"]
    scenario = tmp_path / "fails_differently.toml"
    scenario.write_text("".join(f'[[failure]]\naction = "grasp"\ntimes = 1\nreason = "{r}"\n' for r in reasons))
    result, world, plans, conflicts = run(str(scenario), max_replans=3)
    assert result.outcome is Outcome.GAVE_UP and result.replans == 3
    assert "replan budget of 3" in result.reason
    assert [c.reason.rsplit(": ", 1)[-1] for c in conflicts] == reasons[:4]


def test_the_same_failure_not_in_a_row_is_tried_again(tmp_path):
    # slip, tip over, slip: never the same way twice in a row, so the fourth grasp is made (and succeeds)
    reasons = ["the fingers slip", "the cup tips over", "the fingers slip"]
    scenario = tmp_path / "slips_apart.toml"
    scenario.write_text("".join(f'[[failure]]\naction = "grasp"\ntimes = 1\nreason = "{r}"\n' for r in reasons))
    result, world, plans, conflicts = run(str(scenario), max_replans=10)
    assert result.outcome is Outcome.SUCCESS and result.replans == 3, result.reason


def test_a_failure_way_ignores_the_numbers_in_it():
    from kejia_bt.executive import failure_way

    assert failure_way("the arm is blocked (0.31 rad)") == failure_way("The arm is blocked (0.28 rad)")
    assert failure_way("the arm is blocked") != failure_way("no IK solution")


def test_disturbance_during_the_last_step():
    result, world, plans, conflicts = run("disturbance_last_step.toml")
    assert result.outcome is Outcome.SUCCESS
    assert conflicts[0].action == "wait(oven)"
    assert plans[-1] == ("close(oven)", "press(button)", "wait(oven)")


def test_divergence_is_detected_on_the_first_tick_after_it_appears():
    result, world, plans, conflicts = run("scenario4_door_opened.toml")
    # The disturbance is applied in world.step() after tick k; the guard sees it on tick k+1.
    scenario = load_scenario(SCENARIOS / "scenario4_door_opened.toml")
    assert scenario.disturbances[0].after_ticks == 1
    replanned = [e for e in result.events if isinstance(e, Replanned)]
    assert replanned and replanned[0].tick == conflicts[0].tick + 1


def test_impossible_goal_ends_with_the_explanation(tmp_path):
    tree = tmp_path / "never_open.xml"
    tree.write_text(TREE.read_text().replace('goal="cooked(corn)"', 'goal="cooked(corn)" constraints=":- occurs(open(oven),t)." horizon="12"')
                    .replace("../domains", str(ROOT / "domains")))
    root = load_tree(tree)
    node = next(n for n in root.iterate() if type(n).__name__ == "PlanNode")
    result = Executive(SymbolicWorld(node.domain, node.instance)).run(root)
    assert result.outcome is Outcome.NO_PLAN
    assert result.reason == ('no plan within 12 steps: goal cooked(corn) cannot hold together with '
                             'constraint ":- occurs(open(oven),t)."')


def test_time_limit_is_world_time():
    result, *_ = run(time_limit=0.5)
    assert result.outcome is Outcome.GAVE_UP and "0.5 s (world time)" in result.reason


@pytest.mark.parametrize("scenario", sorted(p.name for p in SCENARIOS.glob("*.toml")))
def test_cli_runs_every_scenario(scenario, capsys):
    code = main(["run", str(TREE), "--scenario", str(SCENARIOS / scenario), "--max-replans", "3"])
    out = capsys.readouterr().out
    assert code == (1 if scenario == "skill_fails_always.toml" else 0)
    assert "done:" in out


def test_run_acts_on_a_spoken_constraint(capsys):
    code = main(["run", str(TREE), "--say", "heat the popcorn, but don't put the cup on the counter"])
    captured = capsys.readouterr()
    assert code == 0
    assert "understood: I will heat the popcorn, and I will never put the cup on the counter." in captured.err
    assert "place(cup,counter)" not in captured.out and "done: success" in captured.out


def test_run_refuses_a_sentence_it_does_not_understand(capsys):
    assert main(["run", str(TREE), "--say", "heat the popcron"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "popcron" in err and "Traceback" not in err


@pytest.mark.skipif(__import__("shutil").which("espeak-ng") is None, reason="espeak-ng is not installed")
def test_run_listens_to_a_wav_file(tmp_path, capsys):
    from tests.nlu.test_speech import synthesise

    wav = tmp_path / "command.wav"
    synthesise("heat the popcorn but don't put the cup on the counter", wav)
    assert main(["run", str(TREE), "--listen", str(wav), "--yes"]) == 0
    captured = capsys.readouterr()
    heard = captured.err.split("heard: ", 1)[1].splitlines()[0]
    assert heard.replace("that", "the") == "heat the popcorn but don't put the cup on the counter"
    assert "place(cup,counter)" not in captured.out and "done: success" in captured.out


def test_record_needs_the_simulated_world(capsys):
    assert main(["run", str(TREE), "--record", "run.mp4"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--record needs --world sapien" in err


def test_a_change_that_does_not_matter_corrects_the_belief_without_interrupting(tmp_path):
    """A person moves the pen while the robot drives: the rest of the plan is still the shortest,
    so the belief is corrected and navigate goes on (no replan, no restart); moving the cup
    instead matters and replans."""
    from kejia_bt.events import BeliefUpdated, StepStarted
    from kejia_bt.planning import Planner

    root = load_tree(TREE)
    node = next(n for n in root.iterate() if type(n).__name__ == "PlanNode")
    path = tmp_path / "pen.toml"
    path.write_text('[[disturbance]]\nsay = "a person moves the pen"\nduring = "navigate(counter)"\nafter_ticks = 1\n'
                    'add = ["on(pen,counter)"]\nremove = ["on(pen,table)"]\n')
    world = SymbolicWorld(node.domain, node.instance, scenario=load_scenario(path), ticks_per_action=4)
    result = Executive(world).run(root)
    assert result.outcome is Outcome.SUCCESS and result.replans == 0
    updates = [e for e in result.events if isinstance(e, BeliefUpdated)]
    assert [(u.action, u.expected, u.unexpected) for u in updates][:1] == [
        ("navigate(counter)", frozenset({"on(pen,table)"}), frozenset({"on(pen,counter)"}))]
    assert len(updates) == 1  # the later steps were told too
    starts = [e.action for e in result.events if isinstance(e, StepStarted)]
    planned = next(e for e in result.events if type(e).__name__ == "PlanMade").actions
    assert starts.count("navigate(counter)") == planned.count("navigate(counter)")  # never restarted

    held = "inagent(cup)" in next(s for s in Planner(node.domain, node.instance).plan().steps
                                  if s.action == "navigate(counter)").before.fluents
    change = ('add = ["on(cup,table)", "outagent(cup)"]\nremove = ["inagent(cup)"]\n' if held  # (the shortest plan
              else 'add = ["on(cup,counter)"]\nremove = ["on(cup,table)"]\n')  # chosen may carry it or not)
    path.write_text('[[disturbance]]\nsay = "a person moves the cup"\nduring = "navigate(counter)"\nafter_ticks = 1\n'
                    + change)
    root = load_tree(TREE)
    node = next(n for n in root.iterate() if type(n).__name__ == "PlanNode")
    world = SymbolicWorld(node.domain, node.instance, scenario=load_scenario(path), ticks_per_action=4)
    result = Executive(world).run(root)
    assert result.outcome is Outcome.SUCCESS and result.replans == 1
