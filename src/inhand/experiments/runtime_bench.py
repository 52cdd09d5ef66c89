"""``inhand bench runtime``: plant requests over the runtime's transport, beside a control period.

The reorient trial's Allegro world (a SimPlant) is served from a second process (spawn) over
zenoh on tcp/127.0.0.1 (``--transport inproc``: a server thread in this process). The client
times, per request, the round trip of an empty ``info`` request (transport and codec: the
message latency) and of one control tick as a controller makes it: ``read`` (16 joints and four
fingertip forces back), ``write`` (16 joint targets) and ``step(5)`` (the five 2 ms physics
steps of s1's 10 ms tick, on the server). The criterion: a tick's p99 over the wire fits in
half of s1's 10 ms period.
"""

from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Literal

import numpy as np

from inhand.checks import check_int
from inhand.control.interface import Command
from inhand.control.plant import Plant
from inhand.errors import ConfigError
from inhand.experiments.criteria import Criterion, at_most, is_true
from inhand.experiments.registry import register
from inhand.experiments.skeleton import Experiment, Outcome, RunContext
from inhand.runtime.plant_server import PlantServer, PlantServerConfig, serve_zenoh
from inhand.runtime.remote_plant import RemotePlant
from inhand.runtime.transport import ZenohClient, ZenohEndpoint, free_loopback_port, inproc_pair

__all__ = ["RuntimeBench", "RuntimeBenchConfig", "bench_runtime"]

_CONTROL_PERIOD_S = 0.01  # s1 at 100 Hz
_STEPS_PER_TICK = 5


def reorient_plant() -> tuple[Plant, Mapping[str, Callable[[], None]]]:
    """The reorient trial's Allegro world, seed 0 (a plant process's ``make_plant``)."""
    from inhand.experiments.reorient.config import ReorientExperimentConfig
    from inhand.experiments.reorient.world import build_world, choose_object

    config = ReorientExperimentConfig()
    obj_seq, sensor_seq = np.random.SeedSequence(0).spawn(2)
    obj = choose_object(config.object_name, np.random.default_rng(obj_seq))
    return build_world(config, obj, np.random.default_rng(sensor_seq)).plant, {}


def _times_us(call: Callable[[], object], n: int) -> np.ndarray:
    for _ in range(min(20, n)):  # warm up
        call()
    out = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter()
        call()
        out[i] = time.perf_counter() - t0
    return out * 1e6


def bench_runtime(
    transport: Literal["zenoh", "inproc"], requests: int, progress: Callable[[float], None]
) -> dict[str, float]:
    """Message and tick round trips (us) over ``transport``, ``requests`` of each."""
    config = PlantServerConfig(watchdog_timeout_s=60.0)
    if transport == "inproc":
        server_ch, client_ch = inproc_pair()
        plant, _ = reorient_plant()
        thread, stop_t = PlantServer(plant=plant, channel=server_ch, config=config).start()
        remote = RemotePlant(client_ch)
    else:
        ctx = mp.get_context("spawn")
        endpoint = ZenohEndpoint(port=free_loopback_port(), key="bench/plant")
        stop, ready = ctx.Event(), ctx.Event()
        proc = ctx.Process(target=serve_zenoh, args=(reorient_plant, endpoint, config, stop, ready))
        proc.start()
        if not ready.wait(120.0):
            proc.terminate()
            raise ConfigError("the plant process did not come up within 120 s")
        remote = RemotePlant(ZenohClient(endpoint))
    try:
        q = np.asarray(remote.read().q_command, dtype=float)
        info = _times_us(lambda: remote.time, requests)
        progress(0.5)

        def tick() -> None:
            remote.read()
            remote.write(Command(q_target=q))
            remote.step(_STEPS_PER_TICK)

        ticks = _times_us(tick, requests)
        progress(0.5)
    finally:
        remote.close()
        if transport == "inproc":
            stop_t.set()
            thread.join()
        else:
            stop.set()
            proc.join()
    return {
        "message_latency_p50_us": float(np.percentile(info, 50)),
        "message_latency_p99_us": float(np.percentile(info, 99)),
        "tick_round_trip_p50_us": float(np.percentile(ticks, 50)),
        "tick_round_trip_p99_us": float(np.percentile(ticks, 99)),
        "control_period_us": _CONTROL_PERIOD_S * 1e6,
        "requests": float(requests),
    }


@dataclass(frozen=True, kw_only=True)
class RuntimeBenchConfig:
    """The benchmark's settings.

    Attributes:
        transport: ``"zenoh"`` (a plant process over loopback) or ``"inproc"``.
        requests: round trips timed per kind.
        seed: unused (the world is seed 0); kept for the skeleton.
    """

    transport: Literal["zenoh", "inproc"] = "zenoh"
    requests: int = 1000
    seed: int = 0

    def __post_init__(self) -> None:
        if self.transport not in ("zenoh", "inproc"):
            raise ConfigError(f"transport must be 'zenoh' or 'inproc', got {self.transport!r}")
        check_int(self, "requests", minimum=10)


class RuntimeBench(Experiment[RuntimeBenchConfig]):
    """Plant requests over the runtime's transport beside s1's control period."""

    name = "runtime"
    summary = "runtime: message and control-tick round trips over zenoh (loopback) or inproc"
    kind = "benchmark"

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument("--transport", choices=("zenoh", "inproc"), default="zenoh")
        p.add_argument("--requests", type=int, default=1000, help="round trips per kind")

    def config_from_args(self, args: argparse.Namespace) -> RuntimeBenchConfig:
        return RuntimeBenchConfig(transport=args.transport, requests=args.requests, seed=args.seed)

    def default_config(self) -> RuntimeBenchConfig:
        return RuntimeBenchConfig()

    def fast_config(self) -> RuntimeBenchConfig:
        return RuntimeBenchConfig(transport="inproc", requests=20)

    def run(self, config: RuntimeBenchConfig, ctx: RunContext) -> Outcome:
        progress = ctx.progress(1.0, "parts")
        return Outcome(metrics=bench_runtime(config.transport, config.requests, progress))

    def criteria(self, config: RuntimeBenchConfig, outcome: Outcome) -> list[Criterion]:
        m = outcome.metrics
        ok = all(isinstance(v, float) and math.isfinite(v) and v > 0 for v in m.values())
        return [
            is_true("figures_finite_positive", ok, "every figure measured"),
            at_most(
                "tick_round_trip_p99_us",
                m.get("tick_round_trip_p99_us"),
                0.5 * _CONTROL_PERIOD_S * 1e6,
                "half of s1's 10 ms period (read, write, step(5) over the wire)",
            ),
        ]

    def headline(self, config: RuntimeBenchConfig) -> str:
        return f"bench runtime: {config.transport}, {config.requests} round trips per kind"


register(RuntimeBench())
