"""Batched collision checking of arm configurations against a model of the scene the robot has.

The arm is :class:`~sim.robot.arm_model.ArmModel`'s spheres; the scene is a set of oriented boxes
(:class:`SceneModel`: furniture from the map, the oven from its perceived pose and door angle and
its model, objects from their perceived positions and templates), never the simulator's state.
A configuration collides when a sphere comes within ``margin`` of a box, or an arm sphere
or another part of the robot (its other links' spheres, the body's polytopes: base, torso,
head) by more than ``self_tolerance``, or by more than it does in the rest (tuck) pose, where
covers overlap that the true hulls only touch.

One call checks many configurations (a whole RRT edge): forward kinematics and the sphere tests
run in one compiled loop (numba), stopping at the first collision of each configuration.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from sim.robot.arm_model import GRIPPER, ArmModel
from sim.robot.collision import Contact


@dataclass
class Box:
    """An oriented box: centre, rotation (columns: its axes in the frame it is given in), half sizes."""

    centre: np.ndarray
    rotation: np.ndarray
    half: np.ndarray
    name: str = ""

    @classmethod
    def axis_aligned(cls, lo, hi, name: str = "") -> Box:
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        return cls((lo + hi) / 2, np.eye(3), (hi - lo) / 2, name)

    def moved(self, T: np.ndarray) -> Box:
        """This box in another frame (``T`` 4x4 maps its frame to the other)."""
        return Box(T[:3, :3] @ self.centre + T[:3, 3], T[:3, :3] @ self.rotation, self.half.copy(), self.name)


@dataclass
class SceneModel:
    """The obstacles of one planning problem, in the robot's base frame."""

    boxes: list[Box] = field(default_factory=list)

    def add(self, box: Box) -> None:
        self.boxes.append(box)

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if not self.boxes:
            return np.zeros((0, 3)), np.zeros((0, 3, 3)), np.zeros((0, 3))
        return (np.array([b.centre for b in self.boxes]), np.array([b.rotation for b in self.boxes]),
                np.array([b.half for b in self.boxes]))


@njit(cache=True, fastmath=True)
def _check(qs, root, origins, axes, hand, fingers, finger, spheres, radii, links, bounds, box_c, box_r, box_h,
           planes, starts, hull_bound, hull_owner, body_tol, groups, pair_a, pair_b, pair_tol, margin, out, stop):
    """For each configuration of ``qs``: forward kinematics, the spheres against the boxes (a link's
    bounding sphere first), then the self pairs; ``out[k]`` whether it is free. With ``stop``,
    returns at the first collision (its index); -1 when none."""
    n, S, B, H = qs.shape[0], spheres.shape[0], box_c.shape[0], hull_owner.shape[0]
    frames = np.empty((10, 3, 4))
    centres = np.empty((S, 3))
    link_c = np.empty((10, 3))
    near = np.empty(B, np.int64)
    for k in range(n):
        R = np.eye(3)
        p = root.copy()
        for j in range(7):
            o = origins[j]
            p = p + R[:, 0] * o[0] + R[:, 1] * o[1] + R[:, 2] * o[2]
            c, s = np.cos(qs[k, j]), np.sin(qs[k, j])
            a = axes[j]
            Rn = R.copy()
            if a == 0:
                Rn[:, 1] = c * R[:, 1] + s * R[:, 2]
                Rn[:, 2] = -s * R[:, 1] + c * R[:, 2]
            elif a == 1:
                Rn[:, 2] = c * R[:, 2] + s * R[:, 0]
                Rn[:, 0] = -s * R[:, 2] + c * R[:, 0]
            else:
                Rn[:, 0] = c * R[:, 0] + s * R[:, 1]
                Rn[:, 1] = -s * R[:, 0] + c * R[:, 1]
            R = Rn
            frames[j, :, :3] = R
            frames[j, :, 3] = p
        p = p + R[:, 0] * hand[0] + R[:, 1] * hand[1] + R[:, 2] * hand[2]
        frames[7, :, :3] = R
        frames[7, :, 3] = p
        for f in range(2):
            o = fingers[f]
            frames[8 + f, :, :3] = R
            frames[8 + f, :, 3] = p + R[:, 0] * o[0] + R[:, 1] * (o[1] + finger[f]) + R[:, 2] * o[2]
        free = True
        # the scene: each link's bounding sphere against each box, its spheres only where that is near
        for li in range(10):
            F = frames[li]
            x = bounds[li]
            bx = F[0, 0] * x[0] + F[0, 1] * x[1] + F[0, 2] * x[2] + F[0, 3]
            by = F[1, 0] * x[0] + F[1, 1] * x[1] + F[1, 2] * x[2] + F[1, 3]
            bz = F[2, 0] * x[0] + F[2, 1] * x[1] + F[2, 2] * x[2] + F[2, 3]
            link_c[li, 0], link_c[li, 1], link_c[li, 2] = bx, by, bz
            n_near = 0  # the boxes this link's bounding sphere reaches
            for b in range(B):
                if _box_distance2(bx, by, bz, box_c, box_r, box_h, b) < (x[3] + max(margin, 0.0)) ** 2:
                    near[n_near] = b
                    n_near += 1
            for s in range(S):
                if links[s] != li:
                    continue
                y = spheres[s]
                cx = F[0, 0] * y[0] + F[0, 1] * y[1] + F[0, 2] * y[2] + F[0, 3]
                cy = F[1, 0] * y[0] + F[1, 1] * y[1] + F[1, 2] * y[2] + F[1, 3]
                cz = F[2, 0] * y[0] + F[2, 1] * y[1] + F[2, 2] * y[2] + F[2, 3]
                centres[s, 0], centres[s, 1], centres[s, 2] = cx, cy, cz
                # the body (its polytopes; a sphere may overlap one by the pair's tolerance: covers are fat)
                for h in range(H):
                    tol = body_tol[li, hull_owner[h]]
                    if tol < 0.0:
                        continue  # a pair not checked
                    rs = radii[s] - tol
                    hx, hy, hz = cx - hull_bound[h, 0], cy - hull_bound[h, 1], cz - hull_bound[h, 2]
                    reach = rs + hull_bound[h, 3]
                    if reach <= 0.0 or hx * hx + hy * hy + hz * hz >= reach * reach:
                        continue
                    gap = -1e9
                    for pl in range(starts[h], starts[h + 1]):
                        g = planes[pl, 0] * cx + planes[pl, 1] * cy + planes[pl, 2] * cz - planes[pl, 3]
                        if g > gap:
                            gap = g
                            if gap >= rs:
                                break
                    if gap < rs:
                        free = False
                        break
                if not free:
                    break
                r2 = (radii[s] + margin) ** 2
                for nb in range(n_near):
                    if _box_distance2(cx, cy, cz, box_c, box_r, box_h, near[nb]) < r2:
                        free = False
                        break
                if not free:
                    break
            if not free:
                break
        if free:  # the arm against itself: pairs grouped by their links, a group skipped when the
            # links' bounding spheres are apart
            for g in range(groups.shape[0]):
                la, lb = groups[g, 0], groups[g, 1]
                dx = link_c[la, 0] - link_c[lb, 0]
                dy = link_c[la, 1] - link_c[lb, 1]
                dz = link_c[la, 2] - link_c[lb, 2]
                reach = bounds[la, 3] + bounds[lb, 3]
                if dx * dx + dy * dy + dz * dz >= reach * reach:
                    continue
                for q in range(groups[g, 2], groups[g, 3]):
                    i, j = pair_a[q], pair_b[q]
                    rr = radii[i] + radii[j] - pair_tol[q]
                    dx = centres[i, 0] - centres[j, 0]
                    dy = centres[i, 1] - centres[j, 1]
                    dz = centres[i, 2] - centres[j, 2]
                    if rr > 0.0 and dx * dx + dy * dy + dz * dz < rr * rr:
                        free = False
                        break
                if not free:
                    break
        out[k] = free
        if stop and not free:
            return k
    return -1


@njit(cache=True, fastmath=True, inline="always")
def _box_distance2(x, y, z, box_c, box_r, box_h, b):
    dx, dy, dz = x - box_c[b, 0], y - box_c[b, 1], z - box_c[b, 2]
    d2 = 0.0
    for a in range(3):
        t = abs(dx * box_r[b, 0, a] + dy * box_r[b, 1, a] + dz * box_r[b, 2, a]) - box_h[b, a]
        if t > 0.0:
            d2 += t * t
    return d2


class ArmCollisionModel:
    """``is_free(q_arm)`` and batched ``free(qs)`` for the arm against a :class:`SceneModel`.

    Args:
        arm: the arm's model.
        scene: the obstacles in the base frame.
        body: the body's polytopes in the base frame (:meth:`ArmModel.body_at`).
        torso: the torso's height; ``finger`` each finger's opening (m).
        margin: metres kept from the scene (the error estimate of Algorithm 2).
        held: spheres (K, 4) of a held object in the gripper link's frame (checked against the
            scene and the arm's links above the wrist).
        self_tolerance: metres an arm sphere may overlap another part of the robot; a pair that
            overlaps more in the ``rest`` pose (default: the tuck pose, where the true hulls nearly
            touch and the hand's cover is 4.3 cm into the torso's) may overlap that much and 5 mm.
        pairs: the link pairs to check against each other (:meth:`ArmModel.checked_pairs`;
            computed here when not given).
    """

    DEFAULT_SELF_TOLERANCE = 0.01

    def __init__(self, arm: ArmModel, scene: SceneModel, body: list, torso: float, finger: float = 0.04,
                 margin: float = 0.01, held: np.ndarray | None = None, self_tolerance: float = DEFAULT_SELF_TOLERANCE,
                 pairs: np.ndarray | None = None, rest: np.ndarray | None = None) -> None:
        self.arm, self.scene = arm, scene
        self.margin = float(margin)
        self.self_tolerance = float(self_tolerance)
        if pairs is None:
            pairs = arm.checked_pairs(body, torso, self_tolerance)
        self.pairs = pairs
        spheres, links = arm.spheres, arm.links
        n_arm = len(spheres)
        # each checked pair's tolerance: the least, or more where the pair already overlaps at rest
        rest_arm, rest_body = arm.rest_overlaps(body, torso, finger, rest)
        link_tol = np.maximum(self_tolerance, rest_arm + 0.005)
        body_tol = np.maximum(self_tolerance, rest_body + 0.005)
        body_tol[~pairs[:, 10:]] = -1.0
        if held is not None and len(held):
            spheres = np.concatenate([spheres, held])
            links = np.concatenate([links, np.full(len(held), GRIPPER)])
        self._spheres = np.ascontiguousarray(spheres[:, :3])
        self._radii = np.ascontiguousarray(spheres[:, 3])
        self._links = np.ascontiguousarray(links, dtype=np.int64)
        self._bounds = _link_bounds(spheres, links)
        # sphere pairs: the arm's (and a held object's) spheres against each other
        pa, pb, pt = [], [], []
        S = len(spheres)
        for i in range(S):
            for j in range(i + 1, S):
                li, lj = links[i], links[j]
                lo, hi = min(li, lj), max(li, lj)
                if i >= n_arm or j >= n_arm:  # a held object: against the links above the wrist only
                    if (i >= n_arm and j >= n_arm) or lo >= 5:
                        continue
                    tol = self_tolerance
                elif not pairs[lo, hi]:
                    continue
                else:
                    tol = link_tol[lo, hi]
                pa.append(i)
                pb.append(j)
                pt.append(tol)
        order = sorted(range(len(pa)), key=lambda k: (links[pa[k]], links[pb[k]]))
        self._pair_a = np.array([pa[k] for k in order], np.int64)
        self._pair_b = np.array([pb[k] for k in order], np.int64)
        self._pair_tol = np.array([pt[k] for k in order], np.float64)
        groups: list[list[int]] = []  # (link a, link b, first pair, end)
        for k in range(len(order)):
            key = [int(links[self._pair_a[k]]), int(links[self._pair_b[k]])]
            if not groups or groups[-1][:2] != key:
                groups.append([*key, k, k + 1])
            else:
                groups[-1][3] = k + 1
        self._groups = np.array(groups, np.int64).reshape(-1, 4)
        self._body_tol = np.ascontiguousarray(body_tol)
        self._boxes = scene.arrays()
        hulls = [p for _, p in body]
        self._body = body
        self._hull_tol = [body_tol[:, o] for o, _ in body]  # per arm link (-1: not checked)
        self._planes = np.ascontiguousarray(np.concatenate(hulls) if hulls else np.zeros((0, 4)))
        self._starts = np.cumsum([0, *(len(p) for p in hulls)]).astype(np.int64)
        self._hull_owner = np.array([o for o, _ in body], np.int64)
        self._hull_bound = np.array([_polytope_bound(p) for p in hulls]).reshape(-1, 4)
        self._root = arm.root + np.array([0.0, 0.0, torso])
        self._fingers = np.ascontiguousarray(arm.fingers)
        self._finger = arm.finger_signs * finger
        self.checks = 0
        self._one = np.zeros((1, 7))
        self._one_out = np.zeros(1, np.bool_)

    def free(self, qs: np.ndarray) -> np.ndarray:
        """Whether each configuration (N, 7) is free."""
        qs = np.ascontiguousarray(np.atleast_2d(qs), dtype=np.float64)
        out = np.empty(len(qs), np.bool_)
        self._run(qs, out, False)
        return out

    def first_collision(self, qs: np.ndarray) -> int:
        """The index of the first configuration that collides (-1: all are free); checks stop there."""
        qs = np.ascontiguousarray(np.atleast_2d(qs), dtype=np.float64)
        return self._run(qs, np.empty(len(qs), np.bool_), True)

    def all_free(self, qs: np.ndarray) -> bool:
        return self.first_collision(qs) < 0

    def _run(self, qs, out, stop: bool) -> int:
        bc, br, bh = self._boxes
        a = self.arm
        k = _check(qs, self._root, a.origins, a.axes, a.hand, self._fingers, self._finger, self._spheres, self._radii,
                   self._links, self._bounds, bc, br, bh, self._planes, self._starts, self._hull_bound,
                   self._hull_owner, self._body_tol, self._groups, self._pair_a, self._pair_b, self._pair_tol,
                   self.margin, out, stop)
        self.checks += len(qs) if k < 0 else k + 1
        return int(k)

    def contacts(self, q_arm, limit: int = 6) -> list[Contact]:
        """What the arm at ``q_arm`` runs into, nearest first (the arm's link, the obstacle, the
        gap in metres: negative when they overlap): for failure messages, not for planning."""
        from sim.robot.arm_model import ARM_LINKS, BODY_LINKS, HAND_LINKS, sphere_polytope_gap

        names = (*ARM_LINKS, *HAND_LINKS)
        n_arm = len(self.arm.spheres)
        c = self.arm.sphere_centres(np.asarray(q_arm, float), self._root[2] - self.arm.root[2], 0.0)
        if len(self._spheres) > n_arm:  # the held object, in the gripper's frame
            G = self.arm.link_frames(np.asarray(q_arm, float), self._root[2] - self.arm.root[2])[7]
            held = self._spheres[n_arm:] @ G[:3, :3].T + G[:3, 3]
            c = np.concatenate([c, np.column_stack([held, self._radii[n_arm:]])])
        label = [names[li] if i < n_arm else "the held object" for i, li in enumerate(self._links)]
        found: dict[tuple[str, str], float] = {}
        for b in self.scene.boxes:
            local = (c[:, :3] - b.centre) @ b.rotation
            gap = np.linalg.norm(np.maximum(np.abs(local) - b.half, 0.0), axis=1) - c[:, 3] - self.margin
            for i in np.nonzero(gap < 0)[0]:
                key = (label[i], b.name or "an obstacle")
                found[key] = min(found.get(key, 0.0), float(gap[i]))
        for (owner, planes), tol in zip(self._body, self._hull_tol, strict=True):
            gap = sphere_polytope_gap(c, planes) + tol[self._links]
            for i in np.nonzero((gap < 0) & (tol[self._links] >= 0))[0]:
                key = (label[i], BODY_LINKS[owner])
                found[key] = min(found.get(key, 0.0), float(gap[i]))
        for i, j, tol in zip(self._pair_a, self._pair_b, self._pair_tol, strict=True):
            gap = float(np.linalg.norm(c[i, :3] - c[j, :3]) - c[i, 3] - c[j, 3] + tol)
            if gap < 0:
                key = (label[i], label[j])
                found[key] = min(found.get(key, 0.0), gap)
        return [Contact(a, b, g) for (a, b), g in sorted(found.items(), key=lambda kv: kv[1])[:limit]]

    def is_free(self, q_arm) -> bool:
        one, out = self._one, self._one_out  # (a planner asks one state at a time: no allocations)
        one[0] = q_arm
        self._run(one, out, False)
        return bool(out[0])

    def path_free(self, q_from, q_to, resolution: float = 0.01, valid=None) -> bool:
        """Whether the straight joint-space segment is free, checked every ``resolution`` rad in one
        batched call, in bisection order (the middle first, then the quarters, ...: a blocked
        segment is usually found blocked after a few states); ``valid`` replaces the batched test
        with a per-state one."""
        a, b = np.asarray(q_from, float), np.asarray(q_to, float)
        n = max(1, int(np.ceil(np.abs(b - a).max() / resolution)))
        if valid is not None:
            return all(valid(a + (b - a) * (i / n)) for i in range(1, n + 1))
        qs = a + (b - a) * (_bisection_order(n)[:, None] / n)
        return self.all_free(qs)


_ORDERS: dict[int, np.ndarray] = {}


def _bisection_order(n: int) -> np.ndarray:
    """The steps 1..n of a segment, the end first, then in the order of a binary subdivision."""
    order = _ORDERS.get(n)
    if order is None:
        out, seen = [n], {n, 0}
        step = n
        while len(out) < n:
            step /= 2
            for k in np.arange(step, n, 2 * step if step >= 1 else 1):
                i = int(round(k))
                if i not in seen:
                    seen.add(i)
                    out.append(i)
            if step < 1:
                out += [i for i in range(1, n) if i not in seen]
                break
        order = _ORDERS[n] = np.array(out, float)
    return order


def _polytope_bound(planes: np.ndarray) -> np.ndarray:
    """A sphere round a bounding polytope (centre, radius): round its axis-aligned extent (the
    first six planes are the axes)."""
    hi, lo = planes[:3, 3], -planes[3:6, 3]
    return np.array([*((hi + lo) / 2), float(np.linalg.norm(hi - lo) / 2)])


def _link_bounds(spheres: np.ndarray, links: np.ndarray) -> np.ndarray:
    """A bounding sphere (centre in the link's frame, radius) of each link's spheres (10, 4)."""
    out = np.zeros((10, 4))
    for li in range(10):
        s = spheres[links == li]
        if not len(s):
            out[li, 3] = -1.0
            continue
        c = (s[:, :3].min(axis=0) + s[:, :3].max(axis=0)) / 2
        out[li, :3] = c
        out[li, 3] = float((np.linalg.norm(s[:, :3] - c, axis=1) + s[:, 3]).max())
    return out
