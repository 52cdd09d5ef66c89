"""A piezoresistive tactile array (s2 Sec. II: 16 x 16 taxels, 5 mm pitch, up to 1.9 kHz).

Pipeline, one sample:

1. **footprint**: MuJoCo's built-in ``tactile`` depths on the skin vertices (a soft pad contact
   interpenetrates, so a contact lights every vertex inside the contacting body; a flat object
   on the flat pad lights its whole overlap although the solver reports one contact point per
   geom pair, MuJoCo issue 1922). Weights w_k = d_k A_k / sum(d A): pressure proportional to
   local indentation (a Winkler foundation) times the skin area A_k the vertex stands for
   (equal on the plate; a quarter of each adjacent grid cell on a dome, where the ``wedge``
   mesh's vertex areas differ about 10x at 9 x 9). If the solver reports force but no vertex
   is inside the other body (a footprint smaller than the vertex spacing, or a mesh without an
   SDF, which the sensor ignores), the footprint falls back to the solver's contact points
   weighted by their normal forces.
2. **physical normal force**: F = sum of the solver's normal forces (``mj_contactForce``, first
   component) over the pad geom's active contacts; the vertex forces F w_k sum to F.
3. **spreading** (:class:`FoamSpreading`): the conductive foam spreads each surface load onto the
   taxels below it. A taxel measures the foam at its electrode crossing under the layer, so
   taxel t receives F w_k K(p_k - c_t) / sum_t' K(p_k - c_t'): a kernel normalised per source,
   which conserves the total force exactly (also at the edges). The default kernel is the
   Boussinesq vertical stress at depth h under a point load on an elastic half-space,
   K(r) = (1 + r^2 / h^2)^(-5/2), with h the foam thickness: one physical parameter, not a
   fit. s2 gives no thickness; we assume h = 3 mm (:data:`FOAM_THICKNESS_M`, a few mm is
   typical of piezoresistive foam pads; chosen before any accuracy was measured), i.e. 0.6
   taxel at 5 mm pitch. A Gaussian kernel (width = sigma) is the alternative; a width of 0 bins
   each vertex into its nearest taxel (no spreading).
4. noise (Gaussian, per taxel) -> threshold (below ``threshold_n`` reads 0; the foam cannot
   report a negative force) -> saturate at ``range_n`` -> quantise -> sample at ``rate_hz`` and
   deliver ``delay_s`` later (:mod:`inhand.sensors.stages`).
5. **shear** (optional, ``TactileArrayConfig.shear``; :mod:`inhand.sensors.taxel_shear`): a
   three-axis skin also reports each taxel's tangential force, its share f_t / F of the pad
   contacts' friction T (the solver's tangential force, ``mj_contactForce`` components 2-3),
   as a 3-vector in P. The shares are the normal image of stages 1-3 (same footprint weights,
   same spreading), so the taxels' shear sums to T exactly as their normal forces sum to F.
   Then its own noise, contact gate, range and quantisation, in the same sample. Off (None)
   by default: s2's pad is a piezoresistive pressure array; the reorientation experiment's
   taxel domes switch it on. An image without it carries ``shear_P=None``.

The same class reads a flat pad (``plate`` skin, taxel centres on the regular grid of
:class:`~inhand.sensors.readings.TactileImage`, any number of skin vertices per taxel) and a dome
(``wedge`` skin, one taxel per vertex; the image carries per-taxel positions and normals).
Frames: P is the mount site (:func:`inhand.models.sensor_mounts.tactile_element_names`).
The reading uses ``data`` as the physics step leaves it (contacts, forces and depths of the
step's start, consistent with each other).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np
from numpy.typing import NDArray

from inhand.checks import check_fields, check_int
from inhand.errors import ConfigError, SensorError
from inhand.models.sensor_mounts import tactile_element_names
from inhand.sensors.readings import TactileImage
from inhand.sensors.sampled import SampledSensor, element_id
from inhand.sensors.skin_area import grid_vertex_areas_m2
from inhand.sensors.stages import GaussianNoise, Quantize, Sample, Saturate, read_only
from inhand.sensors.taxel_shear import TaxelShear, TaxelShearConfig, ideal_taxel_shear

__all__ = [
    "DEFAULT_SPREADING_WIDTH_TAXELS",
    "FOAM_THICKNESS_M",
    "FoamSpreading",
    "SpreadingKernel",
    "TactileArrayConfig",
    "TactileArraySensor",
    "Threshold",
]

FloatArray = NDArray[np.float64]

FOAM_THICKNESS_M = 0.003
"""Assumed thickness of the sensor's conductive foam, m (s2 gives none; a few mm is typical)."""


SpreadingKernel = Literal["boussinesq", "gaussian"]
"""Foam kernel shape: Boussinesq (width = foam thickness h) or Gaussian (width = sigma)."""

DEFAULT_SPREADING_WIDTH_TAXELS = FOAM_THICKNESS_M / 0.005
"""Default foam kernel width in taxels: a 3 mm foam on s2's 5 mm pitch (0.6 taxel)."""


@dataclass(frozen=True, kw_only=True)
class TactileArrayConfig:
    """One tactile array.

    Defaults follow s2 Sec. II (16 x 16 taxels, 5 mm pitch, up to 1.9 kHz). The electrical
    figures are not in the paper and are our choices, stated here.

    Attributes:
        name: mount name (:func:`~inhand.models.sensor_mounts.tactile_element_names` gives the
            model elements); also the key of the reading.
        rows, cols: taxels along P's y and x (a dome: the wedge resolution).
        pitch_m: taxel spacing, m (a dome: the spacing that sets the foam width).
        rate_hz: output rate, Hz (s2: up to 1900, limited to 30 in its experiments); must not
            exceed the physics rate. Default 500: the project's default physics rate (2 ms).
        delay_s: latency from sampling to delivery, s (1 ms: our estimate of the USB link).
        spreading_kernel: "boussinesq" (default) or "gaussian" (module docstring, stage 3).
        spreading_width_taxels: kernel width in taxels: the foam thickness h for Boussinesq,
            sigma for Gaussian; 0: no spreading. Default :data:`DEFAULT_SPREADING_WIDTH_TAXELS`.
        noise_std_n: per-taxel white noise, N (our choice: 2 mN).
        threshold_n: per-taxel threshold, N; a taxel below it reads 0 (our choice: 5 mN,
            2.5 noise std).
        range_n: per-taxel measuring range, N (our choice: 4 N); above it the taxel clips.
        resolution_n: quantisation step, N (12-bit ADC over range_n: ~1 mN).
        shear: the per-taxel shear channel of a three-axis skin
            (:class:`~inhand.sensors.taxel_shear.TaxelShearConfig`, module docstring stage 5);
            None (default): a pressure-only array, whose images carry ``shear_P=None``.
    """

    name: str
    rows: int = 16
    cols: int = 16
    pitch_m: float = 0.005
    rate_hz: float = 500.0
    delay_s: float = 0.001
    spreading_kernel: SpreadingKernel = "boussinesq"
    spreading_width_taxels: float = DEFAULT_SPREADING_WIDTH_TAXELS
    noise_std_n: float = 0.002
    threshold_n: float = 0.005
    range_n: float = 4.0
    resolution_n: float = 4.0 / 4096
    shear: TaxelShearConfig | None = None

    def __post_init__(self) -> None:
        if self.shear is not None and not isinstance(self.shear, TaxelShearConfig):
            raise ConfigError(
                f"TactileArrayConfig.shear must be a TaxelShearConfig or None, got {self.shear!r}"
            )
        if not self.name:
            raise ConfigError("TactileArrayConfig.name must be a non-empty mount name")
        check_int(self, "rows", minimum=1)
        check_int(self, "cols", minimum=1)
        check_fields(
            self,
            positive=("pitch_m", "range_n", "resolution_n", "rate_hz"),
            non_negative=("spreading_width_taxels", "noise_std_n", "threshold_n", "delay_s"),
        )
        if self.threshold_n >= self.range_n:
            raise ConfigError(
                f"threshold_n {self.threshold_n} N must be below range_n {self.range_n} N"
            )
        if self.spreading_kernel not in ("boussinesq", "gaussian"):
            raise ConfigError(
                f"spreading_kernel {self.spreading_kernel!r} unknown; "
                "use 'boussinesq' or 'gaussian'"
            )


@dataclass(frozen=True)
class Threshold:
    """Zero every value below the threshold (a taxel below it reports no contact).

    Attributes:
        threshold: in the signal's unit, >= 0; values < threshold become 0.
    """

    threshold: float

    def __call__(self, x: FloatArray) -> FloatArray:
        """x where x >= threshold, else 0."""
        return np.where(x >= self.threshold, x, 0.0)


class FoamSpreading:
    """The foam's spread of surface loads onto taxels, normalised per source (conserves force).

    Args:
        taxel_p_P: taxel centres in P, m, shape (n_taxel, 3).
        width_m: kernel width, m: foam thickness h (Boussinesq) or sigma (Gaussian); 0: each
            load goes to its nearest taxel.
        kernel: "boussinesq", K(r) = (1 + r^2/h^2)^(-5/2), or "gaussian", exp(-r^2 / 2 sigma^2).
    """

    def __init__(
        self, taxel_p_P: FloatArray, width_m: float, kernel: SpreadingKernel = "boussinesq"
    ) -> None:
        self.width_m = width_m
        check_fields(self, non_negative=("width_m",))
        if kernel not in ("boussinesq", "gaussian"):
            raise ConfigError(f"kernel {kernel!r} unknown; use 'boussinesq' or 'gaussian'")
        self.taxel_p_P = np.asarray(taxel_p_P, dtype=float).reshape(-1, 3)
        self.width_m = float(width_m)
        self.kernel = kernel

    def weights(self, p_P: FloatArray) -> FloatArray:
        """Share of a unit load at each point that each taxel receives, shape (n_points, n_taxel);
        rows sum to 1."""
        p = np.asarray(p_P, dtype=float).reshape(-1, 3)
        d2 = np.sum((p[:, None, :] - self.taxel_p_P[None, :, :]) ** 2, axis=2)
        if self.width_m == 0.0:
            k = np.zeros_like(d2)
            k[np.arange(len(p)), np.argmin(d2, axis=1)] = 1.0
            return k
        w2 = self.width_m**2
        if self.kernel == "boussinesq":
            k = (1.0 + d2 / w2) ** -2.5
        else:  # shift by the row minimum: no underflow to an all-zero row far off the grid
            k = np.exp(-(d2 - d2.min(axis=1, keepdims=True)) / (2.0 * w2))
        return np.asarray(k / k.sum(axis=1, keepdims=True), dtype=float)

    def __call__(self, p_P: FloatArray, f_n: FloatArray) -> FloatArray:
        """Taxel forces (n_taxel,), N, from loads ``f_n`` (n_points,) at ``p_P`` (n_points, 3)."""
        return np.asarray(np.asarray(f_n, dtype=float) @ self.weights(p_P), dtype=float)


def _pose(pos: FloatArray, quat: FloatArray) -> tuple[FloatArray, FloatArray]:
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(quat, dtype=float))
    return R.reshape(3, 3), np.asarray(pos, dtype=float)


_Taken = tuple[FloatArray, FloatArray | None, bool]
"""One sample: the normal image, the shear image (None without the channel), saturated."""


class TactileArraySensor(SampledSensor[TactileArrayConfig, _Taken, TactileImage]):
    """A tactile array on a compiled model; stateful only through its sample queue.

    Args:
        config: the sensor's configuration.
        model: the compiled model holding the mount ``config.name``.

    Raises:
        SensorError: a missing mount element (the message lists similar names), a skin whose
            vertices do not match rows x cols, or a rate above the physics rate.
    """

    def __init__(self, config: TactileArrayConfig, model: mujoco.MjModel) -> None:
        self._model = model
        names = tactile_element_names(config.name)
        self.frame = names.site
        self.site_id = element_id(model, "site", names.site)
        self.pad_geom_id = element_id(model, "geom", names.pad_geom)
        skin = element_id(model, "geom", names.skin_geom)
        mesh = element_id(model, "mesh", names.mesh)
        sensor = element_id(model, "sensor", names.sensor)
        super().__init__(config, model, rate_hz=config.rate_hz, delay_s=config.delay_s)
        if int(model.site_bodyid[self.site_id]) != int(model.geom_bodyid[skin]):
            raise SensorError(f"{config.name}: site and skin geom are on different bodies")
        nvert = int(model.mesh_vertnum[mesh])
        adr = int(model.mesh_vertadr[mesh])
        self._depth_adr = int(model.sensor_adr[sensor])
        self._nvert = nvert
        # skin vertices in P: mesh frame = skin geom frame (after the compiler's re-centring)
        R_BG, p_BG = _pose(model.geom_pos[skin], model.geom_quat[skin])
        R_BP, p_BP = _pose(model.site_pos[self.site_id], model.site_quat[self.site_id])
        self._R_BP, self._p_BP = R_BP, p_BP
        p_G = np.asarray(model.mesh_vert[adr : adr + nvert], dtype=float)
        p_B = p_G @ R_BG.T + p_BG
        self.vertex_p_P: FloatArray = (p_B - p_BP) @ R_BP  # (nvert, 3)
        rows, cols, pitch = config.rows, config.cols, config.pitch_m
        self.is_flat = bool(np.max(np.abs(self.vertex_p_P[:, 2])) < 1e-6)
        self.taxel_p_P: FloatArray | None
        self.taxel_n_P: FloatArray | None
        if self.is_flat:
            per_taxel = nvert / (rows * cols)
            os = round(math.sqrt(per_taxel))
            half = np.array([cols * pitch / 2, rows * pitch / 2])
            inside = np.all(np.abs(self.vertex_p_P[:, :2]) <= half + 1e-6, axis=1)
            if os < 1 or os * os * rows * cols != nvert or not np.all(inside):
                raise SensorError(
                    f"{config.name}: the plate skin has {nvert} vertices within "
                    f"+-{half.round(5).tolist()} m; expected k^2 x {rows} x {cols} inside a "
                    f"{rows} x {cols} grid of pitch {pitch} m (check rows, cols, pitch_m)"
                )
            jj, ii = np.meshgrid(np.arange(cols), np.arange(rows))
            centres = np.stack(
                [(jj - (cols - 1) / 2) * pitch, (ii - (rows - 1) / 2) * pitch, 0 * jj], axis=-1
            ).astype(float)
            self.taxel_p_P, self.taxel_n_P = None, None
            self._vertex_area_m2 = np.full(nvert, (pitch / os) ** 2)
        else:
            if nvert != rows * cols:
                raise SensorError(
                    f"{config.name}: the curved skin has {nvert} vertices, expected rows x cols "
                    f"= {rows} x {cols} = {rows * cols} (one taxel per vertex)"
                )
            centres = self.vertex_p_P.reshape(rows, cols, 3)
            self._vertex_area_m2 = grid_vertex_areas_m2(centres).reshape(-1)
            norms = np.linalg.norm(centres, axis=-1, keepdims=True)
            self.taxel_p_P = centres.copy()
            self.taxel_n_P = centres / np.maximum(norms, 1e-12)
            # every reading carries these: read-only, so no consumer can change the sensor's
            self.taxel_p_P.setflags(write=False)
            self.taxel_n_P.setflags(write=False)
        self._spread = FoamSpreading(
            centres.reshape(-1, 3), config.spreading_width_taxels * pitch, config.spreading_kernel
        )
        self._vertex_weights = self._spread.weights(self.vertex_p_P)  # (nvert, n_taxel)
        self._noise = GaussianNoise(config.noise_std_n)
        self._threshold = Threshold(config.threshold_n)
        self._saturate = Saturate(-np.inf, config.range_n)
        self._quantize = Quantize(config.resolution_n)
        self._shear = None if config.shear is None else TaxelShear(config.shear)

    def depths_m(self, data: mujoco.MjData) -> FloatArray:
        """MuJoCo's raw per-vertex penetration depths, m, shape (n_vertices,)."""
        a = self._depth_adr
        return np.asarray(data.sensordata[a : a + self._nvert], dtype=float)

    def contacts(self, data: mujoco.MjData) -> tuple[FloatArray, FloatArray]:
        """The pad geom's active contacts: positions in P (k, 3), m, and normal forces (k,), N."""
        p_P, f_n, _ = self.contact_forces(data)
        return p_P, f_n

    def contact_forces(self, data: mujoco.MjData) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The pad geom's active contacts: positions in P (k, 3), m, normal forces (k,), N,
        and the total tangential force (friction) they exert on the pad, N, in P, (3,)."""
        ncon = data.ncon
        if ncon == 0:
            return np.zeros((0, 3)), np.zeros(0), np.zeros(3)
        c = data.contact
        g1, g2 = np.asarray(c.geom1[:ncon]), np.asarray(c.geom2[:ncon])
        efc = np.asarray(c.efc_address[:ncon])
        idx = np.flatnonzero(((g1 == self.pad_geom_id) | (g2 == self.pad_geom_id)) & (efc >= 0))
        buf = np.zeros(6)
        f = np.zeros(len(idx))
        t_W = np.zeros(3)
        frames = np.asarray(c.frame[:ncon])
        for n, i in enumerate(idx):
            mujoco.mj_contactForce(self._model, data, int(i), buf)
            f[n] = max(buf[0], 0.0)
            # frame rows: normal (geom1 -> geom2), tangents; the force is geom1's on geom2
            sign = 1.0 if g2[i] == self.pad_geom_id else -1.0
            t_W += sign * (buf[1] * frames[i, 3:6] + buf[2] * frames[i, 6:9])
        R_WP = np.asarray(data.site_xmat[self.site_id]).reshape(3, 3)
        p_WP = np.asarray(data.site_xpos[self.site_id])
        p_P = (np.asarray(c.pos[:ncon])[idx] - p_WP) @ R_WP
        return p_P, f, t_W @ R_WP

    def normal_force_n(self, data: mujoco.MjData) -> float:
        """Ground truth: the solver's total normal force on the pad geom, N."""
        return float(np.sum(self.contacts(data)[1]))

    def tangential_force_P(self, data: mujoco.MjData) -> FloatArray:
        """Ground truth: the solver's total tangential force (friction) on the pad geom, N, in P."""
        return self.contact_forces(data)[2]

    def ideal_force_n(self, data: mujoco.MjData) -> FloatArray:
        """The noiseless per-taxel normal force, N, shape (rows, cols); sums to
        :meth:`normal_force_n` (module docstring, stages 1-3)."""
        return self._ideal(data)[0]

    def ideal_shear_P(self, data: mujoco.MjData) -> FloatArray:
        """The noiseless per-taxel shear, N, in P, shape (rows, cols, 3); sums to
        :meth:`tangential_force_P` (module docstring, stage 5; computed with or without a
        shear channel configured)."""
        force_n, tangential_P = self._ideal(data)
        return ideal_taxel_shear(force_n, tangential_P)

    def _ideal(self, data: mujoco.MjData) -> tuple[FloatArray, FloatArray]:
        """(the noiseless normal image, N, (rows, cols); the pad's tangential force, N, in P)."""
        p_P, f_c, t_P = self.contact_forces(data)
        total = float(np.sum(f_c))
        shape = (self.config.rows, self.config.cols)
        if total <= 0.0:
            return np.zeros(shape), np.zeros(3)
        depth = self.depths_m(data)
        lit = np.flatnonzero(depth > 0.0)
        if lit.size:  # Winkler: pressure ~ depth, a vertex's force ~ pressure x its area
            load = depth[lit] * self._vertex_area_m2[lit]
            w = load * (total / float(np.sum(load)))
            img = w @ self._vertex_weights[lit]
        else:  # footprint below the vertex spacing: the solver's contact points
            img = self._spread(p_P, f_c)
        return np.asarray(img, dtype=float).reshape(shape), t_P

    def _invalid(self, t: float) -> TactileImage:
        shape = (self.config.rows, self.config.cols)
        shear = None if self._shear is None else np.zeros((*shape, 3))
        return self._image(t, np.zeros(shape), shear, False, valid=False)

    def _make(self, sample: Sample[_Taken]) -> TactileImage:
        img, shear, saturated = sample.value
        shear_P = None if shear is None else read_only(shear)
        return self._image(sample.t, read_only(img), shear_P, saturated, valid=True)

    def _take(self, data: mujoco.MjData, rng: np.random.Generator) -> _Taken:
        """One image: the normal channel's noise is drawn first, then the shear channel's."""
        ideal, tangential_P = self._ideal(data)
        f, saturated = self._saturate(self._threshold(self._noise(ideal, rng)))
        f = self._quantize(f)
        if self._shear is None:
            return f, None, saturated
        shear, shear_saturated = self._shear(ideal_taxel_shear(ideal, tangential_P), f, rng)
        return f, shear, saturated or shear_saturated

    def _image(
        self,
        t: float,
        f: FloatArray,
        shear_P: FloatArray | None,
        saturated: bool,
        *,
        valid: bool,
    ) -> TactileImage:
        return TactileImage(
            t=t,
            valid=valid,
            force_n=f,
            pitch_m=self.config.pitch_m,
            frame=self.frame,
            saturated=saturated,
            taxel_p_P=self.taxel_p_P,
            taxel_n_P=self.taxel_n_P,
            shear_P=shear_P,
        )
