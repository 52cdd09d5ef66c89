"""inhand: touch-driven in-hand manipulation of unknown objects.

Five published methods on one core, simulated in MuJoCo with realistic sensor models, scored with
the field's metrics, and driving real or remote hardware through the same plant interface.
"""

from __future__ import annotations

from inhand.errors import (
    ConfigError,
    ControllerFault,
    InHandError,
    ModelError,
    SensorError,
    TransportError,
)

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "ControllerFault",
    "InHandError",
    "ModelError",
    "SensorError",
    "TransportError",
    "__version__",
]
