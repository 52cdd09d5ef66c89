"""A probe rig for tactile arrays (s2 Fig. 3): a small spherical tip pressed onto a fixed pad.

World frame: z up; the pad's sensing face is the plane z = 0 with its frame P at the origin
(P = world, so Truth positions in P are world positions). The probe body slides on three
joints: x and y follow stiff position servos, z carries a force actuator that presses the tip
down with the commanded force. Gravity is off, so the force the tip exerts on the pad settles
at exactly the commanded force; the solver's value is reported beside it.

This module steps the physics (only ``inhand.sim`` does).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from inhand.checks import check_fields, check_int
from inhand.errors import ConfigError
from inhand.models.sensor_mounts import PAD_SOLIMP, PAD_SOLREF, add_tactile_pad
from inhand.sim.watch import world_built

__all__ = ["PAD_NAME", "ProbeRig", "ProbeRigConfig", "build_probe_rig"]

FloatArray = NDArray[np.float64]
PAD_NAME = "pad"
"""Mount name of the rig's pad."""


@dataclass(frozen=True, kw_only=True)
class ProbeRigConfig:
    """The probe rig.

    Attributes:
        rows, cols, pitch_m: the pad's taxel grid (s2: 16 x 16, 5 mm).
        oversample: skin vertices per taxel per axis (4: 1.25 mm depth samples, finer than
            the 2 mm probe's footprint, so a footprint always covers a vertex).
        probe_radius_m: tip radius, m (s2 Fig. 3: 2 mm diameter).
        probe_mass_kg: probe body mass, kg (it sets MuJoCo's contact softness with the pad).
        servo_kp: lateral position servo stiffness, N/m (2e3: 0.5 mm lag per N of friction;
            the truth is the solver's contact point, not the command).
        timestep: physics step, s.
        pad_solref, pad_solimp: the pad's contact parameters.
        friction: pad friction coefficient.
    """

    rows: int = 16
    cols: int = 16
    pitch_m: float = 0.005
    oversample: int = 4
    probe_radius_m: float = 0.001
    probe_mass_kg: float = 0.01
    servo_kp: float = 2.0e3
    timestep: float = 0.001
    pad_solref: tuple[float, float] = PAD_SOLREF
    pad_solimp: tuple[float, float, float] = PAD_SOLIMP
    friction: float = 0.5

    def __post_init__(self) -> None:
        check_fields(
            self, positive=("pitch_m", "probe_radius_m", "probe_mass_kg", "servo_kp", "timestep")
        )
        for name in ("rows", "cols", "oversample"):
            check_int(self, name, minimum=1)


def build_probe_rig(config: ProbeRigConfig) -> mujoco.MjModel:
    """The compiled rig: a fixed pad called :data:`PAD_NAME` and the sliding probe."""
    spec = mujoco.MjSpec()
    spec.modelname = "tactile_probe_rig"
    spec.compiler.degree = False
    spec.option.timestep = config.timestep
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    # implicit in the servo damping: the stiff 10 g probe servo is unstable with Euler at 1 ms
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    base = spec.worldbody.add_body(name="pad_base")
    add_tactile_pad(
        base,
        name=PAD_NAME,
        rows=config.rows,
        cols=config.cols,
        pitch_m=config.pitch_m,
        oversample=config.oversample,
        solref=config.pad_solref,
        solimp=config.pad_solimp,
        friction=config.friction,
    )
    r = config.probe_radius_m
    probe = spec.worldbody.add_body(name="probe", pos=[0.0, 0.0, 2 * r])
    for axis, joint in zip(np.eye(3), ("probe_x", "probe_y", "probe_z"), strict=True):
        probe.add_joint(name=joint, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis.tolist())
    probe.add_geom(
        name="probe_tip",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[r, 0.0, 0.0],
        mass=config.probe_mass_kg,
        rgba=[0.8, 0.8, 0.85, 1.0],
    )
    kv = 2.0 * math.sqrt(config.servo_kp * config.probe_mass_kg)  # critically damped
    for joint in ("probe_x", "probe_y"):
        act = spec.add_actuator(name=joint, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=config.servo_kp, kv=kv)
    spec.add_actuator(name="press", target="probe_z", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    z_damping = 2.0 * math.sqrt(1.0e3 * config.probe_mass_kg)  # settles the press in ~10 ms
    spec.joint("probe_z").damping = [z_damping, 0.0, 0.0]
    return spec.compile()


class ProbeRig:
    """Moves and presses the probe; the only place the rig steps MuJoCo.

    Args:
        model: a model from :func:`build_probe_rig`.
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
        self.data = mujoco.MjData(model)
        self._qx = int(model.jnt_qposadr[model.joint("probe_x").id])
        self._tip = int(model.geom("probe_tip").id)
        self.radius_m = float(model.geom_size[self._tip, 0])
        mujoco.mj_forward(model, self.data)
        self._watched = world_built(model, self.data)  # a viewer, when the run has one

    def place(self, x_m: float, y_m: float) -> None:
        """Put the probe tip touching the pad at (x, y) (m, in P), at rest, and hold it there."""
        d = self.data
        d.qpos[self._qx : self._qx + 3] = [x_m, y_m, -self.radius_m]
        d.qvel[:] = 0.0
        d.ctrl[:] = [x_m, y_m, 0.0]
        mujoco.mj_forward(self.model, d)

    def press(
        self,
        x_m: float,
        y_m: float,
        force_n: float,
        steps: int,
        on_step: Callable[[mujoco.MjData], None] | None = None,
    ) -> None:
        """Command the tip to (x, y) (m, in P) pressing with ``force_n`` (N) and step ``steps``.

        ``on_step(data)`` runs after every step (e.g. a sensor's ``read``).
        """
        if not (math.isfinite(force_n) and force_n >= 0):
            raise ConfigError(f"force_n must be finite and >= 0 N, got {force_n}")
        self.data.ctrl[:] = [x_m, y_m, -force_n]
        for _ in range(steps):
            mujoco.mj_step(self.model, self.data)
            if on_step is not None:
                on_step(self.data)
            if self._watched is not None:
                self._watched()

    def contact_point_P(self) -> FloatArray | None:
        """Truth: the normal-force-weighted mean of the tip's contact points in P, m (None if
        the tip touches nothing)."""
        d = self.data
        ncon = d.ncon
        if ncon == 0:
            return None
        c = d.contact
        idx = np.flatnonzero(
            ((np.asarray(c.geom1[:ncon]) == self._tip) | (np.asarray(c.geom2[:ncon]) == self._tip))
            & (np.asarray(c.efc_address[:ncon]) >= 0)
        )
        buf = np.zeros(6)
        f = np.zeros(len(idx))
        for n, i in enumerate(idx):
            mujoco.mj_contactForce(self.model, d, int(i), buf)
            f[n] = buf[0]
        if f.sum() <= 0:
            return None
        p = np.asarray(c.pos[:ncon])[idx]
        return np.asarray(f @ p / f.sum(), dtype=float)

    def step_bare(self, steps: int) -> None:
        """Step without any callback (for benchmarks)."""
        for _ in range(steps):
            mujoco.mj_step(self.model, self.data)
