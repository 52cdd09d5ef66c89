"""The loop runs on the Plant protocol: a controller driven on a fake plant in a process where
MuJoCo (and mink) cannot be imported, through the same ``run_phase`` and safety layer."""

from __future__ import annotations

import json
import subprocess
import sys

_SCRIPT = r"""
import json, math, sys
sys.modules["mujoco"] = None  # a robot computer without the simulator installed
sys.modules["mink"] = None

import numpy as np
from inhand.control.dual_arm_rolling import (
    DualArmRolling, DualArmRollingConfig, DualArmRollingTask, PairKeyframe, pair_targets)
from inhand.control.interface import Command, Observation
from inhand.control.plant import Plant
from inhand.errors import PlantFailure
from inhand.kinematics.planar_arm import PlanarArm, planar_arm_ik, planar_arm_pose
from inhand.loop import SafetyConfig, SafetyFilter, run_phase
from inhand.sensors.readings import JointState

class FakePlant:
    '''Two planar arms whose servos reach each target with a first-order lag (tau 20 ms).'''
    def __init__(self, q0, fail_at_s=None):
        self.q = np.array(q0, float); self.q_cmd = self.q.copy(); self.t = 0.0
        self.steps = 0; self.fail_at_s = fail_at_s
    @property
    def time(self): return self.t
    @property
    def dt(self): return 0.001
    def read(self):
        return Observation(t=self.t, joints=JointState(t=self.t, q=self.q.copy()),
                           q_command=self.q_cmd.copy())
    def write(self, command): self.q_cmd = np.array(command.q_target, float)
    def step(self, n_steps=1):
        for _ in range(n_steps):
            if self.fail_at_s is not None and self.t >= self.fail_at_s:
                raise PlantFailure(f"link lost at t={self.t:.3f} s")
            self.q += (self.q_cmd - self.q) * (self.dt / 0.02)
            self.t += self.dt; self.steps += 1

arms = (PlanarArm(base_W=(0.0, 0.0), elbow_sign=1), PlanarArm(base_W=(0.4, 0.0), elbow_sign=-1))
pair = dict(center_W=(0.2, 0.35), angle_rad=0.0, separation_m=0.10)
task = DualArmRollingTask(keyframes=(
    PairKeyframe(t_s=0.0, **pair),
    PairKeyframe(t_s=0.5, center_W=(0.22, 0.37), angle_rad=0.2, separation_m=0.10),
    PairKeyframe(t_s=1.0, center_W=(0.22, 0.37), angle_rad=0.2, separation_m=0.10)))
p1, p2, _ = pair_targets(task.at(0.0), 0.10)
q0 = np.concatenate([planar_arm_ik(arms[0], p1).q, planar_arm_ik(arms[1], p2).q])
report = {}
for label, fail_at in (("runs", None), ("fails", 0.3)):
    plant = FakePlant(q0, fail_at)
    assert isinstance(plant, Plant)
    ctrl = DualArmRolling(DualArmRollingConfig(kp_nm_per_rad=50.0), arms)
    ctrl.reset(plant.read(), task)
    safety = SafetyFilter(SafetyConfig(q_lower=np.full(4, -7.0), q_upper=np.full(4, 7.0)),
                          plant.read().q_command)
    r = run_phase(plant, ctrl, safety, control_dt=0.01, duration_s=1.2)
    h1 = planar_arm_pose(arms[0], plant.q[:2])[:2]; h2 = planar_arm_pose(arms[1], plant.q[2:])[:2]
    t1, t2, _ = pair_targets(task.at(1.0), 0.10)
    report[label] = {"status": r.status.code.value, "ticks": r.ticks, "failure": r.failure,
                     "steps": plant.steps,
                     "hand_error_m": max(float(np.linalg.norm(h1 - t1)),
                                         float(np.linalg.norm(h2 - t2)))}
report["mujoco_loaded"] = sys.modules.get("mujoco") is not None
print(json.dumps(report))
"""


def test_a_controller_runs_on_a_fake_plant_without_mujoco() -> None:
    proc = subprocess.run(
        [sys.executable, "-c", _SCRIPT], capture_output=True, text=True, timeout=120, check=False
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report.pop("mujoco_loaded") is False
    runs, fails = report["runs"], report["fails"]
    # the script ends at 1.0 s: DONE on the tick after, the plant stepped 10 base steps a tick
    assert runs["status"] == "done" and runs["failure"] == ""
    assert runs["ticks"] == 101 and runs["steps"] == 100 * 10
    # the hands ended where the script put them (the lag's residue is far below a millimetre;
    # the squeeze offset is zero here)
    assert runs["hand_error_m"] < 1e-4
    # a plant that cannot go on ends the phase with its reason, not an exception
    assert fails["failure"] == "link lost at t=0.300 s"
    assert fails["ticks"] == 31 and fails["steps"] == 300
