"""World kinds: the worlds ``kejia run --world NAME`` can run a tree in.

``symbolic`` is built in. Any installed distribution adds kinds through the entry point group
``kejia_bt.worlds``, each naming a :class:`WorldKind` (this repository's ``sim`` package adds
``sapien`` so)::

    [project.entry-points."kejia_bt.worlds"]
    sapien = "sim.plugin:SAPIEN"

A plugin kind is loaded when it is chosen (a simulator takes seconds to import); one that does
not load is a :class:`~kejia_bt.errors.KejiaError` naming its entry point then, and never
touches the other kinds.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from importlib.metadata import EntryPoint
from typing import Any, Protocol

from kejia_bt import plugins
from kejia_bt.errors import KejiaError, close_matches
from kejia_bt.events import Event
from kejia_bt.world import World
from kejia_bt.worlds.scenario import Scenario, load_scenario
from kejia_bt.worlds.symbolic import SymbolicWorld


class MakeWorld(Protocol):
    """``make(domain, instance, *, scenario, ticks_per_action, seed) -> World``.

    Args:
        domain, instance: paths of the ASP files of the tree's first ``<Plan>`` node (instance
            None when the node has none).
        scenario: path of the scenario file (``--scenario``), or None.
        ticks_per_action: ``--ticks-per-action`` (a world whose skills take their own time
            ignores it).
        seed: ``--seed``, the episode's randomisation seed (the simulated kitchen's layout,
            colours, lights, camera mounts and sensor noise; the symbolic world has no randomness
            and ignores it).
    """

    def __call__(self, domain: str, instance: str | None, *, scenario: str | None, ticks_per_action: int,
                 seed: int = 0) -> World: ...


class Recorder(Protocol):
    """What ``--record`` drives: every event, every tick, then ``close()`` (the file written)."""

    frames: int

    def event(self, event: Event) -> None: ...

    def tick(self) -> None: ...

    def close(self) -> str | os.PathLike[str]: ...


class MakeRecorder(Protocol):
    """``recorder(world, path) -> Recorder`` (``path``: the ``--record`` file)."""

    def __call__(self, world: World, path: str, /) -> Recorder: ...


@dataclass(frozen=True)
class WorldKind:
    """A kind of world: its ``--world`` name, how to make one, what ``--record`` uses (None: no
    recorder), and ``camera(world) -> RGB array`` (H x W x 3, uint8), the picture an episode
    record's frames show (``kejia run --log FILE --frames HZ``; None: the kind has no camera).

    ``attributes(world) -> atoms``: what the things look like as the world perceives them now,
    static atoms such as ``colour(cup,red)``, which a spoken command's descriptions are read with
    ("the red cup" is the cup seen red; :func:`kejia_bt.nlu.parse_command`'s ``attributes``).
    ``kejia run --say`` with such a kind makes the world first, then understands the command
    against what it perceives: these attributes, and where things are (``world.perceive()``
    after the look, merged into the instance's initial state), which descriptions ("the cup on
    the counter") and questions back ("Which cup: the blue one on the counter or ...?") are read
    in. None: the instance's facts say what things look like and where they are (the command is
    understood before the world is made)."""

    name: str
    make: MakeWorld
    description: str = ""
    recorder: MakeRecorder | None = None
    camera: Callable[[World], Any] | None = None
    attributes: Callable[[World], Iterable[str]] | None = None


def _make_symbolic(domain: str, instance: str | None, *, scenario: str | None, ticks_per_action: int,
                   seed: int = 0) -> World:
    return SymbolicWorld(domain, instance, scenario=load_scenario(scenario) if scenario else Scenario(),
                         ticks_per_action=ticks_per_action)


SYMBOLIC = WorldKind("symbolic", _make_symbolic,
                     "pure Python: the domain's own rules are the physics, scenario files script people")


class WorldKindError(KejiaError):
    """An unknown world kind, or a plugin kind that does not load."""


class WorldKinds(Mapping[str, WorldKind]):
    """Name -> kind: the built-in ones, then the plugins' (loaded on first access, then kept)."""

    def __init__(self, entry_points: list[EntryPoint], builtin: tuple[WorldKind, ...] = (SYMBOLIC,)) -> None:
        self._builtin = {kind.name: kind for kind in builtin}
        self._entry_points = {ep.name: ep for ep in entry_points if ep.name not in self._builtin}
        self._loaded: dict[str, WorldKind] = {}

    def __iter__(self) -> Iterator[str]:
        yield from self._builtin
        yield from self._entry_points

    def __len__(self) -> int:
        return len(self._builtin) + len(self._entry_points)

    def __contains__(self, name: object) -> bool:
        return name in self._builtin or name in self._entry_points

    def __getitem__(self, name: str) -> WorldKind:
        if name in self._builtin:
            return self._builtin[name]
        if name not in self._loaded:
            self._loaded[name] = _load(self._entry_points[name])
        return self._loaded[name]


def _load(ep: EntryPoint) -> WorldKind:
    try:
        kind = ep.load()
    except Exception as exc:
        raise WorldKindError(f"world kind {ep.name!r} ({plugins.describe(ep)}) does not load: {plugins.failure(exc)}") from None
    if not isinstance(kind, WorldKind):
        raise WorldKindError(f"world kind {ep.name!r} ({plugins.describe(ep)}) is a {type(kind).__name__}, not a WorldKind")
    if kind.name != ep.name:
        raise WorldKindError(f"world kind {ep.name!r} ({plugins.describe(ep)}) is named {kind.name!r}: the names must agree")
    return kind


def world_kinds() -> WorldKinds:
    """``symbolic`` and every kind of the installed ``kejia_bt.worlds`` entry points."""
    return WorldKinds(plugins.entry_points(plugins.WORLDS))


def world_kind(name: str) -> WorldKind:
    """The kind called ``name``.

    Raises:
        WorldKindError: no such kind (with close matches), or its plugin does not load.
    """
    kinds = world_kinds()
    if name not in kinds:
        raise WorldKindError(f"no world kind {name!r}{close_matches(name, kinds)} (kinds: {', '.join(kinds)})")
    return kinds[name]
