"""The kitchen's lights: a sun-like directional light and a ceiling lamp in each room, randomised per episode."""

from __future__ import annotations

import numpy as np
import sapien


def build_lights(sub_scene, layout, enable_shadow: bool) -> list:
    """Add the lights to ``sub_scene``; returns (component, base colour, direction, pose) handles."""
    lights: list = []
    L = layout

    def add(component, pose, base_color, direction=None):
        entity = sapien.Entity()
        entity.name = "kitchen_light"
        entity.add_component(component)
        component.color = base_color
        component.pose = pose
        sub_scene.add_entity(entity)
        lights.append((component, np.array(base_color, float), direction, pose))

    sun = sapien.render.RenderDirectionalLightComponent()
    sun.shadow = enable_shadow
    if enable_shadow:
        sun.shadow_half_size = 5.0
        sun.shadow_map_size = 2048
    d = np.array([0.4, -0.3, -1.0])
    add(sun, sapien.Pose(q=sapien.math.shortest_rotation([1, 0, 0], d / np.linalg.norm(d))), [1.2, 1.15, 1.1], d)
    cx, cy = L.counter_center
    for p in ([0.0, 0.6, L.wall_height - 0.1], [cx, cy + 0.9, L.wall_height - 0.1],
              [(L.room_x[1] + L.second_room_x) / 2, 0.0, L.wall_height - 0.1]):
        lamp = sapien.render.RenderPointLightComponent()
        lamp.shadow = False
        add(lamp, sapien.Pose(p=p), [2.5, 2.45, 2.3])
    return lights


def randomize_lights(lights: list, u, R) -> None:
    """Scale, tint and turn the lights by the episode's draws (``u(range)``; ``R`` the Randomization)."""
    scale = u(R.light_intensity)
    for component, base, direction, _pose in lights:
        tint = np.array([u(R.light_tint) for _ in range(3)])
        component.color = np.clip(base * scale * (1 + tint), 0, None).tolist()
        if direction is not None:
            d = direction + np.array([u(R.light_direction), u(R.light_direction), 0.0])
            component.pose = sapien.Pose(q=sapien.math.shortest_rotation([1, 0, 0], d / np.linalg.norm(d)))
