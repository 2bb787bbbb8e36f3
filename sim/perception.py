"""Perception from the head RGB-D camera, in the paper's way (Section 4.3.3).

The largest horizontal plane, clusters of points above it, HSV colour and size features of each
cluster matched against known object templates -> categories and positions; the oven's pose and
door angle from its points, its display state from the display's colour. :func:`fluents` turns
that into kitchen.lp's observable fluents.

Inputs are images, camera parameters and the robot's joint readings only (no simulator ground
truth). The module needs numpy and OpenCV only, no simulator: it can move to
``kejia_bt/perception`` as it is (the oven model it needs is passed in, duck-typed as
:class:`sim.oven.OvenGeometry`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np


@dataclass
class Frame:
    """One RGB-D picture: ``rgb`` (H, W, 3) uint8, ``depth`` (H, W) metres (0 = no return),
    ``intrinsic`` (3, 3), ``extrinsic`` (3, 4) world -> camera in OpenCV's convention."""

    rgb: np.ndarray
    depth: np.ndarray
    intrinsic: np.ndarray
    extrinsic: np.ndarray
    time: float = 0.0

    def points(self) -> np.ndarray:
        """World coordinates of every pixel, (H, W, 3); NaN where there is no depth."""
        h, w = self.depth.shape
        fx, fy, cx, cy = self.intrinsic[0, 0], self.intrinsic[1, 1], self.intrinsic[0, 2], self.intrinsic[1, 2]
        u, v = _pixel_grid(h, w)
        z = self.depth.astype(np.float32)
        cam = np.stack(((u - cx) * z / fx, (v - cy) * z / fy, z), axis=-1)
        R, t = self.extrinsic[:, :3], self.extrinsic[:, 3]
        world = (cam - t) @ R  # R^T (p - t) for row vectors
        world[z <= 0] = np.nan
        return world

    def project(self, point) -> tuple[float, float, float]:
        """Pixel (u, v) and depth of a world point."""
        p = self.extrinsic[:, :3] @ np.asarray(point, float) + self.extrinsic[:, 3]
        uvw = self.intrinsic @ p
        return uvw[0] / uvw[2], uvw[1] / uvw[2], p[2]


@dataclass(frozen=True)
class Template:
    """What an object category looks like: hue (OpenCV's 0..180), least saturation, size (m)."""

    hue: float
    min_saturation: float
    height: float
    length: float  # longer horizontal extent
    width: float  # shorter horizontal extent


#: the known objects of the kitchen (the robot's "pre-trained" models)
TEMPLATES: dict[str, Template] = {
    "cup": Template(hue=113, min_saturation=120, height=0.09, length=0.07, width=0.07),
    "bottle": Template(hue=60, min_saturation=120, height=0.20, length=0.064, width=0.064),
    "pen": Template(hue=162, min_saturation=120, height=0.012, length=0.142, width=0.012),
    "box": Template(hue=88, min_saturation=120, height=0.05, length=0.09, width=0.06),
}


ROUND = ("cup", "bottle")  # upright cylinders


@dataclass
class Plane:
    height: float
    mask: np.ndarray  # (H, W) bool, pixels on the plane
    region: np.ndarray  # (H, W) bool, the plane's pixels
    pixels: int
    hull_xy: np.ndarray | None = None  # (V, 2) its outline on the floor plan (convex, world x, y)


@dataclass
class Detection:
    category: str | None  # None: matches no template
    position: np.ndarray  # world (x, y, z) of the cluster's centre
    height: float
    length: float
    width: float
    hue: float
    saturation: float
    pixels: int
    distance: float  # to the best template (lower is better)
    bottom: float = 0.0  # lowest z of the cluster
    centred: bool = False  # position from the top face (no near-side correction needed)


@dataclass
class OvenPercept:
    position: np.ndarray  # world (x, y) of the body's centre
    yaw: float  # of the oven's front (local +x) in the world
    top: float  # z of its top
    door_angle: float | None  # radians, None when the door is not seen
    display: str | None  # "idle" | "heating" | "done", None when the display is not seen
    contents: list[Detection] = field(default_factory=list)  # objects seen inside
    inside_seen: float = 0.0  # the share of the cavity's floor in view (0: none, the door shut)


_GRIDS: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}


def _pixel_grid(h: int, w: int) -> tuple[np.ndarray, np.ndarray]:
    grid = _GRIDS.get((h, w))
    if grid is None:
        grid = _GRIDS[(h, w)] = tuple(np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32)))
    return grid


def _normals(points: np.ndarray, step: int = 2) -> np.ndarray:
    """Unit surface normals from central differences over ``step`` pixels; 0 where undefined."""
    h, w = points.shape[:2]
    n = np.zeros_like(points)
    dx = points[step:-step, 2 * step:] - points[step:-step, : -2 * step]
    dy = points[2 * step:, step:-step] - points[: -2 * step, step:-step]
    c = np.empty_like(dx)
    c[..., 0] = dx[..., 1] * dy[..., 2] - dx[..., 2] * dy[..., 1]
    c[..., 1] = dx[..., 2] * dy[..., 0] - dx[..., 0] * dy[..., 2]
    c[..., 2] = dx[..., 0] * dy[..., 1] - dx[..., 1] * dy[..., 0]
    norm = np.sqrt((c * c).sum(axis=-1, keepdims=True))
    with np.errstate(invalid="ignore", divide="ignore"):
        c /= norm
    c[~np.isfinite(c).all(axis=-1)] = 0.0
    n[step:-step, step:-step] = c
    return n


def horizontal_planes(frame: Frame, points: np.ndarray | None = None, min_height: float = 0.3, max_height: float = 1.6,
                      bin_size: float = 0.01, min_pixels: int = 400, max_planes: int = 3,
                      normals: np.ndarray | None = None) -> list[Plane]:
    """Horizontal surfaces seen by the camera, largest first (the floor excluded)."""
    pts = frame.points() if points is None else points
    n = _normals(pts) if normals is None else normals
    z = pts[..., 2]
    flat = (np.abs(n[..., 2]) > 0.97) & np.isfinite(z) & (z > min_height) & (z < max_height)
    if flat.sum() < min_pixels:
        return []
    bins = np.arange(min_height, max_height + bin_size, bin_size)
    hist, edges = np.histogram(z[flat], bins=bins)
    planes: list[Plane] = []
    used = np.zeros(len(hist), bool)
    for _ in range(max_planes):
        hist_left = np.where(used, 0, hist)
        k = int(np.argmax(hist_left))
        if hist_left[k] < min_pixels:
            break
        lo, hi = max(0, k - 1), min(len(hist), k + 2)
        used[lo:hi] = True
        sel = flat & (z >= edges[lo]) & (z < edges[hi])
        height = float(np.median(z[sel]))
        mask = flat & (np.abs(z - height) < 0.012)
        # its sizeable connected pieces (an object in front, the oven, may cut a surface in two)
        count, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
        if count <= 1:
            continue
        areas = stats[1:, cv2.CC_STAT_AREA]
        keep = 1 + np.flatnonzero(areas >= max(min_pixels // 4, 0.05 * areas.max()))
        piece = np.isin(labels, keep) if len(keep) > 1 else labels == keep[0]
        # its outline on the floor plan: the convex hull of its points' (x, y); what stands on
        # it lies above that outline (also the parts of tall objects that the picture shows
        # above the surface's far edge)
        xy = pts[piece][::4, :2].astype(np.float32)
        hull = cv2.convexHull(xy).reshape(-1, 2).astype(np.float64)
        planes.append(Plane(height=height, mask=piece, region=piece, pixels=int(piece.sum()), hull_xy=hull))
    planes.sort(key=lambda p: -p.pixels)
    return planes


def in_convex(xy: np.ndarray, hull: np.ndarray, cell: float = 0.005) -> np.ndarray:
    """Which points (N, 2) lie inside the convex polygon ``hull`` (V, 2), to ``cell`` metres: the
    polygon drawn into a grid of that resolution, looked up per point."""
    if len(hull) < 3 or len(xy) == 0:
        return np.zeros(len(xy), bool)
    lo = hull.min(axis=0)
    size = np.ceil((hull.max(axis=0) - lo) / cell).astype(int) + 2
    grid = np.zeros((size[1], size[0]), np.uint8)
    cv2.fillConvexPoly(grid, np.round((hull - lo) / cell).astype(np.int32), 1)
    ij = np.floor((xy - lo) / cell + 0.5).astype(np.int64)
    ok = (ij[:, 0] >= 0) & (ij[:, 0] < size[0]) & (ij[:, 1] >= 0) & (ij[:, 1] < size[1])
    out = np.zeros(len(xy), bool)
    out[ok] = grid[ij[ok, 1], ij[ok, 0]] > 0
    return out


def _hull(mask: np.ndarray) -> np.ndarray:
    """The mask's convex hull in the image: a plane with the objects on it (also those that
    touch the image's border) inside."""
    ys, xs = np.nonzero(mask)
    hull = cv2.convexHull(np.stack((xs, ys), axis=1).astype(np.int32))
    filled = np.zeros(mask.shape, np.uint8)
    cv2.fillConvexPoly(filled, hull, 1)
    return filled > 0


def _depth_edges(depth: np.ndarray, jump: float = 0.02) -> np.ndarray:
    """Pixels on the far side of a depth discontinuity (where one object hides another): taking
    them out separates what overlaps in the picture and leaves thin near objects (a pen seen end
    on is 3-4 pixels wide) whole."""
    d = depth.astype(np.float32)
    edges = np.zeros(d.shape, bool)
    dx = d[:, 1:] - d[:, :-1]  # > 0: the right pixel is farther
    dy = d[1:] - d[:-1]
    edges[:, 1:] |= dx > jump
    edges[:, :-1] |= dx < -jump
    edges[1:] |= dy > jump
    edges[:-1] |= dy < -jump
    return edges


def _hue_distance(a: float, b: float) -> float:
    d = abs(a - b) % 180
    return min(d, 180 - d)


def classify(hue: float, saturation: float, height: float, length: float, width: float,
             templates: dict[str, Template] = TEMPLATES, cut: bool = False) -> tuple[str | None, float]:
    """Nearest template by colour and size; None when nothing is close enough. ``cut``: the
    cluster touches the picture's border, so its horizontal sizes are only lower bounds."""
    best, best_d = None, math.inf
    for name, t in templates.items():
        if saturation < t.min_saturation * 0.6:
            continue
        d = (_hue_distance(hue, t.hue) / 12.0) ** 2
        d += ((height - t.height) / max(0.02, 0.3 * t.height)) ** 2
        if cut:
            d += (max(0.0, length - t.length) / max(0.02, 0.3 * t.length)) ** 2
            d += (max(0.0, width - t.width) / max(0.015, 0.3 * t.width)) ** 2
        else:
            d += ((length - t.length) / max(0.02, 0.3 * t.length)) ** 2
            d += ((width - t.width) / max(0.015, 0.3 * t.width)) ** 2
        if d < best_d:
            best, best_d = name, d
    if best_d > 9.0:
        return None, best_d
    return best, best_d


def clusters_above(frame: Frame, plane: Plane, points: np.ndarray | None = None, min_pixels: int = 15,
                   max_height: float = 0.45, region: np.ndarray | None = None,
                   normals: np.ndarray | None = None, skip=None) -> list[Detection]:
    """Clusters of points standing on ``plane``, each with colour/size features and a category.

    A cluster's horizontal position is the centre of its top face (points within a few mm of its
    top whose normals point up) where that face is seen whole: a camera above the objects sees
    their tops entire, but only their near sides."""
    pts = frame.points() if points is None else points
    nz = np.abs((_normals(pts) if normals is None else normals)[..., 2])
    z = pts[..., 2]
    with np.errstate(invalid="ignore"):
        above = np.isfinite(z) & (z > plane.height + 0.004) & (z < plane.height + max_height)
    if region is not None:
        above &= region
    elif plane.hull_xy is not None:
        above[above] = in_convex(pts[above][:, :2], plane.hull_xy)
    else:
        above &= _hull(plane.mask)
    edges = _depth_edges(frame.depth)
    split = above & edges  # far sides of depth jumps among what stands there
    above &= ~edges  # split objects that overlap in the picture
    # (an even kernel's opening shifts by a pixel: keep only pixels that were there)
    above &= cv2.morphologyEx(above.astype(np.uint8), cv2.MORPH_OPEN, np.ones((2, 2), np.uint8)) > 0
    count, labels, stats, _ = cv2.connectedComponentsWithStats(above.astype(np.uint8), connectivity=4)
    depth = frame.depth
    hsv = cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2HSV)
    out: list[Detection] = []
    H, W = labels.shape
    for k in range(1, count):
        if stats[k, cv2.CC_STAT_AREA] < min_pixels:
            continue
        x0, y0, w0, h0 = stats[k, :4]
        # work in the cluster's bounding box, two pixels wider (for the ring below)
        ys, xs = slice(max(0, y0 - 3), min(H, y0 + h0 + 3)), slice(max(0, x0 - 3), min(W, x0 + w0 + 3))
        lab = labels[ys, xs]
        own = lab == k
        p = pts[ys, xs][own]
        if skip is not None and skip(p[:, :2].mean(axis=0)):  # (e.g. the oven itself)
            continue
        colour = hsv[ys, xs][own]
        nz_own = nz[ys, xs][own]
        # colour from the object's sides where enough of them show (the cup's top is its corn)
        sides = nz_own < 0.5
        if sides.sum() >= 10:
            colour = colour[sides]
        sat = colour[:, 1].astype(float)
        vivid = colour[sat >= np.percentile(sat, 50)]
        hue = _circular_median(vivid[:, 0].astype(float))
        saturation = float(np.median(vivid[:, 1]))
        top = float(np.percentile(p[:, 2], 97))
        bottom = float(p[:, 2].min())
        xy = p[:, :2]
        centre = xy.mean(axis=0)
        if len(xy) >= 3:
            cov = np.cov((xy - centre).T)
            evals, evecs = np.linalg.eigh(cov)
            proj = (xy - centre) @ evecs
            extent = np.percentile(proj, 98, axis=0) - np.percentile(proj, 2, axis=0)
            length, width = float(extent[1]), float(extent[0])
        else:
            length = width = 0.0
        # a camera sees an object's near half: the far side is hidden, so a round object's
        # depth extent reads about half its diameter; use the larger (image-wise) extent
        height = top - plane.height
        inside_image = x0 > 3 and y0 > 3 and x0 + w0 < labels.shape[1] - 3 and y0 + h0 < labels.shape[0] - 3
        # partly hidden: next to something standing there that is nearer or as near (an object
        # in front, the oven, another object it touches), the cluster may go on behind it
        ring = (cv2.dilate(own.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0) & ~own
        ring &= split[ys, xs] | ((lab > 0) & (lab != k))
        if ring.any():
            far = float(np.percentile(depth[ys, xs][own], 98)) + 0.01
            inside_image &= int((depth[ys, xs][ring] <= far).sum()) < 3
        if inside_image and length < 0.1 and width > 0.25 * length:  # a round one (not a thin one)
            width = max(width, 0.6 * length)
        category, dist = classify(hue, saturation, height, length, width, cut=not inside_image)
        centred = False
        flat_top = (p[:, 2] > top - 0.004) & (nz_own > 0.9)
        if flat_top.sum() >= 8 and inside_image and category not in ROUND:
            # (a round top's far rim borders the background: its pixels there drop out, which
            # pulls the centre nearer; round objects get the near-half correction instead)
            centre = xy[flat_top].mean(axis=0)
            centred = True
        out.append(Detection(category=category, position=np.array([*centre, plane.height + height / 2]),
                             height=height, length=length, width=width, hue=hue, saturation=saturation,
                             pixels=int(own.sum()), distance=dist, bottom=bottom, centred=centred))
    return out


def _circular_median(h: np.ndarray) -> float:
    if len(h) == 0:
        return 0.0
    ang = h / 180.0 * 2 * np.pi
    mean = math.atan2(np.sin(ang).mean(), np.cos(ang).mean())
    dev = (ang - mean + np.pi) % (2 * np.pi) - np.pi
    return float(((mean + np.median(dev)) % (2 * np.pi)) / (2 * np.pi) * 180.0)


# ---- the oven -----------------------------------------------------------------------------------
DISPLAY_HUES = {"heating": 14.0, "done": 65.0}  # OpenCV hue of the glowing display


def find_oven(frame: Frame, geom, points: np.ndarray | None = None, camera_xy=None,
              planes: list[Plane] | None = None, normals: np.ndarray | None = None) -> OvenPercept | None:
    """The oven standing on a plane below it: its pose from its flat top, its door angle from
    the points in front of its body, its display state from the display's pixels.

    ``geom`` is the oven's model (:class:`sim.oven.OvenGeometry`); ``camera_xy`` the camera's
    position (the oven's front is the side facing it)."""
    pts = frame.points() if points is None else points
    s = geom.s
    tall = s.feet + s.height
    normals = _normals(pts) if normals is None else normals
    planes = horizontal_planes(frame, pts, normals=normals) if planes is None else planes
    for support in planes:
        tops = [p for p in planes if abs(p.height - (support.height + tall)) < 0.02]
        if not tops:
            continue
        top = tops[0]
        # an open door's top edge lies in the same plane and touches the body's: a thin strip
        # that an opening with a wide kernel removes (the body's top is tens of pixels wide)
        body_top = cv2.morphologyEx(top.mask.astype(np.uint8), cv2.MORPH_OPEN, np.ones((1, 11), np.uint8)) > 0
        count, labels, stats, _ = cv2.connectedComponentsWithStats(body_top.astype(np.uint8), connectivity=8)
        if count <= 1:
            continue
        body_top = labels == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        if body_top.sum() < 50:
            continue
        # the top's back edge (the farthest mask pixel of each image column) belongs to the
        # body whatever the door does (the door swings in front of the front face): fit a line
        cols = np.flatnonzero(body_top.any(axis=0))
        lo, hi = np.percentile(cols, [12, 88])
        cols = cols[(cols >= lo) & (cols <= hi)]
        rows = body_top[:, cols].argmax(axis=0)
        edge = pts[rows, cols][:, :2]
        edge = edge[np.isfinite(edge).all(axis=1)]
        if len(edge) < 8:
            continue
        vx, vy, x0, y0 = cv2.fitLine(edge.astype(np.float32), cv2.DIST_HUBER, 0, 0.01, 0.01).reshape(-1)
        d = np.array([vx, vy], float)
        cam = np.asarray(camera_xy if camera_xy is not None else _camera_xy(frame))
        n = np.array([-d[1], d[0]])
        if np.dot(cam - np.array([x0, y0]), n) < 0:
            n = -n  # the front faces the camera
        # lateral centre: the middle of the top's extent along the edge
        xy_all = pts[body_top][:, :2]
        along = (xy_all - np.array([x0, y0])) @ d
        a_lo, a_hi = np.percentile(along, [1, 99])
        mid = 0.5 * (a_lo + a_hi)
        if a_hi - a_lo < 0.8 * s.width:  # partly out of view: trust the better-seen end
            mid = a_lo + s.width / 2 if abs(a_lo) < abs(a_hi) else a_hi - s.width / 2
        centre = np.array([x0, y0]) + d * mid + n * (s.depth / 2)
        yaw = math.atan2(n[1], n[0])
        centre, yaw = _refine_with_front(pts, centre, yaw, geom, support.height, normals=normals)
        oven = OvenPercept(position=centre, yaw=yaw, top=top.height, door_angle=None, display=None)
        oven.door_angle = _door_angle(pts, oven, geom, support.height)
        oven.display = _display_state(frame, pts, oven, geom, support.height)
        return oven
    return None


def _refine_with_front(pts: np.ndarray, centre: np.ndarray, yaw: float, geom, base: float, rounds: int = 2,
                       normals: np.ndarray | None = None):
    """Refine the oven's yaw and depth from its front face (panel and closed door: a vertical
    plane that faces the camera, far larger in the picture than the top's back edge)."""
    s = geom.s
    z = pts[..., 2]
    n = _normals(pts) if normals is None else normals
    band = (np.isfinite(z) & (z > base + s.feet + 0.03) & (z < base + s.feet + s.height - 0.03)
            & (np.abs(n[..., 2]) < 0.3))
    p = pts[band][:, :2]
    if len(p) < 30:
        return centre, yaw
    for i in range(rounds):
        oven = OvenPercept(position=centre, yaw=yaw, top=0.0, door_angle=None, display=None)
        local = _to_local(p, oven)
        near = np.abs(local[:, 0] - geom.face_x) < (0.04 if i == 0 else 0.015)  # first round: a wide band
        # the control panel's face: fixed to the body (the door beside it may stand ajar, and a
        # door a few degrees open would otherwise tilt the fit by its angle)
        face = near & (local[:, 1] > geom.y1 - s.panel + 0.01) & (local[:, 1] < geom.y1 - 0.005)
        if face.sum() < 30:  # the panel hidden: the whole front (door and panel)
            face = near & (local[:, 1] > geom.y0 - 0.01) & (local[:, 1] < geom.y1 + 0.01)
        if face.sum() < 30:
            break
        vx, vy, fx, fy = cv2.fitLine(p[face].astype(np.float32), cv2.DIST_HUBER, 0, 0.005, 0.01).reshape(-1)
        d = np.array([vx, vy], float)
        normal = np.array([-d[1], d[0]])
        if np.dot(normal, [math.cos(yaw), math.sin(yaw)]) < 0:
            normal = -normal
        new_yaw = math.atan2(normal[1], normal[0])
        if abs(wrap_angle(new_yaw - yaw)) > 0.3:
            break
        # keep the lateral position, move the centre so the face lies on the fitted line
        foot = np.array([fx, fy])
        lateral = float(np.dot(centre - foot, d))
        centre = foot + d * lateral - normal * geom.face_x
        yaw = new_yaw
    return centre, yaw


def wrap_angle(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _camera_xy(frame: Frame) -> np.ndarray:
    return _camera_position(frame)[:2]


def _camera_position(frame: Frame) -> np.ndarray:
    R, t = frame.extrinsic[:, :3], frame.extrinsic[:, 3]
    return -R.T @ t


def _to_local(points_xy: np.ndarray, oven: OvenPercept) -> np.ndarray:
    c, s = math.cos(oven.yaw), math.sin(oven.yaw)
    d = points_xy - oven.position
    return np.stack((d[:, 0] * c + d[:, 1] * s, -d[:, 0] * s + d[:, 1] * c), axis=-1)


def _door_angle(pts: np.ndarray, oven: OvenPercept, geom, base: float) -> float | None:
    s = geom.s
    z = pts[..., 2]
    band = np.isfinite(z) & (z > base + s.feet + 0.06) & (z < base + s.feet + s.height - 0.06)
    p = pts[band]
    if len(p) == 0:
        return None
    local = _to_local(p[:, :2], oven)
    hinge = np.array([geom.x1, geom.y0])
    rel = local - hinge
    dist = np.linalg.norm(rel, axis=1)
    L = geom.door_len
    # points on the door: near the hinge's circle of radius up to L, in front of the body's face
    # or swung out to the left of it, and not the body or panel themselves
    on_door = (dist > 0.10) & (dist < L + 0.01) & (rel[:, 0] > -0.003) & (rel[:, 1] < L + 0.005)
    on_door &= ~((rel[:, 0] < s.door_thickness + 0.003) & (rel[:, 1] > L))  # the panel's face
    cand = rel[on_door]
    if len(cand) < 20:
        return None
    theta = np.arctan2(cand[:, 0], cand[:, 1])
    # the handle stands proud of the door: use the lower quantile (the door's own surface),
    # minus the angle the door's thickness makes at that distance
    th = float(np.percentile(theta, 30))
    r = float(np.median(np.linalg.norm(cand, axis=1)))
    return max(0.0, th - math.atan2(s.door_thickness, r))


def _display_state(frame: Frame, pts: np.ndarray, oven: OvenPercept, geom, base: float) -> str | None:
    local = geom.display_point()
    c, s_ = math.cos(oven.yaw), math.sin(oven.yaw)
    world = np.array([oven.position[0] + local[0] * c - local[1] * s_,
                      oven.position[1] + local[0] * s_ + local[1] * c, base + local[2]])
    u, v, depth = frame.project(world)
    h, w = frame.depth.shape
    if depth <= 0 or not (3 <= u < w - 3 and 3 <= v < h - 3):
        return None
    ui, vi = int(round(u)), int(round(v))
    seen = frame.depth[vi - 1 : vi + 2, ui - 1 : ui + 2]
    if not np.all(np.abs(seen - depth) < 0.05):  # occluded (the arm in front of it)
        return None
    dw, dh = geom.s.display_size
    fx = frame.intrinsic[0, 0]
    r = max(1, int(0.3 * min(dw, dh) * fx / depth))
    patch = frame.rgb[max(0, vi - r) : vi + r + 1, max(0, ui - r) : ui + r + 1]
    hsv = cv2.cvtColor(patch, cv2.COLOR_RGB2HSV).reshape(-1, 3).astype(float)
    value, sat = np.median(hsv[:, 2]), np.median(hsv[:, 1])
    if value < 110 or sat < 90:
        return "idle"
    hue = _circular_median(hsv[:, 0])
    return min(DISPLAY_HUES, key=lambda k: _hue_distance(hue, DISPLAY_HUES[k]))


# ---- fluents ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class PlaceRegion:
    """A place of the map where objects stand: an axis-aligned rectangle and its height."""

    name: str
    x: tuple[float, float]
    y: tuple[float, float]
    height: float

    def holds(self, p, tol: float = 0.05) -> bool:
        return (self.x[0] - tol <= p[0] <= self.x[1] + tol and self.y[0] - tol <= p[1] <= self.y[1] + tol
                and abs(p[2] - self.height) < 0.04)


@dataclass
class Percept:
    """What one look gave: objects with their place, the oven, the fluents."""

    detections: list[Detection]
    oven: OvenPercept | None
    fluents: set[str]
    seen_places: set[str]


def perceive(frame: Frame, places: list[PlaceRegion], oven_geom=None, oven_name: str = "oven",
             min_pixels: int = 15) -> Percept:
    """Objects on the places in view (``on(O,P)``), the oven's door (``door_open`` /
    ``door_close``), its display (``heating``; ``done`` means ``cooked(corn)`` when the cup is
    inside), objects seen inside the oven through its open door (``in(O,oven)``)."""
    pts = frame.points()
    normals = _normals(pts)
    planes = horizontal_planes(frame, pts, normals=normals)
    fluents: set[str] = set()
    detections: list[Detection] = []
    seen: set[str] = set()
    oven = find_oven(frame, oven_geom, pts, planes=planes, normals=normals) if oven_geom is not None else None
    cam = _camera_xy(frame)
    for plane in planes:
        on_place = [pl for pl in places if abs(pl.height - plane.height) < 0.03]
        if not on_place:
            continue
        skip = None if oven is None else (lambda xy: _in_footprint(xy, oven, oven_geom))
        for det in clusters_above(frame, plane, pts, min_pixels=min_pixels, normals=normals, skip=skip):
            if det.category in ROUND and not det.centred:
                # the camera sees a round object's near half: the visible points' centre lies
                # 2r/pi nearer the camera than the axis
                away = det.position[:2] - cam
                away /= max(1e-9, np.linalg.norm(away))
                det.position[:2] += away * (2 / math.pi) * (TEMPLATES[det.category].length / 2)
            if oven is not None and _in_footprint(det.position[:2], oven, oven_geom):
                continue  # the oven's own parts, or what is inside it (see below)
            base = det.position.copy()
            base[2] = plane.height
            place = next((pl for pl in on_place if pl.holds(base)), None)
            if place is None:
                continue
            seen.add(place.name)
            detections.append(det)
            if det.category is not None:
                fluents.add(f"on({det.category},{place.name})")
        seen.update(pl.name for pl in on_place)
    if oven is not None:
        if oven.door_angle is not None:
            open_ = oven.door_angle >= oven_geom.s.closed_angle
            fluents.add(f"door_open({oven_name})" if open_ else f"door_close({oven_name})")
        if oven.display == "heating":
            fluents.add(f"heating({oven_name})")
        if oven.door_angle is None or oven.door_angle > 0.1:  # (a shut door hides the cavity)
            oven.contents, oven.inside_seen = _inside(frame, pts, oven, oven_geom, normals=normals)
        for det in oven.contents:
            if det.category is not None:
                fluents.add(f"in({det.category},{oven_name})")
    return Percept(detections=detections, oven=oven, fluents=fluents, seen_places=seen)


def _in_footprint(xy, oven: OvenPercept, geom, margin: float = 0.02) -> bool:
    local = _to_local(np.asarray(xy, float)[None], oven)[0]
    return bool(geom.x0 - margin <= local[0] <= geom.face_x + margin and geom.y0 - margin <= local[1] <= geom.y1 + margin)


def _inside(frame: Frame, pts: np.ndarray, oven: OvenPercept, geom, min_pixels: int = 15,
            normals: np.ndarray | None = None):
    """What stands in the oven's cavity, seen through the open door: (detections, whether the
    cavity's floor is in view at all)."""
    s = geom.s
    base = oven.top - (s.feet + s.height)
    floor = base + geom.cavity_lo[2]
    z = pts[..., 2]
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(z) & (z > floor - 0.005) & (z < base + geom.cavity_hi[2])
    local = np.full(pts.shape[:2] + (2,), np.nan, np.float32)
    local[ok] = _to_local(pts[ok][:, :2], oven)
    lx, ly = local[..., 0], local[..., 1]
    x_lo, x_hi = geom.cavity_lo[0] + 0.01, geom.cavity_hi[0] - 0.004
    y_lo, y_hi = geom.cavity_lo[1] + 0.01, geom.cavity_hi[1] - 0.01
    with np.errstate(invalid="ignore"):
        box = ok & (lx > x_lo) & (lx < x_hi) & (ly > y_lo) & (ly < y_hi)
        floor_px = box & (np.abs(z - floor) < 0.004)
        above = box & (z > floor + 0.006) & (z < base + geom.cavity_hi[2] - 0.01)
    if floor_px.sum() < 30:
        return [], 0.0
    # how much of the floor is in view: each floor pixel's footprint on the floor, summed
    cam = _camera_position(frame)
    fp = pts[floor_px]
    ray = fp - cam
    dist = np.linalg.norm(ray, axis=1)
    fx = frame.intrinsic[0, 0]
    area = float(np.sum((dist / fx) ** 2 / np.maximum(0.15, np.abs(ray[:, 2]) / dist)))
    seen = min(1.0, area / ((x_hi - x_lo) * (y_hi - y_lo)))
    above &= cv2.morphologyEx(above.astype(np.uint8), cv2.MORPH_OPEN, np.ones((2, 2), np.uint8)) > 0
    count, labels, stats, _ = cv2.connectedComponentsWithStats(above.astype(np.uint8), connectivity=8)
    hsv = cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2HSV)
    out = []
    for k in range(1, count):
        if stats[k, cv2.CC_STAT_AREA] < min_pixels:
            continue
        sel = labels == k
        p = pts[sel]
        colour = hsv[sel]
        if normals is not None:  # colour from the sides (the cup's top is its corn)
            sides = np.abs(normals[..., 2][sel]) < 0.5
            if sides.sum() >= 10:
                colour = colour[sides]
        sat = colour[:, 1].astype(float)
        vivid = colour[sat >= np.percentile(sat, 50)]
        hue = _circular_median(vivid[:, 0].astype(float))
        saturation = float(np.median(vivid[:, 1]))
        height = float(np.percentile(p[:, 2], 97)) - floor
        # seen through the door, partly hidden by the oven's walls: judge by colour and height
        best, best_d = None, math.inf
        for name, t in TEMPLATES.items():
            if saturation < t.min_saturation * 0.6:
                continue
            d = (_hue_distance(hue, t.hue) / 12.0) ** 2 + (max(0.0, abs(height - t.height) - 0.3 * t.height) / 0.02) ** 2
            if d < best_d:
                best, best_d = name, d
        category = best if best_d <= 4.0 else None
        centre = p[:, :2].mean(axis=0)
        out.append(Detection(category=category, position=np.array([*centre, floor + height / 2]), height=height,
                             length=0.0, width=0.0, hue=hue, saturation=saturation, pixels=int(sel.sum()),
                             distance=best_d, bottom=float(p[:, 2].min())))
    # (what stands inside hides floor too: the floor in view plus the objects' footprints)
    seen = min(1.0, seen + sum(math.pi * (TEMPLATES[d.category].length / 2) ** 2 for d in out if d.category)
               / ((x_hi - x_lo) * (y_hi - y_lo)))
    return out, seen
