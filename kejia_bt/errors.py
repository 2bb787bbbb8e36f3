"""Faults a user can act on: each prints as one located line and exits the CLI with code 2."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class KejiaError(Exception):
    """A fault in what the user gave us (a file, a goal, a tree): not a failed task.

    The message is one line that names the place (``file:line:col`` or a node path) and what is
    wrong; the CLI prints it without a traceback and exits with :attr:`exit_code`.
    """

    exit_code = 2


class DomainError(KejiaError):
    """A domain or instance file that does not parse, ground or follow the contract."""


class UnknownNameError(KejiaError):
    """A goal, fluent or action the domain does not declare."""


def close_matches(word: str, known: Iterable[str], n: int = 3) -> str:
    """Return ``"; close matches: a, b"`` (or ``""``) for a message about an unknown ``word``."""
    found = difflib.get_close_matches(word, sorted(set(known)), n=n, cutoff=0.5)
    return f"; close matches: {', '.join(found)}" if found else ""
