"""Sensor models: frozen configs and pipelines of stages from the ideal signal to a reading."""

from __future__ import annotations

from inhand.sensors.fingertip_force import (
    FingertipForceConfig,
    FingertipForceSensor,
    contact_force_on_geom_W,
)
from inhand.sensors.joint_encoder import (
    ALLEGRO_ENCODER_RESOLUTION_RAD,
    JointEncoder,
    JointEncoderConfig,
)
from inhand.sensors.readings import Force3, JointState, Reading
from inhand.sensors.stages import GaussianNoise, Quantize, Sample, SampleAndDelay, Saturate

__all__ = [
    "ALLEGRO_ENCODER_RESOLUTION_RAD",
    "FingertipForceConfig",
    "FingertipForceSensor",
    "Force3",
    "GaussianNoise",
    "JointEncoder",
    "JointEncoderConfig",
    "JointState",
    "Quantize",
    "Reading",
    "Sample",
    "SampleAndDelay",
    "Saturate",
    "contact_force_on_geom_W",
]
