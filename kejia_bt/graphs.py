"""Graph algorithms shared by the planner's input checks and the speech grammar compiler."""

from __future__ import annotations

from collections.abc import Hashable, Mapping, Set


def strongly_connected(graph: Mapping[Hashable, Set[Hashable]]) -> list[set]:
    """The strongly connected components of ``graph`` (node -> the nodes it points to; a node
    that is only pointed to counts too), by Tarjan's algorithm, iteratively. Each component
    comes after every component it points to."""
    index: dict = {}
    low: dict = {}
    stack: list = []
    on_stack: set = set()
    out: list[set] = []
    counter = 0
    nodes = list(graph) + [b for bs in graph.values() for b in sorted(bs) if b not in graph]
    for root in nodes:
        if root in index:
            continue
        work = [(root, iter(sorted(graph.get(root, ()))))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            advanced = False
            for child in children:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph.get(child, ())))))
                    advanced = True
                    break
                if child in on_stack:
                    low[node] = min(low[node], index[child])
            if advanced:
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = set()
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.add(member)
                    if member == node:
                        break
                out.append(component)
    return out
