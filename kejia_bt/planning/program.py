"""Reading ASP files: located syntax errors, instance splitting, user-constraint rewriting.

clingo's exception on a bad file says only "parsing failed"; the located text
(``file:line:col: error: ...``) reaches the logger callback, so every parse here captures it.

Before clingo sees a file, :func:`scan` reads it the way clingo's lexer does (comments, strings,
directives) and refuses, with ``file:line:col``, what would crash clingo or read what was not
asked for: text that is not UTF-8 or has NUL characters (a byte order mark is dropped), characters
outside ASCII anywhere but in strings and comments (clingo's messages about them are not UTF-8),
terms nested deeper than :data:`MAX_NESTING` (clingo's parser overflows its stack at about
20,000), ``#script`` (a domain is plain ASP) and ``#include`` of anything but a file under the
including file's folder (its subfolders included; ``<incmode>`` is a no-op here). An included file
starts in ``#program base.``, and the including file goes on in the part it was in. Text that is
not a file (a user constraint, facts from dialogue) may include nothing.
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import clingo
import clingo.ast as ast

from kejia_bt.errors import DomainError, quoted
from kejia_bt.inputs import BOM, decode, file_problem, read_bytes
from kejia_bt.planning.lexical import MAX_NESTING, Include, scan
from kejia_bt.planning.plan import Constraint

__all__ = ["MAX_NESTING", "Include", "scan"]  # (the lexical check, re-exported)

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


_CLINGO_AT = re.compile(r"^(?P<file>.*?):(?P<line>\d+):(?P<col>\d+)(?:-\d+)?(?::\d+(?:-\d+)?)?: (?:error: )?(?P<what>.*)$")


def located_message(message: str) -> str:
    """A clingo message as ``file:line:col: what`` (its column ranges and "error:" dropped)."""
    return _relocated(message, "<string>")


_ANY_INCLUDE = re.compile(r"#include(?!\s*<incmode>)")


def _relocated(message: str, where: str) -> str:
    """A clingo message as ``file:line:col: what`` (a message about ``<string>`` located at
    ``where`` instead; clingo's column ranges and "error:" dropped)."""
    m = _CLINGO_AT.match(message)
    if not m:
        return message
    file = where if m.group("file") == "<string>" else m.group("file")
    return f"{file}:{m.group('line')}:{m.group('col')}: {m.group('what')}"


def _parse(parse: Callable[..., None], where: str) -> list[ast.AST]:
    log = MessageLog()
    statements: list[ast.AST] = []
    try:
        parse(statements.append, log)
    except RuntimeError as exc:
        detail = log.errors[0] if log.errors else f"{where}: {exc}"
        raise DomainError(_relocated(detail, where)) from None
    if log.errors:
        raise DomainError(_relocated(log.errors[0], where))
    return statements


# --- parsing --------------------------------------------------------------------------------------


def _located_at(node: ast.AST, filename: str) -> ast.AST:
    """``node`` with every location in it naming ``filename`` (parse_string calls them ``<string>``)."""
    changes: dict[str, Any] = {}
    for key in node.keys():
        value = getattr(node, key)
        if key == "location":
            b, e = value.begin, value.end
            changes[key] = ast.Location(ast.Position(filename, b.line, b.column), ast.Position(filename, e.line, e.column))
        elif isinstance(value, ast.AST):
            changes[key] = _located_at(value, filename)
        elif isinstance(value, ast.ASTSequence):
            changes[key] = [_located_at(v, filename) if isinstance(v, ast.AST) else v for v in value]
    return node.update(**changes)


def _blank(text: str, includes: Sequence[Include]) -> str:
    """``text`` with the include directives written over by spaces (lines and columns stay)."""
    parts, last = [], 0
    for inc in includes:
        parts += [text[last : inc.start], re.sub(r"[^\n]", " ", text[inc.start : inc.end])]
        last = inc.end
    return "".join(parts) + text[last:]


class Statements(list):
    """The statements of a file, with ``digest``: a hash of its bytes and of the files it includes."""

    digest: str = ""


def _statements(items: Iterable[ast.AST], digest: str) -> Statements:
    out = Statements(items)
    out.digest = digest
    return out


def parse_file(path: str | Path, *, _included: set[Path] | None = None) -> Statements:
    """Parse one ASP file (and the files it includes) into AST statements.

    Raises:
        DomainError: ``file:line:col: message`` for a syntax error, text that is not UTF-8, an
            ``#include`` outside the file's folder (see the module's docstring); ``file: ...``
            for a file that is missing, a folder or not a regular file.
    """
    path = Path(path)
    data = read_bytes(path, "file", DomainError)
    digest = hashlib.sha256(data).hexdigest()
    cached = _PARSED.get((str(path), digest))
    if cached is not None:  # (a file without includes, read before in this process; a copy: callers
        return _statements(cached, digest)  # may extend the list they get)
    text = decode(data, str(path), DomainError)
    includes = scan(text, str(path))
    files = [inc for inc in includes if not inc.builtin]
    for inc in includes:
        if inc.builtin and inc.target != "incmode":
            raise DomainError(f"{path}:{inc.line}:{inc.column}: #include <{inc.target}>: the only built-in "
                              "program is <incmode>")
    where = str(path)
    if not files and not data.startswith(BOM.encode()):
        # clingo reads the file itself (the scan found nothing it would include)
        statements = _parse(lambda cb, log: ast.parse_files([where], cb, logger=log), where)
        if _ANY_INCLUDE.search(text):  # (in a comment or string, say): make sure nothing else was read
            strays = {s.location.begin.filename for s in statements} - {where}
            if strays:
                raise DomainError(f"{path}: clingo read {sorted(strays)[0]} as well, which was not asked for")
        return _remember(path, digest, _statements(statements, digest))
    statements = [_located_at(s, where) for s in _parse(
        lambda cb, log: ast.parse_string(_blank(text, files), cb, logger=log), where)]
    if not files:
        return _remember(path, digest, _statements(statements, digest))
    seen = _included if _included is not None else set()
    seen.add(path.resolve())
    out: list[ast.AST] = []
    rest = iter(statements)
    pending = next(rest, None)
    part: ast.AST | None = None  # the #program part the including file is in
    digests = [digest]
    for inc in files:
        while pending is not None and (pending.location.begin.line, pending.location.begin.column) < (inc.line, inc.column):
            if pending.ast_type == ast.ASTType.Program:
                part = pending
            out.append(pending)
            pending = next(rest, None)
        included = _included_file(path, inc, seen)
        out += included
        digests.append(getattr(included, "digest", ""))
        if part is not None:
            out.append(part)
    while pending is not None:
        out.append(pending)
        pending = next(rest, None)
    return _statements(out, hashlib.sha256(" ".join(digests).encode()).hexdigest())


_PARSED: dict[tuple[str, str], Statements] = {}
"""Files without includes parsed in this process, by path and digest (the AST nodes are shared;
each caller gets its own list)."""


def _remember(path: Path, digest: str, statements: Statements) -> Statements:
    if len(_PARSED) > 256:
        _PARSED.clear()
    _PARSED[(str(path), digest)] = _statements(statements, digest)
    return statements


def _included_file(path: Path, inc: Include, seen: set[Path]) -> Statements:
    """The statements of a file an ``#include`` names, if it lies under the including file's folder."""
    at = f"{path}:{inc.line}:{inc.column}: #include {quoted(inc.target)}"
    folder = path.parent.resolve()
    target = path.parent / inc.target
    try:
        resolved = target.resolve()
    except (OSError, RuntimeError):
        raise DomainError(f"{at}: cannot resolve the path") from None
    if not resolved.is_relative_to(folder):
        raise DomainError(f"{at}: only files under {path.parent}/ (the including file's folder) may be included")
    problem = file_problem(target)
    if problem:
        raise DomainError(f"{at}: {problem.partition(': ')[2]}")
    if resolved in seen:
        return _statements([], "")  # included already (as clingo does)
    seen.add(resolved)
    return parse_file(target, _included=seen)


def parse_text(text: str, where: str = "<string>") -> list[ast.AST]:
    """Parse ASP text that is not a file (it may include nothing); errors are located at
    ``where`` (``where:line:col: ...``)."""
    scan(text, where, includes=False)
    return _parse(lambda cb, log: ast.parse_string(text, cb, logger=log), where)


def location(node: ast.AST) -> str:
    """``file:line:col`` of an AST node."""
    begin = node.location.begin
    return f"{begin.filename}:{begin.line}:{begin.column}"


# --- instances ----------------------------------------------------------------------------------


def _fact(rule: ast.AST) -> tuple[str, list[ast.AST]] | None:
    """``(name, arguments)`` of a bodiless ``h(...)`` or ``goal(...)`` fact, else None."""
    if rule.ast_type != ast.ASTType.Rule or len(rule.body) != 0:
        return None
    head = rule.head
    if head.ast_type != ast.ASTType.Literal or head.sign != ast.Sign.NoSign:
        return None
    atom = head.atom
    if atom.ast_type != ast.ASTType.SymbolicAtom:
        return None
    term = atom.symbol
    if term.ast_type != ast.ASTType.Function or term.name not in ("h", "goal"):
        return None
    return term.name, list(term.arguments)


def _term(term: ast.AST, stm: ast.AST) -> str:
    """The canonical text of a ground term of a fact (its arithmetic evaluated)."""
    try:
        return str(clingo.parse_term(str(term)))
    except (RuntimeError, UnicodeError):
        raise DomainError(f"{location(stm)}: {quoted(str(term))} is not a ground term (undefined arithmetic?)") from None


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
        fact = _fact(stm)
        if fact is None:
            inst.static.append(stm)
            continue
        name, args = fact
        if name == "h" and len(args) == 2 and _is_ground(args[0]) and str(args[1]) == "0":
            inst.initial[_term(args[0], stm)] = location(stm)
        elif name == "goal" and len(args) == 1 and _is_ground(args[0]):
            inst.goals[_term(args[0], stm)] = location(stm)
        elif (name, len(args)) in (("h", 2), ("goal", 1)):
            raise DomainError(f"{location(stm)}: {quoted(str(stm))}: the initial state (h(F,0).) and the goals "
                              "(goal(F).) are ground facts: no variables, and h/2 only at time 0")
        else:
            inst.static.append(stm)
    return inst


# --- user constraints -----------------------------------------------------------------------------


class _StepVariable(ast.Transformer):
    """Read the variable ``T`` of a user constraint as the step parameter ``t``."""

    def visit_Variable(self, node: ast.AST) -> ast.AST:
        if node.name == "T":
            return ast.Function(node.location, "t", [], 0)
        return node


def constraint_rules(rule: str, where: str) -> list[ast.AST]:
    """The integrity constraints of one user constraint's text, parsed and checked.

    ``where`` names it in messages (``--constraint ':- ...'``, a tree's node, a sentence).

    Raises:
        DomainError: it does not parse, includes or scripts anything, or has a statement that is
            not an integrity constraint (``:- body.``): a rule with a head (``a :- b.``), a fact, a
            choice, a directive (``#const``, ``#show``, ``#program`` ...).
    """
    text = rule.strip()
    if not text.endswith("."):
        text += "."
    statements = [] if text == "." else [
        s for s in parse_text(text, where) if s.ast_type not in (ast.ASTType.Program, ast.ASTType.Comment)]
    if not statements:
        raise DomainError(f"{where}: empty constraint (write ':- BODY.', e.g. ':- occurs(open(oven),t).')")
    for stm in statements:
        if stm.ast_type != ast.ASTType.Rule:
            directive = str(stm).split(None, 1)[0] if str(stm).startswith("#") else stm.ast_type.name
            raise DomainError(f"{where}: a constraint is ':- BODY.', not a {quoted(directive)} directive")
        head = stm.head
        if not (head.ast_type == ast.ASTType.Literal and head.atom.ast_type == ast.ASTType.BooleanConstant
                and not head.atom.value and head.sign == ast.Sign.NoSign):
            raise DomainError(f"{where}: not a constraint: {quoted(str(stm))} has a head; a constraint is "
                              "':- BODY.' (what must not happen)")
        if not stm.body:
            raise DomainError(f"{where}: ':- .' forbids everything: give the body of the constraint")
    return statements


def constraint_where(constraint: Constraint) -> str:
    """How messages name a user constraint: ``constraint ':- occurs(open(oven),t).'``, after
    where it was given (``--constraint ':- ...'``, ``tree.xml:4: /Main/Plan: constraint ...``)."""
    if constraint.origin.startswith("--"):
        return f"{constraint.origin} {quoted(constraint.rule)}"
    where = f"constraint {quoted(constraint.name)}"
    return f"{constraint.origin}: {where}" if constraint.origin else where


def constraint_statements(constraint: Constraint, guard: str, where: str | None = None) -> list[ast.AST]:
    """The statements of one user constraint, rewritten for the step part.

    Each rule gets two more body literals: ``guard`` (an external the planner sets, so the
    constraint can be switched off or assumed, which gives unsat cores over constraints) and
    ``not kejia_off(t)`` (so it does not bind the idle steps past the horizon being tried).

    Raises:
        DomainError: the text is not integrity constraints (:func:`constraint_rules`).
    """
    statements = constraint_rules(constraint.rule, where or constraint_where(constraint))
    loc = statements[0].location
    guard_lit = ast.Literal(loc, ast.Sign.NoSign, ast.SymbolicAtom(ast.Function(loc, guard, [], 0)))
    off = ast.Function(loc, "kejia_off", [ast.Function(loc, "t", [], 0)], 0)
    off_lit = ast.Literal(loc, ast.Sign.Negation, ast.SymbolicAtom(off))
    out = []
    for stm in statements:
        stm = _StepVariable()(stm)
        out.append(stm.update(body=[*stm.body, guard_lit, off_lit]))
    return out


def add_statements(ctl: clingo.Control, statements: Sequence[ast.AST]) -> None:
    with ast.ProgramBuilder(ctl) as builder:
        for stm in statements:
            builder.add(stm)
