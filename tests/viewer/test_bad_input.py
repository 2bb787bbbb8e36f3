"""Bad input to ``kejia view`` and ``kejia replay`` (issue 14): a missing or malformed episode
file, a log of another format, a busy port: one located line and exit 2, no traceback."""

from __future__ import annotations

import gzip
import socket

import pytest

from kejia_bt.cli import main

from .conftest import record


def refused(capsys, argv, *, where: str) -> str:
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2, (code, out, err)
    assert len(lines) == 1, err
    assert "Traceback" not in err and where in lines[0], lines[0]
    return lines[0]


@pytest.fixture
def good(tmp_path):
    return record(tmp_path, None, "--ticks-per-action", "1")


@pytest.mark.parametrize("command", ["view", "replay"])
def test_a_missing_file(capsys, tmp_path, command):
    line = refused(capsys, [command, tmp_path / "nope.jsonl"], where="nope.jsonl")
    assert "no such file" in line


@pytest.mark.parametrize("command", ["view", "replay"])
def test_a_line_that_is_not_json(capsys, tmp_path, good, command):
    lines = good.read_text().splitlines()
    lines[3] = lines[3][:-7]
    bad = tmp_path / "cut.jsonl"
    bad.write_text("\n".join(lines) + "\n")
    line = refused(capsys, [command, bad], where="cut.jsonl:4:")
    assert "not JSON" in line


@pytest.mark.parametrize("text, words", [
    ("", "empty"),
    ('{"event": "Tick", "tick": 0, "time": 0}\n', "first line must be a Run line"),
    ('{"event": "Run", "tree": "t.xml", "world": "symbolic", "seed": 0, "scenario": null}\n', "older kejia"),
    ('{"event": "Run", "tick": 0, "time": 0, "format": "kejia-episode", "version": 9}\n', "version 9"),
    ("[1, 2]\n", "first line must be a Run line"),
    ("\xff\xfe garbage\n", "not"),
])
def test_not_an_episode_record(capsys, tmp_path, text, words):
    bad = tmp_path / "bad.jsonl"
    bad.write_bytes(text.encode("latin-1"))
    line = refused(capsys, ["view", bad], where="bad.jsonl")
    assert words in line


def test_a_record_that_breaks_the_schema(capsys, tmp_path, good):
    lines = good.read_text().splitlines()
    lines.insert(2, '{"event": "Tick", "tick": -3, "time": 0, "nodes": {}}')
    bad = tmp_path / "schema.jsonl"
    bad.write_text("\n".join(lines) + "\n")
    line = refused(capsys, ["replay", bad], where="schema.jsonl:3:")
    assert "episode.schema.json" in line


def test_a_broken_gzip(capsys, tmp_path, good):
    bad = tmp_path / "run.jsonl.gz"
    bad.write_bytes(gzip.compress(good.read_bytes())[:200])
    refused(capsys, ["replay", bad], where="run.jsonl.gz")


def test_replay_of_a_folder_needs_check(capsys, tmp_path):
    refused(capsys, ["replay", tmp_path], where=str(tmp_path))
    line = refused(capsys, ["replay", tmp_path, "--check"], where=str(tmp_path))
    assert "no episode records" in line


def test_a_busy_port(capsys, good):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        line = refused(capsys, ["view", good, "--port", port], where=f"--port {port}")
        assert "in use" in line
        refused(capsys, ["run", good.parent / "nope.xml", "--view", "--port", port], where="nope.xml")


def test_run_view_on_a_busy_port_runs_nothing(capsys, tmp_path):
    from .conftest import TREE

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        log = tmp_path / "run.jsonl"
        line = refused(capsys, ["run", TREE, "--view", "--port", port, "--log", log], where=f"--port {port}")
        assert "in use" in line and not log.exists()


def test_export_to_a_missing_folder(capsys, tmp_path, good):
    refused(capsys, ["view", good, "--export", tmp_path / "no" / "such" / "run.html"], where="--export")
