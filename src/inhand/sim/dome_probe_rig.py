"""A calibration rig for the optical dome: a probe pressed on it with a known force.

The dome is fixed at the world origin with S = world (z up, the dome axis). A small spherical
probe rides on three slide joints (it translates but cannot roll) and is pushed by a known force
applied at its centre (``xfrc_applied``). With gravity off, once the probe has settled the
contact force on the dome equals the applied force: the known force vector of a press. This
package is the only one that steps MuJoCo, so the pressing and the sensor timing live here.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.checks import check_fields, check_int
from inhand.models.sensor_domes import DomeGeometry, add_optical_dome
from inhand.sensors.optical_dome import OpticalDomeSensor
from inhand.sensors.readings import OpticalDomeReading
from inhand.sim.watch import world_built

__all__ = [
    "DOME_PREFIX",
    "PROBE_BODY",
    "PressResult",
    "ProbeRig",
    "ProbeRigConfig",
    "build_probe_rig",
    "time_dome_sensor",
]

FloatArray = NDArray[np.float64]
DOME_PREFIX = "dome_"
PROBE_BODY = "probe"


@dataclass(frozen=True, kw_only=True)
class ProbeRigConfig:
    """The probe rig.

    Attributes:
        dome: the dome's geometry and contact.
        probe_radius_m: radius of the spherical probe tip, m (default 2 mm: smaller than the
            element spacing of ~3.5 mm on a 12 mm dome, like a calibration indenter).
        probe_mass_kg: probe mass, kg (MuJoCo's contact softness scales with it; 0.05 kg gives
            ~1 mm indentation at 1-2 N with the default dome contact).
        probe_damping: damping of each slide joint, N s/m (settles the probe).
        timestep: physics step, s.
        noslip_iterations: MuJoCo no-slip iterations (removes soft-friction creep under shear).
    """

    dome: DomeGeometry = field(default_factory=DomeGeometry)
    probe_radius_m: float = 0.002
    probe_mass_kg: float = 0.05
    probe_damping: float = 5.0
    timestep: float = 0.001
    noslip_iterations: int = 5

    def __post_init__(self) -> None:
        check_fields(
            self, positive=("probe_radius_m", "probe_mass_kg", "probe_damping", "timestep")
        )
        check_int(self, "noslip_iterations", minimum=0)


def build_probe_rig(config: ProbeRigConfig) -> mujoco.MjModel:
    """Compile the rig: the dome (prefix :data:`DOME_PREFIX`) and the probe body."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.option.timestep = config.timestep
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0
    spec.option.noslip_iterations = config.noslip_iterations
    base = spec.worldbody.add_body(name="dome_base")
    add_optical_dome(spec, base, prefix=DOME_PREFIX, geometry=config.dome)
    probe = spec.worldbody.add_body(name=PROBE_BODY)
    for axis, n in zip(np.eye(3), "xyz", strict=True):
        probe.add_joint(
            name=f"probe_{n}",
            type=mujoco.mjtJoint.mjJNT_SLIDE,
            axis=list(axis),
            damping=config.probe_damping,
        )
    probe.add_geom(
        name="probe_tip",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[config.probe_radius_m, 0.0, 0.0],
        mass=config.probe_mass_kg,
        rgba=[0.8, 0.3, 0.2, 1.0],
    )
    return spec.compile()


@dataclass(frozen=True)
class PressResult:
    """The end of one press.

    Attributes:
        reading: the dome's last delivered reading (taken after the force had settled).
        ideal_element_forces_S: (n, 3) simulated force on each element at that frame, N, in S.
        solver_force_S: total contact force on the pad at that frame, N, in S.
        applied_force_S: the known force pushed through the probe, N, in S.
        probe_p_S: probe centre at the end, m, in S.
    """

    reading: OpticalDomeReading
    ideal_element_forces_S: FloatArray
    solver_force_S: FloatArray
    applied_force_S: FloatArray
    probe_p_S: FloatArray


class ProbeRig:
    """The compiled rig with its data and the dome sensor.

    Args:
        model: from :func:`build_probe_rig`.
        sensor: the dome sensor on that model.
    """

    def __init__(self, model: mujoco.MjModel, sensor: OpticalDomeSensor) -> None:
        self.model = model
        self.sensor = sensor
        self.data = mujoco.MjData(model)
        self._probe = int(model.body(PROBE_BODY).id)
        self._r_probe = float(model.geom("probe_tip").size[0])
        self._r_dome = float(model.geom(f"{DOME_PREFIX}pad").size[0])
        self._watched = world_built(model, self.data)  # a viewer, when the run has one

    def press(
        self,
        direction_S: ArrayLike,
        force_S: ArrayLike,
        rng: np.random.Generator,
        *,
        ramp_s: float = 0.05,
        hold_s: float = 0.2,
    ) -> PressResult:
        """Put the probe on the dome along ``direction_S``, ramp the force in, hold, read.

        The probe starts at rest just touching the dome; the applied force rises linearly over
        ``ramp_s`` and is held for ``hold_s`` (long enough for the probe to settle and for the
        sensor to deliver a frame taken after settling: hold_s > 1/rate + delay). The sensor's
        queue is reset first, so every press starts from a fresh frame grid.
        """
        n = np.asarray(direction_S, dtype=float)
        n = n / np.linalg.norm(n)
        F = np.asarray(force_S, dtype=float)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[:3] = (self._r_dome + self._r_probe) * n
        mujoco.mj_forward(m, d)
        self.sensor.reset()
        n_ramp = max(1, round(ramp_s / m.opt.timestep))
        n_total = n_ramp + max(1, round(hold_s / m.opt.timestep))
        reading = self.sensor.read(d, rng)
        ideal = {reading.t: np.zeros((self.sensor.layout.n_elements, 3))}
        solver = {reading.t: np.zeros(3)}
        for k in range(n_total):
            d.xfrc_applied[self._probe, :3] = F * min(1.0, (k + 1) / n_ramp)
            mujoco.mj_step(m, d)
            if self.sensor.frame_due(float(d.time)):
                ideal[float(d.time)] = self.sensor.ideal_element_forces_S(d)
                solver[float(d.time)] = self.sensor.ideal_force_S(d)
            reading = self.sensor.read(d, rng)
            if self._watched is not None:
                self._watched()
        return PressResult(
            reading=reading,
            ideal_element_forces_S=ideal.get(
                reading.t, np.zeros((self.sensor.layout.n_elements, 3))
            ),
            solver_force_S=solver.get(reading.t, np.zeros(3)),
            applied_force_S=F.copy(),
            probe_p_S=np.asarray(d.qpos[:3]).copy(),
        )


def _per_step_us(fn: Callable[[], object], n: int) -> float:
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n * 1e6


def time_dome_sensor(
    rig: ProbeRig, rng: np.random.Generator, *, n_steps: int = 3000, repeats: int = 3
) -> dict[str, float]:
    """Cost of the dome sensor beside the bare step of the same model, with the probe pressing.

    Presses the probe (1 N normal at the pole), then times, on copies of that state, best of
    ``repeats``: ``mj_step`` with MuJoCo's sensors disabled (bare), ``mj_step`` with the
    tactile sensor on, ``read`` per physics step (amortised over its 30 Hz frames), and one
    frame's processing (``sample``: contact forces, footprint, transduction).
    """
    rig.press([0.0, 0.0, 1.0], [0.0, 0.0, -1.0], rng, hold_s=0.1)
    m = rig.model
    d = mujoco.MjData(m)
    saved = m.opt.disableflags

    def best(fn: Callable[[], object], n: int) -> float:
        return min(_per_step_us(fn, n) for _ in range(repeats))

    try:
        mujoco.mj_copyData(d, m, rig.data)
        m.opt.disableflags = saved | int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
        bare = best(lambda: mujoco.mj_step(m, d), n_steps)
        m.opt.disableflags = saved
        mujoco.mj_copyData(d, m, rig.data)
        with_tactile = best(lambda: mujoco.mj_step(m, d), n_steps)
        sensor = rig.sensor
        mujoco.mj_copyData(d, m, rig.data)
        sensor.reset()

        def step_and_read() -> None:
            mujoco.mj_step(m, d)
            sensor.read(d, rng)

        stepped_read = best(step_and_read, n_steps)
        frame = best(lambda: sensor.sample(d, rng), max(50, n_steps // 20))
        ncon = int(d.ncon)
    finally:
        m.opt.disableflags = saved
    return {
        "bare_step_us": bare,
        "step_with_tactile_us": with_tactile,
        "tactile_per_step_us": with_tactile - bare,
        "read_per_step_us": stepped_read - with_tactile,
        "sensor_per_step_us": stepped_read - bare,
        "frame_processing_us": frame,
        "sensor_per_frame_us": frame
        + (with_tactile - bare) * (1.0 / sensor.config.rate_hz) / float(m.opt.timestep),
        "taxels": float(sensor.taxel_p_S.shape[0]),
        "contacts_on_pad": float(ncon),
        "physics_dt_s": float(m.opt.timestep),
    }
