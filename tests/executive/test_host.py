"""Guards talk to their host (the executive) through GuardHost; the executive reads requests through a blackboard client."""

from __future__ import annotations

import py_trees
import pytest
from py_trees.common import Status

from kejia_bt.bt import ActionLeaf, StepGuard
from kejia_bt.bt.host import NO_HOST, GuardHost, PlanHost
from kejia_bt.executive import Executive
from kejia_bt.planning import PlanStep, WorldState
from kejia_bt.testing import ScriptedWorld

OBS = frozenset({"door_open(oven)", "door_close(oven)", "robot_at(counter)", "pen_at(table)"})


@pytest.fixture(autouse=True)
def clean_blackboard():
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


class RecordingHost:
    """A host that writes down what it hears and absorbs a difference or not."""

    def __init__(self, absorb: bool) -> None:
        self.absorb = absorb
        self.heard: list[tuple[str, Status | None]] = []
        self.asked: list[tuple[WorldState, frozenset[str], frozenset[str]]] = []

    def on_step(self, guard: StepGuard, status: Status | None) -> None:
        self.heard.append((guard.name, status))

    def still_on_plan(self, guard: StepGuard, seen: WorldState, missing: frozenset[str], extra: frozenset[str]) -> bool:
        self.asked.append((seen, missing, extra))
        return self.absorb


def _guard(world, host=None):
    step = PlanStep(1, "open(oven)", WorldState.of(["door_close(oven)", "robot_at(counter)"]),
                    WorldState.of(["door_open(oven)", "robot_at(counter)"]))
    guard = StepGuard("01 open(oven)", ActionLeaf("open(oven)", step.action), step, OBS, "/test/replan")
    extra = {} if host is None else {"host": host}
    for node in guard.iterate():
        node.setup(world=world, **extra)
    return guard


def test_a_guard_alone_has_the_host_that_does_nothing():
    world = ScriptedWorld(percept=["door_close(oven)", "robot_at(counter)", "pen_at(table)"])
    guard = _guard(world)
    assert guard.host is NO_HOST
    assert NO_HOST.still_on_plan(guard, WorldState.of([]), frozenset(), frozenset()) is False
    world.see(remove=["pen_at(table)"])  # no host to ask: any difference is a conflict
    guard.tick_once()
    assert guard.status == Status.FAILURE


def test_the_host_hears_start_and_finish():
    world = ScriptedWorld(percept=["door_close(oven)", "robot_at(counter)"], outcomes={"open": ["running", "success"]})
    host = RecordingHost(absorb=False)
    guard = _guard(world, host)
    guard.tick_once()
    assert host.heard == [("01 open(oven)", None)] and not host.asked  # the world is as predicted
    world.see(add=["door_open(oven)"], remove=["door_close(oven)"])
    guard.tick_once()
    assert guard.status == Status.SUCCESS and host.heard[-1] == ("01 open(oven)", Status.SUCCESS)


def test_a_host_that_absorbs_is_asked_with_what_was_seen():
    step = PlanStep(1, "open(oven)", WorldState.of(["door_close(oven)", "pen_at(table)"]), WorldState.of(["door_open(oven)", "pen_at(table)"]))
    world = ScriptedWorld(percept=["door_close(oven)"], outcomes={"open": ["running"]})
    host = RecordingHost(absorb=True)
    guard = StepGuard("01 open(oven)", ActionLeaf("open(oven)", step.action), step, OBS, "/test/replan")
    for node in guard.iterate():
        node.setup(world=world, executive=host)
    guard.tick_once()
    assert guard.status == Status.RUNNING  # absorbed: the action started
    seen, missing, extra = host.asked[0]
    assert missing == {"pen_at(table)"} and not extra and "pen_at(table)" not in seen.fluents


def test_a_failed_leaf_names_why():
    world = ScriptedWorld(outcomes={"open": ["failure"]})
    leaf = ActionLeaf("open", "open(oven)")
    assert leaf.failure == ""
    leaf.setup(world=world)
    leaf.tick_once()
    assert leaf.status == Status.FAILURE and leaf.failure == world.created[0].failure


def test_the_executive_is_the_host_of_guards_and_plan_nodes():
    assert {GuardHost, PlanHost} <= set(Executive.__mro__)  # explicitly, not only by shape


def test_the_executive_takes_a_request_off_the_blackboard():
    executive = Executive(ScriptedWorld())
    assert executive._take_request("/kejia/replan/x") is None
    writer = py_trees.blackboard.Client(name="writer")
    writer.register_key(key="/kejia/replan/x", access=py_trees.common.Access.WRITE)
    writer.set("/kejia/replan/x", "a request")
    assert executive._take_request("/kejia/replan/x") == "a request"
    assert not py_trees.blackboard.Blackboard.exists("/kejia/replan/x")
