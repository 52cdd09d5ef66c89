"""The shear channel of a three-axis taxel array: each taxel's share of the contact's friction.

A three-axis tactile skin reports per taxel a normal force and a tangential (shear) force:
magnetic skins such as uSkin (Hall-effect chips under silicone, one 3-axis reading per taxel;
Tomo et al., "Design and Characterization of a Three-Axis Hall Effect-Based Soft Skin Sensor",
Sensors 16(4) 491, 2016: ~1 gf (10 mN) smallest detectable force, calibrated to 1450 gf
(14 N) normal and tangential) and optical domes (s4's 41 elements, Sec. III). A pressure array
(s2's piezoresistive pad) has none.

Model (one sample), given the normal channel's ideal image f_t (N per taxel, summing to the
pad's normal force F, :mod:`inhand.sensors.tactile_array` stages 1-3) and the pad contacts'
total tangential force T_P (the solver's friction on the pad, N, in the pad frame P)::

    s_t = f_t / F                   (each taxel's share of the load: the normal channel's
                                     footprint weights and foam spreading, unchanged)
    shear_t = s_t T_P               (sum_t shear_t = T_P exactly, as sum_t f_t = F)

i.e. the traction is tangential to the contact in proportion to the pressure (one friction
ratio over the footprint: the solver resolves one friction force per contact, not its
distribution). ``shear_t`` is a 3-vector in P, not two components in each taxel's own tangent
plane: on a dome the taxels' tangent planes differ, and a vector in P is what keeps the sum
exact (a taxel's own tangent components are ``shear_t`` minus its part along the taxel
normal ``taxel_n_P``). With several contacts on the pad T_P is the sum of each contact's
friction (each tangential to its own normal) and is shared the same way.

Stages after the ideal signal: white noise (independent per axis of P; isotropic, so the
same in any taxel frame) -> the contact gate (a taxel whose normal reading is 0, below the
normal channel's threshold or not touched, reports no shear, as it reports no pressure) ->
saturation of each taxel's shear magnitude at ``range_n`` (the direction kept; flagged) ->
quantisation per axis. Noise is drawn after the normal channel's, from the same generator.

Default numbers (:class:`TaxelShearConfig`): the noise, range and resolution are our
assumptions, not a datasheet's; they are sized from Tomo et al. 2016 (above; smallest
detectable force ~10 mN -> noise std 5 mN) and scaled to a ~4 mm taxel: a shear range of half
the normal channel's 4 N (an OptoForce OMD-20 dome, s1's sensor, has a quarter: +-10 N shear
against 40 N compression) and the normal channel's 12-bit step over +-2 N.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inhand.checks import check_fields
from inhand.errors import ConfigError
from inhand.sensors.stages import GaussianNoise, Quantize

__all__ = ["TaxelShear", "TaxelShearConfig", "ideal_taxel_shear"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class TaxelShearConfig:
    """The shear channel of a taxel array (module docstring: model and sources).

    Attributes:
        noise_std_n: per-taxel white noise on each axis of P, N (our assumption: 5 mN, half
            the ~10 mN smallest force a 3-axis Hall-effect taxel detects, Tomo et al. 2016).
        range_n: largest shear magnitude a taxel reports, N (our assumption: 2 N, half the
            normal channel's 4 N); above it the taxel clips (direction kept, flagged).
        resolution_n: quantisation step per axis, N (12-bit over +-range_n: ~1 mN).
    """

    noise_std_n: float = 0.005
    range_n: float = 2.0
    resolution_n: float = 4.0 / 4096

    def __post_init__(self) -> None:
        check_fields(self, positive=("range_n", "resolution_n"), non_negative=("noise_std_n",))
        if self.resolution_n >= self.range_n:
            raise ConfigError(
                f"TaxelShearConfig.resolution_n {self.resolution_n} N must be below "
                f"range_n {self.range_n} N"
            )


def ideal_taxel_shear(force_n: FloatArray, tangential_P: FloatArray) -> FloatArray:
    """Each taxel's noiseless shear, N, in P, shape ``force_n.shape + (3,)``: its share
    f_t / sum f of the pad's tangential force ``tangential_P`` (3,); zero without load."""
    f = np.asarray(force_n, dtype=float)
    total = float(f.sum())
    if total <= 0.0:
        return np.zeros((*f.shape, 3))
    return np.asarray((f / total)[..., None] * np.asarray(tangential_P, dtype=float), dtype=float)


class TaxelShear:
    """The shear channel's stages after the ideal signal (module docstring).

    Args:
        config: the channel's configuration.
    """

    def __init__(self, config: TaxelShearConfig) -> None:
        self.config = config
        self._noise = GaussianNoise(config.noise_std_n)
        self._quantize = Quantize(config.resolution_n)

    def __call__(
        self, ideal_P: FloatArray, normal_read_n: FloatArray, rng: np.random.Generator
    ) -> tuple[FloatArray, bool]:
        """(reported shear in P, N, shape (rows, cols, 3); True when a taxel clipped).

        Args:
            ideal_P: noiseless per-taxel shear, N, (rows, cols, 3).
            normal_read_n: the normal channel's reported image, N, (rows, cols) (the gate).
            rng: the noise generator.
        """
        s = self._noise(ideal_P, rng)
        s = np.where((np.asarray(normal_read_n) > 0.0)[..., None], s, 0.0)
        mag = np.linalg.norm(s, axis=-1, keepdims=True)
        limit = self.config.range_n
        clipped = mag > limit
        saturated = bool(clipped.any())
        if saturated:
            s = np.where(clipped, s * (limit / np.maximum(mag, 1e-300)), s)
        return self._quantize(s), saturated
