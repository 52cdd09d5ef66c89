"""Registers the reorientation experiments: ``reorient``, ``reorient-paper``, ``reorient-suite``."""

from __future__ import annotations

from inhand.experiments.registry import register

from .experiment import ReorientExperiment
from .paper import ReorientPaperExperiment
from .suite import ReorientSuiteExperiment

__all__: list[str] = []

register(ReorientExperiment())
register(ReorientPaperExperiment())
register(ReorientSuiteExperiment())
