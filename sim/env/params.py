"""Layout and randomisation parameters of the simulated kitchen (all lengths in metres, angles in rad).

Everything the env randomises is a range here, so a test or a scenario can narrow or widen it:
``gym.make("KejiaKitchen-v1", randomization=Randomization(oven_yaw=(0, 0)))`` or, from a
scenario file, ``randomization={"oven_yaw": [0, 0]}`` (a plain dict is accepted too).
A range ``(lo, hi)`` is sampled uniformly per episode from the episode's seeded RNG.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from typing import Any

Range = tuple[float, float]


@dataclass(frozen=True)
class OvenSpec:
    """The microwave oven. Its local frame: x points out of the front, z up, origin at the
    centre of the bottom of the feet; the door is hinged on the left edge seen from the front
    (local -y), the control panel (display over button) is on the right (local +y)."""

    depth: float = 0.36  # x
    width: float = 0.50  # y
    height: float = 0.30  # z, body without feet
    wall: float = 0.02
    feet: float = 0.01  # the body stands on 1 cm feet so the door clears the counter
    panel: float = 0.13  # width of the control panel
    door_thickness: float = 0.025
    door_limit: float = 1.9  # fully open
    door_damping: float = 0.4  # N m s / rad
    door_friction: float = 0.05  # N m
    button_radius: float = 0.005  # a 1 cm button
    button_protrusion: float = 0.006
    button_travel: float = 0.004
    button_height: float = 0.105  # above the feet' bottom
    button_stiffness: float = 800.0  # N/m: about 3 N at full travel
    button_damping: float = 4.0
    press_threshold: float = 0.0025  # travel that counts as a press
    display_height: float = 0.23
    display_size: tuple[float, float] = (0.09, 0.045)  # (width, height)
    closed_angle: float = 0.05  # door angle below which it counts as closed (~3 deg)
    heat_time: float = 8.0  # seconds of heating with the door closed that make popcorn
    body_density: float = 500.0
    door_density: float = 500.0


@dataclass(frozen=True)
class Layout:
    """Nominal poses of the furniture and objects (world frame, z up, floor at z = 0)."""

    room_x: Range = (-2.5, 2.5)  # the kitchen
    room_y: Range = (-2.5, 2.5)
    second_room_x: float = 5.5  # the second room spans room_x[1] .. second_room_x
    wall_height: float = 2.2
    wall_thickness: float = 0.1
    doorway_y: Range = (-0.5, 0.5)  # in the partition wall at x = room_x[1]
    doorway_height: float = 2.0
    table_center: tuple[float, float] = (0.0, 1.3)
    table_size: tuple[float, float, float] = (1.2, 0.7, 0.73)  # x, y, height
    counter_center: tuple[float, float] = (0.0, -2.15)
    counter_size: tuple[float, float, float] = (2.2, 0.6, 0.80)
    oven_xy: tuple[float, float] = (0.35, -2.12)  # on the counter
    oven_yaw: float = 1.5707963267948966  # front faces +y, into the room
    bottle_xy: tuple[float, float] = (-0.55, -2.1)  # on the counter
    # robot places: base pose (x, y, yaw) where it stands to work at a place
    places: dict[str, tuple[float, float, float]] = field(
        default_factory=lambda: {
            "table": (0.0, 0.45, 1.5707963267948966),
            "counter": (0.32, -1.10, -1.5707963267948966),
            "bedroom": (4.0, 0.8, 3.141592653589793),  # the room behind the doorway (popcorn_flat.lp)
        }
    )
    start_place: str = "table"


@dataclass(frozen=True)
class Randomization:
    """Per-episode randomisation ranges (set a range to (0, 0) to switch it off)."""

    robot_xy: Range = (-0.03, 0.03)  # offset of the start base position
    robot_yaw: Range = (-0.05, 0.05)
    oven_xy: Range = (-0.04, 0.04)
    oven_yaw: Range = (-0.08, 0.08)
    # objects on the table: offsets within the table top, relative to its centre
    table_x: Range = (-0.40, 0.40)
    table_y: Range = (-0.22, 0.10)  # negative: the robot's side of the table
    min_separation: float = 0.13
    bottle_xy: Range = (-0.05, 0.05)
    light_intensity: Range = (0.7, 1.3)
    light_tint: Range = (-0.08, 0.08)  # per channel
    light_direction: Range = (-0.3, 0.3)  # added to the direction's x and y
    ambient: Range = (0.25, 0.45)
    color_jitter: Range = (-0.08, 0.08)  # per channel, added to each nominal colour
    head_camera_rot: Range = (-0.015, 0.015)  # rad, per axis (~0.9 deg)
    head_camera_pos: Range = (-0.004, 0.004)
    hand_camera_rot: Range = (-0.03, 0.03)
    hand_camera_pos: Range = (-0.003, 0.003)

    @staticmethod
    def none() -> Randomization:
        """No randomisation at all: every range (0, 0), the nominal scene."""
        zero = {f.name: (0.0, 0.0) for f in fields(Randomization) if f.name != "min_separation"}
        zero["light_intensity"] = (1.0, 1.0)
        zero["ambient"] = (0.35, 0.35)
        return Randomization(**zero)


def coerce(cls, value: Any):
    """``value`` as a ``cls`` instance: None -> defaults, a dict -> defaults with overrides."""
    if value is None:
        return cls()
    if isinstance(value, cls):
        return value
    if isinstance(value, dict):
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(value) - names)
        if unknown:
            raise ValueError(f"unknown {cls.__name__} field(s): {', '.join(unknown)}")
        return replace(cls(), **{k: tuple(v) if isinstance(v, list) else v for k, v in value.items()})
    raise TypeError(f"expected {cls.__name__} or dict, got {type(value).__name__}")
