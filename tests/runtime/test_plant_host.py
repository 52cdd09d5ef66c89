"""open_plant_host: the same run over every transport, truth only for the driver, the link's
timing, and plant processes that never outlive their parent (clean stop, Ctrl-C, a dead
parent, a factory that fails)."""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest
from host_fakes import FakeConfig, FakeTruth, fake_plant, open_and_die

from inhand.control.interface import Command, Observation
from inhand.errors import ConfigError, TransportError
from inhand.runtime.hosted_plant import PlantHost
from inhand.runtime.plant_host import TRANSPORTS, check_transport, open_plant_host
from inhand.runtime.plant_process import ProcessHost
from inhand.runtime.remote_plant import RemotePlant

TICKS = 40


def _drive(host: PlantHost[FakeTruth]) -> tuple[list[Observation], list[FakeTruth]]:
    """A driver's loop: read, write, step(2), record truth; let go at tick 15."""
    plant = host.plant
    observations, truths = [], []
    for k in range(TICKS):
        obs = plant.read()
        plant.write(Command(q_target=np.array([0.5, -0.2]) + 0.01 * k))
        plant.step(2)
        if k == 15:
            host.action("release")
        observations.append(obs)
        truths.append(host.truth())
    return observations, truths


def _gone(pid: int) -> bool:
    """The process has exited (a zombie nobody reaps counts as exited)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return True
    return state in ("Z", "X")


def _wait_gone(pid: int, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if _gone(pid):
            return True
        time.sleep(0.05)
    return _gone(pid)


def test_every_transport_gives_the_same_observations_and_truth() -> None:
    runs = {}
    for transport in TRANSPORTS:
        with open_plant_host(check_transport(transport), fake_plant, FakeConfig(seed=7)) as host:
            runs[transport] = _drive(host)
            stats = host.link_stats()
        if transport == "local":
            assert stats is None
            continue
        # every request timed on both sides: connect info, then read/write/step per tick and
        # the one action
        assert stats is not None and stats.paired
        assert stats.round_trip_s.size == 1 + 3 * TICKS + 1
        assert np.all(stats.latency_s > 0) and np.all(stats.served_s > 0)
        m = stats.metrics()
        assert m["transport"] == transport and m["messages"] == 3 * TICKS + 2
        assert 0 < m["message_latency_p50_us"] <= m["message_latency_p99_us"]
        assert m["message_latency_p50_us"] < m["request_round_trip_p50_us"]
    obs_local, truth_local = runs["local"]
    assert truth_local[-1].released and not truth_local[15 - 1].released
    assert np.ptp([t.hidden[0] for t in truth_local]) > 0.1  # the hidden state moved
    for transport in ("inproc", "zenoh"):
        obs, truths = runs[transport]
        for a, b in zip(obs_local, obs, strict=True):
            assert a.t == b.t and a.joints.q.tobytes() == b.joints.q.tobytes()
            assert a.q_command.tobytes() == b.q_command.tobytes()
        for a, b in zip(truth_local, truths, strict=True):
            assert (a.t, a.released) == (b.t, b.released)
            assert a.hidden.tobytes() == b.hidden.tobytes()


@pytest.mark.parametrize("transport", ["inproc", "zenoh"])
def test_the_controllers_plant_offers_no_truth(transport: str) -> None:
    with open_plant_host(check_transport(transport), fake_plant, FakeConfig()) as host:
        plant = host.plant
        assert isinstance(plant, RemotePlant) and not hasattr(plant, "truth")
        with pytest.raises(TransportError, match="no action named 'truth'"):
            plant.action("truth")  # the server's only extras are the scenario's actions
        assert host.truth().t == 0.0


def test_a_closed_plant_process_has_exited_cleanly() -> None:
    host = open_plant_host("zenoh", fake_plant, FakeConfig())
    assert isinstance(host, ProcessHost) and host.pid is not None
    host.plant.step(3)
    host.close()
    host.close()  # idempotent
    assert host._process.exitcode == 0
    stats = host.link_stats()  # kept from the stop
    assert stats is not None and stats.paired and stats.round_trip_s.size == 2


def test_ctrl_c_reaching_the_plant_process_is_left_to_the_parent() -> None:
    with (
        pytest.raises(KeyboardInterrupt),
        open_plant_host("zenoh", fake_plant, FakeConfig()) as host,
    ):
        assert isinstance(host, ProcessHost) and host.pid is not None
        os.kill(host.pid, signal.SIGINT)  # as a terminal's Ctrl-C reaches the process group
        time.sleep(0.2)
        host.plant.step(1)  # the plant process still serves
        assert host.truth().t == pytest.approx(0.01)
        raise KeyboardInterrupt  # the parent's own Ctrl-C leaves the block
    assert host._process.exitcode == 0


def test_a_dead_parent_leaves_no_plant_process() -> None:
    ctx = mp.get_context("spawn")
    pids, theirs = ctx.Pipe(duplex=False)
    parent = ctx.Process(target=open_and_die, args=(theirs,))
    parent.start()
    theirs.close()
    assert pids.poll(120.0), "the parent never reported its plant process"
    pid = pids.recv()
    parent.join(30.0)
    assert parent.exitcode == 3 and isinstance(pid, int)
    assert _wait_gone(pid, 15.0), f"plant process {pid} outlived its parent"


def test_a_factory_that_fails_is_reported_and_its_process_ends() -> None:
    with pytest.raises(TransportError, match="seed 13 on purpose"):
        open_plant_host("zenoh", fake_plant, FakeConfig(fail=True))
    with pytest.raises(ConfigError, match="seed 13 on purpose"):
        open_plant_host("inproc", fake_plant, FakeConfig(fail=True))


def test_an_unknown_transport_is_refused_naming_the_choices() -> None:
    with pytest.raises(ConfigError, match="'carrier' unknown; use one of local, inproc, zenoh"):
        check_transport("carrier")
