"""Sensor stages: noise statistics, quantisation, saturation, sampling and delay timing."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inhand.errors import ConfigError, SensorError
from inhand.sensors.stages import (
    GaussianNoise,
    Quantize,
    SampleAndDelay,
    Saturate,
    check_rate,
    unknown_name_error,
)


def test_gaussian_noise_per_axis_std_and_mean() -> None:
    std = np.array([0.01, 0.05, 0.2])
    noise = GaussianNoise(std)
    rng = np.random.default_rng(0)
    x0 = np.array([1.0, -2.0, 3.0])
    samples = np.array([noise(x0, rng) for _ in range(20_000)])
    est = samples.std(axis=0)
    assert np.all(np.abs(est / std - 1.0) < 0.10)
    assert np.all(np.abs(samples.mean(axis=0) - x0) < 4 * std / math.sqrt(20_000))
    # axes are independent
    corr = np.corrcoef(samples.T)
    assert np.all(np.abs(corr[np.triu_indices(3, 1)]) < 0.05)


def test_gaussian_noise_scalar_broadcasts_and_zero_draws_nothing() -> None:
    rng = np.random.default_rng(1)
    y = GaussianNoise(0.1)(np.zeros((4, 3)), rng)
    assert y.shape == (4, 3) and np.all(y != 0.0)
    rng_a, rng_b = np.random.default_rng(2), np.random.default_rng(2)
    x = np.array([0.5, 0.25])
    assert np.array_equal(GaussianNoise(0.0)(x, rng_a), x)
    assert rng_a.random() == rng_b.random()  # no draw consumed


def test_gaussian_noise_reproducible_with_seed() -> None:
    n = GaussianNoise([0.1, 0.2, 0.3])
    a = n(np.zeros(3), np.random.default_rng(5))
    b = n(np.zeros(3), np.random.default_rng(5))
    assert np.array_equal(a, b)


@pytest.mark.parametrize("bad", [-0.1, float("nan"), [0.1, -1.0]])
def test_gaussian_noise_rejects_bad_std(bad: object) -> None:
    with pytest.raises(ConfigError, match=r"std.*>= 0"):
        GaussianNoise(bad)  # type: ignore[arg-type]


def test_quantize_steps() -> None:
    q = Quantize(0.01)
    x = np.array([0.0, 0.004, 0.006, -0.014, 0.1234, 1.0])
    assert np.allclose(q(x), [0.0, 0.0, 0.01, -0.01, 0.12, 1.0], atol=1e-15)
    xs = np.linspace(-1, 1, 10_001)
    y = q(xs)
    assert np.max(np.abs(y - xs)) <= 0.005 + 1e-12
    assert np.allclose(y / 0.01, np.round(y / 0.01), atol=1e-9)  # on the grid
    assert len(np.unique(np.round(y, 9))) == 201
    assert np.array_equal(q(y), y)  # idempotent
    per_axis = Quantize([0.1, 1.0])(np.array([0.26, 2.6]))
    assert np.allclose(per_axis, [0.3, 3.0])
    with pytest.raises(ConfigError, match=r"resolution.*> 0.*0.0"):
        Quantize(0.0)


def test_saturate_clips_and_reports() -> None:
    sat = Saturate([-1.0, -1.0, -4.0], [1.0, 1.0, 4.0])
    y, flag = sat(np.array([0.5, -0.2, 3.9]))
    assert not flag and np.array_equal(y, [0.5, -0.2, 3.9])
    y, flag = sat(np.array([2.0, -0.2, -7.0]))
    assert flag and np.array_equal(y, [1.0, -0.2, -4.0])
    y, flag = sat(np.array([1.0, -1.0, 4.0]))  # at the limit is not saturated
    assert not flag
    _, flag = sat(np.array([np.nan, 0.0, 0.0]))
    assert not flag
    with pytest.raises(ConfigError, match="low < high"):
        Saturate(1.0, 1.0)


def _run(stage: SampleAndDelay[float], dt: float, t_end: float) -> list[tuple[float, float | None]]:
    out: list[tuple[float, float | None]] = []
    n = round(t_end / dt)
    t = 0.0
    for _ in range(n + 1):
        s = stage.step(t, t)  # value = the sample time, so the output says when it was taken
        out.append((t, None if s is None else s.value))
        t += dt  # accumulated like physics time: carries rounding error
    return out


def test_sample_and_delay_exact_times() -> None:
    stage: SampleAndDelay[float] = SampleAndDelay(100.0, 0.025)
    for t, v in _run(stage, 0.001, 0.2):
        if t < 0.025 - 1e-9:
            assert v is None, f"valid before the first delivery at t={t}"
        else:
            expected = math.floor((t - 0.025) / 0.01 + 1e-6) * 0.01
            assert v is not None and v == pytest.approx(expected, abs=1e-9), t


def test_sample_and_delay_zero_delay_and_full_rate() -> None:
    stage: SampleAndDelay[float] = SampleAndDelay(1000.0, 0.0)
    for t, v in _run(stage, 0.001, 0.05):
        assert v == pytest.approx(t, abs=1e-12)


def test_sample_and_delay_period_not_a_multiple_of_the_step() -> None:
    stage: SampleAndDelay[float] = SampleAndDelay(300.0, 0.0)
    taken = sorted({v for _, v in _run(stage, 0.002, 0.1) if v is not None})
    # each sample at the first 2 ms step at or after k / 300 s
    expected = sorted({math.ceil(k / 300.0 / 0.002 - 1e-6) * 0.002 for k in range(31)})
    assert np.allclose(taken, expected[: len(taken)], atol=1e-9)
    assert len(taken) == 31


def test_sample_and_delay_anchors_at_first_call_and_resets() -> None:
    stage: SampleAndDelay[str] = SampleAndDelay(10.0, 0.05)
    assert stage.step(0.37, "a") is None
    assert stage.step(0.42, "b") is not None and stage.output(0.42).value == "a"  # type: ignore[union-attr]
    assert not stage.due(0.46)
    assert stage.due(0.47)
    stage.reset()
    assert stage.output(10.0) is None


@pytest.mark.parametrize(("rate", "delay"), [(0.0, 0.0), (-5.0, 0.0), (100.0, -0.001)])
def test_sample_and_delay_validates(rate: float, delay: float) -> None:
    with pytest.raises(ConfigError, match=repr(rate) if rate <= 0 else "delay_s"):
        SampleAndDelay(rate, delay)


def test_check_rate_and_name_error() -> None:
    check_rate(500.0, 0.002, sensor="s")
    with pytest.raises(SensorError, match=r"1000.*500"):
        check_rate(1000.0, 0.002, sensor="s")
    err = unknown_name_error("geom", "index_tp", ["index_tip", "thumb_tip", "floor"])
    assert "index_tip" in str(err) and "floor" in str(err)
