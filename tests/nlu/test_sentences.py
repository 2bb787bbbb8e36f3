"""The command language, sentence by sentence: the exact ASP of each (91 sentences, 3 worlds).

kitchen: domains/kitchen.lp with its lexicon's default instance (instances/popcorn.lp);
two_cups: the same kitchen with a red cup (holding the corn) and a blue cup, whose words come
from their constant names; household: domains/household.lp with instances/coffee.lp.
"""

from __future__ import annotations

import clingo
import pytest

from kejia_bt.nlu import CONSTRAINT, FACT, GOAL, paraphrase, parse_command
from kejia_bt.planning import Constraint

from .conftest import WORLDS


def reached(fluent: str) -> str:
    """The constraint of a goal that a later goal undoes: it must hold at some step."""
    f = fluent
    return f":- query(t), not h({f},S) : S = 0..t-1."


SENTENCES = [
    ('kitchen', 'heat the popcorn', [
        'goal(cooked(corn)).',
    ]),
    ('kitchen', "heat the popcorn, but don't put the cup on the counter", [
        'goal(cooked(corn)).',
        ':- occurs(place(cup,counter),t).',
    ]),
    ('kitchen', 'open the oven and then put the cup in it', [
        'goal(door_open(oven)).',
        'goal(in(cup,oven)).',
    ]),
    ('kitchen', 'could you please put the cup on the table for me', [
        'goal(on(cup,table)).',
    ]),
    ('kitchen', 'please close the oven door', [
        'goal(door_close(oven)).',
    ]),
    ('kitchen', 'put the pen on the counter', [
        'goal(on(pen,counter)).',
    ]),
    ('kitchen', 'grab the box', [
        'goal(inagent(box)).',
    ]),
    ('kitchen', 'pick up the bottle', [
        'goal(inagent(bottle)).',
    ]),
    ('kitchen', 'take the cup out of the oven', [
        'goal(inagent(cup)).',
    ]),
    ('kitchen', 'go to the counter', [
        'goal(robot_at(counter)).',
    ]),
    ('kitchen', 'press the heat button', [
        'goal(heating(oven)).',
    ]),
    ('kitchen', 'start the microwave', [
        'goal(heating(oven)).',
    ]),
    ('kitchen', 'never open the oven', [
        ':- occurs(open(oven),t).',
    ]),
    ('kitchen', "don't put the cup on the counter", [
        ':- occurs(place(cup,counter),t).',
    ]),
    ('kitchen', 'do not go to the counter', [
        ':- h(robot_at(counter),t).',
    ]),
    ('kitchen', 'never put anything on the counter', [
        ':- occurs(place(X,counter),t).',
    ]),
    ('kitchen', 'keep the oven closed', [
        ':- not h(door_close(oven),t).',
    ]),
    ('kitchen', 'the oven door must stay closed', [
        ':- not h(door_close(oven),t).',
    ]),
    ('kitchen', 'the oven must never be open', [
        ':- h(door_open(oven),t).',
    ]),
    ('kitchen', 'the oven door is open', [
        'h(door_open(oven),0).',
    ]),
    ('kitchen', 'the cup is in the oven', [
        'h(in(cup,oven),0).',
    ]),
    ('kitchen', 'the bottle is on the table', [
        'h(on(bottle,table),0).',
    ]),
    ('kitchen', 'you are at the counter', [
        'h(robot_at(counter),0).',
    ]),
    ('kitchen', 'the popcorn is ready', [
        'h(cooked(corn),0).',
    ]),
    ('kitchen', 'I want popcorn', [
        'goal(cooked(corn)).',
    ]),
    ('kitchen', 'make sure the oven is closed', [
        'goal(door_close(oven)).',
    ]),
    ('kitchen', 'the cup should be in the oven', [
        'goal(in(cup,oven)).',
    ]),
    ('kitchen', 'heat the popcorn without opening the oven', [
        'goal(cooked(corn)).',
        ':- occurs(open(oven),t).',
    ]),
    ('kitchen', 'grab the box and the pen and put them on the counter', [
        reached('inagent(box)'),
        reached('inagent(pen)'),
        'goal(on(box,counter)).',
        'goal(on(pen,counter)).',
    ]),
    ('kitchen', 'put the box and the pen on the counter', [
        'goal(on(box,counter)).',
        'goal(on(pen,counter)).',
    ]),
    ('kitchen', 'open the oven, put the cup in it and close it', [
        reached('door_open(oven)'),
        'goal(in(cup,oven)).',
        'goal(door_close(oven)).',
    ]),
    ('kitchen', 'put the cup of corn in the microwave', [
        'goal(in(cup,oven)).',
    ]),
    ('kitchen', 'move the pen from the table to the counter', [
        'goal(on(pen,counter)).',
    ]),
    ('kitchen', 'robot, heat up the corn please', [
        'goal(cooked(corn)).',
    ]),
    ('kitchen', 'first open the oven, then press the button', [
        reached('door_open(oven)'),
        'goal(heating(oven)).',
    ]),
    ('kitchen', "don't touch the bottle", [
        ':- occurs(grasp(bottle),t).',
    ]),
    ('kitchen', 'never take the cup out of the oven', [
        ':- occurs(take_out(cup,oven),t).',
    ]),
    ('kitchen', 'avoid opening the oven', [
        ':- occurs(open(oven),t).',
    ]),
    ('kitchen', "don't start the oven", [
        ':- occurs(press(B),t), button(B,oven).',
    ]),
    ('kitchen', 'stay at the table', [
        ':- not h(robot_at(table),t).',
    ]),
    ('kitchen', 'pick up the cup on the table', [
        'goal(inagent(cup)).',
    ]),
    ('kitchen', 'could you take out the cup', [
        'goal(inagent(cup)).',
    ]),
    ('kitchen', 'heat the popcorn and then take the cup out of the oven', [
        'goal(cooked(corn)).',
        'goal(inagent(cup)).',
    ]),
    ('kitchen', 'the cup is on the counter. put it in the oven', [
        'h(on(cup,counter),0).',
        'goal(in(cup,oven)).',
    ]),
    ('kitchen', 'never let the oven be open', [
        ':- h(door_open(oven),t).',
    ]),
    ('kitchen', "don't leave the oven open", [
        ':- h(door_open(oven),t).',
    ]),
    ('two_cups', 'heat the popcorn', [
        'goal(cooked(corn)).',
    ]),
    ('two_cups', 'put the red cup in the oven', [
        'goal(in(red_cup,oven)).',
    ]),
    ('two_cups', 'put the blue cup on the table', [
        'goal(on(blue_cup,table)).',
    ]),
    ('two_cups', "don't touch the blue cup", [
        ':- occurs(grasp(blue_cup),t).',
    ]),
    ('two_cups', 'put the cup on the counter in the oven', [
        'goal(in(blue_cup,oven)).',
    ]),
    ('two_cups', 'put the cups on the table', [
        'goal(on(red_cup,table)).',
        'goal(on(blue_cup,table)).',
    ]),
    ('two_cups', 'grab the cup of corn', [
        'goal(inagent(red_cup)).',
    ]),
    ('two_cups', 'heat the popcorn but never touch the blue cup', [
        'goal(cooked(corn)).',
        ':- occurs(grasp(blue_cup),t).',
    ]),
    ('household', 'grasp the coffee from the dining table for me', [
        'goal(delivered(coffee)).',
    ]),
    ('household', "don't enter the bedroom", [
        ':- h(robot_in(bedroom),t).',
    ]),
    ('household', 'bring me the coffee', [
        'goal(delivered(coffee)).',
    ]),
    ('household', "bring me the coffee, but don't enter the bedroom", [
        'goal(delivered(coffee)).',
        ':- h(robot_in(bedroom),t).',
    ]),
    ('household', 'the coffee is on the dining table', [
        'h(on(coffee,dining_table),0).',
    ]),
    ('household', 'drinks are on the dining table', [
        'h(on(coffee,dining_table),0).',
        'h(on(milk,dining_table),0).',
    ]),
    ('household', 'go to the kitchen', [
        'goal(robot_in(kitchen)).',
    ]),
    ('household', 'go to the sofa', [
        'goal(robot_at(sofa)).',
    ]),
    ('household', 'go to the fridge', [
        'goal(robot_at(fridge_front)).',
    ]),
    ('household', 'stay out of the bedroom', [
        ':- h(robot_in(bedroom),t).',
    ]),
    ('household', 'never open the fridge', [
        ':- occurs(open(fridge),t).',
    ]),
    ('household', 'keep the fridge closed', [
        ':- not h(shut(fridge),t).',
    ]),
    ('household', 'the fridge must never be open', [
        ':- h(opened(fridge),t).',
    ]),
    ('household', 'the milk is in the fridge', [
        'h(in(milk,fridge),0).',
    ]),
    ('household', 'bring me the milk and the coffee', [
        'goal(delivered(milk)).',
        'goal(delivered(coffee)).',
    ]),
    ('household', 'put the book on the shelf', [
        'goal(on(book,shelf)).',
    ]),
    ('household', 'bring the book to the sofa', [
        'goal(on(book,sofa)).',
    ]),
    ('household', 'take the milk out of the fridge and give it to me', [
        reached('inagent(milk)'),
        'goal(delivered(milk)).',
    ]),
    ('household', 'open the fridge, take out the milk and close the fridge', [
        reached('opened(fridge)'),
        'goal(inagent(milk)).',
        'goal(shut(fridge)).',
    ]),
    ('household', 'I would like a coffee', [
        'goal(delivered(coffee)).',
    ]),
    ('household', "don't leave the living room", [
        ':- not h(robot_in(living),t).',
    ]),
    ('household', 'you are in the kitchen', [
        'h(robot_in(kitchen),0).',
    ]),
    ('household', 'make sure the fridge is closed', [
        'goal(shut(fridge)).',
    ]),
    ('household', 'open the kitchen door to the dining room', [
        'goal(door_open(d5)).',
    ]),
    ('household', 'open the hallway door to the kitchen', [
        'goal(door_open(d4)).',
    ]),
    ('household', 'never go through the bedroom', [
        ':- h(robot_in(bedroom),t).',
    ]),
    ('household', 'please fetch the book for me', [
        'goal(delivered(book)).',
    ]),
    ('household', 'could you get me the milk', [
        'goal(delivered(milk)).',
    ]),
    ('household', 'pick up the book from the bed', [
        'goal(inagent(book)).',
    ]),
    ('household', "don't touch the milk", [
        ':- occurs(grasp(milk),t).',
    ]),
    ('household', 'never take the milk out of the fridge', [
        ':- occurs(take_out(milk,fridge),t).',
    ]),
    ('household', 'the coffee is on the counter. bring it to me', [
        'h(on(coffee,counter),0).',
        'goal(delivered(coffee)).',
    ]),
    ('household', 'go to the kitchen and then open the fridge', [
        'goal(robot_in(kitchen)).',
        'goal(opened(fridge)).',
    ]),
    ('household', "don't put anything on the bed", [
        ':- occurs(place(X,bed),t).',
    ]),
    ('household', 'the dining room door to the kitchen is open', [
        'h(door_open(d5),0).',
    ]),
    ('household', 'leave the fridge closed', [
        ':- not h(shut(fridge),t).',
    ]),
    ('household', 'walk to the bed', [
        'goal(robot_at(bed)).',
    ]),
    ('household', 'hand me the book, please', [
        'goal(delivered(book)).',
    ]),
]


def test_there_are_enough_sentences():
    assert len(SENTENCES) >= 80
    assert {w for w, _, _ in SENTENCES} == {"kitchen", "two_cups", "household"}


@pytest.mark.parametrize(("world", "sentence", "expected"), SENTENCES, ids=[s for _, s, _ in SENTENCES])
def test_sentence_means_exactly(world, sentence, expected):
    command = parse_command(sentence, *WORLDS[world])
    assert [item.asp for item in command.items] == expected


def test_the_three_kinds_of_command():
    domain, instance = WORLDS["household"]
    task = parse_command("bring me the coffee", domain, instance)
    assert task.goals == ["delivered(coffee)"] and not task.constraints and not task.facts
    constraint = parse_command("don't enter the bedroom", domain, instance)
    assert constraint.constraints == [Constraint(":- h(robot_in(bedroom),t).", "don't enter the bedroom")]
    assert not constraint.goals and not constraint.facts
    fact = parse_command("the coffee is on the dining table", domain, instance)
    assert fact.facts == ["on(coffee,dining_table)"] and not fact.goals and not fact.constraints
    assert [i.kind for i in parse_command("heat the popcorn, but don't put the cup on the counter", *WORLDS["kitchen"]).items] == [GOAL, CONSTRAINT]
    assert parse_command("the oven door is open", *WORLDS["kitchen"]).items[0].kind == FACT


def test_each_item_carries_the_span_of_its_clause():
    sentence = "heat the popcorn, but don't put the cup on the counter"
    goal, constraint = parse_command(sentence, *WORLDS["kitchen"]).items
    assert (goal.span.start, goal.span.end, goal.span.text) == (0, 16, "heat the popcorn")
    assert (constraint.span.start, constraint.span.end) == (22, 54)
    assert constraint.span.text == "don't put the cup on the counter" == sentence[22:54]
    assert constraint.constraint.label == "don't put the cup on the counter"


def test_spans_follow_the_words_through_pronouns_and_lists():
    sentence = "Grab the box and the pen, and put them on the counter!"
    items = parse_command(sentence, *WORLDS["kitchen"]).items
    assert {i.span.text for i in items} == {"Grab the box and the pen", "put them on the counter"}
    for item in items:
        assert sentence[item.span.start:item.span.end] == item.span.text


def test_constraint_labels_are_the_words():
    command = parse_command("never open the fridge and keep out of the bedroom", *WORLDS["household"])
    assert [c.label for c in command.constraints] == ["never open the fridge", "keep out of the bedroom"]


def test_output_is_an_asp_program():
    for world, sentence, _ in SENTENCES:
        text = parse_command(sentence, *WORLDS[world]).to_asp()
        statements = []
        clingo.ast.parse_string(f"#program step(t). {text}", statements.append)
        assert len(statements) > 1


def test_paraphrases():
    kitchen, household = WORLDS["kitchen"], WORLDS["household"]
    assert paraphrase("heat the popcorn, but don't put the cup on the counter", kitchen[0]) == (
        "I will heat the popcorn, and I will never put the cup on the counter."
    )
    assert parse_command("open the oven and then put the cup in it", *kitchen).paraphrase == (
        "I will open the oven, and I will put the cup in the oven."
    )
    assert parse_command("grasp the coffee from the dining table for me", *household).paraphrase == (
        "I will pick up the coffee and bring it to you."
    )
    assert parse_command("drinks are on the dining table", *household).paraphrase == (
        "I note that the coffee and the milk are on the dining table."
    )
    assert parse_command("stay out of the bedroom", *household).paraphrase == "I will stay out of the bedroom."
    assert parse_command("keep the fridge closed", *household).paraphrase == "I will keep the fridge closed."
    assert parse_command("put the cups on the table", *WORLDS["two_cups"]).paraphrase == (
        "I will put the red cup and the blue cup on the table."
    )
    command = parse_command("open the fridge, take out the milk and close the fridge", *household)
    assert paraphrase(command) == "I will open the fridge, I will take the milk out, and I will close the fridge."


def test_facts_replace_what_the_domains_state_constraints_exclude():
    from kejia_bt.nlu import MeaningError, load_world
    from kejia_bt.planning import Planner, WorldState

    def changes(world: str, sentence: str):
        command = parse_command(sentence, *WORLDS[world])
        return command.changes(WorldState(load_world(*WORLDS[world]).initial))

    assert changes("household", "the coffee is on the counter") == (["on(coffee,dining_table)"], ["on(coffee,counter)"])
    assert changes("household", "the milk is on the counter") == (["in(milk,fridge)"], ["on(milk,counter)"])
    assert changes("household", "you are at the counter") == (  # the room comes with the place
        ["robot_at(sofa)", "robot_in(living)"], ["robot_at(counter)", "robot_in(kitchen)"])
    assert changes("kitchen", "the oven door is open") == (["door_close(oven)"], ["door_open(oven)"])
    # heating needs the food inside: the cup is then in the oven, so not on the table
    assert changes("kitchen", "the oven is heating") == (["on(cup,table)"], ["heating(oven)", "in(cup,oven)"])
    command = parse_command("the oven is heating", *WORLDS["kitchen"])
    assert command.items[0].excludes == ("on(cup,table)",) and command.items[0].implies == ("in(cup,oven)",)
    # the same through a planner of the domain (the executive's path)
    planner = Planner(*WORLDS["popcorn"])
    told = parse_command("the cup is on the counter", *WORLDS["popcorn"]).apply(planner.initial, planner)
    assert told == planner.initial.with_changes(["on(cup,counter)"], ["on(cup,table)"]) and planner.consistent(told)
    with pytest.raises(MeaningError, match='"the cup is on the table" contradicts "the cup is in the oven"'):
        parse_command("the cup is in the oven and the cup is on the table", *WORLDS["kitchen"])


def test_a_fact_said_first_is_used_to_resolve_what_follows():
    from kejia_bt.nlu import AmbiguousReferenceError

    domain, instance = WORLDS["two_cups"]
    # the red cup stands on the table, the blue one on the counter
    assert parse_command("put the cup on the counter in the oven", domain, instance).goals == ["in(blue_cup,oven)"]
    with pytest.raises(AmbiguousReferenceError, match='"the cup on the counter" is ambiguous'):
        parse_command("the red cup is on the counter, then put the cup on the counter in the oven", domain, instance)
    command = parse_command(
        "the red cup is on the counter and the blue cup is on the table, then put the cup on the counter in the oven",
        domain, instance,
    )
    assert [i.asp for i in command.items] == [
        "h(on(red_cup,counter),0).", "h(on(blue_cup,table),0).", "goal(in(red_cup,oven)).",
    ]


def test_parsing_is_fast():
    import time

    parse_command("heat the popcorn", *WORLDS["kitchen"])  # the grammar is built once per world
    start = time.perf_counter()
    for world, sentence, _ in SENTENCES:
        parse_command(sentence, *WORLDS[world])
    assert time.perf_counter() - start < 5.0


# --- the kinds of sentence of issue 17: each with its lambda term and its ASP ---------------------
# (world, sentence, the logical form of its reading, the ASP)
KINDS = [
    # a benefactive with a quantity, for a verb with no delivery of its own
    ("kitchen", "make me a bit of popcorn", r"do(ben(a_heat(indef(\x.n_popcorn(x)))))", ["goal(cooked(corn))."]),
    ("household", "get me some milk", r"do(ben(a_grasp(indef(\x.n_milk(x)))))", ["goal(delivered(milk))."]),
    # adverbs
    ("kitchen", "quickly close the oven, please", r"do(a_close(the(\x.n_oven(x))))", ["goal(door_close(oven))."]),
    ("kitchen", "get me the box right away", r"do(ben(a_grasp(the(\x.n_box(x)))))", ["goal(inagent(box))."]),
    ("kitchen", "the oven is already open", r"fact(s_open(the(\x.n_oven(x))))", ["h(door_open(oven),0)."]),
    # "first ..., then ..." with a locative adverb: "in there" (the thing named last), "back" (where it was)
    ("kitchen", "first open the oven, then put the cup in there",
     r"seq(do(a_open(the(\x.n_oven(x)))),do(a_put_in(the(\x.n_cup(x)),pro_there)))",
     ["goal(door_open(oven)).", "goal(in(cup,oven))."]),
    ("kitchen", "pick up the box and put it back",
     r"seq(do(a_grasp(the(\x.n_box(x)))),do(a_place(pro_it,pro_back)))",
     [reached("inagent(box)"), "goal(on(box,table))."]),
    ("household", "go to the kitchen and come back",  # back to the sofa: it entails the living room
     r"seq(do(a_go_room(the(\x.n_kitchen(x)))),do(a_go_room(pro_back)))",
     [reached("robot_in(kitchen)"), "goal(robot_at(sofa))."]),
    # colour and size words, bound to the instance's colour/2 and size/2 (what the simulated kitchen shows)
    ("kitchen", "put the green bottle on the table", r"do(a_place(the(\x.(s_green(x) & n_bottle(x))),the(\x.n_table(x))))",
     ["goal(on(bottle,table))."]),
    ("two_cups", "put the big cup in the oven", r"do(a_put_in(the(\x.(s_big(x) & n_cup(x))),the(\x.n_oven(x))))",
     ["goal(in(blue_cup,oven))."]),
    # a food stands for the container it is in ([stands_for.food]), "it" too
    ("kitchen", "heat the popcorn and then take it out of the oven",
     r"seq(do(a_heat(the(\x.n_popcorn(x)))),do(a_take_out(pro_it,the(\x.n_oven(x)))))",
     ["goal(cooked(corn)).", "goal(inagent(cup))."]),
    ("kitchen", "put the popcorn in the microwave", r"do(a_put_in(the(\x.n_popcorn(x)),the(\x.n_microwave(x))))",
     ["goal(in(cup,oven))."]),
    ("household", "take the book to the living room", r"do(a_place(the(\x.n_book(x)),the(\x.n_living_room(x))))",
     ["goal(on(book,sofa))."]),  # [stands_for.room]: its one place
    # constraints with a condition: an action's condition is read in the state it starts from (t-1)
    ("kitchen", "don't open the oven while it is heating", r"forbid_if(a_open(the(\x.n_oven(x))),s_heating(pro_it))",
     [":- occurs(open(oven),t), h(heating(oven),t-1)."]),
    ("kitchen", "while you are holding the box, never open the oven",
     r"forbid_if(a_open(the(\x.n_oven(x))),doing(a_grasp(the(\x.n_box(x)))))",
     [":- occurs(open(oven),t), h(inagent(box),t-1)."]),
    ("kitchen", "don't press the button if the oven is not closed",
     r"forbid_if(a_press(the(\x.n_button(x))),-s_closed(the(\x.n_oven(x))))",
     [":- occurs(press(button),t), not h(door_close(oven),t-1)."]),
    ("household", "don't go into the bedroom while carrying the book",  # a state's condition: at t
     r"forbid_if(a_go_room(the(\x.n_bedroom(x))),doing(a_grasp(the(\x.n_book(x)))))",
     [":- h(robot_in(bedroom),t), h(inagent(book),t)."]),
    ("kitchen", "keep the oven closed while it is heating", r"always_if(s_closed(the(\x.n_oven(x))),s_heating(pro_it))",
     [":- not h(door_close(oven),t), h(heating(oven),t)."]),
    # split particle verbs
    ("kitchen", "turn the oven on", r"do(a_start(the(\x.n_oven(x))))", ["goal(heating(oven))."]),
    ("kitchen", "pick the pen up", r"do(a_grasp(the(\x.n_pen(x))))", ["goal(inagent(pen))."]),
    ("household", "take the book out", r"do(a_take_out_any(the(\x.n_book(x))))", ["goal(inagent(book))."]),
    # more: exceptions, progressive facts, "after you ...", "before you ...", "through", "never move"
    ("kitchen", "don't touch anything except the cup", r"forbid(a_grasp(anything_but(the(\x.n_cup(x)))))",
     [":- occurs(grasp(X),t), X != cup."]),
    ("kitchen", "you are holding the box", r"fact(doing(a_grasp(the(\x.n_box(x)))))", ["h(inagent(box),0)."]),
    ("household", "bring me the coffee after you close the fridge",
     r"after(do(ben(a_bring(the(\x.n_coffee(x))))),do(a_close(the(\x.n_fridge(x)))))",
     ["goal(shut(fridge)).", "goal(delivered(coffee))."]),
    ("household", "close the fridge before you bring me the milk",
     r"seq(do(a_close(the(\x.n_fridge(x)))),do(ben(a_bring(the(\x.n_milk(x))))))",
     ["goal(shut(fridge)).", "goal(delivered(milk))."]),
    ("household", "bring me the coffee through the hallway",
     r"do(via(ben(a_bring(the(\x.n_coffee(x)))),the(\x.n_hallway(x))))",
     [reached("robot_in(hallway)"), "goal(delivered(coffee))."]),
    ("household", "never move the book", r"forbid(a_move_object(the(\x.n_book(x))))",
     [":- occurs(grasp(book),t).", ":- occurs(take_out(book,C),t)."]),
    ("household", "wait by the sofa", r"do(a_wait_at(the(\x.n_sofa(x))))", ["goal(robot_at(sofa))."]),
]


@pytest.mark.parametrize(("world", "sentence", "term", "expected"), KINDS, ids=[k[1] for k in KINDS])
def test_each_kind_has_its_lambda_term_and_its_asp(world, sentence, term, expected):
    from kejia_bt.nlu import language
    from kejia_bt.nlu.grammar import tokenize

    parses, _, _ = language(*WORLDS[world]).parse(tokenize(sentence))
    assert term in [str(p.sem) for p in parses]
    assert [i.asp for i in parse_command(sentence, *WORLDS[world]).items] == expected


def test_a_conditional_constraint_changes_the_plan():
    from kejia_bt.planning import Planner

    planner = Planner(*WORLDS["household"])
    free = planner.plan(planner.initial, ["delivered(coffee)"], [])
    command = parse_command("bring me the coffee but never go into the bedroom while carrying the coffee",
                            *WORLDS["household"])
    plan = planner.plan(planner.initial, command.goals, command.constraints)
    assert "move(bedroom)" in free.actions and plan.actions != free.actions
    states = [plan.initial, *(s.after for s in plan.steps)]
    assert not any({"robot_in(bedroom)", "inagent(coffee)"} <= s.fluents for s in states)


def test_descriptions_read_what_is_perceived():
    from kejia_bt.planning import WorldState

    # the two cups swapped places: "the cup on the counter" is the one perception puts there
    domain, instance = WORLDS["two_cups"]
    seen = WorldState.of(["robot_at(table)", "on(red_cup,counter)", "outagent(red_cup)", "on(blue_cup,table)",
                          "outagent(blue_cup)", "on(bottle,counter)", "outagent(bottle)", "door_close(oven)"])
    assert parse_command("put the cup on the counter in the oven", domain, instance, state=seen).goals == ["in(red_cup,oven)"]
