"""Configuration of the ``ft-calibration`` experiment (s5 Appendix A.1)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import get_args

from inhand.checks import check_fields, check_int
from inhand.errors import ConfigError
from inhand.estimation.ft_calibration import MIN_FORCE_POSES, ForceFitMethod
from inhand.models.rigs.ft_calibration_rig import FTCalibrationRigConfig

__all__ = ["FTCalibrationExperimentConfig"]


@dataclass(frozen=True, kw_only=True)
class FTCalibrationExperimentConfig:
    """One calibration run.

    Attributes:
        seed: seed of every random draw (injected errors, poses, sensor noise; one stream each).
        hand: whose noise the sensor has: 1 (Eq. A7) or 2 (Eq. A8, ~5x noisier).
        poses: static poses used in the fit, >= MIN_FORCE_POSES.
        validation_poses: further poses, not fitted, on which the residuals are measured.
        hold_s: averaging time per pose, s (at the sensor's 1 kHz).
        settle_s: time discarded after each pose change, s.
        noise_scale: multiplies the paper's noise std.
        datasheet_resolution: quantise at Table A1's 0.02 N / 0.0005 N m instead of the
            sensor's default 1/16 of it (see WristFTConfig.resolution_n).
        gain_error_max: injected gains are drawn uniformly in [1 - x, 1 + x] (c and g).
        force_bias_max_n: injected force biases uniform in [-x, x], N.
        torque_bias_max_nm: injected torque biases uniform in [-x, x], N m.
        force_fit: "magnitude" (Eq. A1, the paper's) or "vector".
        gain_tol_pct: criterion bar on every recovered gain's error, percent (docs/haptic.md).
        force_bias_tol_n: criterion bar on every recovered force bias's error, N.
        torque_bias_tol_nm: criterion bar on every recovered torque bias's error, N m.
        rig: the calibration rig (mass, COM offset, IMU mounting).
    """

    seed: int = 0
    hand: int = 1
    poses: int = 24
    validation_poses: int = 8
    hold_s: float = 0.2
    settle_s: float = 0.01
    noise_scale: float = 1.0
    datasheet_resolution: bool = False
    gain_error_max: float = 0.1
    force_bias_max_n: float = 0.5
    torque_bias_max_nm: float = 0.01
    force_fit: ForceFitMethod = "magnitude"
    gain_tol_pct: float = 1.0
    force_bias_tol_n: float = 0.01
    torque_bias_tol_nm: float = 0.0005
    rig: FTCalibrationRigConfig = field(default_factory=FTCalibrationRigConfig)

    def __post_init__(self) -> None:
        check_int(self, "seed", minimum=0)
        if self.hand not in (1, 2) or isinstance(self.hand, bool):
            raise ConfigError(f"hand must be 1 or 2 (s5 Eqs. A7, A8), got {self.hand!r}")
        check_int(self, "poses", minimum=1)
        if self.poses < MIN_FORCE_POSES:
            raise ConfigError(
                f"poses must be >= {MIN_FORCE_POSES} (6 unknowns of Eq. A1 plus one), "
                f"got {self.poses}"
            )
        check_int(self, "validation_poses", minimum=1)
        check_fields(
            self,
            positive=(
                "hold_s",
                "settle_s",
                "gain_tol_pct",
                "force_bias_tol_n",
                "torque_bias_tol_nm",
            ),
            non_negative=(
                "noise_scale",
                "gain_error_max",
                "force_bias_max_n",
                "torque_bias_max_nm",
            ),
        )
        if not self.hold_s <= 10.0:
            raise ConfigError(f"hold_s must be in (0, 10] s, got {self.hold_s}")
        if not 0.001 <= self.settle_s <= 1.0:
            raise ConfigError(
                f"settle_s must be in [0.001, 1] s (>= the delay), got {self.settle_s}"
            )
        if not self.gain_error_max < 0.5:
            raise ConfigError(f"gain_error_max must be in [0, 0.5), got {self.gain_error_max}")
        if self.force_fit not in get_args(ForceFitMethod):
            raise ConfigError(f"force_fit must be 'magnitude' or 'vector', got {self.force_fit!r}")
