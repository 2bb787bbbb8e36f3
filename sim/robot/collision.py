"""Collision checking of arm configurations against the live simulated scene, for motion planning.

mplib (installed with mani-skill) would do this with FCL, but 0.1.1 segfaults with numpy 2, so
the check asks PhysX itself, in the scene as it is now (the oven where it stands, the door at its
angle, the person in the doorway): save the physics state, set the robot's joints to the
configuration, take one physics step so PhysX generates contacts, read them, restore the state.
PhysX reports shape pairs closer than their contact offset (1 cm here), each with its
separation, so a margin of up to 1 cm is a threshold on the separation.

What counts as a collision:

* a robot link and anything that is not the robot (furniture, walls, the oven, objects, the
  person) closer than ``margin``; an object the robot holds counts as part of the robot
  (``attached``), and it must keep ``margin`` from the environment too;
* two robot links that penetrate by more than ``SELF_TOLERANCE`` (PhysX already leaves out
  parent and child links; Fetch's convex collision hulls overlap by 2.7 mm between the gripper
  and the torso in the tuck pose the robot rests in, 5.4 mm a few degrees out of it);
* the floor only for links above the base (the wheels stand on it).

Measured here: about 5k checks/s on this CPU (bench/collision.py), agreeing with mplib/FCL on
99.6-99.8 % of random samples (shared/FACTS.md). Restoring the state leaves the scene exactly as
it was: a check never moves anything.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.env.agent import Q_ARM

#: links that stand on the floor (contacts with the ground are expected)
FLOOR_LINKS = {"root", "root_arm_1_link_1", "root_arm_1_link_2", "base_link", "r_wheel_link", "l_wheel_link"}
MAX_MARGIN = 0.01  # PhysX's contact offset: pairs farther apart are not reported
SELF_TOLERANCE = 0.01  # m of overlap allowed between two robot links (convex hulls)


@dataclass(frozen=True)
class Contact:
    """One offending pair of a configuration: entity names and their separation (m)."""

    a: str
    b: str
    separation: float


class ArmCollisionChecker:
    """``is_free(q_arm)``: whether the arm at ``q_arm`` (7 joints, ``Q_ARM`` order; the rest of
    the robot where it is) keeps ``margin`` from the scene.

    Args:
        env: the kitchen env (unwrapped).
        margin: metres kept from the environment, at most 1 cm (PhysX's contact offset).
        attached: names of objects that move with the gripper (e.g. ``{"cup"}`` while held).
    """

    def __init__(self, env, margin: float = 0.005, attached=()) -> None:
        if not 0.0 <= margin <= MAX_MARGIN:
            raise ValueError(f"margin must be within 0..{MAX_MARGIN} m (PhysX's contact offset), not {margin}")
        self.env = env
        self.margin = float(margin)
        self.attached = set(attached)
        self.px = env.scene.px
        self.robot = env.agent.robot._objs[0]  # the PhysxArticulation
        # PhysX components -> (entity name, role); pybind hands out the same Python object for a
        # component every time, so a dict lookup replaces a string read per contact (2.5x faster)
        self._parts: dict = {link: (link.entity.name, "floor_link" if link.entity.name in FLOOR_LINKS else "link")
                             for link in self.robot.links}
        for name in self.attached:
            for entity in env.objects[name]._objs:
                for comp in entity.components:
                    if hasattr(comp, "get_collision_shapes"):
                        self._parts[comp] = (name, "attached")
        self._ground = {comp for entity in env.ground._objs for comp in entity.components
                        if hasattr(comp, "get_collision_shapes")}
        self.checks = 0

    # ---- queries ----------------------------------------------------------------------------------
    def is_free(self, q_arm, q_full: np.ndarray | None = None) -> bool:
        return not self.contacts(q_arm, q_full, first_only=True)

    def contacts(self, q_arm, q_full: np.ndarray | None = None, first_only: bool = False) -> list[Contact]:
        """The offending pairs of the arm at ``q_arm`` (empty: free)."""
        q = np.asarray(self.robot.get_qpos() if q_full is None else q_full, dtype=np.float32).copy()
        q[Q_ARM] = np.asarray(q_arm, dtype=np.float32)
        state = self.px.pack()
        try:
            self.robot.set_qpos(q)
            self.robot.set_qvel(np.zeros_like(q))
            self.px.step()
            found = self._offending(first_only)
        finally:
            self.px.unpack(state)
        self.checks += 1
        return found

    def path_free(self, q_from, q_to, resolution: float = 0.003, valid=None) -> bool:
        """Whether the straight joint-space segment is free, checked every ``resolution`` rad
        (the default edge resolution of OMPL misses thin obstacles: shared/FACTS.md); ``valid``
        replaces :meth:`is_free` as the test of each state."""
        a, b = np.asarray(q_from, float), np.asarray(q_to, float)
        valid = valid or self.is_free
        n = max(1, int(np.ceil(np.abs(b - a).max() / resolution)))
        return all(valid(a + (b - a) * (i / n)) for i in range(1, n + 1))

    # ---- contacts ---------------------------------------------------------------------------------
    def _offending(self, first_only: bool) -> list[Contact]:
        out: list[Contact] = []
        parts = self._parts
        for contact in self.px.get_contacts():
            b0, b1 = contact.bodies
            p0, p1 = parts.get(b0), parts.get(b1)
            if p0 is None and p1 is None:
                continue  # the scene touching itself (a cup on the table)
            points = contact.points
            if not points:
                continue
            separation = min(p.separation for p in points)
            if p0 is not None and p1 is not None:
                if (p0[1] == "attached") != (p1[1] == "attached"):
                    continue  # the hand holding its object
                limit = -SELF_TOLERANCE  # self pairs: only penetration
            else:
                mine, other = (p0, b1) if p0 is not None else (p1, b0)
                if other in self._ground and mine[1] == "floor_link":
                    continue
                limit = self.margin
            if separation < limit:
                n0 = p0[0] if p0 is not None else b0.entity.name
                n1 = p1[0] if p1 is not None else b1.entity.name
                out.append(Contact(n0, n1, float(separation)))
                if first_only:
                    return out
        return out
