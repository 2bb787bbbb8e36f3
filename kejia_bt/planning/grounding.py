"""Limits on grounding: a program whose grounding does not end is a located error, not a hang.

clingo cannot interrupt grounding (``Control.interrupt`` stops only solving), and a rule such as
``n(X+1) :- n(X).`` or ``object(f(X)) :- object(X).`` grounds until memory runs out. So before the
planner grounds a program in its own process, :func:`probe` grounds the same parts in a child
process, under a time limit and a memory limit (:class:`GroundingLimits`); a child that does not
finish is killed and the program refused, with the rule that keeps growing named when the
program shows one (:func:`growing_rules`: a rule that derives, from an atom of its own recursive
cycle, an atom with a larger term, such as ``X+1`` or ``f(X)``), else the rule with the largest
ranges (``1..1000000000``).

The child is a ``fork`` of this process when no other Python thread runs (a few milliseconds),
else a fresh interpreter that imports only clingo (about 0.1 s). Results are kept per program text,
so a program is probed once per process.
"""

from __future__ import annotations

import hashlib
import json
import os
import select
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import clingo
import clingo.ast as ast

from kejia_bt.errors import DomainError, clip
from kejia_bt.graphs import strongly_connected


@dataclass(frozen=True)
class GroundingLimits:
    """How long and how much memory grounding may take.

    Attributes:
        time_s: seconds for the probe's grounding (the shipped domains take milliseconds).
        memory_mb: memory the probe may add.
    """

    time_s: float = 5.0
    memory_mb: int = 2048


DEFAULT_LIMITS = GroundingLimits()
_default = [DEFAULT_LIMITS]


def default_limits() -> GroundingLimits:
    """The limits a :class:`~kejia_bt.planning.planner.Planner` gets when given none."""
    return _default[0]


def set_default_limits(limits: GroundingLimits) -> GroundingLimits:
    """Set the default limits (the CLI's ``--ground-timeout``); returns the previous ones."""
    previous, _default[0] = _default[0], limits
    return previous


class GroundingLimitError(DomainError):
    """Grounding does not finish within the limits."""


Parts = Sequence[tuple[str, Sequence[clingo.Symbol]]]

_cache: dict[str, str | None] = {}


def probe(statements: Sequence[ast.AST], extra: str, parts: Parts, limits: GroundingLimits | None = None,
          source: str | None = None) -> str | None:
    """Ground ``statements`` (and the text ``extra``) for ``parts`` in a child process.

    ``source`` names the program for the cache (the digests of the files it was read from);
    without it, the program's text does.

    Returns None when the grounding finished within the limits (or failed with an error: the
    caller's own grounding reports that, located), else why not: ``"time"`` or ``"memory"``.
    """
    limits = limits or default_limits()
    text = None if source is not None else "\n".join(map(str, statements))
    key = hashlib.sha256(json.dumps([source or text, extra, [(n, [str(a) for a in args]) for n, args in parts],
                                     limits.time_s, limits.memory_mb]).encode()).hexdigest()
    if key in _cache:
        return _cache[key]
    if _single_threaded():
        verdict = _probe_fork(statements, extra, parts, limits)
    else:
        verdict = _probe_spawn(text if text is not None else "\n".join(map(str, statements)), extra, parts, limits)
    if len(_cache) > 512:
        _cache.clear()
    _cache[key] = verdict
    return verdict


def check_grounding(statements: Sequence[ast.AST], parts: Parts, what: str, extra: str = "",
                    limits: GroundingLimits | None = None, source: str | None = None) -> None:
    """:func:`probe`, and raise the located :func:`limit_error` if it is refused; call it before
    grounding ``statements`` in this process (``what``: the files, for the message).

    Raises:
        GroundingLimitError: grounding does not end within the limits.
    """
    limits = limits or default_limits()
    verdict = probe(statements, extra, parts, limits, source)
    if verdict:
        raise limit_error(statements, verdict, limits, what)


def _single_threaded() -> bool:
    """Whether a fork is safe enough: no other Python thread runs (one could hold a lock the
    child needs). Native threads of libraries (a BLAS pool) are not asked: the child runs only
    clingo, which starts threads only to solve, and malloc's locks are reset by fork itself."""
    return hasattr(os, "fork") and threading.active_count() == 1


def _ground(ctl: clingo.Control, statements, text: str, extra: str, parts) -> int:
    if statements is not None:
        with ast.ProgramBuilder(ctl) as builder:
            for stm in statements:
                builder.add(stm)
    else:
        ctl.add("base", [], text)
    if extra:
        ctl.add("base", [], extra)
    ctl.ground(parts)
    return len(ctl.symbolic_atoms)


def _probe_fork(statements, extra: str, parts, limits: GroundingLimits) -> str | None:
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: ground, say how it went, leave without running any cleanup
        code = 3
        try:
            os.close(read)
            null = os.open(os.devnull, os.O_RDWR)
            for fd in (0, 1, 2):
                os.dup2(null, fd)
            _limit_memory(limits.memory_mb, relative=True)
            ctl = clingo.Control(["--warn=none"], logger=lambda code, message: None, message_limit=0)
            _ground(ctl, statements, "", extra, parts)
            os.write(write, b"ok")
            code = 0
        except MemoryError:
            os.write(write, b"memory")
        except BaseException as exc:  # noqa: BLE001 - the child reports and leaves
            os.write(write, b"memory" if "bad_alloc" in str(exc) else b"error")
        finally:
            os._exit(code)
    os.close(write)
    try:
        return _wait(pid, read, limits)
    finally:
        os.close(read)


def _wait(pid: int, read: int, limits: GroundingLimits) -> str | None:
    deadline = time.monotonic() + limits.time_s
    answer = b""
    try:
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return "time"
            ready, _, _ = select.select([read], [], [], left)
            if ready:
                chunk = os.read(read, 64)
                if not chunk:
                    break
                answer += chunk
        _, status = os.waitpid(pid, 0)
        pid = 0
        if answer == b"ok" or answer == b"error":
            return None  # an error is the caller's to report, located
        if answer == b"memory" or os.WIFSIGNALED(status):
            return "memory"
        return None
    finally:
        if pid:
            try:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
            except (ProcessLookupError, ChildProcessError):
                pass


_CHILD = """
import json, sys
limit = int(sys.argv[1])
try:
    import resource
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
except Exception:
    pass
import clingo
data = json.loads(sys.stdin.read())
try:
    ctl = clingo.Control(["--warn=none"], logger=lambda c, m: None, message_limit=0)
    ctl.add("base", [], data["text"])
    if data["extra"]:
        ctl.add("base", [], data["extra"])
    ctl.ground([(name, [clingo.parse_term(a) for a in args]) for name, args in data["parts"]])
    print("ok")
except MemoryError:
    print("memory")
except Exception as exc:
    print("memory" if "bad_alloc" in str(exc) else "error")
"""


def _probe_spawn(text: str, extra: str, parts, limits: GroundingLimits) -> str | None:
    data = json.dumps({"text": text, "extra": extra, "parts": [(n, [str(a) for a in args]) for n, args in parts]})
    limit = (limits.memory_mb << 20) + (512 << 20)  # the interpreter and clingo themselves
    try:
        proc = subprocess.Popen([sys.executable, "-I", "-c", _CHILD, str(limit)], stdin=subprocess.PIPE,
                                stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    except OSError:
        return None  # no child to be had: ground here as before
    try:
        out, _ = proc.communicate(data.encode(), timeout=limits.time_s + 1.0)  # (+ the interpreter's start)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        return "time"
    answer = out.decode(errors="replace").strip()
    if answer == "memory" or (answer not in ("ok", "error") and proc.returncode != 0):
        return "memory"
    return None


def _limit_memory(megabytes: int, relative: bool) -> None:
    try:
        import resource
    except ImportError:  # pragma: no cover - not on Linux
        return
    extra = megabytes << 20
    base = 0
    if relative:  # a fork's address space already holds the parent's
        try:
            with open("/proc/self/statm") as f:
                base = int(f.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
        except (OSError, ValueError):
            return
    resource.setrlimit(resource.RLIMIT_AS, (base + extra, base + extra))


# --- which rule grows -----------------------------------------------------------------------------


def _signature(term: ast.AST) -> tuple[str, int] | None:
    if term.ast_type == ast.ASTType.Function and term.name:
        return term.name, len(term.arguments)
    if term.ast_type == ast.ASTType.SymbolicTerm and term.symbol.type == clingo.SymbolType.Function:
        return term.symbol.name, len(term.symbol.arguments)
    return None


def _atoms(node: Any, out: list[tuple[ast.AST, bool]], positive: bool = True) -> None:
    """Every symbolic atom below ``node``, with whether it occurs positively."""
    if isinstance(node, ast.AST):
        if node.ast_type == ast.ASTType.Literal:
            positive = positive and node.sign == ast.Sign.NoSign
        if node.ast_type == ast.ASTType.SymbolicAtom:
            out.append((node.symbol, positive))
            return
        for key in node.child_keys:
            _atoms(getattr(node, key), out, positive)
    elif isinstance(node, (ast.ASTSequence, list, tuple)):
        for item in node:
            _atoms(item, out, positive)


def _depths(term: Any, depth: int, out: dict[str, int], arith: set[str], in_arith: bool = False) -> None:
    """The deepest function nesting of each variable in ``term`` (``f(g(X))``: X at 2), and the
    variables that occur inside arithmetic (``X+1``)."""
    if isinstance(term, (ast.ASTSequence, list, tuple)):
        for t in term:
            _depths(t, depth, out, arith, in_arith)
        return
    if not isinstance(term, ast.AST):
        return
    t = term.ast_type
    if t == ast.ASTType.Variable:
        if term.name != "_":
            out[term.name] = max(out.get(term.name, -1), depth)
            if in_arith:
                arith.add(term.name)
        return
    if t in (ast.ASTType.BinaryOperation, ast.ASTType.UnaryOperation, ast.ASTType.Interval):
        for key in term.child_keys:
            _depths(getattr(term, key), depth, out, arith, True)
        return
    if t == ast.ASTType.Function:
        _depths(term.arguments, depth + 1 if term.name or len(term.arguments) > 1 else depth, out, arith, in_arith)
        return
    for key in term.child_keys:
        _depths(getattr(term, key), depth, out, arith, in_arith)


def _grows(head: ast.AST, bodies: list[ast.AST]) -> bool:
    """Whether ``head`` holds a variable of the recursive body atoms ``bodies`` in a larger term
    than they do (``n(X+1) :- n(X)``, ``object(f(X)) :- object(X)``)."""
    below: dict[str, int] = {}
    _depths(bodies, 0, below, set())
    above: dict[str, int] = {}
    arith: set[str] = set()
    _depths(head, 0, above, arith)
    return any(v in below and (v in arith or above[v] > below[v]) for v in above)


def growing_rules(statements: Iterable[ast.AST]) -> list[tuple[ast.AST, str]]:
    """Rules that can derive ever larger atoms: a variable of a body atom of the same recursive
    cycle as the head occurs in the head inside a larger term (``n(X+1) :- n(X).``,
    ``object(f(X)) :- object(X).``). Each with ``"n/1 from n/1"``."""
    rules: list[tuple[ast.AST, list[tuple[ast.AST, tuple[str, int]]], list[tuple[ast.AST, tuple[str, int]]]]] = []
    edges: dict[tuple[str, int], set[tuple[str, int]]] = {}
    for stm in statements:
        if stm.ast_type != ast.ASTType.Rule:
            continue
        heads: list[tuple[ast.AST, bool]] = []
        _atoms(stm.head, heads)
        body: list[tuple[ast.AST, bool]] = []
        _atoms(stm.body, body)
        head_sigs = [(term, sig) for term, _ in heads if (sig := _signature(term))]
        body_sigs = [(term, sig) for term, pos in body if pos and (sig := _signature(term))]
        for _, h in head_sigs:
            edges.setdefault(h, set()).update(sig for _, sig in body_sigs)  # h depends on each body atom
        rules.append((stm, head_sigs, body_sigs))
    component = _components(edges)
    sizes: dict[int, int] = {}
    for index in component.values():
        sizes[index] = sizes.get(index, 0) + 1
    found = []
    for stm, head_sigs, body_sigs in rules:
        for term, sig in head_sigs:
            c = component.get(sig)
            cycle = [(t, b) for t, b in body_sigs
                     if component.get(b) == c and (b == sig or (c is not None and sizes.get(c, 0) > 1))]
            if cycle and _grows(term, [t for t, _ in cycle]):
                found.append((stm, f"{sig[0]}/{sig[1]} from {cycle[0][1][0]}/{cycle[0][1][1]}"))
                break
    return found


def _components(edges: dict[tuple[str, int], set[tuple[str, int]]]) -> dict[tuple[str, int], int]:
    """Each predicate's strongly connected component of the dependency graph, by number."""
    return {member: k for k, component in enumerate(strongly_connected(edges)) for member in component}


def _range_size(node: Any) -> int:
    """The product of the sizes of the numeric intervals in ``node`` (``1..1000`` is 1000)."""
    size = 1
    if isinstance(node, ast.AST):
        if node.ast_type == ast.ASTType.Interval:
            lo, hi = node.left, node.right
            if lo.ast_type == ast.ASTType.SymbolicTerm and hi.ast_type == ast.ASTType.SymbolicTerm \
                    and lo.symbol.type == hi.symbol.type == clingo.SymbolType.Number:
                size *= max(1, hi.symbol.number - lo.symbol.number + 1)
        for key in node.child_keys:
            size *= _range_size(getattr(node, key))
    elif isinstance(node, (ast.ASTSequence, list, tuple)):
        for item in node:
            size *= _range_size(item)
    return size


def _where(stm: ast.AST) -> str:
    b = stm.location.begin
    return f"{b.filename}:{b.line}:{b.column}"


def limit_error(statements: Sequence[ast.AST], verdict: str, limits: GroundingLimits, what: str) -> GroundingLimitError:
    """The located message for a program ``probe`` refused: the rule that keeps growing, if one
    does, else the rule with the largest ranges, else ``what`` (the files)."""
    how = (f"grounding does not end within {limits.time_s:g} s" if verdict == "time"
           else f"grounding needs more than {limits.memory_mb:,} MB")
    growing = growing_rules(statements)
    if growing:
        stm, cycle = growing[0]
        return GroundingLimitError(f"{_where(stm)}: {how}: the rule '{clip(str(stm), 100)}' keeps making "
                                   f"larger atoms ({cycle}); bound it (e.g. a comparison such as X < 10 in its body)")
    sized = [(size, stm) for stm in statements if stm.ast_type == ast.ASTType.Rule and (size := _range_size(stm)) >= 10_000]
    if sized:
        size, stm = max(sized, key=lambda x: x[0])
        return GroundingLimitError(f"{_where(stm)}: {how}: the rule '{clip(str(stm), 100)}' ranges over "
                                   f"{size:,} values")
    return GroundingLimitError(f"{what}: {how} (the rules make too many atoms together; "
                               "kejia plan --ground-timeout S gives it longer)")
