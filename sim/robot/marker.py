"""A fiducial marker on the gripper, seen by the head camera: the paper's closed-loop baseline
(Table 2's "closed-loop controlling method of hand-eye calibrated, attaching a marker to the
gripper", Cui et al. 2018).

An ArUco marker (OpenCV's ``cv2.aruco``, 4x4 dictionary, id 7, 5 cm) on a white card rides on
``gripper_link`` (a visual only, moved with the link after every physics step), on top of the
palm and tilted back towards the head. :meth:`GripperMarker.tip_in_camera` finds it in a head
picture and returns where the closed finger tips are in the camera's frame: the marker's centre
at the depth the camera measures there, and the card-to-tip offset (the hand-eye calibration,
here the mount's nominal one) turned by the gripper's orientation. A target seen by the same camera and the tip so found give their difference in
the camera's own frame: an error of the camera's extrinsic (a knocked camera) cancels out of it.
The marker is seen only when nothing is in front of it: the arm's own links can hide it.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import sapien

#: the marker: OpenCV's dictionary, id, and the black square's side (m)
DICTIONARY, MARKER_ID, SIDE = "DICT_4X4_50", 7, 0.05
#: pixels of the texture: the marker, and the white margin round it on the card
_MARKER_PX, _MARGIN_PX = 240, 40
#: where the card sits on gripper_link (x along the fingers, z up): above the palm, 6 cm from
#: the finger tips, its face tilted back 50 degrees from up towards the robot (the head looks at
#: the hand from behind and above)
MOUNT_P = (0.0, 0.0, 0.05)
MOUNT_TILT = math.radians(50)
#: m from gripper_link's origin to the closed finger tips (sim.skills.press.Press.finger_reach)
TIP = (0.035, 0.0, 0.0)


def mount() -> sapien.Pose:
    """The card's pose on gripper_link (its +z out of the marker's face)."""
    half = -MOUNT_TILT / 2  # a rotation about the link's y by -tilt: +z leans to -x (back)
    return sapien.Pose(p=list(MOUNT_P), q=[math.cos(half), 0.0, math.sin(half), 0.0])


def _assets() -> tuple[Path, Path]:
    """The card's texture and its unit quad (OBJ with UVs), made once in the temp folder."""
    import cv2

    folder = Path(tempfile.gettempdir()) / "kejia-gripper-marker"
    folder.mkdir(exist_ok=True)
    png, obj = folder / f"aruco_{MARKER_ID}.png", folder / "card.obj"
    if not png.is_file():
        d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, DICTIONARY))
        img = cv2.aruco.generateImageMarker(d, MARKER_ID, _MARKER_PX, borderBits=1)
        img = cv2.copyMakeBorder(img, *[_MARGIN_PX] * 4, cv2.BORDER_CONSTANT, value=255)
        cv2.imwrite(str(png), cv2.cvtColor(img, cv2.COLOR_GRAY2BGR))  # (RGB: a grey texture renders clear)
    if not obj.is_file():
        obj.write_text("v -0.5 0.5 0\nv 0.5 0.5 0\nv 0.5 -0.5 0\nv -0.5 -0.5 0\n"
                       "vt 0 1\nvt 1 1\nvt 1 0\nvt 0 0\nvn 0 0 1\n"
                       "f 1/1/1 4/4/1 3/3/1\nf 1/1/1 3/3/1 2/2/1\n")
    return png, obj


class GripperMarker:
    """The card on the gripper of ``env``'s robot (see the module), and finding it in a picture."""

    def __init__(self, env) -> None:
        import cv2

        png, obj = _assets()
        material = sapien.render.RenderMaterial(base_color=[1, 1, 1, 1], roughness=0.9)
        material.base_color_texture = sapien.render.RenderTexture2D(str(png))
        card = (_MARKER_PX + 2 * _MARGIN_PX) / _MARKER_PX * SIDE
        shape = sapien.render.RenderShapeTriangleMesh(str(obj), np.array([card, card, 1.0], np.float32), material)
        body = sapien.render.RenderBodyComponent()
        body.attach(shape)
        self.entity = sapien.Entity()
        self.entity.name = "gripper_marker"
        self.entity.add_component(body)
        env.scene.sub_scenes[0].add_entity(self.entity)
        self._link = env.agent.gripper_link
        self._mount = mount()
        self._env = env
        env.substep_hooks["gripper marker"] = self.follow
        self.follow()
        self._tip = np.asarray((self._mount.inv() * sapien.Pose(p=list(TIP))).p, float)  # in the card's frame
        self._mount_rotation = self._mount.to_transformation_matrix()[:3, :3]
        self._detector = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, DICTIONARY)),
                                                 cv2.aruco.DetectorParameters())

    def follow(self) -> None:
        raw = self._link.pose.raw_pose[0].cpu().numpy()
        self.entity.set_pose(sapien.Pose(p=raw[:3], q=raw[3:]) * self._mount)

    def remove(self) -> None:
        self._env.substep_hooks.pop("gripper marker", None)
        self.entity.remove_from_scene()

    def tip_in_camera(self, frame, gripper_rotation) -> np.ndarray | None:
        """Where the finger tips are in ``frame``'s camera frame (OpenCV's: x right, y down, z
        ahead), or None when the marker is not found in its picture. The card's centre is the
        marker's centre pixel at the depth the camera measures there (the median over the inner
        half of the marker); the tips are the calibrated offset from it, turned by the gripper's
        orientation ``gripper_rotation`` (3x3, in the world, from the arm's forward kinematics)
        into the camera's frame by its extrinsic. (The marker's own orientation from its four
        corners, 22-25 pixels apart from 0.8 m, was 1.4-7 degrees off, and its distance by its
        apparent size 1-3 cm short: with the 6 cm from the card to the tips, errors larger than
        the 1 cm button.)"""
        import cv2

        grey = cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2GRAY)
        corners, ids, _ = self._detector.detectMarkers(grey)
        if ids is None or not len(corners):
            return None
        found = [c.reshape(4, 2) for c, i in zip(corners, ids.ravel(), strict=True) if i == MARKER_ID]
        if not found:
            return None
        c = found[0].astype(np.float64)
        u, v = c.mean(axis=0)
        inner = c * 0.5 + np.array([u, v]) * 0.5  # (the corners half-way to the centre)
        x0, y0 = np.floor(inner.min(axis=0)).astype(int)
        x1, y1 = np.ceil(inner.max(axis=0)).astype(int) + 1
        h, w = frame.depth.shape
        patch = frame.depth[max(0, y0):min(h, y1), max(0, x0):min(w, x1)]
        patch = patch[patch > 0]
        if patch.size == 0:
            return None
        z = float(np.median(patch))
        k = frame.intrinsic
        centre = np.array([(u - k[0, 2]) * z / k[0, 0], (v - k[1, 2]) * z / k[1, 1], z])
        card = frame.extrinsic[:, :3] @ np.asarray(gripper_rotation, float) @ self._mount_rotation
        return centre + card @ self._tip
