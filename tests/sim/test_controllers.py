"""The arm's command following a planned path: along its straight segments, without stopping."""

from __future__ import annotations

import numpy as np

from sim.robot.controllers import Controllers


def _ctl() -> Controllers:
    ctl = Controllers()
    ctl.arm = np.zeros(7)
    ctl.arm_goal = np.zeros(7)
    return ctl


def test_a_path_is_followed_at_the_speed_limit_without_a_stop_at_each_waypoint():
    ctl = _ctl()
    path = [np.r_[0.1 * k, np.zeros(6)] for k in range(1, 11)]  # 1 rad in ten 0.1 rad segments
    ctl.arm_along(path, speed=1.0)
    ticks = 0
    while not ctl.arm_settled():
        ctl.advance(0.05)
        ticks += 1
    assert ticks == 20  # 1 rad at 1 rad/s in 0.05 s steps (one tick per waypoint would take longer)
    assert np.allclose(ctl.arm, path[-1])


def test_the_command_stays_on_the_straight_segments_between_waypoints():
    ctl = _ctl()
    corner = np.r_[1.0, np.zeros(6)]
    end = np.r_[1.0, 1.0, np.zeros(5)]
    ctl.arm_along([corner, end], speed=0.8)
    seen = []
    while not ctl.arm_settled():
        ctl.advance(0.05)
        seen.append(ctl.arm.copy())
    for q in seen:  # on the first leg (joint 1 still 0) or on the second (joint 0 at 1)
        assert abs(q[1]) < 1e-9 or abs(q[0] - 1.0) < 1e-9


def test_a_new_move_ends_the_path():
    ctl = _ctl()
    ctl.arm_along([np.r_[1.0, np.zeros(6)], np.r_[1.0, 1.0, np.zeros(5)]], speed=1.0)
    ctl.advance(0.05)
    ctl.arm_goal = ctl.arm.copy()  # (a skill's abort: hold still where it is)
    held = ctl.arm.copy()
    for _ in range(10):
        ctl.advance(0.05)
    assert np.allclose(ctl.arm, held)
    ctl.arm_to(np.zeros(7), speed=1.0)
    for _ in range(10):
        ctl.advance(0.05)
    assert np.allclose(ctl.arm, 0.0)


def test_a_turned_joint_takes_the_target_goal_and_path_with_it():
    """A roll's coordinate turned back a whole turn (sim.robot.robot.Robot._unwind): the command
    goes on along the same path, a turn back, and arrives where it was heading, a turn back."""
    ctl = _ctl()
    path = [np.r_[0.0, 0.0, 0.0, 0.0, -6.0 - 0.1 * k, 0.0, 0.0] for k in range(1, 5)]
    ctl.arm = np.r_[0.0, 0.0, 0.0, 0.0, -6.0, 0.0, 0.0]
    ctl.arm_along(path, speed=1.0)
    ctl.advance(0.05)
    shift = np.r_[0.0, 0.0, 0.0, 0.0, 2 * np.pi, 0.0, 0.0]
    before = ctl.arm.copy()
    ctl.turn_arm(shift)
    assert np.allclose(ctl.arm, before + shift)
    while not ctl.arm_settled():
        ctl.advance(0.05)
    assert np.allclose(ctl.arm, path[-1] + shift)
