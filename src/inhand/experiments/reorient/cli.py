"""Registers the reorientation experiments: ``reorient``, ``reorient-paper``, ``reorient-suite``,
and the sweep ``inhand sweep reorient``."""

from __future__ import annotations

from inhand.experiments.registry import register, register_sweep

from .experiment import ReorientExperiment
from .paper import ReorientPaperExperiment
from .suite import ReorientSuiteExperiment
from .sweep import ReorientSweepExperiment

__all__: list[str] = []

register(ReorientExperiment())
register(ReorientPaperExperiment())
register(ReorientSuiteExperiment())
register_sweep("reorient", ReorientSweepExperiment())
