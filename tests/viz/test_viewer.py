"""The interactive viewer with a fake window: it opens on each world built, syncs after steps,
throttles the run to real time, and says in one line (never raises) when it cannot show."""

from __future__ import annotations

import mujoco
import pytest

from inhand.sim.watch import watching, world_built
from inhand.viz.viewer import LiveViewer, _glfw_words, no_display_reason

DISPLAY = {"DISPLAY": ":0"}


class FakeHandle:
    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.model, self.data = model, data
        self.synced_at: list[float] = []  # sim time of each sync
        self.running = True
        self.closed = False

    def sync(self) -> None:
        self.synced_at.append(float(self.data.time))

    def is_running(self) -> bool:
        return self.running

    def close(self) -> None:
        self.closed = True


class Clock:
    """A wall clock that only moves when slept on (or advanced by hand)."""

    def __init__(self) -> None:
        self.now = 100.0
        self.slept: list[float] = []

    def __call__(self) -> float:
        return self.now

    def sleep(self, s: float) -> None:
        self.slept.append(s)
        self.now += s


def _world() -> tuple[mujoco.MjModel, mujoco.MjData]:
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body(name="ball", pos=[0, 0, 1])
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.05, 0, 0])
    model = spec.compile()
    return model, mujoco.MjData(model)


def _viewer(handles: list[FakeHandle], lines: list[str], clock: Clock, **kw: object) -> LiveViewer:
    def launch(model: mujoco.MjModel, data: mujoco.MjData) -> FakeHandle:
        handles.append(FakeHandle(model, data))
        return handles[-1]

    return LiveViewer(
        launch=launch, environ=DISPLAY, say=lines.append, clock=clock, sleep=clock.sleep, **kw
    )


def test_no_display_is_named_and_a_display_of_either_kind_is_accepted() -> None:
    assert "no display" in no_display_reason({})
    assert "no display" in no_display_reason({"DISPLAY": ""})
    assert no_display_reason({"DISPLAY": ":1"}) == ""
    assert no_display_reason({"WAYLAND_DISPLAY": "wayland-0"}) == ""
    assert LiveViewer(environ={}).unavailable().startswith("no display")


def test_the_window_shows_the_world_built_and_is_synced_throttled_to_real_time() -> None:
    handles: list[FakeHandle] = []
    lines: list[str] = []
    clock = Clock()
    viewer = _viewer(handles, lines, clock, sync_hz=50.0)
    model, data = _world()
    with watching(viewer):
        hook = world_built(model, data)
    assert hook is not None and len(handles) == 1
    assert handles[0].model is model and handles[0].data is data
    assert handles[0].synced_at == [0.0]  # shown at once
    for _ in range(100):  # 100 control ticks of 10 physics steps: 2 sim s
        for _ in range(10):
            mujoco.mj_step(model, data)
        hook()
    # the simulated clock never ran ahead of the wall clock: the run was slept to real time
    assert sum(clock.slept) == pytest.approx(data.time, abs=1e-9)
    # 50 syncs per wall second (plus the first), no more
    assert 2 * 50 - 1 <= len(handles[0].synced_at) <= 2 * 50 + 1
    assert lines == []


def test_a_run_slower_than_real_time_is_not_slowed_and_realtime_off_never_sleeps() -> None:
    handles: list[FakeHandle] = []
    clock = Clock()
    viewer = _viewer(handles, [], clock)
    model, data = _world()
    hook = viewer.world_built(model, data)
    assert hook is not None
    for _ in range(20):
        clock.now += 0.1  # each tick takes 0.1 wall s for 0.02 sim s
        for _ in range(10):
            mujoco.mj_step(model, data)
        hook()
    assert clock.slept == []
    fast = _viewer([], [], clock2 := Clock(), realtime=False)
    hook = fast.world_built(model, data)
    assert hook is not None
    for _ in range(10):
        mujoco.mj_step(model, data)
        hook()
    assert clock2.slept == []


def test_closing_the_window_lets_the_run_go_on_and_says_so_once() -> None:
    handles: list[FakeHandle] = []
    lines: list[str] = []
    clock = Clock()
    viewer = _viewer(handles, lines, clock)
    model, data = _world()
    hook = viewer.world_built(model, data)
    assert hook is not None
    handles[0].running = False
    n = len(handles[0].synced_at)
    for _ in range(5):
        mujoco.mj_step(model, data)
        hook()
    assert lines == ["viewer: window closed; the run goes on"]
    assert len(handles[0].synced_at) == n


def test_a_later_world_replaces_the_window_of_the_earlier_one() -> None:
    handles: list[FakeHandle] = []
    viewer = _viewer(handles, [], Clock())
    first = viewer.world_built(*_world())
    second = viewer.world_built(*_world())
    assert first is not None and second is not None
    assert [h.closed for h in handles] == [True, False]
    n = len(handles[0].synced_at)
    first()  # the old world's hook no longer syncs anything
    assert len(handles[0].synced_at) == n
    assert viewer.worlds_shown == 2
    viewer.close()
    assert handles[1].closed


def test_a_viewer_that_cannot_start_says_it_in_one_line_and_is_not_retried() -> None:
    lines: list[str] = []
    calls: list[int] = []

    def launch(model: mujoco.MjModel, data: mujoco.MjData) -> FakeHandle:
        calls.append(1)
        raise RuntimeError("GLX: no visual\nsecond line of detail")

    viewer = LiveViewer(launch=launch, environ=DISPLAY, say=lines.append)
    assert viewer.world_built(*_world()) is None
    assert viewer.world_built(*_world()) is None
    assert calls == [1]
    assert lines == [
        "viewer: could not start (RuntimeError: GLX: no visual); the run goes on without it"
    ]
    assert viewer.failed and viewer.worlds_shown == 0


def test_a_sync_that_fails_stops_the_viewer_not_the_run() -> None:
    lines: list[str] = []
    handles: list[FakeHandle] = []
    clock = Clock()
    viewer = _viewer(handles, lines, clock)
    model, data = _world()
    hook = viewer.world_built(model, data)
    assert hook is not None

    def broken() -> None:
        raise OSError("lost the X server")

    handles[0].sync = broken  # type: ignore[method-assign]
    clock.now += 1.0
    hook()
    hook()
    assert lines == ["viewer: stopped (OSError: lost the X server); the run goes on without it"]
    assert handles[0].closed


def test_glfw_warnings_read_as_their_description() -> None:
    assert _glfw_words("(65550) b'X11: Failed to open display :99'") == (
        "X11: Failed to open display :99"
    )
    assert _glfw_words("something else") == "something else"
