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

    [expect]                       # what the run must end with (``kejia eval`` scores it;
    outcome = "success"            # "success", "no plan", "gave up" or "failed")
    reason = "..."                 # optional: the explanation expected (a no plan's)

The simulated kitchen reads the same file: where a disturbance's meaning is the same (a person
closes the door, moves the cup), it acts it out physically (``sim/people/``), and it performs
the ``act`` entries (push the arm, turn a camera, offset a joint, add backlash or sensor noise,
move the oven, a person standing in the way). The symbolic world has no body or sensors: an
``act`` there changes nothing but is still reported as a disturbance, and ``stage`` is ignored
(its skills have no stages; ``after_ticks`` still counts).
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from kejia_bt.errors import KejiaError, printable, quoted
from kejia_bt.inputs import read_text
from kejia_bt.planning.state import normalise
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
    line: int = 0  # where the file has it (0: not from a file)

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
    line: int = 0


@dataclass
class Scenario:
    description: str = ""
    initial_add: tuple[str, ...] = ()
    initial_remove: tuple[str, ...] = ()
    disturbances: list[Disturbance] = field(default_factory=list)
    failures: list[Failure] = field(default_factory=list)
    ticks: dict[str, int] = field(default_factory=dict)
    path: str = ""
    lines: dict[str, int] = field(default_factory=dict)  # "initial", "ticks.NAME" -> line
    expect_outcome: str | None = None  # [expect] outcome: what the run must end with (None: not said)
    expect_reason: str = ""

    def at(self, line: int | str) -> str:
        """``file:line`` of a line number or of a key of :attr:`lines` (``file:1`` if unknown)."""
        number = line if isinstance(line, int) else self.lines.get(line, 1)
        return f"{self.path or '<scenario>'}:{number or 1}"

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
_INITIAL_KEYS = {"add", "remove"}
_EXPECT_KEYS = {"outcome", "reason"}
OUTCOMES = ("success", "no plan", "gave up", "failed")
"""The values of ``[expect] outcome`` (:class:`kejia_bt.events.Outcome`'s)."""

MAX_TICKS_PER_ACTION = 1000
"""The most ticks one action may take (``[ticks]``, ``--ticks-per-action``)."""


class _Lines:
    """Where the keys of a TOML file are (tomllib tells values, not lines): the line of each
    ``[table]`` / ``[[array]]`` header (the n-th of its name) and of each ``key =`` under it."""

    _HEADER = re.compile(r"^\s*(\[\[?)\s*([^\]]*?)\s*\]")
    _KEY = re.compile(r"""^\s*("[^"]*"|'[^']*'|[A-Za-z0-9_-]+)\s*=""")

    def __init__(self, text: str) -> None:
        self.headers: dict[tuple[str, int], int] = {}
        self.keys: dict[tuple[str, int, str], int] = {}
        counts: dict[str, int] = {}
        section, index = "", 0
        for number, line in enumerate(text.splitlines(), 1):
            m = self._HEADER.match(line)
            if m:
                section = m.group(2).strip().strip("\"'")
                index = counts[section] = counts.get(section, 0) + 1 if m.group(1) == "[[" else 1
                self.headers.setdefault((section, index), number)
                continue
            m = self._KEY.match(line)
            if m:
                self.keys.setdefault((section, index, m.group(1).strip("\"'")), number)

    def line(self, section: str = "", index: int = 1, key: str | None = None) -> int:
        if key is not None and (section, index, key) in self.keys:
            return self.keys[(section, index, key)]
        if section and key is None and ("", 1, section) in self.keys:  # disturbance = [...] inline
            return self.keys[("", 1, section)]
        if (section, index) in self.headers:
            return self.headers[(section, index)]
        return self.keys.get(("", 1, section), 1)


class _Reader:
    """Typed values of a scenario file, each fault ``file:line: [[table]] n: what``."""

    def __init__(self, path: Path, text: str) -> None:
        self.path = path
        self.lines = _Lines(text)

    def fail(self, section: str, index: int | None, key: str | None, what: str) -> ScenarioError:
        line = self.lines.line(section, index or 1, key)
        table = f"[[{section}]] {index}" if index else (f"[{section}]" if section else "")
        head = f"{self.path}:{line}:"
        return ScenarioError(f"{head} {table + ': ' if table else ''}{f'{key!r}: ' if key else ''}{what}")

    def string(self, item: dict, key: str, section: str, index: int | None, default: str | None = None) -> str | None:
        """A string value, its control characters escaped (it is echoed in the live view and logs)."""
        value = item.get(key, default)
        if value is not None and not isinstance(value, str):
            raise self.fail(section, index, key, f"must be a string, not {_kind(value)}")
        return printable(value) if value is not None else None

    def count(self, item: dict, key: str, section: str, index: int | None, default: int | None, low: int,
              high: int | None = None) -> int | None:
        value = item.get(key, default)
        if value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(section, index, key, f"must be a whole number, not {_kind(value)}")
        if value < low or (high is not None and value > high):
            bound = f"from {low:,} to {high:,}" if high is not None else f"at least {low:,}"
            raise self.fail(section, index, key, f"must be {bound}, not {value:,}")
        return value

    def fluents(self, item: dict, key: str, section: str, index: int | None) -> tuple[str, ...]:
        value = item.get(key, [])
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise self.fail(section, index, key, f"expected a list of fluent strings, not {_kind(value)}")
        out = []
        for text in value:
            try:
                out.append(normalise(text))
            except ValueError as exc:
                raise self.fail(section, index, key, f"{quoted(text)} is not a ground fluent: {exc}") from None
        return tuple(out)

    def action(self, item: dict, key: str, section: str, index: int | None) -> str | None:
        value = self.string(item, key, section, index)
        if value is None:
            return None
        if not re.fullmatch(r"[a-z_][A-Za-z0-9_']*", value.strip()):
            try:
                normalise(value)
            except ValueError as exc:
                raise self.fail(section, index, key, f"{quoted(value)} is neither an action's name nor a ground "
                                                     f"action: {exc}") from None
        return value.strip()

    def table(self, data: dict, key: str) -> dict:
        value = data.get(key, {})
        if not isinstance(value, dict):
            raise self.fail("", None, key, f"must be a table ([{key}]), not {_kind(value)}")
        return value

    def tables(self, data: dict, key: str) -> list[dict]:
        value = data.get(key, [])
        if not isinstance(value, list):
            raise self.fail("", None, key, f"must be tables ([[{key}]]), not {_kind(value)}")
        for i, item in enumerate(value, 1):
            if not isinstance(item, dict):
                raise self.fail(key, i, None, f"must be a table, not {_kind(item)}")
        return value


def _kind(value) -> str:
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, str):
        return f"the string {quoted(value, 40)}"
    if isinstance(value, (int, float)):
        return f"the number {value}"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a table"
    return type(value).__name__


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario file.

    Raises:
        ScenarioError: ``file:line: [[disturbance]] 2: unknown key 'at'`` and the like: a file
            that is not UTF-8 TOML, an unknown section or key, a value of the wrong type or out
            of range, a fluent that is not a ground term.
    """
    path = Path(path)
    text = read_text(path, "scenario file", ScenarioError)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"\(at line (\d+), column (\d+)\)$", str(exc))
        what = re.sub(r"\s*\(at line \d+, column \d+\)$", "", str(exc))
        raise ScenarioError(f"{path}:{m.group(1)}:{m.group(2)}: {what}" if m else f"{path}:1: {exc}") from None
    except RecursionError:
        raise ScenarioError(f"{path}:{_deepest_line(text)}: values nest too deep") from None
    read = _Reader(path, text)
    known = {"description", "initial", "disturbance", "failure", "ticks", "expect"}
    for key in data:
        if key not in known:
            raise read.fail("", None, None, f"unknown section {quoted(key, 40)} (known: {', '.join(sorted(known))})")
    initial = read.table(data, "initial")
    for key in initial:
        if key not in _INITIAL_KEYS:
            raise read.fail("initial", None, key, f"unknown key (known: {', '.join(sorted(_INITIAL_KEYS))})")
    ticks = read.table(data, "ticks")
    expect = read.table(data, "expect")
    for key in expect:
        if key not in _EXPECT_KEYS:
            raise read.fail("expect", None, key, f"unknown key (known: {', '.join(sorted(_EXPECT_KEYS))})")
    outcome = read.string(expect, "outcome", "expect", None)
    if expect and outcome not in OUTCOMES:
        raise read.fail("expect", None, "outcome", f"must be one of {', '.join(map(repr, OUTCOMES))}, not "
                                                   f"{quoted(outcome, 40) if outcome is not None else 'missing'}")
    scenario = Scenario(
        description=read.string(data, "description", "", None, "") or "",
        initial_add=read.fluents(initial, "add", "initial", None),
        initial_remove=read.fluents(initial, "remove", "initial", None),
        ticks={str(k): read.count(ticks, k, "ticks", None, None, 1, MAX_TICKS_PER_ACTION) for k in ticks},  # type: ignore[misc]
        path=str(path),
        lines={"initial": read.lines.line("initial"), **{f"ticks.{k}": read.lines.line("ticks", 1, k) for k in ticks}},
        expect_outcome=outcome, expect_reason=read.string(expect, "reason", "expect", None, "") or "",
    )
    for i, item in enumerate(read.tables(data, "disturbance"), 1):
        def fail(what: str, key: str | None = None, i: int = i) -> ScenarioError:
            return read.fail("disturbance", i, key, what)

        unknown = set(item) - _DISTURBANCE_KEYS
        if unknown:
            first = sorted(unknown)[0]
            raise fail(f"unknown key (known: {', '.join(sorted(_DISTURBANCE_KEYS))})", first)
        if ("at_tick" in item) == ("during" in item):
            raise fail("give exactly one of 'at_tick' or 'during'")
        if "stage" in item and "during" not in item:
            raise fail("'stage' needs 'during' (the action whose stage it is)", "stage")
        if "params" in item and not isinstance(item["params"], dict):
            raise fail("'params' must be a table, e.g. params = { yaw_deg = 3 }", "params")
        if "params" in item and "act" not in item:
            raise fail("'params' needs 'act' (the act they are for)", "params")
        if not any(k in item for k in ("add", "remove", "act")):
            raise fail("nothing happens: give 'add', 'remove' or 'act'")
        scenario.disturbances.append(Disturbance(
            say=read.string(item, "say", "disturbance", i, "a person changes something") or "",
            add=read.fluents(item, "add", "disturbance", i),
            remove=read.fluents(item, "remove", "disturbance", i),
            at_tick=read.count(item, "at_tick", "disturbance", i, None, 0),
            during=read.action(item, "during", "disturbance", i),
            after_ticks=read.count(item, "after_ticks", "disturbance", i, 1, 1) or 1,
            times=read.count(item, "times", "disturbance", i, 1, 1) or 1,
            act=read.string(item, "act", "disturbance", i), params=dict(item.get("params", {})),
            stage=read.string(item, "stage", "disturbance", i), line=read.lines.line("disturbance", i),
        ))
    for i, item in enumerate(read.tables(data, "failure"), 1):
        unknown = set(item) - _FAILURE_KEYS
        if unknown or "action" not in item:
            raise read.fail("failure", i, None, f"needs 'action' (and optionally 'times', 'reason'), got "
                                                f"{', '.join(quoted(k, 20) for k in sorted(item)) or 'nothing'}")
        scenario.failures.append(Failure(read.action(item, "action", "failure", i) or "",
                                         read.count(item, "times", "failure", i, 1, 1) or 1,
                                         read.string(item, "reason", "failure", i, "scripted failure") or "",
                                         line=read.lines.line("failure", i)))
    return scenario


def _deepest_line(text: str) -> int:
    """The line where brackets nest deepest (roughly: strings are not told apart)."""
    depth, best, line, best_line = 0, -1, 1, 1
    for ch in text:
        if ch == "\n":
            line += 1
        elif ch in "[{":
            depth += 1
            if depth > best:
                best, best_line = depth, line
        elif ch in "]}":
            depth -= 1
    return best_line
