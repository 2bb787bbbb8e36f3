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

Second batch (issue 17): 50 more commands (25 per domain), appended to the file and committed
("nlu: a second batch of held-out commands") before the grammar and lexicons were changed for
issue 17. Their author had read the grammar, so they are less blind than the first batch; they
include the kinds of sentence issue 17 names and others it does not. Judged by hand, before:

    understood correctly          15 / 50  (30%)   kitchen 6 / 25, household 9 / 25
    refused, naming the word      35 / 50
    understood wrongly             0 / 50

After the grammar and lexicon changes of issue 17 (conditions, "after you ...", locative adverbs,
particles, adverbs, measures, attributes, [stands_for], "anything except"; judged by hand again,
the refusals below with the words they name):

    first batch                   48 / 50 understood correctly (was 42), 2 refused, 0 wrong
        "Open the door to the kitchen."  ambiguous: two doors lead there (on a terminal the robot asks)
        "Bring the coffee to me in the living room."  stops at "living room" (a place for "me")
    second batch                  45 / 50 understood correctly (was 15), 5 refused, 0 wrong
        "Is the popcorn ready?"          a question, not a command: stops at "Is"
        "Leave the bottle where it is."  stops at "where it is"
        "Get me a drink."                ambiguous: the coffee or the milk (on a terminal: asked)
        "Don't enter the kitchen when the door is closed."  ambiguous: "the door" (five doors)
        "I'm thirsty, bring me the milk."  the word "I'm"

The first batch is no longer held out (issue 17 changed the grammar with its refusals in view);
the second batch was written before those changes, but with the grammar read.

Run ``.venv/bin/python tests/nlu/test_unseen.py`` to print the table.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from kejia_bt.nlu import (
    AmbiguousReferenceError,
    NLUError,
    NotUnderstoodError,
    UnknownWordError,
    parse_command,
)

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
DOMAINS = {"kitchen": ROOT / "domains" / "kitchen.lp", "household": ROOT / "domains" / "household.lp"}


def reached(f: str) -> str:
    return f":- query(t), not h({f},S) : S = 0..t-1."


OK, REFUSED = "understood", "refused"

JUDGED = {
    'Heat the popcorn.': (OK, ['goal(cooked(corn)).']),
    'Please make some popcorn for me.': (OK, ['goal(cooked(corn)).']),
    'Could you put the cup in the microwave?': (OK, ['goal(in(cup,oven)).']),
    'Open the microwave door and put the cup of corn inside.': (OK, ['goal(door_open(oven)).', 'goal(in(cup,oven)).']),
    "Don't touch the bottle.": (OK, [':- occurs(grasp(bottle),t).']),
    'Never put anything on the counter.': (OK, [':- occurs(place(X,counter),t).']),
    'The oven door is open.': (OK, ['h(door_open(oven),0).']),
    'The bottle is on the table.': (OK, ['h(on(bottle,table),0).']),
    'Pick up the pen and put it on the counter.': (OK, [reached('inagent(pen)'), 'goal(on(pen,counter)).']),
    'Take the cup to the counter.': (OK, ['goal(on(cup,counter)).']),
    'Put the box on the counter, then heat the corn.': (OK, ['goal(on(box,counter)).', 'goal(cooked(corn)).']),
    'Close the oven.': (OK, ['goal(door_close(oven)).']),
    'Press the button on the microwave.': (OK, ['goal(heating(oven)).']),
    'Can you warm up the corn in the microwave?': (OK, ['goal(cooked(corn)).']),
    'Put the cup in the oven and close the door.': (OK, ['goal(in(cup,oven)).', 'goal(door_close(oven)).']),
    'Do not open the oven.': (OK, [':- occurs(open(oven),t).']),
    'Keep the oven door closed.': (OK, [':- not h(door_close(oven),t).']),
    'Go to the counter.': (OK, ['goal(robot_at(counter)).']),
    'Grab the box and the pen.': (OK, ['goal(inagent(box)).', 'goal(inagent(pen)).']),
    'The popcorn should be cooked.': (OK, ['goal(cooked(corn)).']),
    "Cook the corn but don't move the bottle.": (OK, ['goal(cooked(corn)).', ':- occurs(grasp(bottle),t).']),
    'I want popcorn.': (OK, ['goal(cooked(corn)).']),
    'Move the pen from the table to the counter.': (OK, ['goal(on(pen,counter)).']),
    'Heat the popcorn without opening the oven.': (OK, ['goal(cooked(corn)).', ':- occurs(open(oven),t).']),
    'Put the cup into the oven, close it and press the button.': (OK, ['goal(in(cup,oven)).', 'goal(door_close(oven)).', 'goal(heating(oven)).']),
    'Grasp the coffee from the dining table for me.': (OK, ['goal(delivered(coffee)).']),
    "Don't enter the bedroom.": (OK, [':- h(robot_in(bedroom),t).']),
    'Bring me the coffee.': (OK, ['goal(delivered(coffee)).']),
    'Could you get me the milk from the fridge?': (OK, ['goal(delivered(milk)).']),
    'The coffee is on the dining table.': (OK, ['h(on(coffee,dining_table),0).']),
    'Stay out of the bedroom.': (OK, [':- h(robot_in(bedroom),t).']),
    'Go to the kitchen.': (OK, ['goal(robot_in(kitchen)).']),
    'Put the book on the shelf.': (OK, ['goal(on(book,shelf)).']),
    'Bring the book to the sofa.': (OK, ['goal(on(book,sofa)).']),
    'Please never open the fridge.': (OK, [':- occurs(open(fridge),t).']),
    'The milk is in the fridge.': (OK, ['h(in(milk,fridge),0).']),
    'Open the door to the kitchen.': (REFUSED, AmbiguousReferenceError, 'the door to the kitchen'),
    'Fetch the coffee, but avoid the bedroom.': (OK, ['goal(delivered(coffee)).', ':- h(robot_in(bedroom),t).']),
    'Take the book off the bed and put it on the shelf.': (OK, [reached('inagent(book)'), 'goal(on(book,shelf)).']),
    'The fridge is closed.': (OK, ['h(shut(fridge),0).']),
    'I would like a coffee.': (OK, ['goal(delivered(coffee)).']),
    "Don't go through the bedroom when you bring me the coffee.": (OK, [':- h(robot_in(bedroom),t).', 'goal(delivered(coffee)).']),
    'Close the fridge after you take out the milk.': (OK, ['goal(inagent(milk)).', 'goal(shut(fridge)).']),
    'Drinks are on the dining table.': (OK, ['h(on(coffee,dining_table),0).', 'h(on(milk,dining_table),0).']),
    'Bring me the milk and the coffee.': (OK, ['goal(delivered(milk)).', 'goal(delivered(coffee)).']),
    'Go to the bedroom and pick up the book.': (OK, ['goal(robot_in(bedroom)).', 'goal(inagent(book)).']),
    'Could you please take the milk out of the fridge and give it to me?': (OK, [reached('inagent(milk)'), 'goal(delivered(milk)).']),
    'Wait in the hallway.': (OK, ['goal(robot_in(hallway)).']),
    'Leave the fridge door closed.': (OK, [':- not h(shut(fridge),t).']),
    'Bring the coffee to me in the living room.': (REFUSED, NotUnderstoodError, 'living room.'),
}


#: The second batch (issue 17): the judgments after the grammar changes (before: see the docstring).
JUDGED_2 = {
    'Make me some popcorn, please.': (OK, ['goal(cooked(corn)).']),
    'Could you make me a bowl of popcorn?': (OK, ['goal(cooked(corn)).']),
    'The cup is already on the counter.': (OK, ['h(on(cup,counter),0).']),
    'Heat the popcorn right away.': (OK, ['goal(cooked(corn)).']),
    'First open the microwave, then put the cup inside.': (OK, ['goal(door_open(oven)).', 'goal(in(cup,oven)).']),
    'Take the cup out of the microwave and put it on the table.': (OK, [reached('inagent(cup)'), 'goal(on(cup,table)).']),
    'Make popcorn and then put it on the table.': (OK, ['goal(cooked(corn)).', 'goal(on(cup,table)).']),
    'Never open the oven while you are holding the cup.': (OK, [':- occurs(open(oven),t), h(inagent(cup),t-1).']),
    'Switch the microwave on.': (OK, ['goal(heating(oven)).']),
    'Put the blue cup in the microwave.': (OK, ['goal(in(cup,oven)).']),
    'Go to the counter and put the cup there.': (OK, ['goal(robot_at(counter)).', 'goal(on(cup,counter)).']),
    'Please warm up the popcorn now.': (OK, ['goal(cooked(corn)).']),
    'Is the popcorn ready?': (REFUSED, NotUnderstoodError, 'Is the popcorn ready?'),
    "Don't leave the oven door open.": (OK, [':- h(door_open(oven),t).']),
    'The microwave is running.': (OK, ['h(heating(oven),0).']),
    'Put the pen and the box on the counter.': (OK, ['goal(on(pen,counter)).', 'goal(on(box,counter)).']),
    'Leave the bottle where it is.': (REFUSED, NotUnderstoodError, 'where it is.'),
    'Open the oven, put the popcorn in and close it.': (OK, [reached('door_open(oven)'), 'goal(in(cup,oven)).', 'goal(door_close(oven)).']),
    'Heat the corn but keep the door shut.': (OK, ['goal(cooked(corn)).', ':- not h(door_close(oven),t).']),
    'You are holding the pen.': (OK, ['h(inagent(pen),0).']),
    'Can you pick the cup up and bring it to the counter?': (OK, [reached('inagent(cup)'), 'goal(on(cup,counter)).']),
    'Make sure the oven door is closed when you are done.': (OK, ['goal(door_close(oven)).']),
    "Don't put anything in the oven except the cup.": (OK, [':- occurs(put_in(X,oven),t), X != cup.']),
    'Quickly heat the popcorn for me.': (OK, ['goal(cooked(corn)).']),
    'Pick up the pen, then put it back.': (OK, [reached('inagent(pen)'), 'goal(on(pen,table)).']),
    'Bring me some coffee.': (OK, ['goal(delivered(coffee)).']),
    'Get me a drink.': (REFUSED, AmbiguousReferenceError, 'a drink'),
    'The fridge is already open.': (OK, ['h(opened(fridge),0).']),
    'Fetch the milk right away.': (OK, ['goal(delivered(milk)).']),
    'Go to the kitchen, open the fridge and take the milk out.': (OK, ['goal(robot_in(kitchen)).', 'goal(opened(fridge)).', 'goal(inagent(milk)).']),
    "Don't enter the kitchen when the door is closed.": (REFUSED, AmbiguousReferenceError, 'the door'),
    'Never open the fridge while you are holding the book.': (OK, [':- occurs(open(fridge),t), h(inagent(book),t-1).']),
    'Put the book back on the shelf.': (OK, ['goal(on(book,shelf)).']),
    'Take the book to the living room.': (OK, ['goal(on(book,sofa)).']),
    'Please bring the milk to me.': (OK, ['goal(delivered(milk)).']),
    'Could you bring me the book from the bedroom?': (OK, ['goal(delivered(book)).']),
    'The book is on the shelf now.': (OK, ['h(on(book,shelf),0).']),
    'First go to the hallway, then come back.': (OK, [reached('robot_in(hallway)'), 'goal(robot_at(sofa)).']),
    'Stay in the living room.': (OK, [':- not h(robot_in(living),t).']),
    'Bring the coffee to the sofa and then go to the bedroom.': (OK, ['goal(on(coffee,sofa)).', 'goal(robot_in(bedroom)).']),
    'Avoid the bedroom.': (OK, [':- h(robot_in(bedroom),t).']),
    "Don't go into the bedroom while carrying the coffee.": (OK, [':- h(robot_in(bedroom),t), h(inagent(coffee),t).']),
    "I'm thirsty, bring me the milk.": (REFUSED, UnknownWordError, "I'm"),
    'Give me the book and the coffee.': (OK, ['goal(delivered(book)).', 'goal(delivered(coffee)).']),
    'Put the milk on the counter, please.': (OK, ['goal(on(milk,counter)).']),
    'Go to the dining room through the kitchen.': (OK, [reached('robot_in(kitchen)'), 'goal(robot_in(dining)).']),
    'Leave the fridge open.': (OK, [':- not h(opened(fridge),t).']),
    'Close the fridge when you are done.': (OK, ['goal(shut(fridge)).']),
    'Could you grab the book for me?': (OK, ['goal(delivered(book)).']),
    'You are in the kitchen.': (OK, ['h(robot_in(kitchen),0).']),
}

FIRST_BATCH = 50  # lines of the file before the second batch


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
    assert len(sentences) == len(JUDGED) + len(JUDGED_2)
    assert [s for _, s in sentences[:FIRST_BATCH]] == list(JUDGED)
    assert [s for _, s in sentences[FIRST_BATCH:]] == list(JUDGED_2)


@pytest.mark.parametrize(("domain", "sentence"), unseen(), ids=[s for _, s in unseen()])
def test_held_out_sentence(domain, sentence):
    kind, result = outcome(domain, sentence)
    judged = JUDGED.get(sentence) or JUDGED_2[sentence]
    assert kind == judged[0], result
    if kind == OK:
        assert result == judged[1]
    else:
        assert isinstance(result, judged[1]) and judged[2] in str(result) and "\n" not in str(result)


def test_coverage_figures():
    first, second = {OK: 0, REFUSED: 0}, {OK: 0, REFUSED: 0}
    for n, (domain, sentence) in enumerate(unseen()):
        (first if n < FIRST_BATCH else second)[outcome(domain, sentence)[0]] += 1
    # and 0 wrong: every understood one matches its judgment
    assert first == {OK: 48, REFUSED: 2}
    assert second == {OK: 45, REFUSED: 5}


if __name__ == "__main__":
    for domain, sentence in unseen():
        kind, result = outcome(domain, sentence)
        shown = " ".join(result) if kind == OK else f"{type(result).__name__}: {result}"
        print(f"{kind:10} {domain:9} {sentence}\n{'':21}{shown}")
    sys.exit(0)
