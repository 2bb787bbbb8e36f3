"""Fixtures of the simulator tests: one rendering-capable kitchen env shared by the session
(creating one costs ~5 s, mostly shader compilation), reset by each test that uses it."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mani_skill", reason="the sim extra (sapien, mani-skill) is not installed")

HEAT_TIME = 1.0  # seconds of heating that make popcorn in the tests (the default is 8 s)


def _render_ok() -> bool:
    try:
        import sapien

        sapien.Scene()
        return True
    except Exception:  # "failed to find a rendering device"
        return False


@pytest.fixture(scope="session")
def kitchen():
    """The kitchen env (unwrapped), with a short heating time."""
    if not _render_ok():
        pytest.skip("SAPIEN finds no rendering device (run scripts/system.d/10-vulkan.sh)")
    import gymnasium as gym

    import sim  # noqa: F401

    env = gym.make(sim.ENV_ID, obs_mode="none", oven_spec={"heat_time": HEAT_TIME})
    env.reset(seed=0)
    yield env.unwrapped
    env.close()


class _Driver:
    """Small helpers to push the oven around in tests."""

    def __init__(self, env, seed=0):
        self.env = env
        env.reset(seed=seed)
        self.action = env.hold_action()

    def steps(self, n: int) -> None:
        for _ in range(n):
            self.env.step(self.action)

    def torque(self, door: float = 0.0, button: float = 0.0) -> None:
        import torch

        m = self.env.mechanics
        qf = np.zeros(2, dtype=np.float32)
        qf[m.door_idx], qf[m.button_idx] = door, button
        self.env.oven.set_qf(torch.tensor(qf[None]))

    def open_door(self) -> None:
        self.torque(door=2.0)
        self.steps(20)
        self.torque()

    def close_door(self) -> None:
        self.torque(door=-2.0)
        self.steps(25)
        self.torque()
        self.steps(2)

    def press(self) -> None:
        self.torque(button=5.0)
        self.steps(3)
        self.torque()
        self.steps(3)

    def cup_into_oven(self) -> None:
        import sapien

        g = self.env.oven_geom
        c = (g.cavity_lo + g.cavity_hi) / 2
        c[2] = g.cavity_lo[2] + 0.045 + 0.003
        self.env.cup.set_pose(sapien.Pose(p=self.env.oven_world_point(c)))
        self.steps(5)

    def info(self) -> dict:
        return {k: v[0].item() for k, v in self.env.evaluate().items()}


@pytest.fixture(name="Driver")
def driver_class():
    """The helper class itself (``Driver(env, seed)`` resets the env with that seed)."""
    return _Driver


@pytest.fixture
def driver(kitchen):
    """The kitchen reset with seed 0, with helpers to push its oven around."""
    return _Driver(kitchen)
