"""The navigate skill in the 2D flat: random starts, obstacles, people, forbidden rooms, cancelling,
failing clearly."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kejia_bt.errors import KejiaError
from kejia_bt.navigation.flat import FlatWorld
from kejia_bt.navigation.geometry import Pose2D, wrap
from kejia_bt.navigation.navigator import NavConfig, NavState
from kejia_bt.navigation.world2d import Obstacle, box, circle
from kejia_bt.skills.base import Skill, SkillStatus
from kejia_bt.world import World


def run(world: FlatWorld, skill: Skill, max_ticks: int = 1500) -> tuple[SkillStatus, list[float], int]:
    """Tick the skill as a behaviour tree would (skill step, then world step); cap the ticks."""
    progress = []
    for tick in range(max_ticks):
        status = skill.step()
        progress.append(skill.progress)
        if status is not SkillStatus.RUNNING:
            return status, progress, tick
        world.step()
    raise AssertionError(f"tick cap hit: {skill.feedback}")


def random_start(world: FlatWorld, rng: np.random.Generator, room: str) -> Pose2D:
    r = world.regions[room]
    while True:
        x, y = rng.uniform(r.x0 + 0.4, r.x1 - 0.4), rng.uniform(r.y0 + 0.4, r.y1 - 0.4)
        if world.plan.clearance(x, y) > 0.45:
            return Pose2D(x, y, rng.uniform(-math.pi, math.pi))


@pytest.mark.parametrize(("seed", "room", "place"), [(1, "kitchen", "bed"), (2, "bedroom", "table"), (3, "bedroom", "counter")])
def test_reaches_a_place_in_the_other_room_from_a_random_start(seed, room, place):
    rng = np.random.default_rng(seed)
    probe = FlatWorld()
    start = random_start(probe, rng, room)
    world = FlatWorld(start=start, seed=seed)
    assert isinstance(world, World)
    skill = world.skill(f"navigate({place})")
    skill.start(f"navigate({place})")
    status, progress, _ = run(world, skill)
    goal, true = world.places[place], world.sim.pose
    assert status is SkillStatus.SUCCESS, skill.feedback
    assert math.hypot(true.x - goal.x, true.y - goal.y) < 0.03
    assert abs(wrap(true.theta - goal.theta)) < math.radians(2)
    assert world.sim.collisions == 0
    assert progress[-1] == 1.0 and progress[0] < 0.2 and skill.feedback.startswith(f"at {place}")
    assert world.perceive().holds(f"robot_at({place})")


def test_waits_for_a_person_in_the_doorway_and_goes_on():
    person = Obstacle(circle(5.0, 2.45), route=[(5.6, 0.8)], speed=0.5, start=12.0)
    world = FlatWorld(start=Pose2D(3.0, 3.6, 0.0), obstacles=[person], seed=4)
    skill = world.skill("navigate(bed)")
    skill.start("navigate(bed)")
    seen_waiting = False
    for _ in range(1500):
        status = skill.step()
        seen_waiting |= skill.feedback.startswith("waiting") or skill.feedback.startswith("avoiding")
        if status is not SkillStatus.RUNNING:
            break
        world.step()
    assert status is SkillStatus.SUCCESS, skill.feedback
    assert seen_waiting and world.sim.collisions == 0 and world.time > 12.0


def test_blocked_for_too_long_fails_clearly():
    person = Obstacle(circle(5.0, 2.45))  # stands in the doorway for good
    world = FlatWorld(start=Pose2D(3.0, 3.6, 0.0), obstacles=[person], nav=NavConfig(block_timeout=6.0), seed=5)
    skill = world.skill("navigate(bed)")
    skill.start("navigate(bed)")
    status, _, _ = run(world, skill)
    assert status is SkillStatus.FAILURE and "blocked" in skill.failure and world.sim.collisions == 0


def test_a_chair_on_the_way_is_passed():
    world = FlatWorld(start=Pose2D(1.0, 4.2, 0.0), obstacles=[Obstacle(box(2.4, 4.3))], seed=6)
    skill = world.skill("navigate(kitchen)")
    skill.start("navigate(kitchen)")
    status, _, _ = run(world, skill)
    assert status is SkillStatus.SUCCESS and world.sim.collisions == 0


def test_forbidden_room_means_no_path():
    world = FlatWorld(start=Pose2D(3.0, 3.6, 0.0))
    world.forbidden_regions = ["bedroom"]
    skill = world.skill("navigate(bed)")
    skill.start("navigate(bed)")
    status, _, ticks = run(world, skill)
    assert status is SkillStatus.FAILURE and "no path" in skill.failure and "forbidden" in skill.failure
    assert ticks < 5 and world.sim.travelled == 0.0


def test_cancel_stops_the_base():
    world = FlatWorld(start=Pose2D(3.0, 3.6, 0.0))
    skill = world.skill("navigate(bed)")
    skill.start("navigate(bed)")
    for _ in range(25):
        skill.step()
        world.step()
    assert world.sim.command[0] > 0
    skill.stop()
    assert world.sim.command == (0.0, 0.0, 0.0) and world.navigator.state is NavState.IDLE


def test_kidnapped_on_the_way_relocalises_and_arrives():
    world = FlatWorld(start=Pose2D(3.0, 3.6, 0.0), seed=7)
    skill = world.skill("navigate(bed)")
    skill.start("navigate(bed)")
    for _ in range(20):
        skill.step()
        world.step()
    world.sim.teleport(Pose2D(1.5, 1.2, 1.0))  # carried off; odometry saw nothing
    states = set()
    for _ in range(2000):
        status = skill.step()
        states.add(world.navigator.state)
        if status is not SkillStatus.RUNNING:
            break
        world.step()
    assert status is SkillStatus.SUCCESS, skill.feedback
    assert NavState.RELOCALISING in states and world.sim.collisions == 0


def test_a_map_that_never_fits_fails_as_lost():
    from kejia_bt.navigation.floorplan import FloorPlan
    from kejia_bt.navigation.geometry import Rect
    from kejia_bt.navigation.occupancy import OccupancyMap

    # a map of somewhere else: one empty 14 m hall; the scans fit it nowhere
    walls = (Rect(-3.0, -4.1, 11.0, -4.0), Rect(-3.0, 10.0, 11.0, 10.1), Rect(-3.1, -4.1, -3.0, 10.1), Rect(11.0, -4.1, 11.1, 10.1))
    elsewhere = FloorPlan(Rect(-3.1, -4.1, 11.1, 10.1), walls)
    world = FlatWorld(start=Pose2D(3.0, 3.6, 0.0), map=OccupancyMap.from_floorplan(elsewhere), nav=NavConfig(lost_timeout=3.0), seed=8)
    skill = world.skill("navigate(bed)")
    skill.start("navigate(bed)")
    status, _, _ = run(world, skill)
    assert status is SkillStatus.FAILURE and "lost" in skill.failure
    assert world.sim.command == (0.0, 0.0, 0.0) and world.sim.collisions == 0


def test_unknown_place_is_a_fault():
    world = FlatWorld()
    with pytest.raises(KejiaError, match="no pose for place 'tabel'.*table"):
        world.skill("navigate(tabel)").start("navigate(tabel)")


class _Fold(Skill):
    """An arm folded in over a few control steps (the simulated kitchen's StowArm stands in)."""

    name = "stow_arm"

    def __init__(self, world, steps: int, fail: bool = False) -> None:
        super().__init__(world)
        self.left, self.fails, self.steps_taken = steps, fail, 0

    def on_step(self) -> SkillStatus:
        self.steps_taken += 1
        self.left -= 1
        if self.left > 0:
            return SkillStatus.RUNNING
        return self.fail("no path to the tuck") if self.fails else SkillStatus.SUCCESS


class _ArmOutFlat(FlatWorld):
    """A flat whose robot has an arm left out by a failed skill: it must be folded in first."""

    def __init__(self, fail: bool = False, **kw) -> None:
        super().__init__(**kw)
        self.fold = _Fold(self, steps=5, fail=fail)
        self.prepared_at: int | None = None

    def stow_arm(self):
        self.fold.start("stow_arm")
        return self.fold

    def prepare_to_drive(self):
        self.prepared_at = self.fold.steps_taken
        return None


def test_an_arm_left_out_is_folded_in_before_the_base_drives():
    """Popcorn seed 9: open(oven) stopped the hand behind the oven's door; the drive to the table
    then began at once, the arm swinging to the tuck as it went. Navigate now runs the world's
    fold first and drives once it has ended."""
    world = _ArmOutFlat(start=Pose2D(1.0, 1.0, 0.0))
    start = world.sim.pose
    skill = world.skill("navigate(table)")
    skill.start("navigate(table)")
    for _ in range(4):
        assert skill.step() is SkillStatus.RUNNING and "folding the arm in" in skill.feedback
        world.step()
        assert (world.sim.pose.x, world.sim.pose.y) == pytest.approx((start.x, start.y), abs=1e-9)
    status, _, _ = run(world, skill)
    assert world.prepared_at == 5  # (the drive was prepared once the fold had ended)
    assert status is SkillStatus.SUCCESS, skill.feedback


def test_a_fold_that_fails_fails_the_drive_with_why_and_the_base_stays():
    world = _ArmOutFlat(fail=True, start=Pose2D(1.0, 1.0, 0.0))
    start = world.sim.pose
    skill = world.skill("navigate(table)")
    skill.start("navigate(table)")
    status, _, _ = run(world, skill)
    assert status is SkillStatus.FAILURE
    assert skill.failure == "navigate(table): the arm cannot be folded in to drive (no path to the tuck)"
    assert world.prepared_at is None and (world.sim.pose.x, world.sim.pose.y) == (start.x, start.y)
