"""The lexicons: drawn from the domain files, checked against the domains they describe."""

from __future__ import annotations

import re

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


# --- kejia check DOMAIN checks the lexicon beside it -------------------------------------------

KITCHEN_LEXICON = (DOMAINS / "kitchen.lexicon.toml").read_text(encoding="utf-8")


def _check(capsys, *argv: str) -> tuple[int, str, str]:
    from kejia_bt.cli import main

    code = main(["check", *argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("domain", ["kitchen", "household"])
def test_kejia_check_checks_the_lexicon_beside_the_domain(capsys, domain):
    code, out, err = _check(capsys, str(DOMAINS / f"{domain}.lp"))  # the instance: the lexicon's
    assert code == 0, err
    assert out.splitlines()[1].startswith(f"OK {DOMAINS / f'{domain}.lexicon.toml'}: ")


def _broken(tmp_path, text: str | bytes) -> tuple[str, str]:
    """The kitchen domain copied beside a lexicon with ``text``."""
    (tmp_path / "instances").mkdir()
    (tmp_path / "kitchen.lp").write_text((DOMAINS / "kitchen.lp").read_text())
    (tmp_path / "instances" / "popcorn.lp").write_text((DOMAINS / "instances" / "popcorn.lp").read_text())
    lexicon = tmp_path / "kitchen.lexicon.toml"
    lexicon.write_bytes(text if isinstance(text, bytes) else text.encode())
    return str(tmp_path / "kitchen.lp"), str(lexicon)


def _line_of(text: str, needle: str) -> int:
    return text[: text.index(needle)].count("\n") + 1


@pytest.mark.parametrize(("change", "needle", "message"), [
    (lambda t: t.replace('goal = "door_open({0})"', 'goal = "door_opened({0})"'), 'goal = "door_opened({0})"',
     "verbs.open: goal door_opened(oven) is not a fluent of"),
    (lambda t: t.replace('action = "open({0})"', 'action = "opens({0})"'), 'action = "opens({0})"',
     "verbs.open: action opens(oven) is not an action of"),
    (lambda t: t.replace('forbid = "h(robot_at({0}),t)"\nsay = "go to {0}"', 'forbid = "h(robot_near({0}),t)"\nsay = "go to {0}"', 1),
     'forbid = "h(robot_near({0}),t)"', "verbs.navigate: forbid names robot_near(table), which is not a fluent of"),
    (lambda t: t.replace('senses = [{ args = ["oven"], fluent = "door_open({0})" }]', 'senses = [{ args = ["oven"], fluent = "opened({0})" }]'),
     'fluent = "opened({0})"', "states.open: opened(oven) is not a fluent of"),
    (lambda t: t.replace('static = ["located({0},{1})"]', 'static = ["location({0},{1})"]'), 'static = ["location',
     "relations.at: location/2 (location({0},{1})) is no static atom of"),
    (lambda t: t.replace('oven = "oven(X)"', 'oven = "microwave(X)"'), 'oven = "microwave(X)"',
     'types.oven: microwave(X) matches nothing in'),
    (lambda t: t.replace("[verbs.open]\nwords", "[verbs.open]\nwrods"), "wrods",
     "verbs.open.wrods: unknown key 'wrods'; close matches: words"),
    (lambda t: t + '\n[fluents]\n"on(O,P)" = { excludes = ["on(O,_)"] }\n', "[fluents]",
     "fluents: [fluents] is not read any more: what a fact replaces follows from the domain's own state constraints"),
    (lambda t: t.replace('args = ["food"]', 'args = ["meal"]', 1), 'args = ["meal"]',
     "verbs.heat.args: unknown type 'meal'"),
])
def test_kejia_check_locates_lexicon_problems(capsys, tmp_path, change, needle, message):
    text = change(KITCHEN_LEXICON)
    domain, lexicon = _broken(tmp_path, text)
    code, out, err = _check(capsys, domain)
    assert code == 2 and out == "", out
    first = err.splitlines()[0]
    assert first.startswith(f"{lexicon}:{_line_of(text, needle)}: ") and message in first, first
    assert "Traceback" not in err and re.fullmatch(r"\d problem\(s\) in .*", err.splitlines()[-1])


def test_a_latin1_lexicon_is_one_located_line(capsys, tmp_path):
    text = KITCHEN_LEXICON.replace('nouns = ["cup", "mug"]', 'nouns = ["cup", "mug", "tasse à café"]')
    domain, lexicon = _broken(tmp_path, text.encode("latin-1"))
    code, out, err = _check(capsys, domain)
    line = _line_of(text, "tasse")
    assert code == 2 and "Traceback" not in err
    assert err.splitlines()[0].startswith(f"{lexicon}:{line}:") and "not UTF-8 (byte 0xe0)" in err
    # and where a command is understood: kejia parse, exit 2, one line
    from kejia_bt.cli import main

    assert main(["parse", "heat the popcorn", "--domain", domain]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{lexicon}:{line}:" in err


def test_bad_toml_is_located(capsys, tmp_path):
    text = KITCHEN_LEXICON.replace('nouns = ["cup", "mug"]', 'nouns = ["cup", "mug"')
    domain, lexicon = _broken(tmp_path, text)
    code, _, err = _check(capsys, domain)
    line = _line_of(text, 'nouns = ["cup", "mug"') + 1  # TOML notices the unclosed list on the next line
    assert code == 2 and err.startswith(f"{lexicon}:{line}:") and "(TOML)" in err


def test_the_lexicon_reference_is_where_the_lexicons_point_and_names_every_key():
    from kejia_bt.nlu.lexicon import _KEYS, _TOP

    reference = DOMAINS.parent / "kejia_bt" / "nlu" / "LEXICON.md"
    text = reference.read_text(encoding="utf-8")
    for domain in ("kitchen", "household"):
        assert "kejia_bt/nlu/LEXICON.md" in (DOMAINS / f"{domain}.lexicon.toml").read_text().splitlines()[1]
    for key in [*_TOP, *(k for keys in _KEYS.values() for k in keys)]:
        assert f"{key}" in text and (f"`{key}" in text or f"[{key}" in text or f"{key} =" in text), key
