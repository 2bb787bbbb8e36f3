"""``kejia run --say`` in a world that perceives what things look like: the world first, then the command.

A world kind with ``attributes`` (the simulated kitchen's: the colours the head camera sees) is
made before the command is understood, and the command's descriptions are read with what it
perceives ("the red cup" is the cup seen red). What no percept can change (an unknown word, a
sentence outside the grammar) is still refused before the world is made; what is refused after
(no such thing, which one?) closes the world. Here a fake kind, the symbolic world of
``two_cups_seen.lp`` (which states no colours) with colours "seen", stands for the simulator;
``test_colour_sim.py`` runs the same path in the simulated kitchen.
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


SEEING = WorldKind("seeing", make=make_seeing, attributes=seen_attributes)


@pytest.fixture(autouse=True)
def seeing_kind(monkeypatch):
    real = run_cmd.world_kind
    monkeypatch.setattr(run_cmd, "world_kind", lambda name: SEEING if name == "seeing" else real(name))
    EVENTS.clear()


def _run(*argv: str) -> int:
    return main(["run", TREE, "--world", "seeing", *argv])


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
