"""What every simulated sensor on a compiled model shares: element lookup and the sample queue.

A sensor resolves its model elements by name once (:func:`element_id`, whose error names close
matches and what exists), checks that the physics rate can reach its own (:func:`check_rate`),
and keeps one :class:`~inhand.sensors.stages.SampleAndDelay` queue. :class:`SampledSensor` holds
the config and that queue and gives the sensor its ``name`` and ``reset``. Taking a sample and
delivering one are apart (the :class:`ScheduledSensor` protocol):

- :meth:`SampledSensor.take` takes the sample due at the state's time (noise is drawn only
  then); :attr:`SampledSensor.next_sample_t` says when the next is due, so a plant calls it only
  on the physics steps where one is;
- :meth:`SampledSensor.deliver` gives the reading delivered by a time, made once per delivered
  sample (the same object until the next), so a plant asks for it only when it is read.

A sensor thus costs its model's work at its own rate, not at the physics rate, and nothing at
all on the steps between its samples. :meth:`SampledSensor.read` is both at once (the
:class:`~inhand.sim.plant.SimSensor` form, for a caller that steps the sensor itself).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar, Generic, Literal, Protocol, TypeVar, runtime_checkable

import mujoco
import numpy as np

from inhand.sensors.readings import Reading
from inhand.sensors.stages import (
    Sample,
    SampleAndDelay,
    check_rate,
    unknown_name_error,
)

__all__ = [
    "ElementKind",
    "PassedOn",
    "SampledSensor",
    "ScheduledSensor",
    "SkippableSensor",
    "element_id",
]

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
R = TypeVar("R", bound=Reading)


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


@runtime_checkable
class ScheduledSensor(Protocol):
    """A sensor whose sampling and delivery a plant drives apart (a :class:`SampledSensor`, or a
    wrapper that passes both on).

    The contract: :meth:`take` (or, for a :class:`SkippableSensor` whose sample nobody will
    read, its ``skip``) is called on every physics step whose time ``t`` has
    ``t + TIME_EPS_S >= next_sample_t`` (on the others it would do nothing), in a fixed order
    among the plant's sensors (they share one noise generator); :meth:`deliver` at any later
    time, which only goes forward.
    """

    @property
    def name(self) -> str:
        """Key of the reading in ``Observation.readings``."""
        ...

    @property
    def next_sample_t(self) -> float:
        """When the next sample is due, s (-inf before the first)."""
        ...

    def take(self, data: mujoco.MjData, rng: np.random.Generator) -> bool:
        """Take the sample due at ``data.time``, if one is (drawing its noise); True if taken."""
        ...

    def deliver(self, t: float) -> Reading:
        """The reading the device reports at ``t``, s."""
        ...

    def read(self, data: mujoco.MjData, rng: np.random.Generator) -> Reading:
        """:meth:`take` then :meth:`deliver` at ``data.time`` (stepped by the caller)."""
        ...


@runtime_checkable
class SkippableSensor(ScheduledSensor, Protocol):
    """A scheduled sensor that can pass over a sample nobody will read, drawing its noise."""

    @property
    def skippable(self) -> bool:
        """Whether it can (the noise a sample draws does not depend on the state)."""
        ...

    def superseded(self, t: float, t_read: float, dt: float) -> bool:
        """Whether a sample due at ``t`` is replaced by one delivered by ``t_read``."""
        ...

    def skip(self, data: mujoco.MjData, rng: np.random.Generator) -> bool:
        """Pass over the sample due at ``data.time``, its noise drawn and dropped."""
        ...


class PassedOn:
    """A scheduled sensor passed on as it is: a wrapper overrides only what it changes (its
    name, the generator its noise comes from, the reading it delivers) and stays scheduled.

    Args:
        sensor: the wrapped sensor.
    """

    def __init__(self, sensor: ScheduledSensor) -> None:
        self.sensor = sensor
        self._skipper: SkippableSensor | None = (
            sensor if isinstance(sensor, SkippableSensor) and sensor.skippable else None
        )

    @property
    def name(self) -> str:
        """The wrapped sensor's name."""
        return self.sensor.name

    @property
    def next_sample_t(self) -> float:
        """When the wrapped sensor's next sample is due, s."""
        return self.sensor.next_sample_t

    def take(self, data: mujoco.MjData, rng: np.random.Generator) -> bool:
        """The wrapped sensor's sample, if one is due."""
        return self.sensor.take(data, rng)

    def deliver(self, t: float) -> Reading:
        """The wrapped sensor's reading delivered by ``t``, s."""
        return self.sensor.deliver(t)

    @property
    def skippable(self) -> bool:
        """Whether the wrapped sensor can skip a sample nobody reads."""
        return self._skipper is not None

    def superseded(self, t: float, t_read: float, dt: float) -> bool:
        """The wrapped sensor's :meth:`SampledSensor.superseded` (False if it cannot skip)."""
        s = self._skipper
        return s is not None and s.superseded(t, t_read, dt)

    def skip(self, data: mujoco.MjData, rng: np.random.Generator) -> bool:
        """The wrapped sensor's :meth:`SampledSensor.skip`."""
        if self._skipper is None:
            raise TypeError(f"{self.sensor.name} cannot skip a sample")
        return self._skipper.skip(data, rng)

    def read(self, data: mujoco.MjData, rng: np.random.Generator) -> Reading:
        """:meth:`take` then :meth:`deliver` at ``data.time``."""
        self.take(data, rng)
        return self.deliver(float(data.time))


class SampledSensor(ABC, Generic[C, T, R]):
    """Base of a sensor that samples on physics steps: its config and its sample queue.

    A subclass says what one sample is (:meth:`_take`, from the state, drawing its noise), what
    reading a delivered sample makes (:meth:`_make`) and what it reports before its first
    delivery (:meth:`_invalid`).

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
        self._made: tuple[Sample[T], R] | None = None

    @property
    def name(self) -> str:
        """The sensor's name (``config.name``), the key of its reading."""
        return self.config.name

    def reset(self) -> None:
        """Drop every queued sample (call at the start of an episode)."""
        self._timing.reset()
        self._made = None

    @property
    def next_sample_t(self) -> float:
        """When the next sample is due, s (-inf before the first)."""
        return self._timing.next_due_t

    def take(self, data: mujoco.MjData, rng: np.random.Generator) -> bool:
        """Take the sample due at ``data.time``, if one is; True if one was taken.

        Noise is drawn from ``rng`` only then.
        """
        t = float(data.time)
        timing = self._timing
        if not timing.due(t):
            return False
        timing.record(t, self._take(data, rng))
        return True

    skippable: ClassVar[bool] = False
    """True when the noise a sample draws does not depend on the state (:meth:`_skip_draws`
    can draw it without the sample), so a plant may skip a sample nobody will read."""

    def superseded(self, t: float, t_read: float, dt: float) -> bool:
        """Whether a sample due at ``t`` (s) would be replaced by a later one delivered by
        ``t_read`` (s), the earliest time anybody reads the sensor, on physics steps of
        ``dt`` (s): such a sample is never delivered to a reader."""
        return self._timing.superseded(t, t_read, dt)

    def skip(self, data: mujoco.MjData, rng: np.random.Generator) -> bool:
        """Pass over the sample due at ``data.time`` (if one is) without making it: its noise
        is drawn and dropped, so every later draw is what it would have been, and the grid
        advances as if it were taken. For a sample :meth:`superseded` says nobody reads; only
        for a ``skippable`` sensor. True if one was due."""
        t = float(data.time)
        timing = self._timing
        if not timing.due(t):
            return False
        self._skip_draws(rng)
        timing.skip(t)
        return True

    def _skip_draws(self, rng: np.random.Generator) -> None:
        """Draw exactly what :meth:`_take` draws, for a ``skippable`` sensor."""
        raise NotImplementedError(f"{type(self).__name__} cannot skip a sample")

    def deliver(self, t: float) -> R:
        """The reading delivered by ``t`` (s): :meth:`_make` of the latest delivered sample,
        made once per sample and returned again until the next, or :meth:`_invalid` before the
        first.

        Readings are frozen and their arrays the sample's own, read-only, so handing the same
        object out until the next delivery is what the device does: one value per sample.
        """
        sample = self._timing.output(t)
        if sample is None:
            return self._invalid(t)
        made = self._made
        if made is None or made[0] is not sample:
            made = self._made = (sample, self._make(sample))
        return made[1]

    def read(self, data: mujoco.MjData, rng: np.random.Generator) -> R:
        """Advance the sensor to ``data.time`` and return its latest delivered reading:
        :meth:`take` then :meth:`deliver` (call once per physics step).

        Before the first sample is delivered the reading is ``valid=False`` with zeros.
        """
        self.take(data, rng)
        return self.deliver(float(data.time))

    @abstractmethod
    def _take(self, data: mujoco.MjData, rng: np.random.Generator) -> T:
        """One sample from the state ``data`` holds, with its noise drawn from ``rng``."""

    @abstractmethod
    def _make(self, sample: Sample[T]) -> R:
        """The reading a delivered sample makes (its arrays read-only)."""

    @abstractmethod
    def _invalid(self, t: float) -> R:
        """The reading at ``t`` before the first delivery: ``valid=False``, zeros."""
