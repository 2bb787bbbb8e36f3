"""Which branch of the arm's solutions a reach takes, for the lines after it (sim.skills.reach):
a line that must keep clear of the scene (into the oven past its open door) picks a branch that
does, and the least touching one when none does; without that, the current arm's branch first."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from sim.env.agent import Q_ARM
from sim.skills.reach import chain_starts


class TwoBranchArm:
    """IK with two branches for a 'pose' p (a number): every arm joint at +p or at -p."""

    SEEDS = [np.full(7, 1.0), np.full(7, -1.0)]
    lower = np.full(15, -np.inf)
    upper = np.full(15, np.inf)

    def solve(self, pose, q_init, max_jump=None, seed=0, **_):
        q_init = np.asarray(q_init, float)
        options = []
        for sign in (1.0, -1.0):
            q = q_init.copy()
            q[Q_ARM] = sign * pose
            options.append(q)
        options.sort(key=lambda q: np.abs(q[Q_ARM] - q_init[Q_ARM]).max())
        best = options[0]
        if max_jump is not None and np.abs(best[Q_ARM] - q_init[Q_ARM]).max() > max_jump:
            return None
        return best


def robot(arm_now: float) -> SimpleNamespace:
    q = np.zeros(15)
    q[Q_ARM] = arm_now
    return SimpleNamespace(kinematics=TwoBranchArm(), qpos=lambda: q.copy(),
                           ctl=SimpleNamespace(arm=q[Q_ARM].copy(), torso=0.0))


POSES = [0.2, 0.3, 0.4, 0.5, 0.6, 0.7]  # a line, in small steps
LINE = [False] + [True] * 5  # the reach's own pose, then the line that must keep clear


def test_without_a_scene_the_current_branch_comes_first():
    starts = chain_starts(robot(0.25), POSES, tries=3)
    assert starts[0][Q_ARM][0] > 0


def test_a_line_that_must_keep_clear_takes_the_branch_that_does():
    def free(q_arm):  # the + branch runs into something beyond 0.45
        return not q_arm[0] > 0.45

    starts = chain_starts(robot(0.25), POSES, tries=3, free=free, clear=LINE)
    assert starts and all(s[Q_ARM][0] < 0 for s in starts)


def test_when_every_branch_touches_the_least_touching_comes_first():
    def free(q_arm):  # the + branch touches from 0.45 (3 poses), the - branch from 0.65 (1 pose)
        return not (q_arm[0] > 0.45 or q_arm[0] < -0.65)

    starts = chain_starts(robot(0.25), POSES, tries=3, free=free, clear=LINE)
    assert [s[Q_ARM][0] < 0 for s in starts] == [True, False]


def test_touching_where_the_line_may_touch_does_not_count():
    def free(q_arm):
        return not q_arm[0] > 0.45

    starts = chain_starts(robot(0.25), POSES, tries=3, free=free, clear=[False] * 6)
    assert starts[0][Q_ARM][0] > 0


class PoseArm(TwoBranchArm):
    """The two branches for a gripper pose: every joint at +x or -x of the pose's position."""

    def solve(self, pose, q_init, max_jump=None, seed=0, **_):
        return super().solve(float(pose.p[0]), q_init, max_jump=max_jump)


def pose_robot(arm_now: float) -> SimpleNamespace:
    r = robot(arm_now)
    r.kinematics = PoseArm()
    return r


def _into(clear: bool) -> list:
    import sapien

    from sim.skills.primitives import Line, Reach

    return [Reach(sapien.Pose([0.2, 0.0, 0.0]), "in front of the oven", avoid=True),
            Line(sapien.Pose([0.7, 0.0, 0.0]), "into the oven", clear=clear)]


def test_a_stance_from_which_every_branch_meets_the_scene_along_a_clear_line_is_refused():
    """Kitchen 76: every branch's elbow met the oven's open door along the line into the oven;
    the line was run anyway (the least touching branch), the elbow turned the oven 4.5 degrees
    and the fingers closed beside the cup. The stance is refused with why, so another is sought."""
    from sim.skills.reach import reach_check

    def free(q_arm):  # both branches come within the model's margin past 0.45
        return abs(q_arm[0]) <= 0.45

    def deep(q_arm):  # and run into the scene past 0.65
        return abs(q_arm[0]) <= 0.65

    why = reach_check(pose_robot(0.25), _into(clear=True), (0.0, 0.0, 0.0), free=free, deep=deep)
    assert why == "the arm cannot keep clear of the scene along into the oven"
    assert reach_check(pose_robot(0.25), _into(clear=False), (0.0, 0.0, 0.0), free=free, deep=deep) is None


def test_a_stance_whose_lines_only_graze_the_scene_is_taken():
    """put_in's line with the cup held: the cup's sphere (round a cylinder) comes within the
    model's margin of the oven's opening on every branch, and the cup goes in."""
    from sim.skills.reach import reach_check

    def free(q_arm):
        return abs(q_arm[0]) <= 0.45

    def deep(q_arm):  # no branch runs in deeper than the overlap tolerated
        return True

    assert reach_check(pose_robot(0.25), _into(clear=True), (0.0, 0.0, 0.0), free=free, deep=deep) is None


def test_a_stance_with_a_branch_that_keeps_clear_is_taken():
    from sim.skills.reach import reach_check

    def free(q_arm):  # only the + branch touches
        return not q_arm[0] > 0.45

    assert reach_check(pose_robot(0.25), _into(clear=True), (0.0, 0.0, 0.0), free=free) is None
