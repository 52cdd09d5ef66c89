"""The plant samples a scheduled sensor only when a sample is due and delivers it when read.

Against the same sensors read on every physics step (the plain SimSensor form), a plant must
report the same readings at every read, draw the same noise in the same order, and call a
sensor's sampling only at its own rate.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
import pytest

from inhand.control.interface import Command, Observation
from inhand.experiments.reorient.config import ReorientExperimentConfig
from inhand.experiments.reorient.world import trial_world
from inhand.sensors.joint_encoder import JointEncoder, JointEncoderConfig
from inhand.sensors.readings import Force3, Reading
from inhand.sensors.sampled import PassedOn, ScheduledSensor
from inhand.sensors.stages import SampleAndDelay
from inhand.sim.plant import SimPlant, SimSensor


class _Plain:
    """A sensor seen only through ``read`` (the plant must read it on every step)."""

    def __init__(self, sensor: SimSensor) -> None:
        self._sensor = sensor
        self.name = sensor.name

    def read(self, data: mujoco.MjData, rng: np.random.Generator) -> Reading:
        return self._sensor.read(data, rng)


class _Counting(PassedOn):
    """A scheduled sensor passed on, counting the samples the plant has it take and skip."""

    def __init__(self, sensor: ScheduledSensor) -> None:
        super().__init__(sensor)
        self.taken, self.skipped = 0, 0

    def take(self, data: mujoco.MjData, rng: np.random.Generator) -> bool:
        taken = self.sensor.take(data, rng)
        self.taken += taken
        return taken

    def skip(self, data: mujoco.MjData, rng: np.random.Generator) -> bool:
        skipped = super().skip(data, rng)
        self.skipped += skipped
        return skipped


def _plant(wrap: bool, seed: int) -> tuple[SimPlant, np.random.Generator]:
    """The s1 trial's plant rebuilt around noisy encoders (333 Hz on 500 Hz physics, 4 ms
    late) and its fingertip sensors, each wrapped in :class:`_Plain` when ``wrap``."""
    world = trial_world(ReorientExperimentConfig())
    model, base = world.model, world.plant
    names = tuple(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(16))
    encoder = JointEncoder(
        JointEncoderConfig(joint_names=names, noise_std_rad=1e-3, rate_hz=333.0, delay_s=0.004),
        model,
    )
    sensors: Sequence[SimSensor] = base.sensors
    rng = np.random.default_rng(seed)
    plant = SimPlant(
        model,
        config=base.config,
        joint_sensor=_Plain(encoder) if wrap else encoder,  # type: ignore[arg-type]
        sensors=[_Plain(s) for s in sensors] if wrap else sensors,
        rng=rng,
    )
    mujoco.mj_copyData(plant.data, model, base.data)  # the trial's start: object held out
    return plant, rng


def _same(a: Observation, b: Observation) -> None:
    assert a.t == b.t
    assert (a.joints.t, a.joints.valid) == (b.joints.t, b.joints.valid)
    np.testing.assert_array_equal(a.joints.q, b.joints.q)
    assert list(a.readings) == list(b.readings)
    for key, ra in a.readings.items():
        rb = b.readings[key]
        assert isinstance(ra, Force3) and isinstance(rb, Force3)
        assert (ra.t, ra.valid, ra.saturated) == (rb.t, rb.valid, rb.saturated), key
        np.testing.assert_array_equal(ra.force_S, rb.force_S)


def test_scheduled_sensors_read_as_sensors_stepped_every_physics_step() -> None:
    scheduled, rng_s = _plant(False, seed=3)
    plain, rng_p = _plant(True, seed=3)
    scheduled.step(3)
    plain.step(3)
    q = scheduled.read().joints.q  # delivered 4 ms after its sample
    lo, hi = scheduled.model.jnt_range[:16].T
    close = np.where(np.arange(16) % 4 == 0, 0.0, 0.9)  # flex every finger onto the object
    touched = 0
    for k, n in enumerate([1, 2, 3, 5, 1, 1, 7, 5, 4] * 12):
        cmd = Command(q_target=np.clip(q + close * min(1.0, k / 40), lo, hi))
        scheduled.write(cmd)
        plain.write(cmd)
        scheduled.step(n)
        plain.step(n)
        a, b = scheduled.read(), plain.read()
        _same(a, b)
        touched += any(float(np.linalg.norm(r.force_S)) > 0.1 for r in a.readings.values())
    assert touched > 20, "the fingers never pressed the object: the forces were not compared"
    assert rng_s.bit_generator.state == rng_p.bit_generator.state  # the same draws, in order


@pytest.mark.parametrize("steps_per_call", [1, 5, 200])
def test_a_sensor_samples_at_its_rate_and_skips_what_nobody_reads(steps_per_call: int) -> None:
    """The s1 fingertip sensor at 250 Hz on 500 Hz physics, 1 ms late: a sample every other
    step, and of those in one ``step(n)`` only the ones the next read can still see are made
    (the last, and the one before it when the last is not delivered by then)."""
    world = trial_world(ReorientExperimentConfig())
    base = world.plant
    tip = base.sensors[0]
    assert isinstance(tip, ScheduledSensor)
    counting = _Counting(tip)
    plant = SimPlant(
        world.model,
        config=base.config,
        joint_sensor=base._joint_sensor,
        sensors=[counting],
        rng=np.random.default_rng(0),
    )
    counting.taken = counting.skipped = 0
    for _ in range(200 // steps_per_call):  # 0.4 s at 500 Hz
        plant.step(steps_per_call)
    assert counting.taken + counting.skipped == pytest.approx(0.4 * 250.0, abs=1)
    calls = 200 // steps_per_call
    if steps_per_call == 1:
        assert counting.skipped == 0  # read after every step: every sample may be read
    else:  # per call at most two samples are made (the last, and one still in its delay)
        assert calls <= counting.taken <= 2 * calls


def test_the_sample_queue_stays_short_when_nobody_reads_it() -> None:
    timing: SampleAndDelay[int] = SampleAndDelay(rate_hz=100.0, delay_s=0.035)
    for k in range(5000):
        t = k * 0.01
        if timing.due(t):
            timing.record(t, k)
        assert len(timing._queue) <= 5  # 3.5 periods in flight, and the one delivered
    out = timing.output(49.99)
    assert out is not None and out.value == 4995  # 35 ms before the last sample
