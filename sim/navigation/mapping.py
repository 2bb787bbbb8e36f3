"""The map: a prior exploration with GMapping, and the map cache.

The map is built by a prior exploration (:func:`build_map`): an operator's route
(:func:`kitchen_route`) through both rooms, driven by the VFH* follower on the estimate of a
GMapping-style Rao-Blackwellised particle filter fed by the PhysX laser and the noisy odometry.
The map frame is anchored at the exploration's start: the robot stands at the layout's nominal
start place (no randomisation) when the operator switches the mapper on. The map of the default
layout is committed (``sim/maps/``); another layout's is built once and cached under
``$KEJIA_CACHE`` (default ``~/.cache/kejia``)/``maps``, keyed by the layout.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time as _time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from kejia_bt.navigation.exploration import explore
from kejia_bt.navigation.geometry import Pose2D
from kejia_bt.navigation.interfaces import LaserScan, Odometry
from kejia_bt.navigation.occupancy import MapGeometry, OccupancyMap, map_error
from kejia_bt.navigation.quadtree import QuadTree
from kejia_bt.navigation.slam import GMapping
from sim.navigation.floorplan import doorway, kitchen_plan, places

MAP_VERSION = 1  # bump when the exploration or the map format changes (old cached maps are then rebuilt)
MAP_RESOLUTION = 0.05
MAP_PARTICLES = 10
COMMITTED_MAPS = Path(__file__).resolve().parent.parent / "maps"


def kitchen_route(layout) -> list[tuple[float, float]]:
    """An operator's tour from the start place: round the kitchen (both sides of the table,
    along the counter), through the doorway, round the second room, back into the kitchen."""
    (x0, x1), (y0, y1), x2 = layout.room_x, layout.room_y, layout.second_room_x
    dx, dy = doorway(layout)
    cy = layout.counter_center[1] + layout.counter_size[1] / 2
    ty = layout.table_center[1] + layout.table_size[1] / 2
    mid = (x1 + x2) / 2
    return [(x0 + 0.8, dy - 0.3), (x0 + 0.7, cy + 0.55), (x1 - 0.7, cy + 0.55), (x1 - 0.7, ty + 0.4), (x0 + 0.7, ty + 0.4),
            (x0 + 0.8, dy + 0.2), (dx - 0.9, dy), (dx + 0.9, dy), (mid, y0 + 0.7), (x2 - 0.6, y0 + 0.8), (mid + 0.3, dy),
            (mid - 0.2, y1 - 0.8), (x1 + 0.7, y1 - 0.7), (x1 + 0.6, dy), (dx - 0.9, dy), (0.0, dy - 0.3)]


class _Operator:
    """The robot as :func:`~kejia_bt.navigation.exploration.explore` drives it: noisy odometry,
    the laser, velocities; ``pose`` (the truth) only to score the exploration."""

    def __init__(self, robot) -> None:
        self.robot = robot

    @property
    def pose(self) -> Pose2D:
        return self.robot.true_base_pose()

    @property
    def time(self) -> float:
        return self.robot.time

    def odometry(self) -> Odometry:
        return self.robot.odometry()

    def laser_scan(self) -> LaserScan:
        return self.robot.laser_scan()

    def set_velocity(self, linear: float, angular: float, lateral: float = 0.0) -> None:
        self.robot.set_velocity(linear, angular)

    def stop(self) -> None:
        self.robot.stop()

    def step(self) -> None:
        self.robot.tick += 1
        self.robot.actuate()


#: the layout's fields that shape the map (what the laser sees, where the exploration starts)
MAP_FIELDS = ("room_x", "room_y", "second_room_x", "wall_thickness", "doorway_y", "table_center", "table_size",
              "counter_center", "counter_size")


def map_key(layout, seed: int = 0, particles: int = MAP_PARTICLES) -> str:
    """The map's cache key: the layout's geometry (:data:`MAP_FIELDS`, the start place's pose),
    the exploration's seed and particles, the map format's version."""
    geometry = {k: v for k, v in asdict(layout).items() if k in MAP_FIELDS}
    geometry["start"] = layout.places[layout.start_place]
    text = json.dumps({"layout": geometry, "seed": seed, "particles": particles, "version": MAP_VERSION,
                       "resolution": MAP_RESOLUTION}, sort_keys=True, default=str)
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def map_geometry(layout) -> MapGeometry:
    return MapGeometry.around(kitchen_plan(layout), MAP_RESOLUTION)


@dataclass
class MapBuild:
    """A map from the prior exploration and how it was made."""

    map: OccupancyMap
    info: dict = field(default_factory=dict)
    truth: list[tuple[float, float]] = field(default_factory=list)  # the true trail of the exploration
    raw: OccupancyMap | None = None  # the best particle's map before thresholding


def build_map(layout=None, seed: int = 0, particles: int = MAP_PARTICLES, time_limit: float = 400.0) -> MapBuild:
    """Drive the operator's route in a fresh kitchen env (nominal scene) while GMapping maps.

    Returns the thresholded map (what localisation and planning read) and ``info``: the
    exploration's figures, the map's error against the true floor plan and the quadtrees'
    memory against plain grids of the same cells."""
    import gymnasium as gym

    from sim.env import ENV_ID, Layout, Randomization
    from sim.robot.robot import Robot

    layout = layout if layout is not None else Layout()
    t0 = _time.perf_counter()
    env = gym.make(ENV_ID, obs_mode="none", layout=layout, randomization=Randomization.none(), render_mode=None)
    try:
        env.reset(seed=seed)
        robot = Robot(env, seed=seed, odometry_seed=seed)
        start = places(layout)[layout.start_place]
        plan = kitchen_plan(layout)
        slam = GMapping(MapGeometry.around(plan, MAP_RESOLUTION), start, particles=particles, match_beams=60, seed=seed)
        made = _time.perf_counter()
        ex = explore(_Operator(robot), slam, kitchen_route(layout), speed=0.4, turn=0.6, time_limit=time_limit)
        wall = _time.perf_counter() - made
    finally:
        env.close()
    raw = ex.map
    final = raw.thresholded()
    err = map_error(final, plan)
    truth_map = OccupancyMap.from_floorplan(plan, MAP_RESOLUTION)
    info = {
        "key": map_key(layout, seed, particles),
        "seed": seed,
        "particles": particles,
        "route_driven": ex.reached,
        "world_time_s": round(ex.time, 1),
        "updates": ex.updates,
        "resamples": ex.resamples,
        "exploration_wall_s": round(wall, 1),
        "env_setup_s": round(made - t0, 1),
        "slam_compute_s": round(ex.compute_s, 2),
        "ms_per_slam_update": round(1000 * ex.compute_s / max(ex.updates, 1), 1),
        "trajectory_rms_cm": round(100 * ex.trajectory_error.get("rms_m", math.nan), 2),
        "trajectory_rms_deg": round(ex.trajectory_error.get("rms_deg", math.nan), 3),
        "map_error": {k: round(v, 4) for k, v in err.items()},
        "cells": raw.shape[0] * raw.shape[1],
        "resolution_m": raw.resolution,
        "memory_bytes": {
            "slam_map_quadtrees": raw.nbytes,
            "slam_map_leaves": [len(raw.tree), len(raw.hits)],
            "thresholded_map_quadtrees": final.nbytes,
            "same_cells_as_grids": raw.grid_nbytes,
            "true_map_quadtrees": truth_map.nbytes,
            "all_particles_quadtrees": ex.memory.get("quadtrees"),
            "all_particles_as_grids": ex.memory.get("grids"),
        },
    }
    return MapBuild(final, info, [(p.x, p.y) for p in ex.trail], raw)


def save_map(path: str | Path, m: OccupancyMap, info: dict | None = None) -> Path:
    """The map's two quadtrees' grids and its geometry in one ``.npz`` (with ``info`` as JSON)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    g = m.geometry
    tmp = path.with_suffix(".tmp.npz")
    np.savez_compressed(tmp, logodds=m.logodds(), hits=m.hit_words(), origin=np.array(g.origin), resolution=g.resolution,
                        shape=np.array(g.shape), info=json.dumps(info or {}))
    os.replace(tmp, path)
    return path


def load_map(path: str | Path) -> tuple[OccupancyMap, dict]:
    with np.load(path) as z:
        g = MapGeometry(tuple(float(v) for v in z["origin"]), float(z["resolution"]), tuple(int(v) for v in z["shape"]))
        m = OccupancyMap(g, QuadTree.from_grid(z["logodds"].astype(np.int8)))
        m.set_grids(z["logodds"].astype(np.int8), z["hits"].astype(np.int16))
        return m, json.loads(str(z["info"]))


def cache_dir() -> Path:
    return Path(os.environ.get("KEJIA_CACHE", Path.home() / ".cache" / "kejia")) / "maps"


def map_path(layout, seed: int = 0, directory: Path | None = None) -> Path:
    return (directory or cache_dir()) / f"kitchen-{map_key(layout, seed)}.npz"


def kitchen_map(layout=None, seed: int = 0, rebuild: bool = False) -> tuple[OccupancyMap, dict]:
    """The map of ``layout`` from its prior exploration: the committed one (``sim/maps/``), else
    the cached one, else built now (about a minute here) and cached."""
    from sim.env.params import Layout

    layout = layout if layout is not None else Layout()
    if not rebuild:
        for directory in (COMMITTED_MAPS, cache_dir()):
            p = map_path(layout, seed, directory)
            if p.exists():
                return load_map(p)
    built = build_map(layout, seed)
    try:
        save_map(map_path(layout, seed), built.map, built.info)
    except OSError:
        pass  # a read-only home: the map lives for this process only
    return built.map, built.info
