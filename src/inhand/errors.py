"""The error hierarchy of inhand.

Every error raised by the library derives from :class:`InHandError`, so a caller can catch the
library's failures apart from programming errors. Messages say what was expected and what was
given. Inside a control loop, expected conditions are returned as a status, never raised.
"""

from __future__ import annotations

__all__ = [
    "ConfigError",
    "ControllerFault",
    "InHandError",
    "ModelError",
    "PlantFailure",
    "SensorError",
    "TransportError",
]


class InHandError(Exception):
    """Base class of every error raised by inhand."""


class ConfigError(InHandError, ValueError):
    """A configuration value or user input is invalid.

    The message names the bad value and what is allowed.
    """


class ModelError(InHandError):
    """A robot, object or scene model is inconsistent (missing frame, joint, site, ...)."""


class SensorError(InHandError):
    """A sensor is misconfigured or its reading cannot be produced."""


class ControllerFault(InHandError):
    """A controller met a condition it cannot recover from outside its loop."""


class PlantFailure(InHandError):
    """The plant cannot go on: the simulation diverged or warned, the hardware faulted, the link
    to a remote plant was lost. The loop ends the phase with this as its failure reason."""


class TransportError(InHandError):
    """A message could not be sent, received or decoded."""
