"""The incremental ASP planner (the iclingo way, written out as a Python loop).

One :class:`Planner` holds one grounded ``clingo.Control`` for a domain and an instance's static
part. The initial state, the goals and the user constraints are externals: a replan from any
mid-plan state sets externals and solves again, it never re-grounds what it has. The program the
planner adds to the domain is small::

    #program base.
    #external kejia_init(F) : fluent(F).      h(F,0) :- kejia_init(F).
    #external kejia_goal(F) : fluent(F).      goal(F) :- kejia_goal(F).
    #program step(t).
    #external kejia_off(t).                   :- occurs(A,t), kejia_off(t).

(plus ``#show`` statements for ``h/2`` and ``occurs/2``, which the planner reads from models).

``kejia_off(t)`` idles the steps past the horizon being tried (the grounding only grows), and
each user constraint gets a guard atom so that it can be switched off or taken as an
assumption: unsat cores over goals and constraint guards are what the explanations are made of.

Only the constants that can matter are grounded (:mod:`kejia_bt.planning.relevance`): each plan
call asks which are needed for its state, goals and constraints and grounds again, for exactly
those, when the grounding lacks one; the fluents of the others are carried through the plan's
states unchanged. Groundings outlive planners: :meth:`Planner.close` leaves one in a pool of the
process, where the next planner of the same files and options (the next task, the next episode
of an evaluation worker) takes it instead of grounding. Action costs and plan stability are
``#minimize`` statements in parts grounded the first time they are asked for (their weights are
externals), optimised at the shortest horizon (or within ``slack`` more steps).
"""

from __future__ import annotations

import re
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import clingo
import clingo.ast as ast

from kejia_bt.errors import DomainError, UnknownNameError, clip, close_matches
from kejia_bt.planning.grounding import GroundingLimitError, GroundingLimits, check_grounding, default_limits, probe
from kejia_bt.planning.plan import Constraint, NoPlan, Plan, PlanStatus, PlanStep
from kejia_bt.planning.program import (
    Instance,
    MessageLog,
    add_statements,
    constraint_statements,
    constraint_where,
    located_message,
    parse_file,
    parse_text,
    split_instance,
)
from kejia_bt.planning.relevance import Relevance
from kejia_bt.planning.repair import StateRepair
from kejia_bt.planning.state import WorldState, normalise

_KEJIA_BASE = """
#program base.
#external kejia_init(F) : fluent(F).
h(F,0) :- kejia_init(F).
#external kejia_goal(F) : fluent(F).
goal(F) :- kejia_goal(F).
#show h/2.
#program step(t).
#show occurs/2.
#external kejia_off(t).
:- occurs(A,t), kejia_off(t).
"""

_FIRST_PARTS = [("base", []), ("check", [clingo.Number(0)]), ("step", [clingo.Number(1)]), ("check", [clingo.Number(1)])]
"""What a new planner grounds (the probe grounds the same first, in a child process)."""

MAX_COST = 15
"""The largest cost of one action (four bits of externals per costed action)."""

DEFAULT_HORIZON = 30
MAX_HORIZON = 200
"""The most steps a plan may have: the search costs about the square of the horizon (a kitchen
goal that cannot be reached takes about 12 s to refute at 200 steps)."""


_GROUNDING = ("_kept", "_dropped", "_ground_statements", "_log", "_ctl", "_grounded", "_constraints", "_costs",
              "_stability", "_step_parts", "_values", "_literals", "_query_sym", "_query_at", "_off_from",
              "_off_known", "_off_sym", "_decoded", "_fluent_sym", "_grounded_fluents", "_grounded_actions", "_declared_costs",
              "_fluent_sigs", "_init_sym", "_goal_sym", "_preferences")
"""What a grounding is: the attributes a planner hands to the pool and takes from it."""
_POOL: dict[tuple, dict] = {}
_CONSISTENT: dict[str, bool] = {}  # whether an instance's own initial state is consistent, by the files' digests
_VOCABULARIES: dict[str, tuple[frozenset[str], frozenset[str], frozenset[str]]] = {}  # by the files' digests
_POOL_SIZE = 8


class NoFluentsError(DomainError):
    """The domain, with the instance (if any), declares no fluent: there is nothing to plan over."""


class InconsistentInstanceError(DomainError):
    """The instance's initial state breaks the domain's integrity rules."""


class Planner:
    """Shortest plans for one domain, from any state, with explanations when there are none.

    Args:
        domain: the domain file (``domains/kitchen.lp``).
        instance: an instance file: static facts, ``h(F,0).`` initial state, ``goal(F).`` goals.
        extra: more static ASP text (facts from dialogue, a benchmark's objects).
        strict: treat clingo's warnings (undefined atoms) as errors.
        limits: the time and memory grounding may take (:mod:`kejia_bt.planning.grounding`;
            default: :func:`~kejia_bt.planning.grounding.default_limits`).
        ground_ahead: steps to ground per ground call, when the search needs a step not yet
            grounded (1: one at a time). Steps past the horizon stay idle, so plans stay shortest;
            fewer, larger ground calls make long plans faster to find (gringo's cost per call
            is large), at the price of idle steps in every later solve (bench/planning.py).
        relevance: ground only the constants that can matter to the task
            (:mod:`kejia_bt.planning.relevance`); the grounding widens when a state, goal or
            constraint needs more. False grounds the whole instance (as before).

    Raises:
        DomainError: a file does not parse or ground (the message is located), or grounding does
            not end within the limits (:class:`~kejia_bt.planning.grounding.GroundingLimitError`).
        UnknownNameError: the instance's state or goals use fluents the domain does not declare.
    """

    def __init__(
        self,
        domain: str | Path,
        instance: str | Path | None = None,
        *,
        extra: str = "",
        strict: bool = False,
        ground_ahead: int = 1,
        limits: GroundingLimits | None = None,
        relevance: bool = True,
    ) -> None:
        if ground_ahead < 1:
            raise ValueError(f"ground_ahead must be at least 1, not {ground_ahead}")
        self._ground_ahead = ground_ahead
        self.domain_path = Path(domain)
        self.instance_path = Path(instance) if instance else None
        statements = parse_file(self.domain_path)
        instance_statements = parse_file(self.instance_path) if self.instance_path else None
        inst = (_split(instance_statements, f"{self.instance_path} {instance_statements.digest}")
                if instance_statements is not None else Instance())
        if extra.strip():
            more = _split(None, extra)
            inst.static += more.static
            inst.initial.update(more.initial)
            inst.goals.update(more.goals)
        self._static_statements = [*statements, *inst.static]  # (the state repair grounds them too)
        self._domain_statements = statements
        self._instance_static = inst.static
        self.limits = limits or default_limits()
        self._initial_where = dict(inst.initial)
        self._goals_where = dict(inst.goals)
        self._files = f"{self.domain_path}{' with ' + str(self.instance_path) if self.instance_path else ''}"
        self._source = f"{statements.digest} {getattr(instance_statements, 'digest', '')} {extra}"
        # what is kept per process goes by the files' paths too: messages name where things are
        self._key = f"{self.domain_path.resolve()}|{self.instance_path.resolve() if self.instance_path else ''}|{self._source}"
        self._repair: StateRepair | None = None
        self._vocabulary: tuple[frozenset[str], frozenset[str], frozenset[str]] | None = None
        self._relevance = Relevance.shared(statements, inst.static, self._key) if relevance else None
        if self._relevance is not None and not self._relevance.enabled:
            self._relevance = None
        self.rebuilds = 0  # how often a wider set of constants was grounded (statistics)
        needed: frozenset[str] = frozenset()
        if self._relevance is not None:
            try:
                needed = self._needed(inst.initial, inst.goals, ())
            except RuntimeError:  # the domain does not ground: the whole grounding says where, located
                self._relevance = None
        self._build(needed)
        if self._dropped and self._project(WorldState(frozenset(inst.initial)))[1]:
            verdict = _CONSISTENT.get(self._key)
            if verdict is None:
                try:
                    verdict = self._relevance.consistent(inst.initial)  # type: ignore[union-attr]
                except RuntimeError:
                    verdict = False  # (ground it all: the planner's own grounding reports it)
                _CONSISTENT[self._key] = verdict
            if not verdict:  # (a fault about a thing left out: ground it all, so that it is found and located)
                self._build(self._relevance.candidates)  # type: ignore[union-attr]
        self.warnings: list[str] = list(self._log.warnings)
        if strict and self.warnings:
            raise DomainError(self.warnings[0])

        self.initial = WorldState(frozenset(inst.initial))
        self.goals: tuple[str, ...] = tuple(inst.goals)
        for fluent, where in [*inst.initial.items(), *inst.goals.items()]:
            if not self._known(fluent):
                raise UnknownNameError(
                    f"{where}: {fluent} is not a fluent of {self.domain_path}{close_matches(fluent, self.fluents)}"
                )

    # --- what is grounded ----------------------------------------------------------------------

    def _needed(self, state: Iterable[str], goals: Iterable[str], constraints: Iterable[Constraint]) -> frozenset[str]:
        """The candidate constants that may matter for this state, these goals and constraints."""
        assert self._relevance is not None
        rel = self._relevance
        seeds: set[str] = set()
        for goal in goals:
            try:
                seeds |= rel.constants_of(goal)
            except RuntimeError:
                pass  # not a term: the goal check reports it
        for constraint in constraints:
            seeds |= set(re.findall(r"\b[a-z_][A-Za-z0-9_']*", constraint.rule))
        return rel.relevant(state, seeds)

    def _cover(self, needed: frozenset[str]) -> None:
        """Widen the grounding (a new one over the union) when ``needed`` is not grounded."""
        if self._relevance is not None and not needed <= self._kept:
            self.rebuilds += 1
            self._build(needed)  # (not the union: the grounding for the old task waits in the pool)

    def _build(self, kept: frozenset[str]) -> None:
        """Ground the domain with the instance's constants but the candidates not in ``kept``
        (or take such a grounding from the process's pool: :meth:`close`)."""
        self._give_back()
        rel = self._relevance
        key = (self._key, kept if rel else None, self._ground_ahead, self.limits)
        if rel:  # the smallest pooled grounding that holds every constant needed serves as well
            wider = [k for k in _POOL if k[0] == key[0] and k[2:] == key[2:] and k[1] is not None and kept <= k[1]]
            if wider:
                key = min(wider, key=lambda k: len(k[1]))
        self._pool_key = key
        pooled = _POOL.pop(key, None)
        if pooled is not None:
            self.__dict__.update(pooled)
            return
        self._kept = kept
        self._dropped: frozenset[str] = (rel.candidates - kept) if rel else frozenset()
        static = rel.restrict(self._dropped) if rel else self._instance_static
        self._ground_statements = [*self._domain_statements, *static]
        source = self._source + (" kept " + " ".join(sorted(kept)) if rel else "")
        check_grounding(self._ground_statements, _FIRST_PARTS, self._files, _KEJIA_BASE, self.limits, source)
        self._log = MessageLog()
        self._ctl = clingo.Control(["--models=1"], logger=self._log, message_limit=1000)
        self._ctl.configuration.solve.models = "1"  # type: ignore[union-attr]
        try:
            add_statements(self._ctl, self._ground_statements)
            self._ctl.add("base", [], _KEJIA_BASE)
            self._ctl.ground([("base", []), ("check", [clingo.Number(0)])])
        except RuntimeError as exc:
            raise DomainError(located_message(self._log.errors[0]) if self._log.errors
                              else f"{self.domain_path}: {exc}") from None
        self._grounded = 0
        self._constraints: dict[str, str] = {}  # rule text -> guard atom name
        self._costs: dict[tuple[str, str | None], str] = {}  # (action, context fluent) -> part name
        self._stability = False  # the stability part is grounded
        self._preferences = False  # a #minimize is grounded (solves that only test set opt-mode=ignore)
        self._step_parts: list[str] = []  # parts grounded at every step (constraints, costs)
        self._values: dict[clingo.Symbol, bool | None] = {}
        self._literals: dict[clingo.Symbol, int] = {}
        self._query_sym: list[clingo.Symbol] = []
        self._query_at: int | None = None  # the step whose query(t) is true
        self._off_from = 1  # kejia_off(t) is true for off_from <= t <= off_known
        self._off_known = 0
        self._off_sym: list[clingo.Symbol] = []
        self._decoded: dict[clingo.Symbol, tuple[str, int, str]] = {}  # h/occurs symbol -> parts

        atoms = self._ctl.symbolic_atoms
        self._fluent_sym = {str(a.symbol.arguments[0]): a.symbol.arguments[0] for a in atoms.by_signature("fluent", 1)}
        self._grounded_fluents = frozenset(self._fluent_sym)
        self._grounded_actions = frozenset(str(a.symbol.arguments[0]) for a in atoms.by_signature("action", 1))
        self._fluent_sigs = frozenset((s.name, len(s.arguments)) for s in self._fluent_sym.values()
                                      if s.type == clingo.SymbolType.Function)
        if not self._fluent_sym and not self.fluents:
            if self.instance_path:
                raise NoFluentsError(f"{self.instance_path}:1:1: with this instance, {self.domain_path} declares no "
                                     "fluent/1 (do its fluent(F) rules need objects or places the instance lacks?)")
            raise NoFluentsError(f"{self.domain_path}:1:1: declares no fluent/1 without an instance: give one "
                                 "(its objects and places make the fluents)")
        self._init_sym = {f: clingo.Function("kejia_init", [s]) for f, s in self._fluent_sym.items()}
        self._goal_sym = {f: clingo.Function("kejia_goal", [s]) for f, s in self._fluent_sym.items()}
        self._declared_costs = self._read_declared_costs()
        if self._declared_costs:  # the domain's own costs: among the shortest plans, the cheapest
            self._ctl.add("kejia_dcost", ["t"], "#minimize { W@3,kejia_d,A,t : occurs(A,t), action_cost(A,W) }.")
            self._step_parts.append("kejia_dcost")
            self._preferences = True
        self._ground_to(1)

    def _read_declared_costs(self) -> dict[str, int]:
        """The domain's ``action_cost(A,W)`` atoms (see domains/README.md), checked: ``A`` an
        action, ``W`` a whole number from 0 to :data:`MAX_COST`, one cost per action."""
        out: dict[str, int] = {}
        for atom in self._ctl.symbolic_atoms.by_signature("action_cost", 2):
            action, weight = atom.symbol.arguments
            where = f"{self.domain_path}: action_cost({action},{weight})"
            if weight.type != clingo.SymbolType.Number or not 0 <= weight.number <= MAX_COST:
                raise DomainError(f"{where}: the cost must be a whole number from 0 to {MAX_COST}")
            text = str(action)
            if text not in self._grounded_actions:
                raise DomainError(f"{where}: {text} is not an action (no action({text}))")
            if text in out and out[text] != weight.number:
                low, high = sorted((out[text], weight.number))
                raise DomainError(f"{self.domain_path}: action_cost({text},W): two costs for one action, {low} and {high}")
            out[text] = weight.number
        return out

    def close(self) -> None:
        """Give this planner's grounding to the process's pool, where the next Planner of the same
        files, options and relevant constants takes it instead of grounding again (grounding paid
        once across tasks in a long-running process). The planner must not be used after.
        (Not done on garbage collection: a collected cycle may have freed the Control first.)"""
        self._give_back()

    def __enter__(self) -> Planner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _give_back(self) -> None:
        key = self.__dict__.pop("_pool_key", None)
        if key is None or getattr(self.__dict__.get("_ctl"), "_rep", None) is None:
            return
        record = {name: self.__dict__.pop(name) for name in _GROUNDING if name in self.__dict__}
        if len(_POOL) >= _POOL_SIZE:
            _POOL.pop(next(iter(_POOL)))
        _POOL.pop(key, None)
        _POOL[key] = record

    def _vocab(self) -> tuple[frozenset[str], frozenset[str], frozenset[str]]:
        """(fluents, actions, observable) of the whole instance: from the grounding when nothing is
        left out, else from the base part of the whole instance, grounded once on first use."""
        if self._vocabulary is None:
            self._vocabulary = _VOCABULARIES.get(self._key)
        if self._vocabulary is None:
            if not getattr(self, "_dropped", None) and hasattr(self, "_ctl"):
                ctl = self._ctl
            else:
                ctl = clingo.Control(["--warn=none"], logger=lambda code, message: None, message_limit=0)
                add_statements(ctl, self._static_statements)
                ctl.add("base", [], _KEJIA_BASE)
                ctl.ground([("base", [])])
            atoms = ctl.symbolic_atoms
            self._vocabulary = tuple(frozenset(str(a.symbol.arguments[0]) for a in atoms.by_signature(name, 1))
                                     for name in ("fluent", "action", "observable"))  # type: ignore[assignment]
            if len(_VOCABULARIES) > 64:
                _VOCABULARIES.clear()
            _VOCABULARIES[self._key] = self._vocabulary  # type: ignore[assignment]
        return self._vocabulary  # type: ignore[return-value]

    @property
    def fluents(self) -> frozenset[str]:
        """Every fluent the domain declares with the whole instance."""
        return self._vocab()[0]

    @property
    def actions(self) -> frozenset[str]:
        """Every action the domain declares with the whole instance."""
        return self._vocab()[1]

    @property
    def observable(self) -> frozenset[str]:
        """The fluents perception can report."""
        return self._vocab()[2]

    def _known(self, fluent: str) -> bool:
        """Whether ``fluent`` is declared (by its predicate alone when it names a constant left out)."""
        if fluent in self._grounded_fluents:
            return True
        if self._dropped:
            try:
                symbol = self._relevance.parse(fluent)  # type: ignore[union-attr]
                names = self._relevance.constants_of(fluent)  # type: ignore[union-attr]
            except RuntimeError:
                return False
            if names & self._dropped and (symbol.name, len(symbol.arguments)) in self._fluent_sigs:
                return True
        return fluent in self.fluents

    def _project(self, state: WorldState) -> tuple[WorldState, frozenset[str]]:
        """``state`` split into the part the grounding holds and the fluents of constants left out
        (which no plan changes). Fluents of constants left out are checked by their predicate."""
        if not self._dropped:
            return state, frozenset()
        rel = self._relevance
        assert rel is not None
        frozen = set()
        for fluent in state.fluents:
            if fluent in self._grounded_fluents:
                continue
            try:
                names = rel.constants_of(fluent)
            except RuntimeError:
                continue
            if not names & self._dropped:
                if fluent in self.fluents:  # (declared only with a thing left out: ground them all)
                    self._cover(rel.candidates)
                    return self._project(state)
                continue
            if names & self._dropped:
                symbol = rel.parse(fluent)
                if (symbol.name, len(symbol.arguments)) not in self._fluent_sigs:
                    raise UnknownNameError(f"state fluent {fluent} is not a fluent of {self.domain_path}"
                                           f"{close_matches(fluent, self._grounded_fluents)}")
                frozen.add(fluent)
        if not frozen:
            return state, frozenset()
        return WorldState(state.fluents - frozen), frozenset(frozen)

    # --- grounding ---------------------------------------------------------------------------

    def _ground_to(self, horizon: int) -> None:
        """Ground the step and check parts (and every constraint's part) up to ``horizon``."""
        if horizon > self._grounded:
            horizon += self._ground_ahead - 1
        parts: list[tuple[str, Sequence[clingo.Symbol]]] = []
        for k in range(self._grounded + 1, horizon + 1):
            parts += [("step", [clingo.Number(k)]), ("check", [clingo.Number(k)])]
            parts += [(name, [clingo.Number(k)]) for name in self._step_parts]
        if parts:
            start = time.perf_counter()
            try:
                self._ctl.ground(parts)
            except RuntimeError as exc:
                raise DomainError(located_message(self._log.errors[-1]) if self._log.errors
                                  else f"{self.domain_path}: {exc}") from None
            took = time.perf_counter() - start
            if self._grounded and took > self.limits.time_s:  # (step 1 was probed; later ones cannot be stopped)
                raise GroundingLimitError(
                    f"{self.domain_path}: grounding step {horizon} took {took:.1f} s, more than the limit of "
                    f"{self.limits.time_s:g} s: the program grows with the horizon")
            self._grounded = horizon

    def _guard(self, constraint: Constraint) -> clingo.Symbol:
        """The guard atom of a user constraint, adding and grounding its rules the first time."""
        rule = constraint.rule.strip()
        name = self._constraints.get(rule)
        if name is None:
            name = f"kejia_uc{len(self._constraints)}"
            statements = constraint_statements(constraint, name)
            loc = statements[0].location
            header = ast.Program(loc, name, [ast.Id(loc, "t")])
            verdict = probe([*self._ground_statements, header, *statements],
                            f"{_KEJIA_BASE}\n#program {name}_base.\n#external {name}.",
                            [*_FIRST_PARTS, (f"{name}_base", []), (name, [clingo.Number(1)])], self.limits)
            if verdict:
                how = (f"grounding does not end within {self.limits.time_s:g} s" if verdict == "time"
                       else f"grounding needs more than {self.limits.memory_mb:,} MB")
                raise GroundingLimitError(f"{constraint_where(constraint)}: {how} (its body matches too many "
                                          "combinations of atoms)")
            start = time.perf_counter()
            try:
                add_statements(self._ctl, [header, *statements])
                self._ctl.add(f"{name}_base", [], f"#external {name}.")
                self._ctl.ground([(f"{name}_base", []), *((name, [clingo.Number(k)]) for k in range(1, self._grounded + 1))])
            except RuntimeError as exc:
                detail = located_message(self._log.errors[-1]) if self._log.errors else str(exc)
                raise DomainError(f"{constraint_where(constraint)}: {detail}") from None
            took = time.perf_counter() - start
            if took > self.limits.time_s:
                raise GroundingLimitError(f"{constraint_where(constraint)}: grounding it took {took:.1f} s, more than "
                                          f"the limit of {self.limits.time_s:g} s")
            self._constraints[rule] = name
            self._step_parts.append(name)
        return clingo.Function(name)

    def _set(self, symbol: clingo.Symbol, value: bool | None) -> None:
        if self._values.get(symbol, False) is not value:
            literal = self._literals.get(symbol)
            if literal is None:
                literal = self._literals[symbol] = self._literal(symbol)
            self._ctl.assign_external(literal, value)
            self._values[symbol] = value

    # --- validation --------------------------------------------------------------------------

    def check_fluents(self, fluents: Iterable[str], what: str) -> list[str]:
        """Normalise fluent texts and reject those the domain does not declare.

        Raises:
            UnknownNameError: naming the fluent, the domain and close matches.
        """
        out = []
        for text in fluents:
            try:
                name = normalise(text)
            except ValueError:
                name = text
            out.append(name if name in self._grounded_fluents else self._declared(text, self.fluents, what, "a fluent"))
        return out

    def _declared(self, text: str, universe: frozenset[str], what: str, kind: str) -> str:
        """The canonical text of ``text`` if the domain declares it in ``universe``.

        Raises:
            UnknownNameError: ``goal cooked(popcorn) is not a fluent of kitchen.lp; close matches: ...``.
        """
        try:
            name = normalise(text)
        except ValueError:
            raise UnknownNameError(f"{what} {text!r} is not a ground ASP term") from None
        if name not in universe:
            raise UnknownNameError(f"{what} {name} is not {kind} of {self.domain_path}{close_matches(name, universe)}")
        return name

    def _set_state(self, state: WorldState) -> None:
        for fluent in state.fluents - self._grounded_fluents:
            raise UnknownNameError(
                f"state fluent {fluent} is not a fluent of {self.domain_path}{close_matches(fluent, self.fluents)}"
            )
        for fluent, symbol in self._init_sym.items():
            self._set(symbol, fluent in state.fluents)

    def _set_horizon(self, k: int, query: bool) -> None:
        """Make ``k`` the horizon: ``query(k)`` true (when ``query``), steps past ``k`` idle."""
        while len(self._query_sym) <= self._grounded:
            t = len(self._query_sym)
            self._query_sym.append(clingo.Function("query", [clingo.Number(t)]))
            self._off_sym.append(clingo.Function("kejia_off", [clingo.Number(t)]))
        if self._query_at is not None and (not query or self._query_at != k):
            self._set(self._query_sym[self._query_at], False)
            self._query_at = None
        if query:
            self._set(self._query_sym[k], True)
            self._query_at = k
        # kejia_off(t) is true exactly for k < t <= grounded; flip only what changed.
        low, high = sorted((k, self._off_from - 1))
        for t in range(max(low + 1, 1), min(high, self._grounded) + 1):
            self._set(self._off_sym[t], t > k)
        for t in range(self._off_known + 1, self._grounded + 1):  # steps grounded since
            self._set(self._off_sym[t], t > k)
        self._off_known = self._grounded
        self._off_from = k + 1

    # --- preferences: action costs and plan stability -------------------------------------------

    def _cost_part(self, action: str, context: str | None) -> str | None:
        """The part that charges ``action`` (when ``context`` holds before it), grounded on first use;
        None when the action (or the context) is not grounded (it cannot occur, or the context
        is about something left out)."""
        key = (action, context)
        name = self._costs.get(key)
        if name is None:
            if action not in self._grounded_actions or (context is not None and context not in self._grounded_fluents):
                return None
            name = f"kejia_c{len(self._costs)}"
            when = f", h({context},t-1)" if context is not None else ""
            self._ctl.add(f"{name}_base", [], f"#external {name}_w(1;2;4;8).")
            self._ctl.add(name, ["t"], f"#minimize {{ W@3,{name},t,W : occurs({action},t){when}, {name}_w(W) }}.")
            self._ctl.ground([(f"{name}_base", []), *((name, [clingo.Number(k)]) for k in range(1, self._grounded + 1))])
            self._costs[key] = name
            self._step_parts.append(name)
        return name

    def _set_length(self, on: bool) -> None:
        """Count the steps (below the costs, above stability) while a longer horizon is searched
        for a cheaper plan (``slack``)."""
        if on and "kejia_len" not in self._step_parts:
            self._ctl.add("kejia_len_on", [], "#external kejia_len.")
            self._ctl.add("kejia_len", ["t"], "#minimize { 1@2,t : occurs(A,t), kejia_len }.")
            self._ctl.ground([("kejia_len_on", []), *(("kejia_len", [clingo.Number(k)]) for k in range(1, self._grounded + 1))])
            self._step_parts.append("kejia_len")
        if "kejia_len" in self._step_parts:
            self._set(clingo.Function("kejia_len"), on)

    def _set_preferences(self, costs: Mapping[str | tuple[str, str | None], int], stable: Iterable[str] | None) -> bool:
        """Set the cost weights and the plan to stay close to; whether this call optimises."""
        wanted: dict[str, int] = {}
        for key, cost in costs.items():
            action, context = (key, None) if isinstance(key, str) else key
            if isinstance(cost, bool) or not isinstance(cost, int) or not 0 <= cost <= MAX_COST:
                raise ValueError(f"the cost of {action} must be a whole number from 0 to {MAX_COST}, not {cost!r}")
            try:
                action = normalise(action)
                context = normalise(context) if context is not None else None
            except ValueError:
                raise UnknownNameError(f"cost of {action!r}: not a ground ASP term") from None
            name = self._cost_part(action, context) if cost else self._costs.get((action, context))
            if name is not None:
                wanted[name] = wanted.get(name, 0) + cost
        active = False
        for name in self._costs.values():
            weight = min(MAX_COST, wanted.get(name, 0))
            active = active or weight > 0
            for bit in (1, 2, 4, 8):
                self._set(clingo.Function(f"{name}_w", [clingo.Number(bit)]), bool(weight & bit))
        previous = set(stable) if stable is not None else None
        if previous is not None and not self._stability:
            self._ctl.add("kejia_stab_base", [], "#external kejia_prev(A) : action(A).")
            self._ctl.add("kejia_stab", ["t"], "#minimize { 1@1,A,t : occurs(A,t), not kejia_prev(A), kejia_stable }.")
            self._ctl.add("kejia_stab_on", [], "#external kejia_stable.")
            self._ctl.ground([("kejia_stab_base", []), ("kejia_stab_on", []),
                              *(("kejia_stab", [clingo.Number(k)]) for k in range(1, self._grounded + 1))])
            self._stability = True
            self._step_parts.append("kejia_stab")
        if self._stability:
            self._set(clingo.Function("kejia_stable"), previous is not None)
            for action in self._grounded_actions:
                symbol = clingo.Function("kejia_prev", [self._relevance.parse(action) if self._relevance
                                                        else clingo.parse_term(action)])
                self._set(symbol, previous is not None and action in previous)
        self._preferences = bool(self._costs) or self._stability or bool(self._declared_costs)
        return active or previous is not None

    # --- solving -----------------------------------------------------------------------------

    def _solve(self, assumptions: list[tuple[clingo.Symbol, bool]], deadline: float | None, optimise: bool = False):
        """One solve call. Returns ``(result, shown symbols or None, core literals)``; with
        ``optimise``, the symbols of the best model found (the optimum, unless the deadline came)."""
        found: list[Sequence[clingo.Symbol]] = []
        conf = self._ctl.configuration.solve  # type: ignore[union-attr]
        if self._preferences or optimise:
            conf.opt_mode = "opt" if optimise else "ignore"  # type: ignore[union-attr]
            conf.models = "0" if optimise else "1"  # type: ignore[union-attr]

        def on_model(model: clingo.Model) -> None:
            if optimise and found:
                found[0] = model.symbols(shown=True)
            else:
                found.append(model.symbols(shown=True))

        core: list[int] = []

        def on_core(lits: Sequence[int]) -> None:
            core.extend(lits)

        if deadline is None:
            result = self._ctl.solve(assumptions=assumptions, on_model=on_model, on_core=on_core)  # type: ignore[arg-type]
        else:
            with self._ctl.solve(
                assumptions=assumptions, on_model=on_model, on_core=on_core, async_=True  # type: ignore[arg-type]
            ) as handle:
                # wait() can return early without a result (seen once in 1,000s of calls on a
                # loaded machine): only the deadline ends the search.
                while not handle.wait(max(0.0, deadline - time.perf_counter())):
                    if time.perf_counter() >= deadline:
                        handle.cancel()
                        if optimise and found:  # the best plan found so far
                            return handle.get(), found[0], []
                        return None, None, []
                result = handle.get()
        return result, (found[0] if found else None), core

    def _literal(self, symbol: clingo.Symbol) -> int:
        atom = self._ctl.symbolic_atoms[symbol]
        return atom.literal if atom is not None else 0

    def plan(
        self,
        state: WorldState | None = None,
        goals: Iterable[str] | None = None,
        constraints: Iterable[Constraint | str] = (),
        *,
        horizon: int = DEFAULT_HORIZON,
        timeout: float | None = None,
        costs: Mapping[str | tuple[str, str | None], int] | None = None,
        stable: Iterable[str] | None = None,
        slack: int = 0,
    ) -> Plan | NoPlan:
        """The shortest plan from ``state`` (the instance's by default) to ``goals``.

        Args:
            state: the initial state s0; a replan passes the perceived state.
            goals: goal fluents (the instance's by default); all must hold in the last state.
            constraints: user constraints (rules over step ``t``), or their rule texts.
            horizon: the largest number of steps to try (0 to :data:`MAX_HORIZON`).
            timeout: seconds for the whole search (grounding checked between steps; the solver
                is cancelled mid-search), or None for no limit.
            costs: action costs, optimised after the shortest length is found (among the shortest
                plans, the cheapest): ``{"grasp(cup)": 4}`` for every occurrence of the action, or
                ``{("grasp(cup)", "on(cup,table)"): 8}`` when that fluent holds before it (the
                same action from another place costs nothing). Whole numbers 0 to
                :data:`MAX_COST` (a ``#minimize`` over ``occurs``, grounded for each costed
                action the first time it is given).
            stable: the actions of the plan being replaced: among equally short and cheap
                plans, the one with the fewest actions not in it (plan stability).
            slack: with costs, plans up to ``slack`` steps longer than the shortest may be chosen
                when they cost less (the cheapest, then the shortest of those); 0: the shortest
                length first, always.

        Returns:
            A :class:`Plan`, or a :class:`NoPlan` whose status is NO_PLAN (with a minimal set of
            conflicting goals and constraints in words), TIMEOUT or INCONSISTENT_STATE.

        Raises:
            UnknownNameError: a goal or state fluent the domain does not declare.
            DomainError: a constraint that does not parse or ground.
            InconsistentInstanceError: the state is the instance's, and it is inconsistent (a
                fault in the instance file, located at its fluents; another inconsistent state
                is a NoPlan).
            ValueError: a horizon out of range, a timeout that is not a positive number.
        """
        if isinstance(slack, bool) or not isinstance(slack, int) or not 0 <= slack <= MAX_HORIZON:
            raise ValueError(f"slack must be a whole number of steps from 0 to {MAX_HORIZON}, not {slack!r}")
        if isinstance(horizon, bool) or not isinstance(horizon, int) or not 0 <= horizon <= MAX_HORIZON:
            raise ValueError(f"horizon must be a whole number from 0 to {MAX_HORIZON}, not {horizon!r}")
        if timeout is not None and not (timeout > 0 and timeout != float("inf")):
            raise ValueError(f"timeout must be a positive number of seconds (or None), not {timeout!r}")
        start = time.perf_counter()
        deadline = None if timeout is None else start + timeout
        state = self.initial if state is None else state
        goal_list = self.check_fluents(self.goals if goals is None else goals, "goal")
        cons = [c if isinstance(c, Constraint) else Constraint(c) for c in constraints]
        if self._relevance is not None:
            self._cover(self._needed(state.fluents, goal_list, cons))
        full_state = state
        state, frozen = self._project(state)
        guards = {self._guard(c): c for c in cons}
        self._set_state(state)
        for fluent, symbol in self._goal_sym.items():
            self._set(symbol, None if fluent in goal_list else False)
        for name in self._constraints.values():
            symbol = clingo.Function(name)
            self._set(symbol, None if symbol in guards else False)
        goal_syms = {self._goal_sym[g]: g for g in goal_list}
        assumptions = [(s, True) for s in [*goal_syms, *guards]]

        optimise = self._set_preferences(costs or {}, stable) or bool(self._declared_costs)

        # k = 0 checks the state against the integrity rules and the goals in one call.
        self._ground_to(1)
        self._set_horizon(0, query=False)
        result, _, _ = self._solve([], deadline)
        if result is None:
            return self._timeout(0, start)
        if not result.satisfiable:
            found = self._inconsistent(state, start)
            if full_state == self.initial:
                raise self._instance_inconsistent(found)
            return found
        if all(g in state.fluents for g in goal_list):
            return Plan(full_state, (), tuple(goal_list), tuple(cons), time.perf_counter() - start)
        for k in range(1, horizon + 1):
            if deadline is not None and time.perf_counter() > deadline:
                return self._timeout(k - 1, start)
            self._ground_to(k)
            self._set_horizon(k, query=True)
            result, symbols, _ = self._solve(assumptions, deadline)
            if result is None:
                return self._timeout(k, start)
            if result.satisfiable:
                if optimise:  # the cheapest (then the most stable) of the plans of this length
                    if slack > 0 and (costs or self._declared_costs):
                        k = min(k + slack, MAX_HORIZON)
                        self._ground_to(k)
                        self._set_horizon(k, query=True)
                        self._set_length(True)
                    try:
                        _, best, _ = self._solve(assumptions, deadline, optimise=True)
                    finally:
                        self._set_length(False)
                    symbols = best or symbols
                return self._extract(frozen, symbols or [], k, tuple(goal_list), tuple(cons), start)
        names = {**{s: f"goal {g}" for s, g in goal_syms.items()},
                 **{s: f'constraint "{clip(c.name, 200)}"' for s, c in guards.items()}}
        minimal = self._shrink(assumptions, deadline)
        words = [names[s] for s, _ in minimal]
        return NoPlan(PlanStatus.NO_PLAN, _explain(horizon, words), horizon, tuple(words), time.perf_counter() - start)

    def goal_location(self, goals: Iterable[str] = ()) -> str:
        """``file:line:col`` of the first of ``goals`` the instance states (else of its first goal,
        else ``instance:1:1``): where a message about the instance's goals points."""
        for goal in [*goals, *self._goals_where]:
            if goal in self._goals_where:
                return self._goals_where[goal]
        return f"{self.instance_path or self.domain_path}:1:1"

    def _instance_inconsistent(self, found: NoPlan) -> InconsistentInstanceError:
        """The instance's own state breaks the integrity rules: located at the first of its facts
        among the fluents that conflict."""
        def line_col(where: str) -> tuple[int, ...]:
            return tuple(int(x) if x.isdigit() else 0 for x in where.rsplit(":", 2)[1:])

        places = sorted((self._initial_where[f] for f in found.core if f in self._initial_where), key=line_col)
        where = places[0] if places else f"{self.instance_path or self.domain_path}:1:1"
        return InconsistentInstanceError(f"{where}: the instance's initial state is inconsistent: {found.explanation}")

    def _timeout(self, k: int, start: float) -> NoPlan:
        elapsed = time.perf_counter() - start
        return NoPlan(PlanStatus.TIMEOUT, f"timeout after {elapsed:.2f} s: no plan of up to {max(k, 0)} steps", max(k, 0), (), elapsed)

    def _shrink(self, assumptions: list[tuple[clingo.Symbol, bool]], deadline: float | None) -> list[tuple[clingo.Symbol, bool]]:
        """A minimal unsatisfiable subset of ``assumptions`` (deletion-based), at the current horizon."""
        result, _, core = self._solve(assumptions, deadline)
        if result is None or not result.unsatisfiable:
            return assumptions
        in_core = set(core)
        current = [a for a in assumptions if self._literal(a[0]) in in_core] or list(assumptions)
        i = 0
        while i < len(current):
            trial = current[:i] + current[i + 1 :]
            result, _, core = self._solve(trial, deadline)
            if result is not None and result.unsatisfiable:
                in_core = set(core)
                current = [a for a in trial if self._literal(a[0]) in in_core] or trial
            else:
                i += 1
        return current

    def _inconsistent(self, state: WorldState, start: float) -> NoPlan:
        """Name a minimal set of fluents (present or absent) that breaks the domain's integrity rules."""
        self._set_horizon(0, query=False)
        assumptions = []
        for fluent, symbol in self._init_sym.items():
            self._set(symbol, None)
            assumptions.append((symbol, fluent in state.fluents))
        minimal = self._shrink(assumptions, None)
        words = sorted((str(s.arguments[0]) if v else f"not {s.arguments[0]}") for s, v in minimal)
        self._set_state(state)
        return NoPlan(
            PlanStatus.INCONSISTENT_STATE,
            f"inconsistent state: {', '.join(words)} cannot hold together under the integrity rules of {self.domain_path}",
            0,
            tuple(words),
            time.perf_counter() - start,
        )

    def _decode(self, symbol: clingo.Symbol) -> tuple[str, int, str]:
        """``h(F,T)`` / ``occurs(A,T)`` as ``(name, T, text of F or A)``, cached: symbols repeat."""
        parts = self._decoded.get(symbol)
        if parts is None:
            args = symbol.arguments
            parts = (symbol.name, args[1].number, str(args[0]))
            self._decoded[symbol] = parts
        return parts

    def _extract(self, frozen, symbols, k, goals, constraints, start) -> Plan:
        fluents: list[set[str]] = [set(frozen) for _ in range(k + 1)]
        actions: dict[int, str] = {}
        for sym in symbols:
            name, t, text = self._decode(sym)
            if t > k:
                continue
            if name == "h":
                fluents[t].add(text)
            else:
                actions[t] = text
        states = [WorldState(frozenset(f)) for f in fluents]
        steps = tuple(  # (a plan searched with slack may idle between steps: numbered 1, 2, ...)
            PlanStep(n, actions[i], states[i - 1], states[i])
            for n, i in enumerate((i for i in range(1, k + 1) if i in actions), start=1)
        )
        return Plan(states[0], steps, goals, constraints, time.perf_counter() - start)

    # --- the domain as a transition function -------------------------------------------------

    def apply(self, state: WorldState, action: str | None) -> WorldState | None:
        """The state after ``action`` (None: no action, time passes) by the domain's own rules.

        Returns None when the action's conditions do not hold in ``state`` (or the state is
        inconsistent). This is the symbolic world's physics.

        Raises:
            UnknownNameError: an action the domain does not declare.
        """
        if self._relevance is not None:
            # (no action: time passes, inertia alone; the state constraints of the things left out
            # are checked by consistent(), cheaply, instead of grounding every thing here)
            rel = self._relevance
            self._cover(rel.relevant(state.fluents, rel.constants_of(action) if action else ()))
        state, frozen = self._project(state)
        self._ground_to(1)
        self._set_state(state)
        for symbol in self._goal_sym.values():
            self._set(symbol, False)
        for name in self._constraints.values():
            self._set(clingo.Function(name), False)
        self._set_horizon(1 if action else 0, query=False)
        assumptions: list[tuple[clingo.Symbol, bool]] = []
        if action is not None:
            wanted = normalise(action) if _is_term(action) else action
            if wanted not in self._grounded_actions:
                wanted = self._declared(action, self.actions, "action", "an action")
            for atom in self._ctl.symbolic_atoms.by_signature("occurs", 2):
                if atom.symbol.arguments[1] == clingo.Number(1):
                    assumptions.append((atom.symbol, str(atom.symbol.arguments[0]) == wanted))
        result, symbols, _ = self._solve(assumptions, None)
        if not result.satisfiable:
            return None
        # Step 1 is live for an action; for none it is idle (kejia_off(1)) and inertia alone acts.
        decoded = (self._decode(s) for s in symbols or [])
        return WorldState(frozenset(text for name, step, text in decoded if name == "h" and step == 1) | frozen)


    def consistent(self, state: WorldState) -> bool:
        """Whether ``state`` satisfies the domain's state constraints (for every thing, those left
        out of the grounding too)."""
        if self.apply(state, None) is None:
            return False
        if self._dropped and self._project(state)[1]:
            return self._relevance.consistent(state.fluents)  # type: ignore[union-attr]
        return True

    def nearest_consistent(self, believed: WorldState, keep: Iterable[str] = (), drop: Iterable[str] = ()) -> WorldState | None:
        """The consistent state nearest to ``believed`` with all of ``keep`` and none of ``drop``
        (what was seen or told wins over what was remembered); None if the domain allows none
        (:class:`~kejia_bt.planning.repair.StateRepair`)."""
        if self._repair is None:
            self._repair = StateRepair(self._static_statements)
        return self._repair.nearest(believed, keep, drop)

    def static(self, name: str, arity: int) -> list[tuple[str, ...]]:
        """The arguments of the domain's and the instance's static atoms ``name/arity``
        (``static("food", 2)`` -> ``[("corn", "cup")]``)."""
        if self._dropped and name in ("fluent", "action", "observable"):
            return sorted((f,) for f in self._vocab()[("fluent", "action", "observable").index(name)]) if arity == 1 else []
        if self._relevance is not None and name not in ("fluent", "action", "observable"):
            atoms = self._relevance.static_atoms().get((name, arity), [])
            return sorted(tuple(str(a) for a in symbol.arguments) for symbol in atoms)
        return sorted(tuple(str(a) for a in atom.symbol.arguments)
                      for atom in self._ctl.symbolic_atoms.by_signature(name, arity))


_SPLITS: dict[str, Instance] = {}


def _split(statements, key: str) -> Instance:
    """:func:`split_instance` of an instance file's statements (``key``: its digest) or of extra
    text (``statements`` None, ``key`` the text), once per process; a copy each time."""
    found = _SPLITS.get(key)
    if found is None:
        found = split_instance(statements if statements is not None else parse_text(key, "<extra>"))
        if len(_SPLITS) > 64:
            _SPLITS.clear()
        _SPLITS[key] = found
    return Instance(list(found.static), dict(found.initial), dict(found.goals))


def _is_term(text: str) -> bool:
    try:
        normalise(text)
    except ValueError:
        return False
    return True


def _explain(horizon: int, words: list[str]) -> str:
    goals = [w for w in words if w.startswith("goal ")]
    cons = [w for w in words if w.startswith("constraint ")]
    head = f"no plan within {horizon} steps: "
    if goals and cons:
        return head + f"{' and '.join(goals)} cannot hold together with {' and '.join(cons)}"
    if goals:
        return head + f"{' and '.join(goals)} cannot be reached from this state"
    if cons:
        return head + f"{' and '.join(cons)} cannot hold together"
    return head + "the domain's rules leave no way"
