"""The simulated kitchen as a world kind of ``kejia run``: ``--world sapien`` (``--record`` too).

Registered in ``pyproject.toml`` as the entry point ``sapien = "sim.plugin:SAPIEN"`` of the group
``kejia_bt.worlds`` (see :mod:`kejia_bt.worlds.registry`). The world and the recorder are
imported when they are made, not when this module is.
"""

from __future__ import annotations

from kejia_bt.errors import KejiaError
from kejia_bt.worlds.registry import WorldKind


def make_sapien_world(domain, instance, *, scenario=None, ticks_per_action: int = 3, seed: int = 0):
    """A :class:`sim.world.SapienWorld` for the tree's domain on the kitchen of ``seed``
    (``ticks_per_action`` does not apply: the simulated skills take the time they take)."""
    try:
        from sim.world import SapienWorld
    except ImportError as exc:
        raise KejiaError(f"the sapien world is not available here ({exc}); use --world symbolic") from None
    return SapienWorld(domain, instance, scenario=scenario, seed=seed)


def video_recorder(world, path):
    """A :class:`sim.recorder.VideoRecorder`: the overview, head and gripper cameras to an MP4."""
    from sim.recorder import VideoRecorder

    return VideoRecorder(world, path)


def camera_picture(world):
    """The overview, head and gripper cameras in one picture (an episode record's frames)."""
    from sim.recorder import camera_picture

    return camera_picture(world)


def perceived_attributes(world):
    """What the head camera sees the things look like (``colour(cup,blue)``): one look (or the
    last, within half a second of world time), as :meth:`sim.belief.Belief.attributes` reports it."""
    world.perceive()
    return world.belief.attributes()


SAPIEN = WorldKind(
    "sapien",
    make=make_sapien_world,
    recorder=video_recorder,
    camera=camera_picture,
    attributes=perceived_attributes,
    description="the simulated kitchen (ManiSkill/SAPIEN, the Fetch robot; needs the sim extra)",
)
