"""An episode record of the simulated kitchen (issue 14): camera frames at the rate asked for,
every line valid, and a replay without the simulator makes the same decisions."""

from __future__ import annotations

import pytest

from kejia_bt.cli import main
from kejia_bt.episode.record import load_episode
from kejia_bt.episode.replay import fresh_planners, replay

from .conftest import ROOT

pytestmark = [pytest.mark.sim, pytest.mark.filterwarnings("ignore::DeprecationWarning")]


def test_a_sim_run_records_frames_and_replays_the_same(tmp_path):
    pytest.importorskip("mani_skill", reason="the sim extra (sapien, mani-skill) is not installed")
    scenario = tmp_path / "s.toml"
    scenario.write_text('[[disturbance]]\nsay = "a person opens the oven door"\nat_tick = 3\n'
                        'add = ["door_open(oven)"]\nremove = ["door_close(oven)"]\n')
    log = tmp_path / "sim.jsonl"
    with fresh_planners():
        code = main(["run", str(ROOT / "trees/popcorn.xml"), "--world", "sapien", "--time-limit", "1.5",
                     "--scenario", str(scenario), "--log", str(log), "--frames", "4"])
    assert code == 1  # gave up at the time limit
    episode = load_episode(log)  # (every line checked against the schema)
    frames = episode.of("Frame")
    assert 5 <= len(frames) <= 8 and frames[0]["mime"] == "image/jpeg" and frames[0]["height"] == 240
    assert episode.of("Disturbance")
    result = replay(episode)
    assert result.same, result.divergence
    assert result.ticks == len(episode.of("Tick"))
