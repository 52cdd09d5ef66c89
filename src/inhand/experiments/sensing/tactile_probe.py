"""``tactile-probe``: s2 Fig. 3 in simulation, sub-taxel contact position from a tactile array.

A 2 mm diameter probe presses with a known force on a 16 x 16 pad (5 mm pitch) and moves in
small steps from one taxel centre to the adjacent one. At every step the contact blob's centre
of gravity (s2 Eq. 1) is compared with the solver's contact point, for the foam spreading model
(default) and without spreading, on the same simulation. The images' sums are compared with the
solver's normal force on the pad: ``force_sum_error_pct`` is the RMS over the steps of the
relative error (like the centroid's), ``force_sum_max_error_pct`` the worst step.

Criteria: ``cog_rms_error_mm`` <= 0.5 mm (s2 Fig. 3: "a spatial accuracy of ca. 0.5mm") and
``force_sum_error_pct`` <= 5 % (the sensing issue's bar).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any, ClassVar

import mujoco
import numpy as np
from numpy.typing import NDArray

from inhand.errors import ConfigError
from inhand.estimation.contact_blob import estimate_contact_blob
from inhand.experiments.criteria import Criterion, at_most
from inhand.experiments.registry import register
from inhand.experiments.skeleton import Experiment, Outcome, RunContext
from inhand.sensors.readings import TactileImage
from inhand.sensors.tactile_array import TactileArrayConfig, TactileArraySensor
from inhand.sim.probe import PAD_NAME, ProbeRig, ProbeRigConfig, build_probe_rig

__all__ = [
    "COG_DONE_MM",
    "FORCE_DONE_PCT",
    "SweepRecord",
    "TactileProbeConfig",
    "TactileProbeExperiment",
    "sweep",
    "sweep_metrics",
]

FloatArray = NDArray[np.float64]
EXPERIMENT = "tactile-probe"
COG_DONE_MM = 0.5
"""Centroid RMS error bar, mm (s2 Fig. 3: ca. 0.5 mm with 5 mm taxels)."""
FORCE_DONE_PCT = 5.0
"""Image-sum vs solver normal force RMS error bar, % (the sensing issue)."""

_VARIANTS = (("foam spreading", ""), ("no spreading", "_no_spreading"))
"""The two tactile models compared: (name, metric suffix)."""


@dataclass(frozen=True, kw_only=True)
class TactileProbeConfig:
    """The probe experiment.

    Attributes:
        seed: seed of the sensor noise.
        steps: probe steps from one taxel centre to the next (20: 0.25 mm steps on 5 mm).
        force_n: probe force, N.
        settle_steps: physics steps the probe is held at each position before the image is
            taken (100 at 1 ms: 0.1 s).
        start_taxel: (row, col) of the taxel the probe starts on; it moves towards col + 1.
        blob_threshold_n: binarisation threshold of the blob estimator, N.
        rig: the probe rig.
        sensor: the tactile array's configuration (its name is the rig's pad).
    """

    seed: int = 0
    steps: int = 20
    force_n: float = 1.0
    settle_steps: int = 100
    start_taxel: tuple[int, int] = (8, 8)
    blob_threshold_n: float = 0.01
    rig: ProbeRigConfig = field(default_factory=ProbeRigConfig)
    sensor: TactileArrayConfig = field(default_factory=lambda: TactileArrayConfig(name=PAD_NAME))

    def __post_init__(self) -> None:
        if not 1 <= self.steps <= 500:
            raise ConfigError(f"steps must be in [1, 500], got {self.steps}")
        if not (math.isfinite(self.force_n) and 0.05 <= self.force_n <= 2.0):
            raise ConfigError(
                f"force_n must be in [0.05, 2] N (the soft pad lets the 1 mm tip sink through "
                f"above ~2 N), got {self.force_n}"
            )
        if self.settle_steps < 10:
            raise ConfigError(f"settle_steps must be >= 10, got {self.settle_steps}")
        r, c = self.start_taxel
        if not (0 <= r < self.rig.rows and 0 <= c < self.rig.cols - 1):
            raise ConfigError(
                f"start_taxel {self.start_taxel} must be a taxel with a right neighbour on the "
                f"{self.rig.rows} x {self.rig.cols} pad"
            )
        if self.sensor.name != PAD_NAME:
            raise ConfigError(f"sensor.name must be the rig's pad {PAD_NAME!r}")
        if not (math.isfinite(self.blob_threshold_n) and self.blob_threshold_n >= 0):
            raise ConfigError(f"blob_threshold_n must be >= 0 N, got {self.blob_threshold_n}")

    @property
    def step_m(self) -> float:
        """Probe step, m."""
        return self.rig.pitch_m / self.steps

    def start_P(self) -> tuple[float, float]:
        """Centre of the start taxel in the pad frame, m."""
        row, col = self.start_taxel
        p = self.rig.pitch_m
        return ((col - (self.rig.cols - 1) / 2) * p, (row - (self.rig.rows - 1) / 2) * p)


@dataclass
class SweepRecord:
    """What one sweep recorded, per step k = 0..steps (filled up to where it stopped).

    Attributes:
        true_P: solver contact point in the pad frame, (steps + 1, 2), m.
        cog_P: blob centroid per model variant, (steps + 1, 2), m (NaN: no blob).
        image_sum_n: sum of each variant's image, (steps + 1,), N.
        ideal_sum_n: sum of the image before noise and spreading, (steps + 1,), N.
        solver_n: the solver's normal force on the pad, (steps + 1,), N.
        shown: (step, foam image, no-spreading image) at the steps the heat maps show.
        failure: why the sweep stopped early ("" when it completed).
    """

    true_P: FloatArray
    cog_P: dict[str, FloatArray]
    image_sum_n: dict[str, FloatArray]
    ideal_sum_n: FloatArray
    solver_n: FloatArray
    shown: list[tuple[int, TactileImage, TactileImage]] = field(default_factory=list)
    failure: str = ""

    @classmethod
    def empty(cls, n: int) -> SweepRecord:
        """A record of ``n`` steps, nothing measured yet."""
        names = [name for name, _ in _VARIANTS]
        return cls(
            true_P=np.zeros((n, 2)),
            cog_P={k: np.full((n, 2), np.nan) for k in names},
            image_sum_n={k: np.zeros(n) for k in names},
            ideal_sum_n=np.zeros(n),
            solver_n=np.zeros(n),
        )


def _sensors(config: TactileProbeConfig, model: mujoco.MjModel) -> dict[str, TactileArraySensor]:
    variants = {
        "foam spreading": config.sensor,
        "no spreading": replace(config.sensor, spreading_width_taxels=0.0),
    }
    return {k: TactileArraySensor(c, model) for k, c in variants.items()}


def sweep(config: TactileProbeConfig, on_step: Callable[[int], None] | None = None) -> SweepRecord:
    """Press the probe at every step between the two taxels; ``on_step(k)`` after step k."""
    model = build_probe_rig(config.rig)
    rig = ProbeRig(model)
    sensors = _sensors(config, model)
    rng = np.random.default_rng(config.seed)
    latest: dict[str, TactileImage] = {}

    def read(data: mujoco.MjData) -> None:
        for key, s in sensors.items():
            latest[key] = s.read(data, rng)

    x0, y0 = config.start_P()
    rig.place(x0, y0)
    rec = SweepRecord.empty(config.steps + 1)
    shown = {0, config.steps // 4, config.steps // 2, config.steps}
    foam = sensors["foam spreading"]
    for k in range(config.steps + 1):
        rig.press(x0 + k * config.step_m, y0, config.force_n, config.settle_steps, read)
        p = rig.contact_point_P()
        if p is None:
            rec.failure = f"the probe lost contact at step {k}"
            break
        rec.true_P[k] = p[:2]
        rec.solver_n[k] = foam.normal_force_n(rig.data)
        rec.ideal_sum_n[k] = float(foam.ideal_force_n(rig.data).sum())
        for key in sensors:
            img = latest[key]
            rec.image_sum_n[key][k] = float(img.force_n.sum())
            blob = estimate_contact_blob(img, threshold_n=config.blob_threshold_n)
            if blob.valid:
                rec.cog_P[key][k] = blob.centroid_P
        if k in shown:
            rec.shown.append((k, latest["foam spreading"], latest["no spreading"]))
        if on_step is not None:
            on_step(k)
    return rec


def sweep_metrics(config: TactileProbeConfig, rec: SweepRecord) -> tuple[dict[str, float], str]:
    """Centroid and force-sum errors of a completed sweep: (metrics, failure reason)."""
    metrics: dict[str, float] = {}
    failure = ""
    solver_n = rec.solver_n
    for key, tag in _VARIANTS:
        err = np.linalg.norm(rec.cog_P[key] - rec.true_P, axis=1)
        if np.any(np.isnan(err)):
            failure = f"{key}: no contact blob at {int(np.isnan(err).sum())} steps"
            err = np.nan_to_num(err, nan=config.rig.pitch_m)
        metrics[f"cog_rms_error_mm{tag}"] = float(np.sqrt(np.mean(err**2)) * 1e3)
        metrics[f"cog_max_error_mm{tag}"] = float(np.max(err) * 1e3)
        rel = np.abs(rec.image_sum_n[key] - solver_n) / solver_n * 100.0
        metrics[f"force_sum_error_pct{tag}"] = float(np.sqrt(np.mean(rel**2)))
        metrics[f"force_sum_max_error_pct{tag}"] = float(np.max(rel))
    metrics["ideal_force_sum_error_pct"] = float(
        np.max(np.abs(rec.ideal_sum_n - solver_n) / solver_n) * 100.0
    )
    metrics["solver_normal_force_mean_n"] = float(np.mean(solver_n))
    metrics["probe_step_mm"] = config.step_m * 1e3
    return metrics, failure


def probe_errors_mm(rec: SweepRecord) -> dict[str, np.ndarray]:
    """Per variant, the computed contact (cog) minus the true one along x_P at each step, mm
    (what ``probe_errors.png`` draws: positive when the cog lies ahead of the probe)."""
    return {k: (v[:, 0] - rec.true_P[:, 0]) * 1e3 for k, v in rec.cog_P.items()}


def _run_title(config: TactileProbeConfig) -> str:
    return (
        f"{EXPERIMENT}: {2e3 * config.rig.probe_radius_m:g} mm probe at {config.force_n:g} N, "
        f"{config.steps} steps of {config.step_m * 1e3:.3g} mm, taxel pitch "
        f"{config.rig.pitch_m * 1e3:g} mm, seed {config.seed}"
    )


def plot_sweep(config: TactileProbeConfig, rec: SweepRecord, out_dir: Path) -> list[str]:
    """Positions, errors and heat maps of a sweep (none when no blob was ever found)."""
    from inhand.viz.tactile import plot_probe_errors, plot_probe_positions, plot_tactile_heatmaps

    shown = rec.shown
    if not shown or np.all(np.isnan(rec.cog_P["foam spreading"])):
        return []
    x0 = config.start_P()[0]
    true_P = rec.true_P
    title = _run_title(config)
    plot_probe_positions(
        true_P[:, 0] * 1e3,
        {k: v[:, 0] * 1e3 for k, v in rec.cog_P.items()},
        [x0 * 1e3, (x0 + config.rig.pitch_m) * 1e3],
        out_dir / "probe_positions.png",
        title=title,
    )
    plot_probe_errors(
        np.arange(config.steps + 1, dtype=float),
        probe_errors_mm(rec),
        out_dir / "probe_errors.png",
        step_mm=config.step_m * 1e3,
        title=title,
    )
    mid = shown[len(shown) // 2]
    imgs = [im.force_n for _, im, _ in shown] + [mid[2].force_n]
    titles = [f"step {k}: foam spreading" for k, _, _ in shown] + [f"step {mid[0]}: no spreading"]
    marks = [
        [(true_P[k, 0], true_P[k, 1], "true"), (*rec.cog_P["foam spreading"][k], "cog")]
        for k, _, _ in shown
    ] + [[(true_P[mid[0], 0], true_P[mid[0], 1], "true")]]
    plot_tactile_heatmaps(
        imgs, titles, config.rig.pitch_m, out_dir / "tactile_heatmaps.png", marks_P=marks,
        title=f"{title}; panels: the pad's taxel forces at a probe step, with the foam layer's "
        "spreading and without",
    )  # fmt: skip
    return ["probe_positions.png", "probe_errors.png", "tactile_heatmaps.png"]


class TactileProbeExperiment(Experiment[TactileProbeConfig]):
    """s2 Fig. 3: a 2 mm probe moved between two taxels, blob centroid vs the true contact."""

    name = EXPERIMENT
    summary = "s2 Fig. 3: 2 mm probe moved between two taxels, blob cog vs true contact"
    metric_descriptions: ClassVar[Mapping[str, str]] = MappingProxyType(
        {
            "cog_rms_error_mm": "blob centre of gravity against the true contact (judged)",
            "cog_max_error_mm": "the largest such error over the steps",
            "force_sum_error_pct": "image sum against the solver's normal force, RMS (judged)",
            "force_sum_max_error_pct": "the largest such error over the steps",
            "cog_rms_error_mm_no_spreading": "the same without the foam's spreading",
            "force_sum_error_pct_no_spreading": "the same without the foam's spreading",
            "ideal_force_sum_error_pct": "noise-free image sum against the solver (a check)",
            "solver_normal_force_mean_n": "the probe's mean normal force on the pad",
            "probe_step_mm": "how far the probe moved between readings",
        }
    )

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument("--steps", type=int, default=20, help="steps between the two taxels (20)")
        p.add_argument(
            "--force", type=float, default=1.0, help="probe force, N, in [0.05, 2] (default 1)"
        )

    def config_from_args(self, args: argparse.Namespace) -> TactileProbeConfig:
        return TactileProbeConfig(steps=args.steps, force_n=args.force, seed=args.seed)

    def default_config(self) -> TactileProbeConfig:
        return TactileProbeConfig()

    def fast_config(self) -> TactileProbeConfig:
        return TactileProbeConfig(steps=4)

    def run(self, config: TactileProbeConfig, ctx: RunContext) -> Outcome:
        obj = {"probe_radius_m": config.rig.probe_radius_m, "force_n": config.force_n}
        done: dict[str, Any] = {"steps_done": 0, "steps": config.steps + 1}
        ctx.keep(Outcome(metrics=done, object=obj))  # partial: how far the sweep got
        update = ctx.progress(config.steps + 1, "step")

        def on_step(k: int) -> None:
            done["steps_done"] = k + 1
            update(1)

        rec = sweep(config, on_step)
        if rec.failure:
            return Outcome(metrics=done, failure_reason=rec.failure, object=obj, data=rec)
        metrics, failure = sweep_metrics(config, rec)
        return Outcome(metrics=metrics, failure_reason=failure, object=obj, data=rec)

    def criteria(self, config: TactileProbeConfig, outcome: Outcome) -> list[Criterion]:
        m = outcome.metrics
        return [
            at_most(
                "cog_rms_error_mm",
                m.get("cog_rms_error_mm"),
                COG_DONE_MM,
                "s2 Fig. 3: 'a spatial accuracy of ca. 0.5mm' with 5 mm taxels",
            ),
            at_most(
                "force_sum_error_pct",
                m.get("force_sum_error_pct"),
                FORCE_DONE_PCT,
                "the sensing issue: the image sums to the solver's normal force within 5 % (RMS)",
            ),
        ]

    def plots(self, config: TactileProbeConfig, outcome: Outcome, out_dir: Path) -> list[str]:
        if not isinstance(outcome.data, SweepRecord):
            return []
        return plot_sweep(config, outcome.data, out_dir)

    def headline(self, config: TactileProbeConfig) -> str:
        return (
            f"{EXPERIMENT}: {config.steps} steps of {config.step_m * 1e3:.3f} mm at "
            f"{config.force_n:g} N, seed {config.seed}"
        )


register(TactileProbeExperiment())
