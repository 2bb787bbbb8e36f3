"""Entry points: how other installed packages extend kejia_bt (world kinds, CLI sub-commands).

A distribution names its extensions in its ``pyproject.toml``::

    [project.entry-points."kejia_bt.worlds"]      # a WorldKind (kejia_bt.worlds.registry)
    sapien = "sim.plugin:SAPIEN"

    [project.entry-points."kejia_bt.commands"]    # a module with add_parser(subparsers)
    sim = "sim.cli"

and is installed (``pip install -e .`` for this repository). Entry points are loaded only when
the world kind or command they name is chosen, so a slow or broken plugin costs the others
nothing.
"""

from __future__ import annotations

import importlib.metadata
from importlib.metadata import EntryPoint

WORLDS = "kejia_bt.worlds"
COMMANDS = "kejia_bt.commands"


def entry_points(group: str) -> list[EntryPoint]:
    """The entry points of ``group`` by name, each name once (the first found wins: a source
    checkout on ``sys.path`` beside its editable install lists its entry points twice)."""
    found: dict[str, EntryPoint] = {}
    for ep in importlib.metadata.entry_points(group=group):
        found.setdefault(ep.name, ep)
    return [found[name] for name in sorted(found)]


def describe(ep: EntryPoint) -> str:
    """``entry point sapien = sim.plugin:SAPIEN (kejia-bt)`` for messages."""
    dist = getattr(ep, "dist", None)
    return f"entry point {ep.name} = {ep.value}" + (f" ({dist.name})" if dist is not None else "")


def failure(exc: BaseException) -> str:
    """An exception as one line: ``ModuleNotFoundError: No module named 'x'``."""
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__
