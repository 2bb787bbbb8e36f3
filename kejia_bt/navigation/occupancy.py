"""The occupancy map: log-odds in a quadtree, updated from scans, thresholded, scored, saved as PNG.

:class:`MapGeometry` and the hit-point packing live in :mod:`.grid` (the likelihood field needs
them too, and this module scores maps with the likelihood field); they are importable from here too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from kejia_bt.navigation.floorplan import FloorPlan
from kejia_bt.navigation.geometry import Pose2D, Rect
from kejia_bt.navigation.grid import HIT_SCALE, MapGeometry, pack_offsets, unpack_offsets  # noqa: F401  (also named here)
from kejia_bt.navigation.interfaces import LaserScan
from kejia_bt.navigation.likelihood import LikelihoodField
from kejia_bt.navigation.quadtree import QuadTree

UNKNOWN, FREE, OCCUPIED = -1, 0, 1


@dataclass(frozen=True)
class LogOdds:
    """Inverse sensor model, in log-odds, quantised to int8 steps of ``unit``.

    Quantisation and the clamp make free space saturate after a few sweeps, so that large
    areas become homogeneous and merge into single quadtree leaves.
    """

    unit: float = 0.05
    hit: float = 0.85  # p = 0.70
    miss: float = -0.4  # p = 0.40
    low: float = -2.0  # clamp (p = 0.12)
    high: float = 3.5  # clamp (p = 0.97)
    occupied_above: float = 0.5
    free_below: float = -0.3

    def units(self, value: float) -> int:
        return int(round(value / self.unit))


class ScanRays:
    """A scan's beams sampled in the base frame once, to be traced from many poses (particles).

    Each beam marks the cells it crosses free and its end cell occupied; a beam without a
    return marks cells free up to ``max_free`` (default: the sensor's range). Samples lie
    ``step`` cells apart and stop short of the end cell.
    """

    def __init__(self, scan: LaserScan, resolution: float, max_free: float | None = None, step: float = 0.7,
                 beams: np.ndarray | None = None) -> None:
        ranges, angles = scan.ranges, scan.angles
        if beams is not None:
            ranges, angles = ranges[beams], angles[beams]
        hit = np.isfinite(ranges) & (ranges >= scan.range_min) & (ranges <= scan.range_max)
        reach = np.where(hit, ranges, scan.range_max if max_free is None else max_free)
        m = scan.mount
        a = angles + m.theta
        d = np.column_stack((np.cos(a), np.sin(a)))
        h = step * resolution
        n = np.maximum(np.ceil(reach / h).astype(np.int64), 1)
        beam = np.repeat(np.arange(len(reach)), n)
        t = (np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)) * h
        keep = t < reach[beam] - 0.5 * resolution
        beam, t = beam[keep], t[keep]
        self.free = np.column_stack((m.x + t * d[beam, 0], m.y + t * d[beam, 1]))
        self.ends = np.column_stack((m.x + reach[hit] * d[hit, 0], m.y + reach[hit] * d[hit, 1]))

    def cells(self, geometry: MapGeometry, pose: Pose2D) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The cells seen from ``pose``: flat row-major indices of the free ones and of the
        occupied ones (occupied wins), and the mean end point in each occupied cell ``(K, 2)``."""
        rows, cols = geometry.shape
        ends = pose.transform(self.ends)
        r, c = geometry.cell_of(ends)
        ok = geometry.inside(r, c)
        occ, inverse = np.unique(r[ok] * cols + c[ok], return_inverse=True)
        count = np.bincount(inverse, minlength=len(occ))
        mean = np.column_stack((np.bincount(inverse, ends[ok, 0], len(occ)), np.bincount(inverse, ends[ok, 1], len(occ)))) / count[:, None]
        r, c = geometry.cell_of(pose.transform(self.free))
        ok = geometry.inside(r, c)
        free = np.zeros(rows * cols, bool)
        free[r[ok] * cols + c[ok]] = True
        free[occ] = False
        return np.flatnonzero(free), occ, mean


def trace_scan(geometry: MapGeometry, pose: Pose2D, scan: LaserScan, max_free: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Cells a scan from ``pose`` sees free and occupied, as flat row-major indices."""
    free, occ, _ = ScanRays(scan, geometry.resolution, max_free).cells(geometry, pose)
    return free, occ


class OccupancyMap:
    """A log-odds occupancy map stored as quadtrees.

    Two quadtrees over the same cells: ``tree`` holds the log-odds (int8), ``hits`` where in
    its cell the beams that hit it ended on average (int16, zero for cells never hit). The
    second is GMapping's per-cell mean hit point: scan matching and localisation measure
    distances to it, not to the cell's centre, which removes the half-cell bias of a plain
    occupancy grid; it is zero almost everywhere, so it merges as well as the first.
    The working form for updates is a dense grid decoded on demand (one at a time); what is
    kept (per particle while mapping) is the quadtrees.

    Args:
        geometry: the grid's placement.
        tree: the log-odds quadtree (int8 in ``model.unit`` steps); unknown everywhere if None.
        hits: the mean-hit-point quadtree (see :func:`pack_offsets`); cell centres if None.
        model: the inverse sensor model.
    """

    def __init__(self, geometry: MapGeometry, tree: QuadTree | None = None, model: LogOdds | None = None,
                 hits: QuadTree | None = None) -> None:
        self.geometry = geometry
        self.model = model or LogOdds()
        self.tree = tree if tree is not None else QuadTree.from_grid(np.zeros(geometry.shape, np.int8))
        self.hits = hits if hits is not None else QuadTree.from_grid(np.zeros(geometry.shape, np.int16), depth=self.tree.depth)
        self._ternary: np.ndarray | None = None

    # -- values ----------------------------------------------------------------------------
    @property
    def resolution(self) -> float:
        return self.geometry.resolution

    @property
    def shape(self) -> tuple[int, int]:
        return self.geometry.shape

    def logodds(self) -> np.ndarray:
        """The dense int8 grid (rows, cols), in ``model.unit`` steps."""
        return self.tree.to_grid(self.shape)

    def hit_words(self) -> np.ndarray:
        """The dense int16 grid of packed mean-hit offsets."""
        return self.hits.to_grid(self.shape)

    def set_grids(self, logodds: np.ndarray, hits: np.ndarray | None = None) -> None:
        self.tree = QuadTree.from_grid(logodds.astype(np.int8), fill=0, depth=self.tree.depth)
        if hits is not None:
            self.hits = QuadTree.from_grid(hits.astype(np.int16), fill=0, depth=self.tree.depth)
        self._ternary = None

    def ternary(self) -> np.ndarray:
        """int8 grid of UNKNOWN (-1), FREE (0), OCCUPIED (1) (cached until the map changes)."""
        if self._ternary is None:
            self._ternary = ternary(self.logodds(), self.model)
        return self._ternary

    def occupied(self) -> np.ndarray:
        return self.ternary() == OCCUPIED

    def free(self) -> np.ndarray:
        return self.ternary() == FREE

    def hit_points(self) -> np.ndarray:
        """The mean hit point of every cell (its centre where never hit), ``(rows, cols, 2)`` metres."""
        return hit_points(self.geometry, self.hit_words())

    def copy(self) -> OccupancyMap:
        return OccupancyMap(self.geometry, self.tree.copy(), self.model, self.hits.copy())

    # -- updating --------------------------------------------------------------------------
    def integrate(self, pose: Pose2D, scan: LaserScan, max_free: float | None = None) -> None:
        """Add one scan taken at ``pose`` (a map-frame pose of the base)."""
        grid, hits = self.logodds(), self.hit_words()
        integrate_into(grid, hits, self.geometry, self.model, pose, scan, max_free)
        self.set_grids(grid, hits)

    # -- construction and export -----------------------------------------------------------
    @classmethod
    def from_floorplan(cls, plan: FloorPlan, resolution: float = 0.05, margin: float = 0.4, model: LogOdds | None = None) -> OccupancyMap:
        """The true map: obstacles occupied, the rest of the flat free, outside unknown; the hit
        points of cells along obstacle surfaces lie on the surfaces."""
        model = model or LogOdds()
        g = MapGeometry.around(plan, resolution, margin)
        occ = plan.rasterise(resolution, g.origin, g.shape)
        centres = g.centre(*np.indices(g.shape))
        inside = plan.inside(centres[..., 0], centres[..., 1])
        labels = np.full(g.shape, UNKNOWN, np.int8)
        labels[inside] = FREE
        labels[occ] = OCCUPIED
        m = cls.from_ternary(g, labels, model)
        m.set_grids(m.logodds(), surface_hits(plan, g, occ))
        return m

    @classmethod
    def from_ternary(cls, geometry: MapGeometry, labels: np.ndarray, model: LogOdds | None = None,
                     hits: QuadTree | None = None) -> OccupancyMap:
        model = model or LogOdds()
        grid = np.zeros(labels.shape, np.int8)
        grid[labels == FREE] = model.units(model.low)
        grid[labels == OCCUPIED] = model.units(model.high)
        m = cls(geometry, None, model, hits)
        m.set_grids(grid)
        return m

    def thresholded(self) -> OccupancyMap:
        """The same map with every cell saturated free / occupied / unknown, hit points kept only
        in occupied cells: what localisation and planning read, and what merges best."""
        words = np.where(self.occupied(), self.hit_words(), 0).astype(np.int16)
        m = OccupancyMap.from_ternary(self.geometry, self.ternary(), self.model)
        m.set_grids(m.logodds(), words)
        return m

    def image(self, trails: list[np.ndarray] | None = None, scale: int = 1) -> np.ndarray:
        """A BGR image in ROS map_saver's grey levels (free 254, occupied 0, unknown 205), north up,
        ``scale`` pixels a cell, with optional trails ``(N, 2)`` in metres drawn in colour."""
        t = self.ternary()
        img: np.ndarray = np.full(t.shape, 205, np.uint8)
        img[t == FREE] = 254
        img[t == OCCUPIED] = 0
        img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
        if scale > 1:
            img = cv2.resize(img, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
        colours = [(0, 0, 220), (220, 60, 0), (0, 160, 0)]
        g = self.geometry
        for i, trail in enumerate(trails or []):
            xy = np.asarray(trail, float)[:, :2]
            px = (xy - np.array(g.origin)) / g.resolution * scale
            pts = np.round(px).astype(np.int32).reshape(-1, 1, 2)
            cv2.polylines(img, [pts], False, colours[i % len(colours)], max(1, scale // 3), cv2.LINE_AA)
        return img[::-1].copy()

    def save_png(self, path: str | Path, trails: list[np.ndarray] | None = None, scale: int = 1) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        if not cv2.imwrite(str(path), self.image(trails, scale)):
            raise OSError(f"could not write {path}")
        return path

    # -- memory ----------------------------------------------------------------------------
    @property
    def nbytes(self) -> int:
        """Bytes of the quadtrees' leaves (log-odds and hit points)."""
        return self.tree.nbytes + self.hits.nbytes

    @property
    def grid_nbytes(self) -> int:
        """Bytes of plain grids of the same cells and types (int8 log-odds, int16 hit points)."""
        return self.shape[0] * self.shape[1] * (self.tree.values.itemsize + self.hits.values.itemsize)

    def __repr__(self) -> str:
        return (f"OccupancyMap({self.shape[1]}x{self.shape[0]} cells of {self.resolution} m, "
                f"{len(self.tree)}+{len(self.hits)} leaves, {self.nbytes} bytes; grids {self.grid_nbytes})")


def ternary(grid: np.ndarray, model: LogOdds) -> np.ndarray:
    t = np.full(grid.shape, UNKNOWN, np.int8)
    t[grid <= model.units(model.free_below)] = FREE
    t[grid >= model.units(model.occupied_above)] = OCCUPIED
    return t


def hit_points(geometry: MapGeometry, words: np.ndarray) -> np.ndarray:
    dx, dy = unpack_offsets(words)
    rows, cols = np.indices(words.shape)
    res = geometry.resolution
    return np.stack((geometry.origin[0] + (cols + 0.5 + dx) * res, geometry.origin[1] + (rows + 0.5 + dy) * res), axis=-1)


def surface_hits(plan: FloorPlan, geometry: MapGeometry, occ: np.ndarray) -> np.ndarray:
    """Packed hit offsets putting each occupied cell next to free space on the nearest obstacle
    surface that faces free space."""
    free = ~occ
    edge = occ & (np.roll(free, 1, 0) | np.roll(free, -1, 0) | np.roll(free, 1, 1) | np.roll(free, -1, 1))
    r, c = np.nonzero(edge)
    centre = geometry.centre(r, c)
    best = centre.copy()
    bestd = np.full(len(r), np.inf)
    eps = 1e-3
    for shape in plan.obstacles:
        if isinstance(shape, Rect):
            inside = shape.contains(centre[:, 0], centre[:, 1])
            cands: list[np.ndarray] = [np.column_stack((np.full(len(r), v), centre[:, 1])) for v in (shape.x0, shape.x1)]
            cands += [np.column_stack((centre[:, 0], np.full(len(r), v))) for v in (shape.y0, shape.y1)]
            outward: list[tuple[float, float] | None] = [(-eps, 0.0), (eps, 0.0), (0.0, -eps), (0.0, eps)]
        else:
            inside = shape.contains(centre[:, 0], centre[:, 1])
            v = centre - np.array(shape.center)
            n = np.linalg.norm(v, axis=1, keepdims=True)
            u = np.where(n > 1e-9, v / np.maximum(n, 1e-9), np.array([1.0, 0.0]))
            cands = [np.array(shape.center) + shape.r * u]
            outward = [None]
        for cand, out in zip(cands, outward, strict=True):
            probe = cand + (np.array(out) if out is not None else eps * u)
            faces_free = plan.clearance(probe[:, 0], probe[:, 1]) > 0
            d = np.hypot(*(cand - centre).T)
            better = inside & faces_free & (d < bestd)
            best[better], bestd[better] = cand[better], d[better]
    words = np.zeros(occ.shape, np.int16)
    off = (best - centre) / geometry.resolution
    words[r, c] = pack_offsets(off[:, 0], off[:, 1])
    return words


def integrate_into(grid: np.ndarray, hits: np.ndarray | None, geometry: MapGeometry, model: LogOdds, pose: Pose2D,
                   scan: LaserScan | ScanRays, max_free: float | None = None) -> None:
    """Add one scan (or its pre-sampled rays) to dense row-major grids in place: int8 log-odds
    and, if given, int16 packed hit points."""
    for g in (grid, hits):
        if g is not None and not g.flags.c_contiguous:
            raise ValueError("integrate_into needs C-contiguous grids (it writes through flat views)")
    rays = scan if isinstance(scan, ScanRays) else ScanRays(scan, geometry.resolution, max_free)
    free, occ, mean = rays.cells(geometry, pose)
    apply_scan(grid.reshape(-1), None if hits is None else hits.reshape(-1), free, occ, occ, mean, geometry, model)


def apply_scan(logodds: np.ndarray, hits: np.ndarray | None, free: np.ndarray, occ: np.ndarray, occ_cells: np.ndarray,
               mean: np.ndarray, geometry: MapGeometry, model: LogOdds, hit_rate: float = 0.05) -> None:
    """Apply one scan's cells to flat arrays in place (row-major or Z-order: ``free`` and ``occ``
    index them); ``occ_cells`` are the occupied cells' row-major indices, ``mean`` their mean end
    points. Hit points move by a running mean with weight ``hit_rate`` in cells already occupied
    and jump to the new mean in cells hit for the first time."""
    lo, hi = model.units(model.low), model.units(model.high)
    was = logodds[occ] >= model.units(model.occupied_above)
    logodds[free] = np.maximum(logodds[free].astype(np.int16) + model.units(model.miss), lo).astype(np.int8)
    logodds[occ] = np.minimum(logodds[occ].astype(np.int16) + model.units(model.hit), hi).astype(np.int8)
    if hits is None:
        return
    cols = geometry.shape[1]
    res = geometry.resolution
    r, c = occ_cells // cols, occ_cells % cols
    ox = (mean[:, 0] - geometry.origin[0]) / res - (c + 0.5)
    oy = (mean[:, 1] - geometry.origin[1]) / res - (r + 0.5)
    px, py = unpack_offsets(hits[occ])
    ox = np.where(was, px + hit_rate * (ox - px), ox)
    oy = np.where(was, py + hit_rate * (oy - py), oy)
    hits[occ] = pack_offsets(ox, oy)


def map_error(m: OccupancyMap, plan: FloorPlan) -> dict[str, float]:
    """Score a map against the true floor plan (rasterised at the map's own cells).

    Returns:
        surface_mean_m, surface_p95_m: distance from the hit point of each occupied map cell on
            a surface (next to a cell that is not occupied) to the nearest true obstacle surface.
        missing_surface: fraction of visible true surface cells (occupied, next to free space)
            with no occupied map cell within one cell.
        mislabelled: fraction of known map cells (inside the flat) whose label is wrong by more
            than one cell (free where the truth is occupied and vice versa).
        coverage: fraction of the truly free cells the map knows.
    """
    g = m.geometry
    truth = plan.rasterise(g.resolution, g.origin, g.shape)
    centres = g.centre(*np.indices(g.shape))
    inside = plan.inside(centres[..., 0], centres[..., 1])
    t = m.ternary()
    occ, free = t == OCCUPIED, t == FREE
    kernel = np.ones((3, 3), np.uint8)
    near_truth_occ = cv2.dilate(truth.astype(np.uint8), kernel) > 0
    near_truth_free = cv2.dilate((~truth & inside).astype(np.uint8), kernel) > 0
    surface = truth & near_truth_free & inside
    near_map_occ = cv2.dilate(occ.astype(np.uint8), kernel) > 0
    field = LikelihoodField.of(OccupancyMap.from_floorplan(plan, g.resolution))
    exposed = occ & (cv2.erode(occ.astype(np.uint8), cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))) == 0)
    d = field.distance(m.hit_points()[exposed & inside])
    known = (occ | free) & inside
    wrong = (occ & ~near_truth_occ) | (free & ~near_truth_free)
    truly_free = ~truth & inside
    return {
        "surface_mean_m": float(d.mean()) if d.size else math.nan,
        "surface_p95_m": float(np.percentile(d, 95)) if d.size else math.nan,
        "missing_surface": float((surface & ~near_map_occ).sum() / max(surface.sum(), 1)),
        "mislabelled": float((wrong & known).sum() / max(known.sum(), 1)),
        "coverage": float((known & truly_free).sum() / max(truly_free.sum(), 1)),
    }
