"""Scenario files: scripted people and failures, in TOML.

::

    description = "scenario 3: the door is found closed before put_in"

    [initial]                      # the world differs from the robot's prior knowledge
    add = ["on(cup,counter)"]
    remove = ["on(cup,table)"]

    [[disturbance]]                # a person acts ...
    say = "a person closes the oven door"
    at_tick = 12                   # ... at a tick, or
    during = "put_in(cup,oven)"    # ... while an action runs (name or full ASP text),
    after_ticks = 1                #     once it has run this many ticks (default 1)
    add = ["door_close(oven)"]
    remove = ["door_open(oven)"]
    times = 1                      # how often it may happen (default 1)

    [[disturbance]]                # a physical act with no fluent of its own (simulator only)
    say = "a person knocks the head camera 3 degrees to the left"
    during = "press"
    stage = "approach"             # ... once the running skill reaches this stage (its phase)
    act = "turn_camera"
    params = { camera = "head", yaw_deg = 3 }

    [[failure]]                    # a skill fails ...
    action = "open(oven)"          # (name or full ASP text)
    times = 1                      # ... the first time(s) it runs
    reason = "a person holds the door shut"

    [ticks]                        # symbolic world: ticks per action (name or text)
    default = 3
    navigate = 6

The simulated kitchen reads the same file: where a disturbance's meaning is the same (a person
closes the door, moves the cup), it acts it out physically (``sim/people/``), and it performs
the ``act`` entries (push the arm, turn a camera, offset a joint, add backlash or sensor noise,
move the oven, a person standing in the way). The symbolic world has no body or sensors: an
``act`` there changes nothing but is still reported as a disturbance, and ``stage`` is ignored
(its skills have no stages; ``after_ticks`` still counts).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from kejia_bt.errors import KejiaError
from kejia_bt.skills.base import parse_action


class ScenarioError(KejiaError):
    """A scenario file that does not parse or says something unknown."""


def action_matches(pattern: str, action: str) -> bool:
    """``"open"`` matches any ``open(...)``; ``"open(oven)"`` matches only itself."""
    if "(" in pattern:
        return pattern.replace(" ", "") == action.replace(" ", "")
    return parse_action(action)[0] == pattern


@dataclass
class Disturbance:
    say: str
    add: tuple[str, ...] = ()
    remove: tuple[str, ...] = ()
    at_tick: int | None = None
    during: str | None = None
    after_ticks: int = 1
    times: int = 1
    act: str | None = None
    params: dict = field(default_factory=dict)
    stage: str | None = None
    happened: int = 0

    def due(self, tick: int, action: str | None, elapsed: int, stage: str | None = None) -> bool:
        """Whether it happens now: at its tick, or while ``action`` runs once it has run
        ``after_ticks`` ticks (and, when the disturbance names a stage and the world reports
        one, once the skill is in that stage)."""
        if self.happened >= self.times:
            return False
        if self.at_tick is not None:
            return self.at_tick == tick
        if action is None or self.during is None or not action_matches(self.during, action):
            return False
        if self.stage is not None and stage is not None:
            return stage == self.stage and elapsed >= max(1, self.after_ticks)
        return elapsed == max(1, self.after_ticks)


@dataclass
class Failure:
    action: str
    times: int = 1
    reason: str = "scripted failure"
    happened: int = 0


@dataclass
class Scenario:
    description: str = ""
    initial_add: tuple[str, ...] = ()
    initial_remove: tuple[str, ...] = ()
    disturbances: list[Disturbance] = field(default_factory=list)
    failures: list[Failure] = field(default_factory=list)
    ticks: dict[str, int] = field(default_factory=dict)
    path: str = ""

    def fail_now(self, action: str) -> str | None:
        """The reason if ``action`` is scripted to fail this time (counts the failure)."""
        for failure in self.failures:
            if failure.happened < failure.times and action_matches(failure.action, action):
                failure.happened += 1
                return failure.reason
        return None

    def due(self, tick: int, action: str | None, elapsed: int, stage: str | None = None) -> list[Disturbance]:
        """The disturbances that happen now (each counted as happened)."""
        now = [d for d in self.disturbances if d.due(tick, action, elapsed, stage)]
        for d in now:
            d.happened += 1
        return now

    def ticks_for(self, action: str, default: int) -> int:
        if action in self.ticks:
            return self.ticks[action]
        name = parse_action(action)[0]
        return self.ticks.get(name, self.ticks.get("default", default))


_DISTURBANCE_KEYS = {"say", "add", "remove", "at_tick", "during", "after_ticks", "times", "act", "params", "stage"}
_FAILURE_KEYS = {"action", "times", "reason"}


def _strings(where: str, value) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ScenarioError(f"{where}: expected a list of fluent strings")
    return tuple(value)


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario file.

    Raises:
        ScenarioError: ``file: [[disturbance]] 2: unknown key 'at'`` and the like.
    """
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"{path}: no such scenario file")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: {exc}") from None
    known = {"description", "initial", "disturbance", "failure", "ticks"}
    for key in data:
        if key not in known:
            raise ScenarioError(f"{path}: unknown section {key!r} (known: {', '.join(sorted(known))})")
    initial = data.get("initial", {})
    scenario = Scenario(
        description=str(data.get("description", "")),
        initial_add=_strings(f"{path}: [initial] add", initial.get("add", [])),
        initial_remove=_strings(f"{path}: [initial] remove", initial.get("remove", [])),
        ticks={str(k): int(v) for k, v in data.get("ticks", {}).items()},
        path=str(path),
    )
    for i, item in enumerate(data.get("disturbance", []), 1):
        where = f"{path}: [[disturbance]] {i}"
        unknown = set(item) - _DISTURBANCE_KEYS
        if unknown:
            raise ScenarioError(f"{where}: unknown key {sorted(unknown)[0]!r} (known: {', '.join(sorted(_DISTURBANCE_KEYS))})")
        if ("at_tick" in item) == ("during" in item):
            raise ScenarioError(f"{where}: give exactly one of 'at_tick' or 'during'")
        if "stage" in item and "during" not in item:
            raise ScenarioError(f"{where}: 'stage' needs 'during' (the action whose stage it is)")
        if "params" in item and not isinstance(item["params"], dict):
            raise ScenarioError(f"{where}: 'params' must be a table, e.g. params = {{ yaw_deg = 3 }}")
        if "params" in item and "act" not in item:
            raise ScenarioError(f"{where}: 'params' needs 'act' (the act they are for)")
        if not any(k in item for k in ("add", "remove", "act")):
            raise ScenarioError(f"{where}: nothing happens: give 'add', 'remove' or 'act'")
        scenario.disturbances.append(Disturbance(
            say=str(item.get("say", "a person changes something")),
            add=_strings(f"{where} add", item.get("add", [])),
            remove=_strings(f"{where} remove", item.get("remove", [])),
            at_tick=item.get("at_tick"), during=item.get("during"),
            after_ticks=int(item.get("after_ticks", 1)), times=int(item.get("times", 1)),
            act=str(item["act"]) if "act" in item else None, params=dict(item.get("params", {})),
            stage=str(item["stage"]) if "stage" in item else None,
        ))
    for i, item in enumerate(data.get("failure", []), 1):
        where = f"{path}: [[failure]] {i}"
        unknown = set(item) - _FAILURE_KEYS
        if unknown or "action" not in item:
            raise ScenarioError(f"{where}: needs 'action' (and optionally 'times', 'reason'), got {sorted(item)}")
        scenario.failures.append(Failure(str(item["action"]), int(item.get("times", 1)), str(item.get("reason", "scripted failure"))))
    return scenario
