"""A world for the navigation skill: the 2D flat with a navigation stack, behind the World interface.

It runs ``navigate(P)`` actions of any domain whose places it has poses for; its percept
reports ``robot_at(P)`` for the place the robot stands at (within 10 cm). Tests and the
benchmark use it; the SAPIEN world offers the same attributes over its own base.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from kejia_bt.navigation.floorplan import FloorPlan, two_room_flat
from kejia_bt.navigation.geometry import Pose2D
from kejia_bt.navigation.mcl import MclConfig, MonteCarloLocaliser
from kejia_bt.navigation.navigator import NavConfig, Navigator
from kejia_bt.navigation.occupancy import OccupancyMap
from kejia_bt.navigation.skill import NavigateSkill
from kejia_bt.navigation.world2d import Obstacle, World2D
from kejia_bt.planning.state import WorldState
from kejia_bt.skills.base import Skill, SkillRegistry


class FlatWorld:
    """The 2D flat as a :class:`~kejia_bt.world.World` with one skill, ``navigate``.

    Args:
        plan: the floor plan (default: :func:`two_room_flat`).
        start: the robot's true start pose.
        map: the map the robot navigates by (default: the plan's true map); pass a SLAM map to
            navigate as the robot would after its exploration.
        initial_guess: the localiser's prior: a pose (Gaussian, 10 cm and 6 deg) or None for a
            uniform prior (global localisation).
        obstacles: things the map does not show.
        domains: the domain names it serves.
    """

    def __init__(self, plan: FloorPlan | None = None, start: Pose2D | None = None, *, map: OccupancyMap | None = None,
                 initial_guess: Pose2D | None | str = "start", obstacles: Sequence[Obstacle] = (), dt: float = 0.1,
                 nav: NavConfig | None = None, mcl: MclConfig | None = None, seed: int = 0, domains: tuple[str, ...] = ("kitchen", "household")) -> None:
        self.plan = plan or two_room_flat()
        start = start or self.plan.places.get("kitchen", Pose2D())
        self.sim = World2D(self.plan, start, obstacles=obstacles, dt=dt, seed=seed)
        self.map = map or OccupancyMap.from_floorplan(self.plan)
        self.localiser = MonteCarloLocaliser(self.map, mcl, seed=seed + 1)
        if initial_guess == "start":
            self.localiser.reset(start, 0.1, math.radians(6))
        elif initial_guess is None:
            self.localiser.reset_uniform()
        else:
            assert isinstance(initial_guess, Pose2D)
            self.localiser.reset(initial_guess, 0.1, math.radians(6))
        self.navigator = Navigator(self.sim, self.map, self.localiser, nav)
        self.places = dict(self.plan.places)
        self.regions = dict(self.plan.regions)
        self.forbidden_regions: list[str] = []
        self.domains = domains
        self.skills = SkillRegistry()
        self.skills.register("navigate", NavigateSkill)
        self.dt = dt

    @property
    def tick(self) -> int:
        return self.sim.tick

    @tick.setter
    def tick(self, value: int) -> None:
        self.sim.tick = value

    @property
    def time(self) -> float:
        return self.sim.time

    def perceive(self) -> WorldState:
        p = self.sim.pose
        at = [name for name, q in self.places.items() if math.hypot(q.x - p.x, q.y - p.y) < 0.1]
        return WorldState.of(f"robot_at({name})" for name in at)

    def skill(self, action: str) -> Skill:
        return self.skills.create(action, self)

    def step(self) -> None:
        self.sim.step()

    def prepare_to_drive(self) -> None:
        """Nothing to fold in: a 2D robot is its base (it drives as the path goes)."""
        return None

    def stow_arm(self) -> None:
        """No arm to fold in."""
        return None

    def close(self) -> None:
        self.sim.stop()
