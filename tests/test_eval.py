"""kejia eval (issue 13): a small symbolic suite on two Ray workers, an episode stopped by its
wall-clock limit, a crash recorded and passed over, a half-finished run resumed, generated cases
scored by the planner, and bad suite files refused in one located line."""

from __future__ import annotations

import io
import json
import os
import re
from pathlib import Path

import pytest

from kejia_bt.cli import main
from kejia_bt.eval.generate import Generator
from kejia_bt.eval.report import wilson, write_report
from kejia_bt.eval.runner import Options, evaluate, read_results
from kejia_bt.eval.suite import load_suite
from kejia_bt.worlds.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent
POPCORN = ROOT / "trees" / "popcorn.xml"
COFFEE = ROOT / "trees" / "deliver_coffee.xml"


def _suite(folder: Path) -> Path:
    slow = folder / "slow.toml"  # every action takes 1,000 ticks: far past a 1.5 s limit
    slow.write_text('[ticks]\ndefault = 1000\n')
    broken = folder / "broken.toml"  # a fluent the kitchen does not have: the world refuses it mid-suite
    broken.write_text('[[disturbance]]\nat_tick = 2\nadd = ["flying(cup)"]\n')
    suite = folder / "suite.toml"
    suite.write_text(f'''
description = "a small symbolic suite"
[limits]
episode_s = 30
[[run]]
name = "pop"
tree = "{POPCORN}"
scenarios = ["{ROOT}/scenarios/scenario3_door_closed_before_put_in.toml", "none", "{broken}"]
[[run]]
name = "coffee"
tree = "{COFFEE}"
generate = {{ n = 2, per_episode = [1, 3], seed = 3 }}
[[run]]
name = "slow"
tree = "{POPCORN}"
scenarios = ["{slow}"]
limits = {{ episode_s = 1.5 }}
''')
    return suite


@pytest.fixture(scope="module")
def ray_session():
    ray = pytest.importorskip("ray")
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    yield ray
    ray.shutdown()


@pytest.mark.slow
def test_suite_on_two_workers_times_out_one_and_resumes(ray_session, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    suite_file = _suite(tmp_path)
    out = tmp_path / "out"
    stream = io.StringIO()
    # half the suite, then a torn line as a crash would leave it
    first = evaluate(load_suite(suite_file), Options(out=out, workers=2, limit=3, stream=stream))
    assert len(first) == 3
    with (out / "results.jsonl").open("a") as f:
        f.write('{"id": "pop/popcorn/symbolic/no')
    before = read_results(out / "results.jsonl")
    assert len(before) == 3
    records = evaluate(load_suite(suite_file), Options(out=out, workers=2, stream=stream))
    by_id = {r["id"]: r for r in records}
    assert len(by_id) == 6 and len(read_results(out / "results.jsonl")) == 6
    for key, record in before.items():  # resumed: the episodes done were not run again
        assert by_id[key]["started"] == record["started"]
    resumed = [r for r in records if r["id"] not in before and "pid" in r]
    assert len({r["pid"] for r in resumed}) == 2  # two workers
    if os.geteuid() == 0:  # at the driver's priority, not Ray's niceness 15 (raising it needs the right to)
        assert {r["niceness"] for r in resumed} == {os.getpriority(os.PRIO_PROCESS, 0)}
    scenario3 = by_id["pop/popcorn/symbolic/scenario3_door_closed_before_put_in/s0"]
    assert scenario3["status"] == "ok" and scenario3["outcome"] == "success" and scenario3["correct"]
    assert scenario3["replans"] >= 1 and scenario3["events"]["disturbances"] == ["a person closes the oven door"]
    assert scenario3["memory"]["peak_mb"] > 0 and scenario3["world_time_s"] > 0
    hang = by_id["slow/popcorn/symbolic/slow/s0"]
    assert hang["status"] == "hang" and not hang["correct"] and "wall-clock limit" in hang["reason"]
    assert "Traceback" in hang["traceback"] and hang["wall_s"] < 15
    crash = by_id["pop/popcorn/symbolic/broken/s0"]
    assert crash["status"] == "crash" and "flying(cup)" in crash["reason"] and "Traceback" in crash["traceback"]
    for key in ("coffee/deliver_coffee/symbolic/gen3-0000/s0", "coffee/deliver_coffee/symbolic/gen3-0001/s0"):
        generated = by_id[key]
        assert generated["correct"], generated
        path = ROOT / generated["scenario"] if not Path(generated["scenario"]).is_absolute() else Path(generated["scenario"])
        assert load_scenario(path).expect_outcome == generated["expected"]["outcome"]
    report, picture = write_report(records, out, title="small", command="kejia eval suite.toml")
    text = report.read_text()
    assert "| pop: popcorn symbolic none | 1 | 100.0 %" in text and picture is not None and picture.stat().st_size > 1000
    assert json.loads((out / "summary.json").read_text())["hang"] == 1


def test_generated_cases_replay_and_are_scored_by_the_planner(tmp_path):
    gen = Generator(COFFEE, seed=11, per_episode=(1, 3))
    outcomes = set()
    for i in range(12):
        case = gen.case(i)
        assert case.text == Generator(COFFEE, seed=11, per_episode=(1, 3)).case(i).text  # deterministic
        path = tmp_path / f"case{i}.toml"
        path.write_text(case.text)
        scenario = load_scenario(path)
        assert scenario.expect_outcome == case.expect_outcome
        assert 1 <= len(scenario.disturbances) + len(scenario.failures) <= 3 or case.expect_outcome == "no plan"
        code = main(["run", str(COFFEE), "--scenario", str(path)])  # replayed alone, as the file says
        assert code == (0 if case.expect_outcome == "success" else 1), case.text
        outcomes.add(case.expect_outcome)
    assert "success" in outcomes


def test_generated_changes_keep_the_state_constraints():
    gen = Generator(POPCORN, seed=5, per_episode=(2, 3))
    for i in range(8):
        for event in gen.case(i).events:
            if event.kind != "fail":
                assert set(event.add) | set(event.remove) <= gen.world_planner.observable
                assert event.add or event.remove


def test_wilson_interval():
    lo, hi = wilson(10, 10)
    assert 0.69 < lo < 0.73 and hi == 1.0
    lo, hi = wilson(0, 0)
    assert (lo, hi) == (0.0, 1.0)


BAD = [
    ("x = ", r"suite\.toml:1(:\d+)?: "),
    ('[[run]]\ntree = "nope.xml"\n', r"suite\.toml:2: \[\[run\]\] 1: 'tree': 'nope.xml': no such file"),
    ('[[run]]\ntree = "{tree}"\nworld = "mars"\n', r"suite\.toml:3: .*no world kind 'mars'"),
    ('[[run]]\ntree = "{tree}"\nseeds = "many"\n', r"suite\.toml:3: .*'seeds'"),
    ('[[run]]\ntree = "{tree}"\ngenerate = {{ n = 5, per_episode = [3, 1] }}\n', r"suite\.toml:3: .*per_episode"),
    ('[[run]]\ntree = "{tree}"\nworld = "sapien"\ngenerate = {{ n = 5 }}\n', r"suite\.toml:4: .*symbolic"),
    ('[limits]\nepisode_s = -1\n[[run]]\ntree = "{tree}"\n', r"suite\.toml:2: \[limits\]: 'episode_s'"),
    ('[[run]]\ntree = "{tree}"\nbogus = 1\n', r"suite\.toml:3: .*'bogus': unknown key"),
    ('description = "no runs"\n', r"suite\.toml:1: a suite needs at least one \[\[run\]\]"),
    ('[[run]]\ntree = "{bad_tree}"\n', r"bad\.xml:\d+"),
]


@pytest.mark.parametrize("text,message", BAD)
def test_bad_suites_are_one_located_line(text, message, tmp_path, capsys):
    bad_tree = tmp_path / "bad.xml"
    bad_tree.write_text("<root><BehaviorTree ID='x'><Nope/></BehaviorTree></root>")
    suite = tmp_path / "suite.toml"
    suite.write_text(text.format(tree=POPCORN, bad_tree=bad_tree))
    code = main(["eval", str(suite), "--out", str(tmp_path / "out")])
    out, err = capsys.readouterr()
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1 and "Traceback" not in out + err, err
    assert re.search(message, lines[0]), lines[0]
    assert not (tmp_path / "out").exists()  # nothing started, nothing written


def test_a_short_soak_s_memory_growth_is_measured_over_half_its_episodes_each():
    """The soak's simulated part is 20 episodes in one worker: too few for windows of 10 after
    the first; the windows shrink to 9 (early: episodes 2-10, late: the last 9)."""
    from kejia_bt.eval.report import memory_growth

    after = [1000.0] + [1100.0] * 9 + [1150.0] + [1133.0] * 9  # 20 episodes
    records = [{"pid": 7, "run": "soak_sapien", "worker_episode": i, "memory": {"after_mb": mb}}
               for i, mb in enumerate(after)]
    (g,) = memory_growth(records)
    assert g["episodes"] == 20 and g["early_mb"] == 1100.0 and g["late_mb"] == 1133.0
    assert abs(g["growth_pct"] - 3.0) < 1e-9
    assert memory_growth(records[:6]) == []  # (too few to say)


def test_the_report_says_which_code_ran_its_episodes_and_a_resume_at_other_code_is_told(monkeypatch):
    """A rerun resumes: records of older code stay in the file and in the report (the popcorn
    suite's 50 records were a day older than the commit a report was read as). The report names
    the commits (or 'unrecorded') and when the episodes started; a rerun says when the episodes
    it keeps ran at other code."""
    from kejia_bt.eval import runner
    from kejia_bt.eval.report import provenance

    records = [{"id": "a", "commit": "abc", "started": 0.0}, {"id": "b", "commit": "abc", "started": 60.0},
               {"id": "c", "started": 3600.0}]
    text = provenance(records)
    assert "abc (2); unrecorded (1)" in text and "1970-01-01 00:00 UTC to 1970-01-01 01:00 UTC" in text
    monkeypatch.setattr(runner, "_commit", lambda: "abc")
    done = {r["id"]: r for r in records}
    assert runner._stale(done, {"a", "b", "c"}) == ("1 of the 3 episodes already recorded ran at other code "
                                                    "(unrecorded; this is abc)")
    assert runner._stale(done, {"a", "b"}) == ""
