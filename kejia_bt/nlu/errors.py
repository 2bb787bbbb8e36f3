"""What the dialogue layer says when it does not understand: one line, exit code 2 in the CLI.

Each error names the word or phrase it could not use and what it knows instead.
"""

from __future__ import annotations

from kejia_bt.errors import KejiaError


class NLUError(KejiaError):
    """A command the robot did not understand.

    Attributes:
        phrase: the word or phrase at fault (as the user wrote it).
        known: what the robot knows instead (close words, the candidates of a description).
    """

    def __init__(self, message: str, phrase: str = "", known: tuple[str, ...] = ()) -> None:
        super().__init__(message)
        self.phrase = phrase
        self.known = tuple(known)


class UnknownWordError(NLUError):
    """A word outside the vocabulary of the domain's command language."""


class NotUnderstoodError(NLUError):
    """Every word is known, but the sentence is outside the grammar."""


class AmbiguousReferenceError(NLUError):
    """A description ("the cup") fits more than one thing ("the red cup", "the blue cup").

    Attributes:
        consts: the constants it could mean, in the order of ``known``.
        options: each told apart in words ("the red one on the table"), for a question back.
        words: each candidate's words (adjectives, nouns, where it is), to read an answer by.
        noun: the description's noun ("cup").
        where: where they all are ("on the table"; "" when they are not all in one place).
    """

    def __init__(self, message: str, phrase: str = "", known: tuple[str, ...] = (), consts: tuple[str, ...] = (),
                 options: tuple[str, ...] = (), words: tuple[frozenset[str], ...] = (), noun: str = "",
                 where: str = "") -> None:
        super().__init__(message, phrase, known)
        self.consts = tuple(consts)
        self.options = tuple(options)
        self.words = tuple(words)
        self.noun = noun
        self.where = where


class NoReferentError(NLUError):
    """A description fits nothing here ("the milk" in the kitchen), or a pronoun has no antecedent."""


class MeaningError(NLUError):
    """The sentence parses but means nothing the domain can do: a verb applied to the wrong kind
    of thing ("heat the cup"), a task that can only be forbidden, a state that is not a fluent."""


class AmbiguousSentenceError(NLUError):
    """The sentence has two readings that mean different things."""
