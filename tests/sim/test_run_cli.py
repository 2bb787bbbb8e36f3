"""``kejia run --world sapien``: scenario files are acted out, ``--record`` writes a video."""

from __future__ import annotations

from pathlib import Path

import pytest

pytestmark = [pytest.mark.sim, pytest.mark.filterwarnings("ignore::DeprecationWarning")]

ROOT = Path(__file__).resolve().parents[2]


def test_run_records_a_video_and_reports_the_disturbance(kitchen, tmp_path, capsys):
    import cv2

    from kejia_bt.cli import main

    scenario = tmp_path / "s.toml"
    scenario.write_text('[[disturbance]]\nsay = "a person opens the oven door"\nat_tick = 3\n'
                        'add = ["door_open(oven)"]\nremove = ["door_close(oven)"]\n')
    video = tmp_path / "run.mp4"
    code = main(["run", str(ROOT / "trees/popcorn.xml"), "--world", "sapien", "--time-limit", "1.5",
                 "--scenario", str(scenario), "--record", str(video)])
    out, err = capsys.readouterr()
    assert code == 1  # gave up at the time limit
    assert "person: a person opens the oven door (+door_open(oven) -door_close(oven))" in out
    capture, frames = cv2.VideoCapture(str(video)), []
    while (frame := capture.read())[0]:
        frames.append(frame[1])
    assert 15 <= len(frames) <= 16  # 1.5 s of world time (30-32 ticks), a frame every 2 ticks of 0.05 s
    assert frames[0].shape[0] >= 480 and frames[0].std() > 10
    assert f"wrote {video} ({len(frames)} frames)" in err


def test_a_scenario_the_simulator_cannot_act_out_is_a_clean_error(kitchen, tmp_path, capsys):
    from kejia_bt.cli import main

    scenario = tmp_path / "s.toml"
    scenario.write_text('[[disturbance]]\nsay = "x"\nat_tick = 3\nadd = ["cooked(corn)"]\n')
    code = main(["run", str(ROOT / "trees/popcorn.xml"), "--world", "sapien", "--scenario", str(scenario)])
    err = capsys.readouterr().err
    assert code == 2 and "cannot make cooked(corn) true" in err and "Traceback" not in err


def test_a_constraint_on_a_room_becomes_a_forbidden_region(kitchen):
    from kejia_bt.planning.plan import Constraint
    from sim.world import SapienWorld

    world = SapienWorld(ROOT / "domains/kitchen.lp", ROOT / "domains/instances/popcorn_flat.lp", env=kitchen)
    assert set(world.places) == {"table", "counter", "bedroom"}
    world.constrain([Constraint(":- h(robot_at(bedroom),t).", "don't enter the bedroom"),
                     Constraint(":- occurs(open(oven),t).")])
    assert world.forbidden_regions == ["bedroom"]
    plain = SapienWorld(ROOT / "domains/kitchen.lp", ROOT / "domains/instances/popcorn.lp", env=kitchen)
    assert set(plain.places) == {"table", "counter"}  # the scene's places the domain knows
