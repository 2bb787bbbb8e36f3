"""Single behaviours and small trees, tested with the kit in kejia_bt.testing."""

from __future__ import annotations

import json
import re

import py_trees
import pytest
from py_trees.common import Status

from kejia_bt.bt import ActionLeaf, ReplanKind, StepGuard
from kejia_bt.cli import main
from kejia_bt.compiler import compile_plan
from kejia_bt.planning import Plan, PlanStep, WorldState
from kejia_bt.testing import ScriptedWorld, TickCapReached, tick_until_done
from kejia_bt.trees import TreeFileError, load_tree


@pytest.fixture(autouse=True)
def clean_blackboard():
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


def test_leaf_runs_its_skill_to_success():
    # The example test of the README.
    world = ScriptedWorld(outcomes={"open(oven)": ["running", "running", "success"]})
    leaf = ActionLeaf("open", "open(oven)")
    leaf.setup(world=world)
    assert tick_until_done(leaf, world, max_ticks=10) == 3
    assert leaf.status == Status.SUCCESS


def test_tick_cap_is_asserted():
    world = ScriptedWorld(outcomes={"wait": ["running"]})
    leaf = ActionLeaf("wait", "wait(oven)")
    leaf.setup(world=world)
    with pytest.raises(TickCapReached):
        tick_until_done(leaf, world, max_ticks=5)


def test_stopping_a_running_leaf_cancels_its_skill():
    world = ScriptedWorld(outcomes={"navigate": ["running"]})
    leaf = ActionLeaf("go", "navigate(table)")
    leaf.setup(world=world)
    leaf.tick_once()
    leaf.stop(Status.INVALID)
    assert world.created[0].stopped


def _step(before, after, action="open(oven)", index=1):
    return PlanStep(index, action, WorldState.of(before), WorldState.of(after))


OBS = frozenset({"door_open(oven)", "door_close(oven)", "robot_at(counter)", "inagent(cup)"})


def _guarded(world, step, key="/test/replan"):
    guard = StepGuard("01 open(oven)", ActionLeaf("open(oven)", step.action), step, OBS, key)
    for node in guard.iterate():
        node.setup(world=world)
    return guard


def test_guard_flags_a_conflict_before_the_action_starts():
    world = ScriptedWorld(percept=["door_open(oven)", "robot_at(counter)"])
    step = _step(["door_close(oven)", "robot_at(counter)"], ["door_open(oven)", "robot_at(counter)"])
    guard = _guarded(world, step)
    guard.tick_once()
    assert guard.status == Status.FAILURE and not world.created  # the skill never started
    request = py_trees.blackboard.Blackboard.get("/test/replan")
    assert request.kind is ReplanKind.CONFLICT
    assert request.expected == {"door_close(oven)"} and request.unexpected == {"door_open(oven)"}


def test_guard_ignores_what_the_running_action_changes_but_flags_the_rest():
    step = _step(["door_close(oven)", "robot_at(counter)"], ["door_open(oven)", "robot_at(counter)"])
    world = ScriptedWorld(percept=["door_close(oven)", "robot_at(counter)"], outcomes={"open": ["running"]})
    guard = _guarded(world, step)
    guard.tick_once()
    world.see(add=["door_open(oven)"], remove=["door_close(oven)"])  # half-open: the action's own change
    guard.tick_once()
    assert guard.status == Status.RUNNING
    world.see(add=["inagent(cup)"])  # something else changed: a person put a cup in its hand
    guard.tick_once()
    assert guard.status == Status.FAILURE and world.created[0].stopped
    assert py_trees.blackboard.Blackboard.get("/test/replan").unexpected == {"inagent(cup)"}


def test_guard_reports_a_failed_action_and_missing_effects():
    step = _step(["door_close(oven)"], ["door_open(oven)"])
    world = ScriptedWorld(percept=["door_close(oven)"], outcomes={"open": ["failure"]})
    guard = _guarded(world, step)
    guard.tick_once()
    assert py_trees.blackboard.Blackboard.get("/test/replan").kind is ReplanKind.ACTION_FAILED
    world = ScriptedWorld(percept=["door_close(oven)"], outcomes={"open": ["success"]})
    guard = _guarded(world, step, key="/test/replan2")
    guard.tick_once()
    request = py_trees.blackboard.Blackboard.get("/test/replan2")
    assert request.kind is ReplanKind.EFFECT_MISSING and request.expected == {"door_open(oven)"}


def test_compiled_tree_is_named_from_the_plan():
    s0, s1, s2 = WorldState.of(["door_close(oven)"]), WorldState.of(["door_open(oven)"]), WorldState.of(["door_open(oven)", "inagent(cup)"])
    plan = Plan(s0, (PlanStep(1, "open(oven)", s0, s1), PlanStep(2, "grasp(cup)", s1, s2)), ("inagent(cup)",))
    tree = compile_plan(plan, OBS, "/test/replan")
    assert [c.name for c in tree.children] == ["01 open(oven)", "02 grasp(cup)", "goal inagent(cup)"]
    world = ScriptedWorld(percept=["door_close(oven)"], outcomes={"open": ["success"], "grasp": ["success"]})
    for node in tree.iterate():
        node.setup(world=world)
    world.outcomes["open"] = ["success"]
    tree.tick_once()  # open succeeds but the scripted world does not change: effect missing
    assert tree.status == Status.FAILURE
    assert "digraph" in py_trees.display.dot_tree(tree).to_string()


def test_tree_file_errors_name_file_line_and_node(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text('<root BTCPP_format="4">\n <BehaviorTree ID="T">\n  <Sequence name="s">\n   <Sequnce/>\n  </Sequence>\n </BehaviorTree>\n</root>\n')
    with pytest.raises(TreeFileError, match=rf"^{bad}:4: /T/s/Sequnce: unknown node type <Sequnce>; close matches: Sequence"):
        load_tree(bad)
    bad.write_text('<root BTCPP_format="4">\n <BehaviorTree ID="T">\n  <Plan name="p"/>\n </BehaviorTree>\n</root>\n')
    with pytest.raises(TreeFileError, match=rf"^{bad}:3: /T/p: <Plan> needs the port 'domain'"):
        load_tree(bad)
    bad.write_text('<root><BehaviorTree ID="T"><Sequence></BehaviorTree></root>')
    with pytest.raises(TreeFileError, match=rf"^{bad}:1:\d+: mismatched tag"):
        load_tree(bad)


def test_cli_run_bad_input_exits_2_without_traceback(tmp_path, capsys):
    bad = tmp_path / "bad.xml"
    bad.write_text('<root BTCPP_format="4"><BehaviorTree ID="T"><Skil action="x"/></BehaviorTree></root>')
    assert main(["run", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown node type <Skil>" in err and "Traceback" not in err


def test_cli_run_writes_a_jsonl_log(tmp_path, capsys):
    from pathlib import Path

    tree = Path(__file__).resolve().parents[2] / "trees" / "popcorn.xml"
    log = tmp_path / "run.jsonl"
    assert main(["run", str(tree), "--log", str(log)]) == 0
    records = [json.loads(line) for line in log.read_text().splitlines()]
    kinds = {r["event"] for r in records}
    assert {"Tick", "PlanMade", "StepStarted", "StepFinished", "Done"} <= kinds
    assert records[-1]["event"] == "Done" and records[-1]["outcome"] == "success"
    assert "occurs(open(oven)," in capsys.readouterr().out


def test_render_draws_the_expanded_plan(tmp_path, capsys):
    from pathlib import Path

    tree = Path(__file__).resolve().parents[2] / "trees" / "popcorn.xml"
    out = tmp_path / "tree.dot"
    assert main(["render", str(tree), "--out", str(out)]) == 0
    text = out.read_text()
    assert '"09 wait(oven)"' in text and "heat the popcorn (9 steps)" in text
    assert re.search(r'"0[1-8] grasp\(cup\)"', text)
