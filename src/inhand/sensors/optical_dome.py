"""The optical three-axis tactile dome of s4 (Sec. III): 41 elements, camera read at 30 Hz.

Pipeline (one camera frame): the solver's contact forces on the dome's pad -> spread over the 41
elements by the contact footprint -> each element's force in its frame K_k -> inverse
calibration curves to the grey value G and centroid displacement u -> image noise, dark
threshold, quantisation, range clip -> the calibration curves g and f (Eq. 2) -> reported element
forces. :class:`~inhand.sensors.stages.SampleAndDelay` gives the 30 Hz rate and the delay.

The footprint comes from MuJoCo's built-in ``tactile`` sensor on the dome's wedge mesh (see
:mod:`inhand.models.sensor_domes`): each taxel i reports the penetration depth d_i of what
touches the pad. Under an elastic-foundation (Winkler) skin the pressure is proportional to the
local depth, so a contact's force is shared over the taxels in proportion to d_i A_i (A_i the
skin area around taxel i, :mod:`inhand.sensors.skin_area`), and each element collects the
taxels nearest to it (by direction from the dome centre). The shares sum to one, so the element
forces sum exactly to the solver's contact force (``mj_contactForce``), shear included. With
several contacts on the pad each lit taxel goes to the nearest contact point. A contact that
lights no taxel (shallower than the taxel spacing resolves, or a mesh object without an SDF)
goes wholly to the element nearest its contact point.

The layout and the transduction live in :mod:`inhand.sensors.dome_layout` and
:mod:`inhand.sensors.dome_transduction`; they are re-exported here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np
from numpy.typing import NDArray

from inhand.checks import check_fields
from inhand.errors import ConfigError, ModelError
from inhand.models.sensor_domes import dome_names
from inhand.sensors.dome_layout import DomeLayout, direction_cosines_W
from inhand.sensors.dome_transduction import BilinearCurve, DomeImage, DomeTransduction
from inhand.sensors.readings import OpticalDomeReading
from inhand.sensors.sampled import SampledSensor, element_id
from inhand.sensors.skin_area import grid_vertex_areas_m2
from inhand.sensors.stages import Sample

__all__ = [
    "BilinearCurve",
    "DomeImage",
    "DomeLayout",
    "DomeTransduction",
    "OpticalDomeConfig",
    "OpticalDomeSensor",
    "direction_cosines_W",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class OpticalDomeConfig:
    """One optical dome sensor.

    Attributes:
        name: the sensor's name, key of its reading (e.g. ``"f1_dome"``).
        prefix: the prefix the dome was added with
            (:func:`inhand.models.sensor_domes.add_optical_dome`).
        layout: the sensing elements (default: 41 in rings 1 + 8 + 16 + 16); its radius must
            equal the model's pad radius.
        transduction: calibration curves, noise and resolution of the camera side.
        rate_hz: camera frame rate, Hz (s4 Sec. V.B: 1/30 s sampling).
        delay_s: from exposure to delivered reading, s. Default one frame (1/30 s): our
            estimate of the image-analysis time (s4 gives none).
    """

    name: str
    prefix: str
    layout: DomeLayout = field(default_factory=DomeLayout)
    transduction: DomeTransduction = field(default_factory=DomeTransduction)
    rate_hz: float = 30.0
    delay_s: float = 1.0 / 30.0

    def __post_init__(self) -> None:
        if not self.name:
            raise ConfigError("OpticalDomeConfig.name must be a non-empty name")
        if not self.prefix:
            raise ConfigError("OpticalDomeConfig.prefix must be a non-empty prefix")
        check_fields(self, positive=("rate_hz",), non_negative=("delay_s",))


def _quat_to_mat(q: FloatArray) -> FloatArray:
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(q, dtype=float))
    return R.reshape(3, 3)


class OpticalDomeSensor(SampledSensor[OpticalDomeConfig, DomeImage, OpticalDomeReading]):
    """The dome on a compiled model (SimSensor protocol); stateful only through its sample queue.

    Args:
        config: the sensor's configuration.
        model: the compiled model holding the dome added with ``config.prefix``.

    Raises:
        SensorError: a dome element is missing (the message lists similar names), or the rate
            exceeds the physics rate.
        ModelError: the pad radius differs from the layout's, or the skin and the pad are not on
            one body.
    """

    def __init__(self, config: OpticalDomeConfig, model: mujoco.MjModel) -> None:
        self.layout = config.layout
        self._model = model
        names = dome_names(config.prefix)
        self.pad_geom_id = element_id(model, "geom", names.pad_geom)
        skin = element_id(model, "geom", names.skin_geom)
        self.site_id = element_id(model, "site", names.site)
        sensor = element_id(model, "sensor", names.tactile_sensor)
        mesh = int(model.sensor_objid[sensor])
        super().__init__(config, model, rate_hz=config.rate_hz, delay_s=config.delay_s)
        body = int(model.geom_bodyid[self.pad_geom_id])
        if int(model.geom_bodyid[skin]) != body or int(model.site_bodyid[self.site_id]) != body:
            raise ModelError(f"{config.name}: the dome's pad, skin and site must share one body")
        r_pad = float(model.geom_size[self.pad_geom_id, 0])
        if abs(r_pad - self.layout.radius_m) > 1e-6:
            raise ModelError(
                f"{config.name}: pad radius {r_pad:g} m differs from the layout radius "
                f"{self.layout.radius_m:g} m; build the layout with radius_m={r_pad:g}"
            )
        nvert, adr = int(model.mesh_vertnum[mesh]), int(model.mesh_vertadr[mesh])
        v_G = np.asarray(model.mesh_vert[adr : adr + nvert], dtype=float)
        # taxels in S: body frame B holds both the skin geom G and the site S
        R_BG, p_BG = _quat_to_mat(model.geom_quat[skin]), np.asarray(model.geom_pos[skin])
        R_BS, p_BS = (
            _quat_to_mat(model.site_quat[self.site_id]),
            np.asarray(model.site_pos[self.site_id]),
        )
        self.R_BS = R_BS
        self.taxel_p_S = (v_G @ R_BG.T + p_BG - p_BS) @ R_BS
        res = math.isqrt(nvert)
        if res * res != nvert:
            raise ModelError(f"{config.name}: the skin has {nvert} vertices, not a square grid")
        self.taxel_area = grid_vertex_areas_m2(self.taxel_p_S.reshape(res, res, 3)).reshape(-1)
        self.taxel_element = self.layout.nearest_element(self.taxel_p_S)
        self._depth_adr = int(model.sensor_adr[sensor])
        self._n_taxels = nvert

    def frame_due(self, t: float) -> bool:
        """True when :meth:`read` at time ``t`` (s) takes a new camera frame."""
        return self._timing.due(t)

    def taxel_depths(self, data: mujoco.MjData) -> FloatArray:
        """Penetration depth at each taxel, m, from MuJoCo's tactile sensor, shape (N,)."""
        a = self._depth_adr
        return np.asarray(data.sensordata[a : a + self._n_taxels], dtype=float)

    def contacts_S(self, data: mujoco.MjData) -> tuple[FloatArray, FloatArray]:
        """Active contacts on the pad: forces on the pad (m, 3), N, and points (m, 3), m, in S."""
        m = self._model
        R_WS = np.asarray(data.site_xmat[self.site_id]).reshape(3, 3)
        p_WS = np.asarray(data.site_xpos[self.site_id])
        ncon = data.ncon
        if ncon == 0:
            return np.zeros((0, 3)), np.zeros((0, 3))
        con = data.contact
        g1, g2 = np.asarray(con.geom1[:ncon]), np.asarray(con.geom2[:ncon])
        gid = self.pad_geom_id
        idx = np.flatnonzero(
            ((g1 == gid) | (g2 == gid)) & (np.asarray(con.efc_address[:ncon]) >= 0)
        )
        forces, points = np.zeros((idx.size, 3)), np.zeros((idx.size, 3))
        buf = np.zeros(6)
        for j, i in enumerate(idx):
            mujoco.mj_contactForce(m, data, int(i), buf)
            f_W = np.asarray(con.frame[i]).reshape(3, 3).T @ buf[:3]  # on geom2
            forces[j] = R_WS.T @ (f_W if g2[i] == gid else -f_W)
            points[j] = R_WS.T @ (np.asarray(con.pos[i]) - p_WS)
        return forces, points

    def ideal_element_forces_S(self, data: mujoco.MjData) -> FloatArray:
        """Ground truth: force on each element, N, in S, shape (n, 3); sums to the pad's force."""
        n = self.layout.n_elements
        out = np.zeros((n, 3))
        forces, points = self.contacts_S(data)
        if forces.shape[0] == 0:
            return out
        w = self.taxel_depths(data) * self.taxel_area
        lit = np.flatnonzero(w > 0.0)
        if forces.shape[0] == 1:
            owner = np.zeros(lit.size, dtype=int)
        else:
            d2 = ((self.taxel_p_S[lit, None, :] - points[None, :, :]) ** 2).sum(axis=2)
            owner = np.argmin(d2, axis=1)
        for c in range(forces.shape[0]):
            mine = lit[owner == c]
            total = float(w[mine].sum())
            share: FloatArray
            if total > 0.0:
                share = np.asarray(
                    np.bincount(self.taxel_element[mine], weights=w[mine] / total, minlength=n),
                    dtype=float,
                )
            else:
                share = np.zeros(n)
                share[int(self.layout.nearest_element(points[c])[0])] = 1.0
            out += share[:, None] * forces[c][None, :]
        return out

    def element_slip_speed(self, data: mujoco.MjData) -> FloatArray:
        """Each element's sliding speed, m/s, shape (n,): over its lit taxels, the depth x area
        weighted mean of the tactile sensor's tangential speed (0 where none is lit)."""
        a, n_tax = self._depth_adr, self._n_taxels
        sd = data.sensordata
        w = np.asarray(sd[a : a + n_tax], dtype=float) * self.taxel_area
        v = np.hypot(sd[a + n_tax : a + 2 * n_tax], sd[a + 2 * n_tax : a + 3 * n_tax])
        n = self.layout.n_elements
        sw = np.bincount(self.taxel_element, weights=w, minlength=n)
        swv = np.bincount(self.taxel_element, weights=w * v, minlength=n)
        return np.asarray(np.where(sw > 0.0, swv / np.where(sw > 0.0, sw, 1.0), 0.0))

    def sample(self, data: mujoco.MjData, rng: np.random.Generator) -> DomeImage:
        """One camera frame now (no rate or delay): ideal forces through the transduction, and
        the elements' slip speeds."""
        f_K = self.layout.to_element_frames(self.ideal_element_forces_S(data))
        image = self.config.transduction(f_K, rng)
        return replace(image, slip_speed_m_s=self.element_slip_speed(data))

    def _take(self, data: mujoco.MjData, rng: np.random.Generator) -> DomeImage:
        return self.sample(data, rng)

    def _make(self, s: Sample[DomeImage]) -> OpticalDomeReading:
        """The delivered frame as a reading; its arrays copies of the frame's, read-only."""
        img = s.value
        f_K = np.column_stack([img.shear_force_K, -img.normal_force_n])
        arrays = (
            self.layout.from_element_frames(f_K),
            img.normal_force_n.copy(),
            img.shear_force_K.copy(),
            img.grey_value.copy(),
            img.centroid_displacement.copy(),
            img.saturated.copy(),
            img.slip_speed_m_s.copy(),
        )
        for a in arrays:
            a.setflags(write=False)
        return OpticalDomeReading(
            t=s.t,
            element_force_S=arrays[0],
            normal_force_n=arrays[1],
            shear_force_K=arrays[2],
            grey_value=arrays[3],
            centroid_displacement=arrays[4],
            frame=self.config.prefix + "site",
            saturated=arrays[5],
            slip_speed_m_s=arrays[6],
        )

    def _invalid(self, t: float) -> OpticalDomeReading:
        n = self.layout.n_elements
        return OpticalDomeReading(
            t=t,
            valid=False,
            element_force_S=np.zeros((n, 3)),
            normal_force_n=np.zeros(n),
            shear_force_K=np.zeros((n, 2)),
            grey_value=np.zeros(n),
            centroid_displacement=np.zeros((n, 2)),
            frame=self.config.prefix + "site",
            saturated=np.zeros(n, dtype=bool),
            slip_speed_m_s=np.zeros(n),
        )

    def ideal_force_S(self, data: mujoco.MjData) -> FloatArray:
        """Ground truth: the total force on the pad, N, in S (the solver's force)."""
        f, _ = self.contacts_S(data)
        return np.asarray(f.sum(axis=0)) if f.shape[0] else np.zeros(3)
