"""Perception from the head RGB-D camera, and SapienWorld's controllers and skills."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

pytestmark = [pytest.mark.sim, pytest.mark.filterwarnings("ignore::DeprecationWarning")]


def _frame(env):
    from sim.env.agent import HEAD_CAMERA
    from sim.perception import Frame

    env.scene.update_render(update_sensors=True, update_human_render_cameras=False)
    cam = env._sensors[HEAD_CAMERA]
    cam.capture()
    obs = cam.get_obs(rgb=True, depth=True, segmentation=False, position=False)
    params = cam.get_params()
    return Frame(rgb=obs["rgb"][0].numpy(), depth=obs["depth"][0, ..., 0].numpy().astype(np.float32) / 1000.0,
                 intrinsic=params["intrinsic_cv"][0].numpy().astype(np.float64),
                 extrinsic=params["extrinsic_cv"][0].numpy().astype(np.float64))


def _places(env):
    from sim.perception import PlaceRegion

    L = env.layout
    return [PlaceRegion("table", (L.table_center[0] - L.table_size[0] / 2, L.table_center[0] + L.table_size[0] / 2),
                        (L.table_center[1] - L.table_size[1] / 2, L.table_center[1] + L.table_size[1] / 2),
                        L.table_size[2])]


@pytest.mark.parametrize("seed", [0, 1, 3])
def test_objects_on_the_table(kitchen, Driver, seed):
    from sim.perception import perceive

    Driver(kitchen, seed=seed)
    percept = perceive(_frame(kitchen), _places(kitchen))
    assert {"on(cup,table)", "on(box,table)", "on(pen,table)"} <= percept.fluents
    for det in percept.detections:
        if det.category:
            truth = kitchen.objects[det.category].pose.p[0].numpy()
            assert np.linalg.norm(det.position[:2] - truth[:2]) < 0.04, det.category


def _at_counter(kitchen, door: float):
    from sim.env.agent import qpos_from

    bx, by, byaw = kitchen.layout.places["counter"]
    q = qpos_from(base=(bx, by, byaw), head=(0.0, 0.40), torso=0.3)
    kitchen.agent.robot.set_qpos(torch.tensor(q[None], dtype=torch.float32))
    kitchen.oven.set_qpos(torch.tensor([[door, 0.0]]))


@pytest.mark.parametrize("door", [0.0, 0.5, 1.2])
def test_oven_pose_and_door_angle(kitchen, Driver, door):
    from sim.perception import find_oven

    Driver(kitchen, seed=4)
    _at_counter(kitchen, door)
    oven = find_oven(_frame(kitchen), kitchen.oven_geom)
    assert oven is not None
    truth = kitchen.oven.pose.sp
    assert np.linalg.norm(oven.position - truth.p[:2]) < 0.02
    assert abs(oven.yaw - truth.rpy[2]) < 0.03
    assert abs(oven.door_angle - door) < 0.12
    assert oven.display == "idle"


def test_an_oven_whose_top_is_off_the_picture_is_not_misplaced(kitchen):
    """Looking down at a cup on the counter beside the oven (kitchen 3) the head sees the open
    door's top edge but not the body's top: that strip gave an oven 32 cm off with its door 27
    degrees open instead of 80. No percept is better than that one."""
    from sim.navigation import teleport
    from sim.world import SapienWorld

    world = SapienWorld.around(kitchen, seed=3)
    world.people.move_object("cup", place="counter")
    world.people.set_door(math.radians(80))
    teleport(world, world.places["counter"])
    world.robot.look_at(kitchen.objects["cup"].pose.p[0].cpu().numpy())
    for _ in range(10):
        world.step()
    world.look()
    oven = world.belief.last_percept.oven
    truth = kitchen.oven.pose.sp
    assert oven is None or (np.linalg.norm(oven.position - truth.p[:2]) < 0.03
                            and abs(oven.door_angle - math.radians(80)) < 0.1), oven


def test_display_states(kitchen, Driver):
    from sim.perception import find_oven

    Driver(kitchen, seed=0)
    _at_counter(kitchen, 0.0)
    m = kitchen.mechanics
    seen = {}
    for name, heating, done in (("idle", False, False), ("heating", True, False), ("done", False, True)):
        m.heating[:], m.done[:] = heating, done
        kitchen._shown = None
        kitchen._draw_state()
        seen[name] = find_oven(_frame(kitchen), kitchen.oven_geom).display
    assert seen == {"idle": "idle", "heating": "heating", "done": "done"}


@pytest.fixture
def world(kitchen):
    """A SapienWorld around the shared env (no second renderer)."""
    from kejia_bt.planning.state import WorldState
    from sim.world import SapienWorld

    prior = WorldState.of(["robot_at(table)", "on(cup,table)", "on(bottle,counter)", "on(pen,table)",
                           "on(box,table)", "door_close(oven)"])
    return SapienWorld.around(kitchen, seed=0, prior=prior)


def _run(world, action, limit=1500):
    from kejia_bt.skills.base import SkillStatus

    skill = world.skill(action)
    skill.start(action)
    for _ in range(limit):
        status = skill.step()
        world.step()
        if status is not SkillStatus.RUNNING:
            return status, skill
    return SkillStatus.RUNNING, skill


def test_world_protocol_and_first_percept(world):
    from kejia_bt.world import World

    assert isinstance(world, World)
    assert world.skills.missing(["navigate", "press", "wait"]) == []
    state = world.perceive()
    for fluent in ("robot_at(table)", "on(cup,table)", "on(box,table)", "on(pen,table)", "door_close(oven)",
                   "on(bottle,counter)", "outagent(cup)"):
        assert state.holds(fluent), fluent  # the bottle and the door: remembered from the prior
    t0 = world.time
    world.step()
    assert world.tick == 1 and math.isclose(world.time - t0, world.dt)


def test_navigate_press_wait(world):
    """Drive to the counter, press the perceived button (cup put in by hand), wait for popcorn."""
    import sapien

    from kejia_bt.skills.base import SkillStatus

    status, skill = _run(world, "navigate(counter)")
    assert status is SkillStatus.SUCCESS, skill.failure
    x, y, yaw = world.robot.base_pose()
    goal = world.places["counter"]
    gx, gy, gyaw = goal.x, goal.y, goal.theta
    assert math.hypot(x - gx, y - gy) < 0.05 and abs(yaw - gyaw) < 0.05
    env = world.env
    g = env.oven_geom
    c = (g.cavity_lo + g.cavity_hi) / 2
    c[2] = g.cavity_lo[2] + 0.048
    env.cup.set_pose(sapien.Pose(p=env.oven_world_point(c)))  # a person helps
    world.belief.memory = (world.belief.memory - {"on(cup,table)"}) | {"in(cup,oven)"}
    status, skill = _run(world, "press(button)")
    assert status is SkillStatus.SUCCESS, skill.failure
    status, skill = _run(world, "wait(oven)")
    assert status is SkillStatus.SUCCESS, skill.failure
    state = world.perceive()
    assert state.holds("cooked(corn)") and not state.holds("heating(oven)")
    assert bool(env.evaluate()["cooked"][0])


def test_laser_scan_and_base_interface(world):
    from kejia_bt.navigation.interfaces import BaseController

    assert isinstance(world.robot, BaseController)
    scan = world.robot.laser_scan()
    assert len(scan.ranges) == 221 and scan.valid.mean() > 0.9
    x, y, yaw = world.robot.base_pose()
    ahead = scan.ranges[len(scan.ranges) // 2]  # along +y, under the table: the +y wall
    expect = world.env.layout.room_y[1] - (y + 0.235 * math.sin(yaw))
    assert abs(ahead - expect) < 0.03
    world.robot.set_velocity(0.3, 0.0)
    for _ in range(10):
        world.step()
    world.robot.stop()
    world.step()
    moved = world.robot.odometry().pose
    assert 0.08 < math.hypot(moved.x - x, moved.y - y) < 0.2


@pytest.fixture
def own_world(kitchen):
    """A world on an env of its own: a failed arm skill can leave a continuous joint wound a
    turn, which would spin the shared env's arm in the tests after it."""
    import gymnasium as gym

    import sim
    from kejia_bt.planning.state import WorldState
    from sim.world import SapienWorld

    env = gym.make(sim.ENV_ID, obs_mode="none", oven_spec={"heat_time": 1.0})
    prior = WorldState.of(["robot_at(table)", "on(cup,table)", "on(bottle,counter)", "on(pen,table)",
                           "on(box,table)", "door_close(oven)"])
    yield SapienWorld.around(env, seed=0, prior=prior)
    env.close()


def test_grasp_the_cup_and_put_it_into_the_open_oven(own_world):
    """grasp(cup) at the table, navigate(counter), put_in(cup,oven) with the door opened by hand
    (its final tuck goes round the robot itself along an RRT path)."""
    from kejia_bt.skills.base import SkillStatus

    world = own_world
    env = world.env
    env.oven.set_qpos(torch.tensor([[1.45, 0.0]]))  # a person opened the door
    world.belief.memory = (world.belief.memory - {"door_close(oven)"}) | {"door_open(oven)"}
    world.perceive()
    status, skill = _run(world, "grasp(cup)")
    assert status is SkillStatus.SUCCESS, skill.failure
    assert world.perceive().holds("inagent(cup)")
    assert float(env.cup.pose.p[0, 2]) > env.layout.table_size[2] + 0.08  # lifted
    for action in ("navigate(counter)", "put_in(cup,oven)"):
        status, skill = _run(world, action)
        assert status is SkillStatus.SUCCESS, f"{action}: {skill.failure}"
    info = env.evaluate()
    assert bool(info["cup_in_oven"][0])
    cup = env.cup.pose.sp
    assert abs(cup.to_transformation_matrix()[2, 2]) > 0.95  # upright
    state = world.perceive()
    assert state.holds("in(cup,oven)") and state.holds("outagent(cup)")


@pytest.mark.parametrize("uid", ["head", "hand"])
def test_hiding_links_outside_the_view_leaves_the_picture_unchanged(kitchen, Driver, uid):
    """sim.env.agent.capture hides the robot's links outside a camera's view while it renders."""
    from sim.robot.cameras import capture, robot_culler

    Driver(kitchen, seed=2)
    _at_counter(kitchen, 0.6)
    for q_arm in (None, [0.2, 0.3, 0.0, 1.2, 0.0, 1.0, 0.0]):  # tucked; reaching in front
        if q_arm is not None:
            from sim.env.agent import Q_ARM

            q = kitchen.agent.robot.get_qpos().clone()
            q[0, Q_ARM] = torch.tensor(q_arm)
            kitchen.agent.robot.set_qpos(q)
        plain, _ = capture(kitchen, uid, depth=True, cull=False)
        culled, _ = capture(kitchen, uid, depth=True, cull=True)
        assert torch.equal(plain["rgb"], culled["rgb"]) and torch.equal(plain["depth"], culled["depth"])
    assert all(body.visibility == 1.0 for _, body, _, _ in robot_culler(kitchen).links)  # all restored


def test_the_display_tells_the_belief_where_the_cup_is_and_when_the_corn_is_done(world):
    """The cup is hidden in the shut oven while it heats; the robot believes it on the table. Its
    look at the glowing display moves the cup into the oven (the domain says the oven heats only
    with the food inside); once the display shows done, the corn is cooked (the domain's wait)."""
    import sapien

    import sim.navigation as N

    N.teleport(world, world.places["counter"])
    world.renavigate(initial_guess=world.places["counter"])
    env = world.env
    g = env.oven_geom
    c = (g.cavity_lo + g.cavity_hi) / 2
    c[2] = g.cavity_lo[2] + 0.048
    env.cup.set_pose(sapien.Pose(p=env.oven_world_point(c)))
    env.mechanics.heating[:] = True
    world.robot.look_at(world.kitchen.oven_look_point(None))
    for _ in range(10):
        world.step()
    assert world.belief.memory >= {"on(cup,table)", "door_close(oven)"}
    state = world.look()
    assert state.holds("heating(oven)") and state.holds("in(cup,oven)") and not state.holds("on(cup,table)")
    assert state.holds("robot_at(counter)") and not state.holds("cooked(corn)")
    for _ in range(int(2.0 / world.dt)):  # the test oven heats for 1 s
        world.step()
    state = world.look()
    assert state.holds("cooked(corn)") and not state.holds("heating(oven)") and state.holds("in(cup,oven)")
