"""The arm's RRT is deterministic given the seed, however loaded the machine is: it searches by a
count of collision checks per step, not by seconds (a slow checker, standing for a busy CPU,
once gave other paths, and a path left unshortened tripped the contact check)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

SCRIPT = r"""
import json, sys
sys.path.insert(0, sys.argv[2])
from slab_space import GOAL, START, Slab
from sim.robot.motion import ArmMotionPlanner

planner = ArmMotionPlanner(Slab(float(sys.argv[1])), START, [GOAL])
path = planner.solve(timeout=60.0)
print(json.dumps(None if path is None else [list(map(float, q)) for q in path]))
"""


def _plan(slow: float) -> list:
    env = dict(os.environ, KEJIA_SEED="7")
    out = subprocess.run([sys.executable, "-c", SCRIPT, str(slow), os.path.dirname(__file__)], capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    path = json.loads(out.stdout.strip().splitlines()[-1])
    assert path is not None
    return path


def test_the_same_seed_gives_the_same_path_on_a_slow_machine():
    fast, slow = _plan(0.0), _plan(0.0002)
    assert len(fast) > 2  # (it searched: the straight move is blocked)
    assert fast == slow


def test_the_planner_leaves_its_start_and_goals_as_they_were():
    """It moves roll goals a turn to the start's side on its own copies: handed TUCK_ARM itself
    (Joints(TUCK_ARM)), it once moved the tuck pose's rolls by turns for every later episode."""
    import numpy as np

    from sim.env.agent import TUCK_ARM
    from sim.robot.motion import ArmMotionPlanner

    class Free:
        def is_free(self, q):
            return True

        def path_free(self, a, b, resolution=0.03, valid=None):
            return True

    start = np.array([0.0, 0.0, 3.0, 0.5, 3.0, 0.5, 3.0])  # rolls near +pi: the tuck's are a turn "away"
    before = TUCK_ARM.copy()
    planner = ArmMotionPlanner(Free(), start, [TUCK_ARM])
    assert planner.path is not None
    assert np.array_equal(TUCK_ARM, before)
    assert np.array_equal(start, [0.0, 0.0, 3.0, 0.5, 3.0, 0.5, 3.0])


def test_a_path_does_not_depend_on_what_was_planned_before_it_in_the_process():
    """Each planner seeds OMPL from the seed and its own problem: an episode in a long-lived
    kejia eval worker plans what the same episode plans alone (seeded once per process, the
    case study's scenario 2 failed in a worker and succeeded replayed alone)."""
    from slab_space import GOAL, START, Slab

    from sim.robot.motion import ArmMotionPlanner

    start, goal = START, GOAL

    def plan(s, g):
        path = ArmMotionPlanner(Slab(), s, [g]).solve(timeout=60.0)
        assert path is not None
        return [list(map(float, q)) for q in path]

    alone = plan(start, goal)
    plan(start + [0.0, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0], goal - [0.0, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0])  # another problem first
    assert len(alone) > 2 and plan(start, goal) == alone
