"""Press a fingertip into a fixed box and compare the servo-torque force estimate with MuJoCo's.

    python examples/servo_force_press.py [--robot allegro] [--finger index] [--noise-ma 5]
                                         [--seed 0]

For each press (target 1-5 mm past the touch point along the box's normal): the contact force
(Truth), the servo estimate's error, the tip's real penetration; then k fitted on the 1-3 mm
presses (D = k f along the normal, s3 Sec. II.C) and its prediction of the 4 and 5 mm presses.
"""

import argparse

import numpy as np

from inhand.estimation.tip_stiffness import fit_tip_stiffness
from inhand.experiments.sensing.servo_press import ServoPressConfig, build_press_rig, press
from inhand.kinematics.chain import point_jacobian
from inhand.models.registry import get_hand
from inhand.spatial.rotations import orthonormal_basis


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="allegro")
    ap.add_argument("--finger", default="index")
    ap.add_argument("--noise-ma", type=float, default=5.0, help="current noise std, mA")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    robot = get_hand(args.robot)
    cfg = ServoPressConfig(finger=args.finger, current_noise_std_a=args.noise_ma * 1e-3)
    rig = build_press_rig(robot, cfg, np.random.default_rng(args.seed))
    rows = press(rig, cfg)
    print(f"{args.robot} {args.finger}, noise {args.noise_ma:g} mA, seed {args.seed}, "
          f"n_W {np.round(rig.n_W, 3).tolist()}")  # fmt: skip
    print("depth mm | |f| N | error N | error % | penetration mm | residual mN m")
    for r in rows:
        err, mag = np.linalg.norm(r.push_est_W - r.push_true_W), np.linalg.norm(r.push_true_W)
        print(f"{r.depth_m * 1e3:8.1f} | {mag:5.3f} | {err:7.3f} | {100 * err / mag:7.1f} | "
              f"{r.penetration_m * 1e3:14.2f} | {r.residual_nm * 1e3:.2f}")  # fmt: skip
    R = orthonormal_basis(rig.n_W)
    d = np.array([R.T @ (r.depth_m * rig.n_W) for r in rows])
    f = np.array([R.T @ r.push_est_W for r in rows])
    fit = fit_tip_stiffness(d[:3], f[:3])
    f_ = rig.finger
    J = point_jacobian(f_.chain, rig.q_touch[list(f_.joint_indices)], f_.tip_center_L)
    servo = rig.n_W @ J @ J.T @ rig.n_W / rig.hand.servo_stiffness_nm_per_rad
    print(f"k along n {fit.k_m_per_n[2] * 1e3:.3f} mm/N (R^2 {fit.r_squared:.5f}); servo part "
          f"n'JJ'n/kp {servo * 1e3:.3f} mm/N")  # fmt: skip
    for i in range(3, len(rows)):
        pred, true = fit.force_n(d[i])[2], rows[i].push_true_W @ rig.n_W
        print(f"  {rows[i].depth_m * 1e3:.0f} mm: predicted {pred:.3f} N, true {true:.3f} N "
              f"({100 * (pred - true) / true:+.1f} %)")  # fmt: skip


if __name__ == "__main__":
    main()
