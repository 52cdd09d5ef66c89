"""Round-trip latency of plant requests over the runtime's transport on loopback.

    python examples/runtime_latency.py [--requests 2000] [--transport zenoh|inproc]

The plant (the reorient trial's Allegro world, a SimPlant) is served from a second process
(spawn) over zenoh on tcp/127.0.0.1 (``inproc``: a server thread in this process); the client
times, per request: ``info`` (an empty request: transport + codec), ``step(1)`` (one physics
step on the server included) and ``read`` (an observation of 16 joints and four fingertip forces
back). Printed: p50 / p99 / max in microseconds. A measurement, not a test: the numbers depend
on the machine and its load.
"""

import argparse
import multiprocessing as mp
import sys
import time
from pathlib import Path

import numpy as np

from inhand.runtime.plant_server import PlantServer, PlantServerConfig, serve_zenoh
from inhand.runtime.remote_plant import RemotePlant
from inhand.runtime.transport import ZenohClient, ZenohEndpoint, free_loopback_port, inproc_pair


def _plant():  # type: ignore[no-untyped-def]
    from inhand.experiments.reorient.config import ReorientExperimentConfig
    from inhand.experiments.reorient.world import build_world, choose_object

    config = ReorientExperimentConfig()
    obj_seq, sensor_seq = np.random.SeedSequence(0).spawn(2)
    obj = choose_object(config.object_name, np.random.default_rng(obj_seq))
    plant = build_world(config, obj, np.random.default_rng(sensor_seq)).plant
    return plant, {}


def _time(label: str, call, n: int) -> None:  # type: ignore[no-untyped-def]
    for _ in range(50):  # warm up
        call()
    dt = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter()
        call()
        dt[i] = time.perf_counter() - t0
    us = dt * 1e6
    p50, p99 = np.percentile(us, [50, 99])
    print(f"{label:8s} p50 {p50:7.0f} us   p99 {p99:7.0f} us   max {us.max():7.0f} us")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--requests", type=int, default=2000)
    parser.add_argument("--transport", choices=("zenoh", "inproc"), default="zenoh")
    args = parser.parse_args()
    config = PlantServerConfig(watchdog_timeout_s=30.0)
    if args.transport == "inproc":
        server_ch, client_ch = inproc_pair()
        plant, _ = _plant()
        thread, stop_t = PlantServer(plant=plant, channel=server_ch, config=config).start()
        remote = RemotePlant(client_ch)
    else:
        ctx = mp.get_context("spawn")
        endpoint = ZenohEndpoint(port=free_loopback_port(), key="bench/plant")
        stop, ready = ctx.Event(), ctx.Event()
        proc = ctx.Process(target=serve_zenoh, args=(_plant, endpoint, config, stop, ready))
        proc.start()
        if not ready.wait(120.0):
            sys.exit("the plant process did not come up")
        remote = RemotePlant(ZenohClient(endpoint))
    print(f"transport {args.transport}, {args.requests} requests each, plant dt {remote.dt} s")
    _time("info", lambda: remote.time, args.requests)
    _time("step(1)", lambda: remote.step(1), args.requests)
    _time("read", remote.read, args.requests)
    remote.close()
    if args.transport == "inproc":
        stop_t.set()
        thread.join()
    else:
        stop.set()
        proc.join()


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    main()
