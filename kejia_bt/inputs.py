"""Reading what the user gives: files as UTF-8 text, paths to write, numbers of command-line flags.

Every fault is a :class:`~kejia_bt.errors.KejiaError` (or the ``error`` class given) with one
located line: ``file:line:col: what`` for a file's content, ``file: what`` for the file itself,
and, for flags (as argparse ``type=`` functions), ``argument --flag: what``.
"""

from __future__ import annotations

import argparse
import math
import os
import stat
from collections.abc import Callable, Iterable
from pathlib import Path

from kejia_bt.errors import KejiaError, clip, quoted

MAX_FILE_BYTES = 16 << 20
"""The largest input file read (domains, instances, trees, scenarios): 16 MiB."""

BOM = "\ufeff"


def file_problem(path: Path, what: str = "file") -> str | None:
    """Why ``path`` cannot be read as a ``what`` file (None if it can): missing, a folder, not a
    regular file (a FIFO would block), too large."""
    name = clip(str(path), 300)
    try:
        info = path.stat()
    except FileNotFoundError:
        return f"{name}: no such {what}"
    except OSError as exc:
        return f"{name}: cannot read the {what}: {exc.strerror or exc}"
    if stat.S_ISDIR(info.st_mode):
        return f"{name}: is a folder, not a {what}"
    if not stat.S_ISREG(info.st_mode):
        return f"{name}: is not a regular file{f' (a {what} must be one)' if what != 'file' else ''}"
    if info.st_size > MAX_FILE_BYTES:
        return f"{name}: {info.st_size:,} bytes: a {what} may have at most {MAX_FILE_BYTES:,}"
    return None


def line_col(text: str, offset: int) -> tuple[int, int]:
    """1-based line and column of character ``offset`` of ``text``."""
    line = text.count("\n", 0, offset) + 1
    return line, offset - (text.rfind("\n", 0, offset) + 1) + 1


def decode(data: bytes, where: str, error: type[KejiaError] = KejiaError) -> str:
    """UTF-8 bytes as text (a byte order mark is dropped); a located ``error`` for bytes that are
    not UTF-8 and for NUL characters (which C code, clingo's included, would stop reading at)."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        good = data[: exc.start].decode("utf-8")
        line, col = line_col(good, len(good))
        raise error(f"{where}:{line}:{col}: the file is not UTF-8 text (byte 0x{data[exc.start]:02x}); "
                    "save it as UTF-8") from None
    if text.startswith(BOM):
        text = text[1:]
    nul = text.find("\x00")
    if nul >= 0:
        line, col = line_col(text, nul)
        raise error(f"{where}:{line}:{col}: a NUL character (is this a text file?)")
    return text


def read_bytes(path: str | Path, what: str = "file", error: type[KejiaError] = KejiaError) -> bytes:
    """The bytes of a file, checked (:func:`file_problem`; a read error is one located line)."""
    path = Path(path)
    problem = file_problem(path, what)
    if problem:
        raise error(problem)
    try:
        return path.read_bytes()
    except OSError as exc:
        raise error(f"{path}: cannot read the {what}: {exc.strerror or exc}") from None


def read_text(path: str | Path, what: str = "file", error: type[KejiaError] = KejiaError) -> str:
    """The text of a UTF-8 file, checked (:func:`read_bytes`, :func:`decode`)."""
    return decode(read_bytes(path, what, error), str(path), error)


def output_problem(value: str, suffixes: Iterable[str] = ()) -> str | None:
    """Why ``value`` cannot be a file to write (None if it can): empty, a folder, in a folder
    that does not exist or cannot be written, a suffix not among ``suffixes`` (when given)."""
    if not value:
        return "give a file name"
    path = Path(value)
    try:
        info: os.stat_result | None = path.stat()
    except FileNotFoundError:
        info = None
    except OSError as exc:
        return f"{clip(value)}: {exc.strerror or exc}"
    if (info is not None and stat.S_ISDIR(info.st_mode)) or value.endswith(os.sep):
        return f"{clip(value)} is a folder: give a file in it"
    if info is not None and not stat.S_ISREG(info.st_mode):
        return f"{clip(value)} is not a regular file"
    folder = path.parent
    try:
        folder_info = folder.stat()
    except OSError:
        return f"the folder {clip(str(folder))} does not exist"
    if not stat.S_ISDIR(folder_info.st_mode):
        return f"{clip(str(folder))} is not a folder"
    if not os.access(folder, os.W_OK | os.X_OK):
        return f"the folder {clip(str(folder))} cannot be written"
    suffixes = tuple(suffixes)
    if suffixes and path.suffix.lower() not in suffixes:
        return f"{clip(value)}: give a {' or '.join(s or 'suffix-less' for s in suffixes)} file"
    return None


# --- argparse types -------------------------------------------------------------------------------


def whole_number(low: int, high: int, what: str = "a whole number") -> Callable[[str], int]:
    """An argparse type: an integer from ``low`` to ``high``."""

    def parse(text: str) -> int:
        try:
            value = int(text.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {what} from {low:,} to {high:,}, not {quoted(text)}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be {what} from {low:,} to {high:,}, not {value:,}")
        return value

    parse.__name__ = "whole number"
    return parse


def number(low: float, high: float, what: str = "a number", *, low_open: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite number in ``[low, high]`` (``(low, high]`` with ``low_open``)."""
    bound = f"more than {low:g}" if low_open else f"at least {low:g}"

    def parse(text: str) -> float:
        try:
            value = float(text.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {what} ({bound}), not {quoted(text)}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be a finite number ({bound}), not {quoted(text)}")
        if value < low or (low_open and value == low) or value > high:
            raise argparse.ArgumentTypeError(f"must be {what} {bound} and at most {high:g}, not {text.strip()}")
        return value

    parse.__name__ = "number"
    return parse


def output_file(*suffixes: str) -> Callable[[str], str]:
    """An argparse type: a file to write (:func:`output_problem`), checked before anything runs."""

    def parse(text: str) -> str:
        problem = output_problem(text, suffixes)
        if problem:
            raise argparse.ArgumentTypeError(problem)
        return text

    parse.__name__ = "output file"
    return parse
