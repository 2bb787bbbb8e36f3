"""Scan matching: GMapping's hill climbing on the match score, then a point-to-line refinement."""

from __future__ import annotations

import numpy as np

from kejia_bt.navigation.likelihood import LikelihoodField, transform_points

_MOVES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)


def match(field: LikelihoodField, pose: np.ndarray, points: np.ndarray, linear: float = 0.05, angular: float = 0.05,
          levels: int = 5, max_iterations: int = 40) -> tuple[np.ndarray, float]:
    """Improve ``pose`` (3,) so that base-frame ``points`` (B, 2) fall on the map's obstacles.

    Each iteration tries the six moves ``+-linear`` in x and y and ``+-angular`` in heading (all
    at once) and takes the best one that raises the score; with none, the steps halve, up to
    ``levels`` times (Grisetti et al. 2007; openslam_gmapping's ``ScanMatcher::optimize``).

    Returns:
        the matched pose and its score (sum of ``exp(-d^2/sigma^2)`` over the points).
    """
    best = np.asarray(pose, float).copy()
    best_score = float(field.score(transform_points(best[None], points)).sum())
    step = np.array([linear, linear, angular])
    level, it = 0, 0
    while level < levels and it < max_iterations:
        it += 1
        cand = best + _MOVES * step
        scores = field.score(transform_points(cand, points)).sum(axis=1)
        k = int(np.argmax(scores))
        if scores[k] > best_score:
            best, best_score = cand[k], float(scores[k])
        else:
            step = step / 2
            level += 1
    return best, best_score


def refine(field: LikelihoodField, pose: np.ndarray, points: np.ndarray, iterations: int = 4, inlier: float = 0.08,
           min_points: int = 20) -> np.ndarray:
    """Polish a matched pose by Gauss-Newton on point-to-line distances (point-to-plane ICP):
    each base-frame point's residual is its distance along the surface normal to the segment
    the field measures it against; points farther than ``inlier`` metres are left out.

    The hill climber stops on a lattice of step sizes and on a score that is flat near its top;
    the least-squares step lands on the optimum (a fraction of a millimetre and a few hundredths
    of a degree on this map), which a mapper needs, since each match becomes part of the map.
    """
    x = np.asarray(pose, float).copy()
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
        delta = -np.linalg.solve(H, J.T @ r[ok])
        if np.abs(delta[:2]).max() > 0.05 or abs(delta[2]) > 0.05:  # not a polish: keep the match
            break
        x += delta
        if np.abs(delta[:2]).max() < 1e-4 and abs(delta[2]) < 1e-4:
            break
    return x
