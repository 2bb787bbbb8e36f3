"""People in the simulated kitchen: what they do to the scene and to the robot.

A scenario file (:mod:`kejia_bt.worlds.scenario`) says *when* a person acts; this module says
*how*, in the physics. Each act is a method of :class:`People` with keyword parameters, listed
in :data:`sim.people.scenario.ACTS` (the scenario's ``act`` and ``params``)::

    open_door      deg=80, torque=6       a hand swings the door open (a torque on the hinge)
    close_door     torque=6               ... or shut
    hold_door      deg=0, torque=40, seconds=5   a hand holds the door at an angle
    move_oven      dx=0, dy=0, yaw_deg=0  lift the oven and set it down moved (what is inside moves too)
    move_object    object, place="", dx=0, dy=0   put an object on a place (a free spot) or shift it
    put_in_oven    object="cup"           put an object into the oven's cavity
    take_away      object                 carry an object out of the room
    push_arm       joint="shoulder_pan", torque=60, seconds=0.3   shove the arm (a torque on a joint)
    offset_joint   joint, deg             the joint's encoder is off by deg (arm model error)
    backlash       joint="all", deg=1     gear clearance in a joint (or all)
    turn_camera    camera="head", yaw_deg=0, pitch_deg=0, roll_deg=0   knock a camera off its calibration
    jam_gripper    jammed=true            the fingers stay open whatever the robot commands
    sensor_noise   depth_m=0, rgb=0, laser_m=0   noise on depth, colour and laser readings
    person         x, y, vx=0, vy=0, seconds=0   a person stands (or walks) in the room

Which acts a scenario's fluent changes become, and the check of a scenario file before the run:
:mod:`sim.people.scenario`; the driver that runs a scenario in the world: :mod:`sim.people.driver`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.robot.faults import joint_index, rotation

PARK = (9.0, 8.0)  # where objects carried out of the room go (outside the walls, on the floor)


@dataclass
class _DoorHand:
    """A person's hand on the door: a PD torque towards ``target`` (rad), at most ``torque``."""

    target: float
    torque: float
    ticks: int  # ticks left
    hold: bool = False  # keep holding until the ticks run out (else let go once there)


class People:
    """The people of one kitchen: they act on the env's physics and on the robot's hardware
    (``robot.faults``). Acts take effect at once (teleports) or over the next ticks (a hand on
    the door, a walking person); :meth:`step` runs the ongoing ones and is called by the world
    before every control step.

    Args:
        env: the kitchen env (unwrapped): people see and move the true scene.
        robot: the :class:`sim.robot.robot.Robot` they push, knock and break.
        kitchen: the kitchen's places and surfaces (:class:`sim.scene.KitchenModel`).
    """

    def __init__(self, env, robot, kitchen) -> None:
        self.env = env
        self.robot = robot
        self.kitchen = kitchen
        self._door: _DoorHand | None = None
        self._pushes: list[tuple[int, float, int]] = []  # (qpos index, torque, ticks left)
        self._pushed = False
        self._walking: float | None = None  # seconds the walking person has left
        self._rest_height = {name: float(actor.pose.p[0, 2]) - self._surface_height(name)
                             for name, actor in self.env.objects.items()}

    # ---- acting out scenario entries ------------------------------------------------------------
    def perform(self, act: str, params: dict) -> None:
        getattr(self, act)(**params)

    def step(self) -> None:
        """The ongoing acts, once per control step (before the physics)."""
        if self._door is not None:
            self._door_step()
        if self._pushes:
            self._push_step()
        elif self._pushed:  # the push is over: clear its torque
            import torch

            self.env.agent.robot.set_qf(torch.zeros(1, self.env.agent.robot.max_dof))
            self._pushed = False
        if self._walking is not None:
            self._walking -= self.robot.dt
            if self._walking <= 0:  # stop where it got to
                self.env.place_person(*self.env.person_xy())
                self._walking = None

    # ---- the door ---------------------------------------------------------------------------------
    def open_door(self, deg: float = 80.0, torque: float = 6.0) -> None:
        self._door = _DoorHand(math.radians(deg), torque, ticks=80)

    def close_door(self, torque: float = 6.0) -> None:
        self._door = _DoorHand(0.0, torque, ticks=80)

    def hold_door(self, deg: float = 0.0, torque: float = 40.0, seconds: float = 5.0) -> None:
        self._door = _DoorHand(math.radians(deg), torque, ticks=max(1, round(seconds / self.robot.dt)), hold=True)

    def set_door(self, angle: float) -> None:
        """Set the door at ``angle`` (rad) at once, still (a scenario's initial state)."""
        import torch

        m = self.env.mechanics
        q = self.env.oven.get_qpos().clone()
        q[0, m.door_idx] = angle
        self.env.oven.set_qpos(q)
        self.env.oven.set_qvel(torch.zeros_like(q))

    def release_door(self) -> None:
        if self._door is not None:
            self._door = None
            self._door_torque(0.0)

    def _door_torque(self, tau: float) -> None:
        import torch

        m = self.env.mechanics
        qf = np.zeros(len(self.env.oven.active_joints), dtype=np.float32)
        qf[m.door_idx] = tau
        self.env.oven.set_qf(torch.tensor(qf[None]))

    def _door_step(self) -> None:
        hand = self._door
        m = self.env.mechanics
        angle = float(m.door_angle[0])
        speed = float(self.env.oven.get_qvel()[0, m.door_idx])
        error = hand.target - angle
        hand.ticks -= 1
        if hand.ticks <= 0 or (not hand.hold and abs(error) < 0.03 and abs(speed) < 0.05):  # there and still:
            # a door let go while it swings bounces off its frame and stands ajar
            self.release_door()
            return
        # stiff near the target, saturating at the hand's strength; shut means pushed past 0
        target = hand.target if hand.target > 0 else -0.2
        kp, kd = (200.0, 5.0) if hand.hold else (30.0, 2.0)  # a holding hand is stiff
        self._door_torque(float(np.clip(kp * (target - angle) - kd * speed, -hand.torque, hand.torque)))

    # ---- the oven and the objects ------------------------------------------------------------------
    def move_oven(self, dx: float = 0.0, dy: float = 0.0, yaw_deg: float = 0.0) -> None:
        import sapien

        oven = self.env.oven
        pose = oven.pose.sp
        inside = [a for a in self.env.objects.values() if self.env.mechanics.contains(a.pose.p[0].cpu().numpy())]
        local = {a: pose.inv() * a.pose.sp for a in inside}
        turn = sapien.Pose(q=_yaw_quat(math.radians(yaw_deg)))
        new = sapien.Pose(p=pose.p + np.array([dx, dy, 0.0])) * turn * sapien.Pose(q=pose.q)
        oven.set_pose(new)
        _still(oven, articulation=True)
        for actor, rel in local.items():
            actor.set_pose(new * rel)
            _still(actor)

    def move_object(self, object: str, place: str = "", dx: float = 0.0, dy: float = 0.0) -> None:
        import sapien

        actor = self._actor(object)
        if place:
            others = [a.pose.p[0, :2].cpu().numpy() for n, a in self.env.objects.items() if n != object]
            oven = self.env.oven.pose.p[0, :2].cpu().numpy()
            x, y = self.kitchen.free_spot(place, self.kitchen.places[place], others, oven, self._oven_yaw())
            z = self._surface_height_of(place) + self._rest_height[object]
            actor.set_pose(sapien.Pose(p=[x, y, z]))
        else:
            p = actor.pose.p[0].cpu().numpy()
            actor.set_pose(sapien.Pose(p=[p[0] + dx, p[1] + dy, p[2] + 0.002], q=actor.pose.q[0].cpu().numpy()))
        _still(actor)
        self._let_go(object)

    def put_in_oven(self, object: str = "cup") -> None:
        """The person opens the door as far as needed, puts the object in, leaves the door as it was."""
        import sapien

        g = self.env.oven_geom
        c = (g.cavity_lo + g.cavity_hi) / 2
        c[2] = g.cavity_lo[2] + self._rest_height[object] + 0.003
        actor = self._actor(object)
        actor.set_pose(sapien.Pose(p=self.env.oven_world_point(c)))
        _still(actor)
        self._let_go(object)

    def take_away(self, object: str) -> None:
        import sapien

        actor = self._actor(object)
        i = list(self.env.objects).index(object)
        actor.set_pose(sapien.Pose(p=[PARK[0] + 0.5 * i, PARK[1], 0.2]))
        _still(actor)
        self._let_go(object)

    # ---- the robot ----------------------------------------------------------------------------------
    def push_arm(self, joint: str = "shoulder_pan", torque: float = 60.0, seconds: float = 0.3) -> None:
        """A person shoves the arm: a torque (N m) on one joint for a moment. The arm's drives
        (stiffness 1000 N m/rad here) give way by about torque / stiffness, and the robot feels
        it as a tracking error, as the paper's robot felt a push in its motor currents."""
        from sim.env.agent import Q_ARM

        self._pushes.append((Q_ARM[joint_index(joint)], float(torque), max(1, round(seconds / self.robot.dt))))

    def _push_step(self) -> None:
        import torch

        # the robot's links have gravity switched off (ManiSkill's passive-force balance on the
        # CPU), so nothing else sets the robot's joint forces: a set qf stays until cleared
        robot = self.env.agent.robot
        qf = torch.zeros(1, robot.max_dof)
        for idx, tau, _ticks in self._pushes:
            qf[0, idx] += tau
        robot.set_qf(qf)
        self._pushes = [(i, tau, ticks - 1) for i, tau, ticks in self._pushes if ticks > 1]
        self._pushed = True

    def offset_joint(self, joint: str, deg: float) -> None:
        self.robot.faults.arm_offset[joint_index(joint)] += math.radians(deg)

    def backlash(self, joint: str = "all", deg: float = 1.0) -> None:
        if joint == "all":
            self.robot.faults.backlash[:] = math.radians(deg)
        else:
            self.robot.faults.backlash[joint_index(joint)] = math.radians(deg)

    def turn_camera(self, camera: str = "head", yaw_deg: float = 0.0, pitch_deg: float = 0.0, roll_deg: float = 0.0) -> None:
        """Knock a camera: its mount turns (yaw left, pitch down, roll about the view axis, in
        the camera's frame); the robot's calibration does not know."""
        import sapien

        from sim.env.agent import HAND_CAMERA, HEAD_CAMERA

        uid = {"head": HEAD_CAMERA, "hand": HAND_CAMERA, "gripper": HAND_CAMERA}[camera]
        turn = rotation(math.radians(roll_deg), math.radians(pitch_deg), math.radians(yaw_deg))
        cam = self.env._sensors[uid].camera
        local = cam._render_cameras[0].get_local_pose()
        q = _quat_from_matrix(turn)
        cam.set_local_pose(local * sapien.Pose(q=q))
        self.robot.faults.turn_camera(uid, turn)

    def jam_gripper(self, jammed: bool = True) -> None:
        """The gripper's fingers stay open whatever the robot commands (a broken gripper)."""
        self.robot.faults.gripper_jammed = bool(jammed)

    def sensor_noise(self, depth_m: float = 0.0, rgb: float = 0.0, laser_m: float = 0.0) -> None:
        f = self.robot.faults
        f.depth_noise, f.rgb_noise, f.laser_noise = float(depth_m), float(rgb), float(laser_m)

    def person(self, x: float, y: float, vx: float = 0.0, vy: float = 0.0, seconds: float = 0.0) -> None:
        """A person stands at (x, y), or walks from there at (vx, vy) m/s for ``seconds``."""
        walks = seconds > 0 and bool(vx or vy)
        self.env.place_person(x, y, vx if walks else 0.0, vy if walks else 0.0)
        self._walking = float(seconds) if walks else None

    # ---- helpers ------------------------------------------------------------------------------------
    def _actor(self, name: str):
        return self.env.objects[name]

    def _let_go(self, name: str) -> None:
        """An object a person takes is no longer in the robot's hand."""
        self.robot.taken(name)

    def _surface_height(self, name: str) -> float:
        p = self.env.objects[name].pose.p[0].cpu().numpy()
        best = min(self.kitchen.surfaces, key=lambda r: _distance_to_region(r, p))
        return best.height

    def _surface_height_of(self, place: str) -> float:
        return next(r.height for r in self.kitchen.surfaces if r.name == place)

    def _oven_yaw(self) -> float:
        """Which way the oven faces now (rad, the simulator's truth: a person sees it)."""
        w, x, y, z = (float(v) for v in self.env.oven.pose.q[0])
        return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def _yaw_quat(yaw: float) -> list[float]:
    return [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]


def _quat_from_matrix(m: np.ndarray) -> list[float]:
    """wxyz quaternion of a rotation matrix."""
    w = math.sqrt(max(0.0, 1.0 + m[0, 0] + m[1, 1] + m[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1.0 + m[0, 0] - m[1, 1] - m[2, 2])) / 2, m[2, 1] - m[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1.0 - m[0, 0] + m[1, 1] - m[2, 2])) / 2, m[0, 2] - m[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1.0 - m[0, 0] - m[1, 1] + m[2, 2])) / 2, m[1, 0] - m[0, 1])
    return [w, x, y, z]


def _distance_to_region(region, p) -> float:
    (x0, x1), (y0, y1) = region.x, region.y
    dx = max(x0 - p[0], 0.0, p[0] - x1)
    dy = max(y0 - p[1], 0.0, p[1] - y1)
    return math.hypot(dx, dy) + abs(p[2] - region.height) * 0.1


def _still(obj, articulation: bool = False) -> None:
    import torch

    z3 = torch.zeros(1, 3)
    if articulation:
        obj.set_root_linear_velocity(z3)
        obj.set_root_angular_velocity(z3)
        obj.set_qvel(torch.zeros(1, len(obj.active_joints)))
    else:
        obj.set_linear_velocity(z3)
        obj.set_angular_velocity(z3)


__all__ = ["People"]
