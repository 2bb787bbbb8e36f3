"""The navigation stack bound to the simulated robot: map, Monte Carlo localisation, navigator.

Localisation runs on the prior exploration's map from a Gaussian around the nominal start place
(what the instance says: the robot starts at the table) or from a uniform prior
(``initial_guess=None``: global localisation). It runs whenever the world reads the robot's
place (:meth:`SimNavigation.pose`), not only while navigating, so ``robot_at(P)`` in the percept
comes from the localised pose.
"""

from __future__ import annotations

import math

from kejia_bt.navigation.follower import LocalObstacles
from kejia_bt.navigation.geometry import Pose2D
from kejia_bt.navigation.mcl import MclConfig, MonteCarloLocaliser
from kejia_bt.navigation.navigator import NavConfig, Navigator
from kejia_bt.navigation.occupancy import OccupancyMap
from sim.navigation.floorplan import keepout, places
from sim.navigation.mapping import kitchen_map


def nav_config() -> NavConfig:
    """The navigator's parameters for Fetch at 20 Hz (the 2D world's, which were tuned at 10 Hz)."""
    return NavConfig()


def mcl_config() -> MclConfig:
    """The localiser's parameters here: the 2D world's, with a temperature that grows with the
    particles' spread (measured: with it 16/16 uniform priors converged turning in place, within
    1.0 s; without it 2 of 16 in the second room locked onto its 180-degree look-alike)."""
    return MclConfig(spread_temperature=3.0)


class SimNavigation:
    """The navigation stack bound to the simulated robot: map, localiser, navigator.

    Args:
        robot: what the stack reads and drives (:class:`sim.robot.robot.Robot`: a
            :class:`~kejia_bt.navigation.interfaces.BaseController` with a ``tick``).
        layout: the kitchen's layout (its start place, the table's keep-out zone, its map).
        map: the map (default: :func:`~sim.navigation.mapping.kitchen_map` of the layout).
        initial_guess: ``"start"`` (a Gaussian, 10 cm and 6 deg, around the layout's start
            place), a :class:`Pose2D`, or None (a uniform prior: global localisation).
        seed: the localiser's seed (the episode's).
    """

    def __init__(self, robot, layout, map: OccupancyMap | None = None, *, initial_guess: Pose2D | str | None = "start",
                 config: NavConfig | None = None, mcl: MclConfig | None = None, seed: int = 0) -> None:
        self.robot = robot
        self.layout = layout
        self.map_info: dict = {}
        if map is None:
            map, self.map_info = kitchen_map(layout)
        self.map = map
        self.keepout = keepout(layout)
        self.localiser = MonteCarloLocaliser(map, mcl or mcl_config(), seed=2000 + seed, keepout=self.keepout)
        self.navigator = Navigator(robot, map, self.localiser, config or nav_config(), forbidden=self.keepout)
        self.navigator.obstacles = LocalObstacles(keep=12, every=2)  # 0.6 s of scans at 20 Hz
        self.start = places(layout)[layout.start_place]
        self.reset(initial_guess)

    def reset(self, initial_guess: Pose2D | str | None = "start") -> None:
        """Restart the localiser from a prior (see the class's arguments)."""
        if initial_guess == "start":
            self.localiser.reset(self.start, 0.1, math.radians(6))
        elif initial_guess is None:
            self.localiser.reset_uniform()
        else:
            assert isinstance(initial_guess, Pose2D)
            self.localiser.reset(initial_guess, 0.1, math.radians(6))
        self.localiser.last_odom = None
        if initial_guess is not None:  # a few looks standing still pull a Gaussian prior in
            for _ in range(3):
                self.localiser.update(self.robot.odometry(), self.robot.laser_scan(), force=True)
        self._tracked_tick = self.robot.tick

    def track(self) -> None:
        """Feed the localiser when the base has moved since its last update (skills other than
        navigate move it too); the navigator does it itself while it steps."""
        r, loc = self.robot, self.localiser
        if self._tracked_tick == r.tick:
            return
        self._tracked_tick = r.tick
        odom = r.odometry()
        last = loc.last_odom
        if last is not None:
            d = last.pose.between(odom.pose)
            if math.hypot(d.x, d.y) < loc.config.update_min_d and abs(d.theta) < loc.config.update_min_a:
                return  # (the scan costs ~3 ms: skip it when the localiser would not use it)
        loc.update(odom, r.laser_scan())

    def pose(self) -> Pose2D:
        """The localised pose now (map frame = world frame)."""
        if not self.navigator.state.active:
            self.track()
        return self.localiser.estimate(self.robot.odometry())

    def localised(self, xy: float = 0.1, theta: float = math.radians(5)) -> bool:
        return self.localiser.converged(xy, theta) and self.localiser.w_fast > self.navigator.config.lost_fit
