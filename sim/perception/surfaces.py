"""Surfaces and the objects on them: the largest horizontal planes, clusters above them, template matching.

The paper's way (Section 4.3.3): horizontal planes from the depth's normals and heights, clusters
of points above each plane, HSV colour and size features matched against :data:`TEMPLATES`.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from sim.perception.colour import name_of
from sim.perception.frame import TEMPLATES, Detection, Frame, Plane, Template

#: a cluster whose footprint is this many times longer than wide has a long axis (by their
#: shapes: the pen's 14.2 by 1.2 cm, about 12; the box's 9 by 6 cm, 1.5; the cup and the
#: bottle, round, 1; bench/perception.py found the pen's axis in every scene it found the pen)
ELONGATED = 3.0


def surface_normals(points: np.ndarray, step: int = 2) -> np.ndarray:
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
    n = surface_normals(pts) if normals is None else normals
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
        if len(keep) == 0:  # only crumbs at this height (a surface seen in slivers between things)
            continue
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


def hue_distance(a: float, b: float) -> float:
    d = abs(a - b) % 180
    return min(d, 180 - d)


def too_flat(length: float, width: float, diameter: float) -> bool:
    """Whether a cluster is too flat to be (part of) the near half of an upright cylinder of
    ``diameter``: an arc of a circle bulges from its chord c by the sagitta r - sqrt(r^2 - c^2/4)
    wherever along the circle it lies, and the cluster's lesser extent is that bulge. The open
    door's green slab, 2 mm deep over a 4.4 cm chord (a bottle's arc: 8.8 mm), was taken for the
    bottle on the counter, and the belief moved the bottle 70 cm (popcorn seed 37). Short arcs
    (a sliver at the picture's edge) bulge too little to tell."""
    r = diameter / 2
    c = min(length, diameter)
    sagitta = r - math.sqrt(max(0.0, r * r - c * c / 4))
    return sagitta > 0.005 and width < 0.4 * sagitta


def classify(hue: float, saturation: float, height: float, length: float, width: float,
             templates: dict[str, Template] = TEMPLATES, cut: bool = False) -> tuple[str | None, float]:
    """Nearest template by colour and size; None when nothing is close enough. ``cut``: the
    cluster touches the picture's border, so its horizontal sizes are only lower bounds."""
    best, best_d = None, math.inf
    for name, t in templates.items():
        if saturation < t.min_saturation * 0.6 or (t.round and too_flat(length, width, t.length)):
            continue
        d = (hue_distance(hue, t.hue) / 12.0) ** 2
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
                   normals: np.ndarray | None = None, skip=None,
                   templates: dict[str, Template] | None = None) -> list[Detection]:
    """Clusters of points standing on ``plane``, each with colour/size features, a category (the
    nearest of ``templates``, default :data:`TEMPLATES`) and its colour's name.

    A cluster's horizontal position is the centre of its top face (points within a few mm of its
    top whose normals point up) where that face is seen whole: a camera above the objects sees
    their tops entire, but only their near sides."""
    pts = frame.points() if points is None else points
    nz = np.abs((surface_normals(pts) if normals is None else normals)[..., 2])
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
        hue = circular_median(vivid[:, 0].astype(float))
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
            axis = np.array([*evecs[:, 1], 0.0]) if length > ELONGATED * max(width, 1e-6) else None
        else:
            length = width = 0.0
            axis = None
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
        category, dist = classify(hue, saturation, height, length, width, templates=templates or TEMPLATES,
                                  cut=not inside_image)
        centred = False
        flat_top = (p[:, 2] > top - 0.004) & (nz_own > 0.9)
        model = Template.of(category, templates)
        if flat_top.sum() >= 8 and inside_image and not (model is not None and model.round):
            # (a round top's far rim borders the background: its pixels there drop out, which
            # pulls the centre nearer; round objects get the near-half correction instead)
            centre = xy[flat_top].mean(axis=0)
            centred = True
        out.append(Detection(category=category, position=np.array([*centre, plane.height + height / 2]),
                             height=height, length=length, width=width, hue=hue, saturation=saturation,
                             pixels=int(own.sum()), distance=dist, bottom=bottom, centred=centred,
                             colour=name_of(colour), axis=axis))
    return out


def circular_median(h: np.ndarray) -> float:
    if len(h) == 0:
        return 0.0
    ang = h / 180.0 * 2 * np.pi
    mean = math.atan2(np.sin(ang).mean(), np.cos(ang).mean())
    dev = (ang - mean + np.pi) % (2 * np.pi) - np.pi
    return float(((mean + np.median(dev)) % (2 * np.pi)) / (2 * np.pi) * 180.0)
