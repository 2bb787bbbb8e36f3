"""open(V)'s verdict (no simulator: a scripted belief): the door must be seen open wide enough for
the hand to go in, not just "not shut". A door the sweep left at 35 degrees was reported opened
(the skills bench's kitchen 14: a false success), and put_in then refused it as in the way."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

pytest.importorskip("sapien", reason="the sim extra (sapien) is not installed")

from kejia_bt.skills.base import SkillStatus  # noqa: E402
from sim.skills.door import Open  # noqa: E402
from sim.skills.grasping import PutIn  # noqa: E402


def _open_seeing(degrees: float, fluent: str = "door_open(oven)"):
    skill = Open.__new__(Open)  # (what the verdict reads: the look, the oven's percept)
    skill.args, skill.action = ("oven",), "open(oven)"
    seen = SimpleNamespace(holds=lambda f: f == fluent)
    skill.belief = SimpleNamespace(look=lambda: seen, oven=SimpleNamespace(door_angle=math.radians(degrees)),
                                   door_in_the_way=lambda: told.append("door in the way"))
    told = skill.told = []
    skill.robot = SimpleNamespace(ctl=SimpleNamespace(finger=0.0), look_at=lambda p: None)
    skill.look_target = lambda: None
    failures = []
    skill.fail = lambda why: failures.append(why) or SkillStatus.FAILURE
    return skill, failures


def test_a_door_seen_wide_open_is_opened():
    skill, failures = _open_seeing(82.0)
    assert skill.finish() is SkillStatus.SUCCESS and failures == []


def test_a_door_seen_ajar_is_not_opened_and_says_how_far_it_is():
    skill, failures = _open_seeing(35.0)
    assert skill.finish() is SkillStatus.FAILURE
    assert failures == ["open(oven): the door is seen only 35 degrees open"]
    assert skill.told == ["door in the way"]  # (the belief holds it shut: the next plan opens it again)


def test_a_door_seen_shut_fails_as_before():
    skill, failures = _open_seeing(0.0, fluent="door_close(oven)")
    assert skill.finish() is SkillStatus.FAILURE
    assert failures == ["open(oven): the door does not look open"]


@pytest.mark.parametrize("degrees", [55.0, 72.0, 80.0, 88.0])
def test_what_open_calls_opened_is_what_put_in_lets_the_hand_through(degrees):
    opened = _open_seeing(degrees)[0].finish() is SkillStatus.SUCCESS
    put_in = PutIn.__new__(PutIn)
    put_in.args = ("cup", "oven")
    told = []
    put_in.belief = SimpleNamespace(oven=SimpleNamespace(door_angle=math.radians(degrees)),
                                    door_in_the_way=lambda: told.append("door in the way"))
    assert opened is (put_in.door_in_the_way() is None)
    assert opened is (told == [])  # a refusal tells the belief
