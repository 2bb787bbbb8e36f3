"""Groot2's file format: an episode record as BehaviorTree.CPP's FileLogger2 ``.btlog`` file.

The file (as ``src/loggers/bt_file_logger_v2.cpp`` of BehaviorTree.CPP 4 writes it; all
integers little-endian):

* the 18 bytes ``BTCPP4-FileLogger2`` (no NUL), then one byte, the protocol: 1;
* an int32: the length N of the XML; then N bytes, the tree as BT.CPP v4 XML
  (``WriteTreeToXML(tree, add_metadata=true, add_builtin_models=true)``): each node with a
  ``_uid`` and a ``_fullpath`` attribute, and a ``<TreeNodesModel>`` of every node type used;
* an int64: the start time, microseconds since the epoch (wall clock: the record's ``started_us``);
* 9-byte records, one per status change: the low 48 bits of the offset from the start in
  microseconds, a uint16 node uid, a uint8 status (IDLE 0, RUNNING 1, SUCCESS 2, FAILURE 3).

How a replan appears: **new uids appended, one file**. A node's uid is its id in the episode
record (1, 2, ... depth first as first seen); a replan's new subtree gets the next ids. The
``<Plan>`` node is written as a control node whose children are every subtree it held, in
order (the placeholder before the first plan, then plan 1, plan 2, ...): the replaced subtree
goes to IDLE and the new one runs beside it, so Groot2's replay shows the swap. The XML is
known only at the end of the run, so the file is written when the run ends.

Offsets are the world's clock (``time`` of each tick), not the wall clock: a replay of the
same record writes the same file but for the start time. Status changes are seen once per
tick (a node that changes twice within one tick shows its last status).
"""

from __future__ import annotations

import hashlib
import os
import struct
from collections.abc import Iterable
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

from kejia_bt.errors import KejiaError

MAGIC = b"BTCPP4-FileLogger2"
PROTOCOL = 1
STATUS = {"INVALID": 0, "RUNNING": 1, "SUCCESS": 2, "FAILURE": 3}

#: ports written in the TreeNodesModel, by type (our own node types and BT.CPP's built-ins used)
_PORTS = {"Skill": ("action",), "StepGuard": ("step", "action"), "Timeout": ("msec",),
          "RetryUntilSuccessful": ("num_attempts",), "Plan": ("domain", "instance", "goal", "constraints", "horizon")}


class TreeModel:
    """The tree of an episode record as Groot2 sees it, built line by line: every node ever
    seen (with its uid), the children each node ever had, the statuses and their changes."""

    def __init__(self, tree_id: str = "MainTree") -> None:
        self.tree_id = tree_id
        self.started_us = 0
        self.root: int | None = None
        self.nodes: dict[int, dict[str, Any]] = {}
        self.children: dict[int, list[int]] = {}
        self.status: dict[int, int] = {}
        self.transitions: list[tuple[int, int, int]] = []  # (microseconds from the start, uid, status)
        self.version = 0  # bumped when the tree grows

    def line(self, line: dict[str, Any]) -> None:
        kind = line["event"]
        if kind == "Run":
            self.started_us = int(line.get("started_us", 0))
            tree = line.get("tree")
            if tree:
                self.tree_id = Path(str(tree)).stem or self.tree_id
        elif kind == "Tree":
            self.root = self.root or line["root"]
            for node in line["nodes"]:
                if node["id"] > 0xFFFF:
                    raise KejiaError(f"the tree grew past {0xFFFF:,} nodes: a .btlog's uids are 16 bits")
                self.nodes[node["id"]] = node
            for parent, kids in line["children"].items():
                have = self.children.setdefault(int(parent), [])
                have.extend(k for k in kids if k not in have)
            self.version += 1
        elif kind == "Tick":
            offset = max(0, round(float(line["time"]) * 1e6))
            for ident, (status, _feedback) in line["nodes"].items():
                uid, code = int(ident), STATUS.get(status, 0)
                if self.status.get(uid, 0) != code:
                    self.transitions.append((offset, uid, code))
                self.status[uid] = code

    def xml(self) -> str:
        """The tree as BT.CPP v4 XML with ``_uid`` and ``_fullpath`` attributes and a TreeNodesModel."""
        out = ['<root BTCPP_format="4">', f"    <BehaviorTree ID={quoteattr(self.tree_id)} _fullpath=\"\">"]

        def write(uid: int, depth: int, path: str) -> None:
            node = self.nodes[uid]
            name = node["name"]
            full = f"{path}/{name}" if path else name
            attrs = [f"name={quoteattr(name)}", f'_uid="{uid}"', f"_fullpath={quoteattr(full)}"]
            for port in _PORTS.get(node["type"], ()):
                if port in node:
                    attrs.append(f"{port}={quoteattr(str(node[port]))}")
            pad = "    " * depth
            kids = [k for k in self.children.get(uid, []) if k in self.nodes]
            if not kids:
                out.append(f"{pad}<{node['type']} {' '.join(attrs)}/>")
                return
            out.append(f"{pad}<{node['type']} {' '.join(attrs)}>")
            for kid in kids:
                write(kid, depth + 1, full)
            out.append(f"{pad}</{node['type']}>")

        if self.root is not None:
            write(self.root, 2, "")
        out.append("    </BehaviorTree>")
        out.append("    <TreeNodesModel>")
        types: dict[str, str] = {}
        for node in self.nodes.values():
            types.setdefault(node["type"], node["kind"])
        for tag in sorted(types):
            ports = "".join(f'<input_port name="{p}"/>' for p in _PORTS.get(tag, ()))
            out.append(f"        <{types[tag]} ID={quoteattr(tag)}>{ports}</{types[tag]}>")
        out.append("    </TreeNodesModel>")
        out.append("</root>")
        return "\n".join(out) + "\n"

    def tree_uuid(self) -> bytes:
        """16 bytes that change when the tree does (Groot2's live protocol asks for the tree again)."""
        return hashlib.md5(self.xml().encode("utf-8")).digest()

    def btlog(self) -> bytes:
        xml = self.xml().encode("utf-8")
        parts = [MAGIC, bytes([PROTOCOL]), struct.pack("<i", len(xml)), xml, struct.pack("<q", self.started_us)]
        for offset, uid, status in self.transitions:
            parts.append(struct.pack("<Q", offset & 0xFFFF_FFFF_FFFF)[:6] + struct.pack("<HB", uid, status))
        return b"".join(parts)


def model_of(lines: Iterable[dict[str, Any]]) -> TreeModel:
    model = TreeModel()
    for line in lines:
        model.line(line)
    return model


def write_btlog(lines: Iterable[dict[str, Any]], path: str | os.PathLike[str]) -> Path:
    """Write the episode record's ``lines`` as a FileLogger2 file at ``path``."""
    path = Path(path)
    data = model_of(lines).btlog()
    tmp = path.with_name(path.name + ".part")
    try:
        tmp.write_bytes(data)
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise KejiaError(f"{path}: cannot be written: {exc.strerror or exc}") from None
    return path
