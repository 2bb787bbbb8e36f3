"""The skills' side of the robot: one typed interface to what a skill may command and sense.

A skill of the simulated kitchen (:class:`SimSkill`) is handed a :class:`RobotInterface` by the
world and works only through it:

* ``robot`` (:class:`sim.robot.robot.Robot`): the controllers it commands (arm, gripper, head,
  torso, base), the joint readings, the cameras, kinematics and the collision checker, the hand;
* ``belief`` (:class:`sim.belief.Belief`): a fresh look (``look()``), where things were last
  seen, the oven's percept, and ``put(...)`` to say where the hand set something down;
* ``kitchen`` (:class:`sim.scene.KitchenModel`): places, surfaces, the oven's model, free spots;
* ``navigation``: the world as a :class:`~kejia_bt.navigation.skill.NavigationWorld`, for the
  one ``navigate`` skill (an arm skill that failed half-way re-docks onto its place with it, or
  drives to a better stance: :mod:`sim.skills.stance`);
* ``attempts``: where each action failed from before in this episode (the next attempt differs).

No skill reaches into the world, the env or the simulator's ground truth.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from kejia_bt.navigation.skill import NavigationWorld
from kejia_bt.skills.base import Skill
from sim.skills.stance import Attempts

if TYPE_CHECKING:
    from sim.belief import Belief
    from sim.robot.robot import Robot
    from sim.scene import KitchenModel


@dataclass
class RobotInterface:
    """What a skill may command and sense (see the module's docstring)."""

    robot: Robot
    belief: Belief
    kitchen: KitchenModel
    navigation: NavigationWorld
    attempts: Attempts = field(default_factory=Attempts)


class SimSkill(Skill):
    """Base of the simulated kitchen's skills: ``self.robot``, ``self.belief``, ``self.kitchen``,
    ``self.navigation`` from the world's :class:`RobotInterface`; ``phase`` names the stage the
    skill is in (scenario files can time a disturbance by it)."""

    timeout = 60.0  # world seconds

    def __init__(self, world) -> None:
        super().__init__(world)
        interface: RobotInterface = world.robot_interface
        self.robot = interface.robot
        self.belief = interface.belief
        self.kitchen = interface.kitchen
        self.navigation = interface.navigation
        self.attempts = interface.attempts
        self.phase = ""
        self.started = 0.0

    def start(self, action: str) -> None:
        self.started = self.robot.time
        super().start(action)

    def overdue(self) -> bool:
        return self.robot.time - self.started > self.timeout
