"""The simulated kitchen: reset/step, state save/restore, the oven's mechanics, determinism."""

from __future__ import annotations

import numpy as np
import pytest
import torch

pytestmark = [pytest.mark.sim, pytest.mark.filterwarnings("ignore::DeprecationWarning")]


def test_make_reset_step_default_env():
    """``gym.make("KejiaKitchen-v1")`` with its defaults (state obs, CPU), reset and step."""
    import gymnasium as gym

    import sim

    env = gym.make(sim.ENV_ID, render_backend="none")
    obs, info = env.reset(seed=3)
    assert obs.shape[0] == 1 and obs.ndim == 2
    u = env.unwrapped
    assert u.agent.uid == "kejia_fetch" and env.action_space.shape == (13,)
    obs, reward, terminated, truncated, info = env.step(u.hold_action())
    assert not bool(info["success"][0]) and bool(info["door_closed"][0])
    env.close()


def test_robot_holds_its_pose(driver):
    """The absolute, stiff body controller keeps the torso and head where they were told."""
    env = driver.env
    q0 = env.agent.robot.get_qpos()[0].numpy().copy()
    driver.steps(40)
    q = env.agent.robot.get_qpos()[0].numpy()
    assert abs(q[3] - q0[3]) < 1e-3  # torso
    assert np.abs(q[[4, 6]] - q0[[4, 6]]).max() < 1e-2  # head pan, tilt
    assert np.abs(q[:2] - q0[:2]).max() < 5e-3  # the base stays put


def test_scene_layout(driver):
    env = driver.env
    table_top = env.layout.table_size[2]
    for name in ("cup", "pen", "box"):
        z = float(env.objects[name].pose.p[0, 2])
        assert table_top < z < table_top + 0.1, name  # resting on the table
    assert float(env.bottle.pose.p[0, 2]) > env.layout.counter_size[2]
    oven_z = float(env.oven.pose.p[0, 2])
    assert abs(oven_z - env.layout.counter_size[2]) < 0.005  # on its feet on the counter


def test_door_opens_under_torque_and_closes(driver):
    assert driver.info()["door_closed"]
    driver.torque(door=1.0)
    driver.steps(10)
    opened = driver.info()["door_angle"]
    assert opened > 0.3
    driver.torque()
    driver.steps(5)
    assert driver.info()["door_angle"] >= opened - 0.05  # stays open (friction, no spring)
    driver.close_door()
    info = driver.info()
    assert info["door_closed"] and abs(info["door_angle"]) < 0.01
    p = driver.env.oven.pose.p[0].numpy()
    assert abs(p[2] - driver.env.layout.counter_size[2]) < 0.005  # the oven did not tip over


def test_button_spring_returns(driver):
    driver.torque(button=5.0)
    driver.steps(2)
    spec = driver.env.oven_spec
    assert driver.info()["button_travel"] > spec.press_threshold
    driver.torque()
    driver.steps(4)
    assert driver.info()["button_travel"] < 0.0005


def test_heating_needs_closed_door_and_cup_inside(driver):
    driver.press()  # the cup is on the table
    assert not driver.info()["heating"]
    driver.open_door()
    driver.cup_into_oven()
    assert driver.info()["cup_in_oven"]
    driver.press()  # door open
    assert not driver.info()["heating"]
    driver.close_door()
    driver.press()
    info = driver.info()
    assert info["heating"] and info["display"] == 1 and not info["cooked"]


def test_popcorn_after_heat_time_and_display(driver):
    driver.open_door()
    driver.cup_into_oven()
    driver.close_door()
    driver.press()
    steps = int(round(driver.env.oven_spec.heat_time / driver.env.control_timestep))
    driver.steps(steps // 2)
    assert driver.info()["heating"] and not driver.info()["cooked"]
    driver.steps(steps // 2 + 2)
    info = driver.info()
    assert info["cooked"] and info["success"] and not info["heating"] and info["display"] == 2
    driver.open_door()  # opening the door clears "done"
    assert driver.info()["display"] == 0 and driver.info()["cooked"]


def test_opening_the_door_stops_heating(driver):
    driver.open_door()
    driver.cup_into_oven()
    driver.close_door()
    driver.press()
    driver.steps(3)
    driver.open_door()
    info = driver.info()
    assert not info["heating"] and info["display"] == 0 and not info["cooked"]


def _pixel(camera, world_point) -> tuple[int, int]:
    params = camera.get_params()
    ext = params["extrinsic_cv"][0].numpy()
    K = params["intrinsic_cv"][0].numpy()
    p = ext @ np.append(world_point, 1.0)
    uv = K @ p[:3]
    return int(round(uv[0] / uv[2])), int(round(uv[1] / uv[2]))


def _rgb(camera) -> np.ndarray:
    camera.capture()
    return camera.get_obs(rgb=True, depth=False, segmentation=False, position=False)["rgb"][0].numpy()


def test_display_and_corn_colours_render(driver):
    """The display glows amber while heating and green when done; the corn turns white."""
    env = driver.env
    cam = env._human_render_cameras["oven_view"]
    display = env.oven_world_point(env.oven_geom.display_point())

    def display_rgb():
        env.scene.update_render(update_sensors=False, update_human_render_cameras=True)
        x, y = _pixel(cam, display)
        return _rgb(cam)[y - 1 : y + 2, x - 1 : x + 2].reshape(-1, 3).mean(0)

    idle = display_rgb()
    driver.open_door()
    driver.cup_into_oven()
    driver.close_door()
    driver.press()
    heating = display_rgb()
    driver.steps(int(round(env.oven_spec.heat_time / env.control_timestep)) + 2)
    done = display_rgb()
    assert idle.max() < 70  # dark
    assert heating[0] > 180 and heating[0] > heating[2] + 100  # amber
    assert done[1] > 180 and done[1] > done[0] + 80  # green
    assert env._content_mat.base_color[2] > 0.8  # popcorn is white, corn was yellow


def test_state_save_and_restore(driver):
    env = driver.env
    driver.steps(2)
    saved = env.get_state_dict()
    flat = env.get_state()
    cup0 = env.cup.pose.raw_pose.clone()
    driver.open_door()
    driver.cup_into_oven()
    driver.close_door()
    driver.press()
    assert driver.info()["heating"]
    heated = env.get_state_dict()
    env.set_state_dict(saved)
    info = driver.info()
    assert not info["heating"] and info["door_closed"] and not info["cup_in_oven"]
    assert torch.allclose(env.cup.pose.raw_pose, cup0, atol=1e-5)
    env.set_state_dict(heated)
    assert driver.info()["heating"] and driver.info()["cup_in_oven"]
    env.set_state(flat)  # the flat vector carries the oven logic too
    assert not driver.info()["heating"]
    assert torch.allclose(env.get_state(), flat, atol=1e-5)
    # the oven still works after a restore (no stuck articulation)
    driver.open_door()
    assert driver.info()["door_angle"] > 0.5


_RUN = """
import hashlib, sys, gymnasium as gym, sim
env = gym.make(sim.ENV_ID, obs_mode="none", render_backend="none")
u = env.unwrapped
env.reset(seed=int(sys.argv[1]))
a = u.hold_action(); a[-2:] = [0.3, 0.2]
for _ in range(10):
    env.step(a)
print(hashlib.sha256(u.get_state().numpy().tobytes()).hexdigest())
"""


def _state_hash(seed: int) -> str:
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    out = subprocess.run([sys.executable, "-c", _RUN, str(seed)], cwd=root, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout.split()[-1]


def test_determinism_for_a_fixed_seed_across_processes():
    """A fresh env with the same seed and actions gives bit-identical states."""
    assert _state_hash(7) == _state_hash(7)


def test_determinism_for_a_fixed_seed(kitchen, Driver):
    """Within one process a re-seeded reset gives the identical initial state; after stepping,
    states agree to ~1e-4 (PhysX keeps contact caches across resets), not bitwise."""

    def run(seed):
        d = Driver(kitchen, seed=seed)
        start = kitchen.get_state().clone()
        action = d.action.copy()
        action[-2:] = [0.3, 0.2]  # drive the base a little
        for _ in range(10):
            kitchen.step(action)
        return start, kitchen.get_state().clone()

    a0, a1 = run(7)
    b0, b1 = run(7)
    c0, _ = run(8)
    assert torch.equal(a0, b0) and torch.allclose(a1, b1, atol=2e-3)
    assert not torch.allclose(a0, c0)


def test_images_deterministic_for_a_fixed_seed(kitchen, Driver):
    from sim.env.agent import HEAD_CAMERA

    def head(seed):
        Driver(kitchen, seed=seed)
        kitchen.scene.update_render(update_sensors=True, update_human_render_cameras=False)
        return _rgb(kitchen._sensors[HEAD_CAMERA])

    a, b, c = head(5), head(5), head(6)
    assert a.shape == (240, 320, 3)
    assert np.array_equal(a, b)
    assert np.abs(a.astype(int) - c.astype(int)).mean() > 1.0  # colours, light, poses differ


def test_no_randomization_is_nominal(kitchen, Driver):
    import sim

    saved = kitchen.randomization
    try:
        kitchen.randomization = sim.Randomization.none()
        Driver(kitchen, seed=1)
        p1 = kitchen.oven.pose.p.clone()
        Driver(kitchen, seed=2)
        assert torch.allclose(p1, kitchen.oven.pose.p, atol=1e-6)
        assert np.allclose(p1[0, :2].numpy(), kitchen.layout.oven_xy, atol=1e-6)
    finally:
        kitchen.randomization = saved
