"""When the robot does not understand: one line naming the word or phrase, and what it knows instead."""

from __future__ import annotations

import pytest

from kejia_bt.errors import DomainError, KejiaError
from kejia_bt.nlu import (
    AmbiguousReferenceError,
    AmbiguousSentenceError,
    MeaningError,
    NLUError,
    NoReferentError,
    NotUnderstoodError,
    UnknownWordError,
    load_world,
    parse_command,
)

from .conftest import FIXTURES, ROOT, WORLDS

LIGHTS = (ROOT / "tests" / "fixtures" / "lights.lp", ROOT / "tests" / "fixtures" / "lights_instance.lp")
LIGHTS_LEXICON = FIXTURES / "lights.lexicon.toml"


def fails(world: str, sentence: str, error: type[NLUError]) -> NLUError:
    with pytest.raises(error) as info:
        parse_command(sentence, *WORLDS[world])
    exc = info.value
    assert isinstance(exc, KejiaError) and exc.exit_code == 2
    assert "\n" not in str(exc)
    return exc


# --- out of the vocabulary ---------------------------------------------------------------------


def test_unknown_word_names_it_and_close_matches():
    exc = fails("kitchen", "put the cupp in the oven", UnknownWordError)
    assert str(exc) == 'I do not know the word "cupp" (in "put the cupp in the oven"); close matches: cup, cups, pop'
    assert exc.phrase == "cupp" and "cup" in exc.known


def test_unknown_word_keeps_the_users_spelling():
    exc = fails("household", "Bring me the Cofee", UnknownWordError)
    assert exc.phrase == "Cofee" and "coffee" in exc.known


def test_unknown_word_without_close_matches_lists_the_things():
    exc = fails("kitchen", "heat the qzx", UnknownWordError)
    assert str(exc) == ('I do not know the word "qzx" (in "heat the qzx"); the things I know here: '
                        "bottle, box, button, counter, cup, oven, pen, popcorn, table")


def test_a_word_of_another_domain_is_unknown():
    exc = fails("household", "heat the coffee", UnknownWordError)
    assert exc.phrase == "heat"


# --- ambiguous referents ------------------------------------------------------------------------


def test_the_cup_when_there_are_two_cups():
    exc = fails("two_cups", "put the cup in the oven", AmbiguousReferenceError)
    assert str(exc) == '"the cup" is ambiguous: it could be the red cup or the blue cup; say which one'
    assert exc.known == ("the red cup", "the blue cup")
    assert parse_command("put the red cup in the oven", *WORLDS["two_cups"]).goals == ["in(red_cup,oven)"]


def test_ambiguity_is_judged_after_the_verb_narrows_the_type():
    # "the fridge" is both a container and the place in front of it: "open" and "go to" pick one
    assert parse_command("open the fridge", *WORLDS["household"]).goals == ["opened(fridge)"]
    assert parse_command("go to the fridge", *WORLDS["household"]).goals == ["robot_at(fridge_front)"]
    exc = fails("household", "open the kitchen door", AmbiguousReferenceError)
    assert str(exc) == ('"the kitchen door" is ambiguous: it could be the door between the hallway and the kitchen '
                        "or the door between the kitchen and the dining room; say which one")


def test_an_indefinite_that_fits_several_things_asks_which():
    exc = fails("household", "bring me a drink", AmbiguousReferenceError)
    assert exc.known == ("the coffee", "the milk")


# --- outside the grammar ------------------------------------------------------------------------


def test_incomplete_sentence_says_what_was_expected():
    exc = fails("kitchen", "put the cup", NotUnderstoodError)
    assert str(exc) == ('"put the cup" is incomplete: after "cup" I expected a preposition, \',\', \'and\', \'back\', '
                        "'that is', 'there'")


def test_sentence_outside_the_grammar_names_where_it_stops_fitting():
    exc = fails("kitchen", "the cup put on the table", NotUnderstoodError)
    assert str(exc).startswith('I do not understand "the cup put on the table": I follow "the cup" but not "put on the table"')
    assert exc.phrase == "put on the table"


def test_sentence_that_cannot_start_so():
    exc = fails("kitchen", "is the popcorn hot", NotUnderstoodError)
    assert str(exc) == ('I do not understand "is the popcorn hot": I cannot start a command with "is the popcorn hot"; '
                        "there I expected a thing, a verb, an adjective, 'after', 'anything', 'now'")


def test_two_things_side_by_side():
    exc = fails("kitchen", "the cup the box", NotUnderstoodError)
    assert 'I follow "the cup" but not "the box"' in str(exc)


def test_empty_command():
    exc = fails("kitchen", "  ", NotUnderstoodError)
    assert "empty" in str(exc)


# --- nothing fits, wrong kind of thing, no task --------------------------------------------------


def test_a_known_thing_that_is_not_here():
    exc = fails("two_cups", "grab the pen", NoReferentError)
    assert str(exc) == ("there is no pen here; things here: the red cup, the blue cup, the bottle, the table, "
                        "the counter, the oven, the heat button and the popcorn")


def test_a_description_that_fits_nothing_says_where_the_thing_is():
    exc = fails("kitchen", "grab the bottle on the table", NoReferentError)
    assert str(exc) == "there is no bottle on the table here; I know the bottle (on the counter)"


def test_a_pronoun_with_nothing_before_it():
    exc = fails("kitchen", "put it in the oven", NoReferentError)
    assert str(exc) == 'I do not know what "it" refers to; name the thing first'


def test_a_verb_on_the_wrong_kind_of_thing():
    exc = fails("kitchen", "heat the cup", MeaningError)
    assert str(exc) == ('"heat" does not apply to the cup, which is an object: its argument must be a food '
                        '(the popcorn) (in "heat the cup")')
    exc = fails("kitchen", "cook the bottle", MeaningError)
    assert exc.phrase == "the bottle" and '"cook"' in str(exc)


def test_a_verb_that_can_only_be_forbidden():
    exc = fails("household", "leave the living room", MeaningError)
    assert str(exc) == ('"leave the living room" is not a task I can plan: "leave" can only be forbidden '
                        '("don\'t leave the living room")')


def test_a_static_relation_is_no_fact():
    exc = fails("kitchen", "the button is on the oven", MeaningError)
    assert "not something that changes" in str(exc)


def test_a_sentence_with_two_meanings():
    with pytest.raises(AmbiguousSentenceError) as info:
        parse_command("check the attic lamp", *LIGHTS, lexicon=LIGHTS_LEXICON)
    assert str(info.value) == ('"check the attic lamp" can mean two things: \'I will restore the power for the attic lamp\' '
                               "or 'I will switch on the attic lamp'; please rephrase")


# --- lexicon files --------------------------------------------------------------------------------


def test_a_domain_without_a_lexicon(tmp_path):
    domain = tmp_path / "bare.lp"
    domain.write_text("fluent(x).\n")
    with pytest.raises(DomainError, match=r"bare.lexicon.toml: no such lexicon"):
        parse_command("heat the popcorn", domain)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('[types]\nobject = "object(X)"\n[verbs.heat]\nwords = ["heat"]\nargs = ["fod"]\ngoal = "cooked({0})"\n',
         r"lex.lexicon.toml:\d+: verbs.heat.args: unknown type 'fod'; types: object, robot"),
        ('[types]\nobject = "object(X)"\n[verbs.put]\nwords = ["put"]\nforms = ["{0} inside {1}"]\nargs = ["object", "object"]\ngoal = "in({0},{1})"\n',
         r"verbs.put.forms: unknown preposition class 'inside'"),
        ('[types]\nobject = "object(X)"\n[verbs.heat]\nwords = ["heat"]\nargs = ["object"]\ngoal = "cooked({1})"\n',
         r"verbs.heat.goal: 'cooked\(\{1\}\)' uses \{1\} but there are only 1 argument"),
        ('[types]\nobject = "thing"\n', r"types.object: 'thing' is not an atom with an X"),
        ('[types\n', r"lex.lexicon.toml:1:\d+: .* \(TOML\)"),
        ('[things.cup]\nnouns = []\n', r"things.cup.nouns: must not be empty"),
    ],
)
def test_lexicon_mistakes_are_located(tmp_path, text, message):
    domain = tmp_path / "lex.lp"
    domain.write_text("object(cup). fluent(cooked(cup)).\n")
    (tmp_path / "lex.lexicon.toml").write_text(text)
    with pytest.raises(DomainError, match=message):
        load_world(domain)


# --- hostile input: one short printable line, exit 2, no traceback (issue 18) --------------------


def _cli(capsys, sentence: str) -> str:
    from kejia_bt.cli import main

    code = main(["parse", sentence, "--domain", str(WORLDS["kitchen"][0])])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and err.count("\n") == 1 and "Traceback" not in err, err
    assert err.isprintable() or err[:-1].isprintable()
    return err


def test_a_word_outside_the_alphabet_is_named_whole():
    exc = fails("kitchen", "put the cüp in the oven", UnknownWordError)
    assert exc.phrase == "cüp" and str(exc).startswith('I do not know the word "cüp"') and "cup" in exc.known
    assert fails("kitchen", "heat the 🍿", UnknownWordError).phrase == "🍿"
    assert fails("kitchen", "把杯子放进微波炉", UnknownWordError).phrase == "把杯子放进微波炉"
    # full-width letters are letters; dashes and quotes separate words
    assert parse_command("ｈｅａｔ the popcorn — please", *WORLDS["kitchen"]).goals == ["cooked(corn)"]


def test_control_characters_never_reach_the_terminal(capsys):
    err = _cli(capsys, "heat the\x1b[2J popcorn\nand\rput\x07 it\u202e on the cupp")
    assert "\x1b" not in err and "\r" not in err and "\x07" not in err and "\u202e" not in err
    assert 'I do not know the word "2J"' in err
    # the sentence still means what its words say
    assert parse_command("heat the\npopcorn\r\n", *WORLDS["kitchen"]).goals == ["cooked(corn)"]


@pytest.mark.parametrize("sentence", ["x" * 100_000, "heat " + "popcorn " * 5000, "heat the popcorn and " * 40])
def test_a_huge_command_is_refused_in_one_short_line(capsys, sentence):
    import time

    start = time.perf_counter()
    err = _cli(capsys, sentence)
    assert time.perf_counter() - start < 2.0
    assert len(err) < 200 and "too long" in err and "at most 600" in err


def test_too_many_words_names_where_it_stopped(capsys):
    sentence = " ".join(["heat the popcorn and"] * 16) + " heat it"
    err = _cli(capsys, sentence)
    assert 'too long (66 words; I take at most 60 at once): I stopped at "heat the popcorn and heat it"' in err


def test_a_sentence_with_too_many_readings_is_refused_quickly(capsys):
    import time

    start = time.perf_counter()
    err = _cli(capsys, "put the cup " + " ".join(["on the table next to the box"] * 8))
    assert time.perf_counter() - start < 3.0
    assert "is too tangled for me (it can be read in more than 256 ways); say it in shorter sentences" in err
    assert len(err) < 250


def test_the_chart_parsers_time_limit_is_a_refusal(monkeypatch):
    from kejia_bt.nlu import grammar

    def slow(*args, **kwargs):
        raise TimeoutError("ChartParser exceeded its 5.0s time limit")

    monkeypatch.setattr(grammar.BottomUpLeftCornerChartParser, "chart_parse", slow)
    exc = fails("kitchen", "heat the popcorn", NotUnderstoodError)
    assert str(exc) == '"heat the popcorn" is too tangled for me (reading it took more than 5 s); say it in shorter sentences'
