"""The likelihood field of a map: distance from any point to the nearest obstacle hit point."""

from __future__ import annotations

import math
from typing import Protocol

import cv2
import numpy as np

from kejia_bt.navigation.grid import MapGeometry, unpack_offsets
from kejia_bt.navigation.quadtree import QuadTree


class MapLike(Protocol):
    """What a likelihood field is made of: an :class:`~kejia_bt.navigation.occupancy.OccupancyMap`."""

    geometry: MapGeometry
    hits: QuadTree

    def occupied(self) -> np.ndarray: ...


class LikelihoodField:
    """Distance to the nearest obstacle, and the beam end point model of Thrun et al.

    The nearest occupied cell of every cell comes from one labelled distance transform; the
    distance is then measured to that cell's mean hit point (GMapping's
    ``PointAccumulator::mean``), free of the half-cell bias of cell centres, and along the local
    surface normal (principal axes of the hit points of the 3x3 occupied neighbourhood): to a
    segment of half-length ``segment`` cells through the hit point, so that beams falling between
    two sparse hit points of a wall still read zero. ``log p(z) = log(z_hit * exp(-d^2 / 2 sigma^2) + z_rand)`` for a beam ending ``d``
    metres from it; points off the map count as ``max_dist`` away.

    Args:
        geometry: where the grid lies.
        occupied: boolean grid of obstacle cells.
        hits: the packed hit-point offsets (int16, see
            :func:`~kejia_bt.navigation.grid.pack_offsets`) as a grid or a quadtree;
            cell centres if None.
        sigma: end point noise, metres (sensor noise plus map error).
        max_dist: distances are capped here.
    """

    def __init__(self, geometry: MapGeometry, occupied: np.ndarray, hits: np.ndarray | QuadTree | None = None, sigma: float = 0.05,
                 z_hit: float = 0.9, z_rand: float = 0.05, max_dist: float = 1.0, segment: float = 1.0) -> None:
        self.geometry = geometry
        self.sigma = sigma
        self.z_hit, self.z_rand = z_hit, z_rand
        self.max_dist = max_dist
        rows, cols = geometry.shape
        # only surface cells (next to a cell that is not occupied) can stop a beam
        occ8 = occupied.astype(np.uint8)
        surface = occupied & (cv2.erode(occ8, _CROSS, borderType=cv2.BORDER_CONSTANT, borderValue=1) == 0)
        # table row 0: far away, for the border of cells around the map (points off the map)
        table = np.array([[1e4, 1e4, 1.0, 0.0, 0.0]], np.float32)
        labels = np.zeros((rows + 2, cols + 2), np.int32)
        if surface.any():
            _, lab = cv2.distanceTransformWithLabels((~surface).astype(np.uint8), cv2.DIST_L2, 5,
                                                     labelType=cv2.DIST_LABEL_PIXEL)
            labels[1:-1, 1:-1] = lab
            r, c = np.nonzero(surface)  # labels number the zero pixels in this (raster) order
            q = geometry.centre(r, c)
            if hits is not None:
                words = hits.lookup(r, c) if isinstance(hits, QuadTree) else hits[r, c]
                dx, dy = unpack_offsets(words)
                q = q + np.column_stack((dx, dy)) * geometry.resolution
            tx, ty, half = _tangents(q, r, c, occupied.shape, geometry.resolution, segment * geometry.resolution)
            table = np.vstack((table, np.column_stack((q, tx, ty, half)).astype(np.float32)))
        self._labels = labels.ravel()
        self._points = np.ascontiguousarray(table[:, :4])  # hit point, tangent
        self._half = np.ascontiguousarray(table[:, 4])
        self._cols = cols + 2
        self._hi = (float(cols + 1), float(rows + 1))
        # plain floats: they keep float32 points in float32 (numpy scalars would promote them)
        self._origin = (geometry.origin[0] - geometry.resolution, geometry.origin[1] - geometry.resolution)  # of the border cell
        self._inv = 1.0 / geometry.resolution
        self.floor = math.log(z_rand)

    @classmethod
    def of(cls, m: MapLike, **kwargs) -> LikelihoodField:
        return cls(m.geometry, m.occupied(), m.hits, **kwargs)

    def distance(self, xy: np.ndarray) -> np.ndarray:
        """Distance to the nearest obstacle (a segment along the surface through the nearest
        cell's hit point) from points ``(..., 2)``, capped at ``max_dist``."""
        x, y = xy[..., 0], xy[..., 1]
        fx = (x - self._origin[0]) * self._inv
        fy = (y - self._origin[1]) * self._inv
        np.minimum(np.maximum(fx, 0.0, out=fx), self._hi[0], out=fx)  # (np.clip is slower)
        np.minimum(np.maximum(fy, 0.0, out=fy), self._hi[1], out=fy)
        label = self._labels[fy.astype(np.intp) * self._cols + fx.astype(np.intp)]
        near = self._points[label]
        vx, vy = x - near[..., 0], y - near[..., 1]
        tx, ty = near[..., 2], near[..., 3]
        along = np.abs(vx * tx + vy * ty) - self._half[label]
        across = vx * ty - vy * tx
        np.maximum(along, 0.0, out=along)
        return np.minimum(np.sqrt(across * across + along * along), self.max_dist)  # (np.hypot is slower)

    def nearest(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For points ``(K, 2)``: the nearest cell's hit point ``(K, 2)``, its surface tangent
        ``(K, 2)`` and the segment's half-length ``(K,)`` (what :meth:`distance` measures to)."""
        fx = np.clip((xy[:, 0] - self._origin[0]) * self._inv, 0.0, self._hi[0])
        fy = np.clip((xy[:, 1] - self._origin[1]) * self._inv, 0.0, self._hi[1])
        label = self._labels[fy.astype(np.intp) * self._cols + fx.astype(np.intp)]
        near = self._points[label]
        return near[:, :2].astype(float), near[:, 2:4].astype(float), self._half[label].astype(float)

    def log_likelihood(self, xy: np.ndarray) -> np.ndarray:
        """Per-point log-likelihood of beam end points ``(..., 2)``."""
        d = self.distance(xy)
        return np.log(self.z_hit * np.exp(-0.5 * (d / self.sigma) ** 2) + self.z_rand)

    def score(self, xy: np.ndarray) -> np.ndarray:
        """GMapping's matching score per point: ``exp(-d^2 / sigma^2)``."""
        d = self.distance(xy)
        return np.exp(-((d / self.sigma) ** 2))


_CROSS = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
_NEIGHBOURS = np.array([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)])


def _tangents(q: np.ndarray, r: np.ndarray, c: np.ndarray, shape: tuple[int, int], resolution: float,
              half: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Surface tangent at each surface cell ``(r, c)`` (hit point ``q``) from the hit points of
    its 8 surface neighbours that lie within 1.5 cells of its own (so the far face of a thin
    wall does not count), and the half-length of the segment to measure against (0 where the
    neighbourhood is not a line: corners, isolated hits)."""
    rows, cols = shape
    index = np.full((rows + 2, cols + 2), -1, np.intp)
    index[r + 1, c + 1] = np.arange(len(r))
    nb = index[r[:, None] + 1 + _NEIGHBOURS[:, 0], c[:, None] + 1 + _NEIGHBOURS[:, 1]]  # (K, 8)
    d = q[nb] - q[:, None, :]
    ok = (nb >= 0) & ((d**2).sum(axis=2) < (1.5 * resolution) ** 2)
    d *= ok[..., None]
    n = ok.sum(axis=1) + 1.0
    mx, my = d[..., 0].sum(axis=1) / n, d[..., 1].sum(axis=1) / n
    cxx = (d[..., 0] ** 2).sum(axis=1) / n - mx * mx
    cyy = (d[..., 1] ** 2).sum(axis=1) / n - my * my
    cxy = (d[..., 0] * d[..., 1]).sum(axis=1) / n - mx * my
    angle = 0.5 * np.arctan2(2 * cxy, cxx - cyy)
    spread = np.sqrt((cxx - cyy) ** 2 + 4 * cxy**2)
    major, minor = (cxx + cyy + spread) / 2, (cxx + cyy - spread) / 2
    line = (n >= 2) & (minor < 0.05 * np.maximum(major, 1e-12))
    return np.cos(angle), np.sin(angle), np.where(line, half, 0.0)


def transform_points(poses: np.ndarray, points: np.ndarray, dtype=np.float64) -> np.ndarray:
    """Base-frame points ``(B, 2)`` seen from each pose ``(N, 3)``: ``(N, B, 2)`` in the map frame
    (float32 halves the time of the many-particle lookups; a micrometre at 10 m)."""
    p = poses.astype(dtype, copy=False)
    q = points.astype(dtype, copy=False)
    c, s = np.cos(p[:, 2])[:, None], np.sin(p[:, 2])[:, None]
    out = np.empty((len(p), len(q), 2), dtype)
    out[..., 0] = p[:, 0:1] + c * q[None, :, 0] - s * q[None, :, 1]
    out[..., 1] = p[:, 1:2] + s * q[None, :, 0] + c * q[None, :, 1]
    return out
