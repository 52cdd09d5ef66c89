"""Registers the ``grasp`` experiment."""

from __future__ import annotations

from inhand.experiments.registry import register

from .experiment import GraspExperiment

__all__: list[str] = []

register(GraspExperiment())
