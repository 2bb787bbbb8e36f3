"""Which constants of an instance can take part in a shortest plan: ground only those.

A home holds hundreds of things, and a domain's rules ground over every pair of them (``on(O,P)``
for every object and place, a state constraint over every two places of an object): grounding
grows with the square or cube of the instance while a task touches a handful. Before the planner
grounds, :class:`Relevance` splits the instance's constants into the ones that may matter and the
rest; the rest are left out of the grounding, and their fluents are carried through every state
of the plan unchanged ("frozen").

Driven by the domain and the instance alone (no domain-specific Python), under the conventions of
``domains/README.md`` (*How the planner keeps to what matters*):

* **Candidates**: only a constant that the instance names in *unary* static facts alone
  (``object(pen). place(p7).``) may be left out. A constant in any other static fact
  (``located(oven,counter)``, ``place(sofa,living)``, ``door(d1,hall,kitchen)``,
  ``food(corn,cup)``) or in the domain's own text is always grounded: such facts are how a
  domain gives a thing a role, and things with a role (ovens, rooms, doors) are few.
* **Seeds**: the constants of the goals and of the user constraints.
* **Ownership**: a fluent is about its first argument (``on(cup,table)`` is about the cup): when
  the owner may matter, so do the other constants of the fluent (where the cup is). The
  converse does not hold: the other things on the table do not matter because the cup does.
* **Foreign conditions**: a literal ``h(F,_)`` in a rule of the ``step`` or ``check`` part whose
  owner variable occurs in no other ``h``/``occurs`` atom of the rule relates things that are
  not the same thing: "the gripper is empty" (``not h(outagent(B),t-1), object(B)`` in the
  condition of ``grasp(O)``), "the oven holds at most N" (``#count { X : h(in(X,V),t-1) }``),
  "the robot is at one place" (``h(robot_at(P),t), h(robot_at(Q),t), P < Q``). A constant whose
  current state makes such a literal true may block or enable an action of anything, so it
  matters: the held object (``outagent(pen)`` is false), whatever is in an oven, the place the
  robot stands at. Positive literals pull the owners of the state's matching fluents; negative
  ones the constants of the owner's static type (from the rule's static atoms about it) for
  which the fluent does not hold (every such constant, conservatively, when the fluent has
  other variables).

A constant that is left out thus names no goal or constraint, has no role, belongs to nothing
that matters, and its state satisfies every condition that relates things: no action on it is
needed and none of its fluents changes. The planner widens the set (a new grounding over the
union) whenever a later state, goal or constraint makes more constants matter: a person put a
bottle into the oven, handed the robot a pen. ``bench/planning.py`` compares every plan length
with the full grounding's; ``tests/planning/test_relevance.py`` does so over random states of
both shipped domains.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import clingo
import clingo.ast as ast

from kejia_bt.planning.program import add_statements

VOCABULARY = ("action", "fluent", "observable")
"""Base predicates that declare the vocabulary; their rules grow with the product of the
instance's types, so the analysis grounds the base part without them."""


def constants(symbol: clingo.Symbol, out: set[str]) -> set[str]:
    """The names of the constants (functions without arguments, not numbers) inside ``symbol``."""
    if symbol.type == clingo.SymbolType.Function:
        if symbol.arguments:
            for arg in symbol.arguments:
                constants(arg, out)
        elif symbol.name:
            out.add(symbol.name)
    return out


_TEXT_CONSTANTS: dict[str, frozenset[str]] = {}


def constants_of(text: str) -> frozenset[str]:
    """The constants of a fluent's or action's text (``on(cup,table)``: cup and table), cached;
    none for a text that is not a term."""
    found = _TEXT_CONSTANTS.get(text)
    if found is None:
        try:
            found = frozenset(constants(clingo.parse_term(text), set()))
        except RuntimeError:
            found = frozenset()
        if len(_TEXT_CONSTANTS) > 100_000:
            _TEXT_CONSTANTS.clear()
        _TEXT_CONSTANTS[text] = found
    return found


@dataclass(frozen=True)
class _Pattern:
    """A fluent term with variables: ``in(X,V)``. ``args`` hold variable names (str) or symbols."""

    name: str
    args: tuple[object, ...]

    def match(self, symbol: clingo.Symbol) -> dict[str, clingo.Symbol] | None:
        if symbol.type != clingo.SymbolType.Function or symbol.name != self.name or len(symbol.arguments) != len(self.args):
            return None
        binding: dict[str, clingo.Symbol] = {}
        for want, got in zip(self.args, symbol.arguments, strict=True):
            if isinstance(want, str):
                if want != "_" and binding.setdefault(want, got) != got:
                    return None
            elif want is not None and want != got:
                return None
        return binding


@dataclass(frozen=True)
class _Pull:
    """A foreign literal: fluents matching ``pattern`` whose owner (variable ``owner``) matters
    when the literal is true in the state; ``types`` are the static atoms about the owner."""

    pattern: _Pattern
    owner: str
    positive: bool
    types: tuple[tuple[str, int, int], ...]  # static atoms about the owner: (predicate, arity, position)
    extra_vars: bool  # the pattern has variables besides the owner
    where: str
    carriers: tuple[tuple[str, int, int], ...] = ()  # derived atoms about the owner (positive)


def _plain(symbol: clingo.Symbol) -> object:
    """An argument as plain Python: a constant's name, a number, else the term's text."""
    if symbol.type == clingo.SymbolType.Function and not symbol.arguments and symbol.name:
        return symbol.name
    if symbol.type == clingo.SymbolType.Number:
        return symbol.number
    return "#" + str(symbol)


def _term(node: ast.AST) -> object:
    """A pattern argument: a variable's name, a ground symbol, or None (anything else)."""
    if node.ast_type == ast.ASTType.Variable:
        return node.name
    if node.ast_type == ast.ASTType.SymbolicTerm:
        return node.symbol
    if node.ast_type == ast.ASTType.Function and not node.arguments and node.name:
        return clingo.Function(node.name)
    return None


def _variables(node: object, out: set[str]) -> set[str]:
    if isinstance(node, ast.AST):
        if node.ast_type == ast.ASTType.Variable:
            if node.name != "_":
                out.add(node.name)
            return out
        for key in node.child_keys:
            _variables(getattr(node, key), out)
    elif isinstance(node, (ast.ASTSequence, list, tuple)):
        for item in node:
            _variables(item, out)
    return out


@dataclass
class _Atom:
    name: str
    term: ast.AST  # the symbolic atom's term
    positive: bool
    scope: int  # which literal of the rule it came from (a conditional literal's condition shares it)
    universal: bool = False  # the literal of a conditional literal (``L : cond``): one of a conjunction

    @property
    def harmful_when_true(self) -> bool:
        """Whether leaving out a thing for which this literal is true could change the rule:
        a body literal (or a condition, or an aggregate's element) could then hold; the literal of
        a conditional literal is a conjunct, which matters when it is false."""
        return self.positive != self.universal


def _collect(node: object, out: list[_Atom], positive: bool, scope: int, universal: bool = False) -> None:
    """The symbolic atoms below ``node`` with their sign."""
    if isinstance(node, ast.AST):
        if node.ast_type == ast.ASTType.ConditionalLiteral:
            _collect(node.literal, out, positive, scope, True)
            _collect(node.condition, out, positive, scope, False)
            return
        if node.ast_type == ast.ASTType.Literal:
            positive = node.sign == ast.Sign.NoSign
            if node.atom.ast_type == ast.ASTType.SymbolicAtom:
                term = node.atom.symbol
                if term.ast_type == ast.ASTType.Function and term.name:
                    out.append(_Atom(term.name, term, positive, scope, universal))
                return
        for key in node.child_keys:
            _collect(getattr(node, key), out, positive, scope, universal)
    elif isinstance(node, (ast.ASTSequence, list, tuple)):
        for item in node:
            _collect(item, out, positive, scope, universal)


def _rules(statements: Iterable[ast.AST]) -> list[tuple[ast.AST, list[_Atom]]]:
    """The rules of the step and check parts, each with its symbolic atoms."""
    out = []
    part = "base"
    for stm in statements:
        if stm.ast_type == ast.ASTType.Program:
            part = stm.name
            continue
        if part == "base" or stm.ast_type != ast.ASTType.Rule:
            continue
        atoms: list[_Atom] = []
        _collect(stm.head, atoms, True, -1)
        for i, lit in enumerate(stm.body):
            _collect(lit, atoms, True, i)
        out.append((stm, atoms))
    return out


def _owner_of(atom: _Atom) -> tuple[ast.AST, str] | None:
    """``(fluent term, owner variable)`` of an ``h(F,T)`` atom whose fluent's first argument is a variable."""
    if atom.name != "h" or len(atom.term.arguments) != 2:
        return None
    fluent = atom.term.arguments[0]
    if fluent.ast_type != ast.ASTType.Function or not fluent.arguments:
        return None
    owner = fluent.arguments[0]
    if owner.ast_type != ast.ASTType.Variable or owner.name == "_":
        return None
    return fluent, owner.name


def foreign_literals(statements: Iterable[ast.AST]) -> list[_Pull]:
    """The foreign ``h`` literals of the step and check parts (see the module's docstring).

    A variable is joined when it occurs in another atom that is not static: ``h``, ``occurs``, or
    a predicate the step and check parts define (the rule's head included). A derived predicate
    that carries an owner (``holding(O,t) :- h(inagent(O),t).``) and is itself used foreignly
    elsewhere pulls what its defining literal pulls.
    """
    rules = _rules(statements)
    derived = {"h", "occurs"} | {a.name for _, atoms in rules for a in atoms if a.scope < 0}
    pulls: list[_Pull] = []
    carriers: dict[tuple[str, int, int], list[_Pull]] = {}  # derived predicate position -> its literals

    def pull_of(stm: ast.AST, atoms: list[_Atom], atom: _Atom, fluent: ast.AST, owner: str, positive: bool) -> _Pull:
        types, carried = _about(atoms, owner, derived)
        b = stm.location.begin
        return _Pull(_Pattern(fluent.name, tuple(_term(a) for a in fluent.arguments)), owner, positive,
                     types, bool(_variables(fluent, set()) - {owner}), f"{b.filename}:{b.line}", carried)

    for stm, atoms in rules:
        for k, atom in enumerate(atoms):
            found = _owner_of(atom)
            if found is None or atom.scope < 0:
                continue
            fluent, owner = found
            joined = [a for j, a in enumerate(atoms) if j != k and a.name in derived
                      and owner in _variables(a.term, set())]
            pull = pull_of(stm, atoms, atom, fluent, owner, atom.harmful_when_true)
            if not joined:
                pulls.append(pull)
                continue
            for a in joined:  # a derived atom carrying the owner: remember which of its positions
                if a.scope < 0 and a.name not in ("h", "occurs"):
                    for pos, arg in enumerate(a.term.arguments):
                        if owner in _variables(arg, set()):
                            carriers.setdefault((a.name, len(a.term.arguments), pos), []).append(pull)
    for _, atoms in rules:  # foreign uses of the carriers
        for k, atom in enumerate(atoms):
            if atom.scope < 0:
                continue
            for pos, arg in enumerate(atom.term.arguments):
                defining = carriers.get((atom.name, len(atom.term.arguments), pos))
                if not defining or arg.ast_type != ast.ASTType.Variable:
                    continue
                if any(j != k and a.name in derived and arg.name in _variables(a.term, set())
                       for j, a in enumerate(atoms)):
                    continue
                for pull in defining:
                    pulls.append(pull)
                    if not atom.harmful_when_true:
                        pulls.append(_Pull(pull.pattern, pull.owner, not pull.positive, pull.types,
                                           pull.extra_vars, pull.where, pull.carriers))
    return pulls


def _about(atoms: list[_Atom], var: str, derived: set[str]) -> tuple[tuple[tuple[str, int, int], ...], tuple[tuple[str, int, int], ...]]:
    """The positive body atoms with ``var`` as an argument: static ones and derived ones (not h/occurs)."""
    static, carried = [], []
    for a in atoms:
        if not a.positive or a.scope < 0 or a.name in ("h", "occurs"):
            continue
        for pos, arg in enumerate(a.term.arguments):
            if arg.ast_type == ast.ASTType.Variable and arg.name == var:
                (carried if a.name in derived else static).append((a.name, len(a.term.arguments), pos))
    return tuple(static), tuple(carried)


def derived_definitions(statements: Iterable[ast.AST]) -> dict[tuple[str, int, int], list[tuple[tuple, tuple] | None]]:
    """For each position of each predicate the step and check parts define, one entry per
    defining rule: the static and derived atoms that bind the head's variable there (None: it is
    not bound by any: the position may hold anything)."""
    rules = _rules(statements)
    derived = {"h", "occurs"} | {a.name for _, atoms in rules for a in atoms if a.scope < 0}
    out: dict[tuple[str, int, int], list[tuple[tuple, tuple] | None]] = {}
    for _, atoms in rules:
        for head in (a for a in atoms if a.scope < 0 and a.name not in ("h", "occurs")):
            for pos, arg in enumerate(head.term.arguments):
                key = (head.name, len(head.term.arguments), pos)
                if arg.ast_type != ast.ASTType.Variable:
                    out.setdefault(key, []).append(None)
                    continue
                static, carried = _about(atoms, arg.name, derived)
                out.setdefault(key, []).append((static, carried) if static or carried else None)
    return out


def _fact_symbols(statements: Iterable[ast.AST]) -> list[clingo.Symbol] | None:
    """The instance's static statements as ground atoms, or None when one is not a plain fact."""
    out = []
    for stm in statements:
        if stm.ast_type in (ast.ASTType.Program, ast.ASTType.Comment):
            continue
        if stm.ast_type == ast.ASTType.Rule and not stm.body and stm.head.ast_type == ast.ASTType.Literal \
                and stm.head.sign == ast.Sign.NoSign and stm.head.atom.ast_type == ast.ASTType.SymbolicAtom:
            try:
                symbol = clingo.parse_term(str(stm.head.atom.symbol))
            except RuntimeError:
                return None
            if symbol.type != clingo.SymbolType.Function:
                return None
            out.append(symbol)
            continue
        if stm.ast_type == ast.ASTType.Defined:  # #defined p/n.
            continue
        return None
    return out


class Relevance:
    """The relevance analysis of one domain and instance.

    Args:
        domain: the domain's statements.
        static: the instance's static statements (objects, places, types; no initial state or goals).

    Attributes:
        candidates: the constants that may be left out (named only in unary static facts).
        enabled: False when nothing can be left out (no candidate, or an instance statement that
            is not a plain fact: a rule could give any constant a role).
    """

    _shared: dict[str, Relevance] = {}

    @classmethod
    def shared(cls, domain: Sequence[ast.AST], static: Sequence[ast.AST], key: str) -> Relevance:
        """The analysis of a domain and instance, made once per process (``key``: the files'
        digests): a long-running process pays for reading the domain's rules once."""
        found = cls._shared.get(key)
        if found is None:
            if len(cls._shared) > 64:
                cls._shared.clear()
            found = cls._shared[key] = cls(domain, static)
        return found

    def __init__(self, domain: Sequence[ast.AST], static: Sequence[ast.AST]) -> None:
        facts = _fact_symbols(static)
        self.candidates: frozenset[str] = frozenset()
        self.facts: list[clingo.Symbol] = facts or []
        self._pulls = foreign_literals(domain)
        self._definitions = derived_definitions(domain)
        self._domains: dict[tuple[str, int, int], frozenset[str] | None] = {}
        self._static_atoms: dict[tuple[str, int], list[clingo.Symbol]] | None = None
        self._domain = domain
        self._static = static
        self._parsed: dict[str, clingo.Symbol] = {}
        self._consts: dict[str, frozenset[str]] = {}
        self._terms: dict[str, tuple] = {}
        self._static_consts: list[frozenset[str]] | None = None
        self._owner_domains: dict[_Pull, frozenset[str]] = {}
        self._values: dict[tuple[str, int, int], frozenset[str]] = {}
        if facts is None:
            self.enabled = False
            return
        in_domain: set[str] = set()
        used: set[tuple[str, int]] = set()
        for stm in domain:
            _constants_of_ast(stm, in_domain)
            _signatures(stm, used)
        unary: set[str] = set()
        roles: set[str] = set()
        for fact in facts:
            if (fact.name, len(fact.arguments)) not in used:
                continue  # a predicate the domain never reads (a colour for words) gives no role
            found = constants(fact, set()) - {fact.name}
            if len(fact.arguments) == 1 and fact.arguments[0].type == clingo.SymbolType.Function \
                    and not fact.arguments[0].arguments:
                unary |= found
            else:
                roles |= found
        self.candidates = frozenset(unary - roles - in_domain)
        self.enabled = bool(self.candidates)
        # one thing of each type stays, so that no predicate the domain reads becomes empty (clingo
        # would warn that it occurs in no rule head, and --strict make that an error)
        types: dict[str, set[str]] = {}
        for fact in facts:
            if len(fact.arguments) == 1 and (fact.name, 1) in used and fact.arguments[0].type == clingo.SymbolType.Function:
                name = fact.arguments[0].name
                types.setdefault(fact.name, set()).add(name)
        self.representatives: frozenset[str] = frozenset(
            min(members) for members in types.values() if members and members <= self.candidates)

    # --- what the analysis reads ---------------------------------------------------------------

    def _without_vocabulary(self) -> list:
        """The domain's statements less the base part's vocabulary rules (``fluent``, ``action``, ...)."""
        part = "base"
        kept = []
        for stm in self._domain:
            if stm.ast_type == ast.ASTType.Program:
                part = stm.name
            if part == "base" and stm.ast_type == ast.ASTType.Rule and _head_name(stm) in VOCABULARY:
                continue
            kept.append(stm)
        return kept

    def static_atoms(self) -> dict[tuple[str, int], list[clingo.Symbol]]:
        """The base part's atoms without the vocabulary (types, links, derived static facts)."""
        if self._static_atoms is None:
            ctl = clingo.Control(["--warn=none"], logger=lambda code, message: None, message_limit=0)
            add_statements(ctl, [*self._without_vocabulary(), *self._static])
            ctl.ground([("base", [])])
            atoms: dict[tuple[str, int], list[clingo.Symbol]] = {}
            for atom in ctl.symbolic_atoms:
                s = atom.symbol
                if s.type == clingo.SymbolType.Function:
                    atoms.setdefault((s.name, len(s.arguments)), []).append(s)
            self._static_atoms = atoms
        return self._static_atoms

    def consistent(self, state: Iterable[str]) -> bool:
        """Whether ``state`` (fluent texts) breaks no state constraint (``check(0)``) with every
        constant grounded: a cheap test, the state given as facts and the vocabulary left out, so
        that a thing left out of the planner's grounding cannot hide a fault in an instance."""
        ctl = clingo.Control(["--warn=none"], logger=lambda code, message: None, message_limit=0)
        add_statements(ctl, [*self._without_vocabulary(), *self._static])
        ctl.add("kejia_state", [], " ".join(f"h({f},0)." for f in state))
        ctl.ground([("base", []), ("kejia_state", []), ("check", [clingo.Number(0)])])
        return bool(ctl.solve().satisfiable)

    def parse(self, text: str) -> clingo.Symbol:
        symbol = self._parsed.get(text)
        if symbol is None:
            symbol = self._parsed[text] = clingo.parse_term(text)
        return symbol

    def constants_of(self, text: str) -> frozenset[str]:
        """The constants of a fluent's or action's text (cached)."""
        found = self._consts.get(text)
        if found is None:
            found = self._consts[text] = frozenset(constants(self.parse(text), set()))
        return found

    def _term(self, text: str) -> tuple:
        """A fluent as plain Python, cached: ``(name, (arg, ...), owner constants, other constants)``
        with each argument a constant's name, a number, or the text of a compound term."""
        found = self._terms.get(text)
        if found is None:
            symbol = self.parse(text)
            if symbol.type != clingo.SymbolType.Function:
                found = ("", (), frozenset(), frozenset())
            else:
                args = tuple(_plain(a) for a in symbol.arguments)
                owner = frozenset(constants(symbol.arguments[0], set())) if symbol.arguments else frozenset()
                found = (symbol.name, args, owner, self.constants_of(text) - owner)
            self._terms[text] = found
        return found

    # --- the analysis ----------------------------------------------------------------------------

    def relevant(self, state: Iterable[str], seeds: Iterable[str]) -> frozenset[str]:
        """The candidates that may matter from ``state`` (fluent texts) for a task whose goals and
        constraints name the constants ``seeds`` (the other constants always matter)."""
        cand = self.candidates
        by_name: dict[tuple[str, int], list[tuple]] = {}
        representatives = self.representatives
        owned: dict[str, list[frozenset[str]]] = {}
        held: set[str] = set()
        for text in state:
            term = self._term(text)
            held.add(text)
            by_name.setdefault((term[0], len(term[1])), []).append(term)
            if term[3] & cand:  # ownership: the other constants of a fluent about a constant that matters
                for o in term[2]:
                    owned.setdefault(o, []).append(term[3])
        chosen = (set(seeds) & cand) | representatives
        for pull in self._pulls:
            chosen |= self._pulled(pull, by_name, held)
        frontier = list(chosen | (set(owned) - cand))
        seen = set(frontier)
        while frontier:
            c = frontier.pop()
            for rest in owned.get(c, ()):
                for d in rest:
                    if d not in seen:
                        seen.add(d)
                        frontier.append(d)
                        if d in cand:
                            chosen.add(d)
        return frozenset(chosen)

    def _pulled(self, pull: _Pull, by_name: dict, held: set[str]) -> set[str]:
        domain = self._owner_domain(pull)
        if not domain:
            return set()
        pattern = pull.pattern
        want = tuple(a if isinstance(a, str) else (None if a is None else _plain(a)) for a in pattern.args)
        if pull.positive:
            out: set[str] = set()
            for term in by_name.get((pattern.name, len(want)), ()):
                binding: dict[str, object] = {}
                for w, got in zip(want, term[1], strict=True):
                    if w is None:
                        continue
                    if isinstance(w, str) and w[:1].isupper() or w == "_":
                        if w != "_" and binding.setdefault(w, got) != got:
                            break
                    elif w != got:
                        break
                else:
                    value = binding.get(pull.owner)
                    if isinstance(value, str) and value in domain:
                        out.add(value)
            return out
        if pull.extra_vars:
            return set(domain)  # the literal is true for some binding of its other variables: all of them
        if any(w is None or (isinstance(w, str) and w != pull.owner and (w[:1].isupper() or w[:1] in "_#"))
               for w in want):
            return set(domain)
        parts = [None if w == pull.owner else str(w) for w in want]
        out = set()
        for c in domain:
            text = f"{pattern.name}({','.join(c if p is None else p for p in parts)})"
            if text not in held:
                out.add(c)
        return out

    def _owner_domain(self, pull: _Pull) -> frozenset[str]:
        """The candidates the owner of ``pull`` can be, by the static and derived atoms about it."""
        found = self._owner_domains.get(pull)
        if found is None:
            domain = self._bound(pull.types, pull.carriers, set())
            found = self._owner_domains[pull] = self.candidates if domain is None else domain & self.candidates
        return found

    def _static_values(self, name: str, arity: int, pos: int) -> frozenset[str]:
        key = (name, arity, pos)
        found = self._values.get(key)
        if found is None:
            atoms = self.static_atoms()
            found = self._values[key] = frozenset(
                a.arguments[pos].name for a in atoms.get((name, arity), ())
                if a.arguments[pos].type == clingo.SymbolType.Function and not a.arguments[pos].arguments)
        return found

    def _bound(self, static: tuple, carried: tuple, visiting: set) -> frozenset[str] | None:
        """What a variable can be given positive atoms about it (None: anything)."""
        domain: frozenset[str] | None = None
        for name, arity, pos in static:
            values = self._static_values(name, arity, pos)
            domain = values if domain is None else domain & values
        for key in carried:
            values = self._derived_domain(key, visiting)
            if values is not None:
                domain = values if domain is None else domain & values
        return domain

    def _derived_domain(self, key: tuple[str, int, int], visiting: set) -> frozenset[str] | None:
        if key in self._domains:
            return self._domains[key]
        if key in visiting or key not in self._definitions:
            return None
        visiting = visiting | {key}
        union: set[str] = set()
        for alternative in self._definitions[key]:
            if alternative is None:
                self._domains[key] = None
                return None
            values = self._bound(alternative[0], alternative[1], visiting)
            if values is None:
                self._domains[key] = None
                return None
            union |= values
        self._domains[key] = frozenset(union)
        return self._domains[key]

    def restrict(self, dropped: frozenset[str]) -> list[ast.AST]:
        """The instance's static statements without those that name a constant in ``dropped``."""
        if not dropped:
            return list(self._static)
        if self._static_consts is None:
            self._static_consts = [frozenset(_constants_of_ast(stm, set())) for stm in self._static]
        return [stm for stm, found in zip(self._static, self._static_consts, strict=True) if not found & dropped]


def _signatures(node: object, out: set[tuple[str, int]]) -> set[tuple[str, int]]:
    """The predicates (name, arity) of the symbolic atoms in a statement."""
    if isinstance(node, ast.AST):
        if node.ast_type == ast.ASTType.SymbolicAtom:
            term = node.symbol
            if term.ast_type == ast.ASTType.Function:
                out.add((term.name, len(term.arguments)))
            return out
        for key in node.child_keys:
            _signatures(getattr(node, key), out)
    elif isinstance(node, (ast.ASTSequence, list, tuple)):
        for item in node:
            _signatures(item, out)
    return out


def _head_name(stm: ast.AST) -> str | None:
    head = stm.head
    if head.ast_type == ast.ASTType.Literal and head.atom.ast_type == ast.ASTType.SymbolicAtom:
        term = head.atom.symbol
        if term.ast_type == ast.ASTType.Function:
            return term.name
    return None


def _constants_of_ast(node: object, out: set[str]) -> set[str]:
    """Constants written in a statement (functions without arguments; predicate names excluded)."""
    if isinstance(node, ast.AST):
        t = node.ast_type
        if t == ast.ASTType.SymbolicAtom:
            term = node.symbol
            if term.ast_type == ast.ASTType.Function:
                for arg in term.arguments:
                    _constants_of_ast(arg, out)
            return out
        if t == ast.ASTType.Function and not node.arguments and node.name:
            out.add(node.name)
            return out
        if t == ast.ASTType.SymbolicTerm:
            constants(node.symbol, out)
            return out
        if t == ast.ASTType.Program:
            return out
        for key in node.child_keys:
            _constants_of_ast(getattr(node, key), out)
    elif isinstance(node, (ast.ASTSequence, list, tuple)):
        for item in node:
            _constants_of_ast(item, out)
    return out
