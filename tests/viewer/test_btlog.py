"""Groot2's formats (issue 14): a ``.btlog`` written by ``kejia run --btlog`` read back by an
independent reader written from the format (BehaviorTree.CPP's FileLogger2: the magic, the
protocol, the XML's length, uids matching the XML, statuses, monotonic times); the live
ZeroMQ publisher answers FULLTREE and STATUS."""

from __future__ import annotations

import struct
import xml.etree.ElementTree as ET

import pytest

from kejia_bt.cli import main
from kejia_bt.episode.record import load_episode

from .conftest import SCENARIO3, TREE


def read_btlog(data: bytes) -> tuple[str, int, list[tuple[int, int, int]]]:
    """(xml, start time in us, [(offset us, uid, status)]), checking the layout as it goes."""
    magic = b"BTCPP4-FileLogger2"
    assert data[:18] == magic and len(magic) == 18
    assert data[18] == 1, "protocol 1"
    (n,) = struct.unpack_from("<i", data, 19)
    assert 0 < n <= len(data) - 23 - 8
    xml = data[23:23 + n].decode("utf-8")
    (start,) = struct.unpack_from("<q", data, 23 + n)
    body = data[23 + n + 8:]
    assert len(body) % 9 == 0, "whole 9-byte records"
    records = []
    for i in range(0, len(body), 9):
        offset = int.from_bytes(body[i:i + 6], "little")
        uid, status = struct.unpack_from("<HB", body, i + 6)
        records.append((offset, uid, status))
    return xml, start, records


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    folder = tmp_path_factory.mktemp("btlog")
    log, btlog = folder / "run.jsonl", folder / "run.btlog"
    assert main(["run", str(TREE), "--scenario", str(SCENARIO3), "--log", str(log), "--btlog", str(btlog)]) == 0
    return load_episode(log), btlog.read_bytes()


def test_the_file_reads_back(written):
    episode, data = written
    xml, start, records = read_btlog(data)
    root = ET.fromstring(xml)
    assert root.tag == "root" and root.get("BTCPP_format") == "4"
    tree = root.find("BehaviorTree")
    assert tree is not None and root.find("TreeNodesModel") is not None
    uids = {}
    for element in tree.iter():
        if element.get("_uid") is not None:
            uids[int(element.get("_uid"))] = element
    assert sorted(uids) == list(range(1, len(uids) + 1)), "uids 1, 2, ... with no gap"
    # depth first: a node's uid is smaller than its descendants'
    for element in tree.iter():
        for child in element:
            if element.get("_uid"):
                assert int(child.get("_uid")) > int(element.get("_uid"))
    models = {m.get("ID") for m in root.find("TreeNodesModel")}
    assert {e.tag for e in uids.values()} <= models | {"Sequence", "Fallback", "Timeout"} | models
    assert start == episode.header["started_us"]
    assert records, "transitions"
    assert all(uid in uids for _, uid, _ in records), "every record names a node of the XML"
    assert all(status in (0, 1, 2, 3) for _, _, status in records)
    offsets = [offset for offset, _, _ in records]
    assert offsets == sorted(offsets), "monotonic times"
    # one record per status change: no node repeats its status
    last: dict[int, int] = {}
    for _, uid, status in records:
        assert last.get(uid, 0) != status
        last[uid] = status
    assert last[1] == 2, "the root ends in SUCCESS"


def test_a_replan_appends_uids_under_the_plan_node(written):
    episode, data = written
    xml, _, records = read_btlog(data)
    plan = next(e for e in ET.fromstring(xml).iter("Plan"))
    subtrees = [child.get("name") for child in plan]
    assert subtrees == ["heat the popcorn (not planned yet)", "heat the popcorn (9 steps)", "heat the popcorn (7 steps)"]
    old, new = plan[1], plan[2]
    assert max(int(e.get("_uid")) for e in old.iter()) < min(int(e.get("_uid")) for e in new.iter())
    conflict = episode.of("ConflictDetected")[0]
    at = round(conflict["time"] * 1e6)
    guard = next(e for e in old if e.get("name") == "06 put_in(cup,oven)")
    assert (at, int(guard.get("_uid")), 3) in records, "the guard's FAILURE at the conflict's time"
    first_of_new = int(new[0].get("_uid"))
    assert any(uid == first_of_new and status == 1 for _, uid, status in records)


def test_kejia_view_writes_the_same_btlog(written, tmp_path):
    episode, data = written
    out = tmp_path / "again.btlog"
    assert main(["view", episode.path, "--btlog", str(out)]) == 0
    assert out.read_bytes() == data


def test_a_btlog_must_end_in_btlog(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit:  # argparse's refusal: one line, exit 2
        main(["run", str(TREE), "--btlog", str(tmp_path / "run.log")])
    assert exit.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--btlog" in err[0]


def test_the_groot2_publisher_answers_fulltree_and_status(written):
    zmq = pytest.importorskip("zmq")
    from kejia_bt.episode.groot import GrootPublisher
    from kejia_bt.viewer.server import free_port

    episode, data = written
    req, pub = free_port(), free_port()
    groot = GrootPublisher(req_port=req, pub_port=pub)
    try:
        for line in episode.lines:
            groot.line(line)
        context = zmq.Context.instance()
        client = context.socket(zmq.REQ)
        client.connect(f"tcp://127.0.0.1:{req}")
        client.send_multipart([struct.pack("<BBI", 2, ord("T"), 77)])
        header, xml = client.recv_multipart()
        assert struct.unpack("<BBI", header[:6]) == (2, ord("T"), 77) and len(header) == 22
        assert xml.decode() == read_btlog(data)[0]
        client.send_multipart([struct.pack("<BBI", 2, ord("S"), 78)])
        header, body = client.recv_multipart()
        assert len(body) % 3 == 0
        statuses = {struct.unpack_from("<H", body, i)[0]: body[i + 2] for i in range(0, len(body), 3)}
        assert statuses[1] == 2  # the root: SUCCESS
        client.close(linger=0)
    finally:
        groot.close()
