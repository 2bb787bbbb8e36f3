"""In the simulated kitchen with two cups, "the red cup" is the cup the head camera sees red.

``KejiaKitchenTwoCups-v1`` (sim/env/two_cups.py) adds a red cup to the table; the instance
(fixtures/two_cups_seen.lp) states no colours. The robot looks once; perception names each
detected object's colour from its pixels, the belief reports them as the symbolic world's static
facts (``colour(O,C)``), and the dialogue layer reads the descriptions with them. ``kejia run
--world sapien --say`` does the same: the world first (the instance names the spare cup, so it is
the kitchen with two cups), then the command read with what the robot sees: the colours, and
where the things are (the belief's ``on(...)``/``in(...)`` after the look), which a question back
names ("Which cup on the table: ...?") and an answer by place is read by.
"""

from __future__ import annotations

import json

import pytest

from kejia_bt.nlu import AmbiguousReferenceError, NoReferentError, parse_command

from .conftest import DOMAINS, FIXTURES

pytestmark = [pytest.mark.sim, pytest.mark.filterwarnings("ignore::DeprecationWarning")]

KITCHEN = DOMAINS / "kitchen.lp"
TWO_CUPS = FIXTURES / "two_cups_seen.lp"


TREE = str(FIXTURES / "two_cups_seen.xml")


@pytest.fixture(scope="module")
def world():
    from sim.plugin import make_sapien_world

    # as kejia run --world sapien makes it: the instance names spare_cup, so the kitchen with two
    # cups, whose spare cup the robot knows as the cup's shape in red (sim.world.kitchen_for)
    w = make_sapien_world(str(KITCHEN), str(TWO_CUPS), seed=0)
    w.perceive()
    yield w
    w.close()


def test_an_instance_with_a_spare_cup_is_the_kitchen_with_two_cups(world):
    import sim.env.two_cups as two_cups

    assert isinstance(world.env, two_cups.KejiaKitchenTwoCupsEnv) and "spare_cup" in world.belief.templates
    assert sorted(world.env.objects) == sorted(two_cups.CONTENTS.objects)  # what it declares (sim/env/contents.py)
    assert world.belief.templates["spare_cup"].round  # perceived as the cup is: by its model's shape


def test_the_belief_reports_the_colours_seen(world):
    state = world.perceive()
    assert {"on(cup,table)", "on(spare_cup,table)"} <= set(state.fluents)
    seen = world.belief.attributes()
    assert "colour(spare_cup,red)" in seen and "colour(cup,blue)" in seen
    assert "colour(pen,pink)" in seen and "colour(box,teal)" in seen


def test_the_red_cup_is_the_one_seen_red(world):
    seen = world.belief.attributes()
    assert parse_command("pick up the red cup", KITCHEN, TWO_CUPS, attributes=seen).goals == ["inagent(spare_cup)"]
    assert parse_command("put the blue cup on the counter", KITCHEN, TWO_CUPS,
                         attributes=seen).goals == ["on(cup,counter)"]
    with pytest.raises(NoReferentError):  # nothing in the instance says which cup is red
        parse_command("pick up the red cup", KITCHEN, TWO_CUPS)


def _kejia_run(world, monkeypatch, *argv: str, tree: str = TREE) -> tuple[int, list[bool]]:
    """``kejia run TREE --world sapien ARGV`` on the module's world (one simulator for the file;
    ``tree``'s instance says what the robot believes before it looks)."""
    from kejia_bt.cli import main, run_cmd

    closed: list[bool] = []

    def make_world(kind, root, *args, **kwargs):
        assert kind.name == "sapien"
        return world

    monkeypatch.setattr(run_cmd, "make_world", make_world)
    monkeypatch.setattr(world, "close", lambda: closed.append(True))  # the fixture closes it at the end
    return main(["run", tree, "--world", "sapien", *argv]), closed


@pytest.mark.parametrize(("sentence", "message"), [
    ("put the green cup on the counter", "there is no green cup"),
    ("put the cup on the counter", '"the cup" is ambiguous'),  # off a terminal: refused, not asked
])
def test_kejia_run_refuses_what_the_percepts_refuse_and_closes_the_world(world, monkeypatch, capsys, sentence,
                                                                          message):
    code, closed = _kejia_run(world, monkeypatch, "--say", sentence)
    err = capsys.readouterr().err
    assert code == 2 and closed == [True]
    assert err.count("\n") == 1 and err.startswith(f"kejia run: error: {message}") and "Traceback" not in err


def test_a_question_back_names_the_places_seen_not_the_instances(world, monkeypatch, capsys):
    # two_cups_moved.lp has the spare cup on the counter; the robot sees both cups on the table
    from kejia_bt.cli import run_cmd
    from kejia_bt.nlu.dialogue import understand
    from kejia_bt.planning.planner import Planner
    from sim.plugin import SAPIEN

    moved = FIXTURES / "two_cups_moved.lp"
    with pytest.raises(AmbiguousReferenceError) as instance:  # the instance's places
        parse_command("pick up the cup", KITCHEN, moved, attributes=world.belief.attributes())
    assert instance.value.options == ("the blue one on the table", "the red one on the counter")
    asked: list[str] = []
    monkeypatch.setattr(run_cmd, "_interactive", lambda: True)
    monkeypatch.setattr(run_cmd, "_ask", lambda question: asked.append(question) or "the one on the counter")
    code, closed = _kejia_run(world, monkeypatch, "--say", "pick up the cup", tree=str(FIXTURES / "two_cups_moved.xml"))
    err = capsys.readouterr().err
    assert asked == ["Which cup on the table: the blue one or the red one?"]  # where they are seen
    # no cup is seen on the counter: the answer picks none (by the instance's it was the spare cup)
    assert code == 2 and closed == [True]
    assert err.count("\n") == 1 and err.startswith('kejia run: error: "the cup" is ambiguous')
    with Planner(KITCHEN, moved) as planner:
        seen = run_cmd._perceived(SAPIEN, world, planner)
    assert {"on(cup,table)", "on(spare_cup,table)"} <= seen["state"].fluents
    command, turns = understand("pick up the cup", KITCHEN, moved, ask=lambda question: "the red one", **seen)
    assert command.goals == ["inagent(spare_cup)"] and turns == [(asked[0], "the red one")]


def test_kejia_run_says_the_red_cup_and_plans_for_the_cup_seen_red(world, monkeypatch, capsys, tmp_path):
    # the last test of the file: it ticks the world twice (the plan is made on the first tick)
    log = tmp_path / "run.jsonl"
    code, closed = _kejia_run(world, monkeypatch, "--say", "bring the red cup to the counter, then put the blue cup "
                              "in the oven", "--time-limit", "0.05", "--log", str(log))
    assert code == 1 and closed == [True]  # gave up at the time limit, just after planning
    # the echo names each cup by the colour seen, not by its constant ("the spare cup")
    assert "understood: I will put the red cup on the counter, and I will put the blue cup in the oven." in (
        capsys.readouterr().err)
    events = [json.loads(line) for line in log.read_text().splitlines()]
    assert events[0]["options"]["goals"] == ["on(spare_cup,counter)", "in(cup,oven)"]
    plan = next(e for e in events if e["event"] == "PlanMade")["actions"]
    assert {"place(spare_cup,counter)", "put_in(cup,oven)"} <= set(plan)
