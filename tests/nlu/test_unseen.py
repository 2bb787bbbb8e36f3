"""Held-out commands: coverage of sentences written before the grammar was extended to them.

tests/nlu/unseen_sentences.txt holds 50 commands (25 per domain), written down and committed
(commit "nlu: held-out commands, written before the grammar") before any of the grammar or the
lexicons existed, phrased the way a person would talk to the robot. The grammar and lexicons
were then developed on other sentences (tests/nlu/test_sentences.py) and NOT changed for these.
Caveat: the same person wrote both sets, so the held-out set shares its author's phrasing.

Coverage, first and only measurement (each judged by hand; the judgments are frozen below):

    understood correctly          42 / 50  (84%)   kitchen 23 / 25, household 19 / 25
    refused with a clear message   8 / 50  (16%)   each names the word or the point where the
                                                   sentence stops fitting, or the things meant
    understood wrongly             0 / 50

The refusals:
    "Open the microwave door and put the cup of corn inside."  "inside" with no object
    "Cook the corn but don't move the bottle."                 "move" needs a destination here
    "Open the door to the kitchen."                            ambiguous: two doors lead there
    "Fetch the coffee, but avoid the bedroom."                 "avoid" + a room (only "avoid VERBing")
    "Don't go through the bedroom when you bring me the coffee."   "when" clauses (unknown word)
    "Close the fridge after you take out the milk."            "after you ..." clauses
    "Wait in the hallway."                                     no waiting in the household domain
    "Bring the coffee to me in the living room."               a place for "me"

Two understood commands the domain then cannot do: "Grab the box and the pen." (one gripper)
and "Heat the popcorn without opening the oven." (the door is shut): the planner answers with
an explanation naming the goals/constraint, which is the right reply, so they count as correct.

Run ``.venv/bin/python tests/nlu/test_unseen.py`` to print the table.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from kejia_bt.nlu import AmbiguousReferenceError, NLUError, NotUnderstoodError, UnknownWordError, parse_command

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
DOMAINS = {"kitchen": ROOT / "domains" / "kitchen.lp", "household": ROOT / "domains" / "household.lp"}


def reached(f: str) -> str:
    return (f"nlu_reached({f},t) :- h({f},t-1). nlu_reached({f},t) :- nlu_reached({f},t-1). "
            f":- query(t), not nlu_reached({f},t).")


OK, REFUSED = "understood", "refused"

JUDGED = {
    "Heat the popcorn.": (OK, ["goal(cooked(corn))."]),
    "Please make some popcorn for me.": (OK, ["goal(cooked(corn))."]),
    "Could you put the cup in the microwave?": (OK, ["goal(in(cup,oven))."]),
    "Open the microwave door and put the cup of corn inside.": (REFUSED, NotUnderstoodError, "inside"),
    "Don't touch the bottle.": (OK, [":- occurs(grasp(bottle),t)."]),
    "Never put anything on the counter.": (OK, [":- occurs(place(X,counter),t)."]),
    "The oven door is open.": (OK, ["h(door_open(oven),0)."]),
    "The bottle is on the table.": (OK, ["h(on(bottle,table),0)."]),
    "Pick up the pen and put it on the counter.": (OK, [reached("inagent(pen)"), "goal(on(pen,counter))."]),
    "Take the cup to the counter.": (OK, ["goal(on(cup,counter))."]),
    "Put the box on the counter, then heat the corn.": (OK, ["goal(on(box,counter)).", "goal(cooked(corn))."]),
    "Close the oven.": (OK, ["goal(door_close(oven))."]),
    "Press the button on the microwave.": (OK, ["goal(heating(oven))."]),
    "Can you warm up the corn in the microwave?": (OK, ["goal(cooked(corn))."]),
    "Put the cup in the oven and close the door.": (OK, ["goal(in(cup,oven)).", "goal(door_close(oven))."]),
    "Do not open the oven.": (OK, [":- occurs(open(oven),t)."]),
    "Keep the oven door closed.": (OK, [":- not h(door_close(oven),t)."]),
    "Go to the counter.": (OK, ["goal(robot_at(counter))."]),
    "Grab the box and the pen.": (OK, ["goal(inagent(box)).", "goal(inagent(pen))."]),
    "The popcorn should be cooked.": (OK, ["goal(cooked(corn))."]),
    "Cook the corn but don't move the bottle.": (REFUSED, NotUnderstoodError, "bottle"),
    "I want popcorn.": (OK, ["goal(cooked(corn))."]),
    "Move the pen from the table to the counter.": (OK, ["goal(on(pen,counter))."]),
    "Heat the popcorn without opening the oven.": (OK, ["goal(cooked(corn)).", ":- occurs(open(oven),t)."]),
    "Put the cup into the oven, close it and press the button.": (
        OK, ["goal(in(cup,oven)).", "goal(door_close(oven)).", "goal(heating(oven))."]),
    "Grasp the coffee from the dining table for me.": (OK, ["goal(delivered(coffee))."]),
    "Don't enter the bedroom.": (OK, [":- h(robot_in(bedroom),t)."]),
    "Bring me the coffee.": (OK, ["goal(delivered(coffee))."]),
    "Could you get me the milk from the fridge?": (OK, ["goal(delivered(milk))."]),
    "The coffee is on the dining table.": (OK, ["h(on(coffee,dining_table),0)."]),
    "Stay out of the bedroom.": (OK, [":- h(robot_in(bedroom),t)."]),
    "Go to the kitchen.": (OK, ["goal(robot_in(kitchen))."]),
    "Put the book on the shelf.": (OK, ["goal(on(book,shelf))."]),
    "Bring the book to the sofa.": (OK, ["goal(on(book,sofa))."]),
    "Please never open the fridge.": (OK, [":- occurs(open(fridge),t)."]),
    "The milk is in the fridge.": (OK, ["h(in(milk,fridge),0)."]),
    "Open the door to the kitchen.": (REFUSED, AmbiguousReferenceError, "the door to the kitchen"),
    "Fetch the coffee, but avoid the bedroom.": (REFUSED, NotUnderstoodError, "the bedroom"),
    "Take the book off the bed and put it on the shelf.": (OK, [reached("inagent(book)"), "goal(on(book,shelf))."]),
    "The fridge is closed.": (OK, ["h(shut(fridge),0)."]),
    "I would like a coffee.": (OK, ["goal(delivered(coffee))."]),
    "Don't go through the bedroom when you bring me the coffee.": (REFUSED, UnknownWordError, "when"),
    "Close the fridge after you take out the milk.": (REFUSED, NotUnderstoodError, "you take out the milk"),
    "Drinks are on the dining table.": (OK, ["h(on(coffee,dining_table),0).", "h(on(milk,dining_table),0)."]),
    "Bring me the milk and the coffee.": (OK, ["goal(delivered(milk)).", "goal(delivered(coffee))."]),
    "Go to the bedroom and pick up the book.": (OK, ["goal(robot_in(bedroom)).", "goal(inagent(book))."]),
    "Could you please take the milk out of the fridge and give it to me?": (
        OK, [reached("inagent(milk)"), "goal(delivered(milk))."]),
    "Wait in the hallway.": (REFUSED, UnknownWordError, "Wait"),
    "Leave the fridge door closed.": (OK, [":- not h(shut(fridge),t)."]),
    "Bring the coffee to me in the living room.": (REFUSED, NotUnderstoodError, "in the living room"),
}


def unseen() -> list[tuple[str, str]]:
    out = []
    for line in (HERE / "unseen_sentences.txt").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            domain, sentence = (p.strip() for p in line.split("|", 1))
            out.append((domain, sentence))
    return out


def outcome(domain: str, sentence: str):
    try:
        return OK, [i.asp for i in parse_command(sentence, DOMAINS[domain]).items]
    except NLUError as exc:
        return REFUSED, exc


def test_the_held_out_set_is_complete():
    sentences = unseen()
    assert len(sentences) >= 30 and len(sentences) == len(JUDGED)
    assert {s for _, s in sentences} == set(JUDGED)


@pytest.mark.parametrize(("domain", "sentence"), unseen(), ids=[s for _, s in unseen()])
def test_held_out_sentence(domain, sentence):
    kind, result = outcome(domain, sentence)
    judged = JUDGED[sentence]
    assert kind == judged[0], result
    if kind == OK:
        assert result == judged[1]
    else:
        assert isinstance(result, judged[1]) and judged[2] in str(result) and "\n" not in str(result)


def test_coverage_figures():
    counts = {OK: 0, REFUSED: 0}
    for domain, sentence in unseen():
        counts[outcome(domain, sentence)[0]] += 1
    assert counts == {OK: 42, REFUSED: 8}  # and 0 wrong: every understood one matches its judgment


if __name__ == "__main__":
    for domain, sentence in unseen():
        kind, result = outcome(domain, sentence)
        shown = " ".join(result) if kind == OK else f"{type(result).__name__}: {result}"
        print(f"{kind:10} {domain:9} {sentence}\n{'':21}{shown}")
    sys.exit(0)
