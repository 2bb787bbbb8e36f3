"""What every trial does: a fresh kitchen for its seed, the robot put somewhere, a skill run to its end."""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
DOMAIN = ROOT / "domains" / "kitchen.lp"
INSTANCE = ROOT / "domains" / "instances" / "popcorn.lp"


@contextlib.contextmanager
def kitchen(seed: int) -> Iterator:
    """The popcorn kitchen of ``seed`` (a fresh environment: one trial's end state, an arm
    left out or a door ajar, is never the next one's start), closed afterwards."""
    import gymnasium as gym

    from sim.env import ENV_ID
    from sim.world import SapienWorld

    env = gym.make(ENV_ID, obs_mode="none")
    world = None
    try:
        world = SapienWorld(str(DOMAIN), str(INSTANCE), seed=seed, env=env.unwrapped)
        yield world
    finally:
        if world is not None:
            world.close()
        env.close()


def run_skill(world, action: str, limit_s: float = 240.0, *, during: Callable[[object], None] | None = None,
              skill=None) -> tuple[str, str, float]:
    """Run ``action`` to its end: ("success" | "failure", reason, world seconds). ``during(skill)``
    is called every control step (a person acting on the robot); ``skill``: one made already
    (its options set), else the world's."""
    from kejia_bt.skills.base import SkillStatus

    skill = skill if skill is not None else world.skill(action)
    t0 = world.time
    skill.start(action)
    status = SkillStatus.RUNNING
    while world.time - t0 < limit_s:
        world.perceive()  # (as the executive does every tick: the belief looks every half second)
        status = skill.step()
        if status is not SkillStatus.RUNNING:
            break
        if during is not None:
            during(skill)
        world.step()
    if status is SkillStatus.RUNNING:
        skill.stop()
        return "failure", f"{action}: still running after {limit_s:.0f} s", world.time - t0
    ok = status is SkillStatus.SUCCESS
    return ("success" if ok else "failure"), ("" if ok else skill.failure), world.time - t0


def at(world, place: str) -> None:
    """The robot put on ``place`` (its localisation told so)."""
    from sim.navigation import teleport

    teleport(world, world.places[place])
    world.navigation.reset(world.places[place])
    for _ in range(5):
        world.step()


def start_near(world, point, within: float, rng: np.random.Generator, *, nearest: float = 0.8) -> tuple[float, float, float]:
    """The robot put at a random free pose between ``nearest`` and ``within`` m of ``point``
    (x, y), facing anywhere, its localisation told so; the pose."""
    from kejia_bt.navigation.geometry import Pose2D
    from sim.navigation import teleport
    from sim.navigation.floorplan import footprint_plan

    plan = footprint_plan(world.env.layout)
    px, py = float(point[0]), float(point[1])
    for _ in range(10_000):
        r, a = rng.uniform(nearest, within), rng.uniform(-math.pi, math.pi)
        x, y = px + r * math.cos(a), py + r * math.sin(a)
        if plan.inside(x, y) and float(plan.clearance(x, y)) >= 0.45:
            pose = Pose2D(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
            teleport(world, pose)
            world.navigation.reset(pose)
            for _ in range(5):
                world.step()
            return pose.x, pose.y, pose.theta
    raise RuntimeError(f"no free pose within {within} m of ({px:.2f}, {py:.2f})")
