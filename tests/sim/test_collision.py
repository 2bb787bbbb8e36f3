"""Collision checking of arm configurations in the live scene (for RRT)."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = [pytest.mark.sim, pytest.mark.filterwarnings("ignore::DeprecationWarning")]

INTO_TABLE = np.array([0.0, 0.9, 0.0, 1.6, 0.0, 1.2, 0.0])  # reaching down over the table edge


@pytest.fixture
def checker(driver):
    from sim.robot.collision import ArmCollisionChecker

    driver.steps(5)
    return ArmCollisionChecker(driver.env)


def _state(env):
    return env.agent.robot.get_qpos()[0].numpy().copy(), env.cup.pose.p[0].numpy().copy()


def _into_the_table(checker):
    """A configuration that hits the table (searched from a seeded sample, so the test does
    not depend on one hand-picked pose)."""
    rng = np.random.default_rng(0)
    lo = np.array([-1.6, -1.2, -3, -2.2, -3, -2.1, -3])
    for q in rng.uniform(lo, -lo, (300, 7)):
        found = checker.contacts(q)
        if any("table" in c.a + c.b for c in found) and len(found) == 1:
            return q
    raise AssertionError("no sample hits the table")


def test_the_tuck_pose_is_free_and_a_check_moves_nothing(checker):
    from sim.env.agent import TUCK_ARM

    env = checker.env
    before = _state(env)
    assert checker.is_free(TUCK_ARM)
    hit = _into_the_table(checker)
    assert not checker.is_free(hit)
    after = _state(env)
    assert np.array_equal(before[0], after[0]) and np.array_equal(before[1], after[1])


def test_the_margin_is_kept_from_the_scene(checker):
    """Along a straight joint move into the table, the last configuration free with no margin is
    not free with a 1 cm margin: the margin is a clearance, not a penetration test."""
    from sim.env.agent import TUCK_ARM
    from sim.robot.collision import ArmCollisionChecker

    hit = _into_the_table(checker)
    tight = ArmCollisionChecker(checker.env, margin=0.0)
    wide = ArmCollisionChecker(checker.env, margin=0.01)
    ts = np.linspace(0.0, 1.0, 400)
    def table(c, q):
        return [k for k in c.contacts(q) if "table" in k.a + k.b]

    first = next(i for i, t in enumerate(ts) if table(tight, TUCK_ARM + t * (hit - TUCK_ARM)))
    last_clear = TUCK_ARM + ts[first - 1] * (hit - TUCK_ARM)
    assert not table(tight, last_clear) and table(wide, last_clear)
    assert not checker.path_free(TUCK_ARM, hit)
    with pytest.raises(ValueError, match="contact offset"):
        ArmCollisionChecker(checker.env, margin=0.02)


def test_the_world_offers_a_checker_that_carries_what_it_holds(kitchen):
    from kejia_bt.planning.state import WorldState
    from sim.env.agent import TUCK_ARM
    from sim.world import SapienWorld

    world = SapienWorld(seed=0, prior=WorldState.of(["robot_at(table)"]), env=kitchen)
    assert world.robot.collision_checker().is_free(TUCK_ARM)
    world.robot.held = "cup"  # the gripper was closed on the cup, but it is open: nothing is carried
    assert world.robot.collision_checker().attached == set()
