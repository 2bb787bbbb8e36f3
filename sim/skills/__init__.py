"""The simulated kitchen's skills: one class per ASP action name, registered in :data:`SKILLS`.

``navigate`` is :class:`kejia_bt.navigation.skill.NavigateSkill`, the same skill as in the 2D
world; the others are :class:`~sim.skills.base.SimSkill` subclasses that work through the
world's :class:`~sim.skills.base.RobotInterface`. Arm skills are sequences of motion primitives
(:mod:`sim.skills.primitives`, run by :class:`~sim.skills.sequence.ArmSkill`). To add a skill,
see ``sim/README.md`` ("Adding a skill").
"""

from kejia_bt.navigation.skill import NavigateSkill
from sim.skills.door import Close, Open
from sim.skills.grasping import Grasp, Place, PutIn, TakeOut
from sim.skills.press import Press
from sim.skills.wait import Wait

#: ASP action name -> skill class (each takes the world)
SKILLS = {cls.name: cls for cls in (NavigateSkill, Grasp, Place, PutIn, TakeOut, Open, Close, Press, Wait)}

__all__ = ["SKILLS"]
