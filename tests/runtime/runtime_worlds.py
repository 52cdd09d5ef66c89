"""Worlds and drivers shared by the runtime tests (importable by a spawned plant process)."""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from inhand.control.circular_reorientation import CircularReorientation
from inhand.control.grasp_acquisition import GraspAcquisition
from inhand.control.interface import Controller, Observation, Status, Task
from inhand.control.plant import Plant
from inhand.control.tasks import ReorientTask
from inhand.experiments.hand_world import HandWorld
from inhand.experiments.reorient.config import ReorientExperimentConfig
from inhand.experiments.reorient.world import build_world, choose_object
from inhand.loop.phase import TickRecord, run_phase
from inhand.loop.safety import SafetyConfig, SafetyFilter
from inhand.sensors.readings import Reading

CONFIG = ReorientExperimentConfig(angle_deg=5.0, rotation_time_limit_s=2.0)


def reorient_world(seed: int = 0) -> HandWorld:
    """The reorient trial's world for ``seed`` (as ``run_trial`` builds it)."""
    object_seq, sensor_seq = np.random.SeedSequence(seed).spawn(2)
    obj = choose_object(CONFIG.object_name, np.random.default_rng(object_seq))
    return build_world(CONFIG, obj, np.random.default_rng(sensor_seq))


def reorient_plant() -> tuple[Plant, Mapping[str, Callable[[], None]]]:
    """The world's SimPlant and its hand-over release, for a plant server."""
    plant = reorient_world().plant
    return plant, {"release_object": plant.release_object}


def drive_s1(
    plant: Plant, release: Callable[[], None], world: HandWorld, rotate_s: float = 0.3
) -> list[np.ndarray]:
    """Grasp (until HOLDING, within the trial's grasp time limit), release the hand-over,
    settle 0.2 s, then the s1 rotation for ``rotate_s``: every command sent, in order (robot
    knowledge only: the hand's kinematics and the grasp task)."""
    hand = world.hand
    safety = SafetyFilter(
        SafetyConfig(q_lower=hand.lower, q_upper=hand.upper, max_step_rad=0.05),
        plant.read().q_command,
    )
    commands: list[np.ndarray] = []

    def phase(ctrl: Controller, task: Task, duration: float, until: bool = False) -> Status:
        ctrl.reset(plant.read(), task)
        r = run_phase(
            plant,
            ctrl,
            safety,
            control_dt=CONFIG.control_dt,
            duration_s=duration,
            on_tick=lambda t: _keep(commands, t),
            until=(lambda s: s.code is Status.HOLDING) if until else None,
        )
        assert not r.failure, r.failure
        return r.status.code

    grasp = GraspAcquisition(CONFIG.grasp, hand)
    phase(grasp, world.grasp_task(), CONFIG.handover.grasp_time_limit_s, until=True)
    release()
    phase(grasp, world.grasp_task(), 0.2)
    task = ReorientTask(axis_W=np.asarray(CONFIG.axis_W), angle_rad=np.radians(5.0))
    phase(CircularReorientation(CONFIG.controller, hand), task, rotate_s)
    return commands


def _keep(commands: list[np.ndarray], tick: TickRecord) -> None:
    commands.append(np.array(tick.command.q_target, copy=True))


def assert_same_observation(a: Observation, b: Observation) -> None:
    """Bit-identical observations: every float, flag, name and array (dtype, shape, bits)."""
    assert a.t == b.t
    assert_same_reading(a.joints, b.joints)
    assert_same_array(a.q_command, b.q_command)
    assert a.readings.keys() == b.readings.keys()
    for key in a.readings:
        assert_same_reading(a.readings[key], b.readings[key])


def assert_same_reading(a: Reading, b: Reading) -> None:
    assert type(a) is type(b)
    for name, va in vars(a).items():
        vb = getattr(b, name)
        if isinstance(va, np.ndarray):
            assert_same_array(va, vb)
        else:
            assert va == vb or (va != va and vb != vb), (name, va, vb)


def assert_same_array(a: np.ndarray, b: np.ndarray) -> None:
    assert isinstance(b, np.ndarray)
    assert a.dtype == b.dtype and a.shape == b.shape
    assert a.tobytes() == b.tobytes()
