"""Pictures of the kitchen from every camera, for a person to look at (``kejia sim snapshot``).

Writes, for one seeded episode:

* ``overview.png``: the whole kitchen (robot, table, counter, oven, doorway) from a corner;
* ``oven.png``: a close-up of the oven's front (door and handle, display, button);
* ``head.png`` / ``head_depth.png``: the robot's head RGB-D camera at its start pose (the table);
* ``hand.png``: the gripper camera at the start pose (arm tucked);
* ``hand_cup.png``: the gripper camera with the arm staged in front of the cup (IK, no physics);
* ``hand_button.png``: the robot staged at the counter, the gripper ``--button-distance`` in front
  of the heat button, as at the start of the end-to-end press.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

STAGED_BUTTON_DISTANCE = 0.10  # m between the finger tips' plane and the button


def _rgb(camera) -> np.ndarray:
    camera.capture()
    return camera.get_obs(rgb=True, depth=False, segmentation=False, position=False)["rgb"][0].cpu().numpy()


def _depth_image(camera, far: float = 3.0) -> np.ndarray:
    import cv2

    camera.capture()
    depth = camera.get_obs(rgb=False, depth=True, segmentation=False, position=False)["depth"][0].cpu().numpy()
    depth = depth[..., 0].astype(np.float32) / 1000.0  # mm -> m
    valid = depth > 0
    norm = np.clip(depth / far, 0, 1)
    img = cv2.applyColorMap((255 * (1 - norm)).astype(np.uint8), cv2.COLORMAP_TURBO)
    img[~valid] = 0
    return img[..., ::-1]


def stage_gripper(env, target, base=None, torso: float = 0.3):
    """Teleport the robot (base pose ``base`` = x, y, yaw) and put its gripper at ``target`` by IK.
    Returns the qpos, or None when IK finds none. No physics step is taken."""
    from sim.env.agent import qpos_from
    from sim.robot.kinematics import ArmKinematics

    q = env.agent.robot.get_qpos()[0].cpu().numpy().astype(np.float64)
    if base is not None:
        q = qpos_from(base=base, torso=torso)
    kin = ArmKinematics(env.agent.robot)
    solution = kin.solve(target, q, use_torso=True)
    if solution is not None:
        env.agent.robot.set_qpos(solution[None].astype(np.float32))
    return solution


def snapshot(seed: int = 0, out: str | Path = "snapshots", button_distance: float = STAGED_BUTTON_DISTANCE,
             log=print) -> list[Path]:
    """Render every camera of a seeded episode into PNGs under ``out``; returns their paths."""
    import cv2
    import gymnasium as gym

    from sim.env import ENV_ID
    from sim.env.agent import HAND_CAMERA, HEAD_CAMERA
    from sim.robot.kinematics import look_pose

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    env = gym.make(ENV_ID, obs_mode="none")
    u = env.unwrapped
    env.reset(seed=seed)
    log(f"env ready in {time.perf_counter() - t0:.1f} s (seed {seed})")
    for _ in range(5):  # let everything settle
        env.step(u.hold_action())
    written: list[Path] = []

    def save(name: str, rgb: np.ndarray) -> None:
        path = out / f"{name}.png"
        cv2.imwrite(str(path), np.ascontiguousarray(rgb[..., ::-1]))
        written.append(path)
        log(f"wrote {path} ({rgb.shape[1]}x{rgb.shape[0]})")

    u.scene.update_render(update_sensors=True, update_human_render_cameras=True)
    save("overview", _rgb(u._human_render_cameras["overview"]))
    save("oven", _rgb(u._human_render_cameras["oven_view"]))
    save("head", _rgb(u._sensors[HEAD_CAMERA]))
    save("head_depth", _depth_image(u._sensors[HEAD_CAMERA]))
    save("hand", _rgb(u._sensors[HAND_CAMERA]))

    state = u.get_state_dict()
    # the gripper 12 cm in front of the cup, fingers level, coming from the robot's side
    cup = u.cup.pose.p[0].cpu().numpy()
    base = u.agent.robot.get_qpos()[0].cpu().numpy()[:3]
    approach = cup[:2] - base[:2]
    approach = np.append(approach / np.linalg.norm(approach), 0.0)
    if stage_gripper(u, look_pose(cup - 0.12 * approach, approach)) is not None:
        u.scene.update_render(update_sensors=True, update_human_render_cameras=False)
        save("hand_cup", _rgb(u._sensors[HAND_CAMERA]))
    else:
        log("no IK solution in front of the cup: hand_cup.png skipped")
    u.set_state_dict(state)

    g = u.oven_geom
    button = u.oven_world_point(g.button_point())
    front = u.oven_world_point(g.button_point() + np.array([1.0, 0.0, 0.0])) - button
    if stage_gripper(u, look_pose(button + front * button_distance, -front), base=u.layout.places["counter"]) is not None:
        u.scene.update_render(update_sensors=True, update_human_render_cameras=True)
        save("hand_button", _rgb(u._sensors[HAND_CAMERA]))
        save("oven_reach", _rgb(u._human_render_cameras["oven_view"]))
    else:
        log("no IK solution in front of the button: hand_button.png skipped")
    env.close()
    log(f"{len(written)} pictures in {time.perf_counter() - t0:.1f} s")
    return written
