"""``tactile-probe``: s2 Fig. 3 in simulation, sub-taxel contact position from a tactile array.

A 2 mm diameter probe presses with a known force on a 16 x 16 pad (5 mm pitch) and moves in
small steps from one taxel centre to the adjacent one. At every step the contact blob's centre
of gravity (s2 Eq. 1) is compared with the solver's contact point, for the foam spreading model
(default) and without spreading, on the same simulation. The images' sums are compared with the
solver's normal force on the pad: ``force_sum_error_pct`` is the RMS over the steps of the
relative error (like the centroid's), ``force_sum_max_error_pct`` the worst step.

Done criteria (the issue): ``cog_rms_error_mm`` <= 0.5 mm (s2 reports about 0.5 mm) and
``force_sum_error_pct`` <= 5 %.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import mujoco
import numpy as np
from tqdm import tqdm

from inhand.errors import ConfigError
from inhand.estimation.contact_blob import estimate_contact_blob
from inhand.experiments.legacy import ExperimentEntry, register
from inhand.experiments.results import ExperimentResult
from inhand.experiments.table import format_table
from inhand.sensors.readings import TactileImage
from inhand.sensors.tactile_array import TactileArrayConfig, TactileArraySensor
from inhand.sim.probe import PAD_NAME, ProbeRig, ProbeRigConfig, build_probe_rig
from inhand.viz.tactile import plot_probe_errors, plot_probe_positions, plot_tactile_heatmaps

__all__ = ["TactileProbeConfig", "bench_tactile_array", "run_tactile_probe"]

EXPERIMENT = "tactile-probe"
COG_DONE_MM = 0.5
FORCE_DONE_PCT = 5.0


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


def _taxel_centre(config: TactileProbeConfig, row: int, col: int) -> tuple[float, float]:
    p = config.rig.pitch_m
    return ((col - (config.rig.cols - 1) / 2) * p, (row - (config.rig.rows - 1) / 2) * p)


def run_tactile_probe(
    config: TactileProbeConfig, out_dir: Path, show_progress: bool = False
) -> ExperimentResult:
    """Run the probe sweep, write ``results.json`` and the plots into ``out_dir``."""
    model = build_probe_rig(config.rig)
    rig = ProbeRig(model)
    variants = {
        "foam spreading": config.sensor,
        "no spreading": replace(config.sensor, spreading_width_taxels=0.0),
    }
    sensors = {k: TactileArraySensor(c, model) for k, c in variants.items()}
    rng = np.random.default_rng(config.seed)
    latest: dict[str, TactileImage] = {}

    def on_step(data: mujoco.MjData) -> None:
        for key, s in sensors.items():
            latest[key] = s.read(data, rng)

    x0, y0 = _taxel_centre(config, *config.start_taxel)
    dx = config.rig.pitch_m / config.steps
    rig.place(x0, y0)
    true_P = np.zeros((config.steps + 1, 2))
    cog_P = {k: np.full((config.steps + 1, 2), np.nan) for k in sensors}
    image_sum = {k: np.zeros(config.steps + 1) for k in sensors}
    ideal_sum = np.zeros(config.steps + 1)
    solver_n = np.zeros(config.steps + 1)
    kept: list[tuple[int, TactileImage, TactileImage]] = []
    shown = {0, config.steps // 4, config.steps // 2, config.steps}
    failure = ""
    for k in tqdm(range(config.steps + 1), disable=not show_progress, leave=False, unit="step"):
        rig.press(x0 + k * dx, y0, config.force_n, config.settle_steps, on_step)
        p = rig.contact_point_P()
        if p is None:
            failure = f"the probe lost contact at step {k}"
            break
        true_P[k] = p[:2]
        s0 = sensors["foam spreading"]
        solver_n[k] = s0.normal_force_n(rig.data)
        ideal_sum[k] = float(s0.ideal_force_n(rig.data).sum())
        for key in sensors:
            img = latest[key]
            image_sum[key][k] = float(img.force_n.sum())
            blob = estimate_contact_blob(img, threshold_n=config.blob_threshold_n)
            if blob.valid:
                cog_P[key][k] = blob.centroid_P
        if k in shown:
            kept.append((k, latest["foam spreading"], latest["no spreading"]))

    metrics: dict[str, float] = {}
    if not failure:
        for key, tag in (("foam spreading", ""), ("no spreading", "_no_spreading")):
            err = np.linalg.norm(cog_P[key] - true_P, axis=1)
            if np.any(np.isnan(err)):
                failure = f"{key}: no contact blob at {int(np.isnan(err).sum())} steps"
                err = np.nan_to_num(err, nan=config.rig.pitch_m)
            metrics[f"cog_rms_error_mm{tag}"] = float(np.sqrt(np.mean(err**2)) * 1e3)
            metrics[f"cog_max_error_mm{tag}"] = float(np.max(err) * 1e3)
            rel = np.abs(image_sum[key] - solver_n) / solver_n * 100.0
            metrics[f"force_sum_error_pct{tag}"] = float(np.sqrt(np.mean(rel**2)))
            metrics[f"force_sum_max_error_pct{tag}"] = float(np.max(rel))
        metrics["ideal_force_sum_error_pct"] = float(
            np.max(np.abs(ideal_sum - solver_n) / solver_n) * 100.0
        )
        metrics["solver_normal_force_mean_n"] = float(np.mean(solver_n))
        metrics["probe_step_mm"] = dx * 1e3
        if not failure:
            if metrics["cog_rms_error_mm"] > COG_DONE_MM:
                failure = f"cog_rms_error_mm {metrics['cog_rms_error_mm']:.3f} > {COG_DONE_MM}"
            elif metrics["force_sum_error_pct"] > FORCE_DONE_PCT:
                failure = (
                    f"force_sum_error_pct {metrics['force_sum_error_pct']:.2f} > {FORCE_DONE_PCT}"
                )

    artifacts: list[str] = []
    if kept and not np.all(np.isnan(cog_P["foam spreading"])):
        n = len(kept) if not failure else min(len(kept), 4)
        true_mm = true_P[:, 0] * 1e3
        computed = {k: v[:, 0] * 1e3 for k, v in cog_P.items()}
        plot_probe_positions(
            true_mm,
            computed,
            [x0 * 1e3, (x0 + config.rig.pitch_m) * 1e3],
            out_dir / "probe_positions.png",
        )
        errors = {k: (v[:, 0] - true_P[:, 0]) * 1e3 for k, v in cog_P.items()}
        plot_probe_errors(
            np.arange(config.steps + 1, dtype=float), errors, out_dir / "probe_errors.png"
        )
        imgs = [im.force_n for _, im, _ in kept[:n]] + [kept[n // 2][2].force_n]
        titles = [f"step {k} (foam)" for k, _, _ in kept[:n]] + [f"step {kept[n // 2][0]} (none)"]
        marks = [
            [(true_P[k, 0], true_P[k, 1], "true"), (*cog_P["foam spreading"][k], "cog")]
            for k, _, _ in kept[:n]
        ] + [[(true_P[kept[n // 2][0], 0], true_P[kept[n // 2][0], 1], "true")]]
        plot_tactile_heatmaps(
            imgs, titles, config.rig.pitch_m, out_dir / "tactile_heatmaps.png", marks_P=marks
        )
        artifacts = ["probe_positions.png", "probe_errors.png", "tactile_heatmaps.png"]
    result = ExperimentResult(
        experiment=EXPERIMENT,
        status="failed" if failure else "ok",
        failure_reason=failure,
        seed=config.seed,
        config=config,
        object={"probe_radius_m": config.rig.probe_radius_m, "force_n": config.force_n},
        metrics=metrics,
        artifacts=artifacts,
    )
    result.write(out_dir)
    print(f"{EXPERIMENT}: {config.steps} steps of {dx * 1e3:.3f} mm at {config.force_n:g} N")
    if metrics:
        print(format_table(["metric", "value"], [[k, v] for k, v in metrics.items()]))
    print(f"status: {result.status}" + (f" ({failure})" if failure else ""))
    print(
        f"wrote {out_dir / 'results.json'}" + (f" and {', '.join(artifacts)}" if artifacts else "")
    )
    return result


def bench_tactile_array(n_steps: int = 2000) -> dict[str, float]:
    """Cost per physics step (us) of the tactile array beside the bare step of the same model.

    The probe presses 1 N on the pad (in contact, where the sensor costs; zero without
    contact). For skins of 1 and 4 vertices per taxel per axis: ``bare``: MuJoCo sensors
    disabled; ``mujoco``: with MuJoCo's tactile depths; ``read``: plus this sensor's Python
    ``read`` every step (rate = physics rate, so every step takes a sample).
    """
    out: dict[str, float] = {}
    for os_ in (1, 4):
        rig_cfg = ProbeRigConfig(oversample=os_)
        model = build_probe_rig(rig_cfg)
        rig = ProbeRig(model)
        rig.place(0.0025, 0.0025)
        rig.press(0.0025, 0.0025, 1.0, 100)
        physics_hz = 1.0 / float(model.opt.timestep)  # a sample on every step
        sensor = TactileArraySensor(
            TactileArrayConfig(name=PAD_NAME, delay_s=0.0, rate_hz=physics_hz), model
        )
        rng = np.random.default_rng(0)
        flags = int(model.opt.disableflags)
        timings: dict[str, float] = {}
        try:
            for label in ("bare", "mujoco", "read"):
                model.opt.disableflags = flags | (
                    int(mujoco.mjtDisableBit.mjDSBL_SENSOR) if label == "bare" else 0
                )
                cb = (lambda d, s=sensor, g=rng: s.read(d, g)) if label == "read" else None
                t0 = time.perf_counter()
                rig.press(0.0025, 0.0025, 1.0, n_steps, cb)
                timings[label] = (time.perf_counter() - t0) / n_steps * 1e6
        finally:
            model.opt.disableflags = flags
        for label, us in timings.items():
            out[f"step_{label}_os{os_}_us"] = us
        out[f"vertices_os{os_}"] = float(rig_cfg.rows * rig_cfg.cols * os_**2)
    return out


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--steps", type=int, default=20, help="steps between the two taxels (20)")
    p.add_argument(
        "--force", type=float, default=1.0, help="probe force, N, in [0.05, 2] (default 1)"
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the sensor noise")
    p.add_argument("--out", default="out/tactile-probe", help="output folder")


def _from_args(args: argparse.Namespace) -> TactileProbeConfig:
    return TactileProbeConfig(steps=args.steps, force_n=args.force, seed=args.seed)


register(
    ExperimentEntry(
        name=EXPERIMENT,
        summary="s2 Fig. 3: 2 mm probe moved between two taxels, blob cog vs true contact",
        add_arguments=_add_arguments,
        from_args=_from_args,
        run=run_tactile_probe,
        default_config=TactileProbeConfig,
    )
)
