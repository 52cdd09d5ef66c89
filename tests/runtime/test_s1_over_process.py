"""The s1 controllers (grasp acquisition, then circular reorientation), unchanged, drive a
SimPlant in a second process over zenoh and send the same commands as in one process."""

from __future__ import annotations

import multiprocessing as mp

import numpy as np
from runtime_worlds import drive_s1, reorient_plant, reorient_world

from inhand.runtime.plant_server import PlantServerConfig, serve_zenoh
from inhand.runtime.remote_plant import RemotePlant
from inhand.runtime.transport import ZenohClient, ZenohEndpoint, free_loopback_port


def test_s1_over_a_plant_process_sends_the_same_commands_as_in_one_process() -> None:
    world = reorient_world()
    local = drive_s1(world.plant, world.plant.release_object, world)
    truth = world.plant.truth()  # the test's own check that the run was a real grasp
    assert all(truth.finger_in_contact.values()) and not truth.object_broken

    ctx = mp.get_context("spawn")
    endpoint = ZenohEndpoint(port=free_loopback_port(), key="test/s1")
    stop, ready = ctx.Event(), ctx.Event()
    config = PlantServerConfig(watchdog_timeout_s=5.0)
    proc = ctx.Process(target=serve_zenoh, args=(reorient_plant, endpoint, config, stop, ready))
    proc.start()
    try:
        assert ready.wait(120.0), "the plant process did not come up"
        remote = RemotePlant(ZenohClient(endpoint), timeout_s=10.0)
        try:
            over_wire = drive_s1(remote, lambda: remote.action("release_object"), reorient_world())
            t_remote = remote.time
        finally:
            remote.close()
    finally:
        stop.set()
        proc.join(30.0)
    assert proc.exitcode == 0
    assert t_remote == world.plant.time
    # grasp + settle + 0.3 s of rotation, every tick's command bit-identical
    assert len(over_wire) == len(local) > 30
    for a, b in zip(local, over_wire, strict=True):
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes()
    # the rotation phase moved the fingers (the comparison covers a moving controller)
    assert float(np.max(np.abs(local[-1] - local[-30]))) > 1e-4
