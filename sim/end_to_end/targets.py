"""The shipped targets of the end-to-end layer: where each is, how the gripper comes at it.

A :class:`TargetSpec` says, for one kitchen (ground truth: data collection and scoring), the
target point, the approach frame (:class:`~sim.end_to_end.labels.ApproachFrame`), the base pose
the robot works from, how far ahead of ``gripper_link``'s origin the working point of the hand
lies (``reach``) and the finger target. The approaches are those of the skills: the press's
closed finger tips along the button's axis (:mod:`sim.skills.press`); the side grasp of the cup
and the bottle, tilted down; the top grasp of the pen (:mod:`sim.skills.grasping`), the fingers closing across it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sapien

from sim.end_to_end.labels import ApproachFrame
from sim.env.agent import HAND_CAMERA_FOV
from sim.skills.poses import CLOSED, GRASP_OFFSET, OPEN, SIDE_PITCH, look_pose, pitched, top_grasp_up

TARGETS = ("button", "cup", "bottle", "pen")
PRESS_REACH = 0.035  # m from gripper_link's origin to the closed finger tips (Press.finger_reach)
#: a grasp target's reach depth (mm, :class:`~sim.end_to_end.servo.Servo`'s ``reach_depth``): the
#: gripper camera's median depth over the picture's centre with the pads at the grasp point
#: (the cup's data, kejia collect cup --seed 0: 110 mm at 0 +- 2 mm forward error, 112 mm at
#: 2-6 mm short; in the kitchen, from 4 offsets 3.5-4.5 cm in front and up to 3 cm off the axis,
#: the loop stopped 0.8 cm short to 0.8 cm past the grasp point, within 0.5 cm sideways)
#: The bottle: 59.5 mm at 0 +- 2 mm, 62 mm at 2-6 mm short (kejia collect bottle --seed 0); in
#: the kitchen from the same 4 offsets 4/4 reached within 0.4 cm forward, the pads 0.9-1.5 cm
#: low (its side looks the same a little up or down), the fingers closed on it
#: Re-measured at the grasps' 1.3 rad field (the same central patch, a wider view round it):
#: the cup 110 mm at 0 +- 2 mm, 112 mm at 2-6 mm short; the bottle 62 and 64 mm (kejia collect
#: cup / bottle --seed 0): the depths are the same along the camera's axis
REACH_DEPTH = {"cup": 112.0, "bottle": 62.0}
#: the gripper camera's field of view (rad, vertical) the end-to-end pictures of each target are
#: taken with (the weights keep it: ``meta["fov"]``; the small gripper camera renders at it, the
#: wide camera's picture cropped, on a robot). The grasps see both fingers whole and the object
#: between them at 1.3 rad; at the main camera's 0.8 only the finger tips show, at the corners.
#: Measured on the bottle (7 kitchens x 10 starts within 5 cm, the camera's mount moved up to
#: 3 deg and 4 mm per axis, 3000 pictures each): within 2 mm 58/70 at 1.3 rad, 34/70 at 0.8
#: (within 5 mm 70/70 both). The press keeps the main camera's field.
FIELD_OF_VIEW = {"button": HAND_CAMERA_FOV, "cup": 1.3, "bottle": 1.3, "pen": 1.3}
#: the kitchen's place each target is worked at
PLACE = {"button": "counter", "cup": "table", "bottle": "counter", "pen": "table"}


@dataclass(frozen=True)
class TargetSpec:
    name: str
    point: np.ndarray  # world point the hand's working point should reach
    frame: ApproachFrame
    base: tuple[float, float, float]
    reach: float
    finger: float

    def gripper_pose(self, tool_point) -> sapien.Pose:
        """The nominal gripper_link pose with its working point at ``tool_point``."""
        p = np.asarray(tool_point, float) - self.frame.forward * self.reach
        return look_pose(p, self.frame.forward, up=self.frame.up)

    def tool_point(self, gripper: sapien.Pose) -> np.ndarray:
        """The hand's working point for a gripper_link pose (``reach`` along its x axis)."""
        R = gripper.to_transformation_matrix()[:3, :3]
        return np.asarray(gripper.p, float) + R[:, 0] * self.reach


def spec(env, name: str, base=None) -> TargetSpec:
    """Target ``name`` in the kitchen ``env`` (unwrapped) as the simulator has it now."""
    from sim.perception import TEMPLATES

    if name not in TARGETS:
        raise ValueError(f"unknown target {name!r} (targets: {', '.join(TARGETS)})")
    base = tuple(env.layout.places[PLACE[name]]) if base is None else tuple(base)
    if name == "button":
        g = env.oven_geom
        button = env.oven_world_point(g.button_point())
        out = env.oven_world_point(g.button_point() + np.array([1.0, 0.0, 0.0])) - button
        out = out / np.linalg.norm(out)
        return TargetSpec(name, button, ApproachFrame.of(-out), base, PRESS_REACH, CLOSED)
    pos = env.objects[name].pose.p[0].cpu().numpy().astype(float)
    a = np.array([pos[0] - base[0], pos[1] - base[1], 0.0])
    a /= np.linalg.norm(a)
    t = TEMPLATES.get(name)
    height = t.height if t else 0.09
    if name in ("cup", "bottle"):  # the side grasp (Grasp.script)
        point = np.array([pos[0], pos[1], pos[2] - height / 2 + min(0.6 * height, 0.07)])
        return TargetSpec(name, point, ApproachFrame.of(pitched(a, SIDE_PITCH)), base, GRASP_OFFSET, OPEN)
    # the pen: from above, the hand's top along the pen (the fingers close across it), away from the robot
    from sim.env.props import long_axis

    up = top_grasp_up(a, long_axis(env, name))
    return TargetSpec(name, pos, ApproachFrame.of([0.0, 0.0, -1.0], up_hint=up), base, GRASP_OFFSET, OPEN)
