"""MuJoCo's interactive viewer on a run's simulated world (``inhand run NAME --viewer``).

:class:`LiveViewer` is a :class:`~inhand.sim.watch.WorldWatcher`: the skeleton sets it for the
run, and every world the run builds in this process (a plant, a probe rig) is shown in
``mujoco.viewer.launch_passive``'s window as it is built; a later world replaces the earlier one
in a new window. The window is synced after the plant's steps, at most ``sync_hz`` times per
wall second, and the run is throttled to real time (the simulated clock never runs ahead of the
wall clock; a run slower than real time is not slowed further). Closing the window lets the run
go on at full speed. The viewer only looks: the run's metrics are those of a run without it
(unless the user drags the object with the mouse, which MuJoCo's viewer allows).

Nothing here raises into the run: no display, a viewer that fails to start or to sync, each is
said in one line (through ``say``) and the run goes on without it.
"""

from __future__ import annotations

import contextlib
import os
import queue
import re
import threading
import time
import warnings
from collections.abc import Callable, Mapping
from typing import Any

import mujoco

from inhand.sim.watch import StepHook

__all__ = ["LiveViewer", "no_display_reason"]

Launch = Callable[[mujoco.MjModel, mujoco.MjData], Any]
"""Opens a passive viewer on (model, data) and returns its handle (``sync()``, ``is_running()``,
``close()``): ``mujoco.viewer.launch_passive`` by default; tests pass a fake."""


def no_display_reason(environ: Mapping[str, str]) -> str:
    """Why no window can open ("" when a display is named in ``environ``)."""
    if environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY"):
        return ""
    return "no display (neither DISPLAY nor WAYLAND_DISPLAY is set)"


_START_TIMEOUT_S = 30.0


def _check_glfw() -> None:
    """Raise RuntimeError unless GLFW can start and open a (hidden) OpenGL window here.

    MuJoCo's viewer starts GLFW in its own thread, where a failure ends the process
    ("ERROR: could not initialize GLFW") or leaves ``launch_passive`` waiting for ever; this
    check fails first, in the caller's thread, with GLFW's own words.
    """
    import glfw

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ok = bool(glfw.init())
        window = None
        if ok:
            glfw.window_hint(glfw.VISIBLE, glfw.FALSE)
            window = glfw.create_window(64, 64, "inhand", None, None)
            glfw.default_window_hints()
    if window:
        glfw.destroy_window(window)
        return
    said = [_glfw_words(str(w.message)) for w in caught]
    what = "start" if not ok else "open an OpenGL window"
    raise _StartError(f"GLFW could not {what}" + (f": {said[-1]}" if said else ""))


def _launch_passive(model: mujoco.MjModel, data: mujoco.MjData) -> Any:
    """``mujoco.viewer.launch_passive`` after :func:`_check_glfw`, given at most
    ``_START_TIMEOUT_S`` to open."""
    _check_glfw()
    import mujoco.viewer  # GLFW: imported only when a window is asked for

    box: queue.Queue[tuple[Any, BaseException | None]] = queue.Queue(1)

    def launch() -> None:
        try:
            box.put((mujoco.viewer.launch_passive(model, data), None))
        except BaseException as exc:
            box.put((None, exc))

    threading.Thread(target=launch, daemon=True, name="inhand-viewer-start").start()
    try:
        handle, exc = box.get(timeout=_START_TIMEOUT_S)
    except queue.Empty:
        raise _StartError(f"the window did not open within {_START_TIMEOUT_S:g} s") from None
    if exc is not None:
        raise exc
    return handle


class _StartError(RuntimeError):
    """The window cannot open; the message says why in GLFW's words."""


def _error(exc: BaseException) -> str:
    """One line for an exception: its first line, with its type unless it is ours."""
    lines = str(exc).strip().splitlines()
    text = lines[0] if lines else ""
    if isinstance(exc, _StartError):
        return text
    return type(exc).__name__ + (f": {text}" if text else "")


def _glfw_words(message: str) -> str:
    """GLFW's description from its warning ``(65550) b'X11: Failed to open display :99'``."""
    found = re.fullmatch(r"\(\d+\) b(['\"])(.*)\1", message.strip())
    return found.group(2) if found else message.strip()


class LiveViewer:
    """The interactive viewer of one run (module docstring).

    Args:
        launch: opens the window (default ``mujoco.viewer.launch_passive``).
        environ: where the display is looked up (default ``os.environ``).
        realtime: throttle the run to real time while the window is open.
        sync_hz: most window updates per wall second, Hz.
        say: prints one line for the user.
        clock: wall clock, s (monotonic).
        sleep: waits, s.
    """

    def __init__(
        self,
        *,
        launch: Launch | None = None,
        environ: Mapping[str, str] | None = None,
        realtime: bool = True,
        sync_hz: float = 60.0,
        say: Callable[[str], None] = print,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self._launch = launch or _launch_passive
        self._environ = os.environ if environ is None else environ
        self.realtime = realtime
        self._period = 1.0 / sync_hz
        self._say = say
        self._clock = clock
        self._sleep = sleep
        self._handle: Any = None
        self._broken = False
        self.worlds_shown = 0
        """How many worlds were opened in a window so far."""

    @property
    def failed(self) -> bool:
        """Whether the viewer failed to start or to sync (and said so)."""
        return self._broken

    def unavailable(self) -> str:
        """Why the viewer cannot open ("" when a display is present)."""
        return no_display_reason(self._environ)

    def world_built(self, model: mujoco.MjModel, data: mujoco.MjData) -> StepHook | None:
        """Open the window on this world (closing the previous one); its step hook."""
        if self._broken or self.unavailable():
            return None
        self.close()
        try:
            handle = self._launch(model, data)
            handle.sync()
        except Exception as exc:  # no GL, no GLFW, a display that refuses: say it, go on
            self._give_up(f"could not start ({_error(exc)})")
            return None
        self._handle = handle
        self.worlds_shown += 1
        return self._step_hook(handle, data)

    def close(self) -> None:
        """Close the window, if one is open."""
        handle, self._handle = self._handle, None
        if handle is not None:
            with contextlib.suppress(Exception):  # a window that already went: nothing to tell
                handle.close()

    def _give_up(self, why: str) -> None:
        self._broken = True
        self._say(f"viewer: {why}; the run goes on without it")

    def _step_hook(self, handle: Any, data: mujoco.MjData) -> StepHook:
        """Sync ``handle`` after steps, throttled to real time (module docstring)."""
        anchor = [float(data.time), self._clock()]  # sim and wall time the throttle counts from
        last_sync = [-float("inf")]

        def hook() -> None:
            if handle is not self._handle:  # closed, or replaced by a later world
                return
            if not handle.is_running():  # the user closed the window: full speed from now
                self._handle = None
                self._say("viewer: window closed; the run goes on")
                return
            now = self._clock()
            sim = float(data.time)
            if sim < anchor[0]:  # the world was reset (a rig starting its next press)
                anchor[0], anchor[1] = sim, now
            ahead = (sim - anchor[0]) - (now - anchor[1])
            if self.realtime and ahead > 0:
                self._sleep(ahead)
                now = self._clock()
            if now - last_sync[0] >= self._period - 1e-6:  # (a clock's rounding)
                try:
                    handle.sync()
                except Exception as exc:
                    self.close()
                    self._give_up(f"stopped ({_error(exc)})")
                    return
                last_sync[0] = now

        return hook
