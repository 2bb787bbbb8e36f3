"""The paper experiments' reports (no simulator: records made by hand): Table 2's cells put our
counts beside the paper's, and say which of the paper's methods are not built or not run; the
case study counts an episode only when it succeeded and shows what the paper's scenario
describes (the conflict detected and the replan made)."""

from __future__ import annotations

import pytest

pytest.importorskip("matplotlib", reason="the reports draw their figures with matplotlib")

from sim.experiments import case_study, table2  # noqa: E402
from sim.experiments.report import Context, header  # noqa: E402


def _ctx(tmp_path, name: str) -> Context:
    return Context(title=name, command=f"kejia experiment {name}", suite=tmp_path / "s.toml", quick=False,
                   out=tmp_path / f"{name}.md", picture=tmp_path / f"{name}.png", records_path=tmp_path / "r.jsonl")


def _press(method, condition, seed, ok, **trial):
    return {"id": f"table2/press/{method}/{condition}/s{seed}", "seed": seed, "method": method, "condition": condition,
            "trial_kind": "press", "params": {}, "status": "ok", "outcome": "success" if ok else "failed",
            "reason": "" if ok else "press: the display shows idle, not heating", "started": 100.0 + seed,
            "wall_s": 20.0, "trial": {"guard_fired": trial.get("guard", 0), "false_success": False}}


def test_table2_puts_each_count_beside_the_paper_s(tmp_path):
    records = [_press("open_loop", "pushed", s, s < 1) for s in range(3)]
    records += [_press("levine", "pushed", s, False) for s in range(3)]  # (0 of 3: the interval's end at the rate)
    records += [_press("end_to_end", "pushed", s, True, guard=s) for s in range(3)]
    lines = table2.report(records, _ctx(tmp_path, "table2"))
    text = "\n".join(lines)
    assert "| Open-loop (depth camera -> computed pose) | 1/3 (6-79 %); paper 3 | 1/3 (6-79 %); paper 3 |" in text
    assert "| Ours (the end-to-end layer, Algorithm 3) | 3/3 (44-100 %); paper 14 |" in text
    assert "Not in this run: Closed-loop (a marker on the gripper, hand-eye calibrated), paper 14/15/12." in text
    assert "| End-to-end (Levine et al.'s network, the same minute of data) | 0/3 (0-56 %); paper - |" in text
    assert "Ours: the end-to-end layer's confidence guard fired in 2 of 3 presses (3 times in all)" in text
    assert "open_loop, 2x: press: the display shows idle" in text
    assert "kejia trial press --method open_loop --condition pushed --seed 1" in text
    assert (tmp_path / "table2.png").stat().st_size > 1000
    head = "\n".join(header(_ctx(tmp_path, "table2"), records))
    assert "9 episodes" in head and "(seeds 0-2;" in head


def _episode(scenario, seed, outcome="success", conflicts=(), plans=(), beliefs=0):
    return {"id": f"case_study/popcorn/sapien/{scenario}/s{seed}", "seed": seed, "tree": "trees/popcorn.xml",
            "world": "sapien", "scenario": f"scenarios/{scenario}.toml", "status": "ok", "outcome": outcome,
            "reason": "the goal holds" if outcome == "success" else "put_in(cup,oven) failed twice in a row the same way",
            "replans": len(plans), "world_time_s": 150.0, "started": 0.0, "wall_s": 60.0,
            "events": {"conflicts": list(conflicts), "counts": {"BeliefUpdated": beliefs},
                       "plans": [{"actions": ["navigate(counter)", "open(oven)"]}] + [{"actions": p} for p in plans],
                       "noticed_after": [{"s": 0.4, "ticks": 8}]}}


def test_the_case_study_counts_an_episode_only_when_it_ends_as_the_paper_describes(tmp_path):
    s3 = "scenario3_door_closed_before_put_in"
    replaced = ["place(cup,counter)", "open(oven)", "grasp(cup)", "put_in(cup,oven)"]
    good = _episode(s3, 0, conflicts=["put_in(cup,oven): action_failed"], plans=[replaced])
    no_replan = _episode(s3, 1, conflicts=["put_in(cup,oven): action_failed"], plans=[["put_in(cup,oven)"]])
    gave_up = _episode(s3, 2, outcome="gave up", conflicts=["put_in(cup,oven): action_failed"], plans=[replaced])
    s6 = "scenario6_open_fails"
    opened_again = _episode(s6, 0, conflicts=["open(oven): action_failed"], plans=[["open(oven)", "navigate(table)"]])
    assert case_study.as_described(good) and case_study.as_described(opened_again)
    assert not case_study.as_described(no_replan) and not case_study.as_described(gave_up)
    lines = case_study.report([good, no_replan, gave_up, opened_again], _ctx(tmp_path, "case-study"))
    text = "\n".join(lines)
    assert "**2 of 4 episodes** ended as the paper describes" in text
    row = next(line for line in lines if line.startswith("| scenario3 |"))
    assert row.endswith("| 2/3 (21-94 %) | 1/3 | 1.0 | 0.40 s, 0.40 s | 150 |"), row
    assert "scenario3 seed 1: ok / success: succeeded, without what the scenario shows" in text
    assert f"--scenario scenarios/{s3}.toml" in text
    assert (tmp_path / "case-study.png").stat().st_size > 1000


def _grasp(method, seed, distances, *, target="cup", images=3000, start_m=0.0, run="table1", control="expected"):
    """A grasp trial's record: one attempt per final distance (None: the loop handed back)."""
    from sim.trials.grasp import level

    rows = [{"distance_mm": d, "sideways_mm": d if d is not None else 30.0, "forward_mm": 3.0, "level": level(d),
             "stop": "reached" if d is not None else "none", "moves": 30, "redraws": 0,
             "guard": None if d is not None else "the network is unsure", "reason": "" if d is not None else
             "end-to-end cup: the network is unsure"} for d in distances]
    ok = all(r["level"] != "fail" for r in rows)
    return {"id": f"{run}/grasp/{method}/camera_moved/s{seed}", "seed": seed, "method": method,
            "condition": "camera_moved", "trial_kind": "grasp", "params": {"start_m": start_m}, "status": "ok",
            "outcome": "success" if ok else "failed", "reason": "", "started": 100.0, "wall_s": 20.0,
            "trial": {"target": target, "images": images, "val_accuracy": 0.8, "control": control, "attempts": rows}}


def test_table1_counts_attempts_by_quality_level_beside_the_paper_s_row(tmp_path):
    from sim.experiments import table1

    records = [_grasp("full", 0, [1.0, 1.9, 2.5, 3.5, 4.9]), _grasp("full", 1, [0.5, 7.0, None], target="pen"),
               _grasp("no_camera", 0, [4.5, 6.0]), _grasp("full", 2, [2.5], control="argmax")]
    lines = table1.report(records, _ctx(tmp_path, "table1"))
    text = "\n".join(lines)
    # 0.5, 1.0 and 1.9 mm perfect; 2.5 good; 3.5 not bad; 4.9 pass: 6 of 8 within 5 mm
    assert "| Full method | 3 | 1 | 1 | 1 | **6/8** | 112 / 3 / 63 / 22; 200 |" in text
    assert "| Without camera randomization | 0 | 0 | 0 | 1 | **1/2** | 0 / 0 / 88 / 86; 174 |" in text
    assert "| Full method, moving by the most likely move (the paper's Algorithm 3) | 0 | 1 | 0 | 0 | **1/1** |" in text
    assert "| Full method | 5/5 (2.5) | 1/3 (3.8) |" in text  # per object: cup, pen
    assert "full, 1x: end-to-end cup: the network is unsure" in text
    assert "kejia trial grasp --method full --condition camera_moved --seed 1 --param start_m=0.0" in text
    assert (tmp_path / "table1.png").stat().st_size > 1000


def test_fig4_groups_attempts_by_the_pictures_their_weights_were_trained_on(tmp_path):
    from sim.experiments import fig4

    records = [_grasp("full", 0, [1.0, 8.0], images=250, run="images250"),
               _grasp("full", 0, [1.0, 1.5], images=1000, run="images1000"),
               _grasp("full", 0, [1.0, 2.2], images=3000, run="images3000")]
    text = "\n".join(fig4.report(records, _ctx(tmp_path, "fig4")))
    assert "| 250 | 1 | 0 | 0 | 0 | 1 | **1/2** (" in text
    assert "| 3000 | 1 | 1 | 0 | 0 | 0 | **2/2** (" in text
    assert "the fewest pictures that reach that share: 1000" in text
    assert (tmp_path / "fig4.png").stat().st_size > 1000


def test_fig5_puts_the_pretrained_and_the_scratch_network_side_by_side_by_start_distance(tmp_path):
    from sim.experiments import fig5

    records = [_grasp("pretrained", 0, [1.0, 1.0], start_m=0.02), _grasp("full", 0, [1.0, 9.0], start_m=0.02),
               _grasp("pretrained", 0, [1.0, None], start_m=0.08), _grasp("full", 0, [None, None], start_m=0.08)]
    text = "\n".join(fig5.report(records, _ctx(tmp_path, "fig5")))
    assert "| 2 cm | 2/2 within 5 mm (2 perfect; median 1.0 mm) | 1/2 within 5 mm (1 perfect; median 5.0 mm) |" in text
    assert "| 8 cm | 1/2 within 5 mm (1 perfect; median 1.0 mm) | 0/2 within 5 mm (0 perfect; median - mm) |" in text
    assert "(a) pretrained: within the trained range 2/2 within 5 mm, beyond it 1/2; of the attempts beyond it, 1 ended" in text
    assert (tmp_path / "fig5.png").stat().st_size > 1000
