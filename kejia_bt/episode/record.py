"""Write and read episode records (``kejia run --log FILE.jsonl``), format version 1.

A record is JSON lines, each an object with ``event`` (its type), ``tick`` and ``time`` (the
world's clock). The first line is ``Run`` (what ran: the tree, the world kind, the scenario,
the seed, the executive's options, ``dt``); then, in the order they happened:

* ``Tree``: the tree's shape changed (the first tick; a replan grafted a new subtree). New nodes
  are described once, with an id (1, 2, ... in the order first seen, depth first: a replan's
  new nodes get new ids, appended) and their parent; ``children`` is the whole current shape.
* the executive's and the world's events (:mod:`kejia_bt.events`: ``PlanMade``,
  ``ConflictDetected``, ``Replanned``, ``Disturbance``, ``Done`` ...), as ``Event.to_json``;
* ``Plan``: the plan a ``PlanMade`` installed, with its predicted states (``initial`` and each
  step's ``add``/``remove``) and the fluents perception can report (``observable``);
* ``Tick``: after each tick, what changed in it: ``nodes`` (id -> [status, feedback], only the
  nodes whose status or feedback changed, nodes replaced by a replan included), ``percepts``
  (every read of the percept in the tick, run-length coded: ``[reads, add, remove]`` relative
  to the read before), ``skills`` (each skill step: ``[action, status, feedback, failure]``),
  ``belief`` (per plan node id, ``{"add", "remove"}`` of its predicted state);
* ``Frame``: a camera picture (JPEG, base64) at the rate asked for (``--frames HZ``).

The last line is the executive's ``Done`` event, with ``wall_s``: the run's wall-clock seconds.

Everything a replay needs to re-drive the executive is there: the percepts it read and the
skill outcomes it got, tick by tick (:mod:`kejia_bt.episode.replay`). ``episode.schema.json``
is the format's JSON Schema; :func:`load_episode` checks a file against it.
"""

from __future__ import annotations

import base64
import gzip
import json
import os
import time
import zlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import py_trees

from kejia_bt.errors import KejiaError, clip
from kejia_bt.events import Done, Event, PlanMade
from kejia_bt.planning.state import WorldState

FORMAT = "kejia-episode"
VERSION = 1
SCHEMA_PATH = Path(__file__).with_name("episode.schema.json")
MAX_LINE = 64 * 1024 * 1024  # a line longer than this is refused when read (a frame is far smaller)


class EpisodeError(KejiaError):
    """An episode record that is missing, not JSON, of another format or version, or breaks the schema."""


# --- node descriptions ------------------------------------------------------------------------

def node_type(node: py_trees.behaviour.Behaviour) -> tuple[str, str]:
    """``(tag, kind)``: the BT.CPP v4 tag a node is written as and its kind (Action, Condition,
    Control, Decorator)."""
    from kejia_bt.bt.behaviours import ActionLeaf, GoalCheck, StepGuard
    from kejia_bt.bt.plan_node import PlanNode
    from kejia_bt.bt.timers import WorldTimeout

    b, c, d = py_trees.behaviours, py_trees.composites, py_trees.decorators
    if isinstance(node, PlanNode):
        return "Plan", "Control"  # a graft point: each plan it ran is one of its children in a .btlog
    if isinstance(node, StepGuard):
        return "StepGuard", "Decorator"
    if isinstance(node, ActionLeaf):
        return "Skill", "Action"
    if isinstance(node, GoalCheck):
        return "GoalCheck", "Condition"
    if isinstance(node, WorldTimeout):
        return "Timeout", "Decorator"
    if isinstance(node, c.Sequence):
        return ("Sequence" if node.memory else "ReactiveSequence"), "Control"
    if isinstance(node, c.Selector):
        return ("Fallback" if node.memory else "ReactiveFallback"), "Control"
    if isinstance(node, c.Parallel):
        return "Parallel", "Control"
    named: dict[type, str] = {d.Retry: "RetryUntilSuccessful", d.Inverter: "Inverter", d.FailureIsSuccess: "ForceSuccess",
             d.SuccessIsFailure: "ForceFailure", b.Success: "AlwaysSuccess", b.Failure: "AlwaysFailure",
             b.Running: "AlwaysRunning"}
    for cls, tag in named.items():
        if isinstance(node, cls):
            return tag, "Action" if not node.children and not isinstance(node, d.Decorator) else "Decorator"
    if isinstance(node, d.Decorator):
        return type(node).__name__, "Decorator"
    if isinstance(node, c.Composite):
        return type(node).__name__, "Control"
    return type(node).__name__, "Action"


def _describe(node: py_trees.behaviour.Behaviour, ident: int, parent: int | None) -> dict[str, Any]:
    tag, kind = node_type(node)
    out: dict[str, Any] = {"id": ident, "parent": parent, "name": node.name, "type": tag, "kind": kind}
    step, action, duration = (getattr(node, name, None) for name in ("step", "action", "duration"))
    if step is not None and hasattr(step, "index"):
        out["step"] = step.index
        out["action"] = step.action
    elif isinstance(action, str):
        out["action"] = action
    if tag == "Timeout" and isinstance(duration, (int, float)):
        out["msec"] = round(duration * 1000)
    if tag == "Plan":
        plan: Any = node
        out.update(domain=str(plan.domain), instance=str(plan.instance or ""), goal=";".join(plan.goals))
    return out


def preorder(root: py_trees.behaviour.Behaviour):
    """The nodes depth first, each before its children (py_trees' ``iterate`` yields children first)."""
    stack = [root]
    while stack:
        node = stack.pop()
        yield node
        stack.extend(reversed(node.children))


def _sorted(fluents: Iterable[str]) -> list[str]:
    return sorted(fluents)


# --- recording --------------------------------------------------------------------------------

class RecordingWorld:
    """A world seen through a recorder: every percept read and every skill step is written down.

    Everything else is the wrapped world's (attributes are looked up on it)."""

    def __init__(self, world, recorder: EpisodeRecorder) -> None:
        self.__dict__["_world"] = world
        self.__dict__["_recorder"] = recorder

    def __getattr__(self, name: str) -> Any:
        return getattr(self._world, name)

    def __setattr__(self, name: str, value: Any) -> None:
        setattr(self._world, name, value)

    @property
    def wrapped(self):
        return self._world

    def perceive(self) -> WorldState:
        percept = self._world.perceive()
        self._recorder.read(percept)
        return percept

    def skill(self, action: str):
        return _RecordedSkill(self._world.skill(action), self._recorder)


class _RecordedSkill:
    """A skill whose every step's outcome is recorded."""

    def __init__(self, skill, recorder: EpisodeRecorder) -> None:
        self.__dict__["_skill"] = skill
        self.__dict__["_recorder"] = recorder

    def __getattr__(self, name: str) -> Any:
        return getattr(self._skill, name)

    def __setattr__(self, name: str, value: Any) -> None:
        setattr(self._skill, name, value)

    def step(self):
        status = self._skill.step()
        self._recorder.skill_step(self._skill.action, status.value, self._skill.feedback, self._skill.failure)
        return status


Camera = Callable[[Any], Any]  # world -> an RGB picture (H x W x 3, uint8)


class EpisodeRecorder:
    """Writes an episode record while the executive runs.

    Use: ``world = recorder.wrap(world)`` before the executive is made, ``recorder.attach(root,
    executive)``, ``executive.listeners.append(recorder.event)`` (and the world's listeners),
    ``recorder.tick(root, world)`` after every tick, ``recorder.close()`` at the end.

    Args:
        path: the file to write (None: keep the lines in :attr:`lines` only).
        header: what ran (tree, world, scenario, seed, options), written in the ``Run`` line.
        camera: takes a picture of the world (``Frame`` lines), or None.
        frame_rate: pictures per second of world time (with ``camera``).
        keep: keep the lines in memory too (the live view, ``--btlog``).
    """

    def __init__(self, path: str | os.PathLike[str] | None, header: dict[str, Any], *, camera: Camera | None = None,
                 frame_rate: float | None = None, keep: bool = False, frame_height: int = 240) -> None:
        self.path = Path(path) if path is not None else None
        self.file: IO[str] | None = open(self.path, "w", encoding="utf-8") if self.path is not None else None
        self.keep = keep or self.path is None
        self.lines: list[dict[str, Any]] = []
        self.listeners: list[Callable[[dict[str, Any]], None]] = []  # each line, as written (the live view)
        self.camera = camera
        self.frame_period = 1.0 / frame_rate if camera is not None and frame_rate else None
        self.frame_height = frame_height
        self.next_frame = 0.0
        self.frames = 0
        self.world = None
        self.root: py_trees.behaviour.Behaviour | None = None
        self.executive = None
        self.started = time.perf_counter()
        self._ids: dict[Any, int] = {}  # node uuid -> id
        self._nodes: dict[int, py_trees.behaviour.Behaviour] = {}  # every node ever seen
        self._shown: dict[int, tuple[str, str]] = {}
        self._described: set[int] = set()
        self._shape: dict[int, list[int]] | None = None
        self._reads: list[list[Any]] = []
        self._last_read: frozenset[str] = frozenset()
        self._skills: list[list[str]] = []
        self._beliefs: dict[int, frozenset[str]] = {}
        self._write({"event": "Run", "tick": 0, "time": 0.0, "format": FORMAT, "version": VERSION,
                     "started_us": int(time.time() * 1e6), **header})

    # the world and the tree

    def wrap(self, world) -> RecordingWorld:
        self.world = world
        return RecordingWorld(world, self)

    def attach(self, root: py_trees.behaviour.Behaviour, executive=None) -> None:
        self.root = root
        self.executive = executive
        self._tree_line(root, {"tick": 0, "time": 0.0})  # the tree file's nodes: 1, 2, ... depth first

    # what the world and the executive say

    def read(self, percept: WorldState) -> None:
        fluents = percept.fluents
        if self._reads and fluents == self._last_read:
            self._reads[-1][0] += 1
        else:
            self._reads.append([1, _sorted(fluents - self._last_read), _sorted(self._last_read - fluents)])
        self._last_read = fluents

    def skill_step(self, action: str, status: str, feedback: str, failure: str) -> None:
        self._skills.append([action, status, feedback or "", failure or ""])

    def event(self, event: Event) -> None:
        line = event.to_json()
        if isinstance(event, Done):
            line["wall_s"] = round(time.perf_counter() - self.started, 6)
        self._write(line)
        if isinstance(event, PlanMade) and self.root is not None:
            self._plan_line(event)

    def _plan_line(self, event: PlanMade) -> None:
        from kejia_bt.bt.plan_node import PlanNode

        assert self.root is not None
        node = next((n for n in self.root.iterate() if isinstance(n, PlanNode) and n.name == event.node), None)
        if node is None or node.plan is None:
            return
        plan = node.plan
        observable: frozenset[str] = frozenset()
        if self.executive is not None:
            try:
                observable = self.executive.planner(node).observable
            except Exception:  # a scripted planner in a test may have none
                observable = frozenset(getattr(self.executive.planner(node), "observable", ()))
        self._write({"event": "Plan", "tick": event.tick, "time": event.time, "node": self._id(node),
                     "name": node.name, "reason": event.reason, "initial": _sorted(plan.initial.fluents),
                     "goals": list(plan.goals), "observable": _sorted(observable),
                     "steps": [{"index": s.index, "action": s.action, "add": _sorted(s.added), "remove": _sorted(s.removed)}
                               for s in plan.steps]})

    # every tick

    def _id(self, node: py_trees.behaviour.Behaviour) -> int:
        ident = self._ids.get(node.id)
        if ident is None:
            ident = self._ids[node.id] = len(self._ids) + 1
            self._nodes[ident] = node
        return ident

    def _tree_line(self, root: py_trees.behaviour.Behaviour, stamp: dict[str, Any]) -> None:
        """A ``Tree`` line if the tree's shape changed (new nodes get the next ids, depth first)."""
        new: list[dict[str, Any]] = []
        nodes = list(preorder(root))
        for node in nodes:
            ident = self._id(node)
            if ident not in self._described:
                self._described.add(ident)
                new.append(_describe(node, ident, self._ids[node.parent.id] if node.parent is not None else None))
        shape = {self._ids[n.id]: [self._ids[c.id] for c in n.children] for n in nodes if n.children}
        if shape != self._shape or new:
            self._write({"event": "Tree", **stamp, "root": self._ids[root.id], "nodes": new,
                         "children": {str(k): v for k, v in shape.items()}})
            self._shape = shape

    def tick(self, root: py_trees.behaviour.Behaviour, world) -> None:
        from kejia_bt.bt.plan_node import PlanNode

        stamp = {"tick": world.tick, "time": world.time}  # not rounded: a replay reads the same clock
        self._tree_line(root, stamp)
        changed = {}
        for ident, node in self._nodes.items():
            now = (node.status.value, node.feedback_message or "")
            if self._shown.get(ident) != now:
                changed[str(ident)] = list(now)
                self._shown[ident] = now
        line: dict[str, Any] = {"event": "Tick", **stamp, "nodes": changed}
        if self._reads:
            line["percepts"] = self._reads
        if self._skills:
            line["skills"] = self._skills
        beliefs = {}
        for node in root.iterate():
            if isinstance(node, PlanNode) and node.belief is not None:
                ident = self._ids[node.id]
                fluents = node.belief.fluents
                before = self._beliefs.get(ident, frozenset())
                if fluents != before or ident not in self._beliefs:
                    beliefs[str(ident)] = {"add": _sorted(fluents - before), "remove": _sorted(before - fluents)}
                    self._beliefs[ident] = fluents
        if beliefs:
            line["belief"] = beliefs
        self._write(line)
        self._reads, self._skills = [], []
        if self.frame_period is not None and world.time + 1e-9 >= self.next_frame:
            self.next_frame = world.time + self.frame_period
            self._frame(stamp)

    def _frame(self, stamp: dict[str, Any]) -> None:
        import cv2

        if self.camera is None:
            return
        picture = self.camera(self.world)
        if picture is None:
            return
        h, w = picture.shape[:2]
        if h > self.frame_height:
            picture = cv2.resize(picture, (max(1, round(w * self.frame_height / h)), self.frame_height),
                                 interpolation=cv2.INTER_AREA)
        ok, data = cv2.imencode(".jpg", cv2.cvtColor(picture, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, 70])
        if ok:
            self.frames += 1
            self._write({"event": "Frame", **stamp, "mime": "image/jpeg",
                         "width": int(picture.shape[1]), "height": int(picture.shape[0]),
                         "data": base64.b64encode(data.tobytes()).decode("ascii")})

    def close(self) -> None:
        if self.file is not None:
            self.file.close()
            self.file = None

    def discard(self) -> None:
        """Close and remove the file: the run it was recording ended in a fault."""
        if self.file is not None:
            self.file.close()
            self.file = None
        if self.path is not None:
            try:
                os.unlink(self.path)
            except OSError:
                pass

    def _write(self, line: dict[str, Any]) -> None:
        if self.keep:
            self.lines.append(line)
        if self.file is not None:
            self.file.write(json.dumps(line, separators=(",", ":")) + "\n")
        for listener in self.listeners:
            listener(line)


# --- reading ----------------------------------------------------------------------------------

@dataclass
class Episode:
    """An episode record read back: its lines (dicts), the ``Run`` line first."""

    path: str
    lines: list[dict[str, Any]] = field(default_factory=list)

    @property
    def header(self) -> dict[str, Any]:
        return self.lines[0]

    def of(self, kind: str) -> list[dict[str, Any]]:
        return [line for line in self.lines if line["event"] == kind]

    @property
    def done(self) -> dict[str, Any] | None:
        """The ``Done`` line (None when the run did not finish)."""
        ends = self.of("Done")
        return ends[-1] if ends else None


_schema_validator = None


def validator():
    """A ``jsonschema`` validator of one line (None when jsonschema is not installed)."""
    global _schema_validator
    if _schema_validator is None:
        try:
            import jsonschema
        except ImportError:
            return None
        schema = json.loads(SCHEMA_PATH.read_text(encoding="utf-8"))
        _schema_validator = jsonschema.Draft202012Validator(schema)
    return _schema_validator


def check_line(line: Any, where: str) -> None:
    """Raise EpisodeError ``where: what`` when ``line`` breaks the schema."""
    check = validator()
    if check is not None:
        error = next(iter(sorted(check.iter_errors(line), key=lambda e: (len(e.path), str(e.path)))), None)
        if error is not None:
            at = "/".join(str(p) for p in error.absolute_path)
            raise EpisodeError(f"{where}: {clip(error.message, 160)}{' at ' + at if at else ''} (episode.schema.json)")
        return
    if not isinstance(line, dict) or not isinstance(line.get("event"), str) or not isinstance(line.get("tick"), int) \
            or not isinstance(line.get("time"), (int, float)):
        raise EpisodeError(f"{where}: a line needs event (text), tick (whole number) and time (number)")


def load_episode(path: str | os.PathLike[str], *, validate: bool = True) -> Episode:
    """Read an episode record.

    Raises:
        EpisodeError: ``file:line: what`` for a missing or unreadable file, a line that is not
            JSON, a first line that is not a version-1 ``Run`` line, or a line that breaks the schema.
    """
    path = Path(path)
    where = str(path)
    if not path.exists():
        raise EpisodeError(f"{where}: no such file")
    if path.is_dir():
        raise EpisodeError(f"{where}: is a folder, not an episode record (kejia replay DIR --check reads folders)")
    episode = Episode(where)
    try:
        with (gzip.open(path, "rb") if path.suffix == ".gz" else open(path, "rb")) as f:
            for number, raw in enumerate(f, 1):
                if len(raw) > MAX_LINE:
                    raise EpisodeError(f"{where}:{number}: a line of {len(raw):,} bytes (at most {MAX_LINE:,})")
                if not raw.strip():
                    continue
                try:
                    line = json.loads(raw.decode("utf-8"))
                except UnicodeDecodeError:
                    raise EpisodeError(f"{where}:{number}: not UTF-8 text") from None
                except json.JSONDecodeError as exc:
                    raise EpisodeError(f"{where}:{number}:{exc.colno}: not JSON: {exc.msg}") from None
                if number == 1 or not episode.lines:
                    _check_header(line, f"{where}:{number}")
                if validate:
                    check_line(line, f"{where}:{number}")
                episode.lines.append(line)
    except (OSError, EOFError, zlib.error) as exc:  # gzip.BadGzipFile is an OSError
        raise EpisodeError(f"{where}: cannot be read: {getattr(exc, 'strerror', None) or exc}") from None
    if not episode.lines:
        raise EpisodeError(f"{where}:1: the file is empty: an episode record starts with a Run line")
    return episode


def _check_header(line: Any, where: str) -> None:
    if not isinstance(line, dict) or line.get("event") != "Run":
        raise EpisodeError(f"{where}: not an episode record: the first line must be a Run line "
                           f"({{\"event\": \"Run\", \"format\": \"{FORMAT}\", \"version\": {VERSION}, ...}})")
    if line.get("format") != FORMAT or "version" not in line:
        raise EpisodeError(f"{where}: a log of an older kejia (no format/version): record the run again "
                           f"with kejia run --log FILE.jsonl")
    if line.get("version") != VERSION:
        raise EpisodeError(f"{where}: episode format version {clip(str(line.get('version')), 20)}; "
                           f"this kejia reads version {VERSION}")
