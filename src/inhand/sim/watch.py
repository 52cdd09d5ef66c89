"""Who watches the simulated world: a run-scoped hook told of each MuJoCo world a run builds and
of its steps (the interactive viewer of ``inhand run NAME --viewer``).

The skeleton sets a :class:`WorldWatcher` for a run's duration (:func:`watching`); a plant tells
it of its world when built (:func:`world_built`) and calls the callable it returns after each of
its steps. With no watcher set (the default) nothing happens and nothing is called. A watcher
sees the simulator: it is for a person looking at a run, never for a controller or estimator.
The watcher is one per process (not per thread), so a plant stepped in a worker thread of the
run is watched too; a plant in another process (a zenoh plant, a process pool) is not.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Protocol

import mujoco

__all__ = ["StepHook", "WorldWatcher", "watching", "world_built"]

StepHook = Callable[[], None]
"""Called by a plant after it stepped its world (the world's MjData holds the new state)."""


class WorldWatcher(Protocol):
    """Told of every world a run builds."""

    def world_built(self, model: mujoco.MjModel, data: mujoco.MjData) -> StepHook | None:
        """A world was built: its model and data (live: the plant steps this data). Returns the
        hook to call after each step, or None when the watcher does not follow this world."""
        ...


_lock = threading.Lock()
_current: WorldWatcher | None = None


@contextmanager
def watching(watcher: WorldWatcher | None) -> Iterator[None]:
    """Set ``watcher`` for the block (None: nobody watches); the previous one is restored."""
    global _current
    with _lock:
        before, _current = _current, watcher
    try:
        yield
    finally:
        with _lock:
            _current = before


def world_built(model: mujoco.MjModel, data: mujoco.MjData) -> StepHook | None:
    """Tell the watcher, if one is set, that ``model`` / ``data`` were built; the hook to call
    after each step (None when nobody watches)."""
    with _lock:
        watcher = _current
    return None if watcher is None else watcher.world_built(model, data)
