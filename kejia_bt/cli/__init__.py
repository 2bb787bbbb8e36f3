"""The ``kejia`` command line: ``kejia plan``, ``kejia check``, ``kejia run`` ...

Every sub-command is a module here with ``add_parser(subparsers)`` and ``run(args) -> int``.
Faults in the user's input (:class:`kejia_bt.errors.KejiaError`) print one line and exit 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from kejia_bt import __version__
from kejia_bt.errors import KejiaError

COMMANDS = ("plan", "check", "run", "render", "parse", "sim")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse's own usage errors: one line, exit 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="kejia", description="KeJia-BT: ASP plans as behaviour trees that replan.")
    parser.add_argument("--version", action="version", version=f"kejia {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    import importlib

    for name in COMMANDS:
        module = importlib.import_module(f"kejia_bt.cli.{name}_cmd")
        module.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 1 task failed, 2 bad input)."""
    parser = build_parser()
    args = parser.parse_args(list(sys.argv[1:] if argv is None else argv))
    try:
        return int(args.func(args))
    except KejiaError as exc:
        print(f"kejia {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"kejia {args.command}: interrupted", file=sys.stderr)
        return 130
