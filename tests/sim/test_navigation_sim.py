"""The navigation stack in the SAPIEN kitchen: global localisation, the navigate skill from random
starts in both rooms, a person in the doorway and in the way, forbidden regions, robot_at from the
localised pose, the person actor, noisy odometry, the CLI's input errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytestmark = pytest.mark.sim


@pytest.fixture
def world(kitchen):
    from sim.world import SapienWorld

    w = SapienWorld.around(kitchen, seed=3)
    yield w
    kitchen.place_person()  # park it for the next test


def _start(world, pose, uniform=True):
    import sim.navigation as N

    N.teleport(world, pose)
    return world.renavigate(initial_guess=None if uniform else pose)


def _min_clearance(d, person_xy) -> float:
    from sim.env.props import PERSON_RADIUS

    t = np.array(d.true_path)[:, :2]
    return float(np.hypot(*(t - np.asarray(person_xy)).T).min()) - PERSON_RADIUS


@pytest.mark.parametrize("room, seed", [("kitchen", 1), ("kitchen", 2), ("bedroom", 3), ("bedroom", 4)])
def test_global_localisation_converges_from_a_uniform_prior(world, room, seed):
    """Turning in place from a uniform prior over the map: within 5 cm and 2 deg in 3 s."""
    import sim.navigation as N
    from kejia_bt.navigation.geometry import wrap

    start = N.free_pose(world.env.layout, np.random.default_rng(seed), room)
    nav = _start(world, start)
    loc = nav.localiser
    assert loc.spread()[0] > 1.0  # really uniform
    for _ in range(int(3.0 / world.dt)):
        world.robot.set_velocity(0.0, 0.6)
        loc.update(world.robot.odometry(), world.robot.laser_scan())
        e, p = loc.estimate(world.robot.odometry()), world.robot.true_base_pose()
        if math.hypot(e.x - p.x, e.y - p.y) < 0.05 and abs(wrap(e.theta - p.theta)) < math.radians(2) and loc.converged():
            break
        world.step()
    else:
        pytest.fail(f"not localised in 3 s from {start}: estimate {e}, truth {p}")
    world.robot.stop()


def test_reaches_the_oven_front_from_a_random_kitchen_start(world):
    """No pose given: the robot localises, drives to the counter (the oven's front) and docks."""
    import sim.navigation as N
    from kejia_bt.skills.base import SkillStatus

    start = N.free_pose(world.env.layout, np.random.default_rng(11), "kitchen", away=[(world.places["counter"].x, world.places["counter"].y)], keep=1.5)
    _start(world, start)
    d = N.drive(world, "counter", time_limit=90)
    assert d.status is SkillStatus.SUCCESS, d.failure
    pos, head = d.final_error
    assert pos < 0.025 and head < math.radians(2.5)
    assert world.nearest_place() == "counter"


def test_passes_the_person_in_the_doorway_from_a_random_start_in_the_second_room(world):
    """A person stands in the doorway (not on the map), then steps aside into the kitchen: the
    robot, started in the second room with no pose given, waits or steers round and keeps clear
    of the person, then reaches the oven front."""
    import sim.navigation as N
    from kejia_bt.skills.base import SkillStatus

    layout = world.env.layout
    start = N.free_pose(layout, np.random.default_rng(5), "bedroom")
    _start(world, start)
    dx, dy = N.doorway(layout)
    person = N.WalkingPerson((dx, dy), route=[(dx - 0.6, dy + 0.6), (dx - 0.8, 2.0)], speed=0.5, leave=world.time + 6.0)
    d = N.drive(world, "counter", person=person, time_limit=120)
    assert d.status is SkillStatus.SUCCESS, d.failure
    assert d.final_error[0] < 0.025
    assert max(p[0] for p in d.true_path) > dx + 0.5  # it really started behind the doorway
    # the robot's centre never came nearer to the person than its own radius (no contact)
    t = np.array(d.true_path)[:, :2]
    pp = np.array(d.person_path)
    n = min(len(t), len(pp))
    from sim.env.props import PERSON_RADIUS

    gap = np.hypot(*(t[:n] - pp[:n]).T).min() - PERSON_RADIUS
    assert gap > 0.28, f"came within {gap:.2f} m of the person"


def test_steers_round_a_person_standing_in_the_way(world):
    """A person stands on the straight line from the table to the counter: VFH* steers round."""
    import sim.navigation as N
    from kejia_bt.skills.base import SkillStatus

    world.env.place_person(0.2, -0.35)
    nav = world.renavigate()  # the start place, as the instance says
    d = N.drive(world, "counter", time_limit=90)
    assert d.status is SkillStatus.SUCCESS, d.failure
    assert _min_clearance(d, (0.2, -0.35)) > 0.3
    assert nav.navigator.path is not None


def test_forbidden_regions(world):
    """A goal inside a forbidden region: no path; a forbidden strip across the direct way: the
    robot goes round it, its body kept out (A* treats the edge as a wall, VFH* sees it too)."""
    import sim.navigation as N
    from kejia_bt.errors import KejiaError
    from kejia_bt.navigation.geometry import Rect
    from kejia_bt.skills.base import SkillStatus

    world.renavigate()
    world.places["far_corner"] = N.free_pose(world.env.layout, np.random.default_rng(2), "bedroom")
    world.forbidden_regions = ["bedroom"]
    skill = world.skill("navigate(far_corner)")
    skill.start("navigate(far_corner)")
    for _ in range(50):
        status = skill.step()
        if status is not SkillStatus.RUNNING:
            break
        world.step()
    assert status is SkillStatus.FAILURE and "no path" in skill.failure and "forbidden" in skill.failure
    # a strip between the table and the counter
    strip = Rect(-1.0, -0.75, 1.4, -0.25, "strip")
    world.regions["strip"] = strip
    world.forbidden_regions = ["strip"]
    d = N.drive(world, "counter", time_limit=90)
    assert d.status is SkillStatus.SUCCESS, d.failure
    t = np.array(d.true_path)
    assert strip.distance(t[:, 0], t[:, 1]).min() > 0.2  # the body (0.28 m radius) kept out, give or take
    world.forbidden_regions = ["nowhere"]  # a region no map has: a fault, as in every world
    skill = world.skill("navigate(table)")
    with pytest.raises(KejiaError, match="no region 'nowhere'"):
        skill.start("navigate(table)")


def test_robot_at_comes_from_the_localised_pose(world):
    """The percept's robot_at follows the localiser, not the joints: told it stands at the
    counter while it stands at the table, the robot believes the counter until the laser
    disagrees."""

    assert world.perceive().holds("robot_at(table)")
    nav = world.navigation
    nav.localiser.reset(world.places["counter"], 0.02, 0.01)
    assert world.nearest_place() == "counter"  # the belief
    assert world.perceive().holds("robot_at(counter)")
    assert math.hypot(world.robot.base_pose()[0] - world.places["table"].x, world.robot.base_pose()[1] - world.places["table"].y) < 0.1
    nav.reset("start")
    assert world.nearest_place() == "table"


def test_odometry_drifts_and_is_seeded(kitchen):
    from sim.world import SapienWorld

    ends = []
    for _ in range(2):
        w = SapienWorld.around(kitchen, seed=7)
        o0 = w.robot.odometry().pose
        w.robot.set_velocity(0.0, 1.0)
        for _ in range(30):
            w.step()
        w.robot.set_velocity(0.3, 0.0)
        for _ in range(20):
            w.step()
        w.robot.stop()
        w.step()
        odo, truth = o0.between(w.robot.odometry().pose), w.robot.odometry_model.origin.between(w.robot.true_base_pose())
        ends.append((odo.x, odo.y, odo.theta))
        assert 1e-4 < math.hypot(odo.x - truth.x, odo.y - truth.y) < 0.05  # drifts, a little
    assert ends[0] == ends[1]  # same seed, same drift


def test_person_actor(kitchen):
    """Parked out of the flat at reset; placed, the laser sees it; with a velocity it walks."""
    from sim.world import SapienWorld

    w = SapienWorld.around(kitchen, seed=0)
    assert math.hypot(*kitchen.person_xy()) > 20
    x, y, yaw = w.robot.base_pose()
    ahead = w.robot.laser_scan().ranges[110]
    kitchen.place_person(x, y + 1.2)  # in front of the robot (it faces +y)
    w.step()
    seen = w.robot.laser_scan().ranges[110]
    assert seen < ahead and abs(seen - (1.2 - 0.2 - 0.235)) < 0.04
    kitchen.place_person(2.55, -1.0, vy=0.5)
    for _ in range(20):
        w.step()
    assert abs(kitchen.person_xy()[1] - (-1.0 + 0.5 * 20 * w.dt)) < 0.02
    kitchen.reset(seed=0)
    assert math.hypot(*kitchen.person_xy()) > 20


@pytest.mark.parametrize("argv, message", [
    (["--to", "nowhere"], "--to nowhere: no such place"),
    (["--to", "counter", "--start", "1,2"], "--start '1,2': give random or X,Y,YAW"),
    (["--to", "counter", "--start", "0,1.3,0"], "not a free spot"),
    (["--to", "counter", "--forbid", "attic"], "--forbid attic: no such region"),
])
def test_cli_navigate_bad_input(argv, message, capsys):
    from kejia_bt.cli import main

    assert main(["sim", "navigate", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err


def test_forbidden_regions_from_constraints():
    from sim.env.params import Layout
    from sim.navigation import forbidden_from_constraints, regions

    names = regions(Layout())
    cs = [":- h(robot_at(bedroom),t).", ":- occurs(navigate(kitchen),t).", ":- occurs(open(oven),t).", ":- h(robot_at(attic),t)."]
    assert forbidden_from_constraints(cs, names) == ["bedroom", "kitchen"]


def test_the_committed_map_is_the_default_layout_s_and_scores_well():
    """The map navigate loads is the prior exploration's of the current layout (a changed layout
    would be re-explored), close to the true floor plan, and smaller as quadtrees than as grids."""
    import sim.navigation as N
    from kejia_bt.navigation.occupancy import map_error
    from sim.env.params import Layout

    layout = Layout()
    path = N.map_path(layout, 0, N.COMMITTED_MAPS)
    assert path.exists(), f"no committed map for this layout: run kejia sim map, copy {N.map_path(layout)} to sim/maps/"
    m, info = N.load_map(path)
    e = map_error(m, N.kitchen_plan(layout))
    assert e["surface_p95_m"] < 0.02 and e["mislabelled"] < 0.01 and e["coverage"] > 0.95
    assert info["memory_bytes"]["slam_map_quadtrees"] < info["memory_bytes"]["same_cells_as_grids"] / 2


def test_recovers_from_being_carried_away(world):
    """Localised at the table, the robot is carried into the second room (its odometry sees
    nothing): the scans stop fitting, the localiser injects particles, the robot relocalises
    and still reaches the oven front."""
    import sim.navigation as N
    from kejia_bt.navigation.geometry import Pose2D
    from kejia_bt.skills.base import SkillStatus

    nav = world.renavigate()
    assert nav.pose().distance(world.robot.true_base_pose()) < 0.03
    N.teleport(world, Pose2D(4.2, -1.5, 2.0))
    assert nav.localiser.estimate(world.robot.odometry()).distance(world.robot.true_base_pose()) > 3.0  # still believes the table
    d = N.drive(world, "counter", time_limit=90)
    assert d.status is SkillStatus.SUCCESS, d.failure
    assert d.localised_after is not None  # it found itself again (the first step believed the table)
    assert d.final_error[0] < 0.025
