"""kejia collect's gripper camera (HandCamera: links' visibility changed only where needed, the
textures read straight from SAPIEN, the picture drawn while the next pose is solved) gives the
pictures of sim.robot.cameras.capture, and leaves the robot as it found it."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.sim


def test_the_collectors_camera_gives_captures_pictures_and_restores_the_robot():
    from sim.end_to_end.collect import CollectConfig, Collector, HandCamera
    from sim.env.agent import HAND_CAMERA_SMALL
    from sim.robot.cameras import capture

    collector = Collector(CollectConfig(target="button", images=6, chunk=3, seed=3))
    try:
        cols, attrs = collector.run(progress=False)
        assert len(cols["labels"]) == 6 and attrs["first_picture_seconds"] <= attrs["collect_seconds"]
        assert (cols["images"].reshape(6, -1).std(axis=1) > 1).all() and (cols["depth"] > 0).any()
        u = collector.u
        bodies = [link._objs[0].entity for link in u.agent.robot.links]
        import sapien.render as sr

        def visible():
            return [b.find_component_by_type(sr.RenderBodyComponent).visibility
                    for b in bodies if b.find_component_by_type(sr.RenderBodyComponent) is not None]

        before = visible()
        assert all(v == 1.0 for v in before)  # the run gave every link back
        camera = HandCamera(u, HAND_CAMERA_SMALL)
        try:
            for k in range(2):  # the hand where the last picture was, then turned away (other links in view)
                if k == 1:
                    q = u.agent.robot.get_qpos().clone()
                    q[0, 11] += 1.2  # wrist flex: the view swings
                    u.agent.robot.set_qpos(q)
                camera.submit()
                rgb, depth = camera.result()
                obs, _ = capture(u, HAND_CAMERA_SMALL, depth=True)
                assert np.array_equal(rgb, obs["rgb"].cpu().numpy())
                assert np.array_equal(depth, np.clip(obs["depth"][..., 0].cpu().numpy(), 0, None).astype(np.uint16))
        finally:
            camera.close()
        assert visible() == before
    finally:
        collector.close()
