"""SapienWorld: the simulated kitchen behind :class:`kejia_bt.world.World`, composed of its parts.

One tick is one control step of the env (``dt`` = 0.05 s). The world composes:

* the env (:mod:`sim.env`: the ManiSkill kitchen, oven and agent);
* the robot (:class:`sim.robot.robot.Robot`: controllers, sensors, faults, kinematics);
* what the robot knows of the kitchen (:class:`sim.scene.KitchenModel`) and believes about it
  (:class:`sim.belief.Belief`: percepts merged by the domain's own rules);
* the navigation stack (:class:`sim.navigation.stack.SimNavigation`), made on first use;
* the people and the scenario they act out (:mod:`sim.people`);
* the skills (:data:`sim.skills.SKILLS`), which see the robot only through
  :class:`sim.skills.base.RobotInterface`.

It implements :class:`kejia_bt.world.World` and :class:`kejia_bt.navigation.skill.NavigationWorld`
(so ``navigate`` is the same skill here as in the 2D world).
"""

from __future__ import annotations

import math
from pathlib import Path

from kejia_bt.errors import KejiaError
from kejia_bt.navigation.geometry import Pose2D, Rect
from kejia_bt.navigation.navigator import Approach, Navigator
from kejia_bt.planning.planner import Planner
from kejia_bt.planning.state import WorldState
from kejia_bt.skills.base import Skill, SkillRegistry
from kejia_bt.worlds.scenario import Scenario, load_scenario
from sim.belief import Belief
from sim.env.agent import TUCK_ARM
from sim.navigation.floorplan import forbidden_from_constraints, regions
from sim.navigation.stack import SimNavigation
from sim.people.acts import People
from sim.people.driver import ScenarioDriver
from sim.people.scenario import check_scenario
from sim.robot.robot import Robot
from sim.scene import KitchenModel
from sim.skills import SKILLS
from sim.skills.base import RobotInterface
from sim.skills.stow import StowArm, arm_out

#: how drives leave and reach furniture with a held object out in front (the cup 65 cm from the
#: base's centre): 35 cm straight out and in, the turns there clear of the counter and an open door
CARRYING = Approach(straight_in=0.35, back_out=0.35)

DOMAINS = Path(__file__).resolve().parent.parent / "domains"
#: the domain and instance whose objects, ovens and rules the belief uses when none is given
DEFAULT_DOMAIN, DEFAULT_INSTANCE = DOMAINS / "kitchen.lp", DOMAINS / "instances" / "popcorn.lp"


def kitchen_for(objects, where: str = "the instance") -> tuple[str, dict | None]:
    """The env of the kitchen whose objects cover an instance's (:func:`sim.env.contents.kitchen_for`:
    of those, the one with the fewest others; the popcorn instance's is ``KejiaKitchen-v1``, one
    with ``spare_cup`` ``KejiaKitchenTwoCups-v1``), and the object models perception matches there
    (None: :data:`sim.perception.TEMPLATES`): an object the kitchen declares like another (the
    spare cup: the cup's shape, in red) is known by that one's model in its colour.

    Raises:
        KejiaError: no kitchen has all of the objects (``where``: the instance, for the message).
    """
    import importlib

    from sim.env.contents import kitchen_for as covering

    kitchen = covering(objects, where)
    importlib.import_module(kitchen.module)  # registers its env
    if not kitchen.models:
        return kitchen.env_id, None
    from sim.perception import TEMPLATES
    from sim.perception.colour import in_colour

    models = {o: in_colour(TEMPLATES[like], rgb) for o, (like, rgb) in kitchen.models.items()}
    return kitchen.env_id, {**TEMPLATES, **models}


class SapienWorld:
    """The simulated kitchen as a :class:`kejia_bt.world.World` for the ``kitchen`` domain.

    Args:
        domain, instance: the ASP files (as ``kejia run`` passes them); the instance's
            ``h(F,0)`` facts become the prior unless ``prior`` is given. The domain's objects,
            ovens, state constraints and effects are what the belief reasons with.
        scenario: a scenario file (path or :class:`~kejia_bt.worlds.scenario.Scenario`), acted
            out by people (checked when the world is made: a located ScenarioError for anything
            the simulator cannot act out).
        seed: the episode's seed (layout, colours, lights, camera mounts, sensor drift).
        prior: what the robot believes before it looks (observable fluents).
        env: an existing env to use (see :meth:`around`); else one is made with ``env_kwargs``
            passed to ``gym.make`` (``randomization``, ``oven_spec``, ...), of the kitchen
            whose objects cover the instance's (:func:`kitchen_for`: with ``spare_cup``, the
            kitchen with two cups; none: a KejiaError naming the objects no kitchen has).
    """

    domains = ("kitchen",)

    def __init__(self, domain=None, instance=None, *, scenario=None, seed: int = 0, prior: WorldState | None = None,
                 env=None, **env_kwargs) -> None:
        if domain is not None and Path(domain).stem not in self.domains:
            raise KejiaError(f"the simulated kitchen runs the kitchen domain, not {Path(domain).stem}")
        self.planner = Planner(domain or DEFAULT_DOMAIN, instance if domain is not None else DEFAULT_INSTANCE)
        if prior is None and domain is not None and instance is not None:
            prior = self.planner.initial
        self.scenario = scenario if isinstance(scenario, Scenario) else load_scenario(scenario) if scenario else Scenario()
        self._owns_env = env is None
        env_id, templates = kitchen_for((o for (o,) in self.planner.static("object", 1)),
                                        str((instance or domain) if domain is not None else DEFAULT_INSTANCE))
        if env is None:
            import gymnasium as gym

            env_kwargs.setdefault("obs_mode", "none")
            env = gym.make(env_id, **env_kwargs)
        self.gym_env, self.env = env, env.unwrapped
        self.gym_env.reset(seed=seed)
        self.seed = seed
        from sim.robot.motion import set_planning_seed

        set_planning_seed(seed)  # (the arm's RRT paths: the same kitchen seed, the same paths, alone or in a worker)
        self.robot = Robot(self.gym_env, seed=seed)
        self.dt = self.robot.dt
        known = {f[len("robot_at("):-1] for f in self.planner.fluents if f.startswith("robot_at(")}
        self.kitchen = KitchenModel.of(self.env.layout, self.env.oven_geom, known if domain is not None else None)
        self.places: dict[str, Pose2D] = self.kitchen.places
        self.regions: dict[str, Rect] = regions(self.env.layout)
        self.forbidden_regions: list[str] = []  # regions navigate keeps out of (see constrain)
        self._navigation: SimNavigation | None = None
        self.belief = Belief(self.robot, self.planner, self.kitchen.surfaces, self.places, self.nearest_place,
                             self.env.oven_geom, prior)
        if templates is not None:
            self.belief.templates = templates
        self.robot_interface = RobotInterface(self.robot, self.belief, self.kitchen, self)
        self.skills = SkillRegistry()
        for name, cls in SKILLS.items():
            self.skills.register(name, cls)
        self._skills: list[Skill] = []  # skills made by skill(): the running one is watched
        self.listeners: list = []  # called with each kejia_bt.events.Disturbance
        objects = self.belief.objects or list(self.env.objects)
        check_scenario(self.scenario, self.places, objects, has_person=hasattr(self.env, "place_person"))
        self.people = People(self.env, self.robot, self.kitchen)
        self.driver = ScenarioDriver(self.scenario, self.people, self.places, self.listeners)
        self.driver.set_up()

    @classmethod
    def around(cls, env, seed: int = 0, prior: WorldState | None = None) -> SapienWorld:
        """A world on an env that already exists (reset with ``seed``); :meth:`close` leaves it open."""
        return cls(seed=seed, prior=prior, env=env)

    # ---- the World protocol -------------------------------------------------------------------
    @property
    def tick(self) -> int:
        return self.robot.tick

    @property
    def time(self) -> float:
        return self.robot.time

    def perceive(self) -> WorldState:
        """The percept: the belief, refreshed by a look at most every half second of world time."""
        return self.belief.perceive()

    def look(self) -> WorldState:
        """Look now (render the head camera) and return the updated belief."""
        return self.belief.look()

    def skill(self, action: str) -> Skill:
        skill = self.skills.create(action, self)
        self._skills = [s for s in self._skills if s.running] + [skill]
        return skill

    def running_skill(self) -> Skill | None:
        """The skill running now (the executive runs one at a time), if any."""
        return next((s for s in reversed(self._skills) if s.running), None)

    def step(self) -> None:
        self.robot.tick += 1
        self.driver.step(self.running_skill())
        self.people.step()
        self.robot.actuate()

    def constrain(self, constraints) -> None:
        """The user's constraints in force (the executive calls this before the first tick):
        a room the robot must not be in or go to becomes a forbidden region of the path planner."""
        self.forbidden_regions = forbidden_from_constraints(constraints, self.regions)

    def disturb(self, say: str, acts=(), add=(), remove=()) -> None:
        """A person acts now (see :meth:`sim.people.driver.ScenarioDriver.disturb`)."""
        self.driver.disturb(say, acts, add, remove)

    def close(self) -> None:
        if self._owns_env:
            self.gym_env.close()

    # ---- the NavigationWorld protocol ---------------------------------------------------------
    @property
    def navigation(self) -> SimNavigation:
        """The navigation stack (map, localiser, navigator), made on first use."""
        if self._navigation is None:
            self._navigation = SimNavigation(self.robot, self.env.layout, seed=self.seed)
        return self._navigation

    def renavigate(self, **kwargs) -> SimNavigation:
        """A new navigation stack (another prior, map or configuration: :class:`SimNavigation`'s arguments)."""
        self._navigation = SimNavigation(self.robot, self.env.layout, seed=kwargs.pop("seed", self.seed), **kwargs)
        return self._navigation

    @property
    def navigator(self) -> Navigator:
        return self.navigation.navigator

    def prepare_to_drive(self) -> Approach | None:
        """Fold the arm in to drive. A held object stays in the carry pose, 60 cm ahead of the
        base: then the drive leaves furniture backing straight out and reaches it driving
        straight in (turning in place in front of the oven swept its open door shut)."""
        if self.robot.held is None:
            self.robot.ctl.arm_to(TUCK_ARM)
            return None
        return CARRYING

    def stow_arm(self):
        """An arm left out (a failed skill stops it where it was: behind the oven's open door,
        in the cavity) is folded in along a path round the scene model before a drive
        (:class:`~sim.skills.stow.StowArm`, started); None when it is where it drives."""
        if not arm_out(self.robot):
            return None
        stow = StowArm(self)
        stow.start("stow_arm")
        return stow

    def nearest_place(self) -> str:
        """The place nearest to where the robot believes it is: the localised pose of the
        navigation stack, not the true joints."""
        p = self.navigation.pose()
        return min(self.places, key=lambda n: math.hypot(self.places[n].x - p.x, self.places[n].y - p.y))
