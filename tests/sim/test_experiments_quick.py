"""The paper experiments' quick forms run end to end (issue 16): ``kejia experiment table1
--quick``, ``table2 --quick`` and ``case-study --quick``, cut to their first episodes, run on
Ray workers in the simulated kitchen and write their report and figure."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("ray", reason="the eval extra (ray) is not installed")

from kejia_bt.cli import main  # noqa: E402

pytestmark = [pytest.mark.sim, pytest.mark.slow]


def test_table2_quick_presses_by_every_method_and_reports_beside_the_paper(tmp_path, capsys):
    assert main(["experiment", "table2", "--quick", "--limit", "4", "--workers", "2", "--out", str(tmp_path)]) == 0
    records = [json.loads(line) for line in (tmp_path / "table2" / "results.jsonl").read_text().splitlines()]
    assert {r["method"] for r in records} == {"open_loop", "marker", "levine", "end_to_end"}
    assert {r["condition"] for r in records} == {"undisturbed"}
    assert all(r["status"] == "ok" and r["trial"]["start"] for r in records)  # (from a random start, driven there)
    report = (tmp_path / "table2.md").read_text()
    assert "| Ours (the end-to-end layer, Algorithm 3) | " in report and "; paper 15 |" in report
    assert "**The quick form**" in report and (tmp_path / "table2.png").stat().st_size > 1000


def test_case_study_quick_reports_each_scenario_as_the_paper_describes_it(tmp_path):
    assert main(["experiment", "case-study", "--quick", "--limit", "1", "--workers", "1", "--out", str(tmp_path)]) == 0
    report = (tmp_path / "case-study.md").read_text()
    assert "| scenario1 | While preparing the first action" in report
    assert "ended as the paper describes" in report and (tmp_path / "case-study.png").stat().st_size > 1000


def test_table1_quick_grades_every_method_s_attempts_beside_the_paper(tmp_path):
    assert main(["experiment", "table1", "--quick", "--workers", "2", "--out", str(tmp_path)]) == 0
    records = [json.loads(line) for line in (tmp_path / "table1" / "results.jsonl").read_text().splitlines()]
    assert {r["method"] for r in records} == {"full", "no_background", "no_gripper_view", "no_camera"}
    assert all(r["status"] == "ok" and len(r["trial"]["attempts"]) == 2 for r in records), records
    for r in records:
        for a in r["trial"]["attempts"]:  # each graded from a start within the trained range, the camera moved
            assert a["level"] in ("perfect", "good", "not bad", "pass", "fail")
            assert a["start_distance_mm"] <= 50.0 and any(a["mount"])
    report = (tmp_path / "table1.md").read_text()
    assert "| Full method | " in report and "112 / 3 / 63 / 22; 200 |" in report
    assert "**The quick form**" in report and (tmp_path / "table1.png").stat().st_size > 1000
