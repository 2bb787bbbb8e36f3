"""The robot's cameras as it reads them: render one camera alone, the robot's links outside its view hidden.

:func:`capture` renders a single sensor of the env (not every camera of the observation) and
returns its picture and parameters; :class:`CameraCuller` hides the robot's links that cannot
appear in that picture while it renders (exact, and most of a small picture's cost on the CPU).
"""

from __future__ import annotations

import numpy as np


class CameraCuller:
    """Hide the robot's links that lie outside a camera's view while that camera renders.

    CPU rendering (lavapipe) processes every triangle of the scene for each picture, and Fetch's
    visual meshes have ~125k of them (the base alone 30k, the torso 22k) against ~7k for the whole
    kitchen: that is most of a small picture's cost (measured: a 64x64 gripper picture 23 ms with
    the robot, 13 ms with the links below the head hidden). A link whose bounding sphere lies
    wholly outside the camera's view frustum cannot change a pixel, so hiding it while the
    camera renders is exact (``tests/sim/test_perception_world.py`` compares the pictures).
    """

    def __init__(self, robot_entities, margin: float = 0.02):
        import sapien.render as sr

        self.links = []  # (entity, render body, centre in the link frame, radius)
        for entity in robot_entities:
            body = entity.find_component_by_type(sr.RenderBodyComponent)
            if body is None:
                continue
            pts = []
            for shape in body.render_shapes:
                local = shape.local_pose.to_transformation_matrix()
                scale = np.asarray(getattr(shape, "scale", (1.0, 1.0, 1.0)), float)
                for part in getattr(shape, "parts", []):
                    v = np.asarray(part.get_vertices(), float) * scale
                    if len(v):
                        pts.append(v @ local[:3, :3].T + local[:3, 3])
            if not pts:
                continue
            p = np.concatenate(pts)
            centre = 0.5 * (p.min(axis=0) + p.max(axis=0))
            radius = float(np.linalg.norm(p - centre, axis=1).max()) + margin
            self.links.append((entity, body, centre, radius))

    def hide_outside(self, intrinsic: np.ndarray, extrinsic: np.ndarray, size: tuple[int, int]) -> list:
        """Hide the links outside the view of a camera (OpenCV intrinsic, world -> camera
        extrinsic, picture (width, height)); returns what to give :meth:`restore`."""
        w, h = size
        fx, fy, cx, cy = intrinsic[0, 0], intrinsic[1, 1], intrinsic[0, 2], intrinsic[1, 2]
        # inward normals of the four side planes of the frustum (camera frame, z forward)
        planes = np.array([[fx, 0.0, cx], [-fx, 0.0, w - cx], [0.0, fy, cy], [0.0, -fy, h - cy]])
        planes /= np.linalg.norm(planes, axis=1, keepdims=True)
        R, t = extrinsic[:3, :3], extrinsic[:3, 3]
        hidden = []
        for entity, body, centre, radius in self.links:
            if body.visibility == 0.0:
                continue
            c = R @ (entity.pose.to_transformation_matrix() @ np.append(centre, 1.0))[:3] + t
            if c[2] < -radius or np.any(planes @ c < -radius):
                body.visibility = 0.0
                hidden.append(body)
        return hidden

    @staticmethod
    def restore(hidden: list) -> None:
        for body in hidden:
            body.visibility = 1.0


def robot_culler(env) -> CameraCuller:
    """The :class:`CameraCuller` of ``env``'s robot, made on first use and kept on the env."""
    culler = getattr(env, "_kejia_culler", None)
    if culler is None:
        culler = env._kejia_culler = CameraCuller([link._objs[0].entity for link in env.agent.robot.links])
    return culler


def gripper_bodies(env) -> list:
    """The render bodies of the hand's links (:data:`sim.robot.arm_model.HAND_LINKS`: what "the
    gripper in the field of view" of the gripper camera is) in ``env``."""
    import sapien.render as sr

    from sim.robot.arm_model import HAND_LINKS

    bodies = []
    for link in env.agent.robot.links:
        if link.name in HAND_LINKS:
            body = link._objs[0].entity.find_component_by_type(sr.RenderBodyComponent)
            if body is not None:
                bodies.append(body)
    return bodies


def hide(bodies) -> list:
    """Hide the visible ones of ``bodies``; returns what to give :meth:`CameraCuller.restore`."""
    hidden = [b for b in bodies if b.visibility != 0.0]
    for b in hidden:
        b.visibility = 0.0
    return hidden


def capture(env, uid: str, depth: bool = False, cull: bool = True, without=()) -> tuple[dict, dict]:
    """Render only camera ``uid`` now (the robot's links outside its view hidden meanwhile, and
    the render bodies ``without``: :func:`gripper_bodies` for a camera that does not see the
    hand); returns its observation (``rgb``, and ``depth`` if asked) and its parameters."""
    env.scene.update_render(update_sensors=True, update_human_render_cameras=False)
    cam = env._sensors[uid]
    params = cam.get_params()
    hidden = hide(without)
    if cull:
        hidden += robot_culler(env).hide_outside(params["intrinsic_cv"][0].cpu().numpy().astype(np.float64),
                                                params["extrinsic_cv"][0].cpu().numpy().astype(np.float64),
                                                (cam.config.width, cam.config.height))
    try:
        cam.capture()
        obs = cam.get_obs(rgb=True, depth=depth, segmentation=False, position=False)
    finally:
        CameraCuller.restore(hidden)
    return obs, params
