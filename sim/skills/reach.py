"""Can the arm make a script's moves? IK along whole paths, for the base where it stands or elsewhere.

* :func:`chain_starts`: arm configurations for a path's first pose from which IK follows every
  later pose without a jump (the start of an approach, a grasp, a pull round the hinge);
* :func:`reach_check`: whether a skill's primitives can all be made with the base at a given
  pose (:mod:`sim.skills.stance` picks where to stand with it).
"""

from __future__ import annotations

import math

import numpy as np
import sapien

from sim.env.agent import Q_ARM, Q_BASE, Q_TORSO
from sim.skills.primitives import Approach, Arc, Drive, Joints, Line, Primitive, Reach


class Unreachable(str):
    """Why a script cannot be made from the stance it was planned for (a skill's
    :meth:`~sim.skills.sequence.ArmSkill.script` returns one: another stance may do)."""


def chain_starts(robot, poses: list[sapien.Pose], tries: int = 12, max_jump: float = 0.3, most: int = 4,
                 q_from: np.ndarray | None = None, free=None, clear=None, restarts: int = 0):
    """Up to ``most`` distinct arm configurations (full qpos) for ``poses[0]`` from which IK can
    follow every later pose in turn without a jump (within the joint limits), the current
    arm's seed first: the start of a path (approach, grasp, pull round the hinge) is chosen so
    the whole path stays feasible. ``q_from``: the full qpos to start from (another base pose:
    :mod:`sim.skills.stance`), else the commanded arm where the base stands. With ``free(q_arm)``
    (the scene model) and ``clear`` (per pose: whether the arm must keep clear there, see
    :class:`~sim.skills.primitives.Line`), the starts whose paths keep clear come first; the
    others only when none does. ``restarts``: when no seed's branch follows the path, that many
    of IK's own random restarts are tried for the first pose too (costly: for the move about to be
    made, not for screening stances)."""
    found, touching = clear_chain_starts(robot, poses, tries, max_jump, most, q_from, free, clear, restarts)
    return found or touching


def clear_chain_starts(robot, poses: list[sapien.Pose], tries: int = 12, max_jump: float = 0.3, most: int = 4,
                       q_from: np.ndarray | None = None, free=None, clear=None, restarts: int = 0):
    """:func:`chain_starts` split in two: the starts whose paths keep clear where they must, and
    (only when there is none) up to ``most`` of those whose paths meet the scene there, the least
    touching first."""
    kin = robot.kinematics
    if q_from is not None:
        q_now = np.asarray(q_from, float).copy()
    else:
        q_now = robot.qpos()
        q_now[Q_ARM] = robot.ctl.arm
        q_now[3] = robot.ctl.torso
    rng = np.random.default_rng(0)
    seeds = [q_now[Q_ARM]] + list(kin.SEEDS)
    while len(seeds) < tries:
        lo = np.where(np.isfinite(kin.lower[Q_ARM]), kin.lower[Q_ARM], -np.pi)
        hi = np.where(np.isfinite(kin.upper[Q_ARM]), kin.upper[Q_ARM], np.pi)
        seeds.append(rng.uniform(lo, hi))
    found: list[np.ndarray] = []
    touching: list[tuple[int, int, np.ndarray]] = []  # (feasible, but the arm meets the scene where it must keep clear: how often)
    check = free is not None and clear is not None and any(clear[1:])

    def candidates():
        for arm in seeds:
            q0 = q_now.copy()
            q0[Q_ARM] = arm
            yield kin.solve(poses[0], q0, max_jump=10.0)
        for k in range(restarts):  # none of the seeds' branches will do: IK's own restarts (random seeds)
            if found:
                return
            yield kin.solve(poses[0], q_now, seed=k)

    for start in candidates():
        if start is None or any(np.abs(start[Q_ARM] - f[Q_ARM]).max() < 0.1 for f in found + [t[2] for t in touching]):
            continue
        q, ok, touches = start, True, 0
        for k, pose in enumerate(poses[1:], 1):
            q = kin.solve(pose, q, max_jump=max_jump)
            if q is None:
                ok = False
                break
            if check and clear[k] and not free(q[Q_ARM]):
                touches += 1
        if ok and touches:
            touching.append((touches, len(touching), start))
        elif ok:
            found.append(start)
            if len(found) >= most:
                break
    return found, ([] if found else [start for _, _, start in sorted(touching)[:most]])


def chain_start(robot, poses: list[sapien.Pose], tries: int = 12, max_jump: float = 0.3, q_from: np.ndarray | None = None):
    """The first of :func:`chain_starts`, or None when no start found does it."""
    found = chain_starts(robot, poses, tries, max_jump, most=1, q_from=q_from)
    return found[0] if found else None



def reach_check(robot, steps: list[Primitive], base: tuple[float, float, float], coarse: bool = False,
                free=None, deep=None) -> str | None:
    """None when the arm can make every move of ``steps`` with the base at ``base`` (IK for
    each gripper pose in turn, lines and arcs followed without a jump, the script's own base
    moves counted in); else the first move it cannot make, in words. Optional moves may fail.
    ``coarse``: every third pose of a path and fewer IK seeds (a quick screen of many stances).
    ``free(q_arm)``: whether a configuration is clear of the scene model; a reach that goes round
    the scene (``avoid``) needs a goal configuration it calls free, up to the first move of the
    base or the door (an arc): the model is of the scene as it stands. ``deep(q_arm)``: whether
    a configuration stays out of the scene model by more than a tolerated overlap (see
    :attr:`~sim.skills.sequence.ArmSkill.deep_overlap`): when every branch that follows a line that
    must keep clear touches the scene on it (``free``), one of them must at least stay out of it
    by that (``deep``) or the stance is refused."""
    kin = robot.kinematics
    q = robot.qpos()
    q[Q_ARM] = robot.ctl.arm
    q[Q_TORSO] = robot.ctl.torso
    q[Q_BASE] = base
    last = None
    for i, step in enumerate(steps):
        if isinstance(step, (Drive, Arc)):
            free = None  # (the scene model was for this base, the door as it stands: not after this)
        if isinstance(step, Drive):
            yaw = q[Q_BASE[2]]
            q[Q_BASE[0]] += step.distance * math.cos(yaw)
            q[Q_BASE[1]] += step.distance * math.sin(yaw)
            last = None
            continue
        if isinstance(step, Joints):
            q[Q_ARM] = step.q
            last = None
            continue
        if isinstance(step, Reach):
            poses, clear = [step.pose], [False]
            if step.chain:
                later, flags = chained_poses(steps[i + 1:], step.pose, flags=True)
                if coarse:
                    keep = list(range(2, len(later), 3)) + ([len(later) - 1] if later else [])
                    later, flags = [later[k] for k in keep], [flags[k] for k in keep]
                poses, clear = poses + later, clear + flags
            tries = 3 if coarse else 1 + len(kin.SEEDS)
            most = 4 if (step.avoid and free is not None) else 1
            jump = 0.6 if coarse else 0.3
            found, touching = clear_chain_starts(robot, poses, tries=tries, most=most, q_from=q, max_jump=jump,
                                                 free=free, clear=clear) if len(poses) > 1 else ([], [])
            if touching and deep is not None and not clear_chain_starts(
                    robot, poses, tries=tries, most=1, q_from=q, max_jump=jump, free=deep, clear=clear)[0]:
                # every branch that follows the lines runs into the scene where the arm must keep
                # clear (kitchen 76 of bench/skills.py: the elbow 6 cm into the open door along the
                # line into the oven turned the oven 4.5 degrees, the fingers closed beside the cup)
                line = next((s for s in steps[i + 1:] if isinstance(s, Line) and s.clear), None)
                return f"the arm cannot keep clear of the scene along {line.label if line else 'a line'}"
            found = found or touching
            if step.avoid and free is not None:
                if not found:
                    one = kin.solve(step.pose, q)
                    found = [one] if one is not None else []
                clear = [f for f in found if free(f[Q_ARM])]
                if found and not clear:
                    if step.optional:
                        continue
                    return f"every arm configuration for {step.label or 'a waypoint'} collides with the scene"
                found = clear
            # no start that follows the whole chain without a jump: the lines after it may still
            # re-solve on the way (as they do when they run), which the line checks below try
            solution = found[0] if found else kin.solve(step.pose, q)
            if solution is None:
                if step.optional:
                    continue
                return f"no IK solution for {step.label or 'a waypoint'}"
            q, last = solution, step.pose
            continue
        if isinstance(step, (Line, Arc, Approach)):
            poses = _poses_of(step, last if last is not None else kin.fk(q), coarse)
            for pose in poses:
                nxt = kin.solve(pose, q, max_jump=0.6 if coarse else 0.3)
                if nxt is None:
                    nxt = kin.solve(pose, q)
                    if nxt is not None and np.abs(nxt[Q_ARM] - q[Q_ARM]).max() > 1.2:
                        nxt = None
                if nxt is None:
                    if step.optional:
                        break
                    return f"no IK solution along {step.label or 'a line'}"
                q = nxt
            last = poses[-1] if poses else last
    return None


def chained_poses(rest: list[Primitive], start, flags: bool = False):
    """The gripper poses of the lines and arcs that follow a reach to ``start`` (up to the
    first other move or optional line: one that may stop where IK does); with ``flags``, also
    whether the arm must keep clear of the scene at each (a ``clear`` line's)."""
    poses, clear, last = [], [], start
    for nxt in rest:
        if nxt.optional:
            break
        if isinstance(nxt, Line):
            more = nxt.samples_from(last)
            clear += [nxt.clear] * len(more)
            last = nxt.end()
        elif isinstance(nxt, Arc):
            more = nxt.samples()
            clear += [False] * len(more)
            last = nxt.end()
        else:
            break
        poses += more
    return (poses, clear) if flags else poses


def _poses_of(step: Primitive, last, coarse: bool = False) -> list:
    """The gripper poses a line, arc or approach passes through, about as densely as it is
    followed when it runs (1 cm: a branch of the arm's solutions that ends at a joint limit
    part-way is found as it is then), or 6 of them for a coarse screen."""
    if isinstance(step, Line):
        length = float(np.linalg.norm(np.asarray(step.pose.p) - np.asarray(last.p)))
        return step.samples_from(last, n=6 if coarse else max(6, min(40, int(length / 0.01))))
    if isinstance(step, Arc):
        return step.samples(12)
    assert isinstance(step, Approach)
    return [step.pose_at(o) for o in np.linspace(step.offset, -step.past, 5)]


