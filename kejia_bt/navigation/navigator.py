"""The navigation stack's control loop: localise, plan with A*, follow with VFH*, dock, align.

One :meth:`Navigator.step` is one control step: it reads the base's scan and odometry, updates
the localiser, advances whatever the current state needs (a slice of A*, one VFH* decision, the
docking controller) and sends one velocity command. It never blocks and can be cancelled at any
step. Failures are states with a reason ("no path", "blocked", "lost", "timed out"), not
exceptions.
"""

from __future__ import annotations

import enum
import math
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from kejia_bt.navigation.astar import AStar, CostParams, Path, PlanningGrid
from kejia_bt.navigation.follower import FollowConfig, LocalObstacles, PathFollower
from kejia_bt.navigation.geometry import Pose2D, Rect, wrap
from kejia_bt.navigation.interfaces import BaseController
from kejia_bt.navigation.mcl import MonteCarloLocaliser
from kejia_bt.navigation.occupancy import OccupancyMap
from kejia_bt.navigation.vfh import VfhConfig


class NavState(enum.Enum):
    IDLE = "idle"
    PLANNING = "planning"
    FOLLOWING = "following"
    APPROACHING = "approaching"
    ALIGNING = "aligning"
    SETTLING = "settling"
    WAITING = "waiting"
    BACKING_UP = "backing up"
    RELOCALISING = "relocalising"
    SUCCEEDED = "succeeded"
    FAILED = "failed"

    @property
    def active(self) -> bool:
        return self not in (NavState.IDLE, NavState.SUCCEEDED, NavState.FAILED)


@dataclass(frozen=True)
class Approach:
    """How a drive leaves and reaches furniture when something sticks out of the base (an arm
    holding a cup 60 cm ahead): turning in place there would sweep it across the furniture (an
    open oven door swept shut).

    Attributes:
        straight_in: the last this-many metres to the goal are driven straight along its
            heading: the base first lines up that far back, facing the goal's way, turns there.
        back_out: when furniture stands within ``clear_ahead`` in front as the drive starts, the
            base first backs straight away this far (if the way behind is clear) and turns only then.
        clear_ahead: what "in front" means for ``back_out`` (m ahead of the base's centre, and as
            far to either side, half of it).
    """

    straight_in: float = 0.0
    back_out: float = 0.0
    clear_ahead: float = 0.8


@dataclass(frozen=True)
class NavConfig:
    """Parameters of the navigation loop (times are world seconds).

    Attributes:
        planning_resolution: A*'s cells (m).
        expansions_per_step: A* nodes expanded per control step (planning spreads over steps).
        approach_radius: within this distance of the goal the docking controller takes over.
        approach_speed: its top speed (m/s).
        position_tolerance, heading_tolerance: docking aims for these.
        accept_position, accept_heading: after settling, the goal counts as reached within these.
        settle_steps: control steps standing still (the localiser updates) before checking.
        replan_after: without progress for this long, replan around what the laser sees.
        max_deviation: replan so too when VFH* has led the base this far from the path.
        backup_after, backup_distance, backup_speed: wedged in (no opening, facing the path) for
            this long, the base backs off this far, if the sweep behind is clear, and replans.
        retry_every: while no path exists, retry planning this often.
        block_timeout: fail "blocked" after this long without a way through.
        lost_spread, lost_heading: the localiser counts as lost beyond this spread (m, rad) or
            when it injects random particles; the base then turns in place.
        lost_fit: the localiser also counts as lost while its short-term fit (``w_fast``) is
            below this: the scans do not fit the map anywhere the particles are.
        lost_timeout: fail "lost" after this long lost.
        found_after: relocalised once not lost for this long.
        time_limit: fail "timed out" after this long on one goal.
        unexplained: scan points farther than this from the map's obstacles are new obstacles
            (a chair, a person) when replanning.
    """

    planning_resolution: float = 0.1
    cost: CostParams = field(default_factory=CostParams)
    follow: FollowConfig = field(default_factory=FollowConfig)
    vfh: VfhConfig = field(default_factory=VfhConfig)
    expansions_per_step: int = 400
    approach_radius: float = 0.45
    approach_speed: float = 0.2
    position_tolerance: float = 0.005
    heading_tolerance: float = math.radians(0.6)
    accept_position: float = 0.012
    accept_heading: float = math.radians(1.5)
    settle_steps: int = 3
    max_docking_attempts: int = 4
    replan_after: float = 3.0
    max_deviation: float = 0.7
    backup_after: float = 2.0
    backup_distance: float = 0.25
    backup_speed: float = 0.12
    retry_every: float = 2.0
    block_timeout: float = 30.0
    lost_spread: float = 0.25
    lost_heading: float = math.radians(12)
    lost_timeout: float = 30.0
    lost_fit: float = 0.35
    found_after: float = 1.0
    relocalise_turn: float = 0.5
    time_limit: float = 240.0
    unexplained: float = 0.12
    stationary_update_every: float = 0.2


class Navigator:
    """Drives a base to goal poses on a map.

    Args:
        base: what reads the scan and odometry and takes velocity commands.
        map: the occupancy map (from the prior exploration).
        localiser: the MCL on that map; the navigator feeds it every step.
        config: the loop's parameters.
        forbidden: regions the robot may never enter (added to any goal's).
    """

    def __init__(self, base: BaseController, map: OccupancyMap, localiser: MonteCarloLocaliser, config: NavConfig | None = None,
                 forbidden: Sequence[Rect] = ()) -> None:
        self.base = base
        self.map = map
        self.localiser = localiser
        self.config = c = config or NavConfig()
        self.forbidden = tuple(forbidden)
        self.static_grid = PlanningGrid.from_map(map, c.cost, c.planning_resolution, self.forbidden)
        self.follower = PathFollower(c.follow, c.vfh)
        self.obstacles = LocalObstacles()
        self.state = NavState.IDLE
        self.goal: Pose2D | None = None
        self.goal_name = ""
        self.feedback = ""
        self.failure = ""
        self.progress = 0.0
        self.path: Path | None = None
        self.step_times: list[float] = []
        self.step_cpu_times: list[float] = []
        self.sensor_cpu_times: list[float] = []  # the part of each step's CPU time spent reading the scan and odometry
        self.plans = 0
        self._reset_goal_state()
        self._virtual = virtual_walls(self.forbidden)
        self._last_update_time = -math.inf
        self.pose = Pose2D()

    def _reset_goal_state(self) -> None:
        self._search: AStar | None = None
        self._grid: PlanningGrid | None = None
        self._goal_forbidden: tuple[Rect, ...] = ()
        self._started = 0.0
        self._progress_mark = (0.0, math.inf)  # (time, remaining) of the last progress
        self._blocked_since: float | None = None
        self._lost_since: float | None = None
        self._found_since: float | None = None
        self._next_retry = 0.0
        self._with_obstacles = False
        self._settle = 0
        self._docking = 0
        self._stuck_since: float | None = None
        self._backup_from: Pose2D | None = None
        self._backup_until = 0.0
        self._backup_distance = self.config.backup_distance
        self._final: Pose2D | None = None  # the goal, while the base lines up in front of it
        self._final_name = ""
        self._initial_length = 0.0
        self._closest, self._closest_time = math.inf, 0.0  # nearest approach to the goal, and when

    # -- commands ------------------------------------------------------------------------------
    def go_to(self, goal: Pose2D, name: str = "", forbidden: Sequence[Rect] = (), approach: Approach | None = None) -> None:
        """Start driving to ``goal`` (map frame); ``forbidden`` regions are added to the
        navigator's own for this goal; ``approach`` says how to leave and reach furniture
        (default: turn wherever the path turns)."""
        self._reset_goal_state()
        self.goal, self.goal_name = goal, name or str(goal)
        self._goal_forbidden = tuple(forbidden)
        self._virtual = virtual_walls(self.forbidden + self._goal_forbidden)
        self.failure = ""
        self.progress = 0.0
        odom = self.base.odometry()
        self._started = self._closest_time = odom.time
        self.pose = self.localiser.estimate(odom)
        if approach is not None and approach.straight_in > 0 and not self._on_line(goal, approach.straight_in):
            c, s = math.cos(goal.theta), math.sin(goal.theta)
            self._final, self._final_name = goal, self.goal_name
            self.goal = Pose2D(goal.x - approach.straight_in * c, goal.y - approach.straight_in * s, goal.theta)
            self.goal_name = f"the line into {self._final_name}"
            if approach.back_out > 0:
                self.obstacles.add(self.pose, self.base.laser_scan())  # (what stands around now)
                if self._furniture_ahead(approach.clear_ahead) and self._front_clear(approach.back_out, backwards=True):
                    self._backup_distance = approach.back_out
                    self._backup_from = self.pose
                    self._backup_until = odom.time + approach.back_out / self.config.backup_speed + 1.0
                    self.state = NavState.BACKING_UP
                    self.feedback = f"backing away from the furniture on the way to {self._final_name}"
                    return
        self._plan(with_obstacles=False)

    def _on_line(self, goal: Pose2D, length: float) -> bool:
        """Whether the base already stands on the last ``length`` metres in front of ``goal``,
        facing its way (a short move in, or a correction: no need to line up)."""
        local = goal.inverse().transform(np.array([[self.pose.x, self.pose.y]]))[0]
        return -length - 0.05 <= local[0] <= 0.05 and abs(local[1]) < 0.05 and abs(wrap(goal.theta - self.pose.theta)) < math.radians(10)

    def _furniture_ahead(self, ahead: float) -> bool:
        """Whether the laser sees something within ``ahead`` metres in front of the base (and
        half that to either side)."""
        pts = self.obstacles.points()
        if len(pts) == 0:
            return False
        local = self.pose.inverse().transform(pts)
        return bool(((local[:, 0] > 0) & (local[:, 0] < ahead) & (np.abs(local[:, 1]) < ahead / 2)).any())

    def cancel(self) -> None:
        """Stop at once and forget the goal."""
        self.base.stop()
        if self.state.active:
            self.state = NavState.IDLE
            self.feedback = "cancelled"

    # -- one control step ----------------------------------------------------------------------
    def step(self) -> NavState:
        """One control step (see the module's docstring). Its wall and CPU seconds are appended to
        :attr:`step_times` and :attr:`step_cpu_times`, the CPU seconds of reading the sensors (a
        simulated laser's ray casting) to :attr:`sensor_cpu_times` (for benchmarks; the loop
        itself runs on the world's clock only)."""
        t0, c0 = _time.perf_counter(), _time.thread_time()
        try:
            return self._step()
        finally:
            self.step_times.append(_time.perf_counter() - t0)
            self.step_cpu_times.append(_time.thread_time() - c0)

    def _step(self) -> NavState:
        c = self.config
        c0 = _time.thread_time()
        odom, scan = self.base.odometry(), self.base.laser_scan()
        self.sensor_cpu_times.append(_time.thread_time() - c0)
        now = odom.time
        # standing or docking, the base moves too little for the localiser's motion thresholds:
        # update it on a timer instead (docking needs the freshest estimate)
        still = self.state not in (NavState.FOLLOWING, NavState.RELOCALISING)
        force = still and now - self._last_update_time >= c.stationary_update_every
        if self.localiser.update(odom, scan, force=force):
            self._last_update_time = now
        self.pose = pose = self.localiser.estimate(odom)
        self.obstacles.add(pose, scan)
        if not self.state.active:
            self.base.stop()
            return self.state
        if now - self._started > c.time_limit:
            return self._fail(f"timed out after {c.time_limit:.0f} s on the way to {self.goal_name}")
        if self._lost(now):
            return self.state
        d = self._distance_to_goal()
        if d < self._closest - 0.2:
            self._closest, self._closest_time = d, now
        elif now - self._closest_time > c.block_timeout and self.state in (NavState.FOLLOWING, NavState.PLANNING):
            return self._fail(f"blocked: no progress towards {self.goal_name} for {c.block_timeout:.0f} s "
                              f"(still {d:.1f} m away)")
        handler = {
            NavState.PLANNING: self._planning,
            NavState.FOLLOWING: self._following,
            NavState.WAITING: self._waiting,
            NavState.APPROACHING: self._approaching,
            NavState.ALIGNING: self._aligning,
            NavState.SETTLING: self._settling,
            NavState.BACKING_UP: self._backing_up,
        }[self.state]
        handler(now)
        return self.state

    # -- localisation health -------------------------------------------------------------------
    def _lost(self, now: float) -> bool:
        """Whether the localiser is lost; while it is, turn in place (new views for it) and fail
        after ``lost_timeout``. It counts as found again after ``found_after`` seconds in a row."""
        c = self.config
        sxy, sth = self.localiser.spread()
        lost = (sxy > c.lost_spread or sth > c.lost_heading or self.localiser.injection_rate > 0.3
                or self.localiser.w_fast < c.lost_fit)
        if self.state is not NavState.RELOCALISING and not lost:
            return False
        if lost:
            self._found_since = None
            if self._lost_since is None:
                self._lost_since = now
                self.obstacles.clear()
            self.state = NavState.RELOCALISING
        else:
            if self._found_since is None:
                self._found_since = now
            if now - self._found_since >= c.found_after:
                self._lost_since = self._found_since = None
                self.feedback = "localised again: replanning"
                self._plan(with_obstacles=False)
                return False
        assert self._lost_since is not None
        if now - self._lost_since > c.lost_timeout:
            self._fail(f"lost: could not localise for {c.lost_timeout:.0f} s (particle spread {sxy:.2f} m, "
                       f"{math.degrees(sth):.0f} deg, fit {self.localiser.w_fast:.2f})")
            return True
        self.feedback = f"lost: turning in place to relocalise ({now - self._lost_since:.0f} s)"
        self.base.set_velocity(0.0, c.relocalise_turn)
        return True

    # -- planning ------------------------------------------------------------------------------
    def _plan(self, with_obstacles: bool) -> None:
        """Ask for a plan: the next steps build the grid (when it needs the live obstacles or
        the goal's forbidden regions), then run A* a slice at a time."""
        self._with_obstacles = with_obstacles
        self._search = None
        self._grid = None
        self.plans += 1
        self.state = NavState.PLANNING
        self.base.stop()
        self.feedback = f"planning a path to {self.goal_name}"

    def _start_search(self) -> None:
        c = self.config
        assert self.goal is not None
        forbidden = self.forbidden + self._goal_forbidden
        if self._with_obstacles or forbidden != self.forbidden:
            pts = self._unexplained() if self._with_obstacles else None
            self._grid = PlanningGrid.from_map(self.map, c.cost, c.planning_resolution, forbidden, pts)
        else:
            self._grid = self.static_grid
        start = self._grid.cell(self.pose.x, self.pose.y)
        goal = self._grid.cell(self.goal.x, self.goal.y)
        self._search = AStar(self._grid, start, goal)

    def _unexplained(self) -> np.ndarray:
        """Scan points the map does not explain: obstacles that were not there when it was made."""
        pts = self.obstacles.points()
        if len(pts) == 0:
            return pts
        d = self.localiser.field.distance(pts)
        return pts[d > self.config.unexplained]

    def _planning(self, now: float) -> None:
        c = self.config
        self.base.stop()
        assert self.goal is not None
        if self._search is None:
            built = self._with_obstacles or bool(self._goal_forbidden)
            self._start_search()
            if built:
                return  # building the grid was this step's work
        assert self._search is not None
        if not self._search.run(c.expansions_per_step):
            return
        path = self._search.result
        if path is None:
            why = self._search.failure
            if self._with_obstacles and "no path" in why:
                if self._blocked_since is None:
                    self._blocked_since = now
                self.state = NavState.WAITING
                self._next_retry = now + c.retry_every
                self.feedback = f"waiting: the way to {self.goal_name} is blocked"
                return
            self._fail(f"no path to {self.goal_name} {self.goal}: {why}")
            return
        pts = np.vstack((path.waypoints[1:-1], [[self.goal.x, self.goal.y]])) if len(path.waypoints) > 2 else np.array([[self.goal.x, self.goal.y]])
        pts = np.vstack(([[self.pose.x, self.pose.y]], pts))
        self.path = path
        self.follower.set_path(pts)
        self.follower.creep = self._with_obstacles
        length = self.follower.length
        if self._initial_length == 0.0:
            self._initial_length = max(length, 1e-6)
        self._progress_mark = (now, length)
        self.state = NavState.FOLLOWING
        self._blocked_since = None if not self._with_obstacles else self._blocked_since

    def _waiting(self, now: float) -> None:
        c = self.config
        self.base.stop()
        if self._blocked_since is not None and now - self._blocked_since > c.block_timeout:
            self._fail(f"blocked: no way through to {self.goal_name} for {c.block_timeout:.0f} s")
            return
        waited = now - (self._blocked_since or now)
        self.feedback = f"waiting: the way to {self.goal_name} is blocked ({waited:.0f} s)"
        if now >= self._next_retry:
            self._plan(with_obstacles=True)

    # -- following -----------------------------------------------------------------------------
    def _distance_to_goal(self) -> float:
        assert self.goal is not None
        return math.hypot(self.goal.x - self.pose.x, self.goal.y - self.pose.y)

    def _following(self, now: float) -> None:
        c = self.config
        if self._distance_to_goal() < c.approach_radius:
            self.state = NavState.APPROACHING
            self._approaching(now)
            return
        path = self.follower.path
        if path is not None:
            px, py = path.at(self.follower.s)
            if math.hypot(px - self.pose.x, py - self.pose.y) > c.max_deviation:
                # VFH* has led far off the path (round something that blocks it): let the planner
                # decide the detour, or that there is none
                self._plan(with_obstacles=True)
                return
        cmd = self.follower.step(self.pose, self._with_virtual_walls(self.obstacles.points()))
        if cmd.blocked:
            self.base.set_velocity(0.0, cmd.angular)
            self.feedback = f"avoiding an obstacle on the way to {self.goal_name}"
            if self._blocked_since is None:
                self._blocked_since = now
            if self._stuck_since is None:
                self._stuck_since = now
            if now - self._stuck_since > c.backup_after and cmd.angular == 0.0 and self._front_clear(c.backup_distance, backwards=True):
                # wedged in (VFH* sees no opening from here): back off and plan again
                self.state = NavState.BACKING_UP
                self._backup_from = self.pose
                self._backup_until = now + c.backup_distance / c.backup_speed + 1.0
                self._backup_distance = c.backup_distance
                return
        else:
            self._stuck_since = None
            self.base.set_velocity(cmd.linear, cmd.angular)
            self.feedback = f"driving to {self.goal_name}: {cmd.remaining:.1f} m left"
            if cmd.linear > 0.05:
                self._blocked_since = None
        self.progress = 0.9 * float(np.clip(1.0 - cmd.remaining / self._initial_length, 0.0, 1.0))
        mark_time, mark_remaining = self._progress_mark
        if cmd.remaining < mark_remaining - 0.1:
            self._progress_mark = (now, cmd.remaining)
        elif now - mark_time > c.replan_after:
            if self._blocked_since is not None and now - self._blocked_since > c.block_timeout:
                self._fail(f"blocked: no progress towards {self.goal_name} for {c.block_timeout:.0f} s")
                return
            if self._blocked_since is None:
                self._blocked_since = mark_time
            self._plan(with_obstacles=True)

    def _with_virtual_walls(self, pts: np.ndarray) -> np.ndarray:
        """The laser's points and the forbidden regions' edges within 3 m (VFH* must not cut a
        corner through a region A* kept out of)."""
        v = self._virtual
        if len(v) == 0:
            return pts
        near = v[(v[:, 0] - self.pose.x) ** 2 + (v[:, 1] - self.pose.y) ** 2 < 9.0]
        return np.vstack((pts, near)) if len(near) else pts

    def _backing_up(self, now: float) -> None:
        c = self.config
        assert self._backup_from is not None
        done = self._backup_from.distance(self.pose) >= self._backup_distance or now > self._backup_until
        if done or not self._front_clear(0.05, backwards=True):
            self.base.stop()
            self._stuck_since = None
            self._plan(with_obstacles=True)
            return
        self.base.set_velocity(-c.backup_speed, 0.0)
        self.feedback = f"backing away from an obstacle on the way to {self.goal_name}"

    # -- docking -------------------------------------------------------------------------------
    def _front_clear(self, distance: float, backwards: bool = False) -> bool:
        """No scan point within the robot's radius (plus 2 cm) of the disc's sweep over the next
        ``distance`` metres straight ahead (or back), leaving out points it already overlaps."""
        pts = self.obstacles.points()
        if len(pts) == 0:
            return True
        local = self.pose.inverse().transform(pts)
        x = -local[:, 0] if backwards else local[:, 0]
        y = local[:, 1]
        r = self.config.cost.robot_radius + 0.02
        t = np.clip(x, 0.0, distance)
        swept = (x - t) ** 2 + y**2 < r * r
        inside = x * x + y * y < (r - 0.03) ** 2  # seen through the robot itself (noise, a person touching)
        return not bool((swept & ~inside & (x > 0)).any())

    def _approaching(self, now: float) -> None:
        c = self.config
        assert self.goal is not None
        dx, dy = self.goal.x - self.pose.x, self.goal.y - self.pose.y
        d = math.hypot(dx, dy)
        self.progress = max(self.progress, 0.9 + 0.05 * (1 - min(d / c.approach_radius, 1.0)))
        if d < c.position_tolerance:
            self.base.stop()
            self.state = NavState.ALIGNING
            return
        if d > 2 * c.approach_radius:  # pushed off: back to the path
            self._plan(with_obstacles=False)
            return
        bearing = wrap(math.atan2(dy, dx) - self.pose.theta)
        backwards = abs(bearing) > math.pi / 2 and d < 0.15
        if backwards:
            bearing = wrap(bearing - math.pi)
        if abs(bearing) > math.radians(25):
            self.base.set_velocity(0.0, float(np.clip(2.0 * bearing, -0.8, 0.8)))
            self.feedback = f"turning towards {self.goal_name}"
            return
        v = min(c.approach_speed, 0.8 * d + 0.01) * math.cos(bearing)
        w = float(np.clip(2.0 * bearing, -0.6, 0.6)) if d > 0.03 else 0.0
        if not self._front_clear(min(max(v, 0.02) * 1.5 + 0.03, d + 0.02), backwards):  # up to the goal, not beyond
            self.base.stop()
            self.feedback = f"waiting: something stands where {self.goal_name} is"
            if self._blocked_since is None:
                self._blocked_since = now
            if now - self._blocked_since > c.block_timeout:
                self._fail(f"blocked: something stands at {self.goal_name} for {c.block_timeout:.0f} s")
            return
        self._blocked_since = None
        self.base.set_velocity(-v if backwards else v, w)
        self.feedback = f"docking at {self.goal_name}: {100 * d:.0f} cm"

    def _aligning(self, now: float) -> None:
        c = self.config
        assert self.goal is not None
        err = wrap(self.goal.theta - self.pose.theta)
        self.progress = max(self.progress, 0.95 + 0.04 * (1 - min(abs(err) / math.pi, 1.0)))
        if abs(err) < c.heading_tolerance:
            self.base.stop()
            self.state = NavState.SETTLING
            self._settle = 0
            return
        w = float(np.clip(1.5 * err, -0.8, 0.8))
        if abs(w) < 0.06:
            w = math.copysign(0.06, err)
        self.base.set_velocity(0.0, w)
        self.feedback = f"turning to face {self.goal_name}: {math.degrees(abs(err)):.1f} deg"

    def _settling(self, now: float) -> None:
        c = self.config
        assert self.goal is not None
        self.base.stop()
        self._settle += 1
        self.feedback = f"checking the pose at {self.goal_name}"
        if self._settle < c.settle_steps:
            return
        d = self._distance_to_goal()
        err = abs(wrap(self.goal.theta - self.pose.theta))
        if self._final is not None and d <= 3 * c.accept_position and err <= 2 * c.accept_heading:
            # lined up in front of the goal: the last stretch straight in along its heading
            self.goal, self.goal_name, self._final = self._final, self._final_name, None
            self._docking = 0
            self.state = NavState.APPROACHING
            return
        if d <= c.accept_position and err <= c.accept_heading:
            self.state = NavState.SUCCEEDED
            self.progress = 1.0
            self.feedback = f"at {self.goal_name} ({100 * d:.1f} cm, {math.degrees(err):.1f} deg)"
            return
        self._docking += 1
        if self._docking >= c.max_docking_attempts:
            self._fail(f"could not dock at {self.goal_name}: {100 * d:.1f} cm, {math.degrees(err):.1f} deg off after {self._docking} attempts")
            return
        self.state = NavState.APPROACHING

    def _fail(self, why: str) -> NavState:
        self.base.stop()
        self.state = NavState.FAILED
        self.failure = self.feedback = why
        return self.state


def virtual_walls(regions: Sequence[Rect], spacing: float = 0.05) -> np.ndarray:
    """Points every ``spacing`` metres along the edges of the regions, ``(K, 2)``."""
    out = []
    for r in regions:
        nx = max(int(math.ceil((r.x1 - r.x0) / spacing)), 1)
        ny = max(int(math.ceil((r.y1 - r.y0) / spacing)), 1)
        xs, ys = np.linspace(r.x0, r.x1, nx + 1), np.linspace(r.y0, r.y1, ny + 1)
        out += [np.column_stack((xs, np.full_like(xs, r.y0))), np.column_stack((xs, np.full_like(xs, r.y1))),
                np.column_stack((np.full_like(ys, r.x0), ys)), np.column_stack((np.full_like(ys, r.x1), ys))]
    return np.vstack(out) if out else np.zeros((0, 2))
