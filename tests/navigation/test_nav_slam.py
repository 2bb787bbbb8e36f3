"""GMapping-style SLAM: the prior exploration of one room builds an accurate quadtree map."""

from __future__ import annotations

import numpy as np

from kejia_bt.navigation.exploration import explore
from kejia_bt.navigation.floorplan import FloorPlan, two_room_flat
from kejia_bt.navigation.geometry import Pose2D, Rect
from kejia_bt.navigation.occupancy import MapGeometry, map_error
from kejia_bt.navigation.slam import GMapping, low_variance
from kejia_bt.navigation.world2d import World2D


def kitchen_only() -> FloorPlan:
    flat = two_room_flat()
    door = Rect(4.95, 2.0, 5.05, 2.9, "closed door")
    return FloorPlan(Rect(-0.1, -0.1, 5.05, 6.1, "kitchen"), (*flat.obstacles, door), flat.regions, flat.places)


def test_exploring_a_room_maps_it_to_a_centimetre():
    plan = kitchen_only()
    start = Pose2D(3.4, 3.6, 0.0)
    world = World2D(plan, start, seed=4)
    slam = GMapping(MapGeometry.around(two_room_flat(), 0.05), start, particles=3, match_beams=60, seed=4)
    route = [(3.6, 4.4), (1.0, 4.4), (0.9, 1.4), (3.4, 1.2), (3.4, 3.4)]
    ex = explore(world, slam, route)
    assert ex.reached and world.collisions == 0
    assert ex.trajectory_error["rms_m"] < 0.03 and ex.trajectory_error["rms_deg"] < 0.5
    err = map_error(ex.map, plan)
    assert err["surface_mean_m"] < 0.02 and err["surface_p95_m"] < 0.05
    assert err["coverage"] > 0.9 and err["mislabelled"] < 0.01
    # the paper's point: the particles' maps as quadtrees take far less than grids
    assert ex.memory["quadtrees"] < ex.memory["grids"] / 3
    assert ex.map.nbytes < ex.map.grid_nbytes / 3


def test_low_variance_resampling_keeps_proportions():
    rng = np.random.default_rng(0)
    idx = low_variance(np.array([0.5, 0.25, 0.25, 0.0]), 8, rng)
    assert np.bincount(idx, minlength=4).tolist() == [4, 2, 2, 0]


def test_resampling_shares_maps_between_copies():
    plan = kitchen_only()
    start = Pose2D(3.4, 3.6, 0.0)
    world = World2D(plan, start, seed=5)
    # resample at every update: copies of a parent carry the same quadtrees until they diverge
    slam = GMapping(MapGeometry.around(two_room_flat(), 0.05), start, particles=4, match_beams=60, resample_threshold=1.01, seed=5)
    ex = explore(world, slam, [(3.6, 4.4), (2.0, 4.4)])
    assert ex.reached and ex.resamples == ex.updates - 1
    assert map_error(ex.map, plan)["surface_mean_m"] < 0.02
    assert len({id(p.tree) for p in slam.particles}) <= 4
