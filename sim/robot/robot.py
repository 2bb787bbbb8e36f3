"""The simulated KejiaFetch as its software sees it: what it can command and what it can sense.

:class:`Robot` is the one interface between the robot's software (skills, navigation, belief)
and the simulated body. It owns the low-level controllers (:class:`~sim.robot.controllers.Controllers`),
the hardware faults between software and body (:class:`~sim.robot.faults.Faults`), and the
sensors: joint readings through the encoders, the head RGB-D camera, the gripper camera, the
laser, wheel odometry. Kinematics and the collision checker for motion planning hang off it too.

It implements :class:`kejia_bt.navigation.interfaces.BaseController` (``laser_scan``,
``odometry``, ``set_velocity``, ``stop``), so the navigation stack drives it directly.

Ground truth (``true_qpos``, ``true_base_pose``) is for scoring, the scripted people and
the tests only; everything a skill decides on comes from the readings.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from kejia_bt.navigation.geometry import Pose2D
from kejia_bt.navigation.interfaces import LaserScan, Odometry
from sim.env.agent import (
    HAND_CAMERA,
    HAND_CAMERA_FOV,
    HAND_CAMERA_SMALL,
    HAND_SMALL_SIZE,
    HEAD_CAMERA,
    Q_ARM,
    Q_BASE,
    Q_FINGERS,
    Q_HEAD,
    Q_TORSO,
    hand_camera_uid,
)
from sim.perception.frame import Frame
from sim.robot.arm_model import ArmModel
from sim.robot.cameras import capture, gripper_bodies
from sim.robot.collision import ArmCollisionChecker
from sim.robot.collision_model import ArmCollisionModel, SceneModel
from sim.robot.contact import ContactSense
from sim.robot.controllers import Controllers, wrap
from sim.robot.faults import Faults
from sim.robot.kinematics import ArmKinematics
from sim.robot.laser import PhysxLaser
from sim.robot.odometry import NoisyOdometry


def _set_field(camera, fov: float) -> None:
    """Set a camera's vertical field of view (rad) where it differs (a change costs the renderer)."""
    if abs(float(camera.fovy) - float(fov)) > 1e-6:
        camera.set_fovy(float(fov), compute_x=True)


class Robot:
    """The robot's body, sensors and controllers in one kitchen env.

    Args:
        gym_env: the (wrapped) env the robot lives in; it is stepped by :meth:`actuate`.
        seed: the episode's seed (the odometry's drift is seeded from it).
        odometry_seed: the odometry's seed, when it should not follow ``seed``.

    Attributes:
        ctl: the controllers' targets (what skills command).
        faults: hardware faults (joint offsets, backlash, camera turns, noise, a jammed gripper).
        held: the object the gripper was last closed on (see :meth:`holding` for whether it
            still holds it).
        tick: control steps taken; ``time`` is ``tick * dt``.
    """

    def __init__(self, gym_env, seed: int = 0, odometry_seed: int | None = None) -> None:
        self.gym_env = gym_env
        self._env = gym_env.unwrapped
        self.dt = float(self._env.control_timestep)
        self.tick = 0
        self.faults = Faults(seed=seed)
        #: a fiducial marker on the gripper (sim.robot.marker.GripperMarker), for the closed-loop
        #: press that servos on it; None: the robot has none (it is not on the real KeJia)
        self.marker = None
        #: whether the gripper camera sees the hand (its fingers at the picture's edge, as
        #: mounted): False for the ablation of Table 1 trained and run without it in view
        self.hand_camera_sees_gripper = True
        self.ctl = Controllers()
        q = self.qpos()
        self.ctl.arm = q[Q_ARM].copy()
        self.ctl.arm_goal = q[Q_ARM].copy()
        self.ctl.head = q[Q_HEAD].copy()
        self.ctl.torso = float(q[Q_TORSO])
        self.faults.reset_arm(self.true_qpos()[Q_ARM])
        self.held: str | None = None
        self.odometry_model = NoisyOdometry(seed=1000 + seed if odometry_seed is None else odometry_seed)
        self._odometry_reading: tuple[int, Odometry] | None = None
        self._laser: PhysxLaser | None = None
        self._kinematics: ArmKinematics | None = None
        self._arm_model: ArmModel | None = None
        self._arm_view: list[int] | None = None  # the pinocchio indices of ARM_VIEW_LINKS
        self._self_pairs: dict[float, np.ndarray] = {}  # torso height -> the link pairs checked
        self.contact = self._contact_sense()

    # ---- time and actuation ---------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self.tick * self.dt

    def actuate(self) -> None:
        """One control step: the controllers' targets, through the faults, to the drives; physics.
        A contact felt on one of its physics steps (:attr:`contact`, while a skill armed it)
        stops the arm there: the controllers' target and goal become where the joints are."""
        self._unwind()
        self.ctl.advance(self.dt)
        action = self.ctl.action()
        action[:7] = self.faults.command(action[:7])  # joint offsets and backlash between target and drive
        self.contact.begin(self.tick)
        self.gym_env.step(self._to_drives(action))
        self.contact.end()
        if self.contact.felt_in(self.tick):
            self.ctl.arm_at(self.qpos()[Q_ARM])

    #: rad: a continuous joint (a roll) wound past this is turned back a whole turn in the
    #: simulator's coordinates (the same pose of every link)
    UNWIND = 1.5 * math.pi

    def _unwind(self) -> None:
        """Keep the continuous joints' coordinates away from +-2 pi. PhysX reports such a joint
        within +-2 pi and wraps it when it crosses: a roll the moves had wound to -2 pi crossed it
        within a control step, the drive's target (sent a hair past -2 pi) was then a turn away,
        and the joint spun 2 rad in 50 ms (open(oven) felt "blocked" sweeping the door, kitchen 3
        of bench/skills.py). A joint wound past :attr:`UNWIND` is set a turn back, the
        controllers' targets, path and goal with it (:meth:`Controllers.turn_arm`), and the gears'
        sides (:meth:`Faults.turn_arm`): no link moves."""
        q = self.true_qpos()
        shift = np.zeros(7)
        for j in Controllers.CONTINUOUS:
            if abs(q[Q_ARM][j]) > self.UNWIND:
                shift[j] = -math.copysign(2 * math.pi, q[Q_ARM][j])
        if not shift.any():
            return
        q[Q_ARM] += shift
        robot = self._env.agent.robot
        robot.set_qpos(torch.as_tensor(q[None], dtype=torch.float32, device=robot.device))
        self.ctl.turn_arm(shift)
        self.faults.turn_arm(shift)

    def contact_felt(self) -> bool:
        """Whether the last control step (the world counts :attr:`tick` up before it) felt a
        contact (:attr:`contact`, armed for it)."""
        return self.contact.felt_in(self.tick)

    def _contact_sense(self) -> ContactSense:
        """The arm's contact sense, on the env's physics steps (the drives' truth: the motor
        currents are physical, whatever the encoders say)."""
        articulation = self._env.agent.robot
        controller = self._env.agent.controller.controllers["arm"]

        def read():
            q = articulation.get_qpos()[0].cpu().numpy()[Q_ARM]
            return (q, articulation.get_drive_targets()[0].cpu().numpy()[Q_ARM],
                    articulation.get_qvel()[0].cpu().numpy()[Q_ARM])

        def hold(q):
            controller.set_drive_targets(torch.as_tensor(np.asarray(q, np.float32)[None], device=articulation.device))

        sense = ContactSense(read, hold)
        hooks = getattr(self._env, "substep_hooks", None)
        if hooks is not None:
            hooks["contact"] = sense.substep
        return sense

    def _to_drives(self, action: np.ndarray) -> np.ndarray:
        """The action as the drives must get it. PhysX reports a continuous joint's position
        wrapped, and a drive target a turn away from it spins the joint round (measured: a
        forearm-roll target of -2 pi did; the roll then jammed against the body, and every later
        move was "blocked"): each continuous joint gets the target's equivalent nearest to where
        the joint is."""
        q = self.true_qpos()[Q_ARM]
        for j in Controllers.CONTINUOUS:
            action[j] = q[j] + wrap(float(action[j]) - q[j])
        if self.faults.gripper_jammed:
            action[7] = 1.0  # fully open
        return action

    def settle(self, steps: int = 3) -> None:
        """Physics steps holding the current targets, outside the robot's time (set-up only)."""
        for _ in range(steps):
            self.gym_env.step(self._to_drives(self.ctl.action()))

    # ---- proprioception -------------------------------------------------------------------------
    def qpos(self) -> np.ndarray:
        """The joint readings (15-D, SAPIEN's order; the arm's through its encoders: :mod:`sim.robot.faults`)."""
        q = self.true_qpos()
        if self.faults.arm_faulty:
            q[Q_ARM] = self.faults.sense(q[Q_ARM])
        return q

    def true_qpos(self) -> np.ndarray:
        """The joints' true positions (ground truth: faults, people and scoring only)."""
        return self._env.agent.robot.get_qpos()[0].cpu().numpy().astype(np.float64)

    def base_pose(self) -> tuple[float, float, float]:
        """The base's x, y, yaw from its joints (the arm skills' controllers work in this frame)."""
        q = self.qpos()
        return float(q[Q_BASE[0]]), float(q[Q_BASE[1]]), float(q[Q_BASE[2]])

    def finger_gap(self) -> float:
        return float(self.qpos()[Q_FINGERS].sum())

    def holding(self) -> str | None:
        """The object in the gripper: the gripper was closed on ``held`` and the fingers stopped
        apart (an empty gripper closes fully)."""
        if self.held is None or self.ctl.finger > 0.01:
            return None
        return self.held if self.finger_gap() > 0.008 else None

    def grasped(self, obj: str) -> None:
        """The gripper closed on ``obj`` (a grasp ended with the fingers apart)."""
        self.held = obj

    def let_go(self) -> None:
        """The hand opened: nothing is held from now on."""
        self.held = None

    def taken(self, obj: str) -> None:
        """A person took ``obj`` (out of the hand, if it was there)."""
        if self.held == obj:
            self.held = None

    def arm_effort_error(self) -> float:
        """Largest gap between the arm's joint targets and positions (rad): a contact shows as
        a jump, the simulated counterpart of the paper's motor-current spike."""
        err = self.ctl.arm - self.qpos()[Q_ARM]
        for j in Controllers.CONTINUOUS:  # PhysX may report these wrapped to [-pi, pi)
            err[j] = wrap(err[j])
        return float(np.abs(err).max())

    # ---- the head and the cameras ---------------------------------------------------------------
    def look_at(self, point) -> None:
        """Point the head camera at a world point (pan and tilt from the head's joints' poses)."""
        links = {link.name: link for link in self._env.agent.robot.get_links()}
        pan_link = _link_pose(links, "head_pan_link")
        tilt_link = _link_pose(links, "head_tilt_link")
        _, _, yaw = self.base_pose()
        d = np.asarray(point, float) - pan_link[:3]
        pan = wrap(math.atan2(d[1], d[0]) - yaw)
        dt = np.asarray(point, float) - tilt_link[:3]
        tilt = math.atan2(-dt[2], math.hypot(dt[0], dt[1]))
        self.ctl.head = np.array([np.clip(pan, -1.5, 1.5), np.clip(tilt, -0.7, 1.4)])

    def head_error(self) -> float:
        """Largest gap between the head's joints (pan, tilt) and where they are being taken (rad)."""
        return float(np.abs(self.qpos()[Q_HEAD] - self.ctl.head).max())

    def torso_error(self) -> float:
        """Gap between the torso's height and where it is being taken (m)."""
        return float(abs(self.qpos()[Q_TORSO] - self.ctl.torso))

    def head_frame(self) -> Frame:
        """The head camera's RGB-D picture now, as the robot gets it: computed with its calibrated
        extrinsic (a knocked camera does not know) and noisy (:meth:`~sim.robot.faults.Faults.frame`)."""
        return self.faults.frame(HEAD_CAMERA, self.true_head_frame())

    def true_head_frame(self) -> Frame:
        """The head camera's picture with its true extrinsic and no noise (tests, evaluation),
        rendered alone, the robot's links outside its view hidden meanwhile (:func:`~sim.robot.cameras.capture`)."""
        obs, params = capture(self._env, HEAD_CAMERA, depth=True)
        return Frame(rgb=obs["rgb"][0].cpu().numpy(),
                     depth=obs["depth"][0, ..., 0].cpu().numpy().astype(np.float32) / 1000.0,
                     intrinsic=params["intrinsic_cv"][0].cpu().numpy().astype(np.float64),
                     extrinsic=params["extrinsic_cv"][0].cpu().numpy().astype(np.float64), time=self.time)

    def hand_frame(self) -> Frame:
        """The gripper camera's RGB-D picture now, with its extrinsic where the hand is (FK of
        the joint readings: the camera rides on the wrist)."""
        obs, params = capture(self._env, HAND_CAMERA, depth=True)
        return Frame(rgb=obs["rgb"][0].cpu().numpy(),
                     depth=obs["depth"][0, ..., 0].cpu().numpy().astype(np.float32) / 1000.0,
                     intrinsic=params["intrinsic_cv"][0].cpu().numpy().astype(np.float64),
                     extrinsic=params["extrinsic_cv"][0].cpu().numpy().astype(np.float64), time=self.time)

    def hand_image(self, size: int | None = None) -> np.ndarray:
        """The gripper camera's RGB picture (optionally resized to ``size`` x ``size``). At the
        small camera's size (64) the small camera renders it, mounted where the main one is now."""
        uid = HAND_CAMERA
        sensors = self._env._sensors
        if size == HAND_SMALL_SIZE and HAND_CAMERA_SMALL in sensors and sensors[HAND_CAMERA].config.width != size:
            uid = HAND_CAMERA_SMALL
            sensors[uid].camera.set_local_pose(sensors[HAND_CAMERA].camera._render_cameras[0].get_local_pose())
            _set_field(sensors[uid].camera, HAND_CAMERA_FOV)  # (the end-to-end layer may have widened it)
        rgb = capture(self._env, uid)[0]["rgb"][0].cpu().numpy()
        if size is not None and rgb.shape[0] != size:
            import cv2

            rgb = cv2.resize(rgb, (size, size), interpolation=cv2.INTER_AREA)
        return rgb

    def hand_rgbd(self, size: int = HAND_SMALL_SIZE, fov: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The gripper camera's RGB (with the colour noise) and depth (mm, uint16) at ``size``
        and ``fov`` (rad, vertical; None: the camera's own, :data:`~sim.env.agent.HAND_CAMERA_FOV`):
        the end-to-end layer's input, taken as its weights were trained (their ``meta``). 64: the
        small gripper camera, mounted where the main one is now; 128: the main one
        (:func:`sim.env.agent.hand_camera_uid`)."""
        sensors = self._env._sensors
        uid = hand_camera_uid(size)
        if uid != HAND_CAMERA:
            sensors[uid].camera.set_local_pose(sensors[HAND_CAMERA].camera._render_cameras[0].get_local_pose())
        lens = sensors[uid].camera
        _set_field(lens, HAND_CAMERA_FOV if fov is None else fov)
        without = () if self.hand_camera_sees_gripper else gripper_bodies(self._env)
        try:
            obs = capture(self._env, uid, depth=True, without=without)[0]
        finally:
            if uid == HAND_CAMERA:  # (the main camera's other users see its own field)
                _set_field(lens, HAND_CAMERA_FOV)
        rgb = self.faults.image(obs["rgb"][0].cpu().numpy())
        depth = np.clip(obs["depth"][0, ..., 0].cpu().numpy(), 0, None).astype(np.uint16)
        if rgb.shape[0] != size:
            raise ValueError(f"the gripper camera {uid} is {rgb.shape[0]} pixels, not {size}")
        return rgb, depth

    # ---- the base (kejia_bt.navigation.interfaces.BaseController) --------------------------------
    def laser_scan(self) -> LaserScan:
        """A sweep of the simulated laser (PhysX raycasts at Fetch's laser_link)."""
        if self._laser is None:
            self._laser = PhysxLaser(self._env)
        return self.faults.scan(self._laser.scan(time=self.time))

    def odometry(self) -> Odometry:
        """Wheel odometry: the base joints' motion with a seeded drift (0.5 % long, turns 1 %
        short, random walks; :class:`~sim.robot.odometry.NoisyOdometry`), read once per tick."""
        if self._odometry_reading is None or self._odometry_reading[0] != self.tick:
            reading = Odometry(self.odometry_model.read(self.true_base_pose()), time=self.time)
            self._odometry_reading = (self.tick, reading)
        return self._odometry_reading[1]

    def set_velocity(self, linear: float, angular: float, lateral: float = 0.0) -> None:
        self.ctl.base_v, self.ctl.base_w = float(linear), float(angular)  # a differential drive: no lateral

    def stop(self) -> None:
        self.set_velocity(0.0, 0.0)

    def true_base_pose(self) -> Pose2D:
        """The base's true pose from its joints (ground truth: scoring, odometry's input)."""
        q = self.true_qpos()
        return Pose2D(float(q[Q_BASE[0]]), float(q[Q_BASE[1]]), float(q[Q_BASE[2]]))

    def teleport(self, pose: Pose2D) -> None:
        """Put the base at ``pose`` (a random start, a kidnapping): the odometry does not see it."""
        import torch

        self.odometry()  # the last reading before the carry
        robot = self._env.agent.robot
        q = robot.get_qpos().clone()
        q[0, Q_BASE[0]], q[0, Q_BASE[1]], q[0, Q_BASE[2]] = pose.x, pose.y, pose.theta
        robot.set_qpos(q)
        robot.set_qvel(torch.zeros_like(q))
        self.stop()

    def carried(self) -> None:
        """The base was moved without its wheels turning: the odometry starts from here."""
        self.odometry_model.carried(self.true_base_pose())

    def reset_odometry(self, seed: int) -> None:
        """A fresh odometry with its own drift seed (a benchmark's replayable pair)."""
        self.odometry_model = NoisyOdometry(seed=seed)
        self._odometry_reading = None

    # ---- kinematics and collision checking ------------------------------------------------------
    @property
    def kinematics(self) -> ArmKinematics:
        if self._kinematics is None:
            self._kinematics = ArmKinematics(self._env.agent.robot)
        return self._kinematics

    #: (tries, seed) of the wider searches of a thorough :meth:`ik` after the first one failed
    thorough_searches = ((96, 1), (96, 2))

    def ik(self, target, q_init=None, use_torso: bool = False, max_jump: float | None = None,
           thorough: bool = False):
        """Full qpos putting the gripper at ``target`` (from ``q_init``, default the readings;
        the torso at its commanded height), or None (:meth:`ArmKinematics.solve`). ``thorough``:
        before None, wider searches from other random starts (a move about to be made: at the
        workspace's edge the first search missed a pose that the stance's check had solved 5 mm
        away, and the action failed; the checks of many stances keep the quick search)."""
        q = (self.qpos() if q_init is None else q_init).copy()
        q[Q_TORSO] = self.ctl.torso
        solution = self.kinematics.solve(target, q, use_torso=use_torso, max_jump=max_jump)
        if solution is None and thorough and max_jump is None:
            for tries, seed in self.thorough_searches:
                solution = self.kinematics.solve(target, q, use_torso=use_torso, tries=tries, seed=seed)
                if solution is not None:
                    break
        return solution

    def fk(self, q):
        """The gripper link's world pose for a full qpos."""
        return self.kinematics.fk(q)

    #: the arm's links from the shoulder out (what of it a camera may see in front of something)
    ARM_VIEW_LINKS = ("shoulder_lift_link", "elbow_flex_link", "forearm_roll_link", "wrist_flex_link", "wrist_roll_link",
                      "gripper_link")

    def arm_points(self, q=None) -> np.ndarray:
        """World points along the arm at ``q`` (default: the readings): its links' origins from the
        shoulder to the gripper and the points half-way between them, (N, 3)."""
        kin = self.kinematics
        kin.model.compute_forward_kinematics(np.asarray(self.qpos() if q is None else q, dtype=np.float64))
        if self._arm_view is None:
            self._arm_view = [kin.link_index(name) for name in self.ARM_VIEW_LINKS]
        joints = np.array([np.asarray(kin.model.get_link_pose(i).p, float) for i in self._arm_view])
        return np.concatenate([joints, (joints[1:] + joints[:-1]) / 2])

    def commanded_qpos(self) -> np.ndarray:
        """The readings with the arm where its controllers are taking it."""
        q = self.qpos()
        q[Q_ARM] = self.ctl.arm_goal
        return q

    @property
    def arm_model(self) -> ArmModel:
        """The arm's kinematic chain and sphere covers (:class:`~sim.robot.arm_model.ArmModel`)."""
        if self._arm_model is None:
            self._arm_model = ArmModel.of(self._env.agent.robot._objs[0])
        return self._arm_model

    def collision_model(self, scene: SceneModel, margin: float = 0.01, held_radius: float | None = None) -> ArmCollisionModel:
        """The arm against ``scene`` (the robot's model of it, in the base frame) with the body
        where its joints read now (torso, head) and, with ``held_radius``, a held object between
        the fingers (a sphere of that radius)."""
        arm = self.arm_model
        q = self.qpos()
        q[Q_BASE] = 0.0  # the base frame
        kin = self.kinematics
        kin.model.compute_forward_kinematics(q)
        poses = {name: kin.model.get_link_pose(kin.link_index(name)).to_transformation_matrix() for name in arm.body_local}
        body = arm.body_at(poses)
        torso = float(q[Q_TORSO])
        key = round(torso, 2)
        if key not in self._self_pairs:
            self._self_pairs[key] = arm.checked_pairs(body, torso, ArmCollisionModel.DEFAULT_SELF_TOLERANCE)
        held = None
        if held_radius is not None:
            held = np.array([[0.035, 0.0, 0.0, held_radius]])  # between the finger pads (gripper frame)
        return ArmCollisionModel(arm, scene, body, torso, finger=float(q[Q_FINGERS].mean()), margin=margin, held=held,
                                 pairs=self._self_pairs[key])

    def collision_checker(self, margin: float = 0.005) -> ArmCollisionChecker:
        """Arm configurations against the scene (what the gripper holds moves with it), for
        motion planning: ``is_free(q_arm)``, ``path_free(a, b)``."""
        held = self.holding()
        return ArmCollisionChecker(self._env, margin=margin, attached={held} if held else ())


def _link_pose(links: dict, suffix: str) -> np.ndarray:
    link = next(v for k, v in links.items() if k.endswith(suffix))
    return link.pose.raw_pose[0].cpu().numpy()
