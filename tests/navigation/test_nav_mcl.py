"""Monte Carlo localisation: global localisation from a uniform prior, and the kidnapped robot."""

from __future__ import annotations

import math

import pytest

from kejia_bt.navigation.floorplan import two_room_flat
from kejia_bt.navigation.geometry import Pose2D, wrap
from kejia_bt.navigation.mcl import MonteCarloLocaliser, kld_bound
from kejia_bt.navigation.occupancy import OccupancyMap
from kejia_bt.navigation.world2d import World2D

PLAN = two_room_flat()
MAP = OccupancyMap.from_floorplan(PLAN)


def error(mcl: MonteCarloLocaliser, world: World2D) -> tuple[float, float]:
    e = mcl.estimate(world.odometry())
    return math.hypot(e.x - world.pose.x, e.y - world.pose.y), abs(wrap(e.theta - world.pose.theta))


def run_until_localised(mcl: MonteCarloLocaliser, world: World2D, seconds: float) -> float | None:
    """Turn in place; return the world time at which the estimate is within 5 cm and 2 deg and
    the particles agree (or None)."""
    t0 = world.time
    while world.time - t0 < seconds:
        world.set_velocity(0.0, 0.6)
        mcl.update(world.odometry(), world.laser_scan())
        d, a = error(mcl, world)
        if d < 0.05 and a < math.radians(2) and mcl.converged():
            return world.time - t0
        world.step()
    return None


@pytest.mark.parametrize("start", [Pose2D(3.42, 4.23, 0.09), Pose2D(6.4, 2.0, -2.0)])
def test_global_localisation_from_a_uniform_prior(start):
    world = World2D(PLAN, start, seed=5)
    mcl = MonteCarloLocaliser(MAP, seed=5)
    mcl.reset_uniform()
    took = run_until_localised(mcl, world, seconds=10.0)
    assert took is not None, f"not localised within 10 s: {error(mcl, world)}"
    assert len(mcl) == mcl.config.min_particles  # KLD-sampling shrank the set


def test_kidnapped_robot_recovers():
    start = Pose2D(2.0, 3.6, 0.0)
    world = World2D(PLAN, start, seed=6)
    mcl = MonteCarloLocaliser(MAP, seed=6)
    mcl.reset(start, 0.05, 0.05)
    assert run_until_localised(mcl, world, seconds=2.0) is not None
    world.teleport(Pose2D(7.6, 2.4, 2.5))  # carried into the bedroom; odometry saw nothing
    world.step()
    mcl.update(world.odometry(), world.laser_scan(), force=True)
    assert error(mcl, world)[0] > 3.0
    took = run_until_localised(mcl, world, seconds=20.0)
    assert took is not None and mcl.injected > 0


def test_kld_bound_grows_with_the_bins():
    assert kld_bound(1, 0.02, 2.33) == 1
    assert kld_bound(10, 0.02, 2.33) < kld_bound(100, 0.02, 2.33) < kld_bound(1000, 0.02, 2.33)
