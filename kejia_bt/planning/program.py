"""Reading ASP files: located syntax errors, instance splitting, user-constraint rewriting.

clingo's exception on a bad file says only "parsing failed"; the located text
(``file:line:col: error: ...``) reaches the logger callback, so every parse here captures it.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import clingo
import clingo.ast as ast

from kejia_bt.errors import DomainError
from kejia_bt.planning.plan import Constraint

# clingo names the step parameter of `#program step(t).` "#Inc0" in its messages.
_INC = re.compile(r"#Inc\d+")


def tidy_message(text: str) -> str:
    """clingo's message on one line, with its internal names replaced by the user's."""
    lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
    return _INC.sub("t", " ".join(lines))


class MessageLog:
    """A clingo logger that keeps every message, split into errors and warnings."""

    def __init__(self) -> None:
        self.errors: list[str] = []
        self.warnings: list[str] = []

    def __call__(self, code: clingo.MessageCode, message: str) -> None:
        text = tidy_message(message)
        if text.startswith("<block>:"):  # the planner's own program (its global #show)
            return
        if code == clingo.MessageCode.RuntimeError or ": error:" in text:
            self.errors.append(text)
        else:
            self.warnings.append(text)


def _parse(parse: Callable[..., None], where: str) -> list[ast.AST]:
    log = MessageLog()
    statements: list[ast.AST] = []
    try:
        parse(statements.append, log)
    except RuntimeError as exc:
        detail = log.errors[0] if log.errors else f"{where}: {exc}"
        raise DomainError(detail) from None
    if log.errors:
        raise DomainError(log.errors[0])
    return statements


def parse_file(path: str | Path) -> list[ast.AST]:
    """Parse one ASP file into AST statements.

    Raises:
        DomainError: ``file:line:col: error: message`` for a syntax error or a missing file.
    """
    path = Path(path)
    if not path.is_file():
        raise DomainError(f"{path}: no such file")
    return _parse(lambda cb, log: ast.parse_files([str(path)], cb, logger=log), str(path))


def parse_text(text: str, where: str = "<string>") -> list[ast.AST]:
    """Parse ASP text; errors are located at ``where`` (``where:line:col: ...``)."""
    try:
        return _parse(lambda cb, log: ast.parse_string(text, cb, logger=log), where)
    except DomainError as exc:
        message = str(exc)
        if message.startswith("<string>:"):
            message = where + message[len("<string>") :]
        raise DomainError(message) from None


def location(node: ast.AST) -> str:
    """``file:line:col`` of an AST node."""
    begin = node.location.begin
    return f"{begin.filename}:{begin.line}:{begin.column}"


# --- instances ----------------------------------------------------------------------------------


def _ground_fact(rule: ast.AST, name: str, arity: int) -> list[ast.AST] | None:
    """Arguments of a bodiless ``name(...)`` fact, else None."""
    if rule.ast_type != ast.ASTType.Rule or len(rule.body) != 0:
        return None
    head = rule.head
    if head.ast_type != ast.ASTType.Literal or head.sign != ast.Sign.NoSign:
        return None
    atom = head.atom
    if atom.ast_type != ast.ASTType.SymbolicAtom:
        return None
    term = atom.symbol
    if term.ast_type != ast.ASTType.Function or term.name != name or len(term.arguments) != arity:
        return None
    return list(term.arguments)


def _is_ground(term: ast.AST) -> bool:
    found = []

    class _Vars(ast.Transformer):
        def visit_Variable(self, node: ast.AST) -> ast.AST:
            found.append(node)
            return node

    _Vars()(term)
    return not found


@dataclass
class Instance:
    """An instance file split the way the planner needs it.

    Attributes:
        static: statements that stay fixed (objects, places, types).
        initial: fluents of its ``h(F,0).`` facts, with where each was written.
        goals: fluents of its ``goal(F).`` facts.
    """

    static: list[ast.AST] = field(default_factory=list)
    initial: dict[str, str] = field(default_factory=dict)
    goals: dict[str, str] = field(default_factory=dict)


def split_instance(statements: Iterable[ast.AST]) -> Instance:
    """Take the initial state (``h(F,0).``) and goals (``goal(F).``) out of an instance.

    The planner supplies both through externals, so that one grounded program serves every
    replan; the rest of the instance is static.
    """
    inst = Instance()
    for stm in statements:
        args = _ground_fact(stm, "h", 2)
        if args is not None and _is_ground(args[0]) and str(args[1]) == "0":
            inst.initial[str(clingo.parse_term(str(args[0])))] = location(stm)
            continue
        args = _ground_fact(stm, "goal", 1)
        if args is not None and _is_ground(args[0]):
            inst.goals[str(clingo.parse_term(str(args[0])))] = location(stm)
            continue
        inst.static.append(stm)
    return inst


# --- user constraints -----------------------------------------------------------------------------


class _StepVariable(ast.Transformer):
    """Read the variable ``T`` of a user constraint as the step parameter ``t``."""

    def visit_Variable(self, node: ast.AST) -> ast.AST:
        if node.name == "T":
            return ast.Function(node.location, "t", [], 0)
        return node


def constraint_statements(constraint: Constraint, guard: str) -> list[ast.AST]:
    """The statements of one user constraint, rewritten for the step part.

    Each rule gets two more body literals: ``guard`` (an external the planner sets, so the
    constraint can be switched off or assumed, which gives unsat cores over constraints) and
    ``not kejia_off(t)`` (so it does not bind the idle steps past the horizon being tried).

    Raises:
        DomainError: the rule does not parse, or is not a rule.
    """
    text = constraint.rule.strip()
    if not text.endswith("."):
        text += "."
    where = f"constraint {constraint.name!r}"
    statements = [s for s in parse_text(text, where) if s.ast_type != ast.ASTType.Program]
    if not statements:
        raise DomainError(f"{where}: empty constraint")
    loc = statements[0].location
    guard_lit = ast.Literal(loc, ast.Sign.NoSign, ast.SymbolicAtom(ast.Function(loc, guard, [], 0)))
    off = ast.Function(loc, "kejia_off", [ast.Function(loc, "t", [], 0)], 0)
    off_lit = ast.Literal(loc, ast.Sign.Negation, ast.SymbolicAtom(off))
    out = []
    for stm in statements:
        if stm.ast_type != ast.ASTType.Rule:
            raise DomainError(f"{where}: only rules are allowed, not {stm.ast_type.name}")
        stm = _StepVariable()(stm)
        out.append(stm.update(body=[*stm.body, guard_lit, off_lit]))
    return out


def add_statements(ctl: clingo.Control, statements: Sequence[ast.AST]) -> None:
    with ast.ProgramBuilder(ctl) as builder:
        for stm in statements:
            builder.add(stm)
