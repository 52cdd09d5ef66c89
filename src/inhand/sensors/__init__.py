"""Sensor models: frozen configs and pipelines of stages from the ideal signal to a reading.

Only the hardware-agnostic pieces are re-exported here (readings and stages), so a controller
importing a reading type does not pull in the simulator. The simulated sensors live in
``inhand.sensors.fingertip_force``, ``inhand.sensors.joint_encoder`` and
``inhand.sensors.servo_effort``.
"""

from __future__ import annotations

from inhand.sensors.readings import (
    Force3,
    JointEffort,
    JointState,
    PoseMeasurement,
    Reading,
    TactileImage,
    Wrench,
)
from inhand.sensors.stages import GaussianNoise, Quantize, Sample, SampleAndDelay, Saturate

__all__ = [
    "Force3",
    "GaussianNoise",
    "JointEffort",
    "JointState",
    "PoseMeasurement",
    "Quantize",
    "Reading",
    "Sample",
    "SampleAndDelay",
    "Saturate",
    "TactileImage",
    "Wrench",
]
