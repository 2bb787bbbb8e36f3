"""GMapping-style Rao-Blackwellised particle filter SLAM with one quadtree map per particle.

Each particle carries a pose, a log weight, its own occupancy map (a quadtree) and its
trajectory. On every update (after the base moved ``linear_update`` metres or turned
``angular_update`` radians, as GMapping's ``linearUpdate``/``angularUpdate``):

1. its pose is drawn from the odometry motion model;
2. the scan matcher moves it to where the scan best fits its own map (the improved proposal of
   Grisetti et al. 2007: the matched pose replaces the odometry guess when the match is good),
   and a point-to-line least-squares step polishes the match;
3. its weight grows by the scan's log-likelihood at that pose in its map;
4. when the effective sample size drops below ``resample_threshold * N``, particles are
   resampled (low variance), copies sharing the parent's quadtree until it changes;
5. each surviving pose adds the scan to its own map.

A particle's map lives as a quadtree; a dense grid is decoded for one particle at a time, so the
memory that grows with the particle count is the quadtrees' (``memory()`` reports both).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from kejia_bt.navigation.geometry import Pose2D
from kejia_bt.navigation.interfaces import LaserScan, Odometry
from kejia_bt.navigation.likelihood import LikelihoodField, transform_points
from kejia_bt.navigation.motion import MotionNoise, decompose, moved, sample
from kejia_bt.navigation.occupancy import LogOdds, MapGeometry, OccupancyMap, ScanRays, apply_scan
from kejia_bt.navigation.quadtree import QuadTree, morton
from kejia_bt.navigation.scan_matching import match, refine


@dataclass
class SlamParticle:
    pose: np.ndarray
    tree: QuadTree
    hits: QuadTree
    log_weight: float = 0.0
    trail: list[tuple[float, float, float]] = field(default_factory=list)


def low_variance(weights: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """Indices drawn by systematic (low variance) resampling from normalised ``weights``."""
    positions = (rng.random() + np.arange(n)) / n
    idx = np.searchsorted(np.cumsum(weights), positions)
    return np.minimum(idx, len(weights) - 1)


class GMapping:
    """The mapper.

    Args:
        geometry: the map's cells (big enough for the flat).
        start: the pose the exploration starts from, in the frame the map will have.
        particles: the number of particles (GMapping's default is 30).
        match_beams, weight_beams: beams used for scan matching and for the weight (evenly
            subsampled); all beams go into the maps.
        sigma_match: GMapping's ``sigma`` (matching score), metres.
        sigma_likelihood: GMapping's ``lsigma`` (weights), metres.
        gain: GMapping's ``ogain``: weights are ``exp((l - max) / (gain * N))``-smoothed.
        hit_rate: weight of a new scan in a cell's running mean hit point.
        match_step: the hill climber's first step (m and rad).
        prior_xy, prior_theta: how far the match may stray from the particle's odometry pose
            (standard deviations, metres: ``a + b * trans``; radians: ``a + b * turn + c * trans``),
            weighed in the match; the particle's own motion noise already spreads the guesses.
        refine: polish each match by point-to-line least squares (see
            :func:`~kejia_bt.navigation.scan_matching.refine`); GMapping stops at the hill climb.
    """

    def __init__(self, geometry: MapGeometry, start: Pose2D | None = None, *, particles: int = 30, model: LogOdds | None = None,
                 motion: MotionNoise | None = None, match_beams: int = 90, weight_beams: int = 90, sigma_match: float = 0.05,
                 sigma_likelihood: float = 0.075, gain: float = 3.0, min_score: float = 0.0, linear_update: float = 0.25,
                 angular_update: float = 0.25, resample_threshold: float = 0.5, max_free: float | None = None, refine: bool = True,
                 hit_rate: float = 0.05, match_step: float = 0.03, prior_xy: tuple[float, float] = (0.01, 0.05),
                 prior_theta: tuple[float, float, float] = (0.01, 0.05, 0.02),
                 seed: int = 0) -> None:
        self.geometry = geometry
        self.model = model or LogOdds()
        self.motion = motion or MotionNoise()
        self.n = particles
        self.match_beams, self.weight_beams = match_beams, weight_beams
        self.sigma_match, self.sigma_likelihood = sigma_match, sigma_likelihood
        self.gain = gain
        self.min_score = min_score
        self.linear_update, self.angular_update = linear_update, angular_update
        self.resample_threshold = resample_threshold
        self.max_free = max_free
        self.refine = refine
        self.hit_rate = hit_rate
        self.match_step = match_step
        self.prior_xy, self.prior_theta = prior_xy, prior_theta
        self.rng = np.random.default_rng(seed)
        empty = OccupancyMap(geometry, None, self.model)
        start = start or Pose2D()
        self.particles = [SlamParticle(start.as_array(), empty.tree, empty.hits) for _ in range(particles)]
        self.last_odom: Odometry | None = None
        self.updates = 0
        self.resamples = 0
        self.neff: list[float] = []
        self._depth = empty.tree.depth

    # -- estimates --------------------------------------------------------------------------
    @property
    def best(self) -> SlamParticle:
        return max(self.particles, key=lambda p: p.log_weight)

    def estimate(self, odom: Odometry | None = None) -> Pose2D:
        """The best particle's pose, moved on by the odometry since its last update."""
        pose = Pose2D.of(self.best.pose)
        if odom is not None and self.last_odom is not None:
            pose = pose.compose(self.last_odom.pose.between(odom.pose))
        return pose

    def best_map(self) -> OccupancyMap:
        best = self.best
        return OccupancyMap(self.geometry, best.tree, self.model, best.hits)

    def memory(self) -> dict[str, int]:
        """Bytes of all particles' maps: as quadtrees (shared leaves counted once) and as grids."""
        seen: dict[int, int] = {}
        for p in self.particles:
            seen[id(p.tree.codes)] = p.tree.nbytes
            seen[id(p.hits.codes)] = p.hits.nbytes
        rows, cols = self.geometry.shape
        return {"quadtrees": sum(seen.values()), "grids": self.n * rows * cols * 3, "particles": self.n}

    # -- the filter ---------------------------------------------------------------------------
    def update(self, odom: Odometry, scan: LaserScan) -> bool:
        """Feed one control step's readings; returns whether the filter processed them."""
        if self.last_odom is None:
            self.last_odom = odom
            self._register(scan)
            self.updates += 1
            return True
        dist, turn = moved(self.last_odom.pose, odom.pose)
        if dist < self.linear_update and turn < self.angular_update:
            return False
        before, self.last_odom = self.last_odom.pose, odom
        poses = sample(np.array([p.pose for p in self.particles]), before, odom.pose, self.motion, self.rng)
        pts = scan.points()
        mpts = _subsample(pts, self.match_beams)
        wpts = _subsample(pts, self.weight_beams)
        rows, cols = self.geometry.shape
        occ_units = self.model.units(self.model.occupied_above)
        rot1, trans, rot2 = decompose(before, odom.pose)
        sxy = self.prior_xy[0] + self.prior_xy[1] * abs(trans)
        sth = self.prior_theta[0] + self.prior_theta[1] * (abs(rot1) + abs(rot2)) + self.prior_theta[2] * abs(trans)
        prior = (sxy, sth)
        for p, pose in zip(self.particles, poses, strict=True):
            grid = p.tree.to_grid((rows, cols))
            fieldm = LikelihoodField(self.geometry, grid >= occ_units, p.hits, sigma=self.sigma_match)
            matched, score = match(fieldm, pose, mpts, self.match_step, self.match_step, prior=prior)
            if score > self.min_score * len(mpts):
                pose = refine(fieldm, matched, pts, prior=(pose, prior)) if self.refine else matched
            p.pose = pose
            # GMapping's likelihood: a Gaussian in the end point's distance to the map's obstacle
            d = fieldm.distance(transform_points(pose[None], wpts))[0]
            p.log_weight += float(-(0.5 * (d / self.sigma_likelihood) ** 2).sum())
        w = self._normalised()
        neff = 1.0 / float((w**2).sum())
        self.neff.append(neff)
        if neff < self.resample_threshold * self.n:
            idx = low_variance(w, self.n, self.rng)
            old = self.particles
            self.particles = [SlamParticle(old[i].pose.copy(), old[i].tree, old[i].hits, 0.0, list(old[i].trail)) for i in idx]
            self.resamples += 1
        self._register(scan)
        self.updates += 1
        return True

    def _normalised(self) -> np.ndarray:
        lw = np.array([p.log_weight for p in self.particles])
        w = np.exp((lw - lw.max()) / (self.gain * self.n))
        return w / w.sum()

    def _register(self, scan: LaserScan) -> None:
        """Add the scan to every particle's map; particles with the same map and pose (copies
        made by resampling) share the result. The update runs on the quadtrees' Z-order arrays
        (no row-major grid is built)."""
        cols = self.geometry.shape[1]
        rays = ScanRays(scan, self.geometry.resolution, self.max_free)
        done: dict[tuple[int, bytes], tuple[QuadTree, QuadTree]] = {}
        old = [p.tree for p in self.particles]  # keeps ids unique while the loop replaces trees
        for p, tree in zip(self.particles, old, strict=True):
            p.trail.append((float(p.pose[0]), float(p.pose[1]), float(p.pose[2])))
            key = (id(tree), p.pose.tobytes())
            if key not in done:
                free, occ, mean = rays.cells(self.geometry, Pose2D.of(p.pose))
                zfree = morton(free // cols, free % cols).astype(np.intp)
                zocc = morton(occ // cols, occ % cols).astype(np.intp)
                logodds, hits = tree.to_zorder(), p.hits.to_zorder()
                apply_scan(logodds, hits, zfree, zocc, occ, mean, self.geometry, self.model, self.hit_rate)
                done[key] = (QuadTree.from_zorder(self._depth, logodds), QuadTree.from_zorder(self._depth, hits))
            p.tree, p.hits = done[key]


def _subsample(points: np.ndarray, n: int) -> np.ndarray:
    if len(points) <= n:
        return points
    return points[np.linspace(0, len(points) - 1, n).astype(int)]


def trail_error(trail: list[tuple[float, float, float]], truth: list[Pose2D]) -> dict[str, float]:
    """RMS position and heading error of a particle's trajectory against the true poses at the
    same updates."""
    n = min(len(trail), len(truth))
    if n == 0:
        return {"rms_m": math.nan, "rms_deg": math.nan}
    a = np.array(trail[-n:])
    b = np.array([t.as_array() for t in truth[-n:]])
    dp = np.hypot(a[:, 0] - b[:, 0], a[:, 1] - b[:, 1])
    dth = (a[:, 2] - b[:, 2] + np.pi) % (2 * np.pi) - np.pi
    return {"rms_m": float(np.sqrt((dp**2).mean())), "rms_deg": float(np.degrees(np.sqrt((dth**2).mean())))}
