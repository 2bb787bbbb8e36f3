"""Dialogue understanding (paper, Section 4.3.2): English commands to goals, constraints and facts.

``parse_command("heat the popcorn, but don't put the cup on the counter", "domains/kitchen.lp")``
returns a :class:`Command` whose ``goals`` (``["cooked(corn)"]``), ``constraints``
(``[Constraint(":- occurs(place(cup,counter),t).", label="don't put the cup on the counter")]``)
and ``facts`` go straight to :meth:`kejia_bt.planning.Planner.plan` (facts through
:meth:`Command.apply` on the state). Every item carries the span of the clause it came from.

The layers: :mod:`~kejia_bt.nlu.lexicon` (the domain's words, from ``DOMAIN.lexicon.toml``),
:mod:`~kejia_bt.nlu.grammar` (an NLTK feature grammar with lambda-calculus SEM features),
:mod:`~kejia_bt.nlu.semantics` (reference resolution and the meanings in ASP) and
:mod:`~kejia_bt.nlu.speech` (offline recognition with pocketsphinx, constrained by a JSGF
grammar made from the same grammar). What is not understood raises an
:class:`~kejia_bt.nlu.errors.NLUError` (a :class:`~kejia_bt.errors.KejiaError`: one line, exit 2).
"""

from __future__ import annotations

import unicodedata
from collections.abc import Iterable
from pathlib import Path

from kejia_bt.errors import KejiaError, close_matches
from kejia_bt.nlu.command import CONSTRAINT, FACT, GOAL, Command, Item, Span
from kejia_bt.nlu.errors import (
    AmbiguousReferenceError,
    AmbiguousSentenceError,
    MeaningError,
    NLUError,
    NoReferentError,
    NotUnderstoodError,
    UnknownWordError,
)
from kejia_bt.nlu.grammar import Language, Token, TooComplex, tokenize
from kejia_bt.nlu.lexicon import World, check_lexicon, load_world
from kejia_bt.nlu.semantics import Reading, best_error
from kejia_bt.planning.state import WorldState

__all__ = [
    "CONSTRAINT", "FACT", "GOAL", "AmbiguousReferenceError", "AmbiguousSentenceError", "Command", "Item",
    "MeaningError", "NLUError", "NoReferentError", "NotUnderstoodError", "Span", "UnknownWordError",
    "check_lexicon", "language", "load_world", "paraphrase", "parse_command", "with_attributes",
]

_LANGUAGES: dict[int, tuple[World, Language]] = {}

#: The longest command understood at once, in characters and in words (a spoken or typed command
#: is a sentence or two; longer text is refused in one short line, not parsed or echoed whole).
MAX_CHARS = 600
MAX_WORDS = 60


def printable(text: str) -> str:
    """``text`` with control and format characters (newlines, escapes, bells, bidi marks) made
    spaces: the offsets stay, and nothing the user typed reaches a terminal raw in a message."""
    return "".join(" " if unicodedata.category(c)[0] == "C" else c for c in text)


def shown(text: str, limit: int = 80) -> str:
    """``text`` quoted for a one-line message: printable, at most ``limit`` characters."""
    text = " ".join(printable(text).split())
    if len(text) > limit:
        text = text[: limit - 1].rstrip() + "…"
    return f'"{text}"'


def language(domain: str | Path, instance: str | Path | None = None, lexicon: str | Path | None = None) -> Language:
    """The command language (grammar and world) of a domain and instance, built once and cached.

    ``lexicon`` defaults to ``DOMAIN.lexicon.toml`` beside the domain."""
    world = load_world(domain, instance, lexicon)
    cached = _LANGUAGES.get(id(world))
    if cached is None or cached[0] is not world:
        cached = _LANGUAGES[id(world)] = (world, Language.of(world))
    return cached[1]


def parse_command(
    sentence: str, domain_path: str | Path, instance_path: str | Path | None = None, *, lexicon: str | Path | None = None,
    state: WorldState | Iterable[str] | None = None, choices: dict[str, str] | None = None,
    attributes: Iterable[str] | None = None,
) -> Command:
    """Understand one command against a domain (and an instance; by default the lexicon's).

    ``lexicon`` defaults to ``DOMAIN.lexicon.toml`` beside the domain. ``state``: the state the
    descriptions are read in ("the cup on the counter", "the cup that is in the oven"): what the
    robot believes or perceives now (default: the instance's initial state). ``choices``: answers
    to earlier questions, a description's words to the constant meant (``{"the cup": "red_cup"}``).
    ``attributes``: what the things look like as perceived now, static atoms such as
    ``colour(cup,red)`` (:meth:`sim.belief.Belief.attributes`); each replaces the instance's facts
    of its name about the same thing ("the red cup" is then the cup seen red).

    Raises:
        UnknownWordError: a word outside the domain's vocabulary (with close matches).
        NotUnderstoodError: the words are known but the sentence is outside the grammar.
        AmbiguousReferenceError, NoReferentError: a description fits several things, or none.
        MeaningError: it parses but means nothing the domain can do ("heat the cup").
        AmbiguousSentenceError: two readings with different meanings.
        kejia_bt.errors.DomainError: a missing or bad domain, instance or lexicon file.
    """
    lang = language(domain_path, instance_path, lexicon)
    world = lang.world
    if attributes is not None:
        world = with_attributes(world, attributes)
    if len(sentence) > MAX_CHARS:
        raise NotUnderstoodError(f"the command is too long ({len(sentence)} characters; I take at most {MAX_CHARS} "
                                 f"at once): {shown(sentence, 40)}; say it in parts", shown(sentence, 40))
    sentence = printable(sentence)
    tokens = tokenize(sentence)
    if not tokens:
        raise NotUnderstoodError("the command is empty; tell me what to do, e.g. " + _example(world))
    if len(tokens) > MAX_WORDS:
        cut = sentence[tokens[MAX_WORDS].start:]
        raise NotUnderstoodError(f"the command is too long ({len(tokens)} words; I take at most {MAX_WORDS} at once): "
                                 f"I stopped at {shown(cut, 40)}; say it in parts", shown(cut, 40))
    _check_vocabulary(sentence, tokens, lang)
    try:
        parses, fits, expected = lang.parse(tokens)
    except TooComplex as exc:
        raise NotUnderstoodError(f"{shown(sentence)} is too tangled for me ({exc}); say it in shorter sentences",
                                 shown(sentence)) from None
    if not parses:
        raise _not_understood(sentence, tokens, fits, expected)
    results: dict[tuple, Reading] = {}
    errors: list[NLUError] = []
    # the literal readings first; a thing standing for another ("the popcorn" for its cup, "the
    # living room" for its sofa: the lexicon's [stands_for]) only when no literal reading fits
    for coerce in (False, True):
        for parse in parses:
            start = set(state.fluents if isinstance(state, WorldState) else state) if state is not None else set()
            reading = Reading(world, sentence, tokens, parse, start, coerce=coerce, choices=dict(choices or {}))
            try:
                items = reading.run()
            except NLUError as exc:
                errors.append(exc)
                continue
            results.setdefault(tuple((i.kind, i.asp) for i in items), reading)
        if results or not world.lexicon.stands_for:
            break
    if not results:
        raise best_error(errors)
    if len(results) > 1:
        results = _strongest(results, world)
    if len(results) > 1:
        readings = [r.clauses for r in results.values()]
        said = sorted(" / ".join(p for _, p in c) for c in readings)
        raise AmbiguousSentenceError(
            f"{shown(sentence)} can mean two things: {said[0]!r} or {said[1]!r}; please rephrase", sentence, tuple(said)
        )
    reading = next(iter(results.values()))
    return Command(sentence, reading.items, world.domain, world.instance, reading.clauses)


def with_attributes(world: World, attributes: Iterable[str]) -> World:
    """The world with perceived static facts (``colour(cup,red)``) in place of the instance's facts
    of the same name about the same thing (``colour(cup,blue)``).

    Raises:
        kejia_bt.errors.KejiaError: an attribute that is not a ground atom ``name(thing, ...)``.
    """
    import dataclasses

    import clingo

    perceived = []
    for text in attributes:
        try:
            atom = clingo.parse_term(str(text))
        except RuntimeError:
            atom = None
        if (atom is None or atom.type != clingo.SymbolType.Function or not atom.arguments
                or str(atom.arguments[0]) not in world.entities):
            raise KejiaError(f"perceived attribute {shown(str(text), 40)}: not an atom name(thing, value) "
                             f"about a thing of {world.instance or world.domain}")
        perceived.append(atom)
    replaced = {(a.name, len(a.arguments), str(a.arguments[0])) for a in perceived}
    kept = [s for s in world.statics if not (s.type == clingo.SymbolType.Function and s.arguments and
                                             (s.name, len(s.arguments), str(s.arguments[0])) in replaced)]
    # the things named by what they are seen to look like ("the red cup", not "the spare cup")
    return dataclasses.replace(world, statics=kept + [a for a in perceived if a not in kept]).named()


def paraphrase(
    command: Command | str, domain_path: str | Path | None = None, instance_path: str | Path | None = None
) -> str:
    """The command in the robot's words, e.g. "I will heat the popcorn, and I will never put the cup
    on the counter." (a sentence is parsed first, against ``domain_path``)."""
    if isinstance(command, str):
        if domain_path is None:
            raise TypeError("paraphrase(sentence, domain_path): a sentence needs its domain")
        command = parse_command(command, domain_path, instance_path)
    return command.paraphrase


def _strongest(results: dict[tuple, Reading], world: World) -> dict[tuple, Reading]:
    """Of readings that differ only in their goals, the one whose goals entail the others' by the
    domain's state constraints ("come back": to the sofa entails to the living room), if any."""
    def split(key: tuple) -> tuple[tuple, frozenset[str]]:
        goals = frozenset(asp[len("goal("):-2] for kind, asp in key if kind == GOAL)
        return tuple(i for i in key if i[0] != GOAL), goals

    keys = list(results)
    for key in keys:
        rest, goals = split(key)
        others = [split(k) for k in keys if k != key]
        if all(r == rest and all(world.entails(goals, g) for g in og) for r, og in others):
            return {key: results[key]}
    return results


def _check_vocabulary(sentence: str, tokens: list[Token], lang: Language) -> None:
    for token in tokens:
        if token.text in lang.vocabulary:
            continue
        matches = close_matches(token.text, [w for w in lang.vocabulary if w.isalpha() and len(w) > 2])
        world = lang.world
        if matches:
            hint = matches
        else:
            things = sorted({e.thing.nouns[0] for e in world.entities.values() if e.const != "robot"})
            hint = f"; the things I know here: {', '.join(things)}"
        raise UnknownWordError(
            f'I do not know the word {shown(sentence[token.start:token.end], 40)} (in {shown(sentence)}){hint}',
            sentence[token.start:token.end],
            tuple(m.strip() for m in matches.removeprefix("; close matches: ").split(",")) if matches else (),
        )


def _not_understood(sentence: str, tokens: list[Token], fits: int, expected: set[str]) -> NotUnderstoodError:
    expect = ", ".join(sorted(expected, key=lambda e: (e.startswith("'"), e))[:6])
    if fits >= len(tokens):
        last = sentence[tokens[-1].start:tokens[-1].end]
        return NotUnderstoodError(
            f'{shown(sentence)} is incomplete: after "{last}" I expected {expect or "more"}', sentence.strip()
        )
    good = sentence[tokens[0].start:tokens[fits - 1].end] if fits else ""
    bad = sentence[tokens[fits].start:].strip()
    where = f"I follow {shown(good, 60)} but not {shown(bad, 60)}" if good else f"I cannot start a command with {shown(bad, 60)}"
    return NotUnderstoodError(
        f"I do not understand {shown(sentence)}: {where}" + (f"; there I expected {expect}" if expect else ""),
        bad, tuple(sorted(expected)),
    )


def _example(world: World) -> str:
    verbs = list(world.lexicon.verbs.values())
    return f'"{verbs[0].words[0]} ..."' if verbs else '"..."'
