"""``KejiaKitchen-v1``: the popcorn kitchen of the KeJia paper as a ManiSkill3 env.

Scene (world frame, z up, metres): a kitchen (``Layout.room_x`` x ``room_y``) walled in, with
a doorway in its +x wall to a second room; a table in front of the robot's start with the cup
of corn, a pen and a box on it; a counter along the -y wall with the microwave oven (see
:mod:`sim.env.oven`) and a bottle on it. The robot is :class:`sim.env.agent.KejiaFetch`.

Randomised per seeded episode (ranges in :class:`sim.env.params.Randomization`): the robot's start
pose, the oven's pose on the counter, the objects' poses, every colour, the lights, the two
robot cameras' mounting poses. The oven logic (heating, popcorn, display) is part of the state:
``get_state_dict()`` carries it under ``"kitchen"``, so saving and restoring a state restores it.

``evaluate()`` reports ground truth (for evaluation and tests only, never for perception):
door angle, whether the door is closed, heating, display (0 idle, 1 heating, 2 done), whether
the cup is in the oven, whether the corn is cooked (``success``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import sapien
import torch
from mani_skill.agents.robots.fetch import FETCH_WHEELS_COLLISION_BIT
from mani_skill.envs.sapien_env import BaseEnv
from mani_skill.sensors.camera import CameraConfig
from mani_skill.utils import sapien_utils
from mani_skill.utils.building.ground import build_ground
from mani_skill.utils.registration import register_env
from mani_skill.utils.structs import Pose
from mani_skill.utils.structs.types import SimConfig

from sim.env.agent import HAND_CAMERA, HEAD_CAMERA, KejiaFetch, qpos_from
from sim.env.contents import KITCHEN
from sim.env.lighting import build_lights, randomize_lights
from sim.env.oven import DISPLAY_COLORS, DISPLAY_EMISSION, OvenGeometry, OvenMechanics, build_oven, material
from sim.env.params import Layout, OvenSpec, Randomization, coerce
from sim.env.props import (
    BOTTLE_HEIGHT,
    BOX_HALF,
    CORN,
    CUP_HEIGHT,
    PEN_RADIUS,
    PERSON_PARK,
    POPCORN,
    build_bottle,
    build_box,
    build_cup,
    build_pen,
    build_person,
    static_boxes,
    yaw_quat,
)

#: what this kitchen has (sim/env/contents.py: readable without the simulator)
CONTENTS = KITCHEN
ENV_ID = CONTENTS.env_id

#: nominal colours (RGB); each episode adds ``Randomization.color_jitter`` per channel
COLORS: dict[str, tuple[float, float, float]] = {
    "wall": (0.86, 0.84, 0.78),
    "wall2": (0.78, 0.84, 0.86),
    "floor": (0.55, 0.52, 0.48),
    "table": (0.62, 0.47, 0.32),
    "table_legs": (0.30, 0.22, 0.15),
    "counter": (0.92, 0.92, 0.90),
    "countertop": (0.28, 0.28, 0.30),
    "cabinet": (0.50, 0.55, 0.60),
    "oven_body": (0.78, 0.78, 0.80),
    "oven_panel": (0.14, 0.14, 0.16),
    "oven_door": (0.22, 0.22, 0.24),
    "oven_handle": (0.85, 0.85, 0.87),
    "oven_button": (0.95, 0.10, 0.10),
    "cup": (0.15, 0.30, 0.90),
    "bottle": (0.15, 0.65, 0.15),
    "bottle_cap": (0.92, 0.92, 0.92),
    "pen": (0.85, 0.10, 0.60),
    "box": (0.10, 0.70, 0.65),
}

@register_env(ENV_ID, max_episode_steps=None)
class KejiaKitchenEnv(BaseEnv):
    """The kitchen with the microwave oven, the cup of corn and distractors, and KejiaFetch.

    Args (besides BaseEnv's): ``layout`` (:class:`Layout`), ``oven_spec`` (:class:`OvenSpec`),
    ``randomization`` (:class:`Randomization` or a dict of overrides); each also accepts None.
    """

    SUPPORTED_ROBOTS = ["kejia_fetch"]
    SUPPORTED_REWARD_MODES = ("sparse", "none")
    agent: KejiaFetch

    def __init__(self, *args, robot_uids="kejia_fetch", layout=None, oven_spec=None, randomization=None, **kwargs):
        self.layout: Layout = coerce(Layout, layout)
        self.oven_spec: OvenSpec = coerce(OvenSpec, oven_spec)
        self.randomization: Randomization = coerce(Randomization, randomization)
        self.oven_geom = OvenGeometry(self.oven_spec)
        kwargs.setdefault("sim_backend", "cpu")
        kwargs.setdefault("render_backend", "cpu")
        self._mats: dict[str, list] = {}
        self._lights: list = []
        #: called after every physics step, by name (the robot's contact sense: sim.robot.contact)
        self.substep_hooks: dict[str, Callable[[], None]] = {}
        super().__init__(*args, robot_uids=robot_uids, **kwargs)

    # ---- configuration --------------------------------------------------------------------
    @property
    def _default_sim_config(self):
        return SimConfig(sim_freq=100, control_freq=20)

    @property
    def _default_sensor_configs(self):
        return []  # the robot's head and hand cameras come with the agent

    @property
    def _default_human_render_camera_configs(self):
        overview = sapien_utils.look_at(eye=[-2.2, 0.9, 2.3], target=[0.25, -0.7, 0.55])
        oven_view = sapien_utils.look_at(eye=[-0.35, -1.15, 1.35], target=[0.35, -2.1, 0.95])
        return [
            CameraConfig("overview", pose=overview, width=640, height=480, fov=1.15, near=0.05, far=30),
            CameraConfig("oven_view", pose=oven_view, width=480, height=360, fov=0.75, near=0.05, far=10),
        ]

    @property
    def _default_viewer_camera_configs(self):
        return CameraConfig("viewer", pose=sapien_utils.look_at([-2.2, 0.9, 2.3], [0.25, -0.7, 0.55]),
                            width=1024, height=768, fov=1.15, near=0.05, far=30)

    # ---- building ---------------------------------------------------------------------------
    def _load_agent(self, options: dict):
        super()._load_agent(options, sapien.Pose())

    def _mat(self, key, rgb=None, **kw):
        m = material(rgb if rgb is not None else COLORS[key], **kw)
        self._mats.setdefault(key, []).append(m)
        return m

    def _load_scene(self, options: dict):
        L = self.layout
        self._mats = {}
        self.ground = build_ground(self.scene, floor_width=20, xy_origin=(1.5, 0.0))
        self.ground.set_collision_group_bit(group=2, bit_idx=FETCH_WHEELS_COLLISION_BIT, bit=1)

        # walls: kitchen and second room, a doorway in the partition at x = room_x[1]
        (x0, x1), (y0, y1), x2 = L.room_x, L.room_y, L.second_room_x
        t, h = L.wall_thickness, L.wall_height
        d0, d1 = L.doorway_y
        walls = [
            ((x0 - t, y0 - t, 0), (x2 + t, y0, h)),  # -y
            ((x0 - t, y1, 0), (x2 + t, y1 + t, h)),  # +y
            ((x0 - t, y0, 0), (x0, y1, h)),  # -x
            ((x2, y0, 0), (x2 + t, y1, h)),  # far wall of the second room
            ((x1, y0, 0), (x1 + t, d0, h)),  # partition, both sides of the doorway
            ((x1, d1, 0), (x1 + t, y1, h)),
            ((x1, d0, L.doorway_height), (x1 + t, d1, h)),  # lintel
        ]
        self.walls = static_boxes(self.scene, "walls", walls, self._mat("wall"))
        self.cabinet = static_boxes(
            self.scene, "cabinet", [((x2 - 0.5, y1 - 1.4, 0), (x2, y1 - 0.4, 0.9))], self._mat("cabinet"))

        # table: top and four legs
        (tx, ty), (sx, sy, th) = L.table_center, L.table_size
        b = self.scene.create_actor_builder()
        top = sapien.Pose(p=[tx, ty, th - 0.02])
        b.add_box_collision(pose=top, half_size=[sx / 2, sy / 2, 0.02])
        b.add_box_visual(pose=top, half_size=[sx / 2, sy / 2, 0.02], material=self._mat("table", roughness=0.7))
        legs = self._mat("table_legs")
        for lx in (tx - sx / 2 + 0.05, tx + sx / 2 - 0.05):
            for ly in (ty - sy / 2 + 0.05, ty + sy / 2 - 0.05):
                pose = sapien.Pose(p=[lx, ly, (th - 0.04) / 2])
                b.add_box_collision(pose=pose, half_size=[0.025, 0.025, (th - 0.04) / 2])
                b.add_box_visual(pose=pose, half_size=[0.025, 0.025, (th - 0.04) / 2], material=legs)
        b.initial_pose = sapien.Pose()
        self.table = b.build_static(name="table")

        # counter: a cabinet block with a stone top
        (cx, cy), (csx, csy, ch) = L.counter_center, L.counter_size
        b = self.scene.create_actor_builder()
        body = sapien.Pose(p=[cx, cy, (ch - 0.03) / 2])
        b.add_box_collision(pose=body, half_size=[csx / 2, csy / 2 - 0.02, (ch - 0.03) / 2])
        b.add_box_visual(pose=body, half_size=[csx / 2, csy / 2 - 0.02, (ch - 0.03) / 2], material=self._mat("counter"))
        slab = sapien.Pose(p=[cx, cy, ch - 0.015])
        b.add_box_collision(pose=slab, half_size=[csx / 2 + 0.01, csy / 2, 0.015])
        b.add_box_visual(pose=slab, half_size=[csx / 2 + 0.01, csy / 2, 0.015],
                         material=self._mat("countertop", roughness=0.3))
        b.initial_pose = sapien.Pose()
        self.counter = b.build_static(name="counter")

        # the oven
        colors = {k: COLORS[k] for k in COLORS if k.startswith("oven_")}
        ox, oy = L.oven_xy
        self.oven, oven_mats = build_oven(self.scene, self.oven_spec, colors, name="oven",
                                          initial_pose=sapien.Pose(p=[ox, oy, ch], q=yaw_quat(L.oven_yaw)))
        for part in ("body", "panel", "door", "handle", "button"):
            self._mats.setdefault(f"oven_{part}", []).append(oven_mats[part])
        self._display_mat = oven_mats["display"]
        self.oven_links = {link.name.split("_")[-1]: link for link in self.oven.get_links()}

        # objects
        self.cup, self._content_mat = build_cup(self.scene, self._mat)
        self.bottle = build_bottle(self.scene, self._mat)
        self.pen = build_pen(self.scene, self._mat)
        self.box = build_box(self.scene, self._mat)
        self.objects = {"cup": self.cup, "bottle": self.bottle, "pen": self.pen, "box": self.box}
        self.person = build_person(self.scene)
        self._person_velocity = (0.0, 0.0)

    def place_person(self, x: float | None = None, y: float | None = None, vx: float = 0.0, vy: float = 0.0) -> None:
        """Put the person (a kinematic 0.4 m x 1.7 m cylinder that the laser and the cameras see,
        and that pushes the robot aside without being pushed) standing at ``(x, y)`` on the
        floor, walking at ``(vx, vy)`` m/s from there (0: standing still). The velocity is
        applied once per control step (the person walks through anything in its way: stop it
        or move it again where it should turn). ``place_person()`` with no position parks it
        out of the flat (where every reset leaves it); the doorway of the default layout is at
        ``(layout.room_x[1] + wall_thickness / 2, 0)``."""
        if x is None or y is None:
            x, y = PERSON_PARK
            vx = vy = 0.0
        self.person.set_pose(Pose.create_from_pq(p=[float(x), float(y), 0.0]))
        self._person_velocity = (float(vx), float(vy))

    def person_xy(self) -> tuple[float, float]:
        """Where the person stands now (the park position when it is out of the flat)."""
        p = self.person.pose.p[0].cpu().numpy()
        return float(p[0]), float(p[1])

    def _load_lighting(self, options: dict):
        """Ambient light, a sun-like directional light and a ceiling lamp in each room, kept as
        handles so every episode can randomise them (:mod:`sim.env.lighting`)."""
        self.scene.set_ambient_light([0.35, 0.35, 0.35])
        self._lights = build_lights(self.scene.sub_scenes[0], self.layout, self.enable_shadow)

    def _after_reconfigure(self, options):
        self.mechanics = OvenMechanics(self.oven_spec, self.oven, self.cup)
        self.mechanics.setup_joints()
        self._camera_base_pose = {}
        for uid in (HEAD_CAMERA, HAND_CAMERA):
            if uid in self._sensors:
                self._camera_base_pose[uid] = self._sensors[uid].config.pose.sp
        self._shown = None  # (display state, cooked) last drawn

    # ---- episodes ---------------------------------------------------------------------------
    def _initialize_episode(self, env_idx: torch.Tensor, options: dict):
        L, R = self.layout, self.randomization
        rng = self._batched_episode_rng[int(env_idx[0])]
        u = lambda r: float(rng.uniform(*r)) if r[0] != r[1] else float(r[0])  # noqa: E731

        # robot at its start place, arm tucked
        bx, by, byaw = L.places[L.start_place]
        qpos = qpos_from(base=(bx + u(R.robot_xy), by + u(R.robot_xy), byaw + u(R.robot_yaw)))
        self.agent.robot.set_pose(sapien.Pose())
        self.agent.robot.set_qpos(torch.tensor(qpos, dtype=torch.float32).repeat(len(env_idx), 1))
        self.agent.robot.set_qvel(torch.zeros(len(env_idx), 15))

        # oven on the counter, door closed, button out
        ox, oy = L.oven_xy
        ch = L.counter_size[2]
        self.oven.set_pose(Pose.create_from_pq(p=[ox + u(R.oven_xy), oy + u(R.oven_xy), ch],
                                               q=yaw_quat(L.oven_yaw + u(R.oven_yaw))))
        self.oven.set_qpos(torch.zeros(len(env_idx), 2))
        self.oven.set_qvel(torch.zeros(len(env_idx), 2))
        self.oven.set_root_linear_velocity(torch.zeros(len(env_idx), 3))
        self.oven.set_root_angular_velocity(torch.zeros(len(env_idx), 3))

        # cup, pen, box on the table, apart from each other; the bottle on the counter
        (tx, ty), (_, _, th) = L.table_center, L.table_size
        spots: list[np.ndarray] = []
        for _ in range(3):
            for _attempt in range(100):
                p = np.array([tx + u(R.table_x), ty + u(R.table_y)])
                if all(np.linalg.norm(p - q) >= R.min_separation for q in spots):
                    break
            spots.append(p)
        heights = {"cup": CUP_HEIGHT / 2, "pen": PEN_RADIUS, "box": BOX_HALF[2]}
        for name, spot in zip(("cup", "pen", "box"), spots, strict=True):
            yaw = u((-np.pi, np.pi)) if name != "cup" else 0.0
            q = yaw_quat(yaw)
            self.objects[name].set_pose(Pose.create_from_pq(p=[spot[0], spot[1], th + heights[name] + 0.002], q=q))
        bx, by = L.bottle_xy
        self.bottle.set_pose(Pose.create_from_pq(p=[bx + u(R.bottle_xy), by + u(R.bottle_xy),
                                                    ch + BOTTLE_HEIGHT / 2 + 0.002]))  # (its bottom 2 mm above the counter)
        for actor in self.objects.values():
            actor.set_linear_velocity(torch.zeros(len(env_idx), 3))
            actor.set_angular_velocity(torch.zeros(len(env_idx), 3))

        self.mechanics.reset(env_idx)
        self.place_person()  # out of the flat
        if self.scene.can_render():
            self._randomize_appearance(rng, u)
        self._shown = None
        self._draw_state()

    def _randomize_appearance(self, rng, u):
        R = self.randomization
        for key, mats in self._mats.items():
            base = np.array(COLORS[key])
            color = np.clip(base + np.array([u(R.color_jitter) for _ in range(3)]), 0.0, 1.0)
            for m in mats:
                m.base_color = [*color, 1.0]
        randomize_lights(self._lights, u, R)
        a = u(R.ambient)
        self.scene.set_ambient_light([a, a, a])
        for uid, (rot, pos) in {HEAD_CAMERA: (R.head_camera_rot, R.head_camera_pos),
                                HAND_CAMERA: (R.hand_camera_rot, R.hand_camera_pos)}.items():
            if uid not in self._camera_base_pose:
                continue
            jitter = sapien.Pose(p=[u(pos) for _ in range(3)])
            jitter.rpy = [u(rot) for _ in range(3)]
            self.set_camera_offset(uid, jitter)

    def set_camera_offset(self, uid: str, offset: sapien.Pose) -> None:
        """Mount camera ``uid`` at its nominal pose composed with ``offset`` (a disturbance or
        randomisation: "rotate a camera by a few degrees")."""
        self._sensors[uid].camera.set_local_pose(self._camera_base_pose[uid] * offset)

    # ---- per-step logic ---------------------------------------------------------------------
    def _after_simulation_step(self):
        self.mechanics.substep()
        for hook in self.substep_hooks.values():
            hook()

    def _after_control_step(self):
        self.mechanics.control_step(self.control_timestep)
        vx, vy = self._person_velocity
        if vx or vy:  # a walking person
            x, y = self.person_xy()
            dt = self.control_timestep
            self.person.set_pose(Pose.create_from_pq(p=[x + vx * dt, y + vy * dt, 0.0]))
        self._draw_state()

    def _draw_state(self):
        """Show the oven's state on its display and the corn's on the cup (render only)."""
        if not self.scene.can_render():
            return
        shown = (int(self.mechanics.display[0]), bool(self.mechanics.cooked[0]))
        if shown == self._shown:
            return
        display, cooked = shown
        self._display_mat.base_color = [*DISPLAY_COLORS[display], 1.0]
        self._display_mat.emission = [*DISPLAY_COLORS[display], DISPLAY_EMISSION[display]]
        self._content_mat.base_color = [*(POPCORN if cooked else CORN), 1.0]
        self._shown = shown

    # ---- state ------------------------------------------------------------------------------
    def get_state_dict(self):
        state = super().get_state_dict()
        state["kitchen"] = {k: torch.tensor(v, dtype=torch.float32, device=self.device).reshape(self.num_envs, 1)
                            for k, v in self.mechanics.state().items()}
        return state

    def set_state_dict(self, state: dict, env_idx: torch.Tensor = None):
        super().set_state_dict(state, env_idx)
        if "kitchen" in state:
            self.mechanics.set_state({k: torch.as_tensor(v).reshape(-1) for k, v in state["kitchen"].items()}, env_idx)
        self._shown = None
        self._draw_state()

    def set_state(self, state, env_idx: torch.Tensor = None):
        """A flat state vector: the sim state (actors, articulations) then the oven logic."""
        state = torch.as_tensor(state, device=self.device)
        if state.ndim == 1:
            state = state[None]
        n = len(OvenMechanics.STATE_KEYS)
        super().set_state(state[:, :-n], env_idx)
        self.mechanics.set_state({k: state[:, -n + i] for i, k in enumerate(OvenMechanics.STATE_KEYS)}, env_idx)
        self._shown = None
        self._draw_state()

    # ---- evaluation -------------------------------------------------------------------------
    def evaluate(self) -> dict[str, Any]:
        m = self.mechanics
        q = m.qpos()
        t = lambda x: torch.as_tensor(np.array(x), device=self.device)  # noqa: E731
        return dict(
            success=t(m.cooked),
            cooked=t(m.cooked),
            door_angle=t(q[:, m.door_idx]).float(),
            door_closed=t(q[:, m.door_idx] < self.oven_spec.closed_angle),
            heating=t(m.heating),
            display=t(m.display),
            cup_in_oven=t(m.cup_inside()),
            button_travel=t(q[:, m.button_idx]).float(),
        )

    def _get_obs_extra(self, info: dict):
        obs = dict(tcp_pose=self.agent.tcp.pose.raw_pose)
        if "state" in self.obs_mode:
            obs.update(
                oven_pose=self.oven.pose.raw_pose,
                door_angle=info["door_angle"][:, None],
                cup_pose=self.cup.pose.raw_pose,
            )
        return obs

    def compute_sparse_reward(self, obs: Any, action: torch.Tensor, info: dict):
        return info["success"].float()

    # ---- helpers for controllers and tests --------------------------------------------------
    def hold_action(self) -> np.ndarray:
        """The ``pd_joint_pos`` action that holds the robot where it is (base still)."""
        q = self.agent.robot.get_qpos()[0].cpu().numpy()
        from sim.env.agent import Q_ARM, Q_FINGERS, Q_HEAD, Q_TORSO

        finger = float(q[Q_FINGERS].mean())
        return np.concatenate([q[Q_ARM], [np.clip((finger + 0.01) / 0.03 - 1.0, -1, 1)],
                               [q[Q_HEAD[0]], q[Q_HEAD[1]], q[Q_TORSO]], [0.0, 0.0]]).astype(np.float32)

    def oven_world_point(self, local) -> np.ndarray:
        """A point given in the oven's local frame (door closed), in world coordinates."""
        pose = self.oven.pose.sp
        return (pose * sapien.Pose(p=list(local))).p
