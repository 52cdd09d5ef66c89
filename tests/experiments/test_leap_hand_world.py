"""The LEAP-like hand in a hand world: it builds from its description alone, opens around the
grasp centre in every mount, and four fingertips closed 4 mm into the s3 egg hold it after the
hand-over weld lets go."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inhand.control.interface import Command
from inhand.experiments.hand_world import HandWorld, HandWorldConfig, build_hand_world
from inhand.models.hands import leap
from inhand.models.hands.mount import HandMount
from inhand.models.objects import get_object
from inhand.models.registry import get_hand

ROBOT = get_hand("leap")


def _world(obj: str = "egg", mount: HandMount | None = None) -> HandWorld:
    spec = None if mount is None else leap.build_leap_hand(mount)
    return build_hand_world(
        ROBOT, get_object(obj), HandWorldConfig(), np.random.default_rng(0), spec=spec
    )


@pytest.mark.parametrize("obj", ["egg", "cup_empty", "cup_water"])
def test_the_world_opens_each_fingertip_where_the_layout_says(obj: str) -> None:
    world = _world(obj)
    layout, data = ROBOT.grasp, world.plant.data
    assert layout is not None
    np.testing.assert_array_equal(world.center_B, layout.center_B)
    assert world.opening_m == layout.opening_m
    q = world.plant.read().q_command
    assert np.all(np.array(ROBOT.lower) <= q) and np.all(q <= np.array(ROBOT.upper))
    X_bw = np.linalg.inv(world.X_world_base)
    for f in world.hand.fingers:
        target = layout.tip_target(f.name, world.center_B, world.opening_m)
        p_site = X_bw[:3, :3] @ data.site(f.tip_site).xpos + X_bw[:3, 3]
        assert np.linalg.norm(p_site - target) < 1e-6, (f.name, p_site, target)
    assert not any(world.plant.truth().finger_in_contact.values())  # open: nothing touches


@pytest.mark.parametrize("mount", [HandMount.PALM_UP, HandMount.SIDEWAYS, HandMount.PALM_DOWN])
def test_every_mount_builds_and_opens(mount: HandMount) -> None:
    world = _world("egg", mount)
    np.testing.assert_allclose(world.X_world_base[:3, 3], mount.pos_W, atol=1e-12)
    world.plant.step(50)  # the open hand rests without touching the held-out egg
    truth = world.plant.truth()
    assert not any(truth.finger_in_contact.values()) and truth.hand_object_normal_force == 0.0


def _grip_posture(world: HandWorld, depth_m: float) -> np.ndarray:
    """Each tip centre depth_m inside the egg's equator (test-side knowledge of the egg), on the
    ray through its layout offset; solved by the finger's own IK from the open posture."""
    layout = ROBOT.grasp
    assert layout is not None
    s = world.obj.size[0] + world.hand.fingers[0].tip_radius
    q = world.plant.read().q_command.copy()
    for f in world.hand.fingers:
        o = layout.fingers[f.name]
        y = o.lateral_offset_m
        n = np.array([0.0, y, o.approach_side * math.sqrt(s**2 - y**2)]) / s
        ik = f.ik(world.center_B + (s - depth_m) * n, q[list(f.joint_indices)])
        assert ik.reachable, f.name
        q[list(f.joint_indices)] = ik.q
    return q


def test_four_fingertips_hold_the_egg_after_the_hand_over() -> None:
    """Close 4 mm into the egg (0.0525 kg, mu 0.6) in 0.8 s, release the weld, hold 2 s with
    the commands fixed. Measured: the egg settles 3.2 mm towards the thumb within 0.05 s
    (index and ring press on its sides 57 deg from the squeeze axis, so three fingers push it
    against one; the middle finger then carries 0.05 N), then stays (3 um from 0.5 to 2 s);
    2.3 N total normal force, under the 25 N crush force."""
    world = _world("egg")
    plant = world.plant
    q_open, q_grip = plant.read().q_command.copy(), _grip_posture(world, 0.004)
    n_close = round(0.8 / plant.dt)
    for k in range(n_close + round(0.2 / plant.dt)):
        a = min(1.0, (k + 1) / n_close)
        plant.write(Command(q_target=(1.0 - a) * q_open + a * q_grip))
        plant.step()
    before = plant.truth()
    assert all(before.finger_in_contact.values())
    p0 = before.X_PO[:3, 3].copy()
    plant.release_object()
    positions = {}
    for k in range(round(2.0 / plant.dt)):
        plant.step()
        t = (k + 1) * plant.dt
        if math.isclose(t, 0.5) or math.isclose(t, 2.0):
            positions[round(t, 1)] = plant.truth().X_PO[:3, 3].copy()
    after = plant.truth()
    moved = float(np.linalg.norm(positions[2.0] - p0))
    creep = float(np.linalg.norm(positions[2.0] - positions[0.5]))
    assert moved < 0.005, moved  # within a few mm of where the hand-over left it
    assert creep < 1e-4, creep  # and still there: no slip, no creep
    assert not after.object_broken and sum(after.finger_in_contact.values()) >= 3
    weight_n = world.obj.mass * 9.81
    assert weight_n / world.obj.friction < after.hand_object_normal_force < 10.0
