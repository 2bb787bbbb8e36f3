"""``kejia render TREE --out FILE.svg``: a picture of a tree, its Plan nodes expanded."""

from __future__ import annotations

from pathlib import Path

import py_trees

from kejia_bt.bt.plan_node import PlanNode
from kejia_bt.cli.common import add_ground_timeout, grounding_limits, picture, written_or_removed
from kejia_bt.errors import KejiaError
from kejia_bt.inputs import output_problem
from kejia_bt.trees import load_tree


def add_parser(sub) -> None:
    p = sub.add_parser("render", help="draw a tree (Plan nodes expanded into their plans) as SVG/PNG/dot")
    p.add_argument("tree")
    p.add_argument("--out", default=None, type=picture(), metavar="FILE",
                   help="FILE.svg, FILE.png or FILE.dot (no suffix: .svg; default: TREE's name .svg)")
    p.add_argument("--no-expand", action="store_true", help="draw Plan nodes unexpanded")
    add_ground_timeout(p)
    p.set_defaults(func=run)


def write_picture(root: py_trees.behaviour.Behaviour, out: Path) -> Path:
    """Write ``root`` to ``out`` by its suffix; without graphviz, write ``.dot`` instead."""
    graph = py_trees.display.dot_tree(root, with_blackboard_variables=False)
    suffix = out.suffix.lstrip(".").lower() or "svg"
    if suffix not in ("svg", "png", "dot"):
        raise KejiaError(f"{out}: the picture must be .svg, .png or .dot")
    if suffix == "dot":
        out.write_text(graph.to_string())
        return out
    try:
        graph.write(str(out), format=suffix)
    except FileNotFoundError:  # no graphviz `dot` on this machine
        out = out.with_suffix(".dot")
        out.write_text(graph.to_string())
    return out


def run(args) -> int:
    out = Path(args.out) if args.out else Path(Path(args.tree).stem + ".svg")
    problem = output_problem(str(out))
    if problem:
        raise KejiaError(f"--out {out}: {problem}")
    with grounding_limits(args):
        root = _expanded(args)
    with written_or_removed(out):
        written = write_picture(root, out)
    print(f"wrote {written}")
    return 0


def _expanded(args) -> py_trees.behaviour.Behaviour:
    root = load_tree(args.tree)
    if not args.no_expand:
        from kejia_bt.executive import Executive
        from kejia_bt.worlds.symbolic import SymbolicWorld

        nodes = [n for n in root.iterate() if isinstance(n, PlanNode)]
        if nodes:
            executive = Executive(SymbolicWorld(nodes[0].domain, nodes[0].instance))
            executive.setup(root)
            for node in nodes:
                executive.expand(node)
    return root
