"""The oven in a head-camera frame: its pose from its flat top and front face, the door's angle, the
display's state, and what stands in its cavity (seen through the open door).

``geom`` everywhere is the oven's model (:class:`sim.env.oven.OvenGeometry`, duck-typed: this
module needs numpy and OpenCV only).
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from sim.perception.frame import TEMPLATES, Detection, Frame, OvenPercept, Plane, Template
from sim.perception.surfaces import circular_median, horizontal_planes, hue_distance, surface_normals

# ---- the oven -----------------------------------------------------------------------------------
DISPLAY_HUES = {"heating": 14.0, "done": 65.0}  # OpenCV hue of the glowing display


#: m: the least depth (across its back edge) a flat top must show to be the oven's body (0.36 m
#: deep); an open door's top edge, 2.5 cm thick, seen with the body's top off the picture, made
#: an oven 32 cm off with its door read 27 degrees open instead of 80
MIN_TOP_DEPTH = 0.08


def find_oven(frame: Frame, geom, points: np.ndarray | None = None, camera_xy=None,
              planes: list[Plane] | None = None, normals: np.ndarray | None = None) -> OvenPercept | None:
    """The oven standing on a plane below it: its pose from its flat top, its door angle from
    the points in front of its body, its display state from the display's pixels.

    ``geom`` is the oven's model (:class:`sim.env.oven.OvenGeometry`); ``camera_xy`` the camera's
    position (the oven's front is the side facing it)."""
    pts = frame.points() if points is None else points
    s = geom.s
    tall = s.feet + s.height
    normals = surface_normals(pts) if normals is None else normals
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
        # body whatever the door does (the door swings in front of the front face): fit a line.
        # Where the top runs off the picture's top border the back edge is not seen (the head
        # looking down at the counter): then its front edge, half the depth nearer
        cols = np.flatnonzero(body_top.any(axis=0))
        lo, hi = np.percentile(cols, [12, 88])
        cols = cols[(cols >= lo) & (cols <= hi)]
        rows = body_top[:, cols].argmax(axis=0)
        back_seen = float(np.mean(rows == 0)) < 0.3
        if not back_seen:
            rows = body_top.shape[0] - 1 - body_top[::-1, cols].argmax(axis=0)
        edge = pts[rows, cols][:, :2]
        edge = edge[np.isfinite(edge).all(axis=1)]
        if len(edge) < 8:
            continue
        vx, vy, x0, y0 = cv2.fitLine(edge.astype(np.float32), cv2.DIST_HUBER, 0, 0.01, 0.01).reshape(-1)
        d = np.array([vx, vy], float)
        cam = np.asarray(camera_xy if camera_xy is not None else camera_floor_xy(frame))
        n = np.array([-d[1], d[0]])
        if np.dot(cam - np.array([x0, y0]), n) < 0:
            n = -n  # the front faces the camera
        # lateral centre: the middle of the top's extent along the edge
        pix = np.argwhere(body_top)
        xy_all = pts[pix[:, 0], pix[:, 1], :2]
        finite = np.isfinite(xy_all).all(axis=1)
        pix, xy_all = pix[finite], xy_all[finite]
        across = xy_all @ n
        if len(xy_all) < 20 or np.percentile(across, 95) - np.percentile(across, 5) < MIN_TOP_DEPTH:
            continue  # a strip, not the body's top: an open door's top edge (the body's cut off)
        along = (xy_all - np.array([x0, y0])) @ d
        a_lo, a_hi = np.percentile(along, [1, 99])
        mid = 0.5 * (a_lo + a_hi)
        if a_hi - a_lo < 0.8 * s.width:  # partly out of view or hidden: trust the end seen whole
            lo_cut, hi_cut = (_end_cut(frame, pix, along, end) for end in (a_lo, a_hi))
            if lo_cut != hi_cut:
                mid = a_hi - s.width / 2 if lo_cut else a_lo + s.width / 2
            else:
                mid = a_lo + s.width / 2 if abs(a_lo) < abs(a_hi) else a_hi - s.width / 2
        centre = np.array([x0, y0]) + d * mid + (n if back_seen else -n) * (s.depth / 2)
        yaw = math.atan2(n[1], n[0])
        centre, yaw, front_seen = _refine_with_front(pts, centre, yaw, geom, support.height, normals=normals)
        # the back edge's line can be off (a side edge in it, the oven seen from aside: 0.3 rad):
        # the front face is looked for turned either way from it too
        for turn in (0.25, -0.25, 0.5, -0.5):
            if front_seen:
                break
            c2, y2, front_seen = _refine_with_front(pts, centre, yaw + turn, geom, support.height, normals=normals)
            if front_seen:
                centre, yaw = c2, y2
        if not front_seen:
            continue  # no front face where this pose puts it (a door's top edge taken for the back edge)
        if not _stands_on(pts, support, centre, s):
            continue  # (a top at the oven's height over nothing: the held cup's rim, the gripper)
        if not _top_explained(frame, top.mask, centre, yaw, top.height, geom):
            continue  # (the model's top lies where the picture shows something else)
        oven = OvenPercept(position=centre, yaw=yaw, top=top.height, door_angle=None, display=None)
        oven.door_angle = _door_angle(pts, oven, geom, support.height)
        oven.display = _display_state(frame, pts, oven, geom, support.height)
        return oven
    return None


def _end_cut(frame: Frame, pix: np.ndarray, along: np.ndarray, end: float, band: float = 0.006,
             step: int = 3, margin: int = 4) -> bool:
    """Whether the top's end at ``end`` (m along its back edge) is where the picture stops
    showing it rather than where it stops. The end's pixels (the top's within ``band`` of that
    end or past it) are cut when they reach within ``margin`` pixels of the picture's border on
    their outward side (away from the top's middle: normals, and so planes, end a pixel or two
    short of the border), or when a third of them, moved ``step`` pixels further out, fall on
    something nearer the camera (the hand, a held cup). With the oven at the picture's edge,
    the top's end by the border was once taken for the body's: the oven 30 cm off along its
    front, its door (87 degrees open) read shut, and put_in refused it as in the way (kitchen
    94 of bench/skills.py)."""
    outward = np.sign(end - float(np.median(along))) or 1.0
    ends = pix[(along - end) * outward >= -band]
    if len(ends) == 0:
        return True
    out = ends.mean(axis=0) - pix.mean(axis=0)
    norm = float(np.linalg.norm(out))
    if norm < 1e-6:
        return False
    out /= norm
    h, w = frame.depth.shape
    for axis, size in ((0, h), (1, w)):
        if out[axis] <= -0.3 and ends[:, axis].min() <= margin:
            return True
        if out[axis] >= 0.3 and ends[:, axis].max() >= size - 1 - margin:
            return True
    probe = np.round(ends + out * step).astype(int)
    inside = (probe[:, 0] >= 0) & (probe[:, 0] < h) & (probe[:, 1] >= 0) & (probe[:, 1] < w)
    here = frame.depth[ends[inside, 0], ends[inside, 1]].astype(float)
    there = frame.depth[probe[inside, 0], probe[inside, 1]].astype(float)
    nearer = (there > 0) & (there < here - 0.03)
    return bool(nearer.sum() >= len(ends) / 3)


#: the least share of the model's top, where the picture shows it unhidden, that the top's plane
#: must cover: looking down at a door opened wide, its top edge taken for the top's front edge
#: put an oven 35 cm in front of the real one, its door read 5 degrees open (the real one 89),
#: and put_in refused the door as in the way (popcorn seed 45)
MIN_TOP_COVER = 0.5


def _top_explained(frame: Frame, top_mask: np.ndarray, centre: np.ndarray, yaw: float, height: float, geom,
                   n: int = 9) -> bool:
    """Whether the picture shows the top of the oven at this pose where the pose puts it: of an
    ``n`` x ``n`` grid over the model's top, the points that fall in the picture and are not
    hidden (nothing seen nearer), at least :data:`MIN_TOP_COVER` on the top's plane (within a
    pixel). With fewer than 8 such points (the top mostly out of the picture or hidden) the
    picture cannot tell: True."""
    h, w = top_mask.shape
    gx, gy = np.meshgrid(np.linspace(geom.x0 + 0.02, geom.x1 - 0.02, n), np.linspace(geom.y0 + 0.02, geom.y1 - 0.02, n))
    pose = OvenPercept(position=np.asarray(centre, float), yaw=yaw, top=height, door_angle=None, display=None)
    xy = local_to_world(np.stack((gx.ravel(), gy.ravel()), axis=-1), pose)
    cam = np.column_stack((xy, np.full(len(xy), height))) @ frame.extrinsic[:, :3].T + frame.extrinsic[:, 3]
    depth = cam[:, 2]
    uvw = cam @ frame.intrinsic.T
    with np.errstate(divide="ignore", invalid="ignore"):
        u, v = uvw[:, 0] / uvw[:, 2], uvw[:, 1] / uvw[:, 2]
    inside = (depth > 0) & (u >= 0) & (u < w) & (v >= 0) & (v < h)
    ui, vi = u[inside].astype(int), v[inside].astype(int)
    measured = frame.depth[vi, ui].astype(float)
    unhidden = ~((measured > 0) & (measured < depth[inside] - 0.03))  # (the hand, a held cup nearer)
    near = cv2.dilate(top_mask.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    seen = int(unhidden.sum())
    covered = int(near[vi[unhidden], ui[unhidden]].sum())
    return seen < 8 or covered >= MIN_TOP_COVER * seen


def _stands_on(pts: np.ndarray, support: Plane, centre: np.ndarray, spec) -> bool:
    """Whether the support plane is seen round the oven's footprint at ``centre``: an oven
    stands on it. Something the hand holds at the oven's height, in front of the counter, once
    made an oven float 60 cm off it."""
    sup = pts[support.mask][:, :2]
    sup = sup[np.isfinite(sup).all(axis=1)]
    if len(sup) == 0:
        return False
    return float(np.min(np.linalg.norm(sup - centre, axis=1))) <= spec.depth / 2 + 0.10


def _refine_with_front(pts: np.ndarray, centre: np.ndarray, yaw: float, geom, base: float, rounds: int = 2,
                       normals: np.ndarray | None = None):
    """Refine the oven's yaw and depth from its front face (panel and closed door: a vertical
    plane that faces the camera, far larger in the picture than the top's back edge). Returns
    the centre, the yaw and whether the face was found where the pose puts it."""
    s = geom.s
    z = pts[..., 2]
    n = surface_normals(pts) if normals is None else normals
    band = (np.isfinite(z) & (z > base + s.feet + 0.03) & (z < base + s.feet + s.height - 0.03)
            & (np.abs(n[..., 2]) < 0.3))
    p = pts[band][:, :2]
    if len(p) < 30:
        return centre, yaw, False
    found = False
    for i in range(rounds):
        oven = OvenPercept(position=centre, yaw=yaw, top=0.0, door_angle=None, display=None)
        local = _to_local(p, oven)
        if i == 0:
            shift = _face_offset(local, geom)
            if shift:  # the face stands off where the top's edge put it: the centre goes with it
                centre = centre + np.array([math.cos(yaw), math.sin(yaw)]) * shift
                local[:, 0] -= shift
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
        found = True
    return centre, yaw, found


def _face_offset(local: np.ndarray, geom, reach: float = 0.15) -> float:
    """How far (m, along the oven's front) the control panel's face stands from where the pose
    puts it, when it is not within the first round's band: the densest 1 cm slice of the
    vertical points beside the panel, within ``reach`` of the face's place; 0 when the face is
    where it should be or no slice is dense enough. (With the oven pushed back against the wall,
    the wall's points joined the top's back edge: the centre fell 9 cm behind the oven, the front
    was not found, and no oven was seen from then on: wait saw no display.)"""
    s = geom.s
    beside = (local[:, 1] > geom.y1 - s.panel + 0.01) & (local[:, 1] < geom.y1 - 0.005)
    x = local[beside, 0] - geom.face_x
    if np.count_nonzero(np.abs(x) < 0.04) >= 30:
        return 0.0
    x = x[np.abs(x) < reach]
    if len(x) < 30:
        return 0.0
    counts, edges = np.histogram(x, bins=np.arange(-reach, reach + 1e-9, 0.01))
    k = int(np.argmax(counts))
    if counts[k] < 30:
        return 0.0
    return float(np.median(x[(x >= edges[k]) & (x <= edges[k + 1])]))


def wrap_angle(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi



def camera_floor_xy(frame: Frame) -> np.ndarray:
    return frame.camera_position()[:2]


def local_to_world(points_xy: np.ndarray, oven: OvenPercept) -> np.ndarray:
    """Points (N, 2) of the oven's local frame (x its front, y towards the panel) in the world's
    floor plan, by the oven's perceived pose (the inverse of :func:`_to_local`)."""
    c, s = math.cos(oven.yaw), math.sin(oven.yaw)
    p = np.asarray(points_xy, float)
    return np.stack((p[:, 0] * c - p[:, 1] * s, p[:, 0] * s + p[:, 1] * c), axis=-1) + oven.position[:2]


def _to_local(points_xy: np.ndarray, oven: OvenPercept) -> np.ndarray:
    c, s = math.cos(oven.yaw), math.sin(oven.yaw)
    d = points_xy - oven.position
    return np.stack((d[:, 0] * c + d[:, 1] * s, -d[:, 0] * s + d[:, 1] * c), axis=-1)


#: m: the least length of the door (along it, from the hinge out) its points must span to be read
MIN_DOOR_SEEN = 0.05


def _door_angle(pts: np.ndarray, oven: OvenPercept, geom, base: float) -> float | None:
    """The door's angle from the points on it. Seen from outside its swing (the door ajar, the
    camera in front) the camera sees its outer face, which stands the door's thickness off the
    hinge's line, with the handle on it; seen from inside its swing (a door wide open, the camera
    in front of the cavity) it sees the inner face, on the hinge's line itself. Which face it is,
    the line through the points says: its distance from the hinge."""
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
    # and not the cavity's front rim, in the body's front plane (seen past a door opened wide from
    # aside, it read as a door shut: 0 degrees for 89); a shut door's face stands 2.5 cm out of it
    on_door &= rel[:, 0] > 0.012
    # nor the panel's side, facing the door's free end across the gap (seen past a door opened
    # wide, its strip read as a door shut: 0 degrees for 87, kitchen 94 of bench/skills.py)
    on_door &= ~((rel[:, 0] < s.door_thickness + 0.006) & (rel[:, 1] > L - 0.02))
    cand = rel[on_door]
    if len(cand) < 20:
        return None
    radius = np.linalg.norm(cand, axis=1)
    if np.percentile(radius, 95) - np.percentile(radius, 5) < MIN_DOOR_SEEN:
        return None  # a strip (an edge of something), not a door seen along its length
    theta = np.arctan2(cand[:, 0], cand[:, 1])
    # the handle stands proud of the outer face (larger angles): the face is the lower 70 %
    face = cand[theta <= np.percentile(theta, 70)]
    if len(face) >= 10:
        vx, vy, x0, y0 = cv2.fitLine(face.astype(np.float32), cv2.DIST_HUBER, 0, 0.005, 0.01).reshape(-1)
        if abs(vx * y0 - vy * x0) < s.door_thickness / 2:  # the line runs through the hinge: the inner face
            return max(0.0, float(np.median(theta)))
    # the outer face: the lower quantile (the door's own surface, not the handle), minus the
    # angle the door's thickness makes at that distance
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
    hue = circular_median(hsv[:, 0])
    return min(DISPLAY_HUES, key=lambda k: hue_distance(hue, DISPLAY_HUES[k]))


def in_footprint(xy, oven: OvenPercept, geom, margin: float = 0.02) -> bool:
    """Whether ``xy`` is the oven's: its body, or its door where the percept has it (an open door
    stands out of the body's footprint, and was taken for an object on the counter, then for the cup)."""
    local = _to_local(np.asarray(xy, float)[None], oven)[0]
    if geom.x0 - margin <= local[0] <= geom.face_x + margin and geom.y0 - margin <= local[1] <= geom.y1 + margin:
        return True
    if oven.door_angle is None or oven.door_angle < 0.05:
        return False
    # the door: a slab from the hinge (the front's corner at y0) along (sin a, cos a), its outer
    # face towards (cos a, -sin a), as sim.env.oven builds it
    a = oven.door_angle
    rel = local - np.array([geom.x1, geom.y0])
    along = rel[0] * math.sin(a) + rel[1] * math.cos(a)
    out = rel[0] * math.cos(a) - rel[1] * math.sin(a)
    thick = geom.face_x - geom.x1
    return bool(-margin <= along <= geom.door_len + margin and -margin <= out <= thick + 0.04 + margin)


#: a blob inside the cavity's box that lies in a sheet thinner than this (m) along a wall's
#: normal, and within :data:`WALL_NEAR` of the wall, is the wall itself
WALL_SHEET = 0.008
WALL_NEAR = 0.03
WALL_RISE = 0.03


def _cavity_wall(lx: np.ndarray, ly: np.ndarray, z: np.ndarray, geom) -> bool:
    """Whether a blob's points (in the oven's frame) are one of the cavity's own walls: the back,
    the left side or the control panel block's inner face, seen a centimetre inside the box
    because the oven's pose is a centimetre off (the panel's green wall was taken for the bottle
    in the oven, popcorn seed 37). Whatever stands inside has depth across every wall's normal,
    but the pen lying down: a wall also rises :data:`WALL_RISE` and more."""
    def sheet(c: np.ndarray, walls) -> bool:
        lo, hi = np.percentile(c, [2, 98])
        middle = float(np.median(c))
        return hi - lo < WALL_SHEET and any(abs(middle - w) < WALL_NEAR for w in walls)
    lo, hi = np.percentile(z, [2, 98])
    if hi - lo < WALL_RISE:
        return False
    return sheet(ly, (geom.cavity_lo[1], geom.cavity_hi[1])) or sheet(lx, (geom.cavity_lo[0],))


def cavity_contents(frame: Frame, pts: np.ndarray, oven: OvenPercept, geom, min_pixels: int = 15,
            normals: np.ndarray | None = None, templates: dict[str, Template] | None = None):
    """What stands in the oven's cavity, seen through the open door: (detections, whether the
    cavity's floor is in view at all); the objects matched against ``templates`` (default
    :data:`TEMPLATES`)."""
    templates = templates or TEMPLATES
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
    cam = frame.camera_position()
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
        if _cavity_wall(lx[sel], ly[sel], z[sel], geom):
            continue
        p = pts[sel]
        colour = hsv[sel]
        if normals is not None:  # colour from the sides (the cup's top is its corn)
            sides = np.abs(normals[..., 2][sel]) < 0.5
            if sides.sum() >= 10:
                colour = colour[sides]
        sat = colour[:, 1].astype(float)
        vivid = colour[sat >= np.percentile(sat, 50)]
        hue = circular_median(vivid[:, 0].astype(float))
        saturation = float(np.median(vivid[:, 1]))
        height = float(np.percentile(p[:, 2], 97)) - floor
        # seen through the door, partly hidden by the oven's walls: judge by colour and height
        best, best_d = None, math.inf
        for name, t in templates.items():
            if saturation < t.min_saturation * 0.6:
                continue
            d = (hue_distance(hue, t.hue) / 12.0) ** 2 + (max(0.0, abs(height - t.height) - 0.3 * t.height) / 0.02) ** 2
            if d < best_d:
                best, best_d = name, d
        category = best if best_d <= 4.0 else None
        centre = p[:, :2].mean(axis=0)
        out.append(Detection(category=category, position=np.array([*centre, floor + height / 2]), height=height,
                             length=0.0, width=0.0, hue=hue, saturation=saturation, pixels=int(sel.sum()),
                             distance=best_d, bottom=float(p[:, 2].min())))
    # (what stands inside hides floor too: the floor in view plus the objects' footprints)
    seen = min(1.0, seen + sum(math.pi * (templates[d.category].length / 2) ** 2 for d in out if d.category)
               / ((x_hi - x_lo) * (y_hi - y_lo)))
    return out, seen
