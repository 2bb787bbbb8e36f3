"""The ``kejia`` command line: ``kejia plan``, ``kejia check``, ``kejia run`` ...

Every sub-command is a module with ``add_parser(subparsers)`` (which sets ``func``: ``run(args)
-> int``): the built-in ones here, others from the entry point group ``kejia_bt.commands`` of
any installed distribution (this repository's ``sim`` package adds ``kejia sim``)::

    [project.entry-points."kejia_bt.commands"]
    sim = "sim.cli"

A plugin command is imported only when it is the command given (``kejia --help`` lists it by
the first line of its module's docstring, read without importing it), so a slow or broken one
costs the others nothing; a broken one, when given, is one line on stderr and exit 2.
Faults in the user's input (:class:`kejia_bt.errors.KejiaError`) print one line and exit 2.
Every value is checked where it is read, with a located message; should anything else escape a
command (a bug), it is still one line, ``kejia CMD: internal error: TYPE: message``, and exit 1.
Messages are printed as one line of printable characters, clipped (:func:`kejia_bt.errors.one_line`).
"""

from __future__ import annotations

import argparse
import ast
import importlib
import importlib.util
import os
import sys
import traceback
from collections.abc import Sequence
from importlib.metadata import EntryPoint
from pathlib import Path

from kejia_bt import __version__, plugins
from kejia_bt.errors import KejiaError, one_line

COMMANDS = ("plan", "check", "run", "render", "parse", "view", "replay", "eval", "trial")  # built in: kejia_bt.cli.<name>_cmd


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse's own usage errors: one line, exit 2
        self.exit(2, one_line(f"{self.prog}: error: {message}") + "\n")


def _warn(message: str) -> None:
    print(f"kejia: warning: {message}", file=sys.stderr)


def command_plugins() -> list[EntryPoint]:
    """The ``kejia_bt.commands`` entry points (a name of a built-in command is skipped, with a warning)."""
    found = []
    for ep in plugins.entry_points(plugins.COMMANDS):
        if ep.name in COMMANDS:
            _warn(f"command plugin {plugins.describe(ep)} is skipped: {ep.name!r} is a built-in command")
        else:
            found.append(ep)
    return found


def _summary(module: str) -> str:
    """The first line of a module's docstring, read from its file without importing it ("" if not found)."""
    try:
        if module in sys.modules:
            doc = sys.modules[module].__doc__ or ""
        else:
            top, *rest = module.split(".")
            spec = importlib.util.find_spec(top)  # a top-level name: nothing is imported
            if spec is None:
                return ""
            if rest:
                folder = Path(next(iter(spec.submodule_search_locations or ())), *rest[:-1])
                file = folder / f"{rest[-1]}.py"
                file = file if file.is_file() else folder / rest[-1] / "__init__.py"
            else:
                file = Path(spec.origin or "")
            doc = ast.get_docstring(ast.parse(file.read_text(encoding="utf-8"))) or ""
    except (OSError, SyntaxError, ValueError, StopIteration, ImportError):
        return ""
    return doc.strip().splitlines()[0].rstrip(".") if doc.strip() else ""


def _add_plugin(sub, ep: EntryPoint) -> None:
    """Load the plugin command and let it add its parser; if it is broken, a stand-in that says so."""
    try:
        module = ep.load()
        module.add_parser(sub)
    except Exception as exc:
        _add_stand_in(sub, ep, f"command plugin {plugins.describe(ep)} does not load: {plugins.failure(exc)}")


def _add_stand_in(sub, ep: EntryPoint, broken: str | None = None) -> None:
    """A parser that takes any arguments: it loads the plugin when run (``broken``: say why it cannot)."""
    summary = _summary(ep.value.partition(":")[0])
    if ep.name in sub.choices:  # its own add_parser got as far as adding it before it failed
        del sub.choices[ep.name]
    p = sub.add_parser(ep.name, help=summary or f"a plugin command ({ep.value}): kejia {ep.name} --help",
                       add_help=False, prefix_chars="\0")
    p.add_argument("arguments", nargs=argparse.REMAINDER)

    def run(args) -> int:
        if broken is not None:
            raise KejiaError(broken)
        return main([ep.name, *args.arguments])

    p.set_defaults(func=run)


def _command_word(argv: Sequence[str]) -> str | None:
    """The sub-command named on the command line (the first word that is not an option)."""
    return next((word for word in argv if not word.startswith("-")), None)


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The parser of every command. Of the plugin commands, only the one ``argv`` names is
    imported (to add its real parser); the others stand in until they are run."""
    parser = _Parser(prog="kejia", description="KeJia-BT: ASP plans as behaviour trees that replan.")
    parser.add_argument("--version", action="version", version=f"kejia {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"kejia_bt.cli.{name}_cmd").add_parser(sub)
    wanted = _command_word(argv) if argv is not None else None
    for ep in command_plugins():
        if ep.name == wanted:
            _add_plugin(sub, ep)
        else:
            _add_stand_in(sub, ep)
    return parser


def _not_text(arguments: Sequence[str]) -> str | None:
    """The first argument that is not UTF-8 text (Python keeps its bytes as lone surrogates)."""
    for i, word in enumerate(arguments, 1):
        try:
            word.encode("utf-8")
        except UnicodeEncodeError:
            return f"argument {i} ({one_line(word, 60)}) is not UTF-8 text"
    return None


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 1 task failed, 2 bad input)."""
    arguments = list(sys.argv[1:] if argv is None else argv)
    command = _command_word(arguments) or ""
    name = f"kejia {command}" if command else "kejia"
    problem = _not_text(arguments)
    if problem:
        print(f"{name}: error: {problem}", file=sys.stderr)
        return 2
    parser = build_parser(arguments)
    args = parser.parse_args(arguments)
    name = f"kejia {args.command}"
    try:
        return int(args.func(args))
    except KejiaError as exc:
        print(one_line(f"{name}: error: {exc}"), file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"{name}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader of stdout went away (kejia plan ... | head)
        _quiet_stdout()
        return 1
    except Exception as exc:  # a bug: still one line, no traceback (KEJIA_TRACEBACK=1 shows it, for developers)
        if os.environ.get("KEJIA_TRACEBACK"):
            traceback.print_exc()
        print(one_line(f"{name}: internal error: {type(exc).__name__}: {exc}"), file=sys.stderr)
        return 1


def _quiet_stdout() -> None:
    """Point stdout at /dev/null, so that the interpreter's own flush at exit does not fail again."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
