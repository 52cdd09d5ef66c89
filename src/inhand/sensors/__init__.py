"""Sensor models: frozen configs and pipelines of stages from the ideal signal to a reading."""

from __future__ import annotations

from inhand.sensors.readings import Force3, JointState, Reading

__all__ = ["Force3", "JointState", "Reading"]
