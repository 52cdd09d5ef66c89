"""Time s3's penetration IK as a controller runs it: each tick, all fingers, from the last one.

    python examples/penetration_ik_timing.py [--robot allegro] [--ticks 500] [--rate 100] [--seed 0]

Each tick every fingertip's target moves along a 4 mm/s circle (the s3 egg's path speed) and its
penetration changes by up to 0.2 mm (a changing planned force); the solve starts from the
previous tick's joints. Printed: the solve time (p50 / p99 / max, ms), SLSQP iterations and the
largest residual; and, for comparison, the same ticks solved the plain way (one SLSQP call per
finger in joint angles, no preconditioning). A measurement, not a test: the numbers depend on
the machine.
"""

import argparse
import time

import numpy as np
from scipy.optimize import minimize

from inhand.kinematics.hand import HandKinematics
from inhand.kinematics.penetration_ik import solve_penetration_ik, tracking_cost
from inhand.models.registry import get_hand


def _targets(hand: HandKinematics, q0: np.ndarray, ticks: int, rate_hz: float, seed: int):
    rng = np.random.default_rng(seed)
    base = {f.name: f.fk(q0[list(f.joint_indices)])[:3, 3] for f in hand.fingers}
    radius, speed = 0.003, 0.004
    out = []
    for k in range(ticks):
        a = speed / radius * k / rate_hz
        circle = radius * np.array([np.cos(a) - 1.0, np.sin(a), 0.0])
        out.append({n: p + circle + rng.uniform(-2e-4, 2e-4, 3) for n, p in base.items()})
    return out


def _plain(hand: HandKinematics, targets: dict, q_prev: np.ndarray) -> np.ndarray:
    """One SLSQP per finger in joint angles with box bounds (the first version's way)."""
    q = q_prev.copy()
    for name, t in targets.items():
        f = hand.finger(name)
        idx = list(f.joint_indices)

        def cost(x, idx=idx, name=name, t=t):
            qq = q_prev.copy()
            qq[idx] = x
            return tracking_cost(hand, {name: t}, qq, q_prev)

        res = minimize(cost, q_prev[idx], jac=True, method="SLSQP",
                       bounds=list(zip(f.lower, f.upper, strict=True)),
                       options={"ftol": 1e-8, "maxiter": 100})  # fmt: skip
        q[idx] = np.clip(res.x, f.lower, f.upper)
    return q


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="allegro")
    ap.add_argument("--ticks", type=int, default=500)
    ap.add_argument("--rate", type=float, default=100.0, help="control rate, Hz")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    robot = get_hand(args.robot)
    hand = robot.kinematics()
    q0 = np.array(robot.grasp.pregrasp_pose if robot.grasp else robot.open_pose)
    ticks = _targets(hand, q0, args.ticks, args.rate, args.seed)
    print(f"robot {args.robot}, {len(ticks)} ticks at {args.rate:g} Hz, seed {args.seed}")
    q, times, iters, worst = q0.copy(), [], [], 0.0
    for targets in ticks:
        t0 = time.perf_counter()
        r = solve_penetration_ik(hand, targets, q)
        times.append(time.perf_counter() - t0)
        q, worst = r.q, max(worst, *r.residual_m.values())
        iters.append(r.iterations)
    ms = 1e3 * np.array(times)
    print(f"preconditioned, one call: p50 {np.median(ms):.2f} p99 {np.percentile(ms, 99):.2f} "
          f"max {ms.max():.2f} ms; iterations median {np.median(iters):.0f} max {max(iters)}; "
          f"largest residual {worst * 1e6:.2f} um")  # fmt: skip
    q, times = q0.copy(), []
    for targets in ticks[:100]:
        t0 = time.perf_counter()
        q = _plain(hand, targets, q)
        times.append(time.perf_counter() - t0)
    ms = 1e3 * np.array(times)
    print(f"plain, one call per finger (100 ticks): p50 {np.median(ms):.2f} "
          f"p99 {np.percentile(ms, 99):.2f} ms")  # fmt: skip


if __name__ == "__main__":
    main()
