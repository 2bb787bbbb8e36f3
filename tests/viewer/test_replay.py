"""Replay (issue 14): ``kejia replay`` re-drives the executive from recorded percepts and skill
outcomes; ``--check`` reproduces the decisions of recorded symbolic runs exactly, and of the
committed simulator episode of scenario 3, and names the first divergence by tick and node."""

from __future__ import annotations

import json
import shutil

import pytest

from kejia_bt.cli import main
from kejia_bt.episode.record import load_episode
from kejia_bt.episode.replay import compare, replay

from .conftest import ROOT, SCENARIOS, record

SIM_EPISODES = ROOT / "docs" / "episodes"


@pytest.fixture(scope="module")
def symbolic_runs(tmp_path_factory):
    """A record of every scenario file, run symbolically (and one with no scenario)."""
    folder = tmp_path_factory.mktemp("runs")
    for scenario in sorted(SCENARIOS.glob("*.toml")):
        record(folder, scenario, name=f"{scenario.stem}.jsonl")
    record(folder, None, name="plain.jsonl")
    record(folder, None, "--ticks-per-action", "1", "--max-replans", "0", name="fast.jsonl")
    return folder


def test_check_reproduces_every_recorded_symbolic_run(symbolic_runs, capsys):
    assert main(["replay", str(symbolic_runs), "--check"]) == 0
    out = capsys.readouterr().out.splitlines()
    runs = sorted(symbolic_runs.glob("*.jsonl"))
    assert len([line for line in out if line.startswith("same ")]) == len(runs) >= 9
    assert out[-1] == f"{len(runs)} of {len(runs)} records replayed with the same decisions"


def test_a_replay_makes_the_same_events_and_statuses(symbolic_runs):
    episode = load_episode(symbolic_runs / "scenario3_door_closed_before_put_in.jsonl")
    result = replay(episode)
    assert result.same and not result.misses and result.outcome == "success" and result.replans == 1
    keep = lambda lines: [  # noqa: E731  (everything but wall-clock quantities)
        {k: v for k, v in line.items() if k not in ("latency_s", "plan_latency_s", "wall_s", "started_us")}
        for line in lines if line["event"] not in ("Run",)]
    assert keep(result.lines) == keep(episode.lines)


def test_check_reproduces_the_committed_simulator_episode(capsys):
    files = sorted(SIM_EPISODES.glob("*.jsonl.gz"))
    assert files, "a committed simulator episode"
    assert main(["replay", str(SIM_EPISODES), "--check"]) == 0
    out = capsys.readouterr().out
    episode = load_episode(files[0])
    assert episode.header["world"] == "sapien" and episode.of("ConflictDetected")
    assert "same " in out and "the run took" in out


def _tampered(source, folder, change) -> str:
    lines = [json.loads(line) for line in source.read_text().splitlines()]
    change(lines)
    out = folder / source.name
    out.write_text("".join(json.dumps(line) + "\n" for line in lines))
    return str(out)


def test_check_names_the_first_divergence_by_tick_and_node(symbolic_runs, tmp_path, capsys):
    source = symbolic_runs / "scenario3_door_closed_before_put_in.jsonl"
    conflict = load_episode(source).of("ConflictDetected")[0]["tick"]

    def door_stays_open(lines):  # the percept reads no longer see the person close the door
        for line in lines:
            if line["event"] == "Tick" and line["tick"] == conflict:
                line["percepts"] = [[n, [], []] for n, _, _ in line["percepts"]]

    folder = tmp_path / "changed"
    folder.mkdir()
    _tampered(source, folder, door_stays_open)
    shutil.copy(symbolic_runs / "plain.jsonl", folder)
    assert main(["replay", str(folder), "--check"]) == 1
    out = capsys.readouterr().out.splitlines()
    line = next(line for line in out if line.startswith("differs"))
    assert f"tick {conflict}, node 'within five minutes/heat the popcorn/heat the popcorn (9 steps)/06 put_in(cup,oven)" in line
    assert "recorded" in line and "replayed" in line
    assert out[-1] == "1 of 2 records replayed with the same decisions"


def test_a_changed_tree_diverges_at_its_first_plan(symbolic_runs, tmp_path, capsys):
    tree = tmp_path / "popcorn.xml"
    text = (ROOT / "trees" / "popcorn.xml").read_text().replace("../domains/", str(ROOT / "domains") + "/")
    tree.write_text(text.replace('goal="cooked(corn)"', 'goal="door_open(oven)"'))
    assert main(["replay", str(symbolic_runs / "plain.jsonl"), "--tree", str(tree)]) == 1
    line = capsys.readouterr().out.strip()
    assert line.startswith("differs") and "tick 0" in line


def test_compare_of_a_record_with_itself_is_none(symbolic_runs):
    lines = load_episode(symbolic_runs / "scenario1_cup_moved.jsonl").lines
    assert compare(lines, lines) is None


@pytest.mark.slow
def test_a_spoken_commands_constraints_are_replayed(tmp_path, capsys):
    pytest.importorskip("nltk")
    log = record(tmp_path, None, "--say", "heat the popcorn, but don't put the cup on the counter", "--yes")
    header = load_episode(log).header
    assert header["options"]["constraints"] == [{"rule": ":- occurs(place(cup,counter),t).",
                                                 "label": "don't put the cup on the counter"}]
    capsys.readouterr()
    assert main(["replay", str(log)]) == 0
    assert capsys.readouterr().out.startswith("same ")
