"""Tree files in the BehaviorTree.CPP v4 XML format (they open in Groot2).

py_trees 2.6 ships an experimental reader for this format, but its node classes must be
PortsMixin subclasses wired through blackboard remappings, and its errors carry neither file nor
line. This module reads the same format with expat, so every fault names ``file:line`` and the
node path, and builds plain py_trees nodes. Node types::

    <Sequence> <Fallback> (alias <Selector>)      composites (children in order)
    <Retry num_attempts="3"> (alias <RetryUntilSuccessful>)
    <Timeout msec="5000">                         on the world's clock
    <Inverter> <ForceSuccess> <ForceFailure>      decorators
    <Plan domain=".." instance=".." goal="a; b" constraints=":- ...t. :- ...t." horizon="30"/>
    <Skill action="open(oven)"/>                  one skill, no plan around it
    <AlwaysSuccess/> <AlwaysFailure/>
    <SubTree ID="Other"/>                         another <BehaviorTree> of the same file

Paths in ``domain`` and ``instance`` are relative to the tree file.
"""

from __future__ import annotations

import re
import xml.parsers.expat
from dataclasses import dataclass, field
from pathlib import Path

import py_trees
from py_trees.common import Status

from kejia_bt.bt.behaviours import ActionLeaf
from kejia_bt.bt.plan_node import PlanNode
from kejia_bt.bt.timers import WorldTimeout
from kejia_bt.errors import KejiaError, close_matches
from kejia_bt.planning.plan import Constraint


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

    def start(tag, attrs):
        element = _Element(tag, dict(attrs), parser.CurrentLineNumber)
        (stack[-1].children if stack else root).append(element)
        stack.append(element)

    def end(tag):
        stack.pop()

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(path.read_bytes(), True)
    except xml.parsers.expat.ExpatError as exc:
        raise TreeFileError(f"{path}:{exc.lineno}:{exc.offset + 1}: {xml.parsers.expat.ErrorString(exc.code)}") from None
    return root[0]


_PORTS: dict[str, tuple[set[str], set[str]]] = {  # tag -> (required, optional) attributes
    "Sequence": (set(), {"name", "memory"}),
    "Fallback": (set(), {"name", "memory"}),
    "Selector": (set(), {"name", "memory"}),
    "Retry": ({"num_attempts"}, {"name"}),
    "RetryUntilSuccessful": ({"num_attempts"}, {"name"}),
    "Timeout": ({"msec"}, {"name"}),
    "Inverter": (set(), {"name"}),
    "ForceSuccess": (set(), {"name"}),
    "ForceFailure": (set(), {"name"}),
    "Plan": ({"domain"}, {"name", "instance", "goal", "constraints", "horizon"}),
    "Skill": ({"action"}, {"name"}),
    "AlwaysSuccess": (set(), {"name"}),
    "AlwaysFailure": (set(), {"name"}),
    "SubTree": ({"ID"}, {"name"}),
}
_DECORATORS = {"Retry", "RetryUntilSuccessful", "Timeout", "Inverter", "ForceSuccess", "ForceFailure"}
_COMPOSITES = {"Sequence", "Fallback", "Selector"}


def split_list(text: str) -> list[str]:
    """``"a; b"`` -> ``["a", "b"]`` (goal lists)."""
    return [part.strip() for part in text.split(";") if part.strip()]


def split_constraints(text: str) -> list[str]:
    """Integrity constraints one after another: each starts with ``:-``."""
    return [part.strip() for part in re.split(r"(?=:-)", text) if part.strip()]


class _Builder:
    def __init__(self, path: Path, trees: dict[str, _Element]) -> None:
        self.path = path
        self.trees = trees
        self.names: dict[str, int] = {}

    def fail(self, element: _Element, where: str, message: str) -> TreeFileError:
        return TreeFileError(f"{self.path}:{element.line}: {where}: {message}")

    def unique(self, name: str) -> str:
        count = self.names.get(name, 0)
        self.names[name] = count + 1
        return name if count == 0 else f"{name} ({count + 1})"

    def build(self, element: _Element, where: str, depth: int = 0) -> py_trees.behaviour.Behaviour:
        tag = element.tag
        where = f"{where}/{element.attrs.get('name', tag)}"
        if tag not in _PORTS:
            raise self.fail(element, where, f"unknown node type <{tag}>{close_matches(tag, _PORTS)}")
        required, optional = _PORTS[tag]
        missing = required - set(element.attrs)
        if missing:
            raise self.fail(element, where, f"<{tag}> needs the port {sorted(missing)[0]!r}")
        unknown = set(element.attrs) - required - optional
        if unknown:
            port = sorted(unknown)[0]
            raise self.fail(element, where, f"<{tag}> has no port {port!r}{close_matches(port, required | optional)}")
        name = self.unique(element.attrs.get("name", tag))
        kids = element.children
        if tag in _COMPOSITES:
            children = [self.build(c, where, depth) for c in kids]
            memory = element.attrs.get("memory", "true").lower() != "false"
            cls = py_trees.composites.Sequence if tag == "Sequence" else py_trees.composites.Selector
            return cls(name=name, memory=memory, children=children)
        if tag in _DECORATORS:
            if len(kids) != 1:
                raise self.fail(element, where, f"<{tag}> needs exactly one child, has {len(kids)}")
            child = self.build(kids[0], where, depth)
            if tag in ("Retry", "RetryUntilSuccessful"):
                return py_trees.decorators.Retry(name=name, child=child, num_failures=self._int(element, where, "num_attempts"))
            if tag == "Timeout":
                return WorldTimeout(name=name, child=child, duration=self._int(element, where, "msec") / 1000.0)
            if tag == "Inverter":
                return py_trees.decorators.Inverter(name=name, child=child)
            if tag == "ForceSuccess":
                return py_trees.decorators.FailureIsSuccess(name=name, child=child)
            return py_trees.decorators.SuccessIsFailure(name=name, child=child)
        if kids:
            raise self.fail(element, where, f"<{tag}> is a leaf and takes no children")
        if tag == "Plan":
            base = self.path.parent
            domain = base / element.attrs["domain"]
            instance = base / element.attrs["instance"] if element.attrs.get("instance") else None
            for label, file in (("domain", domain), ("instance", instance)):
                if file is not None and not file.is_file():
                    raise self.fail(element, where, f"{label} file {file} does not exist")
            constraints = [Constraint(c) for c in split_constraints(element.attrs.get("constraints", ""))]
            horizon = self._int(element, where, "horizon") if "horizon" in element.attrs else 30
            return PlanNode(name, str(domain), str(instance) if instance else None,
                            split_list(element.attrs.get("goal", "")), constraints, horizon)
        if tag == "Skill":
            return ActionLeaf(name=name, action=element.attrs["action"])
        if tag == "AlwaysSuccess":
            return py_trees.behaviours.Success(name=name)
        if tag == "AlwaysFailure":
            return py_trees.behaviours.Failure(name=name)
        # SubTree
        target = element.attrs["ID"]
        if target not in self.trees:
            raise self.fail(element, where, f"no <BehaviorTree ID={target!r}>{close_matches(target, self.trees)}")
        if depth > 16:
            raise self.fail(element, where, "subtrees nest more than 16 deep (a cycle?)")
        return self.tree(target, where, depth + 1)

    def _int(self, element: _Element, where: str, port: str) -> int:
        try:
            return int(element.attrs[port])
        except ValueError:
            raise self.fail(element, where, f"port {port!r} must be an integer, not {element.attrs[port]!r}") from None

    def tree(self, tree_id: str, where: str = "", depth: int = 0) -> py_trees.behaviour.Behaviour:
        element = self.trees[tree_id]
        roots = element.children
        if len(roots) != 1:
            raise self.fail(element, f"{where}/{tree_id}", f"<BehaviorTree> needs exactly one root node, has {len(roots)}")
        return self.build(roots[0], f"{where}/{tree_id}" if not where else where, depth)


def load_tree(path: str | Path) -> py_trees.behaviour.Behaviour:
    """Build the main tree of a BT.CPP v4 XML file.

    Raises:
        TreeFileError: ``file:line: node/path: message`` for any fault in the file.
    """
    path = Path(path)
    if not path.is_file():
        raise TreeFileError(f"{path}: no such tree file")
    root = _read_xml(path)
    if root.tag != "root":
        raise TreeFileError(f"{path}:{root.line}: the document element must be <root>, not <{root.tag}>")
    trees = {e.attrs.get("ID", ""): e for e in root.children if e.tag == "BehaviorTree"}
    if not trees:
        raise TreeFileError(f"{path}:{root.line}: no <BehaviorTree> in the file")
    main = root.attrs.get("main_tree_to_execute") or next(iter(trees))
    if main not in trees:
        raise TreeFileError(f"{path}:{root.line}: main_tree_to_execute={main!r} is not a tree{close_matches(main, trees)}")
    return _Builder(path, trees).tree(main)


def status_of(node: py_trees.behaviour.Behaviour) -> Status:
    return node.status
