"""Contact felt on every physics step (sim.robot.contact): a drive error beyond what the skill
expects stops the arm on that physics step, not at the end of the control step. The unit tests
feed the sense by hand; the `sim` one drives a real joint against its stop."""

from __future__ import annotations

import numpy as np
import pytest

from sim.robot.contact import ContactSense


class _Drives:
    """Seven joints that follow their targets, joint 1 stopped at ``stop`` rad (a wall)."""

    def __init__(self, stop: float = 0.3) -> None:
        self.q = np.zeros(7)
        self.qd = np.zeros(7)
        self.target = np.zeros(7)
        self.stop = stop
        self.held: list[np.ndarray] = []

    def read(self):
        return self.q.copy(), self.target.copy(), self.qd.copy()

    def hold(self, q):
        self.held.append(q.copy())
        self.target = q.copy()

    def physics_step(self, sense: ContactSense, dt: float = 0.01) -> None:
        before = self.q.copy()
        self.q += 0.5 * (self.target - self.q)
        self.q[1] = min(self.q[1], self.stop)
        self.qd = (self.q - before) / dt
        sense.substep()


def _control_step(drives: _Drives, sense: ContactSense, tick: int, target, limit=0.25, substeps=5, speed=0.8):
    drives.target = np.asarray(target, float).copy()
    sense.arm(limit, speed)
    sense.begin(tick)
    for _ in range(substeps):
        drives.physics_step(sense)
    sense.end()


def test_a_blocked_joint_is_felt_on_the_physics_step_its_error_passes_the_limit_and_held_there():
    drives = _Drives()
    sense = ContactSense(drives.read, drives.hold)
    target = np.zeros(7)
    for tick in range(1, 30):
        target[1] += 0.04  # the controllers' step at 0.8 rad/s, 20 Hz
        _control_step(drives, sense, tick, target)
        if sense.felt_in(tick):
            break
    felt = sense.felt
    assert felt is not None and felt.joint == 1 and felt.error > 0.25
    assert 1 <= felt.substep <= 5
    # the drives were held where the joints were: no more pushing for the rest of the step
    assert len(drives.held) == 1 and np.allclose(drives.target, drives.held[0])
    assert abs(drives.target[1] - drives.stop) < 1e-9
    # felt in the control step whose target first passes the wall by more than the limit
    assert target[1] - drives.stop < 0.25 + 0.04 + 1e-9


def test_a_free_motion_is_not_felt_and_a_disarmed_sense_feels_nothing():
    drives = _Drives(stop=np.inf)
    sense = ContactSense(drives.read, drives.hold)
    target = np.zeros(7)
    for tick in range(1, 40):
        target += 0.04
        _control_step(drives, sense, tick, target)
    assert sense.felt is None and 0.0 < sense.peak < 0.1
    blocked = _Drives(stop=0.0)
    sense = ContactSense(blocked.read, blocked.hold)
    _control_step(blocked, sense, 1, np.full(7, 1.0), limit=None)
    assert sense.felt is None and blocked.held == []


def test_a_joint_lagging_its_target_while_it_swings_fast_is_not_blocked():
    """A drive saturated on a long move or a reversal lags far behind its target, moving at
    speed: that is the motion's own effort (the shoulder lagged 0.25 rad at 0.87 rad/s tucking
    after put_in, and put_in failed as blocked)."""
    reading = {"q": np.zeros(7), "target": np.zeros(7), "qd": np.zeros(7)}
    sense = ContactSense(lambda: (reading["q"], reading["target"], reading["qd"]), lambda q: None)
    reading["target"][1], reading["qd"][1] = 0.3, -0.87  # a reversal: lagging and swinging
    sense.arm(0.25, 0.8)
    sense.begin(1)
    sense.substep()
    assert sense.felt is None and sense.peak == pytest.approx(0.3)
    reading["qd"][1] = 0.05  # the same error on a joint that stands: blocked
    sense.arm(0.25, 0.8)
    sense.substep()
    assert sense.felt is not None and sense.felt.joint == 1


def test_a_contact_belongs_to_the_control_step_it_was_felt_in():
    drives = _Drives(stop=0.0)
    sense = ContactSense(drives.read, drives.hold)
    _control_step(drives, sense, 7, [0.0, 0.5, 0, 0, 0, 0, 0])
    assert sense.felt_in(7) and not sense.felt_in(8)
    assert sense.felt.substep == 1  # (0.5 rad past the wall at once)


@pytest.mark.sim
@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_in_the_kitchen_an_arm_driven_past_its_joint_stop_is_stopped_on_that_physics_step(kitchen):
    from sim.env.agent import Q_ARM
    from sim.world import SapienWorld

    world = SapienWorld(seed=0, env=kitchen)
    robot = world.robot
    q = robot.qpos()[Q_ARM]
    limits = kitchen.agent.robot.get_qlimits()[0].cpu().numpy()[Q_ARM]
    j = 3  # elbow flex
    goal = q.copy()
    goal[j] = limits[j, 1] + 1.0  # a turn the joint cannot make: its stop blocks it
    robot.ctl.arm_to(goal, speed=0.8)
    for _ in range(200):
        robot.contact.arm(0.25, 0.8)
        world.step()
        if robot.contact_felt():
            break
    felt = robot.contact.felt
    assert felt is not None and felt.joint == j, "the joint stop was never felt"
    assert 1 <= felt.substep <= 5
    # the controllers stopped where the joint stands, and the drives hold it without pushing
    reading = robot.qpos()[Q_ARM]
    assert np.abs(robot.ctl.arm_goal - reading).max() < 0.02
    world.step()
    assert robot.arm_effort_error() < 0.05
