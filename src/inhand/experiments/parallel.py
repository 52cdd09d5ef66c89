"""Trials in parallel: a process pool on this computer, or Ray tasks on a local or remote cluster.

:func:`map_trials` runs ``fn(item)`` for every item and hands the results back in item order,
whatever order they finish in, so a suite's rows are the serial run's rows. ``fn`` must be a
picklable module-level function of its item alone (the item carries its seed): a trial then
gives the same result in any process, which the suites' tests check.

- ``workers == 1`` with the pool runs every trial here, in this process (no pickling).
- ``pool``: :class:`concurrent.futures.ProcessPoolExecutor` over ``spawn`` processes that
  ignore Ctrl-C; an interruption or a failed trial cancels what has not started and
  terminates the workers, so none is left behind.
- ``ray``: :mod:`inhand.experiments.ray_tasks` (an optional extra, ``pip install inhand[ray]``).
"""

from __future__ import annotations

import argparse
import contextlib
import multiprocessing as mp
import os
import signal
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Generic, Literal, TypeVar

from inhand.errors import ConfigError

__all__ = [
    "BACKENDS",
    "Backend",
    "InOrder",
    "ParallelConfig",
    "add_parallel_arguments",
    "default_workers",
    "map_trials",
    "parallel_from_args",
]

T = TypeVar("T")
R = TypeVar("R")

Backend = Literal["pool", "ray"]
BACKENDS: tuple[Backend, ...] = ("pool", "ray")
_MAX_WORKERS = 4096
_JOIN_S = 5.0


def default_workers() -> int:
    """Every core of this computer (``os.cpu_count()``, 1 when it cannot tell)."""
    return os.cpu_count() or 1


@dataclass(frozen=True, kw_only=True)
class ParallelConfig:
    """Where a suite's trials run.

    Attributes:
        workers: trials run at once: processes of the pool, or Ray tasks in flight (on a
            cluster, its CPU count keeps every core busy); 1 with the pool runs them here.
        backend: "pool" (processes on this computer) or "ray" (Ray tasks).
        ray_address: with "ray": "" starts a private Ray on loopback for this run; otherwise the
            address of a running cluster (``HOST:PORT`` or ``ray://HOST:10001``).
    """

    workers: int = 1
    backend: Backend = "pool"
    ray_address: str = ""

    def __post_init__(self) -> None:
        if isinstance(self.workers, bool) or not isinstance(self.workers, int):
            raise ConfigError(f"workers must be an integer, got {self.workers!r}")
        if not 1 <= self.workers <= _MAX_WORKERS:
            raise ConfigError(f"workers must be between 1 and {_MAX_WORKERS}, got {self.workers}")
        if self.backend not in BACKENDS:
            raise ConfigError(f"backend {self.backend!r} unknown; use one of {', '.join(BACKENDS)}")
        if self.ray_address and self.backend != "ray":
            raise ConfigError(
                f"a Ray address ({self.ray_address!r}) needs the ray backend, got {self.backend!r}"
            )


def map_trials(
    fn: Callable[[T], R],
    items: Sequence[T],
    config: ParallelConfig,
    on_result: Callable[[int, R], None] = lambda i, r: None,
    on_done: Callable[[], None] = lambda: None,
) -> list[R]:
    """``[fn(item) for item in items]``, run as ``config`` says.

    Args:
        fn: a picklable module-level function of one item.
        items: picklable arguments, one per trial.
        config: workers and backend.
        on_result: called with (index, result) in item order, as soon as every earlier item is
            back (a suite streams its rows to disk here).
        on_done: called once per finished trial, in the order they finish (a progress bar).

    Returns:
        The results in item order. A trial's exception is raised here, after the other trials
        are cancelled and the workers stopped.
    """
    if config.backend == "ray":
        from inhand.experiments.ray_tasks import map_ray

        return map_ray(fn, items, config, on_result, on_done)
    if config.workers == 1 or len(items) <= 1:
        out = []
        for i, item in enumerate(items):
            out.append(fn(item))
            on_done()
            on_result(i, out[-1])
        return out
    return _map_pool(fn, items, min(config.workers, len(items)), on_result, on_done)


class InOrder(Generic[R]):
    """Results that arrive in any order, handed on in index order (``on_result``)."""

    def __init__(self, n: int, on_result: Callable[[int, R], None]) -> None:
        self._results: dict[int, R] = {}
        self._next = 0
        self._n = n
        self._on_result = on_result

    def put(self, i: int, result: R) -> None:
        """Keep result ``i``; hand on every result whose predecessors are all back."""
        self._results[i] = result
        while self._next in self._results:
            self._on_result(self._next, self._results[self._next])
            self._next += 1

    def results(self) -> list[R]:
        """Every result in index order (all must be back)."""
        return [self._results[i] for i in range(self._n)]


def _ignore_sigint() -> None:
    """Worker initializer: Ctrl-C is the parent's to handle (it terminates the workers)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _map_pool(
    fn: Callable[[T], R],
    items: Sequence[T],
    workers: int,
    on_result: Callable[[int, R], None],
    on_done: Callable[[], None],
) -> list[R]:
    pool = ProcessPoolExecutor(
        max_workers=workers, mp_context=mp.get_context("spawn"), initializer=_ignore_sigint
    )
    order: InOrder[R] = InOrder(len(items), on_result)
    try:
        futures: dict[Future[R], int] = {pool.submit(fn, item): i for i, item in enumerate(items)}
        for fut in as_completed(futures):
            result = fut.result()
            on_done()
            order.put(futures[fut], result)
    except BaseException:
        _terminate(pool)
        raise
    pool.shutdown(wait=True)
    return order.results()


def _terminate(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and stop the workers now (a trial may run for minutes)."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in processes:
        with contextlib.suppress(Exception):
            p.terminate()
    for p in processes:
        with contextlib.suppress(Exception):
            p.join(_JOIN_S)
            if p.is_alive():
                p.kill()


def add_parallel_arguments(p: argparse.ArgumentParser) -> None:
    """``--workers``, ``--backend`` and ``--ray-address`` for an experiment with trials."""
    p.add_argument(
        "--workers",
        type=int,
        default=default_workers(),
        help=f"trials run at once (default: every core, {default_workers()}); 1 runs them here",
    )
    p.add_argument(
        "--backend",
        default="pool",
        metavar="{" + ",".join(BACKENDS) + "}",
        help="pool: processes on this computer (default); ray: Ray tasks "
        "(pip install 'inhand[ray]')",
    )
    p.add_argument(
        "--ray-address",
        default="",
        help="with --backend ray: a running cluster's address (default: a private Ray on "
        "127.0.0.1 for this run)",
    )


def parallel_from_args(args: argparse.Namespace) -> ParallelConfig:
    """The options' values, checked (ConfigError naming a bad one)."""
    backend: Backend = "ray" if args.backend == "ray" else "pool"
    if args.backend not in BACKENDS:
        raise ConfigError(f"--backend {args.backend!r} unknown; use one of {', '.join(BACKENDS)}")
    return ParallelConfig(workers=args.workers, backend=backend, ray_address=args.ray_address)
