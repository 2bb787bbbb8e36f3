"""Episode records (issue 14): every line of a recorded run is valid under the JSON Schema in
the repository, and the record holds what the viewer and the replay need."""

from __future__ import annotations

import json

import jsonschema
import pytest

from kejia_bt.episode.record import SCHEMA_PATH, load_episode

from .conftest import ROOT, SCENARIO3, record


def test_the_schema_is_a_valid_json_schema():
    schema = json.loads(SCHEMA_PATH.read_text())
    jsonschema.Draft202012Validator.check_schema(schema)


def test_every_line_of_a_recorded_run_is_valid(scenario3_episode):
    validator = jsonschema.Draft202012Validator(json.loads(SCHEMA_PATH.read_text()))
    lines = [json.loads(line) for line in scenario3_episode.read_text().splitlines()]
    for number, line in enumerate(lines, 1):
        errors = list(validator.iter_errors(line))
        assert not errors, f"line {number}: {errors[0].message}"
    kinds = [line["event"] for line in lines]
    assert kinds[0] == "Run" and kinds[-1] == "Done"
    assert {"Tree", "Tick", "Plan", "PlanMade", "ConflictDetected", "Replanned", "Disturbance"} <= set(kinds)


def test_the_record_holds_the_conflict_the_plans_and_the_percepts(scenario3_episode):
    episode = load_episode(scenario3_episode)
    header = episode.header
    assert header["format"] == "kejia-episode" and header["version"] == 1 and header["world"] == "symbolic"
    conflict = episode.of("ConflictDetected")[0]
    assert conflict["expected"] == ["door_open(oven)"] and conflict["unexpected"] == ["door_close(oven)"]
    plans = episode.of("Plan")
    assert [p["reason"] for p in plans] == ["initial", "replan"]
    assert plans[1]["tick"] == conflict["tick"]
    assert "door_open(oven)" in plans[0]["observable"]
    ticks = episode.of("Tick")
    assert [t["tick"] for t in ticks] == list(range(len(ticks)))
    # the percept rebuilt from the run-length coded reads shows the closed door at the conflict
    fluents: set[str] = set()
    for t in ticks:
        for _, add, remove in t.get("percepts", ()):
            fluents = (fluents - set(remove)) | set(add)
        if t["tick"] == conflict["tick"]:
            assert "door_close(oven)" in fluents and "door_open(oven)" not in fluents
    assert all(step[1] in ("running", "success", "failure") for t in ticks for step in t.get("skills", ()))
    # a replan's subtree is described with new ids, appended
    trees = episode.of("Tree")
    ids = [n["id"] for tree in trees for n in tree["nodes"]]
    assert ids == list(range(1, len(ids) + 1))
    assert any(tree["tick"] == conflict["tick"] for tree in trees[1:])


def test_done_carries_the_wall_clock(scenario3_episode):
    done = load_episode(scenario3_episode).done
    assert done["outcome"] == "success" and done["wall_s"] > 0


def test_a_line_that_breaks_the_schema_is_located(tmp_path, scenario3_episode):
    from kejia_bt.episode.record import EpisodeError

    lines = scenario3_episode.read_text().splitlines()
    broken = json.loads(lines[5])
    broken["tick"] = "five"
    lines[5] = json.dumps(broken)
    bad = tmp_path / "bad.jsonl"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(EpisodeError, match=r"bad\.jsonl:6: .*tick"):
        load_episode(bad)


def test_the_committed_simulator_episode_is_valid():
    episode = load_episode(ROOT / "docs" / "episodes" / "scenario3_sapien.jsonl.gz")
    assert episode.header["world"] == "sapien"
    assert episode.header["scenario"] == str(SCENARIO3.relative_to(ROOT))
    assert episode.of("Frame"), "the simulator episode has camera frames"


def test_frames_need_a_camera(tmp_path, capsys):
    from kejia_bt.cli import main

    assert main(["run", str(ROOT / "trees" / "popcorn.xml"), "--log", str(tmp_path / "r.jsonl"), "--frames", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--frames" in err[0] and "no camera" in err[0]
    assert not (tmp_path / "r.jsonl").exists()


def test_say_goals_reach_the_header(tmp_path):
    log = record(tmp_path, None, "--ticks-per-action", "1")
    assert load_episode(log).header["options"]["ticks_per_action"] == 1
