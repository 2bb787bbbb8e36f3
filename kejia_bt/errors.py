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


# --- what a message may echo ------------------------------------------------------------------

ECHO_LIMIT = 80
"""Characters of a user's value that a message quotes (the rest is counted, not shown)."""

MESSAGE_LIMIT = 600
"""Characters of a whole message line (the CLI clips longer ones)."""

_CONTROL = {c: f"\\x{c:02x}" for c in (*range(0x20), 0x7F, *range(0x80, 0xA0))}
_CONTROL.update({ord("\n"): "\\n", ord("\r"): "\\r", ord("\t"): "\\t"})


def printable(text: str) -> str:
    """``text`` with control characters (newlines, escape sequences) and undecodable bytes
    written as escapes, so that echoing it cannot move the cursor or split the line."""
    text = text.translate(_CONTROL)
    if any("\ud800" <= ch <= "\udfff" for ch in text):  # bytes that were not UTF-8 (surrogateescape)
        text = text.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")
    return text


def clip(text: str, limit: int = ECHO_LIMIT) -> str:
    """``text`` made printable and cut to ``limit`` characters (``... (12,345 characters)``)."""
    text = printable(str(text))
    if len(text) <= limit:
        return text
    return f"{text[: max(limit - 20, 10)]}... ({len(text):,} characters)"


def quoted(text: str, limit: int = ECHO_LIMIT) -> str:
    """``'text'`` for a message: printable, clipped."""
    return f"'{clip(text, limit)}'"


def one_line(message: str, limit: int = MESSAGE_LIMIT) -> str:
    """A message as one printable line of at most ``limit`` characters."""
    lines = [line.strip() for line in str(message).splitlines() if line.strip()]
    return clip(" ".join(lines), limit)
