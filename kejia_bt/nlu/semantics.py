"""From logical forms to ASP: reference resolution, verb meanings, goals, constraints and facts.

A reading's logical form (see :mod:`kejia_bt.nlu.grammar`) is interpreted against the world of
the domain and instance, clause by clause, left to right:

* descriptions are resolved model-theoretically: ``the(\\x.(n_cup(x) & j_red(x)))`` is the one
  thing of which the body is true, where ``n_``/``j_`` are the lexicon's nouns and adjectives,
  ``s_`` states and ``loc_`` relations are read in the current state (the instance's initial
  state, updated by the facts said earlier in the command) or its static facts; the type the
  verb wants for the argument narrows the candidates ("open the door": doors, not the fridge);
* pronouns refer back to the most recent thing of the right type and number;
* a verb meaning gives goals (its ``goal`` templates, or ``for_me`` when the user is the
  beneficiary) and, under negation, a constraint (``:- occurs(ACTION,t).`` or its ``forbid``);
* states give facts (``h(F,0).``), goals (``make sure ...``) and constraints over every step
  (``always``: ``:- not h(F,t).``; ``never``: ``:- h(F,t).``);
* a fact replaces what it excludes by the domain's own state constraints (``World.nearest``);
* a goal that cannot hold together with a later goal of the same command (by the domain's state
  constraints: "open the fridge, take out the milk and close the fridge") becomes a sub-goal: it
  must hold at some step, not at the end.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass, field

from nltk.sem.logic import (
    AndExpression,
    ApplicationExpression,
    ConstantExpression,
    Expression,
    LambdaExpression,
    NegatedExpression,
    OrExpression,
)

from kejia_bt.nlu.command import CONSTRAINT, FACT, GOAL, Item, Span
from kejia_bt.nlu.errors import (
    AmbiguousReferenceError,
    MeaningError,
    NLUError,
    NoReferentError,
)
from kejia_bt.nlu.grammar import Parse, Token
from kejia_bt.nlu.lexicon import (
    PREPOSITIONS,
    ROBOT,
    Entity,
    State,
    StateSense,
    Verb,
    World,
    body_atoms,
    fill,
    substitute,
)
from kejia_bt.planning.plan import Constraint

_VAR = re.compile(r"\b([A-Z][A-Za-z0-9_]*)\b")


def head(expr: Expression) -> tuple[str, list[Expression]]:
    """``f(a,b)`` -> ``("f", [a, b])``; a constant -> ``(name, [])``."""
    if isinstance(expr, ApplicationExpression):
        fn, args = expr.uncurry()
        if isinstance(fn, ConstantExpression):
            return fn.variable.name, list(args)
        return "", [expr]
    if isinstance(expr, ConstantExpression):
        return expr.variable.name, []
    return "", []


def _words(pred: str) -> str:
    return pred.split("_", 1)[1].replace("_", " ")


@dataclass
class Ref:
    """A resolved noun phrase."""

    entities: list[Entity]
    plural: bool = False
    var: bool = False  # "anything": an ASP variable
    text: str = ""
    but: list[Entity] = field(default_factory=list)  # "anything except the cup": not these

    @property
    def name(self) -> str:
        if self.var:
            return "anything"
        names = [e.name for e in self.entities]
        return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


class _TypeClash(Exception):
    """A description that names things, none of the type an argument needs."""

    def __init__(self, ref: Ref, wanted: set[str]) -> None:
        super().__init__(ref.text)
        self.ref = ref
        self.wanted = wanted


_RANK = {AmbiguousReferenceError: 3, NoReferentError: 2, MeaningError: 1}


def best_error(errors: list[NLUError]) -> NLUError:
    """The most telling of the errors of several readings (an ambiguity over a type mismatch)."""
    return max(errors, key=lambda e: _RANK.get(type(e), 0))


@dataclass
class Reading:
    """The interpretation of one parse of a sentence."""

    world: World
    sentence: str
    tokens: list[Token]
    parse: Parse
    state: set[str] = field(default_factory=set)
    history: list[Ref] = field(default_factory=list)
    items: list[Item] = field(default_factory=list)
    clauses: list[tuple[Span, str]] = field(default_factory=list)
    _inner_errors: list[NLUError] = field(default_factory=list)
    _last_subject: Ref = field(default_factory=lambda: Ref([]))
    _told: list[str] = field(default_factory=list)  # the facts said so far
    _last_verb: tuple = field(default=(None, []))  # the verb and arguments of the last task read
    coerce: bool = False  # may a thing stand for another of the type wanted ([stands_for])?
    choices: dict[str, str] = field(default_factory=dict)  # a description's words -> the constant meant
    _told_phrases: list[tuple[str, str]] = field(default_factory=list)  # (fact, its clause's words)

    def __post_init__(self) -> None:
        if not self.state:
            self.state = set(self.world.initial)
        self._start = set(self.state)  # where things were when the command began ("put it back")
        lex = self.world.lexicon
        self._words = {
            e.const: {f"n_{_slug(n)}" for n in e.thing.nouns} | {f"j_{_slug(a)}" for a in e.thing.adjectives}
            for e in self.world.entities.values()
        }
        self._lex = lex

    # --- driver ----------------------------------------------------------------------------------

    def run(self) -> list[Item]:
        clauses = _flatten(self.parse.sem)  # (meaning, its place among the clauses as written)
        spans = self.parse.clauses
        if len(spans) != len(clauses):  # the grammar keeps one clause node per clause meaning
            spans = [(0, len(self.tokens))] * len(clauses)
        for sem, n in clauses:
            a, b = spans[n]
            start, end = self.tokens[a].start, self.tokens[b - 1].end
            span = Span(start, end, self.sentence[start:end])
            self._clause(sem, span)
        self._subgoals()
        return self.items

    def _clause(self, sem: Expression, span: Span) -> None:
        name, args = head(sem)
        if name == "do":
            self._task(args[0], span)
        elif name == "forbid":
            self._forbid(args[0], span)
        elif name == "always":
            arg = args[0]
            if isinstance(arg, NegatedExpression):
                self._always(arg.term, span, negative=True)
            else:
                self._always(arg, span, negative=False)
        elif name == "forbid_if":
            self._forbid(args[0], span, condition=args[1])
        elif name == "always_if":
            arg = args[0]
            negative = isinstance(arg, NegatedExpression)
            self._always(arg.term if negative else arg, span, negative=negative, condition=args[1])
        elif name == "fact":
            self._fact(args[0], span)
        else:  # pragma: no cover - the grammar makes no other clause
            raise MeaningError(f'I cannot use "{span.text}" ({sem})', span.text)

    # --- tasks -----------------------------------------------------------------------------------

    def _task(self, sem: Expression, span: Span, ben: bool = False) -> None:
        name, args = head(sem)
        if name == "ben":
            return self._task(args[0], span, ben=True)
        if name == "achieve":
            fluents, phrase = self._state(args[0], span, negative=False, use="goal")
            self._goals(fluents, span, f"I will make sure {phrase}")
            return None
        if name == "want":
            return self._want(args[0], span)
        if name == "via":
            return self._via(args[0], args[1], span, ben)
        if name == "except":
            raise MeaningError(f'"{span.text}": "except" goes with "don\'t ... anything"', "except")
        fluents, phrase = self._task_fluents(sem, span, ben)
        self._goals(fluents, span, f"I will {phrase}")
        return None

    def _task_fluents(self, sem: Expression, span: Span, ben: bool = False) -> tuple[list[str], str]:
        """The goal fluents of a verb phrase and its paraphrase ("put the cup in the oven")."""
        name, args = head(sem)
        if name == "ben":
            return self._task_fluents(args[0], span, ben=True)
        verb = self._verb(name, span)
        refs = self._args(verb, args, span, negative=False)
        templates = verb.for_me if (ben and verb.for_me) else verb.goal
        phrase = verb.paraphrase([r.name for r in refs])
        if ben and verb.for_me and verb.for_me != verb.goal:
            phrase += f" and bring {'them' if any(r.plural for r in refs) else 'it'} to you"
        if not templates:
            raise MeaningError(
                f'"{span.text}" is not a task I can plan: "{verb.words[0]}" can only be forbidden '
                f'("don\'t {verb.paraphrase([r.name for r in refs])}")',
                span.text,
            )
        fluents = []
        for combo in itertools.product(*(r.entities for r in refs)):
            consts = [e.const for e in combo]
            for template in templates:
                fluents += self._where(fill(template, consts), verb.where and fill(verb.where, consts), span)
        self._last_verb = (verb, refs)
        return fluents, phrase

    def _via(self, task: Expression, np: Expression, span: Span, ben: bool) -> None:
        """A task done by way of a place ("go to the dining room through the kitchen"): its goals,
        and the robot in that place at some step on the way."""
        fluents, phrase = self._task_fluents(task, span, ben)
        senses = [s for key in ("through", "in", "at") for s in getattr(self._lex.relations.get(key), "senses", [])
                  if s.fluent and s.args[0] == ROBOT]
        types = {s.args[1] for s in senses}
        try:
            ref = self.resolve(np, types)
        except _TypeClash as clash:
            raise MeaningError(f'"{span.text}": I can pass through {self._type_words(types) or "no place"}, '
                               f"not {clash.ref.text}", clash.ref.text) from None
        passes = []
        for e in ref.entities:
            sense = next(s for s in senses if s.args[1] in e.types)
            passes.append(self._check_fluent(fill(sense.fluent, [ROBOT, e.const]), span))
        said = f"I will {phrase} through {ref.name}"
        self.clauses.append((span, said))
        for f in passes:
            self.items.append(_reached_item(f, span, said))
        for f in fluents:
            self.items.append(Item(GOAL, f"goal({f}).", span, fluent=f, paraphrase=said))

    def _want(self, np: Expression, span: Span) -> None:
        desire = self._lex.desire
        if not desire:
            raise MeaningError(f'"{span.text}": this domain has no verb for wanting a thing; say what to do with it', span.text)
        try:
            ref = self.resolve(np, set(desire))
        except _TypeClash as clash:
            raise MeaningError(
                f'"{span.text}": I can get you {self._type_words(set(desire))}, not {clash.ref.text}', span.text
            ) from None
        for t in sorted(ref.entities[0].types):
            if t in desire:
                verb = self._lex.verbs[desire[t]]
                break
        fluents = []
        for e in ref.entities:
            for template in verb.for_me or verb.goal:
                fluents += self._where(fill(template, [e.const]), verb.where and fill(verb.where, [e.const]), span)
        self._goals(fluents, span, f"I will {verb.paraphrase([ref.name])}")

    def _verb(self, name: str, span: Span) -> Verb:
        if not name.startswith("a_") or name[2:] not in self._lex.verbs:  # pragma: no cover
            raise MeaningError(f'I cannot use "{span.text}" as a task', span.text)
        return self._lex.verbs[name[2:]]

    def _args(self, verb: Verb, args: list[Expression], span: Span, negative: bool) -> list[Ref]:
        refs: list[Ref] = []
        for i, (np, t) in enumerate(zip(args, verb.args, strict=True)):
            try:
                if head(np)[0] == "pro_back":
                    refs.append(self._back(verb, i, refs, t, span))
                    continue
                refs.append(self.resolve(np, {t}, negative=negative, exclude=[e for r in refs for e in r.entities]))
            except _TypeClash as clash:
                things = self._type_words({t})
                word = _said(verb.words, span.text)
                which = "" if len(args) == 1 else ("first " if i == 0 else "second ")
                raise MeaningError(
                    f'"{word}" does not apply to {clash.ref.text}, which is {self._types_of(clash.ref)}: '
                    f"its {which}argument must be {_a(t)}" + (f" ({things})" if things else "") + f' (in "{span.text}")',
                    clash.ref.text,
                    tuple(e.name for e in self.world.of_type(t)),
                ) from None
        return refs

    def _back(self, verb: Verb, i: int, refs: list[Ref], t: str, span: Span) -> Ref:
        """"put it back": the thing of type ``t`` for which the verb's goal held when the command
        began (where the object was; for "come back", where the robot was)."""
        subject = refs[0] if i == 1 and refs else None
        if subject is not None and (subject.var or len(subject.entities) != 1):
            raise MeaningError(f'"{span.text}": "back" is for one thing at a time; say where each goes', "back")
        found = []
        for e in self.world.of_type(t):
            consts = [subject.entities[0].const, e.const] if subject is not None else [e.const]
            if any(fill(g, consts) in self._start for g in verb.goal):
                found.append(e)
        if len(found) != 1:
            what = subject.name if subject is not None else "me"
            raise NoReferentError(f'I do not know where "back" is for {what} with "{_said(verb.words, span.text)}" '
                                  f'(in "{span.text}"): say where', "back")
        return Ref(found, text="back")

    def _where(self, fluent: str, where: str, span: Span) -> list[str]:
        if not where:
            return [self._check_fluent(fluent, span)]
        bindings = self.world.lookup(where)
        if not bindings:
            raise MeaningError(f'"{span.text}": nothing here satisfies {where}', span.text)
        return [self._check_fluent(substitute(fluent, b), span) for b in bindings]

    def _check_fluent(self, fluent: str, span: Span) -> str:
        if fluent not in self.world.fluents:
            raise MeaningError(
                f'"{span.text}" would mean {fluent}, which is not a fluent of {self.world.domain} '
                f"(check {self._lex.path})",
                span.text,
            )
        return fluent

    def _goals(self, fluents: list[str], span: Span, phrase: str) -> None:
        self.clauses.append((span, phrase))
        for f in fluents:
            self.items.append(Item(GOAL, f"goal({f}).", span, fluent=f, paraphrase=phrase))

    # --- constraints -----------------------------------------------------------------------------

    def _forbid(self, sem: Expression, span: Span, condition: Expression | None = None) -> None:
        name, args = head(sem)
        while name in ("ben", "via"):
            name, args = head(args[0])
        if name == "achieve":
            fluents, phrase = self._state(args[0], span, negative=False, use="constraint")
            bodies, said = [f"h({f},t)" for f in fluents], f"I will never make sure {phrase}"
        elif name == "want":
            raise MeaningError(f'"{span.text}": say what I must not do', span.text)
        elif name == "except":  # "don't put anything in the oven except the cup"
            inner, but = head(args[0]), args[1]
            while inner[0] in ("ben", "via"):
                inner = head(inner[1][0])
            bodies, said = self._forbid_bodies(inner[0], inner[1], span, but=but)
        else:
            bodies, said = self._forbid_bodies(name, args, span)
        if condition is not None:
            bodies, said = self._conditional(bodies, said, condition, span)
        for b in bodies:
            self._check_body(b, span)
        self._constraints(bodies, span, said)

    def _forbid_bodies(self, name: str, args: list[Expression], span: Span,
                       but: Expression | None = None) -> tuple[list[str], str]:
        """The constraint bodies of a verb under "don't" and their paraphrase (``but``: the
        exceptions to its "anything")."""
        verb = self._verb(name, span)
        templates = verb.constraint_bodies
        refs = self._args(verb, args, span, negative=True)
        if but is not None:
            open_refs = [(i, r) for i, r in enumerate(refs) if r.var]
            if not open_refs:
                raise MeaningError(f'"{span.text}": "except" needs "anything" before it', "except")
            i, ref = open_refs[0]
            ref.but = list(self.resolve(but, {verb.args[i]}, record=False).entities)
        phrase = verb.paraphrase([r.name if not r.but else f"anything but {_join(tuple(e.name for e in r.but))}"
                                  for r in refs])
        if not templates:
            raise MeaningError(f'"{span.text}": I cannot be told not to {verb.words[0]} (the lexicon gives it no action)', span.text)
        bodies = []
        for body in templates:
            unsafe = body.lstrip().startswith("not ")
            pools = []
            extra = []
            for ref, t in zip(refs, verb.args, strict=True):
                if ref.var and unsafe:
                    pools.append([e.const for e in self.world.of_type(t) if e not in ref.but])
                elif ref.var:
                    var = "XYZ"[len(pools)]
                    pools.append([var])
                    extra += [f"{var} != {e.const}" for e in ref.but]
                else:
                    pools.append([e.const for e in ref.entities])
            for consts in itertools.product(*pools):
                bodies.append(", ".join([fill(body, consts), *extra]))
        return bodies, f"I will never {phrase}"

    def _conditional(self, bodies: list[str], said: str, condition: Expression, span: Span) -> tuple[list[str], str]:
        """Constraint bodies that apply only while a condition holds ("while you are holding the
        cup"): the condition is read in the state an action starts from (``t-1``) for a body about
        an action, in the same state (``t``) for a body about a state."""
        literals, words = self._condition(condition, span)
        out = []
        for body in bodies:
            at = "t-1" if re.search(r"\boccurs\(", body) else "t"
            out.append(", ".join([body, *(lit.replace("@T", at) for lit in literals)]))
        return out, f"{said} while {words}"

    def _condition(self, sem: Expression, span: Span) -> tuple[list[str], str]:
        """The literals of a condition (with ``@T`` for its time) and its words ("I am holding the cup")."""
        negative = isinstance(sem, NegatedExpression)
        inner = sem.term if negative else sem
        name, args = head(inner)
        if name == "doing":
            fluents, phrase = self._task_fluents(args[0], span)
            verb, refs = self._last_verb
            words = f"I am {_gerund_said(verb, span.text)} {' and '.join(r.name for r in refs)}"
        else:
            fluents, words = self._state(inner, span, negative=False, use="condition")
            if negative:
                words = re.sub(r" (is|are|am) ", r" \1 not ", words, count=1)
        sign = "not " if negative else ""
        return [f"{sign}h({f},@T)" for f in fluents], words

    def _always(self, sem: Expression, span: Span, negative: bool, condition: Expression | None = None) -> None:
        fluents, phrase = self._state(sem, span, negative=negative, use="constraint")
        subject = self._last_subject
        if negative:
            bodies = [f"h({f},t)" for f in fluents]
            if subject.entities and subject.entities[0].const == ROBOT:
                words = phrase.split(" ", 2)[2]  # "I am in the bedroom" -> "in the bedroom"
                said = f"I will stay out of {words[3:]}" if words.startswith("in ") else f"I will never be {words}"
            else:
                said = f"I will never let {phrase.replace(' is ', ' be ', 1).replace(' are ', ' be ', 1)}"
        else:
            bodies = [f"not h({f},t)" for f in fluents]
            if subject.entities and subject.entities[0].const == ROBOT:
                said = f"I will always stay {phrase.split(' ', 2)[2]}"
            else:
                said = f"I will keep {_drop_copula(phrase)}"
        if condition is not None:
            bodies, said = self._conditional(bodies, said, condition, span)
        self._constraints(bodies, span, said)

    def _constraints(self, bodies: list[str], span: Span, phrase: str) -> None:
        self.clauses.append((span, phrase))
        for body in bodies:
            rule = f":- {body}."
            self.items.append(Item(CONSTRAINT, rule, span, constraint=Constraint(rule, span.text), paraphrase=phrase))

    def _check_body(self, body: str, span: Span) -> None:
        for kind, term in body_atoms(body):
            if _VAR.search(term):
                continue
            known = self.world.actions if kind == "occurs" else self.world.fluents
            if term not in known:
                raise MeaningError(
                    f'"{span.text}" would forbid {kind}({term},t), but {term} is not '
                    f"{'an action' if kind == 'occurs' else 'a fluent'} of {self.world.domain} (check {self._lex.path})",
                    span.text,
                )

    # --- facts -----------------------------------------------------------------------------------

    def _fact(self, sem: Expression, span: Span) -> None:
        """A state the user reports: it holds now, and what it excludes by the domain's state
        constraints does not (the nearest state of the domain that has it and the facts said
        before it in the command)."""
        if head(sem)[0] == "doing":  # "you are holding the pen": what the verb makes true
            fluents, _ = self._task_fluents(head(sem)[1][0], span)
            verb, refs = self._last_verb
            phrase = f"I am {_gerund_said(verb, span.text)} {' and '.join(r.name for r in refs)}"
        else:
            fluents, phrase = self._state(sem, span, negative=False, use="fact")
        told = [*self._told, *fluents]
        after = self.world.nearest(self.state, keep=told)
        if after is None:
            raise self._contradiction(fluents, span, phrase)
        removed, added = sorted(self.state - after), sorted(after - self.state - set(fluents))
        self.clauses.append((span, f"I note that {phrase}"))
        for f in fluents:
            self.items.append(Item(FACT, f"h({f},0).", span, fluent=f, paraphrase=f"I note that {phrase}",
                                   excludes=tuple(removed), implies=tuple(added)))
        self._told = told
        self._told_phrases += [(f, span.text) for f in fluents]
        self.state = set(after)

    def _contradiction(self, fluents: list[str], span: Span, phrase: str) -> MeaningError:
        rules = f"the state constraints of {self.world.domain}"
        if not self.world.together(fluents):
            return MeaningError(f'"{span.text}" cannot be: {", ".join(fluents)} cannot hold under {rules}', span.text)
        for f, said in self._told_phrases:
            if not self.world.together([f, *fluents]):
                return MeaningError(f'"{span.text}" contradicts "{said}": {", ".join(fluents)} and {f} cannot hold '
                                    f"together under {rules}", span.text, (said,))
        return MeaningError(f'"{span.text}" contradicts what you said before it, under {rules}', span.text)

    # --- states ----------------------------------------------------------------------------------

    def _state(self, sem: Expression, span: Span, negative: bool, use: str) -> tuple[list[str], str]:
        """The fluents of a state atom (``s_open(NP)``, ``loc_on(NP,NP)``) and its words."""
        name, args = head(sem)
        state = self._state_entry(name, span)
        errors: list[NLUError] = []
        results = []
        for sense in state.senses:
            try:
                refs: list[Ref] = []
                for np, t in zip(args, sense.args, strict=True):
                    refs.append(self.resolve(np, {t}, negative=negative, exclude=[e for r in refs for e in r.entities]))
            except _TypeClash as clash:
                errors.append(MeaningError(
                    f'"{span.text}": {self._state_words(state)} does not apply to {clash.ref.text} ({self._types_of(clash.ref)})'
                    + (f"; it applies to {self._sense_types(state)}" if state.senses else ""),
                    clash.ref.text,
                ))
                continue
            except NLUError as exc:
                errors.append(exc)
                continue
            results.append((sense, refs))
        if not results:
            raise best_error(errors)
        sense, refs = results[0]
        if not sense.fluent:
            raise MeaningError(
                f'"{span.text}" is not something that changes: I cannot use it as a {use}', span.text
            )
        if any(r.var for r in refs):
            raise MeaningError(f'"{span.text}": say which thing', span.text)
        fluents = []
        for combo in itertools.product(*(r.entities for r in refs)):
            consts = [e.const for e in combo]
            fluent = fill(sense.fluent, consts)
            if sense.where:  # "the book is in the bedroom": on it, at one of the bedroom's places
                options = [substitute(fluent, b) for b in self.world.lookup(fill(sense.where, consts))]
                held = [f for f in options if f in self.state]
                if use in ("fact", "goal") and len(options) != 1 and len(held) != 1:
                    raise MeaningError(f'"{span.text}": say where exactly ({_join(tuple(options), "or")})', span.text,
                                       tuple(options))
                fluent = held[0] if len(held) == 1 else options[0] if options else fluent
            fluents.append(self._check_fluent(fluent, span))
        self._last_subject = refs[0]
        subject = refs[0]
        pred = fill(sense.say or state.say or self._default_say(state), [r.name for r in refs])
        if subject.entities and subject.entities[0].const == ROBOT:
            phrase = f"I am {pred}"
        else:
            phrase = f"{subject.name} {'are' if subject.plural else 'is'} {pred}"
        return fluents, phrase

    def _state_entry(self, name: str, span: Span) -> State:
        if name.startswith("s_") and name[2:] in self._lex.states:
            return self._lex.states[name[2:]]
        if name.startswith("loc_") and name[4:] in self._lex.relations:
            return self._lex.relations[name[4:]]
        prep = PREPOSITIONS.get(name[4:], name[4:])
        known = [PREPOSITIONS[k] for k in self._lex.relations]
        raise MeaningError(
            f'"{span.text}": I do not know what "{prep}" means as a state here; I know {", ".join(known)}',
            prep, tuple(known),
        )

    def _default_say(self, state: State) -> str:
        return state.words[0] if state.words else f"{PREPOSITIONS[state.key]} {{1}}"

    def _state_words(self, state: State) -> str:
        return f'"{state.words[0]}"' if state.words else f'"{PREPOSITIONS[state.key]}"'

    def _sense_types(self, state: State) -> str:
        return " or ".join(sorted({" and ".join(s.args) for s in state.senses}))

    # --- reference -------------------------------------------------------------------------------

    def resolve(self, np: Expression, types: set[str] | None, negative: bool = False,
                exclude: list[Entity] | None = None, record: bool = True) -> Ref:
        """Resolve a noun phrase to things of ``types``.

        Raises:
            NoReferentError, AmbiguousReferenceError: the description fits nothing, or several.
            _TypeClash: it fits things, none of the wanted type.
        """
        name, args = head(np)
        if name == "group":
            a = self.resolve(args[0], types, negative, exclude, record=False)
            b = self.resolve(args[1], types, negative, exclude, record=False)
            ref = Ref(a.entities + [e for e in b.entities if e not in a.entities], True, text=f"{a.text} and {b.text}")
        elif name in ("the", "indef", "every"):
            ref = self._describe(name, args[0], types, negative)
        elif name == "pro_it":
            ref = self._pronoun(types, plural=False, exclude=exclude or [])
        elif name == "pro_them":
            ref = self._pronoun(types, plural=True, exclude=exclude or [])
        elif name == "anything":
            if not negative:
                raise MeaningError('"anything": say which thing', "anything")
            return Ref([], var=True, text="anything")
        elif name == "anything_but":
            if not negative:
                raise MeaningError('"anything except ...": say which thing', "anything")
            inner = self.resolve(args[0], types, record=False)
            return Ref([], var=True, text=f"anything except {inner.text}", but=list(inner.entities))
        elif name == "pro_there":
            ref = self._there(types, exclude or [])
        elif name == "you":
            ref = Ref([self.world.entities[ROBOT]], text="you")
        else:  # pragma: no cover
            raise MeaningError(f"I cannot resolve {np}")
        if types is not None and any(not (e.types & types) for e in ref.entities):
            fitted = self._fit(ref.entities, types)
            if fitted is None:
                raise _TypeClash(ref, types)
            ref = Ref(fitted, ref.plural, text=ref.text)
        if record and ref.entities and ref.entities[0].const != ROBOT:
            self.history.append(ref)
        return ref

    def _describe(self, det: str, pred: Expression, types: set[str] | None, negative: bool) -> Ref:
        text = self.description(det, pred)
        self._inner_errors = []
        things = [e for e in self.world.entities.values() if e.const != ROBOT]
        candidates = [e for e in things if self._holds(pred, e)]
        if not candidates:
            if self._inner_errors:
                raise best_error(self._inner_errors)
            nouns = _nouns(pred)
            similar = [e for e in things if nouns & self._words[e.const]]
            if similar:
                known = tuple(f"{e.name} ({self._where_is(e)})" if self._where_is(e) else e.name for e in similar)
                raise NoReferentError(f'there is no {text.split(" ", 1)[1]} here; I know {_join(known)}', text, known)
            known = tuple(e.name for e in things)
            raise NoReferentError(f'there is no {text.split(" ", 1)[1]} here; things here: {_join(known)}', text, known)
        typed = [e for e in candidates if types is None or e.types & types]
        if not typed and types is not None:  # "the popcorn" for the cup that holds it
            fitted = {c.const: c for e in candidates for c in (self._fit([e], types) or [])}
            typed = list(fitted.values())
        if not typed:
            raise _TypeClash(Ref(candidates[:1], text=text), types or set())
        if det == "every" or (det == "indef" and negative):
            return Ref(typed, plural=len(typed) > 1 or det == "every", text=text)
        if len(typed) > 1 and text in self.choices:  # the user said which one, when asked
            typed = [e for e in typed if e.const == self.choices[text]] or typed
        if len(typed) > 1:
            names = tuple(e.name for e in typed)
            noun = next(iter(sorted(_nouns(pred))), "n_thing")[2:].replace("_", " ")
            options, words, where = self._tell_apart(typed, noun)
            raise AmbiguousReferenceError(
                f'"{text}" is ambiguous: it could be {_join(names, "or")}; say which one', text, names,
                tuple(e.const for e in typed), options, words, noun, where,
            )
        return Ref(typed, text=text)

    def _pronoun(self, types: set[str] | None, plural: bool, exclude: list[Entity]) -> Ref:
        word = "them" if plural else "it"
        for ref in reversed(self.history):
            if ref.plural != plural:
                continue
            if any(e in exclude for e in ref.entities):
                continue
            if types is None or all(e.types & types for e in ref.entities):
                return Ref(list(ref.entities), plural, text=ref.text)
            fitted = self._fit(ref.entities, types) if types is not None else None
            if fitted is not None and not any(e in exclude for e in fitted):  # "it": the cup of the popcorn
                return Ref(fitted, plural, text=ref.text)
        if not plural:  # "it" for one of a group: the most recent single thing that fits
            for ref in reversed(self.history):
                fits = [e for e in ref.entities if e not in exclude and (types is None or e.types & types)]
                if len(fits) == 1 and not ref.plural:
                    return Ref(fits, text=ref.text)
        said = [r.text for r in self.history]
        raise NoReferentError(
            f'I do not know what "{word}" refers to' + (f" (I heard {_join(tuple(said))}, none fits)" if said else
                                                         "; name the thing first"),
            word, tuple(said),
        )

    def _fit(self, entities: list[Entity], types: set[str]) -> list[Entity] | None:
        """``entities`` as things of ``types``: each one that is of another type stands for the one
        thing the lexicon's ``[stands_for]`` maps it to (the popcorn for its cup); None if one cannot
        (or this reading takes words literally)."""
        if not self.coerce and any(not (e.types & types) for e in entities):
            return None
        out = []
        for e in entities:
            if e.types & types:
                out.append(e)
                continue
            found = []
            for source in sorted(e.types):
                for target, template in sorted(self._lex.stands_for.get(source, {}).items()):
                    if target not in types:
                        continue
                    for b in self.world.lookup(fill(template, [e.const])):
                        other = self.world.entities.get(b.get("X", ""))
                        if other is not None and target in other.types and other not in found:
                            found.append(other)
            if len(found) != 1:
                return None
            out.append(found[0])
        return out

    def _there(self, types: set[str] | None, exclude: list[Entity]) -> Ref:
        """"there", "inside": the thing named last (not the one being moved)."""
        for ref in reversed(self.history):
            if ref.var or any(e in exclude for e in ref.entities) or not ref.entities:
                continue
            return Ref(list(ref.entities), ref.plural, text=ref.text)
        raise NoReferentError('I do not know where "there" is; name the place', "there")

    def _holds(self, expr: Expression, entity: Entity, env: dict | None = None) -> bool:
        if isinstance(expr, LambdaExpression):
            return self._holds(expr.term, entity, {expr.variable: entity})
        env = env or {}
        if isinstance(expr, AndExpression):
            return self._holds(expr.first, entity, env) and self._holds(expr.second, entity, env)
        if isinstance(expr, OrExpression):
            return self._holds(expr.first, entity, env) or self._holds(expr.second, entity, env)
        if isinstance(expr, NegatedExpression):
            return not self._holds(expr.term, entity, env)
        name, args = head(expr)
        if not args:
            return False
        subject = env.get(getattr(args[0], "variable", None), entity)
        if name.startswith(("n_", "j_")):
            return name in self._words[subject.const]
        if name.startswith("s_"):
            state = self._lex.states.get(name[2:])
            return state is not None and any(
                s.args[0] in subject.types and (
                    (s.fluent and fill(s.fluent, [subject.const]) in self.state)
                    or any(self.world.static_holds(fill(st, [subject.const])) for st in s.static))
                for s in state.senses
            )
        if name.startswith("loc_"):
            relation = self._lex.relations.get(name[4:])
            if relation is None:
                self._inner_errors.append(self._unknown_relation(name))
                return False
            for sense in relation.senses:
                if sense.args[0] not in subject.types:
                    continue
                try:
                    inner = self.resolve(args[1], {sense.args[1]}, record=False)
                except _TypeClash:
                    continue
                except NLUError as exc:
                    self._inner_errors.append(exc)
                    continue
                if any(self._sense_holds(sense, [subject.const, e.const]) for e in inner.entities):
                    return True
            return False
        return False

    def _unknown_relation(self, name: str) -> MeaningError:
        prep = PREPOSITIONS.get(name[4:], name[4:])
        return MeaningError(f'I do not know what "{prep}" means for things here', prep)

    def _sense_holds(self, sense: StateSense, consts: list[str]) -> bool:
        if sense.fluent and sense.where:
            fluent = fill(sense.fluent, consts)
            return any(substitute(fluent, b) in self.state for b in self.world.lookup(fill(sense.where, consts)))
        if sense.fluent:
            return fill(sense.fluent, consts) in self.state
        return any(self.world.static_holds(fill(s, consts)) for s in sense.static)

    def _tell_apart(self, entities: list[Entity], noun: str) -> tuple[tuple[str, ...], tuple[frozenset[str], ...], str]:
        """Each of ``entities`` in words that tell it from the others ("the red one on the table"),
        and the words each can be named by (for reading an answer). What it looks like comes
        first (the lexicon's attributes the static facts or the percepts say of it: "red"), then
        the lexicon's adjectives, its states ("open"), and last the words of its constant
        (``spare_cup``: "spare"), which name it only when nothing else tells it apart; where it
        is (in the state the command is read in) follows when that tells it apart too; where
        they all are ("on the table", or "" when they are not all in one place) comes third."""
        def adjectives(e: Entity) -> list[str]:
            out = self.world.looks(e) + (list(e.thing.adjectives) if e.thing.declared else [])
            for state in self._lex.states.values():
                for s in state.senses:
                    if s.args[0] in e.types and (
                            (s.fluent and fill(s.fluent, [e.const]) in self.state)
                            or any(self.world.static_holds(fill(st, [e.const])) for st in s.static)):
                        out += [w for w in state.words if w not in out]
            return out + [w for w in e.thing.adjectives if w not in out]

        adjs = [adjectives(e) for e in entities]
        places = [self._where_is(e) for e in entities]
        names = [e.name for e in entities]
        options, words = [], []
        for e, a, place in zip(entities, adjs, places, strict=True):
            own = [w for w in a if sum(w in b for b in adjs) == 1]
            where = [place] if place and places.count(place) == 1 else []
            if own:  # "the red one on the table"
                options.append(" ".join(["the", own[0], "one", *where]))
            elif names.count(e.name) == 1:  # "the coffee on the dining table"
                options.append(" ".join([e.name, *where]))
            elif where:
                options.append(" ".join(["the one", *where]))
            else:
                options.append(e.name)
            said = {w for phrase in [*a, *e.thing.nouns, e.name, place] for w in phrase.split()}
            words.append(frozenset(said - {"the", "a", "an", "of", noun}))
        common = places[0] if places[0] and places.count(places[0]) == len(places) else ""
        return tuple(options), tuple(words), common

    def _where_is(self, entity: Entity) -> str:
        for rel in self._lex.relations.values():
            for sense in rel.senses:
                if not sense.fluent or sense.where or sense.args[0] not in entity.types:
                    continue
                for other in self.world.of_type(sense.args[1]):
                    if fill(sense.fluent, [entity.const, other.const]) in self.state:
                        return f"{PREPOSITIONS[rel.key]} {other.name}"
        return ""

    # --- words -----------------------------------------------------------------------------------

    def description(self, det: str, pred: Expression) -> str:
        """The words of a description, e.g. ``the red cup on the table``."""
        adjectives, nouns, mods = [], [], []

        for e in _conjuncts(pred):
            name, args = head(e)
            if name.startswith("n_"):
                nouns.append(_words(name))
            elif name.startswith("j_"):
                adjectives.append(_words(name))
            elif name.startswith("s_"):
                state = self._lex.states.get(name[2:])
                adjectives.append(state.words[0] if state else _words(name))
            elif name.startswith("loc_") and len(args) == 2:
                inner_name, inner_args = head(args[1])
                inner = self.description(inner_name, inner_args[0]) if inner_args else _pronoun_word(inner_name)
                mods.append(f"{PREPOSITIONS.get(name[4:], name[4:])} {inner}")
        article = {"the": "the", "indef": "a", "every": "every"}.get(det, "the")
        return " ".join([article, *adjectives, *nouns[:1], *mods])

    def _types_of(self, ref: Ref) -> str:
        types = sorted({t for e in ref.entities for t in e.types})
        return " and ".join(_a(t) for t in types) if types else "nothing"

    def _type_words(self, types: set[str]) -> str:
        return _join(tuple(e.name for t in sorted(types) for e in self.world.of_type(t)), "or")

    # --- sequencing ------------------------------------------------------------------------------

    def _subgoals(self) -> None:
        """A goal undone by a later goal must hold at some step, not at the end."""
        goals = [(i, it) for i, it in enumerate(self.items) if it.kind == GOAL]
        seen: set[str] = set()
        out = list(self.items)
        drop = set()
        for n, (i, item) in enumerate(goals):
            if item.fluent in seen:
                drop.add(i)
                continue
            seen.add(item.fluent)
            later = [g for _, g in goals[n + 1:] if g.fluent != item.fluent]
            if any(not self.world.together([item.fluent, g.fluent]) for g in later):
                out[i] = _reached_item(item.fluent, item.span, item.paraphrase)
        self.items = [it for i, it in enumerate(out) if i not in drop]


def _flatten(sem: Expression, first: int = 0) -> list[tuple[Expression, int]]:
    """The clauses of a command in the order they are to be done, each with its place among the
    clauses as written: ``after(A, B)`` ("do A after you do B", "once you did B, do A") is B, then A."""
    name, args = head(sem)
    if name in ("seq", "after"):
        a = _flatten(args[0], first)
        b = _flatten(args[1], first + len(a))
        if name == "after":
            # the written order of the two parts: a's clause comes first unless the "after" part leads
            return b + a
        return a + b
    return [(sem, first)]


def _slug(word: str) -> str:
    return re.sub(r"[^a-z0-9]+", "_", word).strip("_")


def _conjuncts(e: Expression):
    """The atomic conjuncts of a description's body (lambda and "&" taken apart)."""
    if isinstance(e, LambdaExpression):
        yield from _conjuncts(e.term)
    elif isinstance(e, AndExpression):
        yield from _conjuncts(e.first)
        yield from _conjuncts(e.second)
    else:
        yield e


def _nouns(pred: Expression) -> set[str]:
    return {name for name, _ in map(head, _conjuncts(pred)) if name.startswith("n_")}


def _pronoun_word(name: str) -> str:
    return {"pro_it": "it", "pro_them": "them", "anything": "anything", "you": "you"}.get(name, name)


def _join(names: tuple[str, ...], conj: str = "and") -> str:
    names = tuple(dict.fromkeys(names))
    if len(names) <= 1:
        return "".join(names)
    return ", ".join(names[:-1]) + f" {conj} " + names[-1]


def _a(word: str) -> str:
    return f"{'an' if word[:1] in 'aeiou' else 'a'} {word}"


def _said(words: list[str], text: str) -> str:
    """The word of ``words`` that the user said in ``text`` (else the first)."""
    for w in words:
        if re.search(rf"\b{re.escape(w)}\b", text.lower()):
            return w
    return words[0]


def _gerund_said(verb: Verb, text: str) -> str:
    """The -ing form of ``verb`` the user said in ``text`` ("holding"), else its first."""
    from kejia_bt.nlu.lexicon import gerund

    forms = verb.gerunds or [gerund(w) for w in verb.words]
    for g in forms:
        if re.search(rf"\b{re.escape(g)}\b", text.lower()):
            return g
    return forms[0]


def _reached_item(f: str, span: Span, phrase: str) -> Item:
    """A goal that must hold at some step before the end (not necessarily at the end)."""
    rule = f":- query(t), not h({f},S) : S = 0..t-1."
    return Item(CONSTRAINT, rule, span, fluent=f, constraint=Constraint(rule, span.text), paraphrase=phrase, subgoal=True)


def _drop_copula(phrase: str) -> str:
    return re.sub(r" (is|are) ", " ", phrase, count=1)
