"""People and hardware faults in the simulated kitchen: each disturbance does what it says."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest

from kejia_bt.planning.state import WorldState

pytestmark = [pytest.mark.sim, pytest.mark.filterwarnings("ignore::DeprecationWarning")]

PRIOR = WorldState.of(["robot_at(table)", "on(cup,table)", "on(bottle,counter)", "on(pen,table)",
                       "on(box,table)", "door_close(oven)"])


def _world(kitchen, scenario=None, tmp_path=None, text=None):
    from kejia_bt.worlds.scenario import load_scenario
    from sim.world import SapienWorld

    if text is not None:
        path = tmp_path / "s.toml"
        path.write_text(textwrap.dedent(text))
        scenario = load_scenario(path)
    return SapienWorld(seed=0, prior=PRIOR, env=kitchen, scenario=scenario)


def _steps(world, n):
    for _ in range(n):
        world.step()


def _door(world) -> float:
    return float(world.env.mechanics.door_angle[0])


def test_a_person_opens_and_closes_the_door_at_ticks(kitchen, tmp_path):
    world = _world(kitchen, tmp_path=tmp_path, text="""
        [[disturbance]]
        say = "a person opens the door"
        at_tick = 2
        add = ["door_open(oven)"]
        remove = ["door_close(oven)"]
        [[disturbance]]
        say = "a person closes it again"
        at_tick = 60
        add = ["door_close(oven)"]
        remove = ["door_open(oven)"]
        """)
    events = []
    world.listeners.append(events.append)
    _steps(world, 55)
    assert _door(world) > math.radians(60)
    assert [e.say for e in events] == ["a person opens the door"] and "door_open(oven)" in events[0].added
    _steps(world, 60)
    assert _door(world) < world.env.oven_spec.closed_angle
    assert len(events) == 2


def test_a_person_moves_the_cup_and_the_oven(kitchen):
    world = _world(kitchen)
    env = world.env
    world.disturb("a person moves the cup to the counter", [("move_object", {"object": "cup", "place": "counter"})])
    _steps(world, 10)
    cup = env.cup.pose.p[0].numpy()
    L = env.layout
    assert abs(cup[1] - L.counter_center[1]) < L.counter_size[1] / 2
    assert abs(cup[2] - (L.counter_size[2] + 0.045)) < 0.01  # standing on the counter
    oven0 = env.oven.pose.sp
    world.disturb("a person moves the oven", [("move_oven", {"dx": 0.1, "yaw_deg": 10})])
    _steps(world, 10)
    oven1 = env.oven.pose.sp
    assert abs(oven1.p[0] - oven0.p[0] - 0.1) < 0.01 and abs(oven1.p[2] - oven0.p[2]) < 0.01
    yaw = lambda q: 2 * math.atan2(q[3], q[0])  # noqa: E731
    assert abs(math.degrees(yaw(oven1.q) - yaw(oven0.q)) - 10) < 1.0


def test_the_cup_moves_with_the_oven_and_can_be_taken_away(kitchen):
    world = _world(kitchen)
    env = world.env
    world.disturb("the cup goes in", [("open_door", {})])
    _steps(world, 50)
    world.disturb("put in", [("put_in_oven", {"object": "cup"})])
    _steps(world, 10)
    assert bool(env.mechanics.cup_inside()[0])
    world.disturb("move", [("move_oven", {"dy": 0.05})])
    _steps(world, 10)
    assert bool(env.mechanics.cup_inside()[0])
    world.disturb("away", [("take_away", {"object": "cup"})])
    _steps(world, 5)
    assert not bool(env.mechanics.cup_inside()[0]) and env.cup.pose.p[0, 0] > 5


def test_a_push_moves_the_arm_and_the_controller_brings_it_back(kitchen):
    world = _world(kitchen)
    _steps(world, 5)
    before = world.robot.qpos()[5]
    world.disturb("a person pushes the arm", [("push_arm", {"joint": "shoulder_pan", "torque": 80.0})])
    peak = 0.0
    for _ in range(40):
        world.step()
        peak = max(peak, abs(world.robot.qpos()[5] - before), world.robot.arm_effort_error())
    assert peak > 0.05  # the robot feels it (tracking error)
    assert abs(world.robot.qpos()[5] - before) < 0.01  # and the stiff drive recovers


def test_a_joint_offset_shifts_the_true_arm_but_not_the_reading(kitchen):
    world = _world(kitchen)
    _steps(world, 5)
    true0, read0 = world.robot.true_qpos()[7], world.robot.qpos()[7]
    world.disturb("the shoulder is off by 2 degrees", [("offset_joint", {"joint": "shoulder_lift", "deg": 2.0})])
    _steps(world, 30)
    assert abs(world.robot.qpos()[7] - read0) < 0.003  # the robot sees its arm where it wanted it
    assert abs(world.robot.true_qpos()[7] - true0 - math.radians(2.0)) < 0.003  # it is 2 degrees off


def test_backlash_makes_a_reversal_fall_short(kitchen):
    world = _world(kitchen)
    world.disturb("worn gears", [("backlash", {"joint": "shoulder_pan", "deg": 2.0})])
    start = world.robot.ctl.arm.copy()
    for delta in (0.2, 0.0):  # out and back: the reversal leaves the output a clearance short
        goal = start.copy()
        goal[0] += delta
        world.robot.ctl.arm_to(goal)
        _steps(world, 30)
    assert abs(world.robot.qpos()[5] - start[0]) < 0.003
    assert abs((world.robot.true_qpos()[5] - start[0]) - math.radians(1.0)) < 0.004


def test_a_turned_camera_displaces_what_the_robot_sees(kitchen):
    world = _world(kitchen)
    _steps(world, 3)
    world.look()
    cup0 = world.belief.positions["cup"].copy()
    truth = world.env.cup.pose.p[0].numpy()
    assert np.linalg.norm(cup0[:2] - truth[:2]) < 0.02
    world.disturb("a person knocks the head camera", [("turn_camera", {"camera": "head", "yaw_deg": 4.0})])
    world.look()
    moved = np.linalg.norm(world.belief.positions["cup"][:2] - truth[:2])
    dist = np.linalg.norm(truth[:2] - np.array(world.robot.base_pose()[:2]))
    assert moved > 0.5 * dist * math.radians(4.0)  # displaced roughly by distance x angle


def test_sensor_noise(kitchen):
    world = _world(kitchen)
    clean = world.robot.laser_scan().ranges.copy()
    world.disturb("noisy sensors", [("sensor_noise", {"laser_m": 0.02, "depth_m": 0.005})])
    noisy = world.robot.laser_scan().ranges
    ok = np.isfinite(clean) & np.isfinite(noisy)
    assert 0.01 < np.std(noisy[ok] - clean[ok]) < 0.03
    frame = world.robot.faults.frame("fetch_head", world.robot.true_head_frame())
    raw = world.robot.true_head_frame()
    valid = raw.depth > 0
    assert 0.003 < np.std(frame.depth[valid] - raw.depth[valid]) < 0.008


def test_a_person_holds_the_door_while_open_runs(kitchen, tmp_path):
    """The scenario's failure of open(oven): a person holds the door shut while it runs, once."""
    world = _world(kitchen, tmp_path=tmp_path, text="""
        [[failure]]
        action = "open(oven)"
        reason = "a person holds the door shut"
        """)
    from kejia_bt.skills.base import Skill, SkillStatus

    class Tug(Skill):  # a skill that pulls the door with a moderate torque
        name = "open"

        def on_start(self):
            self.t = 0

        def on_step(self):
            self.t += 1
            if self.t < 40:
                return SkillStatus.RUNNING
            return SkillStatus.SUCCESS

    world.skills.register("open", Tug)
    for attempt in range(2):
        skill = world.skill("open(oven)")
        skill.start("open(oven)")
        while skill.step() is SkillStatus.RUNNING:
            world.step()
            if world.people._door is not None:
                assert world.people._door.hold and world.people._door.target == 0.0
        world.step()
        assert world.people._door is None  # let go once the action is over
        if attempt == 0:
            assert world.scenario.failures[0].happened == 1


def test_scenario_errors_are_located(kitchen, tmp_path):
    from kejia_bt.worlds.scenario import ScenarioError

    cases = {
        'act = "turn_camra"': "no act 'turn_camra'; close matches: turn_camera",
        'act = "push_arm"\nparams = { joint = "elbow" }': "no arm joint 'elbow'",
        'act = "move_object"\nparams = { object = "cap", place = "table" }': "no object 'cap'",
        'act = "turn_camera"\nparams = { yaw = 3 }': "turn_camera has no parameter 'yaw'",
        'add = ["cooked(corn)"]': "cannot make cooked(corn) true",
    }
    for body, message in cases.items():
        with pytest.raises(ScenarioError) as info:
            _world(kitchen, tmp_path=tmp_path, text=f'[[disturbance]]\nsay = "x"\nat_tick = 1\n{body}\n')
        assert message in str(info.value) and "[[disturbance]] 1" in str(info.value), str(info.value)


SHIPPED = sorted((__import__("pathlib").Path(__file__).parents[2] / "scenarios").glob("*.toml"))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_every_shipped_scenario_can_be_acted_out(kitchen, path):
    from kejia_bt.worlds.scenario import load_scenario
    from sim.people.scenario import check_scenario

    check_scenario(load_scenario(path), kitchen.layout.places, ("cup", "bottle", "pen", "box"))


def test_scenario1_initial_difference_is_set_up_before_the_robot_looks(kitchen):
    from pathlib import Path

    world = _world(kitchen, scenario=str(Path(__file__).parents[2] / "scenarios" / "scenario1_cup_moved.toml"))
    cup = world.env.cup.pose.p[0].numpy()
    L = world.env.layout
    assert abs(cup[1] - L.counter_center[1]) < L.counter_size[1] / 2  # on the counter, not the table
    state = world.perceive()  # the robot looks at the table, where it believed the cup was
    assert not state.holds("on(cup,table)")  # the conflict of scenario 1, before the first action
    assert state.holds("on(cup,counter)")  # not in view anywhere: believed where it has not looked (a search)


def test_a_disturbance_waits_for_the_skill_to_reach_its_stage(kitchen, tmp_path):
    from kejia_bt.skills.base import Skill, SkillStatus

    world = _world(kitchen, tmp_path=tmp_path, text="""
        [[disturbance]]
        say = "a person pushes the arm as it approaches"
        during = "press"
        stage = "approach"
        act = "push_arm"
        """)

    class Staged(Skill):
        name = "press"

        def on_start(self):
            self.phase, self.t = "reach", 0

        def on_step(self):
            self.t += 1
            self.phase = "approach" if self.t >= 10 else "reach"
            return SkillStatus.RUNNING if self.t < 20 else SkillStatus.SUCCESS

    world.skills.register("press", Staged)
    events = []
    world.listeners.append(lambda e: events.append(world.tick))
    skill = world.skill("press(button)")
    skill.start("press(button)")
    while skill.step() is SkillStatus.RUNNING:
        world.step()
    assert events == [10]  # the world step right after the skill entered "approach" (its 10th step)
