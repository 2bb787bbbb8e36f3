"""``kejia collect TARGET``: labelled gripper-camera pictures round a target (Section 6.3).

The paper's reality-simulation-unified method, in the simulator: the gripper is put at poses
sampled in front of the target (its working point short of the target by up to ``radius``,
within ``side`` of its axis: :func:`draw_offset`; the hand turned a little), the gripper
camera takes an RGB-D picture with the fingers in view, and the picture is labelled with the
move that reduces the error (:mod:`sim.end_to_end.labels`), from the known poses (the
simulator plays the motion-capture system). Every ``chunk`` pictures the kitchen is reset (the
oven, the objects and the robot's stance move); every picture draws its own background colours,
light and camera mount, each randomisation switchable (the ablations of Table 1), and the hand
can be left out of the pictures (``show_gripper``: Table 1's "without the gripper in the field
of view"). Pictures are taken by IK and a teleport (no physics step), rendered alone with the
robot's links outside the view hidden (:func:`sim.robot.cameras.capture`): ~7 ms a picture here.

``num_envs`` > 1 runs that many kitchens at once on ManiSkill's GPU backend (same code, batched);
it needs CUDA and is unmeasured here (no GPU on this machine).
"""

from __future__ import annotations

import itertools
import math
import sys
import time
from dataclasses import dataclass

import numpy as np

from sim.end_to_end.labels import MOVES, TOLERANCE, error_in_frame, label

APPEARANCE_OFF = {"light_intensity": (1.0, 1.0), "light_tint": (0.0, 0.0), "light_direction": (0.0, 0.0),
                  "ambient": (0.35, 0.35), "color_jitter": (0.0, 0.0), "head_camera_rot": (0.0, 0.0),
                  "head_camera_pos": (0.0, 0.0), "hand_camera_rot": (0.0, 0.0), "hand_camera_pos": (0.0, 0.0)}
#: how far past the button's face the working point (the closed finger tips' nominal point) is
#: when the hand first pushes the button (m; measured in the kitchen: pressed 2.5 mm at ~6 mm)
BUTTON_TOUCH = 0.0035
#: materials that are the target itself (not background): kept at their colours
OWN = {"button": ("oven_button",), "cup": ("cup",), "bottle": ("bottle", "bottle_cap"), "pen": ("pen",)}


@dataclass
class CollectConfig:
    target: str = "button"
    images: int = 3000
    radius: float = 0.05  # m: working point at most this far in front of the target (and within it of the target near it)
    side: float = 0.035  # m: sideways error at most this (the servo's range: it starts ~4 cm in front, ~3 cm off)
    seed: int = 0
    image_size: int = 64
    #: the gripper camera's field of view (rad, vertical) for the pictures; None: the target's
    #: (:data:`sim.end_to_end.targets.FIELD_OF_VIEW`)
    fov: float | None = None
    randomize_background: bool = True
    randomize_light: bool = True
    randomize_camera: bool = True
    #: the hand in the gripper camera's view (False: its links hidden from the pictures: the
    #: ablation of Table 1 "without the gripper in the field of view")
    show_gripper: bool = True
    chunk: int = 100  # pictures per kitchen (then a reset: the oven, objects, stance move)
    near_fraction: float = 0.3  # of the poses drawn within radius / 3 (precision near the target)
    aligned_fraction: float = 0.25  # of the poses drawn with the sideways error near the tolerance ("go" and its edge)
    contact_fraction: float = 0.1  # of the poses drawn at the contact: the finger tips up to ``contact_range`` into the button
    #: show the button pushed in at the contact (:meth:`Collector._press_button`). Off: measured
    #: (bench/end_to_end.py, 45 presses, same seeds): on, undisturbed lost its one hand-back, but
    #: pushed gained hand-backs and one failure (14/15; 76.0 % validation), so the shipped
    #: weights are trained without it
    pressed_button: bool = False
    contact_range: float = 0.012  # m (measured: the closed finger tips meet the panel ~8.5 mm past the button's face)
    tolerance: float = TOLERANCE
    camera_rot: float = math.radians(3.0)  # rad per axis of the mount's randomisation
    camera_pos: float = 0.004  # m per axis
    hand_turn: float = math.radians(2.0)  # rad per axis of the gripper's orientation about the nominal
    background_shift: float = 0.25  # per colour channel
    num_envs: int = 1


class _Bar:
    """A progress bar on stderr (tqdm), or nothing."""

    def __init__(self, total: int, desc: str, show: bool) -> None:
        self.bar = None
        if show:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=desc, unit="img", file=sys.stderr, dynamic_ncols=True, mininterval=0.5)

    def update(self, n: int) -> None:
        if self.bar is not None:
            self.bar.update(n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def make_env(num_envs: int = 1):
    """A kitchen env for collection: the layout randomised per reset, the appearance left to the collector."""
    import gymnasium as gym

    import sim  # noqa: F401  (registers the env)

    kw = {}
    if num_envs > 1:
        import torch

        if not torch.cuda.is_available():
            from kejia_bt.errors import KejiaError

            raise KejiaError(f"--num-envs {num_envs}: several kitchens at once need ManiSkill's GPU backend (CUDA); "
                             "this machine has none: use --num-envs 1")
        kw = {"num_envs": num_envs, "sim_backend": "gpu", "render_backend": "gpu"}
    return gym.make(sim.ENV_ID, obs_mode="none", randomization=APPEARANCE_OFF, **kw)


def _random_rotation(rng, scale: float) -> np.ndarray:
    from sim.robot.faults import rotation

    return rotation(*rng.uniform(-scale, scale, 3))


def _pose_quat(R: np.ndarray) -> np.ndarray:
    import sapien

    T = np.eye(4)
    T[:3, :3] = R
    return np.asarray(sapien.Pose(T).q, float)


class Collector:
    """Takes the labelled pictures of one target (see the module's docstring)."""

    def __init__(self, config: CollectConfig, env=None) -> None:
        from sim.end_to_end.targets import TARGETS

        if config.target not in TARGETS:
            raise ValueError(f"unknown target {config.target!r} (targets: {', '.join(TARGETS)})")
        self.config = config
        self._own_env = env is None
        self.env = make_env(config.num_envs) if env is None else env
        self.u = self.env.unwrapped
        self.rng = np.random.default_rng(config.seed)
        self.n_envs = int(getattr(self.u, "num_envs", 1))
        self.skipped_kitchens = 0  # kitchens whose object no stance reaches (replaced by the next seed)
        self._kin = None

    def close(self) -> None:
        if self._own_env:
            self.env.close()

    # ---- randomisation --------------------------------------------------------------------------
    def _appearance(self) -> tuple[np.ndarray, np.ndarray]:
        """Background colours and light for the next picture; returns (background, light) params."""
        from sim.env.kitchen import COLORS
        from sim.env.lighting import randomize_lights
        from sim.env.params import Randomization

        c, rng, u = self.config, self.rng, self.u
        shift = rng.uniform(-c.background_shift, c.background_shift, 3) if c.randomize_background else np.zeros(3)
        own = OWN[c.target]
        for key, mats in u._mats.items():
            base = np.array(COLORS[key])
            # the target keeps its colours; everything else shifts (one shift, each material its own scatter)
            jitter = 0.0 if key in own else shift + (rng.uniform(-0.08, 0.08, 3) if c.randomize_background else 0.0)
            color = np.clip(base + jitter, 0.0, 1.0)
            for m in mats:
                m.base_color = [*color, 1.0]
        if c.randomize_light:
            scale, ambient, direction = rng.uniform(0.5, 1.5), rng.uniform(0.15, 0.55), rng.uniform(-0.5, 0.5)
        else:
            scale, ambient, direction = 1.0, 0.35, 0.0
        R = Randomization(light_intensity=(scale, scale), light_tint=(-0.15, 0.15) if c.randomize_light else (0.0, 0.0),
                          light_direction=(direction, direction))
        randomize_lights(u._lights, lambda r: float(rng.uniform(*r)) if r[0] != r[1] else float(r[0]), R)
        u.scene.set_ambient_light([ambient] * 3)
        return shift, np.array([scale, ambient, direction])

    @property
    def fov(self) -> float:
        """The field of view the pictures are taken with (rad, vertical)."""
        from sim.end_to_end.targets import FIELD_OF_VIEW

        c = self.config
        return float(FIELD_OF_VIEW[c.target] if c.fov is None else c.fov)

    def _camera_mount(self) -> np.ndarray:
        import sapien

        from sim.env.agent import hand_camera_pose, hand_camera_uid

        c = self.config
        if c.randomize_camera:
            dp = self.rng.uniform(-c.camera_pos, c.camera_pos, 3)
            rpy = self.rng.uniform(-c.camera_rot, c.camera_rot, 3)
        else:
            dp, rpy = np.zeros(3), np.zeros(3)
        jitter = sapien.Pose(p=dp.tolist())
        jitter.rpy = rpy.tolist()
        self.u._sensors[hand_camera_uid(c.image_size)].camera.set_local_pose(hand_camera_pose() * jitter)
        return np.concatenate([dp, rpy])

    # ---- poses ------------------------------------------------------------------------------------
    def _offset(self) -> np.ndarray:
        return draw_offset(self.rng, self.config)

    def _kitchen(self, episode: int):
        """Reset the kitchen (a new oven pose, objects, stance); returns the target spec and a qpos.

        An object is collected from where a grasp would stand: its place's stance (or, far along
        the furniture, :func:`stance_near`); when the arm cannot reach the object's grasp from
        there (the pen's top grasp, the hand pointing down, reaches ~0.8 m from the base: a pen
        across the table is out of reach from the table's stance), from the first stance of
        :func:`sim.skills.stance.candidate_stances` (the skills' own, nearest first) that
        reaches it; when none does, the skill could not grasp it either, and the kitchen is
        replaced by the next seed (``skipped_kitchens``)."""
        from sim.end_to_end.targets import spec
        from sim.env.agent import Q_FINGERS, qpos_from

        c = self.config
        while True:
            self.env.reset(seed=c.seed * 100003 + episode + self.skipped_kitchens)
            self._settle()
            place = np.array(self.u.layout.places[_place(c.target)], float)
            base0 = place
            target_xy = None
            if c.target != "button":  # an object far along the furniture: where a grasp would stand
                target_xy = self.u.objects[c.target].pose.p[0].cpu().numpy()[:2]
                base0 = stance_near(place, target_xy)
            jitter = np.array([*self.rng.uniform(-0.03, 0.03, 2), self.rng.uniform(-0.05, 0.05)])
            stances = [base0]
            if target_xy is not None:
                from kejia_bt.navigation.geometry import Pose2D
                from sim.skills.stance import candidate_stances

                stances = itertools.chain(stances, itertools.islice(candidate_stances(Pose2D(*place), target_xy), 40))
            for stance in stances:
                base = np.asarray(stance, float) + jitter
                s = spec(self.u, c.target, base=base)
                q = qpos_from(base=tuple(base), torso=0.3)
                q[Q_FINGERS] = finger_opening(s.finger)
                if target_xy is None or self._reaches(s, q):
                    return s, q
            self.skipped_kitchens += 1
            if self.skipped_kitchens > 10 + 2 * episode:
                raise RuntimeError(f"the {c.target} is out of the arm's reach from every stance in most kitchens")

    #: physics steps (100 Hz) the kitchen's objects get to come to rest after a reset
    SETTLE_STEPS = 60

    def _settle(self) -> None:
        """Let the kitchen's objects come to rest: the kitchen puts them down a little above
        their surfaces (2 mm), and a picture of an object still in the air is not one the robot
        will see (every grasp trial and skill finds it resting). Measured alone it was not what
        biased the bottle's network (the fingers' opening was, :func:`finger_opening`): the
        pictures match the robot's, that is all."""
        scene = self.u.scene
        if scene.gpu_sim_enabled:
            scene._gpu_apply_all()
        for _ in range(self.SETTLE_STEPS):
            scene.step()
        if scene.gpu_sim_enabled:
            scene._gpu_fetch_all()

    def _reaches(self, s, q) -> bool:
        """Whether the arm reaches the target's grasp (working point on it) and the pose the
        farthest pictures are taken from (``radius`` back along the approach) from qpos ``q``."""
        from sim.robot.kinematics import ArmKinematics

        if self._kin is None:
            self._kin = ArmKinematics(self.u.agent.robot)
        return all(self._kin.solve(s.gripper_pose(s.point - s.frame.forward * back), q) is not None
                   for back in (0.0, self.config.radius))

    def run(self, progress: bool = True) -> tuple[dict, dict]:
        """Take ``config.images`` pictures; returns (columns, attrs) for :func:`sim.end_to_end.dataset.write`.

        Pipelined: while the renderer draws one picture, the next pose is drawn and solved (IK
        touches no scene state); the random draws keep their order, so the data is the same as
        taking the pictures one after the other."""
        import torch

        from sim.env.agent import hand_camera_uid
        from sim.robot.kinematics import ArmKinematics

        c = self.config
        N = c.images
        cols = {"images": np.zeros((N, c.image_size, c.image_size, 3), np.uint8),
                "depth": np.zeros((N, c.image_size, c.image_size), np.uint16), "labels": np.zeros(N, np.int8),
                "prev_actions": np.zeros(N, np.int8), "error": np.zeros((N, 3), np.float32),
                "gripper_pose": np.zeros((N, 7), np.float32), "target_point": np.zeros((N, 3), np.float32),
                "camera_mount": np.zeros((N, 6), np.float32), "light": np.zeros((N, 3), np.float32),
                "background": np.zeros((N, 3), np.float32), "episode": np.zeros(N, np.int32)}
        kin = ArmKinematics(self.u.agent.robot)
        uid = hand_camera_uid(c.image_size)
        fov, lens = self.fov, self.u._sensors[uid].camera
        fov0 = float(lens.fovy)
        lens.set_fovy(fov, compute_x=True)  # (before the camera below: it takes its frustum from it)
        from sim.robot.cameras import CameraCuller, gripper_bodies, hide

        hidden_hand = [] if c.show_gripper else hide(gripper_bodies(self.u))  # (before the camera: left alone by it)
        camera = HandCamera(self.u, uid) if self.n_envs == 1 else _BatchedCamera(self.u, uid)
        bar = _Bar(N, f"collect {c.target}", progress)
        i, episode, failures = 0, -1, 0
        spec_, q_seed = None, None
        pending = None  # the picture being rendered: its rows and parameters
        first_seconds = None
        t0 = time.perf_counter()

        def finish(p) -> None:
            nonlocal i, first_seconds
            rgb, depth = camera.result()
            if first_seconds is None:  # the renderer's one-off start-up (its BRDF table) is in the first picture
                first_seconds = time.perf_counter() - t0
            rows, labs, prevs, mount, light, background, ep, point = p
            n = len(rows)
            sl = slice(i, i + n)
            cols["images"][sl] = rgb[:n]
            cols["depth"][sl] = depth[:n]
            cols["labels"][sl] = labs
            cols["prev_actions"][sl] = prevs
            cols["error"][sl] = [err for err, _true in rows]
            cols["gripper_pose"][sl] = [np.concatenate([true.p, true.q]) for _err, true in rows]
            cols["target_point"][sl] = point
            cols["camera_mount"][sl] = mount
            cols["light"][sl] = light
            cols["background"][sl] = background
            cols["episode"][sl] = ep
            i += n
            bar.update(n)

        try:
            while True:
                taken = i + (len(pending[0]) if pending else 0)
                if taken >= N:
                    break
                if spec_ is None or taken // c.chunk != episode:
                    if pending:  # the reset moves the scene: the picture in flight first
                        finish(pending)
                        pending = None
                    episode = taken // c.chunk
                    spec_, q = self._kitchen(episode)
                    q_seed = q.copy()
                qs, rows = [], []
                for _ in range(min(self.n_envs, N - taken)):
                    sol, err, true = self._pose(spec_, kin, q_seed)
                    if sol is None:
                        failures += 1
                        if failures > 50 * N:
                            raise RuntimeError(f"no IK solution round the {c.target} ({failures} tries)")
                        continue
                    q_seed = sol
                    qs.append(sol)
                    rows.append((err, true))
                if pending:
                    finish(pending)
                    pending = None
                if not qs:
                    continue
                background, light = self._appearance()
                mount = self._camera_mount()
                qt = torch.tensor(np.array(qs + [qs[-1]] * (self.n_envs - len(qs)), np.float32))
                self.u.agent.robot.set_qpos(qt)
                if c.target == "button" and c.pressed_button:  # pushed in at the contact, as the live loop sees it
                    self._press_button([err for err, _ in rows])
                camera.submit()
                labs = [label(err, c.tolerance) for err, _ in rows]
                prevs = [self._previous(err, lab) for (err, _), lab in zip(rows, labs, strict=True)]
                pending = (rows, labs, prevs, mount, light, background, episode, spec_.point)
            if pending:
                finish(pending)
        finally:
            bar.close()
            camera.close()
            CameraCuller.restore(hidden_hand)
            lens.set_fovy(fov0, compute_x=True)
        seconds = time.perf_counter() - t0
        attrs = {"target": c.target, "moves": list(MOVES), "seed": c.seed, "radius": c.radius, "side": c.side,
                 "contact_range": c.contact_range, "pressed_button": c.pressed_button, "tolerance": c.tolerance,
                 "image_size": c.image_size, "fov": round(fov, 4), "randomize_background": c.randomize_background,
                 "randomize_light": c.randomize_light, "randomize_camera": c.randomize_camera,
                 "show_gripper": c.show_gripper, "collect_seconds": round(seconds, 2), "first_picture_seconds": round(first_seconds or 0.0, 2),
                 "ik_failures": failures, "skipped_kitchens": self.skipped_kitchens, "num_envs": self.n_envs}
        return cols, attrs

    def _pose(self, spec_, kin, q_seed):
        """Draw one picture's pose (an offset, the hand turned a little) and solve the arm for it:
        (qpos, error in the approach frame, the gripper's true pose), or (None, None, None)."""
        import sapien

        c = self.config
        offset = self._offset()
        F = spec_.frame.matrix().T  # frame -> world
        tool = spec_.point - F @ offset  # offset = target - tool, in the frame
        nominal = spec_.gripper_pose(tool)
        R = nominal.to_transformation_matrix()[:3, :3] @ _random_rotation(self.rng, c.hand_turn)
        goal = sapien.Pose(p=nominal.p, q=_pose_quat(R))
        sol = kin.solve(goal, q_seed)
        if sol is None:
            return None, None, None
        true = kin.fk(sol)  # the "motion capture": where the gripper really is
        err = error_in_frame(spec_.tool_point(true), spec_.point, spec_.frame)
        if err[0] < -c.contact_range - 0.001:  # (IK within its tolerance: not deeper than drawn)
            return None, None, None
        return sol, err, true

    def _press_button(self, errors: list[np.ndarray]) -> None:
        """Push the oven's button in as far as finger tips ``-error[0]`` past its face would
        (from ``BUTTON_TOUCH`` on, up to its travel): the picture at the contact shows it pressed."""
        import torch

        oven = self.u.oven
        m = self.u.mechanics
        q = oven.get_qpos().clone()
        travel = float(m.spec.button_travel)
        for k in range(q.shape[0]):
            err = errors[min(k, len(errors) - 1)]
            q[k, m.button_idx] = float(np.clip(-err[0] - BUTTON_TOUCH, 0.0, travel))
        oven.set_qpos(torch.as_tensor(q))

    def _previous(self, err: np.ndarray, lab: int) -> int:
        """The previous move a_{t-1} shown with a picture: most often the move the rule made one
        step before (from a nearby pose), else any move (a disturbance, the network's own slip)."""
        if self.rng.random() < 0.6:
            return int(label(err + self.rng.normal(0.0, 0.003, 3), self.config.tolerance))
        return int(self.rng.integers(len(MOVES)))


class HandCamera:
    """The gripper camera for collection on the CPU: the same pictures as
    :func:`sim.robot.cameras.capture` (the same textures, the same culling of the robot's links),
    cheaper per picture. The links' visibility is changed only where the view needs it (the set
    hidden stays the same from one picture to the next here: toggling it costs the renderer),
    the test runs vectorised, the textures are read straight from SAPIEN (no torch), and
    :meth:`submit` returns while the renderer draws (:meth:`result` waits)."""

    def __init__(self, env, uid: str) -> None:
        from sim.robot.cameras import robot_culler

        self.env = env
        sensor = env._sensors[uid]
        self.size = (sensor.config.width, sensor.config.height)
        self.render_camera = sensor.camera._render_cameras[0]
        culler = robot_culler(env)
        self.entities = [e for e, _b, _c, _r in culler.links]
        self.bodies = [b for _e, b, _c, _r in culler.links]
        self.centres = np.array([np.append(cc, 1.0) for _e, _b, cc, _r in culler.links])  # (n, 4) link frame
        self.radii = np.array([r for _e, _b, _c, r in culler.links])
        self.managed = np.array([b.visibility != 0.0 for b in self.bodies])  # hidden by others: left alone
        self.shown = self.managed.copy()
        K = np.asarray(self.render_camera.get_intrinsic_matrix(), np.float64)
        w, h = self.size
        fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
        planes = np.array([[fx, 0.0, cx], [-fx, 0.0, w - cx], [0.0, fy, cy], [0.0, -fy, h - cy]])
        self.planes = planes / np.linalg.norm(planes, axis=1, keepdims=True)

    def submit(self) -> None:
        self.env.scene.update_render(update_sensors=True, update_human_render_cameras=False)
        E = np.asarray(self.render_camera.get_extrinsic_matrix(), np.float64)  # world -> camera (OpenCV)
        T = np.stack([e.pose.to_transformation_matrix() for e in self.entities])  # (n, 4, 4)
        world = np.einsum("nij,nj->ni", T, self.centres)[:, :3]
        c = world @ E[:3, :3].T + E[:3, 3]
        r = self.radii
        outside = (c[:, 2] < -r) | np.any(c @ self.planes.T < -r[:, None], axis=1)
        show = self.managed & ~outside
        for k in np.flatnonzero(show != self.shown):
            self.bodies[k].visibility = 1.0 if show[k] else 0.0
        self.shown = show
        self.render_camera.take_picture()

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        """(rgb (1, S, S, 3) uint8, depth (1, S, S) uint16 mm) of the last :meth:`submit`, as
        :func:`~sim.robot.cameras.capture` gives them (depth clipped at 0)."""
        rgb = self.render_camera.get_picture("Color")[None, ..., :3]
        z = self.render_camera.get_picture("PositionSegmentation")[None, ..., 2]  # int16 mm, -z in front
        depth = np.clip(-z.astype(np.int32), 0, None).astype(np.uint16)
        return rgb, depth

    def close(self) -> None:
        for k in np.flatnonzero(self.managed & ~self.shown):
            self.bodies[k].visibility = 1.0
        self.shown = self.managed.copy()


class _BatchedCamera:
    """The gripper cameras of several kitchens at once (ManiSkill's GPU backend): :func:`capture`."""

    def __init__(self, env, uid: str) -> None:
        self.env, self.uid, self.obs = env, uid, None

    def submit(self) -> None:
        from sim.robot.cameras import capture

        self.obs, _ = capture(self.env, self.uid, depth=True, cull=False)

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        rgb = self.obs["rgb"].cpu().numpy()
        depth = np.clip(self.obs["depth"][..., 0].cpu().numpy(), 0, None).astype(np.uint16)
        return rgb, depth

    def close(self) -> None:
        self.obs = None


#: the gripper's finger joints' range (m; Fetch's URDF): a finger target beyond it (CLOSED
#: squeezes past 0) holds the fingers at its end
FINGER_RANGE = (0.0, 0.05)


def finger_opening(target: float) -> float:
    """Where the fingers stand, held at ``target`` with nothing between them: the opening the
    pictures must show, the one the skill holds while the loop runs (a grasp's OPEN, the
    press's CLOSED). Measured: pictures with the fingers at 4.5 cm where the grasps hold them at
    5 cm taught the bottle's network a grasp point 1.8 mm (camera field 0.8 rad) to 3.5 mm
    (1.3 rad) too low in the kitchen; at the same opening its decision was centred to 0.5 mm."""
    return float(np.clip(target, *FINGER_RANGE))


def draw_offset(rng, c: CollectConfig) -> np.ndarray:
    """A labelled picture's error ``target - working point`` (forward, up, left) in the approach
    frame: the working point *short of* the target (forward error > 0: in front of the button,
    not through the oven's panel), within ``c.side`` sideways and ``c.radius`` forward. A share
    ``aligned_fraction`` on the approach line (sideways within 1.3 times the tolerance: "go" and
    its edge), ``near_fraction`` in the half ball of ``radius / 3`` in front of the target,
    ``contact_fraction`` at the contact (from 2 mm short of the target to ``contact_range``
    into it, where the loop must keep saying go until the arm feels the contact), the rest
    uniform in the cylinder (the region the servo moves through: sideways corrections at the
    start's distance, then forward along the axis)."""
    draw = rng.random()
    if draw < c.aligned_fraction:
        side = rng.uniform(-1.3 * c.tolerance, 1.3 * c.tolerance, 2)
        return np.array([rng.uniform(0.002, c.radius), side[0], side[1]])
    draw -= c.aligned_fraction
    if draw < c.contact_fraction:
        side = rng.uniform(-1.3 * c.tolerance, 1.3 * c.tolerance, 2) * (1.0 if rng.random() < 0.8 else 3.0)
        return np.array([rng.uniform(-c.contact_range, 0.002), side[0], side[1]])
    draw -= c.contact_fraction
    if draw < c.near_fraction:
        while True:
            v = rng.uniform(-1, 1, 3)
            if np.linalg.norm(v) <= 1:
                break
        v = v * c.radius / 3
        v[0] = max(abs(v[0]), 0.002)
        return v
    while True:
        s = rng.uniform(-1, 1, 2)
        if np.linalg.norm(s) <= 1:
            break
    return np.array([rng.uniform(0.002, c.radius), *(s * c.side)])


#: m from a place's stance an object can be grasped from (the cup: 0.8-0.9 m); beyond, the
#: collector stands as the skills' stances do (:func:`sim.skills.stance.candidate_stances`)
REACH_FROM_PLACE = 1.0
NEARER = 0.08  # m a stance may step towards the furniture (stance.TOWARDS)


def stance_near(place, target_xy) -> np.ndarray:
    """The place's stance (x, y, yaw) if ``target_xy`` is within :data:`REACH_FROM_PLACE` of it;
    else the stance along the furniture opposite the target (up to ``MAX_ALONG``), a step nearer
    (the bottle stands 1.3 m from the counter's place, far along it: no IK solution there)."""
    from sim.skills.stance import MAX_ALONG

    x, y, yaw = (float(v) for v in place)
    tx, ty = float(target_xy[0]), float(target_xy[1])
    if math.hypot(tx - x, ty - y) <= REACH_FROM_PLACE:
        return np.array([x, y, yaw])
    c, s = math.cos(yaw), math.sin(yaw)
    along = max(-MAX_ALONG, min(MAX_ALONG, (tx - x) * -s + (ty - y) * c))
    return np.array([x - along * s + NEARER * c, y + along * c + NEARER * s, yaw])


def _place(target: str) -> str:
    from sim.end_to_end.targets import PLACE

    return PLACE[target]


def collect(config: CollectConfig, out, command: str = "", progress: bool = True, env=None) -> dict:
    """Collect and write ``out``; returns the attributes written (with the timing)."""
    from sim.end_to_end.dataset import write

    collector = Collector(config, env=env)
    try:
        cols, attrs = collector.run(progress=progress)
    finally:
        collector.close()
    attrs.update({"command": command, "commit": commit(), "created": time.strftime("%Y-%m-%dT%H:%M:%S")})
    write(out, cols, attrs)
    counts = np.bincount(cols["labels"], minlength=len(MOVES))
    attrs["label_counts"] = dict(zip(MOVES, counts.tolist(), strict=True))
    return attrs


def commit() -> str:
    """The repository's HEAD commit (with ``+dirty`` if sim/end_to_end has local changes), or ''."""
    import subprocess
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    try:
        head = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=root, capture_output=True, text=True,
                              timeout=5).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "sim/end_to_end"], cwd=root, capture_output=True,
                               text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""
    return head + ("+dirty" if dirty and head else "")
