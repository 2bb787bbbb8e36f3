"""The navigation stack (:mod:`kejia_bt.navigation`) on the simulated Fetch in the kitchen.

What the robot knows and how it knows it:

* **Odometry** (:class:`NoisyOdometry`): the base's joint motion between two readings, with a
  seeded drift (:class:`~kejia_bt.navigation.world2d.OdometryNoise`: 0.5 % long, turns 1 %
  short, random walks). ``SapienWorld.odometry()`` reports it; the true base joints
  (``SapienWorld.base_pose()``) serve the controllers of the arm skills and the scoring only.
* **The map** (:func:`kitchen_map`): built by a prior exploration (:func:`build_map`): an
  operator's route (:func:`kitchen_route`) through both rooms, driven by the VFH* follower on the
  estimate of a GMapping-style Rao-Blackwellised particle filter fed by the PhysX laser and the
  noisy odometry. The map frame is anchored at the exploration's start: the robot stands at the
  layout's nominal start place (no randomisation) when the operator switches the mapper on.
  The map of the default layout is committed (``sim/maps/``); another layout's is built once and
  cached under ``$KEJIA_CACHE`` (default ``~/.cache/kejia``)/``maps``, keyed by the layout.
* **Localisation**: Monte Carlo localisation on that map (:class:`SimNavigation`), from a
  Gaussian around the nominal start place (what the instance says: the robot starts at the
  table) or from a uniform prior (``initial_guess=None``: global localisation). It runs
  whenever the world reads the robot's place (``SapienWorld.nearest_place`` ->
  :meth:`SimNavigation.pose`), not only while navigating, so ``robot_at(P)`` in the percept
  comes from the localised pose.
* **Places and regions**: ``layout.places`` (x, y, yaw) are map-frame goals; the regions
  ``kitchen`` and ``bedroom`` (the second room behind the doorway; ``second_room`` is the same)
  are what "don't enter" constraints name (the table's top, which the laser does not see, is a
  keep-out zone marked on the map, :func:`keepout`): set ``world.forbidden_regions = ["bedroom"]`` (a
  plain attribute of the world; :func:`forbidden_from_constraints` reads them off the
  planner's constraints) and the path planner keeps out of them.

The ``navigate(P)`` skill (``sim.world.Navigate`` delegates to :class:`NavigateInKitchen`):
one control step of :class:`~kejia_bt.navigation.navigator.Navigator` per tick (localise, A*
slice, VFH* from the live laser, docking), cancellable, with progress and feedback, failing
with the navigator's reason ("no path", "blocked", "lost", "timed out").
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import time as _time
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from kejia_bt.navigation.exploration import explore
from kejia_bt.navigation.floorplan import FloorPlan
from kejia_bt.navigation.follower import LocalObstacles
from kejia_bt.navigation.geometry import Pose2D, Rect
from kejia_bt.navigation.interfaces import LaserScan, Odometry
from kejia_bt.navigation.mcl import MclConfig, MonteCarloLocaliser
from kejia_bt.navigation.navigator import NavConfig, Navigator, NavState
from kejia_bt.navigation.occupancy import MapGeometry, OccupancyMap, map_error
from kejia_bt.navigation.quadtree import QuadTree
from kejia_bt.navigation.skill import navigator_step
from kejia_bt.navigation.slam import GMapping
from kejia_bt.navigation.world2d import OdometryNoise, odometry_increment
from kejia_bt.skills.base import Skill, SkillStatus

MAP_VERSION = 1  # bump when the exploration or the map format changes (old cached maps are then rebuilt)
MAP_RESOLUTION = 0.05
MAP_PARTICLES = 10
COMMITTED_MAPS = Path(__file__).resolve().parent / "maps"

#: the regions of the flat, and other names for them
REGION_ALIASES = {"second_room": "bedroom", "living_room": "bedroom"}


# ---- the true floor plan (for scoring, random starts and tests; the robot never reads it) --------
def kitchen_plan(layout) -> FloorPlan:
    """The kitchen's obstacles at the laser's height (0.29 m) as a 2D floor plan: the walls with
    the doorway, the counter's cabinet, the table's legs (the top is above the laser), the
    second room's cabinet; regions ``kitchen`` and ``bedroom``; places from ``layout.places``."""
    (x0, x1), (y0, y1), x2 = layout.room_x, layout.room_y, layout.second_room_x
    t = layout.wall_thickness
    d0, d1 = layout.doorway_y
    walls = (
        Rect(x0 - t, y0 - t, x2 + t, y0, "south wall"),
        Rect(x0 - t, y1, x2 + t, y1 + t, "north wall"),
        Rect(x0 - t, y0, x0, y1, "west wall"),
        Rect(x2, y0, x2 + t, y1, "east wall"),
        Rect(x1, y0, x1 + t, d0, "partition south"),
        Rect(x1, d1, x1 + t, y1, "partition north"),
    )
    (tx, ty), (sx, sy, _) = layout.table_center, layout.table_size
    legs = tuple(Rect.around(lx, ly, 0.05, 0.05, "table leg")
                 for lx in (tx - sx / 2 + 0.05, tx + sx / 2 - 0.05) for ly in (ty - sy / 2 + 0.05, ty + sy / 2 - 0.05))
    (cx, cy), (csx, csy, _) = layout.counter_center, layout.counter_size
    counter = Rect(cx - csx / 2, cy - csy / 2 + 0.02, cx + csx / 2, cy + csy / 2 - 0.02, "counter")
    cabinet = Rect(x2 - 0.5, y1 - 1.4, x2, y1 - 0.4, "cabinet")
    return FloorPlan(Rect(x0 - t, y0 - t, x2 + t, y1 + t), (*walls, *legs, counter, cabinet), regions(layout), places(layout))


def keepout(layout) -> list[Rect]:
    """What the operator marks on the map after the exploration because the laser (0.29 m above
    the floor) cannot see it: the table's top, over its legs (Fetch would drive its torso into
    it). The navigator keeps the robot's body out of these as out of a forbidden region."""
    (tx, ty), (sx, sy, _) = layout.table_center, layout.table_size
    return [Rect.around(tx, ty, sx, sy, "table top")]


def footprint_plan(layout) -> FloorPlan:
    """The floor plan with what is above the laser too (the table's top): where the robot can stand."""
    return kitchen_plan(layout).with_obstacles(keepout(layout))


def regions(layout) -> dict[str, Rect]:
    """``kitchen`` and ``bedroom`` (the room behind the doorway; also ``second_room``)."""
    (x0, x1), (y0, y1), x2 = layout.room_x, layout.room_y, layout.second_room_x
    bedroom = Rect(x1 + layout.wall_thickness, y0, x2, y1, "bedroom")
    out = {"kitchen": Rect(x0, y0, x1, y1, "kitchen"), "bedroom": bedroom}
    out.update({alias: out[name] for alias, name in REGION_ALIASES.items()})
    return out


def places(layout) -> dict[str, Pose2D]:
    return {name: Pose2D(*map(float, xyt)) for name, xyt in layout.places.items()}


def doorway(layout) -> tuple[float, float]:
    """The doorway's centre."""
    return layout.room_x[1] + layout.wall_thickness / 2, sum(layout.doorway_y) / 2


def forbidden_from_constraints(constraints: Iterable, region_names: Iterable[str]) -> list[str]:
    """Regions that constraints keep the robot out of: a constraint that forbids the robot being
    at, or navigating to, a region (``:- h(robot_at(bedroom),t).``, ``:- occurs(navigate(bedroom),t).``,
    ``:- h(in_region(bedroom),t).``) keeps the path planner out of it on the way anywhere."""
    names = set(region_names)
    out: list[str] = []
    for c in constraints:
        text = str(getattr(c, "rule", getattr(c, "text", c)))
        for m in re.finditer(r"(?:robot_at|in_region|enter|navigate)\((\w+)\)", text):
            name = m.group(1)
            if name in names and name not in out:
                out.append(name)
    return out


# ---- odometry ---------------------------------------------------------------------------------
class NoisyOdometry:
    """Wheel odometry from the true base motion: each reading adds the true motion since the last
    one, distorted by ``noise`` (seeded), to the odometry pose. The odom frame is where the
    world frame is at the first reading (the pose starts at the true one) and drifts from it;
    the navigation stack reads only differences."""

    def __init__(self, noise: OdometryNoise | None = None, seed: int = 0) -> None:
        self.noise = noise if noise is not None else OdometryNoise()
        self.rng = np.random.default_rng(seed)
        self.pose = Pose2D()
        self.origin: Pose2D | None = None  # the true pose at the first reading
        self._last_true: Pose2D | None = None

    def read(self, true: Pose2D) -> Pose2D:
        if self._last_true is None:
            self.pose = self.origin = true
        else:
            delta = self._last_true.between(true)
            if abs(delta.x) + abs(delta.y) + abs(delta.theta) > 1e-9:
                self.pose = self.pose.compose(odometry_increment(delta, self.noise, self.rng))
        self._last_true = true
        return self.pose

    def carried(self, true: Pose2D) -> None:
        """The base was put somewhere else without its wheels turning (a teleport, a kidnapping)."""
        self._last_true = true


def true_pose(world) -> Pose2D:
    """The base's true pose from its joints (scoring only)."""
    return Pose2D.of(world.base_pose())


def odometry(world) -> Odometry:
    """``SapienWorld.odometry()``: the noisy odometry, read at most once per tick."""
    model = getattr(world, "_odometry_model", None)
    if model is None:
        model = world._odometry_model = NoisyOdometry(seed=1000 + _seed(world))
        world._odometry_tick = None
    if world._odometry_tick != world.tick:
        world._odometry_reading = Odometry(model.read(true_pose(world)), time=world.time)
        world._odometry_tick = world.tick
    return world._odometry_reading


def _seed(world) -> int:
    s = getattr(world.env, "_episode_seed", None)
    try:
        return int(np.asarray(s).reshape(-1)[0]) if s is not None else 0
    except (TypeError, ValueError, IndexError):
        return 0


def teleport(world, pose: Pose2D) -> None:
    """Put the base at ``pose`` (a random start, a kidnapping): the odometry does not see it."""
    import torch

    from sim.agent import Q_BASE

    odometry(world)  # the last reading before the carry
    robot = world.env.agent.robot
    q = robot.get_qpos().clone()
    q[0, Q_BASE[0]], q[0, Q_BASE[1]], q[0, Q_BASE[2]] = pose.x, pose.y, pose.theta
    robot.set_qpos(q)
    robot.set_qvel(torch.zeros_like(q))
    world.stop()
    world.step()  # let PhysX settle the base at the new place
    world._odometry_model.carried(true_pose(world))  # the wheels did not turn


# ---- the map: prior exploration with GMapping --------------------------------------------------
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
    """The SapienWorld as :func:`~kejia_bt.navigation.exploration.explore` drives it: noisy
    odometry, the laser, velocities; ``pose`` (the truth) only to score the exploration."""

    def __init__(self, world) -> None:
        self.w = world

    @property
    def pose(self) -> Pose2D:
        return true_pose(self.w)

    @property
    def time(self) -> float:
        return self.w.time

    def odometry(self) -> Odometry:
        return self.w.odometry()

    def laser_scan(self) -> LaserScan:
        return self.w.laser_scan()

    def set_velocity(self, linear: float, angular: float, lateral: float = 0.0) -> None:
        self.w.set_velocity(linear, angular)

    def stop(self) -> None:
        self.w.stop()

    def step(self) -> None:
        self.w.step()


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

    import sim
    from sim.params import Layout, Randomization
    from sim.world import SapienWorld

    layout = layout if layout is not None else Layout()
    t0 = _time.perf_counter()
    env = gym.make(sim.ENV_ID, obs_mode="none", layout=layout, randomization=Randomization.none(), render_mode=None)
    try:
        world = SapienWorld(env=env, seed=seed)
        world._odometry_model = NoisyOdometry(seed=seed)
        world._odometry_tick = None
        start = places(layout)[layout.start_place]
        plan = kitchen_plan(layout)
        slam = GMapping(MapGeometry.around(plan, MAP_RESOLUTION), start, particles=particles, match_beams=60, seed=seed)
        made = _time.perf_counter()
        ex = explore(_Operator(world), slam, kitchen_route(layout), speed=0.4, turn=0.6, time_limit=time_limit)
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
    from sim.params import Layout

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


# ---- localisation and the navigator on the world ------------------------------------------------
def nav_config() -> NavConfig:
    """The navigator's parameters for Fetch at 20 Hz (the 2D world's, which were tuned at 10 Hz)."""
    return NavConfig()


def mcl_config() -> MclConfig:
    """The localiser's parameters here: the 2D world's, with a temperature that grows with the
    particles' spread (measured: with it 16/16 uniform priors converged turning in place, within
    1.0 s; without it 2 of 16 in the second room locked onto its 180-degree look-alike)."""
    return MclConfig(spread_temperature=3.0)


class SimNavigation:
    """The navigation stack bound to a SapienWorld: map, localiser, navigator, places, regions.

    Args:
        world: the SapienWorld.
        map: the map (default: :func:`kitchen_map` of the world's layout).
        initial_guess: ``"start"`` (a Gaussian, 10 cm and 6 deg, around the layout's start
            place), a :class:`Pose2D`, or None (a uniform prior: global localisation).
        forbidden_regions: region names the robot must keep out of (also read, at each
            ``navigate``, from the world's ``forbidden_regions`` attribute).
    """

    def __init__(self, world, map: OccupancyMap | None = None, *, initial_guess: Pose2D | str | None = "start",
                 config: NavConfig | None = None, mcl: MclConfig | None = None, forbidden_regions: Sequence[str] = (),
                 seed: int | None = None) -> None:
        layout = world.env.layout
        self.world = world
        self.map_info: dict = {}
        if map is None:
            map, self.map_info = kitchen_map(layout)
        self.map = map
        seed = _seed(world) if seed is None else seed
        self.keepout = keepout(layout)
        self.localiser = MonteCarloLocaliser(map, mcl or mcl_config(), seed=2000 + seed, keepout=self.keepout)
        self.navigator = Navigator(world, map, self.localiser, config or nav_config(), forbidden=self.keepout)
        self.navigator.obstacles = LocalObstacles(keep=12, every=2)  # 0.6 s of scans at 20 Hz
        self.places = places(layout)
        self.regions = regions(layout)
        self.forbidden_regions = list(forbidden_regions)
        self.reset(initial_guess)

    def reset(self, initial_guess: Pose2D | str | None = "start") -> None:
        """Restart the localiser from a prior (see the class's arguments)."""
        if initial_guess == "start":
            layout = self.world.env.layout
            self.localiser.reset(self.places[layout.start_place], 0.1, math.radians(6))
        elif initial_guess is None:
            self.localiser.reset_uniform()
        else:
            assert isinstance(initial_guess, Pose2D)
            self.localiser.reset(initial_guess, 0.1, math.radians(6))
        self.localiser.last_odom = None
        if initial_guess is not None:  # a few looks standing still pull a Gaussian prior in
            for _ in range(3):
                self.localiser.update(self.world.odometry(), self.world.laser_scan(), force=True)
        self._tracked_tick = self.world.tick

    def track(self) -> None:
        """Feed the localiser when the base has moved since its last update (skills other than
        navigate move it too); the navigator does it itself while it steps."""
        w, loc = self.world, self.localiser
        if self._tracked_tick == w.tick:
            return
        self._tracked_tick = w.tick
        odom = w.odometry()
        last = loc.last_odom
        if last is not None:
            d = last.pose.between(odom.pose)
            if math.hypot(d.x, d.y) < loc.config.update_min_d and abs(d.theta) < loc.config.update_min_a:
                return  # (the scan costs ~3 ms: skip it when the localiser would not use it)
        loc.update(odom, w.laser_scan())

    def pose(self) -> Pose2D:
        """The localised pose now (map frame = world frame)."""
        if not self.navigator.state.active:
            self.track()
        return self.localiser.estimate(self.world.odometry())

    def localised(self, xy: float = 0.1, theta: float = math.radians(5)) -> bool:
        return self.localiser.converged(xy, theta) and self.localiser.w_fast > self.navigator.config.lost_fit

    def forbidden(self, names: Iterable[str]) -> list[Rect]:
        """The regions named (unknown names raise ``KeyError`` with the known ones)."""
        out = []
        for name in names:
            if name not in self.regions:
                raise KeyError(f"no region {name!r}; the regions are {', '.join(sorted(self.regions))}")
            out.append(self.regions[name])
        return out


def navigation(world, **kwargs) -> SimNavigation:
    """The world's navigation stack, made on first use (``kwargs`` go to :class:`SimNavigation`
    then; pass ``reset=True`` to make a new one)."""
    fresh = kwargs.pop("reset", False)
    nav = getattr(world, "_navigation", None)
    if nav is None or fresh:
        nav = world._navigation = SimNavigation(world, **kwargs)
    return nav


def localised_pose(world) -> Pose2D:
    """The robot's pose as the world states it (``robot_at``): the localiser's estimate."""
    return navigation(world).pose()


# ---- the skill ----------------------------------------------------------------------------------
class NavigateInKitchen(Skill):
    """``navigate(P)``: drive to place P (``layout.places``) by the navigation stack.

    Each step is one control step of the navigator. Succeeds within 1.2 cm and 1.5 deg of the
    place's pose (by the localiser's estimate, after settling); fails with the navigator's
    reason: ``no path ...`` (the goal or every way to it is blocked or forbidden), ``blocked
    ...`` (no way through for 30 s), ``lost ...`` (the localiser cannot recover within 30 s),
    ``timed out ...``. Stopping cancels the drive and stops the base. Regions named in the
    world's ``forbidden_regions`` attribute (and the stack's own) are kept out of.
    """

    name = "navigate"

    def on_start(self) -> None:
        from sim.agent import TUCK_ARM

        world = self.world
        self.error = ""
        if len(self.args) != 1:
            self.error = f"{self.action}: navigate takes one place, e.g. navigate(table)"
            return
        place = self.args[0]
        nav = navigation(world)
        if place not in nav.places:
            self.error = f"no place {place} on the map (places: {', '.join(sorted(nav.places))})"
            return
        names = [*nav.forbidden_regions, *getattr(world, "forbidden_regions", ())]
        try:
            forbidden = nav.forbidden(dict.fromkeys(names))
        except KeyError as e:
            self.error = f"{self.action}: {e.args[0]}"
            return
        if getattr(world, "held", None) is None:
            world.ctl.arm_to(TUCK_ARM)  # a held object stays in the carry pose
        self.nav = nav.navigator
        self.place = place
        self.nav.go_to(nav.places[place], place, forbidden)
        self.feedback = self.nav.feedback

    def on_step(self) -> SkillStatus:
        if self.error:
            return self.fail(self.error)
        return navigator_step(self, self.nav, self.place)

    def on_stop(self) -> None:
        if not self.error:
            self.nav.cancel()


# ---- a walking person (scripted) ----------------------------------------------------------------
@dataclass
class WalkingPerson:
    """A person for ``env.place_person``: stands at ``start`` from ``appear`` on, walks along
    ``route`` at ``speed`` from ``leave`` on, and waits while its next step would come within
    ``berth`` of the robot's centre plus its radius (people do not walk into robots).
    Call :meth:`tick` once per world step."""

    start: tuple[float, float]
    route: Sequence[tuple[float, float]] = ()
    speed: float = 0.6
    leave: float = math.inf
    appear: float = 0.0
    berth: float = 0.25
    robot_radius: float = 0.3
    _walked: float = 0.0
    _shown: bool = False

    def at(self, walked: float) -> tuple[float, float]:
        pts = [self.start, *self.route]
        s = walked
        for (x0, y0), (x1, y1) in zip(pts, pts[1:], strict=False):
            seg = math.hypot(x1 - x0, y1 - y0)
            if s <= seg:
                f = s / seg if seg > 0 else 0.0
                return x0 + f * (x1 - x0), y0 + f * (y1 - y0)
            s -= seg
        return pts[-1]

    def tick(self, world) -> tuple[float, float] | None:
        """Move the person for this step; returns where it stands (None before it appears)."""
        t = world.time
        if t < self.appear:
            return None
        if t >= self.leave and self.route:
            from sim.kitchen import PERSON_RADIUS

            nxt = self._walked + self.speed * world.dt
            x, y = self.at(nxt)
            rx, ry, _ = world.base_pose()
            if math.hypot(x - rx, y - ry) > PERSON_RADIUS + self.robot_radius + self.berth:
                self._walked = nxt
        xy = self.at(self._walked)
        world.env.place_person(*xy)
        return xy


@dataclass
class Drive:
    """One ``navigate`` run as :func:`drive` records it (true and localised poses per tick)."""

    status: SkillStatus
    failure: str
    goal: Pose2D
    time: float
    true_path: list[tuple[float, float, float]]
    localised_path: list[tuple[float, float, float]]
    person_path: list[tuple[float, float]]
    step_cpu_ms: list[float]
    sensor_cpu_ms: list[float]
    plans: int
    localised_after: float | None  # world seconds until the estimate first came within 5 cm and 2 deg of the truth
    settled_after: float | None = None  # ... until the robot itself considered itself localised (spread, not relocalising)

    @property
    def final_error(self) -> tuple[float, float]:
        """Position (m) and heading (rad) error of the true final pose against the goal."""
        x, y, th = self.true_path[-1]
        return math.hypot(x - self.goal.x, y - self.goal.y), abs(float(np.angle(np.exp(1j * (th - self.goal.theta)))))

    @property
    def localisation_errors(self) -> tuple[np.ndarray, np.ndarray]:
        """Per tick: the localised pose's position (m) and heading (rad) error against the truth."""
        t, e = np.array(self.true_path), np.array(self.localised_path)
        return np.hypot(*(t[:, :2] - e[:, :2]).T), np.abs(np.angle(np.exp(1j * (t[:, 2] - e[:, 2]))))


def drive(world, place: str, *, person: WalkingPerson | None = None, time_limit: float = 240.0, log=None) -> Drive:
    """Run the world's ``navigate(place)`` skill tick by tick (with ``person`` walking), recording
    the true and the localised poses; ``log(text)`` gets each new feedback."""
    nav = navigation(world)
    skill = world.skill(f"navigate({place})")
    skill.start(f"navigate({place})")
    goal = nav.places.get(place, Pose2D())
    true_path, loc_path, person_path = [], [], []
    n0 = len(nav.navigator.step_cpu_times)
    t0 = world.time
    localised_after = settled_after = None
    status, last = SkillStatus.RUNNING, ""
    while world.time - t0 < time_limit:
        if person is not None:
            xy = person.tick(world)
            if xy is not None:
                person_path.append(xy)
        status = skill.step()
        p, e = true_pose(world), nav.navigator.pose
        true_path.append((p.x, p.y, p.theta))
        loc_path.append((e.x, e.y, e.theta))
        if localised_after is None and p.distance(e) < 0.05 and p.heading_error(e) < math.radians(2):
            localised_after = world.time - t0
        if settled_after is None and nav.localiser.converged() and nav.navigator.state is not NavState.RELOCALISING:
            settled_after = world.time - t0
        if log is not None and skill.feedback and skill.feedback.split(":")[0] != last:
            last = skill.feedback.split(":")[0]
            log(f"[{world.time - t0:6.1f} s] {skill.feedback}")
        if status is not SkillStatus.RUNNING:
            break
        world.step()
    else:
        skill.stop()
        skill.failure = f"navigate({place}): not done within {time_limit:.0f} s of world time"
    nv = nav.navigator
    return Drive(status, skill.failure, goal, world.time - t0, true_path, loc_path, person_path,
                 [1000 * t for t in nv.step_cpu_times[n0:]], [1000 * t for t in nv.sensor_cpu_times[n0:]], nv.plans,
                 localised_after, settled_after)


def free_pose(layout, rng: np.random.Generator, room: str, clearance: float = 0.5, away: Sequence[tuple[float, float]] = (),
              keep: float = 0.0) -> Pose2D:
    """A random pose in ``room`` at least ``clearance`` from the true obstacles and ``keep`` from
    the points ``away`` (for random starts and goals)."""
    plan = footprint_plan(layout)
    r = regions(layout)[room]
    dx, dy = doorway(layout)
    for _ in range(10_000):
        x, y = rng.uniform(r.x0 + 0.3, r.x1 - 0.3), rng.uniform(r.y0 + 0.3, r.y1 - 0.3)
        if plan.clearance(x, y) < clearance or math.hypot(x - dx, y - dy) < 0.9:
            continue
        if any(math.hypot(x - ax, y - ay) < keep for ax, ay in away):
            continue
        return Pose2D(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
    raise RuntimeError(f"no free pose in {room}")


def trail_image(m: OccupancyMap, true_path: Sequence[tuple[float, float]], localised: Sequence[tuple[float, float]],
                person: Sequence[tuple[float, float]] = (), goal: Pose2D | None = None, scale: int = 4,
                title: str = "") -> np.ndarray:
    """The map with the true path (red), the localised path (blue), the person's positions
    (purple discs) and the goal (green), as a BGR image."""
    import cv2

    img = m.image(None, scale)
    g = m.geometry
    h = img.shape[0]

    def px(x: float, y: float) -> tuple[int, int]:
        return (int(round((x - g.origin[0]) / g.resolution * scale)), int(round(h - (y - g.origin[1]) / g.resolution * scale)))

    for path, colour, width in ((true_path, (0, 0, 220), 3), (localised, (220, 60, 0), 1)):
        pts = np.array([px(x, y) for x, y in path], np.int32).reshape(-1, 1, 2)
        if len(pts) > 1:
            cv2.polylines(img, [pts], False, colour, width, cv2.LINE_AA)

    from sim.kitchen import PERSON_RADIUS

    seen = []
    for x, y in person:
        if not seen or math.hypot(x - seen[-1][0], y - seen[-1][1]) > 0.15:
            seen.append((x, y))
    for i, (x, y) in enumerate(seen):
        shade = int(120 + 120 * (i + 1) / len(seen))
        cv2.circle(img, px(x, y), int(PERSON_RADIUS / g.resolution * scale), (shade, 40, shade), -1 if i == len(seen) - 1 else 1,
                   cv2.LINE_AA)
    if len(true_path):
        cv2.circle(img, px(*true_path[0]), 2 * scale, (0, 0, 220), -1)
    if goal is not None:
        p = px(goal.x, goal.y)
        cv2.circle(img, p, 2 * scale, (0, 160, 0), 2)
        tip = px(goal.x + 0.4 * math.cos(goal.theta), goal.y + 0.4 * math.sin(goal.theta))
        cv2.arrowedLine(img, p, tip, (0, 160, 0), 2, cv2.LINE_AA)
    if title:
        cv2.putText(img, title, (8, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (40, 40, 40), 1, cv2.LINE_AA)
    legend = "red: true path   blue: localised path   purple: person   green: goal"
    cv2.putText(img, legend, (8, h - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (40, 40, 40), 1, cv2.LINE_AA)
    return img


__all__ = [
    "Drive", "MapBuild", "NavigateInKitchen", "drive", "footprint_plan", "keepout", "NoisyOdometry", "SimNavigation", "WalkingPerson", "build_map", "doorway",
    "forbidden_from_constraints", "free_pose", "kitchen_map", "kitchen_plan", "kitchen_route", "load_map", "localised_pose",
    "navigation", "odometry", "places", "regions", "save_map", "teleport", "trail_image", "true_pose",
]
