"""World states: sets of ground fluents, printed and parsed as ASP text."""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass, field

import clingo

_LONG_NUMBER = re.compile(r"\d{10}")


def normalise(fluent: str) -> str:
    """Return the canonical ASP text of one ground fluent (``"on( cup ,table)"`` -> ``"on(cup,table)"``).

    Raises:
        ValueError: when the text is not a ground term.
    """
    if not fluent.isascii() or not fluent.isprintable() or len(fluent) > 100 or _LONG_NUMBER.search(fluent):
        # what clingo's parser cannot take: its messages about characters outside ASCII are not
        # UTF-8 (they crash its logger), and it overflows its stack on terms nested ~20,000 deep
        from kejia_bt.errors import KejiaError
        from kejia_bt.planning.lexical import scan

        try:
            scan(fluent, "term", includes=False)
        except KejiaError as exc:
            raise ValueError(f"not a ground term: {str(exc).partition(': ')[2]}") from None
    try:
        symbol = clingo.parse_term(fluent)
    except (RuntimeError, UnicodeError) as exc:  # clingo raises RuntimeError on bad terms
        raise ValueError(f"not a ground term: {fluent!r}") from exc
    return str(symbol)


@dataclass(frozen=True)
class WorldState:
    """The fluents that hold at one moment: a belief (predicted) or a percept.

    Attributes:
        fluents: canonical ASP text of each fluent that holds, e.g. ``"door_open(oven)"``.
    """

    fluents: frozenset[str] = field(default_factory=frozenset)

    @classmethod
    def of(cls, fluents: Iterable[str]) -> WorldState:
        """Build a state from fluent texts in any spelling clingo accepts."""
        return cls(frozenset(normalise(f) for f in fluents))

    def holds(self, fluent: str) -> bool:
        return fluent in self.fluents

    def restrict(self, universe: Iterable[str] | frozenset[str]) -> WorldState:
        """The part of this state inside ``universe`` (e.g. the observable fluents)."""
        return WorldState(self.fluents & frozenset(universe))

    def with_changes(self, add: Iterable[str] = (), remove: Iterable[str] = ()) -> WorldState:
        return WorldState((self.fluents - frozenset(remove)) | frozenset(add))

    def diff(self, other: WorldState) -> tuple[frozenset[str], frozenset[str]]:
        """Return ``(only_here, only_there)``: fluents in this state but not ``other``, and back."""
        return self.fluents - other.fluents, other.fluents - self.fluents

    def to_asp(self, time: int | None = 0) -> str:
        """ASP facts ``h(F,time).`` (or bare fluents when ``time`` is None), sorted."""
        if time is None:
            return " ".join(f"{f}." for f in sorted(self.fluents))
        return " ".join(f"h({f},{time})." for f in sorted(self.fluents))

    def __iter__(self):
        return iter(sorted(self.fluents))

    def __len__(self) -> int:
        return len(self.fluents)

    def __str__(self) -> str:
        return "{" + ", ".join(sorted(self.fluents)) + "}"
