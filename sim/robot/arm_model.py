"""The robot's model of its own arm for collision checking: a kinematic chain and spheres.

The chain (shoulder pan to the fingers) is read from Fetch's URDF: each joint a fixed offset in its
parent link and a rotation (or, for the fingers, a slide) about one of the link's axes. Every
link's collision hull (the convex meshes PhysX uses) is covered by spheres: the hull's surface is
sampled, cut into slabs along its longest axis, and each slab gets the smallest sphere round
its points centred on the slab's middle, padded by ``pad`` (a conservative cover: every point of
the hull lies inside a sphere). The body (base, torso, head) is covered the same way at the
torso's and head's current joint readings; it does not move while the arm plans.

Frames: everything is in the robot's base frame (the base's x, y, yaw joints at zero), so a
plan does not depend on where the base stands; :class:`~sim.robot.collision_model.SceneModel`
brings the scene into that frame.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ARM_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "upperarm_roll_joint", "elbow_flex_joint",
              "forearm_roll_joint", "wrist_flex_joint", "wrist_roll_joint")
ARM_LINKS = ("shoulder_pan_link", "shoulder_lift_link", "upperarm_roll_link", "elbow_flex_link", "forearm_roll_link",
             "wrist_flex_link", "wrist_roll_link")
HAND_LINKS = ("gripper_link", "r_gripper_finger_link", "l_gripper_finger_link")
#: the body's links that can meet the arm (the wheels and the laser sit low and behind it)
BODY_LINKS = ("base_link", "torso_lift_link", "torso_fixed_link", "head_pan_link", "head_tilt_link", "bellows_link2",
              "estop_link", "laser_link")
#: the link each sphere moves with: 0-6 the arm's links, 7 the gripper, 8 and 9 the fingers
GRIPPER, R_FINGER, L_FINGER = 7, 8, 9
#: Fetch's arm joint limits (the roll joints have none: a turn either way)
ARM_LOWER = np.array([-1.6056, -1.221, -np.pi, -2.251, -np.pi, -2.16, -np.pi])
ARM_UPPER = np.array([1.6056, 1.518, np.pi, 2.251, np.pi, 2.16, np.pi])


@dataclass(frozen=True)
class Joint:
    name: str
    parent: str
    child: str
    origin: np.ndarray  # xyz in the parent link (every joint of this chain has rpy 0)
    axis: int  # 0 x, 1 y, 2 z
    sign: float  # +1 along the axis, -1 against it
    kind: str  # revolute | continuous | prismatic | fixed


def read_chain(urdf: str | Path) -> dict[str, Joint]:
    """The URDF's joints by child link (only rpy-free origins and axis-aligned axes are accepted)."""
    joints = {}
    for j in ET.parse(urdf).getroot().iter("joint"):
        origin = j.find("origin")
        xyz = np.array([float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()])
        rpy = np.array([float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()])
        axis_el = j.find("axis")
        axis = np.array([float(v) for v in (axis_el.get("xyz") if axis_el is not None else "1 0 0").split()])
        child = j.find("child").get("link")
        if np.abs(rpy).max() > 1e-6 or np.count_nonzero(np.abs(axis) > 1e-9) != 1:
            joints[child] = None  # not part of the chain this model handles
            continue
        k = int(np.argmax(np.abs(axis)))
        joints[child] = Joint(j.get("name"), j.find("parent").get("link"), child, xyz, k, float(np.sign(axis[k])),
                              j.get("type"))
    return joints


def fetch_urdf() -> Path:
    from mani_skill import PACKAGE_ASSET_DIR

    return Path(PACKAGE_ASSET_DIR) / "robots" / "fetch" / "fetch.urdf"


def disabled_pairs(srdf: str | Path) -> set[frozenset[str]]:
    """The link pairs an SRDF says never to check (``<disable_collisions>``)."""
    if not Path(srdf).exists():
        return set()
    return {frozenset((d.get("link1"), d.get("link2"))) for d in ET.parse(srdf).getroot().iter("disable_collisions")}


# ---- sphere covers ------------------------------------------------------------------------------------
def sample_hull(vertices: np.ndarray, n: int = 4000, seed: int = 0) -> np.ndarray:
    """Points on the surface of the convex hull of ``vertices`` (area-weighted), with the vertices."""
    from scipy.spatial import ConvexHull

    hull = ConvexHull(vertices)
    tri = vertices[hull.simplices]  # (F, 3, 3)
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(tri), size=n, p=area / area.sum())
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    t = tri[pick]
    pts = t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])
    return np.concatenate([vertices, pts])


def cover(points: np.ndarray, pad: float = 0.003, max_spheres: int = 8) -> np.ndarray:
    """Spheres (K, 4: centre, radius) whose union holds every point: the points' principal frame cut
    into a grid of cells along its two longest axes (as many along each as keep a cell about as
    long as the shape is thick, at most ``max_spheres`` in all), each cell's points in the
    smallest sphere round the cell's middle."""
    centre = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
    local = (points - centre) @ vt.T  # principal frame: column 0 the longest axis
    lo, hi = local.min(axis=0), local.max(axis=0)
    ext = np.maximum(hi - lo, 1e-6)
    k0 = int(np.clip(np.ceil(ext[0] / ext[1] * 3.0), 1, max_spheres))
    k1 = int(np.clip(round(ext[1] / ext[2]), 1, max(1, max_spheres // k0)))
    e0, e1 = np.linspace(lo[0], hi[0], k0 + 1), np.linspace(lo[1], hi[1], k1 + 1)
    out = []
    for a0, b0 in zip(e0, e0[1:], strict=False):
        for a1, b1 in zip(e1, e1[1:], strict=False):
            sel = (local[:, 0] >= a0 - 1e-9) & (local[:, 0] <= b0 + 1e-9) & (local[:, 1] >= a1 - 1e-9) & (local[:, 1] <= b1 + 1e-9)
            inside = local[sel]
            if len(inside) == 0:
                continue
            c = np.array([(a0 + b0) / 2, (a1 + b1) / 2, (inside[:, 2].min() + inside[:, 2].max()) / 2])
            r = float(np.linalg.norm(inside - c, axis=1).max()) + pad
            out.append([*(c @ vt + centre), r])
    return np.array(out)


def bounding_box(points: np.ndarray, pad: float = 0.003) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An oriented box round the points (centre, rotation whose columns are its axes, half sizes),
    along their principal axes."""
    centre = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
    local = (points - centre) @ vt.T
    lo, hi = local.min(axis=0), local.max(axis=0)
    R = vt.T
    if np.linalg.det(R) < 0:
        R[:, 2] = -R[:, 2]
        lo[2], hi[2] = -hi[2], -lo[2]
    return centre + R @ ((lo + hi) / 2), R, (hi - lo) / 2 + pad


# ---- the model ----------------------------------------------------------------------------------------
@dataclass
class ArmModel:
    """Fetch's arm as a chain of joints and spheres (see the module's docstring).

    Attributes:
        root: the shoulder pan joint's parent (``torso_lift_link``) in the base frame at torso 0.
        origins, axes: the seven arm joints' offsets in their parent links and their rotation axes.
        hand: the gripper link's offset in the wrist roll link; ``fingers`` the two finger joints'
            offsets in the gripper link and their slide axis.
        spheres: (S, 4) centre (in its link's frame) and radius; ``links`` (S,) the link each moves with.
        body_local: the body's links (base, torso, head) as polytopes (k-DOPs) round their hulls,
            in each link's frame (:meth:`body_at` puts them in the base frame at the joint readings).
    """

    root: np.ndarray
    origins: np.ndarray
    axes: np.ndarray
    hand: np.ndarray
    fingers: np.ndarray
    finger_axis: int
    finger_signs: np.ndarray
    spheres: np.ndarray
    links: np.ndarray
    body_local: dict[str, list[np.ndarray]]

    @classmethod
    def of(cls, physx_robot, urdf: str | Path | None = None, pad: float = 0.003) -> ArmModel:
        """The model of a SAPIEN articulation (its collision hulls) and the URDF it was loaded from."""
        return cls.from_hulls({link.entity.name: hull_points(link) for link in physx_robot.links}, urdf, pad)

    @classmethod
    def from_hulls(cls, hulls: dict[str, list[np.ndarray]], urdf: str | Path | None = None, pad: float = 0.003) -> ArmModel:
        """The model from each link's collision hulls (their vertices in the link's frame) and the URDF."""
        joints = read_chain(urdf or fetch_urdf())
        chain = [joints[link] for link in ARM_LINKS]
        if any(j is None or j.sign < 0 for j in chain):
            raise ValueError("the arm's joints must have rpy-free origins and positive principal axes")
        torso = joints["torso_lift_link"]
        base = joints["base_link"]  # (the yaw joint: at the base frame's origin)
        root = (base.origin if base is not None else np.zeros(3)) + torso.origin  # torso_lift_link at torso 0
        hand = joints["gripper_link"]
        fr, fl = joints["r_gripper_finger_link"], joints["l_gripper_finger_link"]
        spheres, owners = [], []
        for i, name in enumerate((*ARM_LINKS, *HAND_LINKS)):
            for v in hulls.get(name, []):
                for c in cover(sample_hull(v), pad):
                    spheres.append(c)
                    owners.append(i)
        body = {name: [dop(v, pad) for v in hulls[name]] for name in BODY_LINKS if hulls.get(name)}
        return cls(root=np.asarray(root, float), origins=np.array([j.origin for j in chain]),
                   axes=np.array([j.axis for j in chain], np.int64), hand=np.asarray(hand.origin, float),
                   fingers=np.array([fr.origin, fl.origin]), finger_axis=fr.axis,
                   finger_signs=np.array([fr.sign, fl.sign]), spheres=np.array(spheres).reshape(-1, 4),
                   links=np.array(owners, np.int64), body_local=body)

    def body_at(self, link_poses: dict[str, np.ndarray]) -> list[tuple[int, np.ndarray]]:
        """The body's polytopes in the base frame, given each body link's pose there (4x4): (index
        in :data:`BODY_LINKS`, planes (P, 4): outward normal n and offset d, the inside n.x <= d)."""
        out = []
        for name, polytopes in self.body_local.items():
            T = link_poses[name]
            for planes in polytopes:
                n = planes[:, :3] @ T[:3, :3].T
                out.append((BODY_LINKS.index(name), np.column_stack([n, planes[:, 3] + n @ T[:3, 3]])))
        return out

    def checked_pairs(self, body: list, torso: float, tolerance: float, samples: int = 600, always: float = 0.9,
                      seed: int = 0) -> np.ndarray:
        """The link pairs the self-collision check compares: a (10, 10 + len(BODY_LINKS)) boolean
        matrix, arm/hand link against arm/hand link (upper triangle) and against body link.

        Left out: links one or two apart in the chain (and the hand's parts among themselves),
        the shoulder and its parent, the pairs the robot's SRDF disables, and pairs that overlap
        (by more than ``tolerance``) in more than ``always`` of ``samples`` random arm
        configurations (links that sit together: a check that always fires tells nothing)."""
        n_arm, n_body = 10, len(BODY_LINKS)
        names = (*ARM_LINKS, *HAND_LINKS)
        check = np.ones((n_arm, n_arm + n_body), bool)
        for i in range(n_arm):
            check[i, : i + 1] = False  # itself and the lower triangle
            check[i, i + 1: min(i + 3, n_arm)] = False  # the next two links (the joint between them bends
            # them apart only; their fat covers overlap where the true hulls cannot meet)
        check[6:10, 6:10] = False  # the wrist roll, the gripper and the fingers move as one
        check[0, n_arm + BODY_LINKS.index("torso_lift_link")] = False  # the shoulder's parent
        disabled = disabled_pairs(Path(fetch_urdf()).with_suffix(".srdf"))
        for i, a in enumerate(names):
            for j, b in enumerate((*names, *BODY_LINKS)):
                if frozenset((a, b)) in disabled:
                    check[i, j] = False
        rng = np.random.default_rng(seed)
        hits = np.zeros(check.shape, np.int64)
        li = self.links
        for _ in range(samples):
            c = self.sphere_centres(rng.uniform(ARM_LOWER, ARM_UPPER), torso)
            d_arm = np.linalg.norm(c[:, None, :3] - c[None, :, :3], axis=2) - c[:, None, 3] - c[None, :, 3]
            touch = np.zeros(check.shape, bool)
            ia, ja = np.nonzero(d_arm < -tolerance)
            touch[li[ia], li[ja]] = True
            for owner, planes in body:
                d = sphere_polytope_gap(c, planes)
                if (d < -tolerance).any():
                    touch[li[d < -tolerance], n_arm + owner] = True
            hits += touch
        check &= hits < always * samples
        return check

    def rest_overlaps(self, body: list, torso: float, finger: float = 0.04, rest: np.ndarray | None = None
                      ) -> tuple[np.ndarray, np.ndarray]:
        """How deep the covers overlap in the ``rest`` pose (default: the tuck pose): (10, 10) arm
        link against arm link, (10, len(BODY_LINKS)) arm link against body link (0: they do not)."""
        if rest is None:
            from sim.env.agent import TUCK_ARM

            rest = TUCK_ARM
        c = self.sphere_centres(np.asarray(rest, float), torso, finger)
        li = self.links
        arm = np.zeros((10, 10))
        d = np.linalg.norm(c[:, None, :3] - c[None, :, :3], axis=2) - c[:, None, 3] - c[None, :, 3]
        for i, j in zip(*np.nonzero(d < 0), strict=True):
            a, b = min(li[i], li[j]), max(li[i], li[j])
            arm[a, b] = max(arm[a, b], -d[i, j])
        out = np.zeros((10, len(BODY_LINKS)))
        for owner, planes in body:
            g = sphere_polytope_gap(c, planes)
            for i in np.nonzero(g < 0)[0]:
                out[li[i], owner] = max(out[li[i], owner], -g[i])
        return arm, out

    def link_frames(self, q_arm: np.ndarray, torso: float, finger: float = 0.04) -> np.ndarray:
        """The frames (10, 4, 4) of the arm's links, the gripper and the fingers in the base frame
        (plain numpy, one configuration: the reference the batched checker is tested against)."""
        T = np.eye(4)
        T[:3, 3] = self.root + np.array([0.0, 0.0, torso])
        frames = []
        for o, a, q in zip(self.origins, self.axes, q_arm, strict=True):
            T = T @ _translate(o) @ _rotate(a, q)
            frames.append(T)
        G = T @ _translate(self.hand)
        frames.append(G)
        for k in (0, 1):
            frames.append(G @ _translate(self.fingers[k] + self._finger_slide(k, finger)))
        return np.array(frames)

    def _finger_slide(self, k: int, finger: float) -> np.ndarray:
        """The finger's slide from its joint origin (each finger's joint reads ``finger``)."""
        out = np.zeros(3)
        out[self.finger_axis] = self.finger_signs[k] * finger
        return out

    def sphere_centres(self, q_arm: np.ndarray, torso: float, finger: float = 0.04) -> np.ndarray:
        """Every arm sphere's centre and radius (S, 4) in the base frame (one configuration)."""
        frames = self.link_frames(q_arm, torso, finger)
        c = np.einsum("sij,sj->si", frames[self.links][:, :3, :3], self.spheres[:, :3]) + frames[self.links][:, :3, 3]
        return np.column_stack([c, self.spheres[:, 3]])


def hull_points(link) -> list[np.ndarray]:
    """The vertices of each of a PhysX link's convex collision hulls, in the link's frame."""
    out = []
    for shape in link.get_collision_shapes():
        if not hasattr(shape, "get_vertices"):
            continue
        v = np.asarray(shape.get_vertices(), float) * np.asarray(shape.scale, float)
        T = shape.local_pose.to_transformation_matrix()
        out.append(v @ T[:3, :3].T + T[:3, 3])
    return out


#: directions of the planes bounding each body hull: the axes and 58 spread over the sphere
def _directions(n: int = 58) -> np.ndarray:
    i = np.arange(n) + 0.5
    phi, theta = np.arccos(1 - 2 * i / n), np.pi * (1 + 5 ** 0.5) * i
    spread = np.column_stack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)])
    return np.concatenate([np.eye(3), -np.eye(3), spread])


DOP_DIRECTIONS = _directions()


def dop(vertices: np.ndarray, pad: float = 0.003) -> np.ndarray:
    """A bounding polytope of the points (a k-DOP: planes (P, 4) along :data:`DOP_DIRECTIONS`, each
    touching the points and pushed out by ``pad``)."""
    return np.column_stack([DOP_DIRECTIONS, (vertices @ DOP_DIRECTIONS.T).max(axis=0) + pad])


def sphere_polytope_gap(spheres: np.ndarray, planes: np.ndarray) -> np.ndarray:
    """A lower bound of the gap (S,) between spheres (S, 4) and a convex polytope given by its planes
    (negative: they may overlap): the sphere's distance beyond the farthest plane (exact when that
    plane's face is the nearest part)."""
    return (spheres[:, :3] @ planes[:, :3].T - planes[:, 3]).max(axis=1) - spheres[:, 3]


def _translate(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def _rotate(axis: int, q: float) -> np.ndarray:
    c, s = np.cos(q), np.sin(q)
    T = np.eye(4)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    T[i, i], T[i, j], T[j, i], T[j, j] = c, -s, s, c
    return T
