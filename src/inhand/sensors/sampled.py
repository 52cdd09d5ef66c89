"""What every simulated sensor on a compiled model shares: element lookup and the sample queue.

A sensor resolves its model elements by name once (:func:`element_id`, whose error names close
matches and what exists), checks that the physics rate can reach its own (:func:`check_rate`),
and keeps one :class:`~inhand.sensors.stages.SampleAndDelay` queue. :class:`SampledSensor` holds
the config and that queue, gives the sensor its ``name`` and ``reset`` and takes a sample only
when one is due (:meth:`SampledSensor.poll`), so noise is drawn only then. Its reading is made
once per delivered sample (:meth:`SampledSensor.reading`): on the physics steps between samples
the same reading object comes back, so a sensor costs its model's work at its own rate, not at
the physics rate (only the due and delivery checks run every step).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Generic, Literal, Protocol, TypeVar

import mujoco

from inhand.sensors.stages import Sample, SampleAndDelay, check_rate, unknown_name_error

__all__ = ["ElementKind", "SampledSensor", "element_id"]

ElementKind = Literal["actuator", "body", "camera", "geom", "joint", "mesh", "sensor", "site"]
"""The kinds of model element a sensor looks up by name."""

_ELEMENTS: dict[str, tuple[mujoco.mjtObj, str]] = {
    "actuator": (mujoco.mjtObj.mjOBJ_ACTUATOR, "nu"),
    "body": (mujoco.mjtObj.mjOBJ_BODY, "nbody"),
    "camera": (mujoco.mjtObj.mjOBJ_CAMERA, "ncam"),
    "geom": (mujoco.mjtObj.mjOBJ_GEOM, "ngeom"),
    "joint": (mujoco.mjtObj.mjOBJ_JOINT, "njnt"),
    "mesh": (mujoco.mjtObj.mjOBJ_MESH, "nmesh"),
    "sensor": (mujoco.mjtObj.mjOBJ_SENSOR, "nsensor"),
    "site": (mujoco.mjtObj.mjOBJ_SITE, "nsite"),
}

C = TypeVar("C", bound="_Named")
T = TypeVar("T")
R = TypeVar("R")


class _Named(Protocol):
    @property
    def name(self) -> str: ...


def element_id(model: mujoco.MjModel, kind: ElementKind, name: str) -> int:
    """The id of the ``kind`` element called ``name`` in ``model``.

    Raises:
        SensorError: no such element; the message names similar ones and those that exist.
    """
    objtype, count = _ELEMENTS[kind]
    i = int(mujoco.mj_name2id(model, objtype, name))
    if i < 0:
        names = (mujoco.mj_id2name(model, objtype, k) for k in range(getattr(model, count)))
        raise unknown_name_error(kind, name, [n for n in names if n])
    return i


class SampledSensor(Generic[C, T]):
    """Base of a sensor that samples on physics steps: its config and its sample queue.

    Args:
        config: the sensor's configuration; its ``name`` is the key of the reading.
        model: the compiled model (its timestep bounds the rate).
        rate_hz: sampling rate, Hz; at most the physics rate.
        delay_s: latency from sampling to delivery, s.

    Raises:
        SensorError: a rate above the physics rate.
    """

    def __init__(self, config: C, model: mujoco.MjModel, *, rate_hz: float, delay_s: float) -> None:
        check_rate(rate_hz, float(model.opt.timestep), sensor=config.name)
        self.config = config
        self._timing: SampleAndDelay[T] = SampleAndDelay(rate_hz, delay_s)
        self._made: tuple[Sample[T], Any] | None = None

    @property
    def name(self) -> str:
        """The sensor's name (``config.name``), the key of its reading."""
        return self.config.name

    def reset(self) -> None:
        """Drop every queued sample (call at the start of an episode)."""
        self._timing.reset()
        self._made = None

    def poll(self, t: float, take: Callable[..., T], *args: Any) -> Sample[T] | None:
        """Record ``take(*args)`` if a sample is due at ``t`` (s), then the sample delivered by
        ``t``.

        ``take`` is called only when a sample is due (it may draw noise); None before the first
        sample is delivered. (Arguments, not a closure: this runs on every physics step.)
        """
        timing = self._timing
        if timing.due(t):
            timing.record(t, take(*args))
        return timing.output(t)

    def reading(self, sample: Sample[T], make: Callable[[Sample[T]], R]) -> R:
        """``make(sample)``, made once per delivered sample and returned again until the next.

        Readings are frozen and their arrays copies of the sample's, so handing the same
        object to every physics step between two deliveries is what the device does: it
        reports one value per sample.
        """
        made = self._made
        if made is None or made[0] is not sample:
            made = self._made = (sample, make(sample))
        return made[1]
