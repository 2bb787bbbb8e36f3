"""Driving with something held out in front (kejia_bt.navigation.navigator.Approach): the base
leaves furniture backing straight out and reaches it driving straight in, never turning in place
next to it (an arm holding a cup 60 cm ahead swept an open oven door shut when the base turned
there)."""

from __future__ import annotations

import math

from kejia_bt.navigation.flat import FlatWorld
from kejia_bt.navigation.geometry import Pose2D, wrap
from kejia_bt.navigation.navigator import Approach, NavState

CARRYING = Approach(straight_in=0.35, back_out=0.35)


def drive(world: FlatWorld, goal: str, approach: Approach | None, max_ticks: int = 2500) -> list[Pose2D]:
    """The true poses, one per control step, of a drive to ``goal``."""
    nav = world.navigator
    nav.go_to(world.places[goal], goal, approach=approach)
    poses = [world.sim.pose]
    for _ in range(max_ticks):
        state = nav.step()
        if not state.active:
            break
        world.step()
        poses.append(world.sim.pose)
    assert nav.state is NavState.SUCCEEDED, nav.failure
    return poses


def local(p: Pose2D, frame: Pose2D) -> tuple[float, float]:
    """``p``'s position in ``frame`` (x along its heading)."""
    dx, dy = p.x - frame.x, p.y - frame.y
    c, s = math.cos(frame.theta), math.sin(frame.theta)
    return dx * c + dy * s, -dx * s + dy * c


def test_carrying_it_backs_straight_out_and_drives_straight_in():
    world = FlatWorld(start=FlatWorld().places["table"])
    start, goal = world.places["table"], world.places["counter"]
    poses = drive(world, "counter", CARRYING)
    end = poses[-1]
    assert math.hypot(end.x - goal.x, end.y - goal.y) < 0.03 and abs(wrap(end.theta - goal.theta)) < math.radians(2)
    assert world.sim.collisions == 0
    # leaving: no turn until the base is 30 cm back from where it stood, straight behind it
    for p in poses:
        x, y = local(p, start)
        if x > -0.30:
            assert abs(wrap(p.theta - start.theta)) < math.radians(4), (x, math.degrees(p.theta))
            assert abs(y) < 0.05
        else:
            break
    else:
        raise AssertionError("the base never backed away")
    # arriving: over the last 30 cm in front of the goal the base faces the goal's way
    near = [p for p in poses if -0.30 < local(p, goal)[0] and math.hypot(p.x - goal.x, p.y - goal.y) < 0.31]
    assert near
    assert all(abs(wrap(p.theta - goal.theta)) < math.radians(4) for p in near)
    assert all(abs(local(p, goal)[1]) < 0.05 for p in near)


def test_without_it_the_base_turns_where_the_path_turns():
    """The default drive is unchanged: from the table it turns on the spot (no backing out)."""
    world = FlatWorld(start=FlatWorld().places["table"])
    start = world.places["table"]
    poses = drive(world, "counter", None)
    turned_near = any(abs(wrap(p.theta - start.theta)) > math.radians(30) and math.hypot(p.x - start.x, p.y - start.y) < 0.15
                      for p in poses)
    assert turned_near


def test_already_on_the_line_it_drives_straight_in():
    """A short move in along the goal's heading (a stance a few cm back) needs no lining up."""
    goal = FlatWorld().places["counter"]
    c, s = math.cos(goal.theta), math.sin(goal.theta)
    start = Pose2D(goal.x - 0.2 * c, goal.y - 0.2 * s, goal.theta)
    world = FlatWorld(start=start)
    for _ in range(20):  # (the localiser settles first: its prior is 10 cm wide)
        world.localiser.update(world.sim.odometry(), world.sim.laser_scan(), force=True)
    poses = drive(world, "counter", CARRYING)
    assert all(local(p, goal)[0] > -0.25 for p in poses)  # it never backed off to line up
    assert max(abs(wrap(p.theta - goal.theta)) for p in poses) < math.radians(4)
