"""``kejia parse``: the ASP of a command with the span of each item; one line and exit 2 on failure."""

from __future__ import annotations

import json

from kejia_bt.cli import main

from .conftest import DOMAINS, FIXTURES, ROOT

KITCHEN = str(DOMAINS / "kitchen.lp")
HOUSEHOLD = str(DOMAINS / "household.lp")


def test_parse_prints_goal_and_constraint_with_spans(capsys):
    code = main(["parse", "heat the popcorn, but don't put the cup on the counter", "--domain", KITCHEN])
    out, err = capsys.readouterr()
    assert code == 0 and err == ""
    assert out.splitlines() == [
        'goal(cooked(corn)).  % goal [0,16) "heat the popcorn"',
        ':- occurs(place(cup,counter),t).  % constraint [22,54) "don\'t put the cup on the counter"',
        "% I will heat the popcorn, and I will never put the cup on the counter.",
    ]


def test_parse_prints_facts_as_the_initial_state(capsys):
    instance = str(DOMAINS / "instances" / "coffee.lp")
    code = main(["parse", "The coffee is on the dining table.", "--domain", HOUSEHOLD, "--instance", instance])
    out, _ = capsys.readouterr()
    assert code == 0
    assert out.splitlines()[0] == 'h(on(coffee,dining_table),0).  % fact [0,33) "The coffee is on the dining table"'


def test_parse_json(capsys):
    code = main(["parse", "grasp the coffee from the dining table for me, but don't enter the bedroom",
                 "--domain", HOUSEHOLD, "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0
    assert data["goals"] == ["delivered(coffee)"]
    assert data["constraints"] == [":- h(robot_in(bedroom),t)."]
    assert data["facts"] == []
    goal, constraint = data["items"]
    assert goal["span"] == {"start": 0, "end": 45, "text": "grasp the coffee from the dining table for me"}
    assert constraint["label"] == "don't enter the bedroom" and constraint["kind"] == "constraint"
    assert data["paraphrase"] == "I will pick up the coffee and bring it to you, and I will never go into the bedroom."


def test_parse_with_another_lexicon(capsys):
    code = main(["parse", "turn on the lamp in the attic", "--domain", str(ROOT / "tests" / "fixtures" / "lights.lp"),
                 "--lexicon", str(FIXTURES / "lights.lexicon.toml")])
    assert code == 0 and capsys.readouterr().out.startswith("goal(on(c)).")


def test_parse_failures_are_one_line_and_exit_2(capsys):
    for sentence, start in [
        ("put the cupp in the oven", 'kejia parse: error: I do not know the word "cupp"'),
        ("put the cup", 'kejia parse: error: "put the cup" is incomplete'),
        ("heat the cup", 'kejia parse: error: "heat" does not apply to the cup'),
    ]:
        code = main(["parse", sentence, "--domain", KITCHEN])
        out, err = capsys.readouterr()
        assert code == 2 and out == ""
        assert err.startswith(start) and err.count("\n") == 1
    code = main(["parse", "put the cup in the oven", "--domain", KITCHEN, "--instance", str(FIXTURES / "two_cups.lp")])
    err = capsys.readouterr().err
    assert code == 2 and err == ('kejia parse: error: "the cup" is ambiguous: it could be the red cup or the blue cup; '
                                 "say which one\n")


def test_parse_missing_domain(capsys):
    assert main(["parse", "heat the popcorn", "--domain", "nowhere.lp"]) == 2
    assert capsys.readouterr().err == "kejia parse: error: nowhere.lp: no such domain\n"


# --- facts: what a fact excludes is removed, by the domain's own state constraints ---------------

TREES = ROOT / "trees"


def test_run_say_a_fact_replaces_what_it_excludes(capsys):
    # the cup is on the table in the instance; told it is on the counter, the robot plans from there
    code = main(["run", str(TREES / "popcorn.xml"), "--say", "the cup is on the counter", "--yes"])
    out, err = capsys.readouterr()
    assert code == 0, out + err
    plan = next(line for line in out.splitlines() if "plan (initial" in line)
    assert "occurs(navigate(counter),1) occurs(open(oven),2) occurs(grasp(cup),3)" in plan
    assert "inconsistent" not in out and "0 replans" in out and err == ""


def test_run_say_echoes_what_a_fact_changes(capsys):
    code = main(["run", str(TREES / "popcorn.xml"), "--say", "the cup is on the counter"])
    err = capsys.readouterr().err
    assert code == 0
    assert err.splitlines() == ["understood: I note that the cup is on the counter.",
                                "noted: -on(cup,table) +on(cup,counter)"]


def test_run_say_a_fact_in_a_domain_written_from_the_docs(capsys):
    # tests/nlu/fixtures/library.*: a domain and lexicon with no [fluents] table, no Python
    code = main(["run", str(FIXTURES / "library.xml"), "--yes",
                 "--say", "the atlas is on the top shelf, put the novel on the bottom shelf"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "occurs(pick(novel,top),1) occurs(put(novel,bottom),2)" in out and "success" in out


def test_run_say_facts_that_cannot_hold_together_exit_2(capsys):
    code = main(["run", str(TREES / "popcorn.xml"), "--yes", "--say", "the cup is in the oven and the cup is on the table"])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and err.count("\n") == 1
    assert err.startswith('kejia run: error: "the cup is on the table" contradicts "the cup is in the oven"')


def test_parse_says_what_facts_change(capsys):
    code = main(["parse", "the oven is heating", "--domain", KITCHEN])
    out = capsys.readouterr().out
    assert code == 0
    assert out.splitlines()[1] == "% the facts change the prior state: -on(cup,table) +heating(oven) +in(cup,oven)"
    code = main(["parse", "the atlas is on the top shelf", "--domain", str(FIXTURES / "library.lp"), "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["state_change"] == {"removed": ["on(atlas,bottom)"], "added": ["on(atlas,top)"]}
