"""The lexical check of ASP text, before clingo reads it (see :mod:`kejia_bt.planning.program`).

It reads text the way clingo's lexer does (comments, nested block comments, strings, directives)
and refuses, with ``where:line:col``, what would crash clingo or read what was not asked for.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from kejia_bt.errors import DomainError
from kejia_bt.inputs import line_col

MAX_NESTING = 100
"""The deepest a term may nest (brackets and chained operators, ``f(g(X+1+1))`` is 4)."""

MAX_INTEGER = 2**31 - 1
"""clingo's largest integer (larger literals wrap around silently)."""


_HIDDEN = re.compile(r'%\*|%[^\n]*|"(?:\\.|[^"\\\n])*"?')  # comments and strings
_BLOCK_EDGE = re.compile(r"%\*|\*%")
_ESCAPE = re.compile(r"\\(.?)", re.DOTALL)
_CONTROL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f]")
_WIDE = re.compile(r"[^\x00-\x7f]")
_DIRECTIVE = re.compile(r"#(?:script|include)(?![A-Za-z0-9_'])")
_NUMBER = re.compile(r"(?<![A-Za-z0-9_'])\d{10,}(?![A-Za-z0-9_'])")
_STATEMENT_END = re.compile(r"(?<!\.)\.(?!\.)")
_NESTER = re.compile(r"\*\*|[-+*/\\^?&~|@(\[{]|\.\.")
_NEST_TOKEN = re.compile(r"(?P<sep>:-|[,;:]|[<>=!]=?)|(?P<open>[(\[{])|(?P<close>[)\]}])|(?P<op>\*\*|\.\.|[-+*/\\^?&~|@])")
_GAP = re.compile(r"(?:\s+|%\*(?:(?!\*%).)*\*%|%(?!\*)[^\n]*)*", re.DOTALL)  # whitespace and comments
_INCLUDE_TARGET = re.compile(r'"(?P<file>(?:\\.|[^"\\\n])*)"|<(?P<name>[A-Za-z_][A-Za-z0-9_]*)>')


@dataclass(frozen=True)
class Include:
    """An ``#include`` directive: its target, and where it is in the text (``start:end``)."""

    target: str
    builtin: bool  # <name>
    start: int
    end: int
    line: int
    column: int


def _code(text: str, fail) -> str:
    """``text`` with its comments and strings written over by spaces (offsets stay), after
    checking the strings for control characters."""
    parts: list[str] = []
    last = pos = 0
    while True:
        m = _HIDDEN.search(text, pos)
        if m is None:
            break
        start, end = m.start(), m.end()
        if m.group() == "%*":  # clingo's block comments nest
            depth = 1
            while depth:
                edge = _BLOCK_EDGE.search(text, end)
                if edge is None:  # (clingo's lexer would go on byte by byte, and its messages
                    raise fail(start, "a block comment '%*' is not closed (by '*%')")  # crash on UTF-8)
                depth += 1 if edge.group() == "%*" else -1
                end = edge.end()
        elif m.group().startswith('"'):
            string = m.group()
            if len(string) < 2 or not string.endswith('"') or string.endswith('\\"') and not _closed(string):
                raise fail(start, "a string is not closed (a '\"' is missing before the end of the line)")
            bad = _CONTROL.search(string)
            if bad:
                raise fail(start + bad.start(), f"a control character ({bad.group()!r}) in a string")
            for escape in _ESCAPE.finditer(string[1:-1]):
                if escape.group(1) not in ('"', "\\", "n"):
                    raise fail(start + 1 + escape.start(), "a string may escape only \\\", \\\\ and \\n")
        hidden = text[start:end]
        parts += [text[last:start], re.sub(r"[^\n]", " ", hidden) if "\n" in hidden else " " * len(hidden)]
        last = pos = end
    parts.append(text[last:])
    return "".join(parts)


def _closed(string: str) -> bool:
    """Whether ``string`` (from a ``"`` on) ends with a ``"`` that is not escaped."""
    body = string[1:-1]
    return re.fullmatch(r'(?:\\.|[^"\\\n])*', body) is not None


def scan(text: str, where: str, *, includes: bool = True) -> list[Include]:
    """Check ASP text the way clingo's lexer reads it; return its ``#include`` directives.

    Raises:
        DomainError: ``where:line:col: what`` for a character clingo cannot take (a control
            character; one outside ASCII, except in strings and comments), terms nesting deeper
            than :data:`MAX_NESTING`, ``#script``, an ``#include`` that is not ``#include "FILE".``
            or ``#include <incmode>.``, or any ``#include`` when ``includes`` is False.
    """

    def fail(offset: int, what: str) -> DomainError:
        line, col = line_col(text, offset)
        return DomainError(f"{where}:{line}:{col}: {what}")

    code = _code(text, fail)
    bad = _CONTROL.search(code)
    if bad:
        raise fail(bad.start(), f"a control character ({bad.group()!r}) cannot appear in ASP text")
    bad = _WIDE.search(code)
    if bad:
        ch = bad.group()
        raise fail(bad.start(), f"the character {ch!r} (U+{ord(ch):04X}) can appear only in a string or a comment: "
                                "ASP names are ASCII")
    found: list[Include] = []
    for m in _DIRECTIVE.finditer(code):
        if m.group() == "#script":
            raise fail(m.start(), "#script is not allowed: domains, instances and constraints are plain ASP "
                                  "(no embedded Python or Lua)")
        if not includes:
            raise fail(m.start(), "#include is not allowed here (only a domain or instance file may include "
                                  "files, from its own folder)")
        found.append(_include(text, m.end(), m.start(), fail))
    for number in _NUMBER.finditer(code):
        if int(number.group()) > MAX_INTEGER:
            raise fail(number.start(), f"the number {number.group()[:30]} is larger than clingo's integers "
                                       f"({MAX_INTEGER:,}): it would wrap around")
    offset = 0
    for body in _STATEMENT_END.split(code):  # (a statement shorter than the limit cannot nest deeper)
        if len(body) > MAX_NESTING and len(_NESTER.findall(body)) > MAX_NESTING:
            _nesting(body, offset, fail)
        offset += len(body) + 1
    return found


def _nesting(body: str, offset: int, fail) -> None:
    """Raise if a statement's terms nest deeper than :data:`MAX_NESTING`: each open bracket and
    each operator chained at one bracket level is a level of clingo's parse tree."""
    stack: list[int] = []  # for each open bracket, the operators before it at its level
    ops = 0
    for m in _NEST_TOKEN.finditer(body):
        kind = m.lastgroup
        if kind == "sep":
            ops = 0
            continue
        if kind == "close":
            ops = stack.pop() if stack else 0
            continue
        if kind == "open":
            stack.append(ops)
            ops = 0
        else:
            ops += 1
        if len(stack) + sum(stack) + ops > MAX_NESTING:
            raise fail(offset + m.start(), f"terms nest more than {MAX_NESTING} deep (brackets and chained operators)")


def _include(text: str, after: int, start: int, fail) -> Include:
    gap = _GAP.match(text, after)
    target = _INCLUDE_TARGET.match(text, gap.end() if gap else after)
    if target is None:
        raise fail(start, '#include must be followed by "FILE". (a file beside this one) or <incmode>.')
    gap = _GAP.match(text, target.end())
    end = gap.end() if gap else target.end()
    if not text.startswith(".", end):
        raise fail(start, '#include must be followed by "FILE". (a file beside this one) or <incmode>.')
    line, col = line_col(text, start)
    if target.group("name") is not None:
        return Include(target.group("name"), True, start, end + 1, line, col)
    name = re.sub(r"\\(.)", r"\1", target.group("file"))
    return Include(name, False, start, end + 1, line, col)
