"""Asking back: one short question when a command is nearly understood, then go on with the answer.

When a description fits several things ("the cup" with a red and a blue cup) the robot asks
"Which cup: the red one on the table or the blue one on the counter?"; when a word is unknown
but close to a known one, "Did you mean "microwave"?". The answer is read leniently (the words
that tell the candidates apart: "the red one", "red", "the one on the table", "the first";
"yes" or a word for a spelling) and the command is understood again with it. No planner does
this: the anchor systems refuse. Without someone to ask (``ask=None``: not a terminal) the
command is refused as before, with the same one line.

``understand(sentence, domain, instance, ask=input_fn)`` returns the command and the turns
(question, answer), which ``kejia run --say`` writes to its log.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

from kejia_bt.nlu import Command, parse_command, printable, shown
from kejia_bt.nlu.errors import AmbiguousReferenceError, NLUError, UnknownWordError

#: The most questions asked about one command.
MAX_QUESTIONS = 4

_ORDINALS = {"first": 0, "1": 0, "1st": 0, "second": 1, "2": 1, "2nd": 1, "third": 2, "3": 2, "3rd": 2,
             "fourth": 3, "4": 3, "4th": 3, "last": -1}
_YES = {"yes", "y", "yeah", "yep", "sure", "right", "correct", "ok", "okay", "please", "exactly", "i", "did"}
_NO = {"no", "n", "nope", "neither", "none", "cancel", "stop", "nothing", "never"}


def understand(sentence: str, domain: str | Path, instance: str | Path | None = None, *,
               ask: Callable[[str], str] | None = None, **kwargs) -> tuple[Command, list[tuple[str, str]]]:
    """The command, asking back (through ``ask(question) -> answer``) what is unclear.

    Raises:
        NLUError: what cannot be understood, or settled by the answers (the original error:
            one line, as without asking).
    """
    choices: dict[str, str] = dict(kwargs.pop("choices", None) or {})
    turns: list[tuple[str, str]] = []
    while True:
        try:
            return parse_command(sentence, domain, instance, choices=choices, **kwargs), turns
        except AmbiguousReferenceError as exc:
            if ask is None or len(turns) >= MAX_QUESTIONS or not exc.options or exc.phrase in choices:
                raise
            question = which_question(exc)
            answer = _ask(ask, question, turns)
            const = read_choice(answer, exc)
            if const is None:
                raise exc from None
            choices[exc.phrase] = const
        except UnknownWordError as exc:
            if ask is None or len(turns) >= MAX_QUESTIONS or not exc.known:
                raise
            options = exc.known[:2]
            question = "Did you mean " + " or ".join(f'"{w}"' for w in options) + "?"
            answer = _ask(ask, question, turns)
            word = read_spelling(answer, options)
            if word is None:
                raise exc from None
            sentence = _replace_word(sentence, exc.phrase, word)


def which_question(exc: AmbiguousReferenceError) -> str:
    """ "Which cup: the red one on the table or the blue one on the counter?"; where they are all
    in one place, that place once: "Which cup on the table: the blue one or the red one?" """
    options = list(exc.options)
    listed = ", ".join(options[:-1]) + " or " + options[-1] if len(options) > 1 else options[0]
    where = f" {exc.where}" if getattr(exc, "where", "") else ""
    return f"Which {exc.noun or 'one'}{where}: {listed}?"


def read_choice(answer: str, exc: AmbiguousReferenceError) -> str | None:
    """The constant an answer picks among the candidates of ``exc`` (None: it picks none, or several)."""
    words = re.findall(r"[^\W_]+", answer.lower())
    if not words or set(words) & _NO:
        return None
    for w in words:
        if w in _ORDINALS and abs(_ORDINALS[w]) <= len(exc.consts):
            return exc.consts[_ORDINALS[w]]
    common = frozenset.intersection(*exc.words) if exc.words else frozenset()
    scores = [len((set(words) & cand) - common) for cand in exc.words]
    best = max(scores, default=0)
    if best == 0 or scores.count(best) > 1:
        return None
    return exc.consts[scores.index(best)]


def read_spelling(answer: str, options: tuple[str, ...]) -> str | None:
    """The word a yes/no (or a word) answer to "Did you mean ...?" gives (None: no)."""
    text = " ".join(re.findall(r"[^\W_']+(?:'[^\W_]+)?", answer.lower()))
    if not text or set(text.split()) & _NO:
        return None
    for option in options:
        if text == option or text.endswith(f" {option}") or f'"{option}"' in answer.lower():
            return option
    if set(text.split()) & _YES:
        return options[0]
    return text if re.fullmatch(r"[^\W_]+(?:'[^\W_]+)?", text) else None  # another word: try it


def _ask(ask: Callable[[str], str], question: str, turns: list[tuple[str, str]]) -> str:
    try:
        answer = ask(question)
    except (EOFError, KeyboardInterrupt):
        answer = ""
    answer = " ".join(printable(str(answer)).split())[:200]  # no control characters reach the log
    turns.append((question, answer))
    return answer


def _replace_word(sentence: str, word: str, by: str) -> str:
    m = re.search(rf"(?<![^\W_]){re.escape(word)}(?![^\W_])", sentence)
    if m is None:
        raise UnknownWordError(f"I do not know the word {shown(word, 40)}", word)
    return sentence[:m.start()] + by + sentence[m.end():]


__all__ = ["MAX_QUESTIONS", "NLUError", "read_choice", "read_spelling", "understand", "which_question"]
