"""``kejia run ... --world sapien --record FILE.mp4``: a video of a run from the kitchen's cameras.

Each frame tiles the overview camera (the whole kitchen) with the robot's head camera and its
gripper camera, under a caption with the world time, the action running and its feedback, and
the last disturbance. Frames are taken every ``every`` ticks (default 2: 10 frames per second of
world time at the 20 Hz control rate, played back at ``fps`` = 10, i.e. in real time). Writing
goes through imageio's ffmpeg (H.264, installed with mani-skill).

A frame costs a render of three cameras (~0.1-0.2 s on this CPU with lavapipe), so a recorded
run is slower than an unrecorded one; the recording itself never changes what the robot does.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

OVERVIEW = "overview"


class VideoRecorder:
    """Write frames of a :class:`sim.world.SapienWorld` run to an MP4 file."""

    def __init__(self, world, path: str | Path, *, fps: int = 10, every: int = 2, height: int = 480) -> None:
        import imageio.v2 as imageio

        self.world = world
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.every = max(1, int(every))
        self.height = height
        self.frames = 0
        self.caption = ""
        self._last_tick = None
        self._writer = imageio.get_writer(str(self.path), fps=fps, codec="libx264", quality=7,
                                          macro_block_size=8, ffmpeg_log_level="error")
        world.listeners.append(self.event)

    def event(self, event) -> None:
        """Show an executive or world event in the caption (a person, a conflict, a replan)."""
        from kejia_bt.cli.live_view import describe
        from kejia_bt.events import StepFinished, StepStarted

        if isinstance(event, StepStarted | StepFinished):
            return
        self.caption = f"t={event.time:.1f}s " + describe(event).split("] ", 1)[-1]

    def tick(self) -> None:
        """Called after every world step; takes a frame every ``every`` ticks."""
        tick = self.world.tick
        if tick == self._last_tick or tick % self.every:
            return
        self._last_tick = tick
        self._writer.append_data(self.frame())
        self.frames += 1

    def frame(self) -> np.ndarray:
        """The current picture: overview | head over hand, with the caption."""
        import cv2

        from sim.env.agent import HAND_CAMERA, HEAD_CAMERA
        from sim.snapshot import _rgb

        env = self.world.env
        env.scene.update_render(update_sensors=True, update_human_render_cameras=True)
        overview = _rgb(env._human_render_cameras[OVERVIEW])
        head = _rgb(env._sensors[HEAD_CAMERA])
        hand = _rgb(env._sensors[HAND_CAMERA])
        h = self.height
        overview = _fit(overview, h)
        right_w = int(round(head.shape[1] * (h / 2) / head.shape[0]))
        head = cv2.resize(head, (right_w, h // 2), interpolation=cv2.INTER_AREA)
        hand = cv2.resize(hand, (right_w, h - h // 2), interpolation=cv2.INTER_AREA)
        picture = np.concatenate([overview, np.concatenate([head, hand], axis=0)], axis=1)
        bar = np.full((56, picture.shape[1], 3), 24, np.uint8)
        running = self.world.running_skill()
        doing = f"{running.action}: {running.feedback}" if running is not None else "(no action running)"
        cv2.putText(bar, f"seed {self.world.seed}  t={self.world.time:6.1f}s  {doing}"[:110], (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.55,
                    (235, 235, 235), 1, cv2.LINE_AA)
        cv2.putText(bar, self.caption[:110], (8, 46), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (120, 200, 255), 1, cv2.LINE_AA)
        cv2.putText(picture, "head", (overview.shape[1] + 6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1)
        cv2.putText(picture, "gripper", (overview.shape[1] + 6, h // 2 + 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                    (255, 255, 255), 1)
        out = np.concatenate([picture, bar], axis=0)
        return out[: out.shape[0] // 8 * 8, : out.shape[1] // 8 * 8]

    def close(self) -> Path:
        self._writer.close()
        if self.event in self.world.listeners:
            self.world.listeners.remove(self.event)
        return self.path


def _fit(img: np.ndarray, height: int) -> np.ndarray:
    import cv2

    width = int(round(img.shape[1] * height / img.shape[0]))
    return cv2.resize(img, (width, height), interpolation=cv2.INTER_AREA)


def camera_picture(world, height: int = 240) -> np.ndarray:
    """The kitchen's cameras now, for an episode record's frames (``kejia run --log FILE
    --frames HZ``): the overview beside the head camera over the gripper camera, no caption
    (the viewer shows the run's state beside it)."""
    import cv2

    from sim.env.agent import HAND_CAMERA, HEAD_CAMERA
    from sim.snapshot import _rgb

    env = world.env
    env.scene.update_render(update_sensors=True, update_human_render_cameras=True)
    overview = _fit(_rgb(env._human_render_cameras[OVERVIEW]), height)
    head, hand = _rgb(env._sensors[HEAD_CAMERA]), _rgb(env._sensors[HAND_CAMERA])
    right_w = int(round(head.shape[1] * (height / 2) / head.shape[0]))
    head = cv2.resize(head, (right_w, height // 2), interpolation=cv2.INTER_AREA)
    hand = cv2.resize(hand, (right_w, height - height // 2), interpolation=cv2.INTER_AREA)
    return np.concatenate([overview, np.concatenate([head, hand], axis=0)], axis=1)
