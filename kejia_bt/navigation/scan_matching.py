"""Scan matching: GMapping's hill climbing on the match score, then a point-to-line refinement."""

from __future__ import annotations

import numpy as np

from kejia_bt.navigation.likelihood import LikelihoodField, transform_points

_MOVES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)


def match(field: LikelihoodField, pose: np.ndarray, points: np.ndarray, linear: float = 0.05, angular: float = 0.05,
          levels: int = 5, max_iterations: int = 40, prior: tuple[float, float] | None = None) -> tuple[np.ndarray, float]:
    """Improve ``pose`` (3,) so that base-frame ``points`` (B, 2) fall on the map's obstacles.

    Each iteration tries the six moves ``+-linear`` in x and y and ``+-angular`` in heading (all
    at once) and takes the best one that raises the score; with none, the steps halve, up to
    ``levels`` times (Grisetti et al. 2007; openslam_gmapping's ``ScanMatcher::optimize``).

    With ``prior = (sigma_xy, sigma_theta)``, the score pays ``(offset / sigma)^2`` for moving away
    from the start pose (the odometry's guess): where the scan constrains a direction poorly (a
    doorway into a room not yet mapped), the match stays near odometry instead of sliding.

    Returns:
        the matched pose and its score (sum of ``exp(-d^2/sigma^2)`` over the points, less the
        prior's penalty).
    """
    start = np.asarray(pose, float)
    w = None if prior is None else np.array([1 / prior[0] ** 2, 1 / prior[0] ** 2, 1 / prior[1] ** 2])

    def penalty(p: np.ndarray) -> np.ndarray:
        if w is None:
            return np.zeros(len(p))
        d = p - start
        d[:, 2] = (d[:, 2] + np.pi) % (2 * np.pi) - np.pi
        return (d * d * w).sum(axis=1)

    best = start.copy()
    best_score = float(field.score(transform_points(best[None], points)).sum())
    step = np.array([linear, linear, angular])
    level, it = 0, 0
    while level < levels and it < max_iterations:
        it += 1
        cand = best + _MOVES * step
        scores = field.score(transform_points(cand, points)).sum(axis=1) - penalty(cand)
        k = int(np.argmax(scores))
        if scores[k] > best_score:
            best, best_score = cand[k], float(scores[k])
        else:
            step = step / 2
            level += 1
    return best, best_score


def refine(field: LikelihoodField, pose: np.ndarray, points: np.ndarray, iterations: int = 4, inlier: float = 0.08,
           min_points: int = 20, prior: tuple[np.ndarray, tuple[float, float]] | None = None, noise: float = 0.02) -> np.ndarray:
    """Polish a matched pose by Gauss-Newton on point-to-line distances (point-to-plane ICP):
    each base-frame point's residual is its distance along the surface normal to the segment
    the field measures it against; points farther than ``inlier`` metres are left out.

    The hill climber stops on a lattice of step sizes and on a score that is flat near its top;
    the least-squares step lands on the optimum (a fraction of a millimetre and a few hundredths
    of a degree on this map), which a mapper needs, since each match becomes part of the map.
    With ``prior = (odometry pose, (sigma_xy, sigma_theta))`` the step also weighs the distance
    from the odometry pose against residuals of ``noise`` metres.
    """
    x = np.asarray(pose, float).copy()
    if prior is not None:
        x0, (sxy, sth) = np.asarray(prior[0], float), prior[1]
        P = np.diag([noise**2 / sxy**2, noise**2 / sxy**2, noise**2 / sth**2])
    for _ in range(iterations):
        c, s = np.cos(x[2]), np.sin(x[2])
        p = np.column_stack((x[0] + c * points[:, 0] - s * points[:, 1], x[1] + s * points[:, 0] + c * points[:, 1]))
        q, t, half = field.nearest(p)
        v = p - q
        along = v[:, 0] * t[:, 0] + v[:, 1] * t[:, 1]
        n = np.column_stack((-t[:, 1], t[:, 0]))
        r = v[:, 0] * n[:, 0] + v[:, 1] * n[:, 1]
        ok = (np.abs(r) < inlier) & (np.abs(along) <= half + 0.5 * field.geometry.resolution) & (half > 0)
        if ok.sum() < min_points:
            break
        rel = p[ok] - x[:2]
        J = np.column_stack((n[ok, 0], n[ok, 1], n[ok, 0] * -rel[:, 1] + n[ok, 1] * rel[:, 0]))
        H = J.T @ J + np.diag([1e-6, 1e-6, 1e-6])
        g = J.T @ r[ok]
        if prior is not None:
            dx = x - x0
            dx[2] = (dx[2] + np.pi) % (2 * np.pi) - np.pi
            H = H + P
            g = g + P @ dx
        delta = -np.linalg.solve(H, g)
        if np.abs(delta[:2]).max() > 0.05 or abs(delta[2]) > 0.05:  # not a polish: keep the match
            break
        x += delta
        if np.abs(delta[:2]).max() < 1e-4 and abs(delta[2]) < 1e-4:
            break
    return x
