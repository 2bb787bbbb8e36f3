"""GMapping's scan matcher: hill climbing on the match score, halving the step when stuck."""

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
