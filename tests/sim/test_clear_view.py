"""put_in with the oven not yet seen whole takes the hand aside and looks again, once
(sim.skills.grasping._IntoOven.clear_view; no simulator). A cup carried before the oven made
the door at 80 degrees read 0 (kitchen 49 of bench/skills.py) and put_in refused a door "in the
way" without another look."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("ompl", reason="the planner extra (ompl) is not installed")

from sim.skills.grasping import PutIn  # noqa: E402
from sim.skills.primitives import LookAgain, Reach  # noqa: E402


def _skill(well_seen: bool, oven_xy=(1.0, 0.5)) -> PutIn:
    skill = PutIn.__new__(PutIn)  # (what clear_view reads: the belief, the base)
    skill.view_cleared = False
    skill.belief = SimpleNamespace(oven_well_seen=well_seen, oven=SimpleNamespace(position=np.array(oven_xy)))
    skill.robot = SimpleNamespace(base_pose=lambda: (0.0, 0.0, 0.0))
    return skill


def test_an_oven_not_seen_whole_makes_the_hand_go_aside_and_the_robot_look_again_once():
    skill = _skill(well_seen=False)
    plan = skill.clear_view()
    assert [type(p) for p in plan] == [Reach, LookAgain]
    aside = np.asarray(plan[0].pose.p)
    assert aside[1] < 0  # the oven on the left (y > 0 from a base facing +x): the hand to the right
    assert plan[0].optional  # (out of reach: the look happens anyway)
    assert skill.clear_view() is None  # once a run: then the door is judged by what it sees


def test_the_hand_goes_to_the_side_away_from_the_oven():
    plan = _skill(well_seen=False, oven_xy=(1.0, -0.5)).clear_view()
    assert np.asarray(plan[0].pose.p)[1] > 0


def test_an_oven_seen_whole_needs_no_second_look():
    assert _skill(well_seen=True).clear_view() is None


def test_look_again_drops_the_plan_and_looks():
    looked = []
    skill = SimpleNamespace(look_again=lambda: looked.append(True))
    assert LookAgain("look").advance(skill) is False
    assert looked == [True]
