"""Perception against ground truth over randomised scenes (used by ``bench/perception.py`` and
``tests/sim/test_perception_accuracy.py``).

For each seed: reset the env (its :class:`sim.env.params.Randomization`: poses, colours, lights,
camera mounts), then stage a scene state drawn from the seed (:func:`draw_scene`: the cup on
the table, on the counter or inside the oven; the door closed or open at an angle; the display
idle / heating / done; the pen and the box on the table or on the counter; the bottle on
the counter, in view or not, or on the table; the robot at its places with a little pose
noise and its torso at a random height). A :class:`sim.world.SapienWorld` whose prior is the
popcorn instance's initial state (what the user said, now partly wrong) looks as the skills do:
at the table from the table's place, at the oven from the counter's place. Its world state is
compared fluent by fluent with the truth computed from the simulator (actor poses, the oven's
joints and logic); detected objects' positions, the oven's pose and yaw and the door angle are
compared with the actors' poses and the joint.

Ground truth is read here only: nothing of it reaches perception or the world's memory.

A fluent the head camera cannot observe in a scene is left out of that scene's score and
counted: ``in(cup,oven)`` with the cup behind the closed door while the display is idle (the
robot knows it only from its own ``put_in``).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field

import numpy as np
import sapien
import torch

from sim.env.props import LONG_AXIS, long_axis

OBJECTS = ("cup", "bottle", "pen", "box")
PLACES = ("table", "counter")
DISPLAYS = ("idle", "heating", "done")

#: the popcorn instance's initial state (domains/instances/popcorn.lp), the world's prior
PRIOR = ("robot_at(table)", "on(cup,table)", "outagent(cup)", "on(bottle,counter)", "outagent(bottle)",
         "on(pen,table)", "outagent(pen)", "on(box,table)", "outagent(box)", "door_close(oven)")

# resting heights of the objects' actor origins above the surface they stand on
_REST = {"cup": 0.045, "pen": 0.006, "box": 0.025, "bottle": 0.100}
# geometric centre of each object above its actor origin
_CENTRE_DZ = {"cup": 0.0, "pen": 0.0, "box": 0.0, "bottle": 0.0}


@dataclass
class Scene:
    """A scene state drawn from a seed (what :func:`stage` puts into the env)."""

    seed: int
    cup: str  # "table" | "counter" | "oven"
    door: float  # door angle (rad), 0 closed
    display: str  # "idle" | "heating" | "done"
    pen: str  # "table" | "counter"
    box: str
    bottle: str  # "counter" (nominal, out of the oven view) | "counter_view" | "table"
    torso: float
    base_noise: tuple[float, float, float] = (0.0, 0.0, 0.0)
    xy: dict = field(default_factory=dict)  # object -> (x, y) where staged off its reset pose


def draw_scene(seed: int) -> Scene:
    """A scene state for ``seed``; the fluents take both values often: the cup is in the oven in
    ~40 % of scenes (then the door is closed in 65 % of those, the display idle, heating or
    done), else on the table or the counter with the door open in 55 % of scenes."""
    rng = np.random.default_rng(1_000_003 + seed)
    cup = str(rng.choice(["table", "counter", "oven"], p=[0.35, 0.25, 0.40]))
    if cup == "oven":
        closed = rng.random() < 0.65
    else:
        closed = rng.random() < 0.45
    door = 0.0 if closed else float(rng.uniform(0.15, 1.7))
    display = str(rng.choice(DISPLAYS)) if (cup == "oven" and closed) else "idle"
    # (no "gone": SapienWorld believes an object it sees nowhere on the place it saw longest ago,
    # a search the planner carries out, so "nowhere" is not a belief it reports)
    pen = str(rng.choice(["table", "counter"], p=[0.7, 0.3]))
    box = str(rng.choice(["table", "counter"], p=[0.7, 0.3]))
    # (its nominal spot is out of the oven view: there it is scored only where a look shows it)
    bottle = str(rng.choice(["counter", "counter_view", "table"], p=[0.45, 0.35, 0.2]))
    torso = float(rng.uniform(0.2, 0.35))
    noise = (float(rng.uniform(-0.03, 0.03)), float(rng.uniform(-0.03, 0.03)), float(rng.uniform(-0.05, 0.05)))
    return Scene(seed=seed, cup=cup, door=door, display=display, pen=pen, box=box, bottle=bottle, torso=torso,
                 base_noise=noise)


def _counter_spots(env, rng, n: int) -> list[np.ndarray]:
    """Free spots on the counter left of the oven (seen from the counter's place)."""
    L = env.layout
    oven = env.oven.pose.sp.p
    spots: list[np.ndarray] = []
    cy = L.counter_center[1]
    for _ in range(n):
        for _attempt in range(200):
            p = np.array([rng.uniform(oven[0] - 0.55, oven[0] - 0.35), rng.uniform(cy - 0.18, cy + 0.15)])
            if all(np.linalg.norm(p - q) >= 0.11 for q in spots):
                break
        spots.append(p)
    return spots


def stage(env, scene: Scene) -> None:
    """Put the env (reset with ``scene.seed``) into the scene's state; no physics step."""
    rng = np.random.default_rng(2_000_003 + scene.seed)
    L = env.layout
    ch = L.counter_size[2]
    th = L.table_size[2]
    on_counter = [o for o in ("cup", "pen", "box") if getattr(scene, o) == "counter"]
    if scene.bottle == "counter_view":
        on_counter.append("bottle")
    spots = dict(zip(on_counter, _counter_spots(env, rng, len(on_counter)), strict=True))
    table_xy = {o: env.objects[o].pose.sp.p[:2].copy() for o in ("cup", "pen", "box")}
    if scene.bottle == "table":  # a free spot on the table
        for _attempt in range(200):
            p = np.array([L.table_center[0] + rng.uniform(-0.35, 0.35), L.table_center[1] + rng.uniform(-0.2, 0.1)])
            if all(np.linalg.norm(p - q) >= 0.13 for q in table_xy.values()):
                break
        table_xy["bottle"] = p
    for obj in OBJECTS:
        where = scene.cup if obj == "cup" else ("counter" if scene.bottle == "counter_view" else scene.bottle) \
            if obj == "bottle" else getattr(scene, obj)
        actor = env.objects[obj]
        q = actor.pose.sp.q
        if obj == "cup" and where == "oven":
            g = env.oven_geom
            c = (g.cavity_lo + g.cavity_hi) / 2
            c[0] += rng.uniform(-0.04, 0.04)
            c[1] += rng.uniform(-0.06, 0.06)
            c[2] = g.cavity_lo[2] + _REST["cup"] + 0.001
            p = env.oven_world_point(c)
        elif where == "counter" and obj in spots:
            p = [*spots[obj], ch + _REST[obj] + 0.001]
        elif where == "counter":  # the bottle where reset put it (resting on the counter)
            p = [*actor.pose.sp.p[:2], ch + _REST[obj] + 0.001]
        else:
            p = [*table_xy[obj], th + _REST[obj] + 0.001]
        scene.xy[obj] = (float(p[0]), float(p[1]))
        actor.set_pose(sapien.Pose(p=[float(v) for v in p], q=q))
    # the oven: door, display (its logic's state), the corn
    m = env.mechanics
    qpos = np.zeros(2, np.float32)
    qpos[m.door_idx] = scene.door
    env.oven.set_qpos(torch.tensor(qpos[None]))
    m.heating[:] = scene.display == "heating"
    m.done[:] = scene.display == "done"
    m.cooked[:] = scene.display == "done"
    env._shown = None
    env._draw_state()


def place_robot(world, place: str, scene: Scene, target) -> None:
    """Stand the robot at ``place`` (with the scene's pose noise), arm tucked, and point the head
    at ``target`` as the skills do (:meth:`SapienWorld.look_at`); no physics step."""
    from sim.env.agent import Q_HEAD, Q_TORSO, qpos_from

    env = world.env
    p = world.places[place]
    bx, by, byaw = p.x, p.y, p.theta
    nx, ny, nyaw = scene.base_noise
    q = qpos_from(base=(bx + nx, by + ny, byaw + nyaw), torso=scene.torso)
    for _ in range(3):  # the head's links move with the pan: iterate the look-at
        env.agent.robot.set_qpos(torch.tensor(q[None], dtype=torch.float32))
        world.robot.look_at(target)
        q[Q_HEAD] = world.robot.ctl.head
    q[Q_TORSO] = scene.torso
    env.agent.robot.set_qpos(torch.tensor(q[None], dtype=torch.float32))
    world.robot.ctl.head = q[Q_HEAD].copy()
    world.robot.ctl.torso = scene.torso
    world.step()  # one control step: the odometry (and the localiser) see the robot's move


def truth(env, world) -> dict[str, bool]:
    """Every observable fluent of the kitchen domain, from the simulator's state."""
    L = env.layout
    m = env.mechanics
    out: dict[str, bool] = {}
    regions = {r.name: r for r in world.kitchen.surfaces}
    held = world.robot.holding()
    for obj in OBJECTS:
        p = env.objects[obj].pose.sp.p
        bottom = p[2] - _REST[obj]
        inside = m.contains(p)
        for place in PLACES:
            r = regions[place]
            out[f"on({obj},{place})"] = bool(not inside and r.x[0] <= p[0] <= r.x[1] and r.y[0] <= p[1] <= r.y[1]
                                             and abs(bottom - r.height) < 0.02)
        out[f"in({obj},oven)"] = bool(inside)
        out[f"inagent({obj})"] = held == obj
        out[f"outagent({obj})"] = held != obj
    angle = float(m.door_angle[0])
    out["door_open(oven)"] = angle >= env.oven_spec.closed_angle
    out["door_close(oven)"] = angle < env.oven_spec.closed_angle
    out["heating(oven)"] = bool(m.heating[0])
    out["cooked(corn)"] = bool(m.cooked[0])
    x, y, _ = (float(v) for v in env.agent.robot.get_qpos()[0, :3])
    near = min(L.places, key=lambda k: math.hypot(L.places[k][0] - x, L.places[k][1] - y))
    for place in PLACES:
        out[f"robot_at({place})"] = place == near
    return out


#: pixels of an object in a look below which it counts as out of sight
MIN_VISIBLE_PIXELS = 20


def unobservable(env, scene: Scene, gt: dict[str, bool], visible: dict[str, int]) -> set[str]:
    """Fluents that no look of this scene could observe (left out of its score): where an object
    is, when it stands somewhere but neither look shows it (out of view, hidden by the door or
    the oven's walls; judged from the camera's segmentation) -- except the cup in the oven while
    the closed oven heats or shows "done" (the display tells: the oven heats only with it inside)."""
    out: set[str] = set()
    closed = scene.door < env.oven_spec.closed_angle
    for obj in OBJECTS:
        somewhere = any(gt[f"on({obj},{p})"] for p in PLACES) or gt[f"in({obj},oven)"]
        if not somewhere or visible[obj] >= MIN_VISIBLE_PIXELS:
            continue
        if obj == "cup" and gt["in(cup,oven)"] and closed and scene.display != "idle":
            continue
        out |= {f"on({obj},{p})" for p in PLACES} | {f"in({obj},oven)"}
    return out


@dataclass
class SceneResult:
    seed: int
    scene: dict
    wrong: dict  # fluent -> (truth, perceived)
    skipped: list
    position_error: dict  # object -> horizontal error (m) of its last detection in this scene
    height_error: dict  # object -> vertical error (m) of the detected centre
    oven_error: float | None  # horizontal error of the oven's centre (m)
    yaw_error: float | None  # rad
    door_error: float | None  # rad, where the door's angle was measured
    door_truth: float
    display_seen: str | None
    looks_s: list
    misclassified: list  # detections whose category is another object nearer to them
    truth: dict  # fluent -> its true value
    visible: dict  # object -> its pixels in the two looks (ground truth, from the segmentation)
    #: object -> the angle (rad, 0 to pi/2) between its long axis as detected and its true one
    #: (the pen lying down: Detection.axis; a top grasp closes the fingers across it)
    axis_error: dict = field(default_factory=dict)


def evaluate_scene(env, seed: int, prior=PRIOR) -> SceneResult:
    """Reset with ``seed``, stage its scene, look at the table and at the oven, score."""
    from kejia_bt.planning.state import WorldState
    from sim.world import SapienWorld

    world = SapienWorld.around(env, seed=seed, prior=WorldState.of(list(prior)))
    scene = draw_scene(seed)
    stage(env, scene)
    L = env.layout
    looks = []
    pos_err: dict[str, float] = {}
    axis_err: dict[str, float] = {}
    z_err: dict[str, float] = {}
    misclassified: list = []

    visible: dict[str, int] = {o: 0 for o in OBJECTS}

    def count_visible():  # ground truth: each object's pixels in the picture just taken
        from sim.env.agent import HEAD_CAMERA

        seg = env._sensors[HEAD_CAMERA].get_obs(rgb=False, depth=False, segmentation=True, position=False)
        ids = seg["segmentation"][0, ..., 0].cpu().numpy()
        for o in OBJECTS:
            visible[o] += int((ids == int(env.objects[o].per_scene_id[0])).sum())

    def score_detections():
        for det in world.belief.last_percept.detections:
            if det.category is None:
                continue
            truths = {o: _centre(env, o) for o in OBJECTS}
            nearest = min(truths, key=lambda o: np.linalg.norm(truths[o][:2] - det.position[:2]))
            if nearest != det.category and np.linalg.norm(truths[nearest][:2] - det.position[:2]) < 0.06:
                misclassified.append(f"{nearest} seen as {det.category}")
                continue
            err = float(np.linalg.norm(truths[det.category][:2] - det.position[:2]))
            if err < 0.10:
                pos_err[det.category] = err
                z_err[det.category] = float(abs(truths[det.category][2] - det.position[2]))
                if det.axis is not None and det.category in LONG_AXIS:
                    true_axis = long_axis(env, det.category)
                    cos = abs(float(det.axis[:2] @ true_axis[:2])) / max(float(np.linalg.norm(true_axis[:2])), 1e-9)
                    axis_err[det.category] = math.acos(min(1.0, cos))

    # 1. the table, from its place: the head at the table's middle, as at the start
    tx, ty = L.table_center
    place_robot(world, "table", scene, [tx, ty - 0.12, L.table_size[2]])
    t = time.perf_counter()
    world.look()
    looks.append(time.perf_counter() - t)
    count_visible()
    score_detections()
    # 2. the oven, from the counter's place (the oven skills' look target)
    ox, oy = L.oven_xy
    place_robot(world, "counter", scene, [ox, oy, L.counter_size[2] + 0.15])
    t = time.perf_counter()
    world.look()  # (the belief takes a changed door when two looks in a row read it, as the skills look)
    state = world.look()
    looks.append((time.perf_counter() - t) / 2)
    count_visible()
    score_detections()

    gt = truth(env, world)
    skip = unobservable(env, scene, gt, visible)
    wrong = {f: (v, state.holds(f)) for f, v in gt.items() if f not in skip and state.holds(f) != v}
    oven = world.belief.last_percept.oven
    pose = env.oven.pose.sp
    door = float(env.mechanics.door_angle[0])
    oven_err = yaw_err = door_err = None
    if oven is not None:
        oven_err = float(np.linalg.norm(oven.position - pose.p[:2]))
        yaw_err = float(abs(math.remainder(oven.yaw - pose.rpy[2], 2 * math.pi)))
        if oven.door_angle is not None:
            door_err = float(abs(oven.door_angle - door))
    sc = asdict(scene)
    return SceneResult(seed=seed, scene=sc, wrong={k: list(v) for k, v in wrong.items()}, skipped=sorted(skip),
                       position_error=pos_err, height_error=z_err, oven_error=oven_err, yaw_error=yaw_err,
                       door_error=door_err, door_truth=door,
                       display_seen=oven.display if oven is not None else None, looks_s=looks,
                       misclassified=misclassified, truth=gt, visible=visible, axis_error=axis_err)


def _centre(env, obj: str) -> np.ndarray:
    p = np.asarray(env.objects[obj].pose.sp.p, float).copy()
    p[2] += _CENTRE_DZ[obj]
    return p


def summarise(results: list[SceneResult], fluents: list[str]) -> dict:
    """Per-fluent accuracy (with how often it was true), error medians and p95s."""
    n = len(results)
    per: dict[str, dict] = {}
    for f in fluents:
        scored = [r for r in results if f not in r.skipped]
        right = sum(1 for r in scored if f not in r.wrong)
        true = sum(1 for r in scored if r.truth.get(f, False))
        per[f] = dict(scored=len(scored), right=right, accuracy=right / max(1, len(scored)), true=true)

    def stats(values):
        v = [x for x in values if x is not None]
        if not v:
            return dict(n=0, median=None, p95=None, max=None)
        return dict(n=len(v), median=float(np.median(v)), p95=float(np.percentile(v, 95)), max=float(np.max(v)))

    pos = [e for r in results for e in r.position_error.values()]
    per_obj = {o: stats([r.position_error.get(o) for r in results]) for o in OBJECTS}
    looks = [t for r in results for t in r.looks_s]
    return dict(
        scenes=n,
        fluents=per,
        scenes_all_right=sum(1 for r in results if not r.wrong),
        position_error=stats(pos),
        position_error_by_object=per_obj,
        height_error=stats([e for r in results for e in r.height_error.values()]),
        oven_position_error=stats([r.oven_error for r in results]),
        oven_yaw_error=stats([r.yaw_error for r in results]),
        axis_error=stats([e for r in results for e in r.axis_error.values()]),
        axis_found={o: sum(1 for r in results if o in r.axis_error) for o in LONG_AXIS},
        door_angle_error=stats([r.door_error for r in results]),
        oven_found=sum(1 for r in results if r.oven_error is not None),
        misclassified=sum(len(r.misclassified) for r in results),
        look_s=stats(looks),
    )


def run(env, seeds, log=None) -> tuple[list[SceneResult], dict]:
    """Evaluate ``seeds`` on ``env`` (unwrapped); returns the per-scene results and the summary."""
    results = []
    for seed in seeds:
        r = evaluate_scene(env, seed)
        results.append(r)
        if log is not None:
            log(r)
    fluents = list(results[0].truth) if results else []
    return results, summarise(results, fluents)
