"""The navigation stack (:mod:`kejia_bt.navigation`) on the simulated Fetch in the kitchen.

What the robot knows and how it knows it:

* **Odometry**: the base's joint motion with a seeded drift (:class:`sim.robot.odometry.NoisyOdometry`:
  0.5 % long, turns 1 % short, random walks), read through :meth:`sim.robot.robot.Robot.odometry`;
  the true base joints serve the arm skills' controllers and the scoring only.
* **The map** (:mod:`~sim.navigation.mapping`): built by a prior exploration with GMapping, committed
  for the default layout, cached for others.
* **Localisation and the navigator** (:mod:`~sim.navigation.stack`): Monte Carlo localisation on
  that map; ``robot_at(P)`` in the percept comes from the localised pose.
* **Places and regions** (:mod:`~sim.navigation.floorplan`): ``layout.places`` (x, y, yaw) are
  map-frame goals; the regions ``kitchen`` and ``bedroom`` are what "don't enter" constraints
  name (the table's top, which the laser does not see, is a keep-out zone marked on the map).

The ``navigate(P)`` skill is :class:`kejia_bt.navigation.skill.NavigateSkill`, the same as in the
2D world: :class:`sim.world.SapienWorld` implements its
:class:`~kejia_bt.navigation.skill.NavigationWorld` protocol. :mod:`~sim.navigation.drive` has the
tools of benchmarks and tests (a walking person, a recorded drive, teleports, trail pictures).
"""

from sim.navigation.drive import Drive, WalkingPerson, drive, teleport, trail_image
from sim.navigation.floorplan import (
    REGION_ALIASES,
    doorway,
    footprint_plan,
    forbidden_from_constraints,
    free_pose,
    keepout,
    kitchen_plan,
    places,
    regions,
)
from sim.navigation.mapping import (
    COMMITTED_MAPS,
    MapBuild,
    build_map,
    kitchen_map,
    kitchen_route,
    load_map,
    map_key,
    map_path,
    save_map,
)
from sim.navigation.stack import SimNavigation, mcl_config, nav_config

__all__ = [
    "COMMITTED_MAPS", "REGION_ALIASES", "Drive", "MapBuild", "SimNavigation", "WalkingPerson", "build_map", "doorway", "drive",
    "footprint_plan", "forbidden_from_constraints", "free_pose", "keepout", "kitchen_map", "kitchen_plan",
    "kitchen_route", "load_map", "map_key", "map_path", "mcl_config", "nav_config", "places", "regions", "save_map",
    "teleport", "trail_image",
]
