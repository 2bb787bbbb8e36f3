"""Tree files in the BehaviorTree.CPP v4 XML format (they open in Groot2).

py_trees 2.6 ships an experimental reader for this format, but its node classes must be
PortsMixin subclasses wired through blackboard remappings, and its errors carry neither file nor
line. This module reads the same format with expat, so every fault names ``file:line`` and the
node path, and builds plain py_trees nodes. The built-in node types::

    <Sequence> <Fallback> (alias <Selector>)      composites (children in order)
    <Retry num_attempts="3"> (alias <RetryUntilSuccessful>)
    <Timeout msec="5000">                         on the world's clock
    <Inverter> <ForceSuccess> <ForceFailure>      decorators
    <Plan domain=".." instance=".." goal="a; b" constraints=":- ...t. :- ...t." horizon="30"/>
    <Skill action="open(oven)"/>                  one skill, no plan around it
    <AlwaysSuccess/> <AlwaysFailure/>
    <SubTree ID="Other"/>                         another <BehaviorTree> of the same file

Paths in ``domain`` and ``instance`` are relative to the tree file. Every node takes ``name``.

Node types are registered with their ports (the attributes they take: required or with a
default, and a type), so any module adds its own without editing this one::

    register_node_type("BatteryAbove", lambda node: BatteryAbove(node.name, node.ports["percent"]),
                       ports=[Port("percent", float)])

A missing or unknown port, a value of the wrong type, or children where none are taken are
located errors (``file:line: node/path: message``) from the registered ports.

Limits: elements nest at most :data:`MAX_DEPTH` deep, and a tree, its SubTrees expanded, has at
most :data:`MAX_NODES` nodes (SubTree references multiply: ten levels of six references each
would be 60 million); a file declares no DOCTYPE (no entities to expand or fetch).
"""

from __future__ import annotations

import math
import re
import xml.parsers.expat
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal

import py_trees
from py_trees.common import Status

from kejia_bt.bt.behaviours import ActionLeaf
from kejia_bt.bt.plan_node import PlanNode
from kejia_bt.bt.timers import WorldTimeout
from kejia_bt.errors import KejiaError, clip, close_matches, printable, quoted
from kejia_bt.inputs import file_problem, read_bytes
from kejia_bt.planning.plan import Constraint

MAX_DEPTH = 100
"""The deepest a tree may nest (elements in the file, and with its SubTrees expanded)."""

MAX_NODES = 10_000
"""The most nodes a tree may have with its SubTrees expanded."""

MAX_ATTEMPTS = 1000
"""The most attempts of a ``<Retry>``."""


class TreeFileError(KejiaError):
    """A tree file that does not parse or names an unknown node or port."""


@dataclass
class _Element:
    tag: str
    attrs: dict[str, str]
    line: int
    children: list[_Element] = field(default_factory=list)


def _read_xml(path: Path) -> _Element:
    parser = xml.parsers.expat.ParserCreate()
    stack: list[_Element] = []
    root: list[_Element] = []

    def end(tag):
        stack.pop()

    count = [0]

    def start(tag, attrs):
        if len(stack) >= MAX_DEPTH:
            raise TreeFileError(f"{path}:{parser.CurrentLineNumber}: elements nest more than {MAX_DEPTH} deep")
        count[0] += 1
        if count[0] > MAX_NODES * 2:
            raise TreeFileError(f"{path}:{parser.CurrentLineNumber}: more than {MAX_NODES * 2:,} elements")
        element = _Element(tag, dict(attrs), parser.CurrentLineNumber)
        (stack[-1].children if stack else root).append(element)
        stack.append(element)

    def doctype(name, *_):
        raise TreeFileError(f"{path}:{parser.CurrentLineNumber}: a tree file takes no DOCTYPE (no entities to expand)")

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.StartDoctypeDeclHandler = doctype
    data = read_bytes(path, "tree file", TreeFileError)
    try:
        parser.Parse(data, True)
    except xml.parsers.expat.ExpatError as exc:
        raise TreeFileError(f"{path}:{exc.lineno}:{exc.offset + 1}: {xml.parsers.expat.ErrorString(exc.code)}") from None
    return root[0]


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED: Any = _Required()
"""The default of a port that must be given."""

_TYPE_NAMES: dict[Any, str] = {int: "an integer", float: "a number", bool: "true or false", str: "text"}


def _boolean(text: str) -> bool:
    word = text.strip().lower()
    if word in ("true", "1", "yes"):
        return True
    if word in ("false", "0", "no"):
        return False
    raise ValueError(text)


@dataclass(frozen=True)
class Port:
    """An attribute a node type takes.

    Args:
        name: the attribute's name in the XML.
        type: ``str``, ``int``, ``float``, ``bool`` (true/false, 1/0, yes/no) or any function of
            the text that raises ``ValueError`` for a bad value.
        default: the value when the attribute is absent; :data:`REQUIRED` (the default): it must be given.
        description: what it means (for documentation).
        low, high: the smallest and largest value of a number (``int`` or ``float``; a ``float``
            must be finite in any case).
    """

    name: str
    type: Callable[[str], Any] = str
    default: Any = REQUIRED
    description: str = ""
    low: float | None = None
    high: float | None = None

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def parse(self, text: str) -> Any:
        """The attribute's value; ``ValueError`` with what was expected when it is not one
        (a type may raise :class:`PortValueError` to say what itself)."""
        convert = _boolean if self.type is bool else self.type
        kind = _TYPE_NAMES.get(self.type) or f"a {getattr(self.type, '__name__', 'value')}"
        if self.low is not None or self.high is not None:
            kind += f" from {self.low:,} to {self.high:,}" if self.low is not None and self.high is not None else (
                f" of at least {self.low:,}" if self.low is not None else f" of at most {self.high:,}")
        try:
            value = convert(text)
        except (ValueError, TypeError):
            raise ValueError(f"port {self.name!r} must be {kind}, not {quoted(text)}") from None
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"port {self.name!r} must be {kind} (a finite number), not {quoted(text)}")
        if isinstance(value, (int, float)) and not isinstance(value, bool) and (
                (self.low is not None and value < self.low) or (self.high is not None and value > self.high)):
            raise ValueError(f"port {self.name!r} must be {kind}, not {quoted(text)}")
        return value


NAME = Port("name", default=None, description="the node's name (default: its tag); made unique in the tree")

Children = Literal["none", "one", "any"]


@dataclass
class NodeSpec:
    """What a node type's builder gets for one element of a tree file.

    Attributes:
        tag: the element's tag.
        name: the node's name, unique in the tree (``name`` or the tag, numbered on repeats).
        ports: every port of the node type: the file's value (parsed to the port's type) or the default.
        children: the children, already built (none, one or any, as the node type takes).
        file, line: where the element is.
        where: the node path (``/Main/heat/Plan``).
    """

    tag: str
    name: str
    ports: dict[str, Any]
    children: list[py_trees.behaviour.Behaviour]
    file: Path
    line: int
    where: str
    _builder: _Builder = field(repr=False)
    _depth: int = field(default=0, repr=False)
    _level: int = field(default=0, repr=False)  # how deep the node is, SubTrees expanded

    @property
    def origin(self) -> str:
        """``file:line: node/path``, for messages about the node later (at run time)."""
        return f"{self.file}:{self.line}: {self.where}"

    @property
    def child(self) -> py_trees.behaviour.Behaviour:
        """The one child of a node type that takes one."""
        return self.children[0]

    def fail(self, message: str) -> TreeFileError:
        """A located error about this node: ``raise node.fail("...")``."""
        return TreeFileError(f"{self.file}:{self.line}: {self.where}: {message}")

    def path(self, port: str) -> Path:
        """A port's value as a path relative to the tree file."""
        return self.file.parent / self.ports[port]

    def subtree(self, tree_id: str) -> py_trees.behaviour.Behaviour:
        """Build another ``<BehaviorTree>`` of the same file here."""
        trees = self._builder.trees
        if tree_id not in trees:
            raise self.fail(f"no <BehaviorTree ID={tree_id!r}>{close_matches(tree_id, trees)}")
        if self._depth > 16:
            raise self.fail("subtrees nest more than 16 deep (a cycle?)")
        return self._builder.tree(tree_id, self.where, self._depth + 1, self._level + 1)


@dataclass(frozen=True)
class NodeType:
    """A registered node type: its tag, builder, ports and how many children it takes."""

    tag: str
    builder: Callable[[NodeSpec], py_trees.behaviour.Behaviour]
    ports: tuple[Port, ...]
    children: Children = "none"
    description: str = ""

    def port_names(self) -> list[str]:
        return [p.name for p in self.ports]


_NODE_TYPES: dict[str, NodeType] = {}


def register_node_type(tag: str, builder: Callable[[NodeSpec], py_trees.behaviour.Behaviour],
                       ports: Iterable[Port] = (), *, children: Children = "none", description: str = "",
                       replace: bool = False) -> NodeType:
    """Make ``<tag .../>`` a node type of tree files.

    Args:
        tag: the XML tag.
        builder: makes the py_trees node from a :class:`NodeSpec` (raise ``node.fail(...)`` for
            a fault the ports cannot express).
        ports: the attributes it takes (``name`` is taken by every node type).
        children: ``"none"`` (a leaf), ``"one"`` (a decorator) or ``"any"`` (a composite).
        description: one line for documentation.
        replace: replace a node type of the same tag (else that is a ``ValueError``).
    """
    if children not in ("none", "one", "any"):
        raise ValueError(f"children must be 'none', 'one' or 'any', not {children!r}")
    ports = tuple(ports)
    names = [p.name for p in ports]
    if len(set(names)) != len(names):
        raise ValueError(f"<{tag}>: a port is named twice in {names}")
    if NAME.name not in names:
        ports = (*ports, NAME)
    if tag in _NODE_TYPES and not replace:
        raise ValueError(f"the node type <{tag}> is registered already (replace=True replaces it)")
    node_type = _NODE_TYPES[tag] = NodeType(tag, builder, ports, children, description)
    return node_type


def unregister_node_type(tag: str) -> None:
    """Remove a node type (a test that registered one cleans up)."""
    del _NODE_TYPES[tag]


def node_types() -> Mapping[str, NodeType]:
    """The registered node types by tag (read-only)."""
    return MappingProxyType(_NODE_TYPES)


def split_list(text: str) -> list[str]:
    """``"a; b"`` -> ``["a", "b"]`` (goal lists)."""
    return [part.strip() for part in text.split(";") if part.strip()]


def split_constraints(text: str) -> list[str]:
    """Integrity constraints one after another: each starts with ``:-``."""
    return [part.strip() for part in re.split(r"(?=:-)", text) if part.strip()]


# --- the built-in node types ------------------------------------------------------------------


def _memory(text: str) -> bool:
    return text.lower() != "false"  # (anything else keeps memory on, as before)


_MEMORY = Port("memory", _memory, default=True, description="false: re-tick finished children every tick")


def _plan(node: NodeSpec) -> py_trees.behaviour.Behaviour:
    from kejia_bt.planning.program import constraint_rules
    from kejia_bt.planning.state import normalise

    domain = node.path("domain")
    instance = node.path("instance") if node.ports["instance"] else None
    for label, file in (("domain", domain), ("instance", instance)):
        if file is None:
            continue
        problem = file_problem(file, f"{label} file")
        if problem:
            raise node.fail(f"{label} file {clip(str(file))}: {problem.partition(': ')[2]}")
    goals = []
    for goal in split_list(node.ports["goal"]):
        try:
            goals.append(normalise(goal))
        except ValueError as exc:
            raise node.fail(f"goal {quoted(goal)} is not a fluent: {exc}") from None
    constraints = [Constraint(c, origin=node.origin) for c in split_constraints(node.ports["constraints"])]
    for c in constraints:
        constraint_rules(c.rule, f"{node.origin}: constraint {quoted(c.rule)}")
    plan = PlanNode(node.name, str(domain), str(instance) if instance else None,
                    goals, constraints, node.ports["horizon"])
    plan.origin = node.origin
    return plan


def _skill(node: NodeSpec) -> py_trees.behaviour.Behaviour:
    from kejia_bt.planning.state import normalise

    try:
        action = normalise(node.ports["action"])
    except ValueError as exc:
        raise node.fail(f"action {quoted(node.ports['action'])} is not an ASP action: {exc}") from None
    leaf = ActionLeaf(name=node.name, action=action)
    leaf.origin = node.origin
    return leaf


def _register_builtins() -> None:
    def sequence(node: NodeSpec) -> py_trees.behaviour.Behaviour:
        return py_trees.composites.Sequence(name=node.name, memory=node.ports["memory"], children=node.children)

    def selector(node: NodeSpec) -> py_trees.behaviour.Behaviour:
        return py_trees.composites.Selector(name=node.name, memory=node.ports["memory"], children=node.children)

    def retry(node: NodeSpec) -> py_trees.behaviour.Behaviour:
        return py_trees.decorators.Retry(name=node.name, child=node.child, num_failures=node.ports["num_attempts"])

    def timeout(node: NodeSpec) -> py_trees.behaviour.Behaviour:
        return WorldTimeout(name=node.name, child=node.child, duration=node.ports["msec"] / 1000.0)

    register_node_type("Sequence", sequence, [_MEMORY], children="any", description="children in order until one fails")
    for tag in ("Fallback", "Selector"):
        register_node_type(tag, selector, [_MEMORY], children="any", description="children in order until one succeeds")
    for tag in ("Retry", "RetryUntilSuccessful"):
        register_node_type(tag, retry, [Port("num_attempts", int, low=1, high=MAX_ATTEMPTS)], children="one",
                           description="retry the child on failure")
    register_node_type("Timeout", timeout, [Port("msec", int, low=1, high=10**12, description="on the world's clock")],
                       children="one", description="fail the child after msec of world time")
    register_node_type("Inverter", lambda n: py_trees.decorators.Inverter(name=n.name, child=n.child), children="one")
    register_node_type("ForceSuccess", lambda n: py_trees.decorators.FailureIsSuccess(name=n.name, child=n.child),
                       children="one")
    register_node_type("ForceFailure", lambda n: py_trees.decorators.SuccessIsFailure(name=n.name, child=n.child),
                       children="one")
    register_node_type("Plan", _plan, [
        Port("domain", description="the ASP domain file"),
        Port("instance", default="", description="the instance file (static facts, prior state, goals)"),
        Port("goal", default="", description="goals, separated by ';' (default: the instance's)"),
        Port("constraints", default="", description="integrity constraints over step t"),
        Port("horizon", int, default=30, low=1, high=_max_horizon(), description="the most steps a plan may have"),
    ], description="plans at run time and runs the plan, replanning")
    register_node_type("Skill", _skill, [Port("action")], description="one skill, no plan around it")
    register_node_type("AlwaysSuccess", lambda n: py_trees.behaviours.Success(name=n.name))
    register_node_type("AlwaysFailure", lambda n: py_trees.behaviours.Failure(name=n.name))
    register_node_type("SubTree", lambda n: n.subtree(n.ports["ID"]), [Port("ID")],
                       description="another <BehaviorTree> of the same file")


def _max_horizon() -> int:
    from kejia_bt.planning.planner import MAX_HORIZON

    return MAX_HORIZON


_register_builtins()


class _Builder:
    def __init__(self, path: Path, trees: dict[str, _Element]) -> None:
        self.path = path
        self.trees = trees
        self.names: dict[str, int] = {}
        self.nodes = 0

    def fail(self, element: _Element, where: str, message: str) -> TreeFileError:
        return TreeFileError(f"{self.path}:{element.line}: {where}: {message}")

    def unique(self, name: str) -> str:
        name = printable(name)
        count = self.names.get(name, 0)
        self.names[name] = count + 1
        return name if count == 0 else f"{name} ({count + 1})"

    def build(self, element: _Element, where: str, depth: int = 0, level: int = 0) -> py_trees.behaviour.Behaviour:
        tag = element.tag
        where = f"{where}/{clip(element.attrs.get('name', tag), 40)}"
        self.nodes += 1
        if self.nodes > MAX_NODES:
            raise self.fail(element, where, f"the tree has more than {MAX_NODES:,} nodes with its SubTrees expanded")
        if level > MAX_DEPTH:
            raise self.fail(element, where, f"the tree nests more than {MAX_DEPTH} deep with its SubTrees expanded")
        node_type = _NODE_TYPES.get(tag)
        if node_type is None:
            matches = close_matches(tag, _NODE_TYPES) if len(tag) < 100 else ""
            raise self.fail(element, where, f"unknown node type <{clip(tag, 40)}>{matches}")
        ports = {p.name: p for p in node_type.ports}
        missing = sorted(name for name, p in ports.items() if p.required and name not in element.attrs)
        if missing:
            raise self.fail(element, where, f"<{tag}> needs the port {missing[0]!r}")
        unknown = set(element.attrs) - set(ports)
        if unknown:
            first = sorted(unknown)[0]
            matches = close_matches(first, ports) if len(first) < 100 else ""
            raise self.fail(element, where, f"<{tag}> has no port {quoted(first, 40)}{matches}")
        name = self.unique(element.attrs.get("name", tag))
        kids = element.children
        if node_type.children == "one" and len(kids) != 1:
            raise self.fail(element, where, f"<{tag}> needs exactly one child, has {len(kids)}")
        if node_type.children == "none" and kids:
            raise self.fail(element, where, f"<{tag}> is a leaf and takes no children")
        children = [self.build(c, where, depth, level + 1) for c in kids]
        values: dict[str, Any] = {}
        for port in node_type.ports:
            if port.name not in element.attrs:
                values[port.name] = port.default
                continue
            try:
                values[port.name] = port.parse(element.attrs[port.name])
            except ValueError as exc:
                raise self.fail(element, where, str(exc)) from None
        spec = NodeSpec(tag, name, values, children, self.path, element.line, where, self, depth, level)
        return node_type.builder(spec)

    def tree(self, tree_id: str, where: str = "", depth: int = 0, level: int = 0) -> py_trees.behaviour.Behaviour:
        element = self.trees[tree_id]
        roots = element.children
        if len(roots) != 1:
            raise self.fail(element, f"{where}/{clip(tree_id, 40)}", f"<BehaviorTree> needs exactly one root node, has {len(roots)}")
        return self.build(roots[0], f"{where}/{clip(tree_id, 40)}" if not where else where, depth, level)


def load_tree(path: str | Path) -> py_trees.behaviour.Behaviour:
    """Build the main tree of a BT.CPP v4 XML file.

    Raises:
        TreeFileError: ``file:line: node/path: message`` for any fault in the file.
    """
    path = Path(path)
    root = _read_xml(path)
    if root.tag != "root":
        raise TreeFileError(f"{path}:{root.line}: the document element must be <root>, not <{root.tag}>")
    trees = {e.attrs.get("ID", ""): e for e in root.children if e.tag == "BehaviorTree"}
    if not trees:
        raise TreeFileError(f"{path}:{root.line}: no <BehaviorTree> in the file")
    main = root.attrs.get("main_tree_to_execute") or next(iter(trees))
    if main not in trees:
        raise TreeFileError(f"{path}:{root.line}: main_tree_to_execute={quoted(main, 40)} is not a tree"
                            f"{close_matches(main, trees) if len(main) < 100 else ''}")
    return _Builder(path, trees).tree(main)


def status_of(node: py_trees.behaviour.Behaviour) -> Status:
    return node.status
