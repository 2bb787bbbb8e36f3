"""The lexicons: drawn from the domain files, checked against the domains they describe."""

from __future__ import annotations

import pytest

from kejia_bt.nlu import check_lexicon, language, load_world
from kejia_bt.nlu.lexicon import gerund, lexicon_path, plural

from .conftest import DOMAINS, FIXTURES, WORLDS


@pytest.mark.parametrize("world", ["kitchen", "two_cups", "household"])
def test_shipped_lexicons_fit_their_domains(world):
    assert check_lexicon(load_world(*WORLDS[world])) == []


def test_lexicons_sit_beside_their_domains():
    assert lexicon_path(DOMAINS / "kitchen.lp") == DOMAINS / "kitchen.lexicon.toml"
    assert lexicon_path(DOMAINS / "household.lp").is_file()


def test_the_lexicon_names_a_default_instance():
    world = load_world(DOMAINS / "kitchen.lp")
    assert world.instance == DOMAINS / "instances" / "popcorn.lp"
    assert {"cup", "corn", "oven", "button", "table", "counter"} <= set(world.entities)


def test_instance_constants_without_words_get_words_from_their_names():
    world = load_world(*WORLDS["two_cups"])
    red = world.entities["red_cup"]
    assert red.thing.nouns == ["cup"] and red.thing.adjectives == ["red"] and red.name == "the red cup"
    assert red.types == {"object"}


def test_entity_types_come_from_the_domain():
    world = load_world(*WORLDS["household"])
    assert world.entities["fridge"].types == {"container"}
    assert world.entities["fridge_front"].types == {"place"}
    assert world.entities["d5"].types == {"door"}


def test_no_word_is_in_python():
    # the core grammar knows English, not kitchens: no noun of either domain, and of their verbs
    # only the ones English needs anyway ("go and get", "make sure", "leave it open", "take out")
    import re

    from kejia_bt.nlu.grammar import CORE_GRAMMAR

    words = set(re.findall(r"'([^']+)'", CORE_GRAMMAR))
    for domain in ("kitchen", "household"):
        lexicon = load_world(DOMAINS / f"{domain}.lp").lexicon
        nouns = {w for t in lexicon.things.values() for n in t.nouns for w in n.split()}
        verbs = {w for v in lexicon.verbs.values() for p in v.words for w in p.split()}
        assert nouns & words <= {"of"}
        assert verbs & words <= {"go", "make", "leave", "out"}


def test_a_lexicon_gives_a_grammar():
    lang = language(*WORLDS["kitchen"])
    rules = "\n".join(lang.rules)
    assert "N[NUM=sg, SEM=<\\x.n_popcorn(x)>] -> 'popcorn'" in rules
    assert "V[SUB=np_pp, PREP=in, DAT=no, FORM=base, SEM=<\\x y.a_put_in(x,y)>] -> 'put'" in rules
    assert "V[SUB=np, DAT=no, FORM=ing, SEM=<\\x.a_open(x)>] -> 'opening'" in rules
    assert {"popcorn", "microwave", "oven", "put", "heat"} <= lang.vocabulary


def test_inflection():
    assert [plural(w) for w in ["cup", "box", "shelf", "strawberry", "dining table"]] == [
        "cups", "boxes", "shelfs", "strawberries", "dining tables"]
    assert [gerund(w) for w in ["open", "put", "take", "pick up", "heat", "grab", "enter"]] == [
        "opening", "putting", "taking", "picking up", "heating", "grabbing", "entering"]


def test_lights_lexicon_is_a_third_language():
    from .conftest import ROOT

    world = load_world(ROOT / "tests" / "fixtures" / "lights.lp", lexicon=FIXTURES / "lights.lexicon.toml")
    assert check_lexicon(world) == []
    assert set(world.entities) == {"a", "b", "c", "hall", "attic", "robot"}
