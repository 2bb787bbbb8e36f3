"""Navigation: quadtree occupancy maps, GMapping-style SLAM, Monte Carlo localisation, A*, VFH*.

The simulator-independent core of KeJia's navigation module (paper Section 4.3.1): a map built
by a prior exploration (:mod:`.slam`, :mod:`.exploration`) and stored as quadtrees
(:mod:`.quadtree`, :mod:`.occupancy`), a particle-filter localiser fed by a laser scan
(:mod:`.mcl`), A* for way points (:mod:`.astar`) and VFH* for the local heading (:mod:`.vfh`,
:mod:`.follower`), driven one control step at a time by :class:`Navigator` and offered to
behaviour trees as the ``navigate(P)`` skill (:class:`NavigateSkill`).

A world feeds it through two small protocols (:mod:`.interfaces`):

* :class:`BaseController`: ``laser_scan() -> LaserScan`` (beam angles and ranges in the laser
  frame, ``inf`` for no return, the laser's mount in the base frame), ``odometry() -> Odometry``
  (the base's drifting pose in its odom frame, and the world time), ``set_velocity(linear,
  angular, lateral=0)`` held until the next command, ``stop()``.
* :class:`NavigationWorld`: a world attribute ``navigator`` (a :class:`Navigator` bound to the
  base and the map), ``places`` (place name -> map-frame :class:`Pose2D`), ``regions`` (name ->
  :class:`Rect`) and ``forbidden_regions`` (names the robot must keep out of now).

:class:`World2D` implements the first by ray casting against a :class:`FloorPlan`;
:class:`FlatWorld` wraps it as a whole :class:`~kejia_bt.world.World` for tests and benchmarks.
"""

from kejia_bt.navigation.astar import AStar, CostParams, Path, PlanningGrid
from kejia_bt.navigation.exploration import Exploration, explore
from kejia_bt.navigation.flat import FlatWorld
from kejia_bt.navigation.floorplan import FloorPlan, two_room_flat
from kejia_bt.navigation.follower import FollowConfig, PathFollower
from kejia_bt.navigation.geometry import Circle, Pose2D, Rect
from kejia_bt.navigation.interfaces import BaseController, LaserScan, Odometry, ScanOdometrySource
from kejia_bt.navigation.laser import LaserSpec
from kejia_bt.navigation.likelihood import LikelihoodField
from kejia_bt.navigation.mcl import MclConfig, MonteCarloLocaliser
from kejia_bt.navigation.navigator import NavConfig, Navigator, NavState
from kejia_bt.navigation.occupancy import LogOdds, MapGeometry, OccupancyMap, map_error
from kejia_bt.navigation.quadtree import QuadTree
from kejia_bt.navigation.skill import NavigateSkill, NavigationWorld
from kejia_bt.navigation.slam import GMapping
from kejia_bt.navigation.vfh import VfhConfig, VFHStar
from kejia_bt.navigation.world2d import Obstacle, OdometryNoise, World2D

__all__ = [
    "AStar", "BaseController", "Circle", "CostParams", "Exploration", "FlatWorld", "FloorPlan", "FollowConfig", "GMapping",
    "LaserScan", "LaserSpec", "LikelihoodField", "LogOdds", "MapGeometry", "MclConfig", "MonteCarloLocaliser", "NavConfig",
    "NavState", "NavigateSkill", "NavigationWorld", "Navigator", "Obstacle", "OccupancyMap", "Odometry", "OdometryNoise",
    "Path", "PathFollower", "PlanningGrid", "Pose2D", "QuadTree", "Rect", "ScanOdometrySource", "VFHStar", "VfhConfig",
    "World2D", "explore", "map_error", "two_room_flat",
]
