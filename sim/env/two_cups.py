"""``KejiaKitchenTwoCups-v1``: the kitchen with a second cup, a red one, on the table (issue 17).

The default kitchen (``KejiaKitchen-v1``) is unchanged; this variant adds ``spare_cup``, the cup's
shape in red, placed on the table apart from the other things by the episode's seed (the same
seed, the same spot). It is the scene in which "the red cup" must be the cup the robot sees red
(``tests/nlu/test_colour_sim.py``; the instance ``tests/nlu/fixtures/two_cups_seen.lp`` states no
colours). Its colour is jittered per episode like the kitchen's own colours.
"""

from __future__ import annotations

import numpy as np
import sapien
import torch
from mani_skill.utils.registration import register_env
from mani_skill.utils.structs.pose import Pose

from sim.env.contents import SPARE_CUP_RGB, TWO_CUPS  # (the second cup's colour: the first is blue)
from sim.env.kitchen import KejiaKitchenEnv
from sim.env.oven import material
from sim.env.props import _Q_X_TO_Z, CUP_HEIGHT, CUP_RADIUS

#: what this kitchen has (sim/env/contents.py: readable without the simulator)
CONTENTS = TWO_CUPS
ENV_ID = CONTENTS.env_id


@register_env(ENV_ID, max_episode_steps=None)
class KejiaKitchenTwoCupsEnv(KejiaKitchenEnv):
    """The kitchen with ``spare_cup``, a red cup of the cup's size, on the table."""

    def _load_scene(self, options: dict):
        super()._load_scene(options)
        self._spare_mat = material(SPARE_CUP_RGB, roughness=0.3)
        b = self.scene.create_actor_builder()
        up = sapien.Pose(q=_Q_X_TO_Z)
        b.add_cylinder_collision(pose=up, radius=CUP_RADIUS, half_length=CUP_HEIGHT / 2, density=400)
        b.add_cylinder_visual(pose=up, radius=CUP_RADIUS, half_length=CUP_HEIGHT / 2, material=self._spare_mat)
        b.initial_pose = sapien.Pose(p=[0.6, 1.2, 1.0])
        self.spare_cup = b.build(name="spare_cup")
        self.objects["spare_cup"] = self.spare_cup

    def _initialize_episode(self, env_idx: torch.Tensor, options: dict):
        super()._initialize_episode(env_idx, options)
        L, R = self.layout, self.randomization
        rng = self._batched_episode_rng[int(env_idx[0])]
        (tx, ty), (_, _, th) = L.table_center, L.table_size
        others = [self.objects[n].pose.p[0, :2].cpu().numpy() for n in ("cup", "pen", "box")]
        # the first of a seeded shuffle of spots on the table's near half clear of the others
        xs = np.linspace(tx + R.table_x[0], tx + R.table_x[1], 9) if R.table_x[0] != R.table_x[1] else [tx + 0.25]
        ys = np.linspace(ty + R.table_y[0], ty + R.table_y[1], 4) if R.table_y[0] != R.table_y[1] else [ty]
        spots = [np.array([x, y]) for x in xs for y in ys]
        order = rng.permutation(len(spots))
        spot = max((spots[i] for i in order), key=lambda p: min(np.linalg.norm(p - q) for q in others))
        for i in order:
            if all(np.linalg.norm(spots[i] - q) >= max(R.min_separation, 0.15) for q in others):
                spot = spots[i]
                break
        self.spare_cup.set_pose(Pose.create_from_pq(p=[float(spot[0]), float(spot[1]), th + CUP_HEIGHT / 2 + 0.002]))
        self.spare_cup.set_linear_velocity(torch.zeros(len(env_idx), 3))
        self.spare_cup.set_angular_velocity(torch.zeros(len(env_idx), 3))

    def _randomize_appearance(self, rng, u):
        super()._randomize_appearance(rng, u)
        jitter = np.array([u(self.randomization.color_jitter) for _ in range(3)])
        self._spare_mat.base_color = [*np.clip(np.array(SPARE_CUP_RGB) + jitter, 0.0, 1.0), 1.0]
