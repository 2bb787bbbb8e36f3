"""Monte Carlo localisation on the quadtree map: likelihood field, KLD-sampling, augmented MCL.

The particle filter of Thrun, Burgard and Fox (Probabilistic Robotics, Tables 8.2-8.4), as
ROS's AMCL runs it: odometry motion model, likelihood field measurement model, low variance
resampling when the effective sample size drops, a sample count adapted by KLD-sampling, and
random particles injected when the short-term average likelihood falls below the long-term one
(the robot was carried away, or the map stopped fitting). A uniform prior over the free space
does global localisation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from kejia_bt.navigation.geometry import Pose2D, Rect, wrap
from kejia_bt.navigation.interfaces import LaserScan, Odometry
from kejia_bt.navigation.likelihood import LikelihoodField, transform_points
from kejia_bt.navigation.motion import MotionNoise, moved, sample
from kejia_bt.navigation.occupancy import OccupancyMap
from kejia_bt.navigation.slam import low_variance


@dataclass(frozen=True)
class MclConfig:
    """Filter parameters (AMCL's names where it has them).

    Attributes:
        min_particles, max_particles: the KLD-sampling bounds.
        beams: beams used per update (evenly subsampled from the scan).
        sigma, z_hit, z_rand: the likelihood field model (``laser_sigma_hit``, ``laser_z_hit``...).
        sigma_max, anneal, anneal_decay: while the particles spread ``s`` metres, the model's
            sigma is ``clip(anneal * s, sigma, sigma_max)``, shrinking by at most
            ``anneal_decay`` per update.
        temperature: the log-likelihood of a scan is divided by it (beams are not independent).
        spread_temperature: while the particles spread ``s`` metres, the temperature is
            multiplied by ``1 + spread_temperature * s``: during global localisation successive
            scans of the same view (turning in place) are far from independent, and the filter
            must not collapse onto a look-alike before the base has seen round (0: off).
        update_min_d, update_min_a: motion (m, rad) before the next update.
        recovery_alpha_slow, recovery_alpha_fast: averaging rates of the likelihood for injecting
            random particles (0 disables it).
        fit_quantile: the fit (see :meth:`MonteCarloLocaliser._fit`) reads the best beams only.
        expected_fit: where both averages start (the fit of a localised robot is about 0.9, a
            wrong pose's 0.2-0.4): a filter that converges on a wrong pose injects at once.
        kld_err, kld_z: KLD-sampling's bound and quantile; kld_bin: its bins (m, m, rad).
        resample_threshold: resample when the effective sample size drops below this fraction.
        clearance: random particles are drawn this far from obstacles (the robot's centre cannot
            be nearer).
    """

    min_particles: int = 300
    max_particles: int = 5000
    beams: int = 48
    sigma: float = 0.05
    sigma_max: float = 0.3
    anneal: float = 0.25
    anneal_decay: float = 0.8
    z_hit: float = 0.9
    z_rand: float = 0.05
    temperature: float = 2.0
    spread_temperature: float = 0.0
    update_min_d: float = 0.03
    update_min_a: float = 0.03
    recovery_alpha_slow: float = 0.001
    recovery_alpha_fast: float = 0.1
    expected_fit: float = 0.7
    fit_quantile: float = 0.6
    kld_err: float = 0.02
    kld_z: float = 2.33
    kld_bin: tuple[float, float, float] = (0.2, 0.2, math.radians(10))
    resample_threshold: float = 0.5
    clearance: float = 0.2
    motion: MotionNoise = MotionNoise()


def kld_bound(k: int, err: float, z: float) -> int:
    """Samples needed so that the KL divergence to the true posterior stays below ``err`` with
    quantile ``z``, for ``k`` occupied bins (Fox 2003)."""
    if k <= 1:
        return 1
    a = 2.0 / (9.0 * (k - 1))
    return int(math.ceil((k - 1) / (2 * err) * (1 - a + math.sqrt(a) * z) ** 3))


class MonteCarloLocaliser:
    """Where the robot is on the map, from scans and odometry.

    Args:
        m: the map (its quadtrees; the likelihood field is derived from them once).
        config: the filter parameters.
        seed: the random generator's seed.
        keepout: regions the robot's centre cannot be in although the map shows them free
            (under a table whose top the laser does not see): random particles are not drawn
            within ``config.clearance`` of them, and particles that move into one lose their
            weight.
    """

    def __init__(self, m: OccupancyMap, config: MclConfig | None = None, seed: int = 0, keepout: Sequence[Rect] = ()) -> None:
        self.map = m
        self.keepout = tuple(keepout)
        self.config = c = config or MclConfig()
        self.rng = np.random.default_rng(seed)
        self.field = LikelihoodField.of(m, sigma=c.sigma, z_hit=c.z_hit, z_rand=c.z_rand)
        g = m.geometry
        free = m.free()
        clear = cv2.distanceTransform((~m.occupied()).astype(np.uint8), cv2.DIST_L2, 5) * g.resolution
        r, col = np.nonzero(free & (clear >= c.clearance))
        cells = g.centre(r, col)
        for rect in self.keepout:
            cells = cells[rect.distance(cells[:, 0], cells[:, 1]) >= c.clearance]
        self._free_cells = cells
        self._best_loglik = math.log(c.z_hit + c.z_rand)
        self.poses = np.zeros((1, 3))
        self.weights = np.ones(1)
        self.last_odom: Odometry | None = None
        self.w_slow = self.w_fast = c.expected_fit
        self.sigma = c.sigma_max
        self.fit = 0.0
        self.updates = 0
        self.injected = 0
        self.initialised = False

    # -- priors ----------------------------------------------------------------------------
    def reset(self, pose: Pose2D, sigma_xy: float = 0.1, sigma_theta: float = 0.1, n: int | None = None) -> None:
        """A Gaussian prior around ``pose`` (the operator's "2D pose estimate")."""
        n = n or self.config.min_particles
        p = np.empty((n, 3))
        p[:, 0] = self.rng.normal(pose.x, sigma_xy, n)
        p[:, 1] = self.rng.normal(pose.y, sigma_xy, n)
        p[:, 2] = wrap(self.rng.normal(pose.theta, sigma_theta, n))
        self._set(p)

    def reset_uniform(self, n: int | None = None) -> None:
        """A uniform prior over the map's free space (global localisation)."""
        self._set(self._random(n or self.config.max_particles))

    def _set(self, poses: np.ndarray) -> None:
        self.poses = poses
        self.weights = np.full(len(poses), 1.0 / len(poses))
        self.w_slow = self.w_fast = self.config.expected_fit
        self.sigma = self.config.sigma_max
        self.initialised = True

    def _random(self, n: int) -> np.ndarray:
        cells = self._free_cells
        if len(cells) == 0:
            raise ValueError("the map has no free cell to draw particles from")
        i = self.rng.integers(0, len(cells), n)
        half = self.map.resolution / 2
        p = np.empty((n, 3))
        p[:, :2] = cells[i] + self.rng.uniform(-half, half, (n, 2))
        p[:, 2] = self.rng.uniform(-math.pi, math.pi, n)
        return p

    # -- the filter ---------------------------------------------------------------------------
    def update(self, odom: Odometry, scan: LaserScan, force: bool = False) -> bool:
        """Feed one control step's readings. Particles move by the odometry and are weighted by
        the scan once the base has moved ``update_min_d``/``update_min_a`` (or when ``force``).
        Returns whether a measurement update ran."""
        c = self.config
        if not self.initialised:
            raise RuntimeError("MonteCarloLocaliser.update before reset() or reset_uniform()")
        if self.last_odom is None:
            self.last_odom = odom
            force = True
        d, a = moved(self.last_odom.pose, odom.pose)
        if not force and d < c.update_min_d and a < c.update_min_a:
            return False
        self.poses = sample(self.poses, self.last_odom.pose, odom.pose, c.motion, self.rng)
        self.last_odom = odom
        pts = scan.points()
        if len(pts) > c.beams:
            pts = pts[np.linspace(0, len(pts) - 1, c.beams).astype(int)]
        if len(pts) == 0:
            return False
        # anneal: while the particles are spread out, a wider end point model lets those near the
        # truth (but not on it) outweigh good fits elsewhere
        spread = self.spread()[0]
        temperature = c.temperature * (1.0 + c.spread_temperature * spread)
        sigma = float(np.clip(spread * c.anneal, c.sigma, c.sigma_max))
        sigma = self.sigma = max(sigma, c.anneal_decay * self.sigma)
        dist = self.field.distance(transform_points(self.poses, pts, np.float32))
        beam = np.log(c.z_hit * np.exp(-0.5 * (dist / sigma) ** 2) + c.z_rand)
        loglik = beam.sum(axis=1)
        self.fit = self._fit(beam, loglik)
        if c.recovery_alpha_slow > 0:
            self.w_slow += c.recovery_alpha_slow * (self.fit - self.w_slow)
            self.w_fast += c.recovery_alpha_fast * (self.fit - self.w_fast)
        lw = np.log(np.maximum(self.weights, 1e-300)) + loglik / temperature
        for rect in self.keepout:  # where the robot cannot stand
            lw[rect.contains(self.poses[:, 0], self.poses[:, 1])] -= 50.0
        w = np.exp(lw - lw.max())
        self.weights = w / w.sum()
        self.updates += 1
        inject = self.injection_rate
        neff = 1.0 / float((self.weights**2).sum())
        if inject > 0.02 or neff < c.resample_threshold * len(self.weights):
            self._resample(inject)
        return True

    def _fit(self, beam: np.ndarray, loglik: np.ndarray) -> float:
        """How well the scan fits the map where the particles think the robot is, 0..1: over the
        (at most 64) particles of highest posterior weight, the geometric mean likelihood of the
        best ``fit_quantile`` of the beams, against a perfect beam's. Trimming keeps a chair or a
        person that the map does not show from looking like a kidnapping."""
        c = self.config
        post = np.log(np.maximum(self.weights, 1e-300)) + loglik / c.temperature
        top = np.argsort(post)[-64:]
        w = np.exp(post[top] - post[top].max())
        w /= w.sum()
        keep = max(1, int(round(c.fit_quantile * beam.shape[1])))
        best = -np.partition(-beam[top], keep - 1, axis=1)[:, :keep]
        per = np.exp(best.mean(axis=1) - self._best_loglik)
        return float((w * per).sum())

    @property
    def injection_rate(self) -> float:
        """The fraction of random particles the next resampling adds: ``1 - w_fast / w_slow``."""
        if self.config.recovery_alpha_slow <= 0 or self.w_slow <= 0:
            return 0.0
        return max(0.0, 1.0 - self.w_fast / self.w_slow)

    def _resample(self, inject: float) -> None:
        c = self.config
        # the pool is as large as the set may become: the set only grows by injection
        pool = low_variance(self.weights, c.max_particles if inject > 0.02 else len(self.poses), self.rng)
        candidates = self.poses[pool]
        b = np.floor(candidates / np.array(c.kld_bin)).astype(np.int64)
        k = len(np.unique(b[:, 0] * 1_000_003 + b[:, 1] * 1_009 + b[:, 2]))
        # at most halve the count per resampling: a wrong mode that fits the first scans as
        # well as the true one must survive until the robot sees more
        n = int(np.clip(max(kld_bound(k, c.kld_err, c.kld_z), len(self.poses) // 2), c.min_particles, c.max_particles))
        if inject > 0.02:
            n = c.max_particles
        n_random = int(round(inject * n)) if inject > 0.02 else 0
        keep = candidates[self.rng.permutation(len(candidates))[: n - n_random]]
        self.poses = np.vstack((keep, self._random(n_random))) if n_random else keep
        self.weights = np.full(len(self.poses), 1.0 / len(self.poses))
        self.injected += n_random
        if n_random:  # start the averages again, or the filter keeps injecting while it converges
            self.w_fast = self.w_slow

    # -- estimates --------------------------------------------------------------------------
    def _cluster(self) -> np.ndarray:
        """Mask of the particles near the heaviest one (the main mode)."""
        best = self.poses[int(np.argmax(self.weights))]
        dxy = np.sqrt((self.poses[:, 0] - best[0]) ** 2 + (self.poses[:, 1] - best[1]) ** 2)
        dth = np.abs(wrap(self.poses[:, 2] - best[2]))
        return (dxy < 0.5) & (dth < 0.5)

    def mean(self) -> Pose2D:
        """The weighted mean of the main mode at the last update."""
        m = self._cluster()
        w = self.weights[m] / self.weights[m].sum()
        p = self.poses[m]
        th = math.atan2(float((w * np.sin(p[:, 2])).sum()), float((w * np.cos(p[:, 2])).sum()))
        return Pose2D(float((w * p[:, 0]).sum()), float((w * p[:, 1]).sum()), th)

    def estimate(self, odom: Odometry | None = None) -> Pose2D:
        """The pose now: the mean, moved on by the odometry since the last update."""
        pose = self.mean()
        if odom is not None and self.last_odom is not None:
            pose = pose.compose(self.last_odom.pose.between(odom.pose))
        return pose

    def spread(self) -> tuple[float, float]:
        """Standard deviations of the whole particle set: position (m, both axes together) and
        heading (rad)."""
        w = self.weights
        p = self.poses
        mx, my = (w * p[:, 0]).sum(), (w * p[:, 1]).sum()
        sxy = math.sqrt(float((w * ((p[:, 0] - mx) ** 2 + (p[:, 1] - my) ** 2)).sum()))
        r = math.hypot(float((w * np.cos(p[:, 2])).sum()), float((w * np.sin(p[:, 2])).sum()))
        sth = math.sqrt(max(0.0, -2 * math.log(max(r, 1e-12))))
        return sxy, sth

    def converged(self, xy: float = 0.1, theta: float = math.radians(5)) -> bool:
        sxy, sth = self.spread()
        return sxy < xy and sth < theta

    def __len__(self) -> int:
        return len(self.poses)
