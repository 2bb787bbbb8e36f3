"""``kejia check``: does a domain follow the contract of ``domains/README.md``?

Static checks read the parsed program (every declared action has conditions and effects, every
fluent has an inertia rule, observable fluents are fluents, the goal rule exists); semantic
checks run the planner (the instance solves; along its plan every fluent persists when no
action occurs, so inertia is not only written but right).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import clingo.ast as ast

from kejia_bt.errors import KejiaError
from kejia_bt.planning.plan import Plan
from kejia_bt.planning.planner import NoFluentsError, Planner
from kejia_bt.planning.program import location, parse_file


@dataclass
class CheckReport:
    """What ``kejia check`` found. ``problems`` are located one-line messages."""

    domain: Path
    instance: Path | None
    problems: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    summary: str = ""

    @property
    def ok(self) -> bool:
        return not self.problems


def _signature(term: ast.AST) -> tuple[str, int] | None:
    if term.ast_type == ast.ASTType.Function:
        return term.name, len(term.arguments)
    if term.ast_type == ast.ASTType.SymbolicTerm and term.symbol.type.name == "Function":
        return term.symbol.name, len(term.symbol.arguments)
    return None


def _atom(lit: ast.AST, name: str) -> list[ast.AST] | None:
    """Arguments of ``name(...)`` when ``lit`` is a (positive or negated) literal of it."""
    if lit.ast_type != ast.ASTType.Literal or lit.atom.ast_type != ast.ASTType.SymbolicAtom:
        return None
    term = lit.atom.symbol
    if term.ast_type == ast.ASTType.Function and term.name == name:
        return list(term.arguments)
    return None


def _is_previous_step(term: ast.AST) -> bool:
    return term.ast_type == ast.ASTType.BinaryOperation and str(term) in ("(t-1)", "t-1")


@dataclass
class _Rules:
    """The facts about a domain program that the contract is checked against."""

    effects: set[tuple[str, int]] = field(default_factory=set)  # actions with an effect rule
    conditions: set[tuple[str, int]] = field(default_factory=set)  # actions with a condition
    inertia: set[tuple[str, int]] = field(default_factory=set)  # fluents with an inertia rule
    generic_inertia: bool = False
    declared: dict[tuple[str, tuple[str, int]], str] = field(default_factory=dict)  # (kind, sig) -> loc
    goal_rule: bool = False


def _read_rules(statements: list[ast.AST]) -> _Rules:
    rules = _Rules()
    part = "base"
    for stm in statements:
        if stm.ast_type == ast.ASTType.Program:
            part = stm.name
            continue
        if stm.ast_type != ast.ASTType.Rule:
            continue
        head, body = stm.head, stm.body
        for kind in ("action", "fluent", "observable"):
            args = _atom(head, kind) if head.ast_type == ast.ASTType.Literal else None
            if args and (sig := _signature(args[0])):
                rules.declared.setdefault((kind, sig), location(stm))
        positive = [b for b in body if b.ast_type == ast.ASTType.Literal and b.sign == ast.Sign.NoSign]
        occurs = [sig for b in positive if (a := _atom(b, "occurs")) and (sig := _signature(a[0]))]
        is_constraint = head.ast_type == ast.ASTType.Literal and head.atom.ast_type == ast.ASTType.BooleanConstant
        if is_constraint:
            rules.conditions.update(occurs)
            if part == "check" and any(_atom(b, "goal") for b in positive):
                rules.goal_rule = True
            continue
        head_args = _atom(head, "h") if head.ast_type == ast.ASTType.Literal else None
        if not head_args:
            continue
        rules.effects.update(occurs)
        for b in positive:
            prev = _atom(b, "h")
            if not prev or len(prev) != 2 or not _is_previous_step(prev[1]):
                continue
            if head_args[0].ast_type == ast.ASTType.Variable and str(prev[0]) == str(head_args[0]):
                rules.generic_inertia = True
            elif (sig := _signature(head_args[0])) and sig == _signature(prev[0]):
                rules.inertia.add(sig)
    return rules


def _sig_of(text: str) -> tuple[str, int]:
    import clingo

    sym = clingo.parse_term(text)
    return sym.name, len(sym.arguments)


def check(domain: str | Path, instance: str | Path | None = None, *, strict: bool = False) -> CheckReport:
    """Check ``domain`` (and ``instance``, which must solve) against the domain contract.

    Returns a report; a file that does not parse is a problem in the report, not an exception.
    Without an instance, a domain whose fluents come from an instance's objects (the shipped
    ones) gets the static checks only, on the actions and fluents its rules declare.
    """
    domain = Path(domain)
    report = CheckReport(domain, Path(instance) if instance else None)
    planner: Planner | None = None
    try:
        statements = parse_file(domain)
        planner = Planner(domain, instance, strict=strict)
    except NoFluentsError as exc:
        if instance is not None:
            report.problems.append(str(exc))
            return report
    except KejiaError as exc:
        report.problems.append(str(exc))
        return report
    report.warnings = planner.warnings if planner else []
    rules = _read_rules(statements)
    top = f"{domain}:1:1"

    def where(kind: str, sig: tuple[str, int]) -> str:
        return rules.declared.get((kind, sig), top)

    if planner is None:  # no instance, and the domain makes no fluent without one
        action_sigs = sorted(sig for kind, sig in rules.declared if kind == "action")
        fluent_sigs = sorted(sig for kind, sig in rules.declared if kind == "fluent")
        if not fluent_sigs:
            report.problems.append(f"{top}: no fluent/1 is declared (a rule 'fluent(F) :- ...')")
    else:
        action_sigs = sorted({_sig_of(a) for a in planner.actions})
        fluent_sigs = sorted({_sig_of(f) for f in planner.fluents})
    if not action_sigs:
        report.problems.append(f"{top}: no action/1 is declared (with this instance)")
    for sig in action_sigs:
        name = f"{sig[0]}/{sig[1]}"
        if sig not in rules.conditions:
            report.problems.append(f"{where('action', sig)}: action {name} has no conditions (a constraint ':- occurs({sig[0]}(...),t), ...')")
        if sig not in rules.effects:
            report.problems.append(f"{where('action', sig)}: action {name} has no effects (a rule 'h(F,t) :- occurs({sig[0]}(...),t), ...')")
    if not rules.generic_inertia:
        for sig in fluent_sigs:
            if sig not in rules.inertia:
                report.problems.append(
                    f"{where('fluent', sig)}: fluent {sig[0]}/{sig[1]} has no inertia rule "
                    f"('h({sig[0]}(...),t) :- h({sig[0]}(...),t-1), not ...')"
                )
    for fluent in sorted(planner.observable - planner.fluents) if planner else ():
        report.problems.append(f"{where('observable', _sig_of(fluent))}: observable {fluent} is not a fluent")
    if not rules.goal_rule:
        report.problems.append(f"{top}: no goal rule in '#program check(t).' (':- query(t), goal(F), not h(F,t).')")

    if planner is not None and instance is not None and not report.problems and not planner.goals:
        report.problems.append(f"{instance}:1:1: the instance has no goal(F). fact: there is nothing to solve")
    if planner is not None and instance is not None and not report.problems:
        try:
            result = planner.plan()
        except KejiaError as exc:  # an inconsistent initial state, a grounding limit
            report.problems.append(str(exc))
            return report
        if not isinstance(result, Plan):
            goals = [word.partition(" ")[2] for word in result.core if word.startswith("goal ")]
            report.problems.append(f"{planner.goal_location(goals)}: the instance does not solve: {result.explanation}")
        else:
            for i, state in enumerate(result.states):
                after = planner.apply(state, None)
                if after is None:
                    report.problems.append(f"{instance}: state s{i} of the plan breaks the integrity rules when no action occurs")
                    break
                lost, gained = state.diff(after)
                if lost or gained:
                    change = ", ".join([*(f"{f} is lost" for f in sorted(lost)), *(f"{f} appears" for f in sorted(gained))])
                    report.problems.append(f"{instance}: with no action after step {i}: {change} (inertia is not right)")
                    break
            report.summary = f"{len(action_sigs)} actions, {len(fluent_sigs)} fluent kinds; the instance solves in {len(result)} steps"
    elif not report.problems:
        report.summary = f"{len(action_sigs)} actions, {len(fluent_sigs)} fluent kinds"
        if planner is None:
            report.summary += " (static checks: give an instance to ground and solve it)"
    return report
