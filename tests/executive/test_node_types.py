"""A user's own node type, registered from this module (trees.py is not edited), used in a tree file."""

from __future__ import annotations

import re

import py_trees
import pytest
from py_trees.common import Status

from kejia_bt.testing import ScriptedWorld, tick_until_done
from kejia_bt.trees import NodeSpec, Port, TreeFileError, load_tree, node_types, register_node_type


class Perceived(py_trees.behaviour.Behaviour):
    """A condition: SUCCESS when perception reports ``fluent`` (or, with ``holds=False``, does not)."""

    def __init__(self, name: str, fluent: str, holds: bool) -> None:
        super().__init__(name=name)
        self.fluent, self.holds = fluent, holds
        self.world = None

    def setup(self, **kwargs) -> None:
        self.world = kwargs.get("world", self.world)

    def update(self) -> Status:
        seen = self.world.perceive().holds(self.fluent)
        self.feedback_message = f"{self.fluent} {'seen' if seen else 'not seen'}"
        return Status.SUCCESS if seen == self.holds else Status.FAILURE


def fluent(text: str) -> str:
    """A port type: a ground fluent such as ``door_open(oven)``."""
    if not re.fullmatch(r"[a-z_][a-z0-9_]*(\([a-z0-9_, ]+\))?", text.strip()):
        raise ValueError(text)
    return text.strip().replace(" ", "")


def build_perceived(node: NodeSpec) -> Perceived:
    if node.ports["fluent"].startswith("h("):
        raise node.fail("give the fluent itself, not h(F,T)")
    return Perceived(node.name, node.ports["fluent"], node.ports["holds"])


register_node_type("Perceived", build_perceived,
                   ports=[Port("fluent", fluent, description="the fluent to look for"),
                          Port("holds", bool, default=True, description="false: succeed while it is not seen")],
                   description="a condition on the percept")


def tree(tmp_path, body: str):
    path = tmp_path / "t.xml"
    path.write_text(f'<root BTCPP_format="4">\n <BehaviorTree ID="Main">\n  {body}\n </BehaviorTree>\n</root>\n')
    return path


def test_a_tree_file_uses_the_users_node_type(tmp_path):
    path = tree(tmp_path, '<Sequence name="heat">\n   <Perceived fluent="door_close(oven)"/>\n'
                          '   <Perceived name="no cup" fluent="inagent(cup)" holds="false"/>\n'
                          '   <Skill action="press(button)"/>\n  </Sequence>')
    root = load_tree(path)
    assert [type(n).__name__ for n in root.children] == ["Perceived", "Perceived", "ActionLeaf"]
    assert root.children[1].name == "no cup" and root.children[1].holds is False
    world = ScriptedWorld(percept=["door_close(oven)"], outcomes={"press": ["running", "success"]})
    for node in root.iterate():
        node.setup(world=world)
    assert tick_until_done(root, world, max_ticks=5) == 2 and root.status == Status.SUCCESS
    world.see(add=["inagent(cup)"])
    root.tick_once()
    assert root.status == Status.FAILURE and root.children[1].feedback_message == "inagent(cup) seen"


@pytest.mark.parametrize(("body", "message"), [
    ('<Perceived holds="true"/>', "/Main/Perceived: <Perceived> needs the port 'fluent'"),
    ('<Perceived fluent="a" hold="true"/>', "/Main/Perceived: <Perceived> has no port 'hold'; close matches: holds"),
    ('<Perceived fluent="a" holds="maybe"/>', "/Main/Perceived: port 'holds' must be true or false, not 'maybe'"),
    ('<Perceived fluent="Door Open"/>', "/Main/Perceived: port 'fluent' must be a fluent, not 'Door Open'"),
    ('<Perceived fluent="h(a,0)"/>', "/Main/Perceived: give the fluent itself, not h(F,T)"),
    ('<Perceived fluent="a"><AlwaysSuccess/></Perceived>', "/Main/Perceived: <Perceived> is a leaf and takes no children"),
    ('<Percieved fluent="a"/>', "/Main/Percieved: unknown node type <Percieved>; close matches: Perceived"),
])
def test_its_faults_are_located_from_its_registered_ports(tmp_path, body, message):
    path = tree(tmp_path, body)
    with pytest.raises(TreeFileError) as error:
        load_tree(path)
    assert str(error.value) == f"{path}:3: {message}"


def test_the_registry_holds_the_built_in_types_and_the_users():
    types = node_types()
    assert {"Sequence", "Fallback", "Plan", "Skill", "SubTree", "Timeout", "Perceived"} <= set(types)
    plan = {p.name: p for p in types["Plan"].ports}
    assert plan["domain"].required and plan["horizon"].type is int and plan["horizon"].default == 30
    assert [p.name for p in types["Perceived"].ports] == ["fluent", "holds", "name"]
    assert types["Timeout"].children == "one" and types["Sequence"].children == "any"


def test_a_tag_is_registered_once_unless_replaced():
    with pytest.raises(ValueError, match="registered already"):
        register_node_type("Perceived", build_perceived, [Port("fluent", fluent)])
    with pytest.raises(ValueError, match="children must be"):
        register_node_type("Odd", build_perceived, children="two")  # type: ignore[arg-type]
    assert "Odd" not in node_types()
