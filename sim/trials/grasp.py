"""The grasp trial (the paper's Table 1 and Figs. 4-5): Algorithm 3 alone, from a start near a
small object's grasp position, by a method, under a condition, in the kitchen of a seed.

Like the paper's Gazebo test (Section 7.1), it measures the end-to-end layer by itself: the hand
is put at a random start in front of the grasp position (the object's grasp point: the pads'
centre at the skills' grasp height), the loop runs to its stop (the gripper camera sees the
object at its reach depth, or the arm feels the contact), and the hand's working point is
measured against the grasp position by the simulator (the paper's motion capture). The
distance graded is the *sideways* one, across the approach: the part the network steers (the
loop stops along the approach by depth or contact, not by the network; that error is recorded
beside it as ``forward_mm``). Levels: perfect < 2 mm, good 2-3, not bad 3-4, pass 4-5, fail
> 5 mm (or the loop handed back: its confidence guard fired, or no stop).

One episode is ``attempts`` attempts in one kitchen (the robot at the stance the collector
would take for that object; the object put back and the arm re-placed before each attempt):
a fresh kitchen per attempt would cost more than the attempt. The object is the seed's
(``target = "any"``: the cup, the bottle and the pen in turn by seed) or the one named.

Methods (the weights the loop runs with, :func:`weights_for`):

* ``full``: the shipped weights of the target (every randomisation, the hand in view);
* ``no_background``, ``no_gripper_view``, ``no_camera``: Table 1's ablations, each trained on
  its own data with that factor removed (``kejia collect --no-background --no-light``,
  ``--no-gripper``: the hand hidden from the gripper camera in the data *and* in the trial, as
  if the camera were mounted not to see it, ``--no-camera``);
* ``pretrained``: Fig. 5's, fine-tuned from another target's weights.

``images`` > 0 runs the weights trained on that many pictures instead (Fig. 4's sweep);
``weights`` (a ``.pt`` file, relative to the repository or absolute) runs those instead (a
user's own, trained with ``kejia train``): the method then only names the row.

``control``: ``expected`` (each step moves by the network's expected move: every move's step
weighted by its probability, :class:`~sim.end_to_end.servo.Servo`'s ``soft``) or ``argmax``
(the paper's Algorithm 3: the most likely move's whole step). Measured on the cup (kitchens 0
and 3, 20 attempts each way): argmax stops the sideways corrections as soon as the network
says go, at the edge of its 2.5 mm tolerance, 2-3.5 mm off (2 perfect of 20 with the camera
calibrated, 6 with it moved); the expected move keeps closing the last millimetres (17 and 8).

Conditions: ``camera_moved`` (the gripper camera's mount changed for every attempt, up to 3
degrees and 4 mm per axis: the paper's evaluation) and ``calibrated``.

Start: ``start_m`` > 0 puts the working point exactly that far from the grasp position (in
front of it, in a random direction: Fig. 5); else uniformly within ``start_within_m`` of it,
in front by 5 mm at least and at most ``side_m`` off the approach axis (the trained range).
A start whose open hand touches the object (it moves while the arm settles there: a finger
inside the cup's wall) is drawn again.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from sim.trials.common import kitchen

METHODS = ("full", "no_background", "no_gripper_view", "no_camera", "pretrained")
CONDITIONS = ("camera_moved", "calibrated")
PARAMS = {"target": "any", "attempts": 10, "start_within_m": 0.05, "start_m": 0.0, "side_m": 0.035, "images": 0,
          "control": "expected", "weights": ""}
CONTROLS = ("expected", "argmax")  # (Servo's soft option: the expected move, or the paper's most likely one)
SMALL = ("cup", "bottle", "pen")  # the small objects of Table 1
#: the quality levels by the final sideways distance (mm): upper bounds, then "fail"
LEVELS = (("perfect", 2.0), ("good", 3.0), ("not bad", 4.0), ("pass", 5.0))
FAIL = "fail"
PAPER_WEIGHTS = Path(__file__).resolve().parents[1] / "end_to_end" / "weights" / "paper"
#: the gripper camera's mount changed at evaluation: up to this per axis (the collector's range)
MOUNT_ROT_DEG, MOUNT_POS_M = 3.0, 0.004
SETTLE_TICKS = 30  # control steps for the kitchen's objects to come to rest before the grasp position is taken
START_DRAWS = 30  # starts drawn at most for one attempt (a start whose open hand touches the object is drawn again)
CLEAR_M = 0.002  # m the object may move while the hand settles at its start (more: the hand touched it)
TORSO = 0.3  # the arm skills' torso height (sim.skills.sequence.ArmSkill.torso)


def level(distance_mm: float | None) -> str:
    """The quality level of a final distance (None: the loop did not stop at the target)."""
    if distance_mm is None:
        return FAIL
    for name, bound in LEVELS:
        if distance_mm < bound:
            return name
    return FAIL


def weights_for(target: str, method: str, images: int = 0, weights: str = "") -> Path:
    """The weights file the loop runs with (see the module); it must exist."""
    from sim.end_to_end.network import shipped

    if weights:
        path = Path(weights)
        path = path if path.is_absolute() else Path(__file__).resolve().parents[2] / path
        if not path.is_file():
            raise FileNotFoundError(f"no weights file {weights} (the grasp trial's weights parameter)")
        return path
    if images:
        path = PAPER_WEIGHTS / f"{target}_{method}_{images}.pt"
    elif method == "full":
        path = shipped(target)
    else:
        path = PAPER_WEIGHTS / f"{target}_{method}.pt"
    if not path.is_file():
        raise FileNotFoundError(f"no weights {path.name} for the {target} by {method!r}"
                                f"{f' on {images} pictures' if images else ''} (make them: kejia experiment table1|fig4|fig5 --weights)")
    return path


def draw_start(rng: np.random.Generator, within: float, exactly: float = 0.0, side: float = 0.035) -> np.ndarray:
    """A start's offset ``target - working point`` (forward, up, left) in the approach frame."""
    if exactly > 0:  # on the front half-sphere of that radius, at least a fifth of it ahead
        cos = rng.uniform(0.2, 1.0)
        phi = rng.uniform(-math.pi, math.pi)
        sin = math.sqrt(1.0 - cos * cos)
        return exactly * np.array([cos, sin * math.cos(phi), sin * math.sin(phi)])
    for _ in range(100_000):
        v = rng.uniform([0.005, -side, -side], [within, side, side])
        if np.linalg.norm(v) <= within and math.hypot(v[1], v[2]) <= side:
            return v
    raise ValueError(f"no start within {within} m, 5 mm in front, {side} m off the axis")


def stance(world, target: str, reach_back: float):
    """A base pose the arm reaches the target's grasp from, and the pose ``reach_back`` in front
    of it (as the collector chooses: the place's stance, else along the furniture, else the
    skills' candidates); None if none."""
    import itertools

    from kejia_bt.navigation.geometry import Pose2D
    from sim.end_to_end.collect import stance_near
    from sim.end_to_end.targets import PLACE, spec
    from sim.env.agent import Q_BASE, Q_TORSO
    from sim.skills.stance import candidate_stances

    env = world.env
    place = np.array(env.layout.places[PLACE[target]], float)
    xy = env.objects[target].pose.p[0].cpu().numpy()[:2]
    q = world.robot.qpos()
    q[Q_TORSO] = TORSO
    for base in itertools.chain([stance_near(place, xy)], itertools.islice(candidate_stances(Pose2D(*place), xy), 40)):
        base = np.asarray(base, float)
        s = spec(env, target, base=tuple(base))
        q[Q_BASE] = base
        if all(world.robot.kinematics.solve(s.gripper_pose(s.point - s.frame.forward * back), q) is not None
               for back in (0.0, reach_back)):
            return base
    return None


def grasp_trial(seed: int, method: str, condition: str, target: str = "any", attempts: int = 10,
                start_within_m: float = 0.05, start_m: float = 0.0, side_m: float = 0.035, images: int = 0,
                control: str = "expected", weights: str = "") -> dict:
    """One kitchen's attempts (see the module); the trial's record."""
    from sim.end_to_end.servo import policy_for

    name = SMALL[seed % len(SMALL)] if target == "any" else target
    if name not in SMALL:
        raise ValueError(f"target {target!r}: not one of any, {', '.join(SMALL)}")
    if control not in CONTROLS:
        raise ValueError(f"control {control!r}: not one of {', '.join(CONTROLS)}")
    path = weights_for(name, method, int(images), str(weights))
    policy = policy_for(name, path)
    rng = np.random.default_rng([seed, 11])
    with kitchen(seed) as world:
        reach_back = max(start_within_m, start_m) + 0.01
        at = stand_at_grasp(world, name, reach_back)
        if at is None:
            return {"success": False, "reason": f"no stance reaches the {name}'s grasp and {reach_back * 100:.0f} cm "
                                                f"in front of it", "target": name, "attempts": []}
        base, s, obj, home = at
        rows = [_attempt(world, s, policy, name, method, condition, rng, home, start_within_m, start_m, side_m,
                         control == "expected")
                for _ in range(int(attempts))]
        world_s = round(world.time, 2)
    levels = [r["level"] for r in rows]
    within = sum(v != FAIL for v in levels)
    return {"success": within == len(rows), "reason": "" if within == len(rows) else
            f"{len(rows) - within} of {len(rows)} attempts ended more than 5 mm off or were handed back",
            "target": name, "weights": path.name, "control": control, "images": policy.meta.get("data", {}).get("images"),
            "val_accuracy": policy.meta.get("report", {}).get("val_accuracy"), "shown": _shown(policy.meta),
            "stance": [round(float(v), 3) for v in base],
            "levels": {k: levels.count(k) for k, _ in (*LEVELS, (FAIL, 0))}, "attempts": rows,
            "world_s": world_s}


def _shown(meta: dict) -> int | None:
    """Pictures the weights' training showed (its epochs times its training pictures), or None."""
    report = meta.get("report", {})
    if report.get("epochs") is None or report.get("train_images") is None:
        return None
    return int(report["epochs"]) * int(report["train_images"])


def stand_at_grasp(world, name: str, reach_back: float):
    """A trial's kitchen made ready: the objects come to rest (they are put down a little above
    their surfaces), the robot stands where the arm reaches ``name``'s grasp and ``reach_back``
    in front of it (:func:`stance`); (its base, the target's spec where the object rests now, the
    object, its resting pose (p, q)) or None if no stance reaches it."""
    from sim.end_to_end.targets import spec

    for _ in range(SETTLE_TICKS):
        world.step()
    base = stance(world, name, reach_back)
    if base is None:
        return None
    _stand(world, base)
    s = spec(world.env, name, base=tuple(base))
    obj = world.env.objects[name]
    return base, s, obj, (obj.pose.p[0].cpu().numpy().copy(), obj.pose.q[0].cpu().numpy().copy())


def _stand(world, base) -> None:
    from kejia_bt.navigation.geometry import Pose2D
    from sim.navigation import teleport

    teleport(world, Pose2D(*[float(v) for v in base]))
    world.navigation.reset(Pose2D(*[float(v) for v in base]))
    world.robot.ctl.torso = TORSO


def _attempt(world, s, policy, name, method, condition, rng, home, within, exactly, side, soft) -> dict:
    import sapien

    from sim.end_to_end.labels import error_in_frame
    from sim.end_to_end.servo import Servo, run_alone
    from sim.end_to_end.targets import REACH_DEPTH
    from sim.env.agent import HAND_CAMERA

    robot, env = world.robot, world.env
    mount = sapien.Pose()
    drawn = [0.0, 0.0, 0.0]
    if condition == "camera_moved":
        shift, drawn = rng.uniform(-MOUNT_POS_M, MOUNT_POS_M, 3), rng.uniform(-MOUNT_ROT_DEG, MOUNT_ROT_DEG, 3)
        mount = sapien.Pose(p=shift.tolist())
        mount.rpy = np.radians(drawn).tolist()
    env.set_camera_offset(HAND_CAMERA, mount)
    robot.hand_camera_sees_gripper = method != "no_gripper_view"
    obj = env.objects[name]
    offset, redraws, placed = None, 0, ""
    for _ in range(START_DRAWS):
        offset = draw_start(rng, within, exactly, side)
        placed = place_hand(world, s, offset, obj, home)
        if placed is True:
            break
        redraws += 1
        offset = None
    if offset is None:
        return {"level": FAIL, "distance_mm": None, "redraws": redraws,
                "reason": f"no start of {START_DRAWS} drawn clear of the {name} with an IK solution (the last: {placed})"}
    start = float(np.linalg.norm(offset))
    servo = Servo(name, s.frame.forward, up=s.frame.up, policy=policy, reach_depth=REACH_DEPTH.get(name),
                  max_steps=260, max_travel=start + 0.03, soft=soft)
    result, stage = run_alone(world, servo, ticks=900)
    gripper = env.agent.gripper_link.pose  # the truth (the motion capture)
    g = sapien.Pose(p=gripper.p[0].cpu().numpy(), q=gripper.q[0].cpu().numpy())
    err = error_in_frame(s.tool_point(g), s.point, s.frame)
    record = stage.end_to_end_log[-1] if stage.end_to_end_log else {}
    stopped = result is True and not stage.handed_back
    sideways = float(np.hypot(err[1], err[2])) * 1e3
    why = "" if stopped else (result if isinstance(result, str) else "still running")
    moved = float(np.linalg.norm(obj.pose.p[0].cpu().numpy()[:2] - home[0][:2])) * 1e3
    return {"start_mm": _mm(offset), "start_distance_mm": round(start * 1e3, 1), "redraws": redraws,
            "mount": [*_mm(mount.p), *(round(float(a), 2) for a in drawn)],
            "distance_mm": round(sideways, 2) if stopped else None, "sideways_mm": round(sideways, 2),
            "forward_mm": round(float(err[0]) * 1e3, 1), "error_mm": _mm(err), "level": level(sideways if stopped else None),
            "stop": "reached" if record.get("reached") else "contact" if record.get("contact") else "none",
            "moves": record.get("moves"), "guard": record.get("guard"), "object_moved_mm": round(moved, 1),
            "reason": why}


def place_hand(world, s, offset, obj, home) -> bool | str:
    """The object put back where it rested and the arm at the start of ``offset`` (a teleport:
    the move there is the planner's job), held there with the fingers open, settled; True, or
    why not (no IK solution; the hand touched the object: it moved)."""
    import sapien
    import torch

    from sim.env.agent import Q_ARM, Q_FINGERS, Q_TORSO
    from sim.skills.poses import OPEN

    robot, env = world.robot, world.env
    tool = s.point - s.frame.matrix().T @ offset
    q = robot.ik(s.gripper_pose(tool), q_init=robot.qpos())
    if q is None:
        return "no IK solution"
    q[Q_TORSO] = TORSO
    q[Q_FINGERS] = 0.045
    env.agent.robot.set_qpos(torch.tensor(q[None], dtype=torch.float32))
    obj.set_pose(sapien.Pose(p=home[0].tolist(), q=home[1].tolist()))
    obj.set_linear_velocity(torch.zeros(1, 3))
    obj.set_angular_velocity(torch.zeros(1, 3))
    robot.ctl.arm, robot.ctl.arm_goal, robot.ctl.finger = q[Q_ARM].copy(), q[Q_ARM].copy(), OPEN
    robot.faults.reset_arm(robot.true_qpos()[Q_ARM])
    for _ in range(20):
        world.step()
    moved = float(np.linalg.norm(obj.pose.p[0].cpu().numpy() - home[0]))
    return True if moved < CLEAR_M else "the hand touched the object"


def _mm(v) -> list[float]:
    return [round(float(x) * 1e3, 1) for x in v]
