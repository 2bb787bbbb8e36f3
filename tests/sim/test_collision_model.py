"""The arm's own collision model: sphere covers, the batched checker against a numpy reference on
hand-made scenes (no simulator), and, in the kitchen, its kinematics and its verdicts against
PhysX's ground truth."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba", reason="the sim extra (numba) is not installed")
pytest.importorskip("mani_skill", reason="the sim extra (the robot's URDF) is not installed")


def _box_points(lo, hi) -> np.ndarray:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


@pytest.fixture(scope="module")
def synthetic_arm():
    """Fetch's chain with every arm and hand link a box along its x axis (no simulator)."""
    from sim.robot.arm_model import ARM_LINKS, HAND_LINKS, ArmModel

    hulls = {name: [_box_points([0.0, -0.05, -0.05], [0.2, 0.05, 0.05])] for name in ARM_LINKS}
    hulls.update({name: [_box_points([-0.02, -0.03, -0.03], [0.06, 0.03, 0.03])] for name in HAND_LINKS})
    return ArmModel.from_hulls(hulls)


def test_a_cover_holds_every_point_of_the_hull():
    from sim.robot.arm_model import cover, sample_hull

    rng = np.random.default_rng(0)
    for extent in ((0.23, 0.12, 0.1), (0.12, 0.12, 0.08), (0.06, 0.014, 0.026)):
        points = sample_hull(rng.uniform(-0.5, 0.5, (60, 3)) * extent, n=3000, seed=1)
        spheres = cover(points, pad=0.0)
        inside = (np.linalg.norm(points[:, None] - spheres[None, :, :3], axis=2) <= spheres[None, :, 3] + 1e-9).any(axis=1)
        assert inside.all()
        assert len(spheres) <= 8 and spheres[:, 3].max() < 0.75 * np.linalg.norm(extent)  # tighter than one ball


def test_sphere_and_polytope_gap():
    from sim.robot.arm_model import dop, sphere_polytope_gap

    cube = dop(_box_points([-0.1, -0.1, -0.1], [0.1, 0.1, 0.1]), pad=0.0)
    spheres = np.array([[0.3, 0, 0, 0.1], [0.15, 0, 0, 0.1], [0, 0, 0, 0.01], [0.3, 0.3, 0.3, 0.05]])
    gap = sphere_polytope_gap(spheres, cube)
    assert gap[0] == pytest.approx(0.1) and gap[1] == pytest.approx(-0.05) and gap[2] < -0.1
    assert 0 < gap[3] <= np.linalg.norm([0.2, 0.2, 0.2]) - 0.05 + 1e-9  # a lower bound at a corner


def test_the_batched_checker_agrees_with_the_reference(synthetic_arm):
    from sim.robot.collision_model import ArmCollisionModel, Box, SceneModel

    rng = np.random.default_rng(3)
    boxes = [Box(rng.uniform([-0.2, -0.8, 0.3], [1.0, 0.8, 1.4]), _rotation(rng), rng.uniform(0.02, 0.2, 3), f"b{k}")
             for k in range(8)]
    scene = SceneModel(boxes)
    no_self = np.zeros((10, 18), bool)
    model = ArmCollisionModel(synthetic_arm, scene, [], torso=0.3, finger=0.03, margin=0.02, pairs=no_self)
    qs = rng.uniform(-2.0, 2.0, (400, 7))
    got = model.free(qs)
    want = np.array([_reference_free(synthetic_arm, q, boxes, 0.02) for q in qs])
    assert (got == want).all()
    assert 0.1 < got.mean() < 0.9  # the scene is neither empty nor a wall
    first = model.first_collision(qs)
    assert first == int(np.argmin(got)) and model.all_free(qs[got]) and not model.all_free(qs)
    a, b = qs[got][0], qs[got][1]
    dense = a + (b - a) * (np.arange(1, 101)[:, None] / 100)
    assert model.path_free(a, b, resolution=np.abs(b - a).max() / 100) == bool(model.free(dense).all())


def _rotation(rng) -> np.ndarray:
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


def _reference_free(arm, q, boxes, margin) -> bool:
    c = arm.sphere_centres(q, 0.3, 0.03)
    for b in boxes:
        local = (c[:, :3] - b.centre) @ b.rotation
        d = np.linalg.norm(np.maximum(np.abs(local) - b.half, 0.0), axis=1)
        if (d < c[:, 3] + margin).any():
            return False
    return True


# ---- in the kitchen ---------------------------------------------------------------------------------------
@pytest.mark.sim
def test_in_the_kitchen_the_model_is_fast_conservative_and_agrees_with_physx(kitchen):
    """At the counter with the oven open: the model's forward kinematics is the robot's, the
    tuck pose is free, and on random arm configurations it agrees with PhysX's contacts (the
    simulator's truth) on most, calls almost none free that PhysX finds colliding."""
    from sim.env.agent import Q_ARM, TUCK_ARM
    from sim.navigation import teleport
    from sim.robot.arm_model import ARM_LINKS, HAND_LINKS
    from sim.robot.collision import ArmCollisionChecker
    from sim.scene import collision_scene
    from sim.world import SapienWorld

    world = SapienWorld.around(kitchen, seed=0)
    m = kitchen.mechanics
    door = kitchen.oven.get_qpos().clone()
    door[0, m.door_idx] = 1.4
    kitchen.oven.set_qpos(door)
    teleport(world, world.places["counter"])
    world.robot.ctl.torso = 0.3
    world.robot.look_at(world.kitchen.oven_look_point(None))
    for _ in range(15):
        world.step()
    world.look()
    assert world.belief.oven is not None and world.belief.oven.door_angle > 1.0
    robot = world.robot
    # forward kinematics: the robot's own (pinocchio's) link poses
    kin, arm = robot.kinematics, robot.arm_model
    rng = np.random.default_rng(0)
    for _ in range(3):
        q = robot.qpos()
        q[:3] = 0.0
        q[Q_ARM] = rng.uniform(-1.5, 1.5, 7)
        q[13] = q[14] = 0.03  # (the model opens both fingers alike)
        kin.model.compute_forward_kinematics(q)
        frames = arm.link_frames(q[Q_ARM], q[3], q[13])
        for i, name in enumerate((*ARM_LINKS, *HAND_LINKS)):
            assert np.abs(kin.model.get_link_pose(kin.link_index(name)).to_transformation_matrix() - frames[i]).max() < 1e-6
    scene = collision_scene(world.kitchen, world.belief.oven, world.belief.positions, robot.base_pose())
    assert {"oven door", "oven top", "counter"} <= {b.name for b in scene.boxes}
    model = robot.collision_model(scene, margin=0.0)
    assert model.is_free(TUCK_ARM)
    truth = ArmCollisionChecker(kitchen, margin=0.0)
    lo = np.array([-1.6056, -1.221, -3.14, -2.251, -3.14, -2.16, -3.14])
    hi = np.array([1.6056, 1.518, 3.14, 2.251, 3.14, 2.16, 3.14])
    qs = rng.uniform(lo, hi, (300, 7))
    ours = model.free(qs)
    theirs = np.array([truth.is_free(q) for q in qs])
    assert (ours == theirs).mean() >= 0.85  # (the rest: covers are fat, the model is conservative)
    assert (ours & ~theirs).mean() <= 0.01  # called free where PhysX has contact (perception's error, mm)
