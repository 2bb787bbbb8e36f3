"""The state nearest to a believed one that the domain's own state constraints allow.

A robot's belief is a set of fluents, merged from what it saw now and what it remembers. When a
new observation contradicts the rest (the display shows the oven heating while the cup is
remembered on the table; a user says "the cup is on the counter" while the belief has it on
the table), the domain already says what must give way: its state constraints (the
``#program check(t)`` part, e.g. ``:- h(on(O,P),t), h(in(O,V),t).``). :class:`StateRepair`
finds, by one small optimisation in clingo, the consistent state that keeps every fluent that
must hold (what was seen, what was told), excludes every fluent that must not, and otherwise
differs from the belief in as few fluents as possible. No domain-specific Python.

The program added to the domain (its base and ``check(0)`` parts are grounded once)::

    { h(F,0) } :- fluent(F).
    :- kejia_keep(F), not h(F,0).          :- kejia_drop(F), h(F,0).
    #minimize { 1,F : h(F,0), not kejia_was(F) ; 1,F : kejia_was(F), not h(F,0) }.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import clingo
import clingo.ast as ast

from kejia_bt.planning.program import MessageLog, add_statements
from kejia_bt.planning.state import WorldState

_REPAIR = """
#program base.
{ h(F,0) } :- fluent(F).
#external kejia_keep(F) : fluent(F).
#external kejia_drop(F) : fluent(F).
#external kejia_was(F) : fluent(F).
:- kejia_keep(F), not h(F,0).
:- kejia_drop(F), h(F,0).
#minimize { 1,F : h(F,0), fluent(F), not kejia_was(F) ; 1,F : fluent(F), kejia_was(F), not h(F,0) }.
#show h/2.
"""


class StateRepair:
    """Nearest consistent states for one domain and instance (grounded once, solved per call).

    Args:
        statements: the domain's parsed statements and the instance's static facts (as the
            planner reads them: no ``h(F,0)`` initial state, no goals).
    """

    def __init__(self, statements: Sequence[ast.AST]) -> None:
        self._log = MessageLog()
        self._ctl = clingo.Control(["--opt-mode=opt"], logger=self._log, message_limit=100)
        add_statements(self._ctl, statements)
        self._ctl.add("base", [], _REPAIR)
        self._ctl.ground([("base", []), ("check", [clingo.Number(0)])])
        atoms = self._ctl.symbolic_atoms
        self._fluents = {str(a.symbol.arguments[0]): a.symbol.arguments[0] for a in atoms.by_signature("fluent", 1)}
        self._set: dict[clingo.Symbol, bool] = {}

    def _assign(self, name: str, fluent: str, value: bool) -> None:
        symbol = clingo.Function(name, [self._fluents[fluent]])
        if self._set.get(symbol, False) != value:
            self._ctl.assign_external(symbol, value)
            self._set[symbol] = value

    def nearest(self, believed: WorldState, keep: Iterable[str] = (), drop: Iterable[str] = ()) -> WorldState | None:
        """The consistent state with every fluent of ``keep``, none of ``drop``, and the fewest
        differences from ``believed``; None when no state of the domain has them all (or one
        of them is not a fluent of the domain)."""
        keep, drop = set(keep), set(drop)
        if (keep | drop | believed.fluents) - set(self._fluents):
            return None
        for fluent in self._fluents:
            self._assign("kejia_keep", fluent, fluent in keep)
            self._assign("kejia_drop", fluent, fluent in drop)
            self._assign("kejia_was", fluent, fluent in believed.fluents)
        best: list[clingo.Symbol] | None = None

        def on_model(model: clingo.Model) -> None:
            nonlocal best
            best = list(model.symbols(shown=True))

        result = self._ctl.solve(on_model=on_model)
        if not result.satisfiable or best is None:
            return None
        return WorldState(frozenset(str(s.arguments[0]) for s in best
                                    if s.name == "h" and s.arguments[1] == clingo.Number(0)))
