"""The simulated kitchen: a ManiSkill3 env ("KejiaKitchen-v1") with the Fetch robot.

Importing this package registers the env and the ``kejia_fetch`` agent::

    import gymnasium as gym
    import sim
    env = gym.make("KejiaKitchen-v1")            # CPU physics, CPU rendering
    obs, info = env.reset(seed=0)

This package imports sapien, mani_skill and torch; ``kejia_bt`` never imports it at import time.
"""

from sim.env import ENV_ID, KejiaKitchenEnv, Layout, OvenSpec, Randomization  # (registers the env and the agent)

__all__ = ["ENV_ID", "KejiaKitchenEnv", "Layout", "OvenSpec", "Randomization"]
