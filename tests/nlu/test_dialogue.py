"""Asking back: one short question when a command is nearly understood (issue 17, item 4).

On a terminal ``kejia run --say`` asks which thing a description means when it fits several
("Which cup: the red one on the table or the blue one on the counter?") and whether an unknown
word was meant as a close known one ("Did you mean "microwave"?"), then goes on with the answer;
each question and answer is in the run's log. Off a terminal it refuses, as before. The terminal
here is a pseudo-terminal the test types into.
"""

from __future__ import annotations

import json
import os
import pty
import select
import subprocess
import sys
import time
from pathlib import Path

import pytest

from kejia_bt.nlu import AmbiguousReferenceError, UnknownWordError
from kejia_bt.nlu.dialogue import read_choice, understand, which_question

from .conftest import FIXTURES, WORLDS

KEJIA = str(Path(sys.executable).with_name("kejia"))
TREE = str(FIXTURES / "two_cups.xml")


def ask_with(*answers: str):
    """An ``ask`` that gives ``answers`` in turn and records the questions."""
    asked: list[str] = []
    queue = list(answers)

    def ask(question: str) -> str:
        asked.append(question)
        return queue.pop(0) if queue else ""

    return ask, asked


def test_which_one_is_asked_with_what_tells_them_apart():
    ask, asked = ask_with("the red one")
    command, turns = understand("put the cup in the oven", *WORLDS["two_cups"], ask=ask)
    assert asked == ["Which cup: the red one on the table or the blue one on the counter?"]
    assert command.goals == ["in(red_cup,oven)"] and turns == [(asked[0], "the red one")]


@pytest.mark.parametrize(("answer", "goal"), [
    ("blue", "in(blue_cup,oven)"), ("the one on the counter", "in(blue_cup,oven)"), ("the first", "in(red_cup,oven)"),
    ("2", "in(blue_cup,oven)"), ("the big one", "in(blue_cup,oven)"), ("The red cup, please.", "in(red_cup,oven)"),
])
def test_answers_are_read_by_the_words_that_tell_the_things_apart(answer, goal):
    ask, _ = ask_with(answer)
    assert understand("put the cup in the oven", *WORLDS["two_cups"], ask=ask)[0].goals == [goal]


@pytest.mark.parametrize("answer", ["no", "", "whichever", "the cup"])
def test_an_answer_that_settles_nothing_refuses_as_before(answer):
    ask, asked = ask_with(answer)
    with pytest.raises(AmbiguousReferenceError, match='"the cup" is ambiguous'):
        understand("put the cup in the oven", *WORLDS["two_cups"], ask=ask)
    assert len(asked) == 1  # one question, not a quiz


def test_an_answer_is_logged_printable():
    ask, _ = ask_with("the red\x07 one\x1b\r")
    _, turns = understand("put the cup in the oven", *WORLDS["two_cups"], ask=ask)
    assert turns[0][1].isprintable() and "\x1b" not in turns[0][1]


def test_a_close_word_is_asked_about():
    ask, asked = ask_with("yes", "red")
    command, _ = understand("put the cup in the microwve", *WORLDS["two_cups"], ask=ask)
    assert asked[0] == 'Did you mean "microwave" or "microwaves"?' and command.goals == ["in(red_cup,oven)"]
    ask, _ = ask_with("no")
    with pytest.raises(UnknownWordError, match='"microwve"'):
        understand("put the cup in the microwve", *WORLDS["two_cups"], ask=ask)


def test_without_anyone_to_ask_it_refuses():
    with pytest.raises(AmbiguousReferenceError):
        understand("put the cup in the oven", *WORLDS["two_cups"], ask=None)


SPARE = (WORLDS["kitchen"][0], FIXTURES / "spare_cup.lp")  # a blue cup on the table, a red spare cup on the counter


def test_the_question_names_each_by_its_colour_and_place_not_its_constant():
    ask, asked = ask_with("the red one")
    command, _ = understand("put the cup in the oven", *SPARE, ask=ask)
    assert asked == ["Which cup: the blue one on the table or the red one on the counter?"]
    assert command.goals == ["in(spare_cup,oven)"] and command.paraphrase == "I will put the red cup in the oven."
    exc = pytest.raises(AmbiguousReferenceError, understand, "put the cup in the oven", *SPARE).value
    assert str(exc) == '"the cup" is ambiguous: it could be the blue cup or the red cup; say which one'


@pytest.mark.parametrize(("answer", "const"), [
    ("the red one", "spare_cup"), ("red", "spare_cup"), ("the one on the counter", "spare_cup"),
    ("the one on the table", "cup"), ("blue", "cup"), ("the spare one", "spare_cup"), ("the first", "cup"),
])
def test_answers_by_colour_or_place(answer, const):
    exc = pytest.raises(AmbiguousReferenceError, understand, "put the cup in the oven", *SPARE).value
    assert read_choice(answer, exc) == const


def test_the_colours_perceived_name_the_cups_and_a_shared_place_is_said_once():
    # two_cups_seen.lp states no colours: what is seen names them; both are on the table
    world = (WORLDS["kitchen"][0], FIXTURES / "two_cups_seen.lp")
    seen = ["colour(cup,blue)", "colour(spare_cup,red)"]
    ask, asked = ask_with("red")
    command, _ = understand("pick up the cup", *world, ask=ask, attributes=seen)
    assert asked == ["Which cup on the table: the blue one or the red one?"]
    assert command.goals == ["inagent(spare_cup)"] and command.paraphrase == "I will pick up the red cup."
    ask, asked = ask_with("the one on the table")  # both are: that settles nothing
    with pytest.raises(AmbiguousReferenceError):
        understand("pick up the cup", *world, ask=ask, attributes=seen)
    # what the command is read against says where they are: the spare cup moved to the counter
    moved = ["robot_at(table)", "on(cup,table)", "on(spare_cup,counter)", "door_close(oven)"]
    exc = pytest.raises(AmbiguousReferenceError, understand, "pick up the cup", *world, attributes=seen,
                        state=moved).value
    assert which_question(exc) == "Which cup: the blue one on the table or the red one on the counter?"
    # with no colour known, the words of its constant are all there is
    assert understand("pick up the spare cup", *world)[0].paraphrase == "I will pick up the spare cup."


def test_other_questions():
    exc = pytest.raises(AmbiguousReferenceError, understand, "get me a drink", *WORLDS["household"]).value
    assert which_question(exc) == "Which drink: the coffee on the dining table or the milk in the fridge?"
    assert read_choice("the milk", exc) == "milk" and read_choice("from the fridge", exc) == "milk"
    exc = pytest.raises(AmbiguousReferenceError, understand, "open the door to the kitchen", *WORLDS["household"]).value
    assert which_question(exc) == "Which door: the hallway one or the dining room one?"
    assert read_choice("the one to the hallway", exc) == "d4"


# --- kejia run --say on a terminal -------------------------------------------------------------


def _run_on_a_terminal(argv: list[str], answers: dict[str, str], timeout: float = 120.0) -> tuple[int, str]:
    """Run ``kejia`` on a pseudo-terminal, typing an answer when a question appears."""
    master, slave = pty.openpty()
    proc = subprocess.Popen([KEJIA, *argv], stdin=slave, stdout=slave, stderr=slave, close_fds=True)
    os.close(slave)
    seen, typed = "", set()
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline:
            ready, _, _ = select.select([master], [], [], 0.5)
            if ready:
                try:
                    chunk = os.read(master, 65536).decode("utf-8", "replace")
                except OSError:  # the child closed the terminal
                    break
                if not chunk:
                    break
                seen += chunk
                for question, answer in answers.items():
                    if question in seen and question not in typed:
                        typed.add(question)
                        os.write(master, (answer + "\n").encode())
            elif proc.poll() is not None:
                break
        code = proc.wait(timeout=max(1.0, deadline - time.monotonic()))
    finally:
        os.close(master)
        if proc.poll() is None:
            proc.kill()
    return code, seen


@pytest.mark.slow
def test_kejia_run_asks_back_on_a_terminal_and_logs_the_dialogue(tmp_path):
    log = tmp_path / "run.jsonl"
    question = "Which cup: the red one on the table or the blue one on the counter?"
    code, screen = _run_on_a_terminal(
        ["run", TREE, "--say", "put the cup in the microwve", "--log", str(log), "--rate", "1000"],
        {'Did you mean "microwave" or "microwaves"?': "yes", question: "the red one"})
    assert code == 0, screen[-2000:]
    assert "understood: I will put the red cup in the oven." in screen
    events = [json.loads(line) for line in log.read_text().splitlines()]
    dialogue = [(e["question"], e["answer"]) for e in events if e["event"] == "Dialogue"]
    assert dialogue == [('Did you mean "microwave" or "microwaves"?', "yes"), (question, "the red one")]
    plan = next(e for e in events if e["event"] == "PlanMade")
    assert "put_in(red_cup,oven)" in plan["actions"] and events[-1]["outcome"] == "success"


@pytest.mark.slow
def test_kejia_run_asks_by_colour_and_place_on_a_terminal(tmp_path):
    log = tmp_path / "run.jsonl"
    question = "Which cup: the blue one on the table or the red one on the counter?"
    code, screen = _run_on_a_terminal(
        ["run", str(FIXTURES / "spare_cup.xml"), "--say", "put the cup in the oven", "--log", str(log),
         "--rate", "1000"], {question: "the one on the counter"})
    assert code == 0, screen[-2000:]
    said = [line for line in screen.splitlines() if line.startswith(("kejia: Which", "understood:"))]
    assert len(said) == 2 and "understood: I will put the red cup in the oven." in said[1]
    assert not any("spare" in line for line in said)  # the words it says, not its constants
    events = [json.loads(line) for line in log.read_text().splitlines()]
    assert [(e["question"], e["answer"]) for e in events if e["event"] == "Dialogue"] == [
        (question, "the one on the counter")]
    assert "put_in(spare_cup,oven)" in next(e for e in events if e["event"] == "PlanMade")["actions"]


@pytest.mark.slow
def test_kejia_run_off_a_terminal_refuses_without_asking(tmp_path):
    proc = subprocess.run([KEJIA, "run", TREE, "--say", "put the cup in the oven"], capture_output=True, text=True,
                          stdin=subprocess.DEVNULL, timeout=120)
    assert proc.returncode == 2 and proc.stdout == "" and "Which" not in proc.stderr
    assert proc.stderr == ('kejia run: error: "the cup" is ambiguous: it could be the red cup or the blue cup; '
                           "say which one\n")
