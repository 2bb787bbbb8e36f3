"""The ManiSkill layer: the kitchen env ``KejiaKitchen-v1``, its oven, the KejiaFetch agent, their parameters.

Importing this package registers the agent (``kejia_fetch``) and the env with ManiSkill.
Everything above it (the robot, perception, skills, ``SapienWorld``) sees the simulator only
through what the env offers; ground truth (``env.evaluate()``, actor poses) is for scoring,
tests and the scripted people.
"""

from sim.env import agent as _agent  # noqa: F401  (registers the agent)
from sim.env.kitchen import ENV_ID, KejiaKitchenEnv
from sim.env.params import Layout, OvenSpec, Randomization

__all__ = ["ENV_ID", "KejiaKitchenEnv", "Layout", "OvenSpec", "Randomization"]
