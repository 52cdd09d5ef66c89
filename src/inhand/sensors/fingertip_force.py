"""A three-axis fingertip force sensor, like the OptoForce OMD-20 domes of s1 (Sec. III).

Pipeline: ideal contact force on the sensor geom, in the site frame S -> :class:`GaussianNoise`
-> :class:`Quantize` -> :class:`Saturate` -> :class:`SampleAndDelay`.

Sign convention (verified in tests/sensors/test_fingertip_force.py): MuJoCo's contact frame has
its x axis (``frame[0:3]``) along the normal, pointing from ``geom1`` to ``geom2``, and the force
``mj_contactForce`` returns in that frame is the force ``geom1`` exerts on ``geom2``. So a
contact adds ``+R_C f_C`` to the force on the sensor geom when the sensor is ``geom2`` and
``-R_C f_C`` when it is ``geom1`` (R_C = ``frame.reshape(3, 3).T``, rows are the axes).
``mj_contactForce`` resolves pyramidal and elliptic cones alike.

The reading uses ``data`` as the physics step leaves it: contacts, their forces and the site pose
are those of the step's start (consistent with each other, one step behind ``data.time``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from inhand.checks import check_fields
from inhand.errors import ConfigError
from inhand.sensors.readings import Force3
from inhand.sensors.sampled import SampledSensor, element_id
from inhand.sensors.stages import GaussianNoise, Quantize, Sample, Saturate, read_only

__all__ = ["FingertipForceConfig", "FingertipForceSensor", "contact_force_on_geom_W"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class FingertipForceConfig:
    """One fingertip force sensor.

    Defaults follow the OptoForce OMD-20-SE-40N (approximate datasheet numbers, from memory of
    the vendor sheet; s1 names the sensor but no model or figures): 40 N compression along the
    dome axis, +-10 N shear, 2.5 mN resolution, up to 1 kHz output.

    Attributes:
        name: sensor name, the key of its reading in an Observation (e.g. ``"index_force"``).
        geom: name of the colliding geom whose contacts are sensed (e.g. ``"index_tip"``).
        site: name of the site that is the sensor frame S (z along the dome axis, outward).
        noise_std_n: per-axis white-noise std, N. Default 0.02 N: our choice, a few times the
            datasheet resolution, for the mounting, temperature drift and the dome's
            hysteresis that a real fingertip shows under load.
        resolution_n: quantisation step, N (datasheet ~2.5 mN).
        range_n: measuring range per axis of S, |f_x|, |f_y|, |f_z| <= range_n, N
            (datasheet ~ (10, 10, 40)); beyond it the reading clips and is flagged saturated.
        rate_hz: output rate, Hz (datasheet up to 1000); must not exceed the physics rate.
        delay_s: latency from sampling to delivery, s. Default 1 ms: our estimate of the USB
            DAQ transport.
    """

    name: str
    geom: str
    site: str
    noise_std_n: float = 0.02
    resolution_n: float = 0.0025
    range_n: tuple[float, float, float] = (10.0, 10.0, 40.0)
    rate_hz: float = 1000.0
    delay_s: float = 0.001

    def __post_init__(self) -> None:
        for field_name in ("name", "geom", "site"):
            if not getattr(self, field_name):
                raise ConfigError(f"FingertipForceConfig.{field_name} must be a non-empty name")
        check_fields(
            self, positive=("resolution_n", "rate_hz"), non_negative=("noise_std_n", "delay_s")
        )
        rng_n = tuple(float(r) for r in self.range_n)
        if len(rng_n) != 3 or not all(math.isfinite(r) and r > 0.0 for r in rng_n):
            raise ConfigError(f"range_n must be three finite values > 0 N, got {self.range_n!r}")
        object.__setattr__(self, "range_n", rng_n)


def contact_force_on_geom_W(model: mujoco.MjModel, data: mujoco.MjData, geom_id: int) -> FloatArray:
    """Total force the environment exerts on geom ``geom_id``, N, in the world frame.

    Sums every active contact (``efc_address >= 0``) that involves the geom; see the module
    docstring for the sign.
    """
    return np.array(_force_on_geom_W(model, data, geom_id))


def _force_on_geom_W(
    model: mujoco.MjModel, data: mujoco.MjData, geom_id: int
) -> tuple[float, float, float]:
    """:func:`contact_force_on_geom_W` in plain floats (the per-sample path)."""
    return _forces_by_geom(model, data).get(geom_id, (0.0, 0.0, 0.0))


def _forces_by_geom(model: mujoco.MjModel, data: mujoco.MjData) -> dict[int, Vec]:
    """The total contact force on every geom in an active contact, N, in W (summed in
    contact order, as :func:`contact_force_on_geom_W` sums them), once per state."""
    forces = _active_contact_forces(model, data)  # the same tuple while the state is the same
    last = _last_sums[0]
    if last[0] is forces:
        return last[1]
    sums: dict[int, Vec] = {}
    for g1, g2, (x, y, z) in forces:
        a = sums.get(g2, (0.0, 0.0, 0.0))
        sums[g2] = (a[0] + x, a[1] + y, a[2] + z)
        b = sums.get(g1, (0.0, 0.0, 0.0))
        sums[g1] = (b[0] - x, b[1] - y, b[2] - z)
    _last_sums[0] = (forces, sums)
    return sums


Vec = tuple[float, float, float]
_ZERO: Vec = (0.0, 0.0, 0.0)
_FLOAT_PATH_LIMIT_N = 1e290
"""Above this (or NaN) a force goes through the numpy stages, whose rounding of inf and NaN
the float path (Python's ``round``) cannot do."""
_last_forces: list[tuple[Any, tuple[tuple[int, int, Vec], ...]]] = [(None, ())]
"""The last state's active contact forces, (its key, the forces), swapped whole: every
fingertip sensor sampling the same state shares one pass over the contacts."""
_last_sums: list[tuple[Any, dict[int, Vec]]] = [(None, {})]
"""The per-geom sums of the last forces, keyed by that very tuple of forces."""


def _active_contact_forces(
    model: mujoco.MjModel, data: mujoco.MjData
) -> tuple[tuple[int, int, Vec], ...]:
    """(geom1, geom2, force on geom2 in the world frame, N) of every active contact, in
    contact order; computed once per state (keyed by the data, its time and its constraint
    forces, which change with every step or forward pass).

    Each contact's force in its frame is what ``mj_contactForce`` returns: with elliptic
    cones (and for a frictionless contact) it copies the constraint forces, so they are read
    straight from ``efc_force``; pyramidal cones are decoded by ``mj_contactForce``.
    """
    ncon, nefc = data.ncon, data.nefc
    efc_force = data.efc_force[:nefc].tolist()
    key = (id(data), data.time, ncon, efc_force)
    last = _last_forces[0]  # one read: another thread may swap it meanwhile
    if last[0] == key:
        return last[1]
    out = []
    if ncon:
        contacts = data.contact
        g1 = contacts.geom1[:ncon].tolist()
        g2 = contacts.geom2[:ncon].tolist()
        efc = contacts.efc_address[:ncon].tolist()
        dim = contacts.dim[:ncon].tolist()
        frames = contacts.frame[:ncon].tolist()  # per contact its rows: normal, tangents
        elliptic = model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
        buf = np.zeros(6)
        for i in range(ncon):
            adr = efc[i]
            if adr < 0:
                continue
            if dim[i] == 1:
                a, b, c = efc_force[adr], 0.0, 0.0
            elif elliptic:
                a, b, c = efc_force[adr], efc_force[adr + 1], efc_force[adr + 2]
            else:
                mujoco.mj_contactForce(model, data, i, buf)
                a, b, c = buf[:3].tolist()
            F = frames[i]  # the force in W is frame^T f: a normal + b t1 + c t2
            f_W = (
                a * F[0] + b * F[3] + c * F[6],
                a * F[1] + b * F[4] + c * F[7],
                a * F[2] + b * F[5] + c * F[8],
            )
            out.append((g1[i], g2[i], f_W))
    forces = tuple(out)
    _last_forces[0] = (key, forces)
    return forces


_Taken = tuple[FloatArray | list[float], bool]
"""A sample: the force in S (a list on the float path) and whether it saturated."""


class FingertipForceSensor(SampledSensor[FingertipForceConfig, _Taken, Force3]):
    """A fingertip force sensor on a compiled model; stateful only through its sample queue.

    Args:
        config: the sensor's configuration.
        model: the compiled model; geom and site names are resolved here.

    Raises:
        SensorError: unknown geom or site (the message lists similar names), or a rate above
            the physics rate.
    """

    def __init__(self, config: FingertipForceConfig, model: mujoco.MjModel) -> None:
        self._model = model
        self.geom_id = element_id(model, "geom", config.geom)
        self.site_id = element_id(model, "site", config.site)
        super().__init__(config, model, rate_hz=config.rate_hz, delay_s=config.delay_s)
        r = np.asarray(config.range_n)
        self._noise = GaussianNoise(config.noise_std_n)
        self._quantize = Quantize(config.resolution_n)
        self._saturate = Saturate(-r, r)
        std = np.broadcast_to(np.asarray(self._noise.std, dtype=float), (3,)).tolist()
        self._std = None if not any(std) else std  # per axis, N; None: no draw
        self._range = ((-r).tolist(), r.tolist())

    def ideal_force_W(self, data: mujoco.MjData) -> FloatArray:
        """Ground truth: the force on the sensor geom, N, in the world frame (for Truth)."""
        return contact_force_on_geom_W(self._model, data, self.geom_id)

    def ideal_force_S(self, data: mujoco.MjData) -> FloatArray:
        """The noiseless force on the sensor geom, N, in the sensor frame S: R_WS^T f_W."""
        R_WS = np.asarray(data.site_xmat[self.site_id]).reshape(3, 3)
        return np.asarray(R_WS.T @ self.ideal_force_W(data), dtype=float)

    def _take(self, data: mujoco.MjData, rng: np.random.Generator) -> _Taken:
        """One sample: the ideal force, noise, quantisation, saturation (in plain floats,
        equal to the stages' arithmetic; a test holds them equal)."""
        fx, fy, fz = _forces_by_geom(self._model, data).get(self.geom_id, _ZERO)
        r = data.site_xmat[self.site_id].tolist()  # R_WS row-major; f_S = R_WS^T f_W
        x = r[0] * fx + r[3] * fy + r[6] * fz
        y = r[1] * fx + r[4] * fy + r[7] * fz
        z = r[2] * fx + r[5] * fy + r[8] * fz
        limit = _FLOAT_PATH_LIMIT_N
        if not (abs(x) < limit and abs(y) < limit and abs(z) < limit):  # NaN fails too
            f_S, saturated = self._saturate(self._quantize(self._noise(np.array([x, y, z]), rng)))
            return read_only(f_S), saturated
        std = self._std
        if std is not None:
            n = rng.standard_normal(3).tolist()
            x, y, z = x + std[0] * n[0], y + std[1] * n[1], z + std[2] * n[2]
        res = self.config.resolution_n
        x, y, z = res * round(x / res), res * round(y / res), res * round(z / res)
        (lx, ly, lz), (hx, hy, hz) = self._range
        saturated = x < lx or x > hx or y < ly or y > hy or z < lz or z > hz
        # the array is made when the sample is delivered
        return [min(max(x, lx), hx), min(max(y, ly), hy), min(max(z, lz), hz)], saturated

    skippable = True  # three normals per sample (or none), whatever the state

    def _skip_draws(self, rng: np.random.Generator) -> None:
        if self._std is not None:  # the float path's draw; the stages' draws the same three
            rng.standard_normal(3)

    def _make(self, sample: Sample[_Taken]) -> Force3:
        f_S, saturated = sample.value
        return Force3(
            t=sample.t, force_S=read_only(f_S), frame=self.config.site, saturated=saturated
        )

    def _invalid(self, t: float) -> Force3:
        return Force3(t=t, valid=False, force_S=np.zeros(3), frame=self.config.site)
