"""Worlds and skills: every action of every shipped domain has a skill; new domains need no code."""

from __future__ import annotations

from pathlib import Path

import py_trees
import pytest

from kejia_bt.bt import PlanNode
from kejia_bt.events import Outcome
from kejia_bt.executive import Executive
from kejia_bt.planning import Planner
from kejia_bt.skills import parse_action
from kejia_bt.testing import symbolic_world
from kejia_bt.worlds.scenario import ScenarioError, load_scenario
from kejia_bt.worlds.symbolic import SymbolicWorld

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = [(ROOT / "domains" / "kitchen.lp", ROOT / "domains" / "instances" / "popcorn.lp"),
           (ROOT / "domains" / "household.lp", ROOT / "domains" / "instances" / "coffee.lp")]


def _worlds(domain, instance):
    yield SymbolicWorld(domain, instance)
    # The simulated kitchen claims kitchen.lp once sim/ provides it.
    try:
        from sim.world import SapienWorld  # type: ignore[import-not-found]
    except ImportError:
        return
    if domain.stem in getattr(SapienWorld, "DOMAINS", ()):
        yield SapienWorld(domain, instance)


@pytest.mark.parametrize("domain,instance", SHIPPED, ids=lambda p: p.name)
def test_every_action_has_a_skill_in_every_world_that_claims_the_domain(domain, instance):
    names = {parse_action(a)[0] for a in Planner(domain, instance).actions}
    for world in _worlds(domain, instance):
        if domain.stem in world.domains:
            assert world.skills.missing(names) == [], type(world).__name__


def test_a_new_domain_runs_in_the_symbolic_world_with_no_code():
    # tests/fixtures/lights.lp was written from domains/README.md alone; no tree ships it.
    lights = ROOT / "tests" / "fixtures" / "lights.lp"
    instance = ROOT / "tests" / "fixtures" / "lights_instance.lp"
    node = PlanNode("lights", str(lights), str(instance))
    root = py_trees.composites.Sequence("root", memory=True, children=[node])
    world = SymbolicWorld(lights, instance)
    result = Executive(world).run(root)
    assert result.outcome is Outcome.SUCCESS
    assert {"on(a)", "on(c)"} <= world.state.fluents


def test_symbolic_world_from_a_state():
    domain = ROOT / "domains" / "kitchen.lp"
    world = symbolic_world(domain, ["robot_at(counter)", "door_close(oven)", "on(cup,counter)", "outagent(cup)",
                                    "on(bottle,counter)", "outagent(bottle)", "on(pen,table)", "outagent(pen)",
                                    "on(box,table)", "outagent(box)"], instance=ROOT / "domains" / "instances" / "popcorn.lp")
    skill = world.skill("open(oven)")
    skill.start("open(oven)")
    statuses = [skill.step().value for _ in range(3)]
    assert statuses == ["running", "running", "success"]
    assert world.perceive().holds("door_open(oven)")


def test_scenario_errors_are_located(tmp_path):
    bad = tmp_path / "s.toml"
    bad.write_text('[[disturbance]]\nsay = "x"\nat = 3\n')
    with pytest.raises(ScenarioError, match=r"s.toml:3: \[\[disturbance\]\] 1: 'at': unknown key"):
        load_scenario(bad)
    bad.write_text('[[disturbance]]\nat_tick = 3\nadd = ["door_opn(oven)"]\n')
    with pytest.raises(ScenarioError, match=r"door_opn\(oven\) is not a fluent.*close matches: door_open\(oven\)"):
        SymbolicWorld(*SHIPPED[0], scenario=load_scenario(bad))


def test_scenario_acts_are_reported_but_change_nothing_symbolically(tmp_path):
    """A physical act (push the arm, turn a camera) has no fluents: the symbolic world reports it
    and its state stays; its keys are checked when the file loads."""
    from kejia_bt.worlds.scenario import ScenarioError, load_scenario
    from kejia_bt.worlds.symbolic import SymbolicWorld

    path = tmp_path / "s.toml"
    path.write_text('[[disturbance]]\nsay = "a person knocks the camera"\nat_tick = 2\nact = "turn_camera"\n'
                    'params = { yaw_deg = 3 }\n')
    world = SymbolicWorld(ROOT / "domains/kitchen.lp", ROOT / "domains/instances/popcorn.lp", scenario=load_scenario(path))
    events, before = [], world.state
    world.listeners.append(events.append)
    for _ in range(3):
        world.step()
    assert [e.say for e in events] == ["a person knocks the camera"] and world.state == before
    bad = {
        'params = { yaw_deg = 3 }\n': "'params' needs 'act'",
        'stage = "approach"\nact = "push_arm"\n': "'stage' needs 'during'",
        '': "nothing happens",
    }
    for body, message in bad.items():
        path.write_text(f'[[disturbance]]\nsay = "x"\nat_tick = 1\n{body}')
        with pytest.raises(ScenarioError, match=message):
            load_scenario(path)


def test_the_executive_tells_a_world_the_constraints_in_force():
    """Constraints of the tree's plan nodes and spoken ones reach a world that asks for them
    (the simulated kitchen turns rooms into forbidden regions of its path planner)."""
    from kejia_bt.planning.plan import Constraint
    from kejia_bt.trees import load_tree
    from kejia_bt.worlds.symbolic import SymbolicWorld

    class Listening(SymbolicWorld):
        told: tuple = ()

        def constrain(self, constraints):
            self.told = tuple(str(c) for c in constraints)

    root = load_tree(ROOT / "trees/popcorn_flat.xml")
    node = next(n for n in root.iterate() if isinstance(n, PlanNode))
    world = Listening(node.domain, node.instance)
    spoken = Constraint(":- occurs(open(oven),t).", "never open the oven")
    Executive(world, extra_constraints=(spoken,)).run(root)
    assert world.told == (":- h(robot_at(bedroom),t).", ":- occurs(open(oven),t).")
