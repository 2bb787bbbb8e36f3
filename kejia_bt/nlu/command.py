"""An understood command: goals, constraints and facts, each tagged with the words it came from."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from kejia_bt.nlu.errors import MeaningError
from kejia_bt.planning.plan import Constraint
from kejia_bt.planning.state import WorldState

if TYPE_CHECKING:
    from kejia_bt.planning.planner import Planner

GOAL = "goal"
CONSTRAINT = "constraint"
FACT = "fact"


@dataclass(frozen=True)
class Span:
    """Where in the sentence an item came from: character offsets ``[start, end)`` and the text."""

    start: int
    end: int
    text: str

    def __str__(self) -> str:
        return f'[{self.start},{self.end}) "{self.text}"'


@dataclass(frozen=True)
class Item:
    """One output of a command.

    Attributes:
        kind: ``"goal"``, ``"constraint"`` or ``"fact"``.
        asp: its ASP text: ``goal(F).``, a rule over step ``t``, or ``h(F,0).``
        span: the clause it came from.
        fluent: the goal or fact fluent (empty for a constraint).
        constraint: the constraint (for the planner) of a constraint item.
        paraphrase: the clause in the robot's words ("put the cup in the oven").
        subgoal: a goal that a later goal of the same command undoes ("open the fridge, take
            out the milk and close it"): it must hold at some step, not at the end, so it is
            a constraint (kind ``"constraint"``) and ``fluent`` names it.
        excludes, implies: for a fact, what its clause changed in the state it was said in (the
            instance's, updated by earlier facts): the fluents it removed (``on(cup,table)`` for
            "the cup is on the counter") and those it added besides itself, by the domain's
            state constraints.
    """

    kind: str
    asp: str
    span: Span
    fluent: str = ""
    constraint: Constraint | None = None
    paraphrase: str = ""
    subgoal: bool = False
    excludes: tuple[str, ...] = ()
    implies: tuple[str, ...] = ()

    def to_json(self) -> dict:
        out: dict[str, object] = {"kind": self.kind, "asp": self.asp, "span": {"start": self.span.start, "end": self.span.end, "text": self.span.text},
               "paraphrase": self.paraphrase}
        if self.fluent:
            out["fluent"] = self.fluent
        if self.constraint is not None:
            out["rule"] = self.constraint.rule
            out["label"] = self.constraint.label
        if self.subgoal:
            out["subgoal"] = True
        return out


@dataclass
class Command:
    """A sentence understood against a domain (and instance).

    Use it with the planner as ``planner.plan(command.apply(state, planner), goals=command.goals,
    constraints=command.constraints)``.
    """

    sentence: str
    items: list[Item]
    domain: Path
    instance: Path | None = None
    clauses: list[tuple[Span, str]] = field(default_factory=list)  # each clause and its paraphrase

    @property
    def goals(self) -> list[str]:
        return [i.fluent for i in self.items if i.kind == GOAL]

    @property
    def constraints(self) -> list[Constraint]:
        return [i.constraint for i in self.items if i.kind == CONSTRAINT and i.constraint is not None]

    @property
    def facts(self) -> list[str]:
        return [i.fluent for i in self.items if i.kind == FACT]

    @property
    def paraphrase(self) -> str:
        """The command in the robot's words: "I will heat the popcorn, and I will never ..."."""
        return paraphrase_clauses([p for _, p in self.clauses])

    def apply(self, state: WorldState, planner: Planner | None = None) -> WorldState:
        """``state`` with the command's facts: the consistent state nearest to it in which every
        fact holds, by the domain's own state constraints (``planner.nearest_consistent``, or the
        command's world when no planner is given). What a fact excludes is removed, what it needs
        is added ("the oven is heating": the cup is in the oven, so it is not on the table).

        Raises:
            MeaningError: the facts cannot hold in ``state``'s domain (or name no fluent of it).
        """
        facts = self.facts
        if not facts:
            return state
        if planner is not None:
            found = planner.nearest_consistent(state, keep=facts)
            domain = planner.domain_path
        else:
            from kejia_bt.nlu.lexicon import load_world

            nearest = load_world(self.domain, self.instance).nearest(state.fluents, facts)
            found = None if nearest is None else WorldState(nearest)
            domain = self.domain
        if found is None:
            said = "; ".join(dict.fromkeys(i.span.text for i in self.items if i.kind == FACT))
            raise MeaningError(f'"{said}" cannot hold in this state under the state constraints of {domain}', said)
        return found

    def changes(self, state: WorldState, planner: Planner | None = None) -> tuple[list[str], list[str]]:
        """What the facts change in ``state``: the fluents removed and those added (sorted)."""
        after = self.apply(state, planner)
        return sorted(state.fluents - after.fluents), sorted(after.fluents - state.fluents)

    def to_asp(self, spans: bool = True) -> str:
        """The command as an ASP program; each item carries its span as a comment."""
        lines = []
        for item in self.items:
            text = item.asp
            if spans:
                note = " (first; undone later)" if item.subgoal else ""
                text = f"{text}  % {item.kind}{note} {item.span}"
            lines.append(text)
        return "\n".join(lines)

    def to_json(self) -> dict:
        return {
            "sentence": self.sentence,
            "domain": str(self.domain),
            "instance": str(self.instance) if self.instance else None,
            "goals": self.goals,
            "constraints": [c.rule for c in self.constraints],
            "facts": self.facts,
            "items": [i.to_json() for i in self.items],
            "paraphrase": self.paraphrase,
        }


def paraphrase_clauses(phrases: list[str]) -> str:
    parts = [p for i, p in enumerate(phrases) if p and p not in phrases[:i]]
    if not parts:
        return ""
    text = ", and ".join(parts) if len(parts) <= 2 else ", ".join(parts[:-1]) + ", and " + parts[-1]
    return text[0].upper() + text[1:] + "."
