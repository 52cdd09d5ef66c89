"""``inhand up threshold``: s4's arm, finger and tactile sensor controllers as separate
processes beside the simulated plant (Fig. 7), over zenoh on loopback (or threads on an
in-process bus).

Each process runs one :mod:`~inhand.experiments.threshold.nodes` node on its own zenoh session
(listening on its own loopback port, connected to every node started before it; no scouting).
The run ends when the plant says so (the fingers are done, the object is crushed or dropped,
or the time limit passed): the plant writes ``up_summary.json`` and every node stops. Ctrl-C
stops every node cleanly (the nodes ignore SIGINT: this process tells them to stop); each logs
what it is doing, one line per event, and its counters when it stops.
"""

from __future__ import annotations

import json
import logging
import math
import multiprocessing as mp
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from inhand.errors import ConfigError
from inhand.models.arms.s4_arm_robot import s4_kinematics
from inhand.runtime.network import RuntimeNetworkConfig, load_network_config
from inhand.runtime.node import Node
from inhand.runtime.streams import Bus, InprocBus, ZenohBus, ZenohBusConfig
from inhand.runtime.transport import free_loopback_port

from .config import ThresholdRunConfig
from .nodes import NODE_NAMES, ArmNode, FingerNode, SensorNode, UpTimings
from .plant_node import PlantNode

__all__ = ["UpOptions", "run_up"]

BusKind = Literal["zenoh", "inproc"]
_LOG_FORMAT = "%(relativeCreated)7.0f ms  %(message)s"


@dataclass(frozen=True, kw_only=True)
class UpOptions:
    """How ``inhand up threshold`` runs.

    Attributes:
        bus: ``"zenoh"`` (one process per node, loopback) or ``"inproc"`` (threads).
        duration_s: the plant ends the run after this much simulated time, s.
        out: where ``up_summary.json`` goes (``inhand up`` gives it a fresh run folder:
            :mod:`.up_experiment`).
        network: a network file (docs/runtime.md, "Access control"): its allowed peers are
            every node's allowed senders; None: loopback, any sender.
        timings: the nodes' periods and limits.
        wall_limit_s: every node is stopped after this much wall time, whatever the plant
            says, s (None: 60 s + 4 x ``duration_s``).
    """

    bus: BusKind = "zenoh"
    duration_s: float = 30.0
    out: Path = Path("out/up-threshold")
    network: Path | None = None
    timings: UpTimings = field(default_factory=UpTimings)
    wall_limit_s: float | None = None

    @property
    def wall_limit(self) -> float:
        """The wall-clock limit of the run, s."""
        return self.wall_limit_s if self.wall_limit_s is not None else 60.0 + 4 * self.duration_s

    def __post_init__(self) -> None:
        if self.bus not in ("zenoh", "inproc"):
            raise ConfigError(f"bus must be 'zenoh' or 'inproc', got {self.bus!r}")
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise ConfigError(f"duration_s must be > 0 s, got {self.duration_s!r}")


def make_node(
    name: str,
    config: ThresholdRunConfig,
    bus: Bus,
    options: UpOptions,
    finished: Any = None,
    allowed: frozenset[str] | None = None,
) -> Node:
    """Node ``name`` (one of ``plant``, ``sensor``, ``finger``, ``arm``) on ``bus``."""
    c, s, tm = config.controller_config(), config.settings, options.timings
    if name == "plant":
        return PlantNode(
            config, bus, tm, finished=finished, duration_s=options.duration_s,
            out=options.out, allowed=allowed,
        )  # fmt: skip
    if name == "sensor":
        return SensorNode(c, bus, tm, allowed=allowed)
    if name == "finger":
        return FingerNode(
            c, s4_kinematics(), bus, tm, twist_rad=math.radians(s.twist_deg), hold_s=s.hold_s,
            allowed=allowed,
        )  # fmt: skip
    if name == "arm":
        return ArmNode(
            c, s4_kinematics(), bus, tm, lift_m=s.lift_m, forward_m=s.forward_m, allowed=allowed
        )
    raise ConfigError(f"unknown node {name!r}; the nodes are {NODE_NAMES}")


def _network(options: UpOptions) -> RuntimeNetworkConfig | None:
    return None if options.network is None else load_network_config(options.network)


def _node_process(
    name: str,
    config: ThresholdRunConfig,
    options: UpOptions,
    ports: dict[str, int],
    stop: Any,
    finished: Any,
) -> None:
    """One node's process: its zenoh session, the node, until ``stop`` (or Ctrl-C)."""
    logging.basicConfig(level=logging.INFO, format=_LOG_FORMAT, stream=sys.stderr)
    network = _network(options)
    earlier = NODE_NAMES[: NODE_NAMES.index(name)]
    bus = ZenohBus(
        ZenohBusConfig(
            listen_port=ports[name],
            connect=tuple(f"127.0.0.1:{ports[n]}" for n in earlier),
            network=network,
        )
    )
    allowed = network.allowed_peers if network is not None else None
    try:
        node = make_node(name, config, bus, options, finished, allowed)
        node.run(stop)
    except KeyboardInterrupt:
        pass
    finally:
        bus.close()


def run_up(config: ThresholdRunConfig, options: UpOptions) -> dict[str, Any]:
    """Run the four nodes until the plant ends the run; returns the plant's summary."""
    logging.basicConfig(level=logging.INFO, format=_LOG_FORMAT, stream=sys.stderr)
    log = logging.getLogger("inhand.runtime.up")
    options.out.mkdir(parents=True, exist_ok=True)
    summary_path = options.out / "up_summary.json"
    summary_path.unlink(missing_ok=True)
    if options.bus == "inproc":
        _run_threads(config, options)
    else:
        _run_processes(config, options, log)
    if not summary_path.exists():
        return {"ended": "stopped before the end"}
    result: dict[str, Any] = json.loads(summary_path.read_text())
    return result


def _run_threads(config: ThresholdRunConfig, options: UpOptions) -> None:
    bus = InprocBus()
    finished = threading.Event()
    nodes = [make_node(n, config, bus, options, finished) for n in NODE_NAMES]
    running = [node.start() for node in nodes]
    deadline = time.monotonic() + options.wall_limit
    try:
        while not finished.wait(0.1):
            if not all(t.is_alive() for t, _ in running) or time.monotonic() > deadline:
                break
    finally:
        for _, stop in running:
            stop.set()
        for thread, _ in running:
            thread.join(5.0)
        bus.close()


def _start_ignoring_ctrl_c(procs: list[Any]) -> None:
    """Start the node processes with SIGINT ignored (inherited through spawn): a Ctrl-C reaches
    only this process, which stops every node through ``stop``; a node is never cut mid-start
    (a traceback from its imports or its zenoh session opening)."""
    main = threading.current_thread() is threading.main_thread()
    before = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        for p in procs:
            p.start()
    finally:
        if main:
            signal.signal(signal.SIGINT, before)


def _run_processes(config: ThresholdRunConfig, options: UpOptions, log: logging.Logger) -> None:
    ctx = mp.get_context("spawn")
    stop, finished = ctx.Event(), ctx.Event()
    ports = {n: free_loopback_port() for n in NODE_NAMES}
    procs = [
        ctx.Process(
            target=_node_process,
            args=(n, config, options, ports, stop, finished),
            name=f"inhand-{n}",
        )
        for n in NODE_NAMES
    ]
    _start_ignoring_ctrl_c(procs)
    log.info(
        "up: %s", ", ".join(f"{p.name[7:]} pid {p.pid} port {ports[p.name[7:]]}" for p in procs)
    )
    limit = time.monotonic() + options.wall_limit
    interrupted = False
    try:
        while not finished.wait(0.2):
            if time.monotonic() > limit:
                log.warning("up: wall-time limit %.0f s: stopping every node", options.wall_limit)
                break
            dead = [p for p in procs if not p.is_alive()]
            if dead:
                log.warning(
                    "up: %s exited (code %s): stopping the others", dead[0].name, dead[0].exitcode
                )
                break
    except KeyboardInterrupt:
        log.info("up: interrupted: stopping every node")
        interrupted = True
    finally:
        stop.set()
        deadline = time.monotonic() + 10.0
        for p in procs:
            p.join(max(0.1, deadline - time.monotonic()))
        for p in procs:
            if p.is_alive():
                log.warning("up: %s did not stop: terminating it", p.name)
                p.terminate()
                p.join(2.0)
    if interrupted:  # every node stopped: now the caller marks the run interrupted
        raise KeyboardInterrupt
