"""The control loop on the :class:`~inhand.control.plant.Plant` protocol and the safety layer.

Nothing here knows whether the plant is simulated, remote or real: ``run_phase`` reads, steps
the controller, filters its command through the safety layer and writes, then advances the plant.
"""

from __future__ import annotations

from inhand.loop.phase import PhaseResult, TickRecord, run_phase, substeps_per_tick
from inhand.loop.safety import SafetyConfig, SafetyFilter, SafetyVerdict

__all__ = [
    "PhaseResult",
    "SafetyConfig",
    "SafetyFilter",
    "SafetyVerdict",
    "TickRecord",
    "run_phase",
    "substeps_per_tick",
]
