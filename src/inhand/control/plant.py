"""The plant protocol: what every robot, simulated, remote or real, offers a control loop."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from inhand.control.interface import Command, Observation

__all__ = ["Plant"]


@runtime_checkable
class Plant(Protocol):
    """A robot seen from its control loop: read sensors, write commands, advance time.

    ``SimPlant`` (inhand.sim) implements it over MuJoCo; remote and hardware plants implement
    the same three calls.
    """

    @property
    def time(self) -> float:
        """Robot clock, s."""
        ...

    @property
    def dt(self) -> float:
        """Base period, s: how far one ``step(1)`` advances the plant."""
        ...

    def read(self) -> Observation:
        """The latest observation (readings as the devices report them, with their delays)."""
        ...

    def write(self, command: Command) -> None:
        """Send joint targets to the servos."""
        ...

    def step(self, n_steps: int = 1) -> None:
        """Advance the plant by ``n_steps`` of its base period (physics steps in simulation).

        Raises :class:`~inhand.errors.PlantFailure` when the plant cannot go on.
        """
        ...
