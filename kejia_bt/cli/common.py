"""What several commands share: checked flag types, the grounding limit, output files.

Every flag value is checked where argparse reads it (``type=``), so a bad one is the one line
``kejia CMD: error: argument --flag: what`` and exit 2 before anything runs.
"""

from __future__ import annotations

import argparse
import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

from kejia_bt.errors import KejiaError, quoted
from kejia_bt.inputs import number, output_file, whole_number
from kejia_bt.planning.grounding import DEFAULT_LIMITS, GroundingLimits, set_default_limits
from kejia_bt.planning.planner import MAX_HORIZON

horizon = whole_number(1, MAX_HORIZON, "a whole number of steps")
seconds = number(0.0, 1e7, "a number of seconds", low_open=True)


def constraint(text: str) -> str:
    """An argparse type: a user constraint (integrity constraints over step t, nothing included)."""
    from kejia_bt.planning.program import constraint_rules

    try:
        constraint_rules(text, quoted(text))
    except KejiaError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def fluent(text: str) -> str:
    """An argparse type: a ground ASP term (whether the domain declares it is checked later)."""
    from kejia_bt.planning.state import normalise

    try:
        return normalise(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{quoted(text)} is not a fluent: {exc}") from None


def add_ground_timeout(p: argparse.ArgumentParser) -> None:
    p.add_argument("--ground-timeout", type=number(0.0, 3600.0, "a number of seconds", low_open=True),
                   default=DEFAULT_LIMITS.time_s, metavar="S",
                   help="seconds grounding may take before the program is refused (default %(default)s)")


@contextlib.contextmanager
def grounding_limits(args: argparse.Namespace) -> Iterator[None]:
    """The command's grounding limits (``--ground-timeout``) while it runs."""
    limit = getattr(args, "ground_timeout", None)
    if limit is None:
        yield
        return
    previous = set_default_limits(GroundingLimits(time_s=limit, memory_mb=DEFAULT_LIMITS.memory_mb))
    try:
        yield
    finally:
        set_default_limits(previous)


def picture(*suffixes: str):
    """An argparse type: a picture file to write (``.svg``, ``.png``, ``.dot``)."""
    return output_file(*(suffixes or ("", ".svg", ".png", ".dot")))


@contextlib.contextmanager
def written_or_removed(path: str | os.PathLike[str] | None) -> Iterator[None]:
    """Remove ``path`` when the block (which opens and writes it) fails with an exception (bad
    input met mid-run, an internal error), so that no half-written file is left. An interrupt
    (Ctrl-C) keeps it: each line of a log is whole, and the user stopped the run."""
    try:
        yield
    except Exception:
        if path is not None:
            with contextlib.suppress(OSError):
                Path(path).unlink()
        raise
