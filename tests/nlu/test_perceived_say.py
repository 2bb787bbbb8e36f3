"""``kejia run --say`` in a world that perceives what things look like: the world first, then the command.

A world kind with ``attributes`` (the simulated kitchen's: the colours the head camera sees) is
made before the command is understood, and the command's descriptions are read with what it
perceives ("the red cup" is the cup seen red). What no percept can change (an unknown word, a
sentence outside the grammar) is still refused before the world is made; what is refused after
(no such thing, which one?) closes the world. Here a fake kind, the symbolic world of
``two_cups_seen.lp`` (which states no colours) with colours "seen", stands for the simulator;
``test_colour_sim.py`` runs the same path in the simulated kitchen. A second fake kind perceives
the blue cup on the counter, where the instance has it on the table: a question back names the
places perceived, and an answer by place picks the cup perceived there.
"""

from __future__ import annotations

import json

import pytest

from kejia_bt.cli import main, run_cmd
from kejia_bt.worlds.registry import WorldKind
from kejia_bt.worlds.symbolic import SymbolicWorld

from .conftest import FIXTURES

TREE = str(FIXTURES / "two_cups_seen.xml")
SEEN = ("colour(cup,blue)", "colour(spare_cup,red)")
EVENTS: list[str] = []


class SeeingWorld(SymbolicWorld):
    def close(self) -> None:
        EVENTS.append("closed")
        super().close()


def make_seeing(domain, instance, *, scenario, ticks_per_action, seed=0):
    EVENTS.append("made")
    return SeeingWorld(domain, instance, ticks_per_action=ticks_per_action)


def seen_attributes(world) -> list[str]:
    assert isinstance(world, SeeingWorld)  # the world is there when it is asked what it sees
    EVENTS.append("looked")
    return list(SEEN)


def make_moved(domain, instance, *, scenario, ticks_per_action, seed=0):
    """The kitchen as perceived: the blue cup on the counter (the instance has it on the table)."""
    world = make_seeing(domain, instance, scenario=scenario, ticks_per_action=ticks_per_action, seed=seed)
    world.state = world.state.with_changes(add=["on(cup,counter)"], remove=["on(cup,table)"])
    return world


SEEING = WorldKind("seeing", make=make_seeing, attributes=seen_attributes)
MOVED = WorldKind("seeing-moved", make=make_moved, attributes=seen_attributes)


@pytest.fixture(autouse=True)
def seeing_kind(monkeypatch):
    real = run_cmd.world_kind
    kinds = {kind.name: kind for kind in (SEEING, MOVED)}
    monkeypatch.setattr(run_cmd, "world_kind", lambda name: kinds.get(name) or real(name))
    EVENTS.clear()


def _run(*argv: str, world: str = "seeing") -> int:
    return main(["run", TREE, "--world", world, *argv])


@pytest.mark.parametrize(("sentence", "goal"), [
    ("pick up the red cup", "inagent(spare_cup)"), ("pick up the blue cup", "inagent(cup)"),
])
def test_descriptions_are_read_with_what_the_world_sees(sentence, goal, tmp_path, capsys):
    log = tmp_path / "run.jsonl"
    assert _run("--say", sentence, "--log", str(log)) == 0
    assert EVENTS[:2] == ["made", "looked"] and EVENTS[-1] == "closed"
    events = [json.loads(line) for line in log.read_text().splitlines()]
    assert events[0]["options"]["goals"] == [goal]
    assert f"grasp({goal[len('inagent('):-1]})" in next(e for e in events if e["event"] == "PlanMade")["actions"]


def test_without_percepts_the_symbolic_world_knows_no_red_cup(capsys):
    # the symbolic world reads the instance's facts, which say no colours: as before
    assert main(["run", TREE, "--say", "pick up the red cup"]) == 2
    assert capsys.readouterr().err.startswith("kejia run: error: there is no red cup")
    assert EVENTS == []


@pytest.mark.parametrize(("sentence", "message"), [
    ("pick up the red cpu", 'I do not know the word "cpu"'),
    ("cup the red pick up", "I do not understand"),
])
def test_what_no_percept_changes_is_refused_before_the_world_is_made(sentence, message, capsys):
    assert _run("--say", sentence) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"kejia run: error: {message}") and "Traceback" not in err
    assert EVENTS == []


@pytest.mark.parametrize(("sentence", "message"), [
    ("pick up the green cup", "there is no green cup"),
    ("pick up the cup", '"the cup" is ambiguous'),
])
def test_what_the_percepts_refuse_closes_the_world(sentence, message, tmp_path, capsys):
    log = tmp_path / "run.jsonl"
    assert _run("--say", sentence, "--log", str(log)) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"kejia run: error: {message}")
    assert EVENTS == ["made", "looked", "closed"] and not log.exists()


def test_on_a_terminal_it_asks_which_one_with_what_it_sees(monkeypatch, tmp_path, capsys):
    asked: list[str] = []
    monkeypatch.setattr(run_cmd, "_interactive", lambda: True)
    monkeypatch.setattr(run_cmd, "_ask", lambda question: asked.append(question) or "the red one")
    log = tmp_path / "run.jsonl"
    assert _run("--say", "pick up the cup", "--log", str(log), "--rate", "1000") == 0
    assert asked == ["Which cup on the table: the blue one or the red one?"]  # what it sees, not "the spare one"
    events = [json.loads(line) for line in log.read_text().splitlines()]
    assert events[0]["options"]["goals"] == ["inagent(spare_cup)"]
    assert [(e["question"], e["answer"]) for e in events if e["event"] == "Dialogue"] == [(asked[0], "the red one")]


def _asking(monkeypatch, answer: str) -> list[str]:
    asked: list[str] = []
    monkeypatch.setattr(run_cmd, "_interactive", lambda: True)
    monkeypatch.setattr(run_cmd, "_ask", lambda question: asked.append(question) or answer)
    return asked


@pytest.mark.parametrize(("answer", "meant"), [
    ("the one on the counter", "cup"), ("on the table", "spare_cup"), ("the counter", "cup"),
    ("the red one", "spare_cup"), ("the first", "cup"),
])
def test_the_question_names_the_places_perceived_and_the_answer_picks_by_them(monkeypatch, tmp_path, capsys,
                                                                             answer, meant):
    # the instance has both cups on the table; the world perceives the blue one on the counter
    asked = _asking(monkeypatch, answer)
    log = tmp_path / "run.jsonl"
    assert _run("--say", "pick up the cup", "--log", str(log), "--rate", "1000", world="seeing-moved") == 0
    assert asked == ["Which cup: the blue one on the counter or the red one on the table?"]
    assert EVENTS[:2] == ["made", "looked"] and EVENTS[-1] == "closed"
    events = [json.loads(line) for line in log.read_text().splitlines()]
    assert events[0]["options"]["goals"] == [f"inagent({meant})"]
    # the first plan is made from the instance's state (the executive's prior); the blue cup
    # perceived elsewhere is a conflict, and the plan that ends the run goes to where it is seen
    plan = [e for e in events if e["event"] == "PlanMade"][-1]["actions"]
    assert f"grasp({meant})" in plan and ("navigate(counter)" in plan) == (meant == "cup")
    assert events[-1]["outcome"] == "success"
    assert [(e["question"], e["answer"]) for e in events if e["event"] == "Dialogue"] == [(asked[0], answer)]


def test_a_description_by_place_is_read_in_the_state_perceived(capsys, tmp_path):
    # not ambiguous where it is perceived: the one cup on the counter (the instance has none there)
    log = tmp_path / "run.jsonl"
    assert _run("--say", "pick up the cup on the counter", "--log", str(log), world="seeing-moved") == 0
    assert json.loads(log.read_text().splitlines()[0])["options"]["goals"] == ["inagent(cup)"]
    EVENTS.clear()
    assert _run("--say", "pick up the cup on the counter", world="seeing") == 2
    assert capsys.readouterr().err.splitlines()[-1].startswith("kejia run: error: there is no cup on the counter")


@pytest.mark.parametrize("answer", ["the one in the oven", "the one on the table and the counter", "no", ""])
def test_an_answer_that_picks_no_perceived_place_is_refused_in_one_line(monkeypatch, tmp_path, capsys, answer):
    asked = _asking(monkeypatch, answer)
    log = tmp_path / "run.jsonl"
    assert _run("--say", "pick up the cup", "--log", str(log), world="seeing-moved") == 2
    err = capsys.readouterr().err
    assert len(asked) == 1 and err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith('kejia run: error: "the cup" is ambiguous')
    assert EVENTS == ["made", "looked", "closed"] and not log.exists()
