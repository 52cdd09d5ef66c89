"""Controllers: the shared interface and one module per method."""

from __future__ import annotations

from inhand.control.interface import Command, Controller, ControlStatus, Observation, Status, Task

__all__ = ["Command", "ControlStatus", "Controller", "Observation", "Status", "Task"]
