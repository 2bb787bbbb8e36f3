"""What a grasp's network answers at known errors: the hand held still round a target's grasp
position in a grasp trial's kitchen, the network's expected move read at each error.

A network whose "no sideways move" point lies off the grasp position, or that hardly answers
errors along one axis, is biased there in the trial too (how stop 27 found the fingers' opening
and stop 28 the pen's lie across the picture). Run by hand from the repository root::

    .venv/bin/python bench/servo_sweep.py pen --seed 2
    .venv/bin/python bench/servo_sweep.py bottle --seed 1 --weights my.pt --forward 0.02

For each axis across the approach (up, left) the hand's working point is put ``--forward`` in
front of the grasp position and -6 to +6 mm off it along that axis (the camera calibrated, the
previous move "go"), settled, and the network's expected move printed: each move's 2 mm step
weighted by its probability (the loop's ``soft`` control), with the truth of the hand's error
beside it. Writes the pictures as one PNG (a row per axis) to ``--out``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

ERRORS_MM = (-6, -4, -2, 0, 2, 4, 6)
STEP_MM = 2.0  # the loop's step (sim.end_to_end.servo.Servo's default)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("target", choices=("cup", "bottle", "pen"))
    ap.add_argument("--seed", type=int, default=0, help="the grasp trial's kitchen")
    ap.add_argument("--weights", default="", help="a weights file (default: the shipped ones)")
    ap.add_argument("--forward", type=float, default=0.015, help="m in front of the grasp position")
    ap.add_argument("--out", default="", help="the pictures' PNG (default /tmp/servo_sweep_TARGET_SEED.png)")
    args = ap.parse_args(argv)

    import cv2
    import numpy as np
    import sapien

    from sim.end_to_end.labels import DOWN, GO, LEFT, RIGHT, UP, error_in_frame
    from sim.end_to_end.servo import policy_for
    from sim.env.agent import HAND_CAMERA
    from sim.trials import grasp as G
    from sim.trials.common import kitchen

    policy = policy_for(args.target, G.weights_for(args.target, "full", 0, args.weights))
    size, fov = policy.meta.get("image_size", 64), policy.meta.get("fov")
    rows = []
    with kitchen(args.seed) as world:
        at = G.stand_at_grasp(world, args.target, args.forward + 0.01)
        if at is None:
            print(f"no stance reaches the {args.target}'s grasp in kitchen {args.seed}", file=sys.stderr)
            return 1
        _base, s, obj, home = at
        world.env.set_camera_offset(HAND_CAMERA, sapien.Pose())
        print(f"{args.target}, kitchen {args.seed}, {args.forward * 1e3:.0f} mm in front, weights "
              f"{policy.meta.get('path', args.weights or 'shipped')}")
        for axis, name in ((1, "up"), (2, "left")):
            row = []
            for e in ERRORS_MM:
                offset = np.array([args.forward, 0.0, 0.0])
                offset[axis] = e / 1e3
                placed = G.place_hand(world, s, offset, obj, home)
                if placed is not True:
                    print(f"  {name} {e:+d} mm: {placed}")
                    row.append(np.zeros((size * 3, size * 3, 3), np.uint8))
                    continue
                g = world.env.agent.gripper_link.pose
                true = error_in_frame(s.tool_point(sapien.Pose(p=g.p[0].cpu().numpy(), q=g.q[0].cpu().numpy())),
                                      s.point, s.frame) * 1e3
                rgb, depth = world.robot.hand_rgbd(size, fov)
                _move, _margin, probs = policy.decide(rgb, depth, GO)
                p = np.asarray(probs, float)
                print(f"  {name} {e:+d} mm (true forward/up/left {true[0]:+.1f} {true[1]:+.1f} {true[2]:+.1f}): "
                      f"expected move up {STEP_MM * (p[UP] - p[DOWN]):+.2f} mm, left {STEP_MM * (p[LEFT] - p[RIGHT]):+.2f} mm, "
                      f"p(go) {p[GO]:.2f}")
                row.append(cv2.resize(np.asarray(rgb)[..., ::-1], (size * 3, size * 3), interpolation=cv2.INTER_NEAREST))
            rows.append(np.hstack(row))
    out = Path(args.out or f"/tmp/servo_sweep_{args.target}_{args.seed}.png")
    cv2.imwrite(str(out), np.vstack(rows))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
