"""Trial kinds: episodes of one skill under one method and one condition, for ``kejia eval``.

A tree's episode asks "does the robot finish the task?"; a trial asks how well one skill does
its part, by a method, under a condition (the paper's Table 2: press the oven's button by the
open loop, a marker on the gripper or the end-to-end layer; undisturbed, the arm pushed, the
cameras turned). A suite's run names a trial instead of trees::

    [[run]]
    name = "table2"
    trial = "press"                        # a trial kind (below)
    methods = ["open_loop", "end_to_end"]  # default: all the kind's methods
    conditions = ["undisturbed", "pushed"] # default: all the kind's conditions
    params = { start_within_m = 2.0 }      # the kind's parameters (default: its own defaults)
    seeds = 15

and its episodes are methods x conditions x seeds. Kinds come from the entry point group
``kejia_bt.trials`` (this repository's ``sim`` package adds ``press`` and others)::

    [project.entry-points."kejia_bt.trials"]
    press = "sim.trials:PRESS"

A kind's ``run(seed, method, condition, **params)`` returns a dict with ``success`` (bool) and
``reason`` (str: why not, empty on success), and optionally ``world_s`` and any measurements
(a final distance, how often a guard fired): they go into the episode's record under ``trial``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from kejia_bt import plugins
from kejia_bt.errors import KejiaError, close_matches

TRIALS = "kejia_bt.trials"


@dataclass(frozen=True)
class TrialKind:
    """A kind of trial: its name, ``run(seed, method, condition, **params) -> dict``, the methods
    and conditions it knows (the first of each is the default order's first), its parameters
    with their defaults, and what it measures, in words."""

    name: str
    run: Callable[..., dict]
    methods: tuple[str, ...]
    conditions: tuple[str, ...]
    params: Mapping[str, object] = field(default_factory=dict)
    description: str = ""


class TrialKindError(KejiaError):
    """An unknown trial kind, or a plugin kind that does not load."""


def trial_names() -> list[str]:
    """The names of the installed trial kinds (nothing is imported)."""
    return [ep.name for ep in plugins.entry_points(TRIALS)]


def trial_kind(name: str) -> TrialKind:
    """The kind called ``name``, loaded.

    Raises:
        TrialKindError: no such kind (with close matches), or its plugin does not load.
    """
    found = {ep.name: ep for ep in plugins.entry_points(TRIALS)}
    if name not in found:
        known = ", ".join(found) or "none installed"
        raise TrialKindError(f"no trial kind {name!r}{close_matches(name, found)} (kinds: {known})")
    ep = found[name]
    try:
        kind = ep.load()
    except Exception as exc:
        raise TrialKindError(f"trial kind {name!r} ({plugins.describe(ep)}) does not load: {plugins.failure(exc)}") from None
    if not isinstance(kind, TrialKind) or kind.name != name:
        raise TrialKindError(f"trial kind {name!r} ({plugins.describe(ep)}) is not a TrialKind named {name!r}")
    return kind
