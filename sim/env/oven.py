"""The microwave oven: a procedurally built articulation and the mechanics of heating.

Links: ``body`` (the root, free: it stands on the counter on four 1 cm feet and can be pushed),
``door`` (revolute, hinged on the left front edge, qpos 0 closed .. ``door_limit`` open, with a
vertical handle on its free edge), ``button`` (a 1 cm cylinder on a prismatic joint that moves
into the control panel, held out by a spring: a stiff PD drive towards 0).

:class:`OvenMechanics` runs the oven's logic every physics step: a press (the button pushed past
``press_threshold``, rising edge) starts heating only when the door is closed and the cup is
inside the cavity; opening the door stops it; after ``heat_time`` seconds of heating the corn in
the cup becomes popcorn and the display shows "done" until the door is next opened.
The display panel's colour shows the state: idle (dark), heating (amber), done (green).
"""

from __future__ import annotations

import numpy as np
import sapien
import torch

from sim.env.params import OvenSpec

IDLE, HEATING, DONE = 0, 1, 2
DISPLAY_NAMES = ("idle", "heating", "done")
#: display colours (RGB) and their emission strength: the panel glows, so lighting hardly matters
DISPLAY_COLORS = {IDLE: (0.01, 0.012, 0.015), HEATING: (1.0, 0.55, 0.05), DONE: (0.10, 0.90, 0.25)}
DISPLAY_EMISSION = {IDLE: 0.0, HEATING: 2.0, DONE: 2.0}

_Q_X_TO_NEG_Z = [np.sqrt(0.5), 0.0, np.sqrt(0.5), 0.0]  # rotation about y by +90 deg: x -> -z
_Q_X_TO_NEG_X = [0.0, 0.0, 0.0, 1.0]  # rotation about z by 180 deg: x -> -x


def material(rgb, roughness=0.6, metallic=0.0, emission=0.0, specular=0.5) -> sapien.render.RenderMaterial:
    m = sapien.render.RenderMaterial(base_color=[*rgb[:3], 1.0], roughness=roughness, metallic=metallic,
                                     specular=specular)
    if emission:
        m.emission = [*rgb[:3], emission]
    return m


def _box(builder, lo, hi, mat, density, collision=True, name="", phys_material=None):
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    pose = sapien.Pose(p=((lo + hi) / 2).tolist())
    half = ((hi - lo) / 2).tolist()
    if collision:
        builder.add_box_collision(pose=pose, half_size=half, density=density, material=phys_material)
    builder.add_box_visual(pose=pose, half_size=half, material=mat, name=name)


class OvenGeometry:
    """Derived coordinates of the oven in its local frame."""

    def __init__(self, s: OvenSpec):
        self.s = s
        self.z0, self.z1 = s.feet, s.feet + s.height
        self.x0, self.x1 = -s.depth / 2, s.depth / 2
        self.y0, self.y1 = -s.width / 2, s.width / 2
        self.face_x = self.x1 + s.door_thickness  # front face of the panel and the closed door
        self.panel_y = self.y1 - s.panel / 2  # centre line of the panel
        self.door_len = s.width - s.panel - 0.002
        # the cavity (what "inside" means for the cup's centre)
        self.cavity_lo = np.array([self.x0 + s.wall, self.y0 + s.wall, self.z0 + s.wall])
        self.cavity_hi = np.array([self.x1, self.y1 - s.panel, self.z1 - s.wall])

    def button_point(self) -> np.ndarray:
        """The centre of the button's face (local frame, button out)."""
        return np.array([self.face_x + self.s.button_protrusion, self.panel_y, self.s.button_height])

    def display_point(self) -> np.ndarray:
        return np.array([self.face_x + 0.001, self.panel_y, self.s.display_height])

    def handle_point(self) -> np.ndarray:
        """The middle of the handle bar with the door closed (local frame)."""
        return np.array([self.face_x + 0.035, self.y0 + self.door_len - 0.03, self.z0 + self.s.height / 2])


def build_oven(scene, spec: OvenSpec, colors: dict, name: str = "oven", initial_pose: sapien.Pose | None = None):
    """Build the oven articulation in ``scene``; returns (articulation, materials by part)."""
    g = OvenGeometry(spec)
    s = spec
    mats = {
        "body": material(colors["oven_body"], roughness=0.5),
        "panel": material(colors["oven_panel"], roughness=0.5),
        "door": material(colors["oven_door"], roughness=0.5),
        "glass": material((0.05, 0.06, 0.07), roughness=0.1),
        "handle": material(colors["oven_handle"], roughness=0.3, metallic=0.6),
        "button": material(colors["oven_button"], roughness=0.4),
        "bezel": material((0.02, 0.02, 0.02), roughness=0.8),
        "display": material(DISPLAY_COLORS[IDLE], roughness=1.0, specular=0.0),  # a matte screen
        "feet": material((0.05, 0.05, 0.05), roughness=0.9),
        "cavity": material((0.85, 0.85, 0.80), roughness=0.7),
    }
    feet_phys = sapien.physx.PhysxMaterial(static_friction=0.9, dynamic_friction=0.8, restitution=0.0)
    builder = scene.create_articulation_builder()
    builder.initial_pose = initial_pose if initial_pose is not None else sapien.Pose()

    body = builder.create_link_builder()
    body.set_name("body")
    d, t = s.body_density, s.wall
    x0, x1, y0, y1, z0, z1 = g.x0, g.x1, g.y0, g.y1, g.z0, g.z1
    yp = y1 - s.panel  # where the control panel block begins
    _box(body, (x0, y0, z0), (x1, yp, z0 + t), mats["body"], d)  # bottom
    _box(body, (x0, y0, z1 - t), (x1, yp, z1), mats["body"], d)  # top
    _box(body, (x0, y0 + t, z0 + t), (x0 + t, yp, z1 - t), mats["body"], d)  # back
    _box(body, (x0, y0, z0 + t), (x1, y0 + t, z1 - t), mats["body"], d)  # left side
    _box(body, (x0, y1 - s.panel, z0), (g.face_x, y1, z1), mats["panel"], d)  # control panel block
    # light interior surfaces (visual only) so the cup stands out inside
    _box(body, (x0 + t, y0 + t, z0 + t), (x1 - 0.002, yp, z0 + t + 0.001), mats["cavity"], d, collision=False)
    _box(body, (x0 + t, y0 + t, z0 + t), (x0 + t + 0.001, yp, z1 - t), mats["cavity"], d, collision=False)
    for fx in (x0 + 0.03, x1 - 0.03):
        for fy in (y0 + 0.03, y1 - 0.03):
            _box(body, (fx - 0.015, fy - 0.015, 0.0), (fx + 0.015, fy + 0.015, s.feet), mats["feet"], d,
                 phys_material=feet_phys)
    # display panel and the button's bezel (visual only, on the panel's face)
    dw, dh = s.display_size
    dp = g.display_point()
    body.add_box_visual(pose=sapien.Pose(p=dp.tolist()), half_size=[0.001, dw / 2, dh / 2], material=mats["display"],
                        name="display")
    body.add_box_visual(pose=sapien.Pose(p=[dp[0] - 0.0005, dp[1], dp[2]]), half_size=[0.001, dw / 2 + 0.006, dh / 2 + 0.006],
                        material=mats["bezel"], name="display_frame")
    body.add_cylinder_visual(pose=sapien.Pose(p=[g.face_x + 0.0005, g.panel_y, s.button_height]),
                             radius=s.button_radius * 2.2, half_length=0.0005, material=mats["bezel"], name="bezel")

    door = builder.create_link_builder(body)
    door.set_name("door")
    door.set_joint_name("door_hinge")
    hinge = sapien.Pose(p=[x1, y0, (z0 + z1) / 2], q=_Q_X_TO_NEG_Z)
    door.set_joint_properties("revolute", limits=[[0.0, s.door_limit]], pose_in_parent=hinge,
                              pose_in_child=sapien.Pose(q=_Q_X_TO_NEG_Z), friction=s.door_friction,
                              damping=s.door_damping)
    dt, L, H = s.door_thickness, g.door_len, s.height
    _box(door, (0.0, 0.0, -H / 2), (dt, L, H / 2), mats["door"], s.door_density)
    _box(door, (dt, 0.03, -H / 2 + 0.05), (dt + 0.001, L - 0.07, H / 2 - 0.05), mats["glass"], 1.0, collision=False)
    hy = L - 0.03
    _box(door, (dt + 0.027, hy - 0.01, -0.09), (dt + 0.043, hy + 0.01, 0.09), mats["handle"], s.door_density)  # bar
    for hz in (-0.075, 0.075):
        _box(door, (dt, hy - 0.006, hz - 0.006), (dt + 0.027, hy + 0.006, hz + 0.006), mats["handle"], s.door_density)

    button = builder.create_link_builder(body)
    button.set_name("button")
    button.set_joint_name("button_slide")
    mount = sapien.Pose(p=[g.face_x, g.panel_y, s.button_height], q=_Q_X_TO_NEG_X)
    button.set_joint_properties("prismatic", limits=[[0.0, s.button_travel]], pose_in_parent=mount,
                                pose_in_child=sapien.Pose(q=_Q_X_TO_NEG_X), damping=0.0)
    # the button link keeps the body's orientation (x out of the front); its joint axis is -x
    cap = sapien.Pose(p=[s.button_protrusion / 2, 0.0, 0.0])
    button.add_cylinder_collision(pose=cap, radius=s.button_radius, half_length=s.button_protrusion / 2, density=40000.0)
    button.add_cylinder_visual(pose=cap, radius=s.button_radius, half_length=s.button_protrusion / 2, material=mats["button"],
                               name="button")

    oven = builder.build(name=name, fix_root_link=False)
    return oven, mats


class OvenMechanics:
    """The oven's state beyond physics (heating, timer, done, the corn) and its update rule.

    Kept in numpy, one entry per parallel scene (the CPU backend has one), and read straight from
    the PhysX objects: the ManiSkill tensor views cost about 1 ms per physics step here, which
    would make the oven the most expensive part of the simulation. :meth:`substep` runs every
    physics step and only watches the button (a press is a rising edge); :meth:`control_step`
    runs the timers once per control step.
    """

    STATE_KEYS = ("heating", "heat_elapsed", "cook_progress", "cooked", "done", "pressed")

    def __init__(self, spec: OvenSpec, oven, cup):
        self.spec = spec
        self.geom = OvenGeometry(spec)
        self.oven = oven
        self.arts = list(oven._objs)  # PhysxArticulation per scene
        self.cups = list(cup._objs)  # sapien.Entity per scene
        self.b = len(self.arts)
        names = [j.name for j in oven.get_active_joints()]
        self.door_idx = next(i for i, n in enumerate(names) if n.endswith("door_hinge"))
        self.button_idx = next(i for i, n in enumerate(names) if n.endswith("button_slide"))
        self.door_joint = oven.active_joints[self.door_idx]
        self.button_joint = oven.active_joints[self.button_idx]
        self.heating = np.zeros(self.b, bool)
        self.cooked = np.zeros(self.b, bool)
        self.done = np.zeros(self.b, bool)
        self.pressed = np.zeros(self.b, bool)
        self.heat_elapsed = np.zeros(self.b)
        self.cook_progress = np.zeros(self.b)

    def setup_joints(self) -> None:
        """Joint properties the articulation builder does not apply (friction, the spring)."""
        s = self.spec
        self.door_joint.set_friction(s.door_friction)
        self.button_joint.set_drive_properties(stiffness=s.button_stiffness, damping=s.button_damping, force_limit=1e3)
        self.button_joint.set_drive_target(torch.zeros(self.b))

    def reset(self, env_idx=None) -> None:
        idx = slice(None) if env_idx is None else np.asarray(env_idx.cpu() if hasattr(env_idx, "cpu") else env_idx)
        for name in self.STATE_KEYS:
            getattr(self, name)[idx] = 0

    # ---- readings ---------------------------------------------------------------------------
    def qpos(self) -> np.ndarray:
        return np.stack([a.get_qpos() for a in self.arts])

    @property
    def door_angle(self) -> np.ndarray:
        return self.qpos()[:, self.door_idx]

    @property
    def button_travel(self) -> np.ndarray:
        return self.qpos()[:, self.button_idx]

    @property
    def door_closed(self) -> np.ndarray:
        return self.door_angle < self.spec.closed_angle

    @property
    def display(self) -> np.ndarray:
        """0 idle, 1 heating, 2 done."""
        return np.where(self.heating, HEATING, np.where(self.done, DONE, IDLE))

    def contains(self, point, i: int = 0) -> bool:
        """Whether the world point lies inside the cavity of the oven in scene ``i``."""
        point = np.asarray(point, dtype=np.float32).reshape(-1)[:3]
        local = (self.arts[i].get_root_pose().inv() * sapien.Pose(p=point)).p
        return bool(np.all(local >= self.geom.cavity_lo) and np.all(local <= self.geom.cavity_hi))

    def cup_inside(self) -> np.ndarray:
        return np.array([self.contains(self.cups[i].get_pose().p, i) for i in range(self.b)])

    # ---- the rule ---------------------------------------------------------------------------
    def substep(self) -> None:
        """One physics step: watch the button; a press starts heating when the door is closed,
        the cup is inside and the oven is not heating already."""
        q = self.qpos()
        pressed = q[:, self.button_idx] > self.spec.press_threshold
        press = pressed & ~self.pressed
        self.pressed = pressed
        for i in np.flatnonzero(press):
            if q[i, self.door_idx] < self.spec.closed_angle and not self.heating[i] and \
                    self.contains(self.cups[i].get_pose().p, i):
                self.heating[i] = True
                self.heat_elapsed[i] = 0.0
                self.done[i] = False

    def control_step(self, dt: float) -> None:
        """One control step: opening the door stops heating and clears "done"; heating counts
        time; after ``heat_time`` the corn (if inside) is popcorn and the display shows done."""
        closed = self.door_angle < self.spec.closed_angle
        self.done &= closed
        self.heating &= closed
        if not self.heating.any():
            return
        inside = self.cup_inside()
        self.heat_elapsed += dt * self.heating
        self.cook_progress += dt * (self.heating & inside)
        self.cooked |= self.cook_progress >= self.spec.heat_time - 1e-6
        finished = self.heating & (self.heat_elapsed >= self.spec.heat_time - 1e-6)
        self.heating &= ~finished
        self.done |= finished

    def state(self) -> dict[str, np.ndarray]:
        return {k: getattr(self, k).astype(float) for k in self.STATE_KEYS}

    def set_state(self, state: dict, env_idx=None) -> None:
        idx = slice(None) if env_idx is None else np.asarray(env_idx.cpu() if hasattr(env_idx, "cpu") else env_idx)
        for k in self.STATE_KEYS:
            if k in state:
                value = np.asarray(state[k].cpu() if hasattr(state[k], "cpu") else state[k], float).reshape(-1)
                target = getattr(self, k)
                if env_idx is not None and value.size == self.b:
                    value = value[idx]
                target[idx] = value.astype(target.dtype)
