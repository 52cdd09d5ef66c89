"""Trials as Ray tasks (the optional extra ``pip install inhand[ray]``).

With no address, a private Ray starts for the run and stops after it, with ``workers`` CPUs
and no dashboard. Usage statistics are off (``RAY_USAGE_STATS_ENABLED=0`` is set before Ray is
imported). Every Ray server binds to 127.0.0.1 only: Ray turns a loopback ``_node_ip_address``
into the computer's outward address and listens on every interface, unless
``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` is set before it is imported (its single-computer mode,
the default on macOS and Windows); the run checks the head's address and refuses to go on when
it is not loopback. With an address, the run
joins that cluster as a driver and leaves it running; every node must have the same ``inhand``
installed (no runtime environment is shipped). Each trial is one task of one CPU, never
retried; at most ``workers`` are in flight, and results come back in trial order. An
interruption or a failed trial cancels the tasks still queued or running.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Callable, Sequence
from types import ModuleType
from typing import Any, TypeVar

from inhand.errors import ConfigError, TransportError
from inhand.experiments.parallel import InOrder, ParallelConfig

__all__ = ["LOOPBACK", "import_ray", "map_ray"]

T = TypeVar("T")
R = TypeVar("R")

#: The only address a private Ray binds to.
LOOPBACK = "127.0.0.1"


def import_ray(*, private: bool) -> ModuleType:
    """Ray, with usage statistics off (and in single-computer mode when ``private``: its
    servers bind to loopback); ConfigError saying how to install it when missing."""
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
    if private:
        os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
    try:
        return importlib.import_module("ray")
    except ImportError as exc:
        raise ConfigError(
            "--backend ray needs Ray, which is not installed: pip install 'inhand[ray]'"
        ) from exc


def _connect(ray: ModuleType, config: ParallelConfig) -> None:
    if config.ray_address:
        ray.init(address=config.ray_address, log_to_driver=False, logging_level="WARNING")
        return
    ray.init(
        address="local",
        num_cpus=config.workers,
        include_dashboard=False,
        _node_ip_address=LOOPBACK,
        log_to_driver=False,
        logging_level="WARNING",
        configure_logging=True,
    )
    gcs = str(ray.get_runtime_context().gcs_address)
    if not gcs.startswith(LOOPBACK + ":"):
        ray.shutdown()
        raise TransportError(
            f"the private Ray's head listens on {gcs}, not on {LOOPBACK}: Ray was imported "
            "before RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0 was set; start the run in a new process"
        )


def map_ray(
    fn: Callable[[T], R],
    items: Sequence[T],
    config: ParallelConfig,
    on_result: Callable[[int, R], None],
    on_done: Callable[[], None],
) -> list[R]:
    """:func:`inhand.experiments.parallel.map_trials` on Ray (same arguments)."""
    ray = import_ray(private=not config.ray_address)
    if ray.is_initialized():
        raise ConfigError("Ray is already initialised in this process; run one suite at a time")
    _connect(ray, config)
    try:
        return _run(
            ray, ray.remote(num_cpus=1, max_retries=0)(fn), items, config, on_result, on_done
        )
    finally:
        ray.shutdown()


def _run(
    ray: ModuleType,
    task: Any,
    items: Sequence[T],
    config: ParallelConfig,
    on_result: Callable[[int, R], None],
    on_done: Callable[[], None],
) -> list[R]:
    order: InOrder[R] = InOrder(len(items), on_result)
    pending: dict[Any, int] = {}
    queued = iter(enumerate(items))
    try:
        while True:
            for i, item in queued:
                pending[task.remote(item)] = i
                if len(pending) >= config.workers:
                    break
            if not pending:
                return order.results()
            ready, _ = ray.wait(list(pending), num_returns=1)
            result = ray.get(ready[0])
            on_done()
            order.put(pending.pop(ready[0]), result)
    except BaseException:
        for ref in pending:
            ray.cancel(ref, force=True)
        raise
