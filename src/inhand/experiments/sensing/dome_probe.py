"""``dome-probe``: the s4 optical dome pressed at known elements with known force vectors.

A spherical probe (:mod:`inhand.sim.dome_probe_rig`) is pressed on the centre of each chosen
element with a known force: a normal part ``F_n`` along -n_k plus a shear part ``ratio * F_n``
in the element's tangent plane at several angles from x_K. After the probe settles, the dome's
reading (30 Hz frame, after noise, quantisation and the calibration curves) is compared with the
known force:

- normal force: ``-n_k . sum_j f_j`` (the reconstructed total along the probed element's normal)
  against ``-n_k . F``; RMS per probed element and overall, in N and in % of the element's
  normal range (done criterion <= 5 %).
- shear direction: the angle between the tangential parts of the reconstructed total and of F;
  RMS per element and overall (done criterion <= 10 deg).

Also reported: the transduction alone (each loaded element's reported normal force against its
simulated share of the solver force), and how much of the force the probed element carries.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from inhand.errors import ConfigError
from inhand.experiments.legacy import ExperimentEntry, register
from inhand.experiments.results import ExperimentResult
from inhand.experiments.table import format_table
from inhand.sensors.dome_layout import DomeLayout
from inhand.sensors.optical_dome import OpticalDomeConfig, OpticalDomeSensor
from inhand.sim.dome_probe_rig import (
    DOME_PREFIX,
    PressResult,
    ProbeRig,
    ProbeRigConfig,
    build_probe_rig,
    time_dome_sensor,
)

__all__ = ["DomeProbeConfig", "bench_optical_dome", "probe_metrics", "run_dome_probe"]

FloatArray = NDArray[np.float64]
NAME = "dome-probe"


@dataclass(frozen=True, kw_only=True)
class DomeProbeConfig:
    """The probing campaign.

    Attributes:
        seed: seed of the sensor noise.
        elements: element indices to probe (empty: every element of the layout).
        normal_forces_n: normal force levels, N, each in (0, element normal range).
        shear_ratio: shear magnitude / normal force (below the pad friction 1.0).
        shear_angles_deg: shear directions in the element tangent plane, deg from x_K.
        hold_s: time the full force is held before the reading is taken, s.
        rig: the probe rig.
        normal_error_limit_pct: done criterion on the normal RMS error, % of the range.
        shear_error_limit_deg: done criterion on the shear direction RMS error, deg.
        plots: write the PNG figures (the CLI always does; tests may skip them).
    """

    seed: int = 0
    elements: tuple[int, ...] = ()
    normal_forces_n: tuple[float, ...] = (0.8, 2.0)
    shear_ratio: float = 0.3
    shear_angles_deg: tuple[float, ...] = (0.0, 90.0, 180.0, 270.0)
    hold_s: float = 0.2
    rig: ProbeRigConfig = field(default_factory=ProbeRigConfig)
    normal_error_limit_pct: float = 5.0
    shear_error_limit_deg: float = 10.0
    plots: bool = True

    def __post_init__(self) -> None:
        n_el = DomeLayout(radius_m=self.rig.dome.radius_m).n_elements
        bad = [k for k in self.elements if not 0 <= int(k) < n_el]
        if bad:
            raise ConfigError(f"elements {bad} do not exist; the dome has elements 0..{n_el - 1}")
        if not self.normal_forces_n or not all(
            math.isfinite(f) and 0 < f <= 3.0 for f in self.normal_forces_n
        ):
            raise ConfigError(
                f"normal_forces_n must be forces in (0, 3] N, got {self.normal_forces_n!r}"
            )
        if not (math.isfinite(self.shear_ratio) and 0 < self.shear_ratio <= 0.8):
            raise ConfigError(f"shear_ratio must be in (0, 0.8], got {self.shear_ratio!r}")
        if not self.shear_angles_deg or not all(math.isfinite(a) for a in self.shear_angles_deg):
            raise ConfigError(
                f"shear_angles_deg must be finite angles, got {self.shear_angles_deg!r}"
            )
        if not (math.isfinite(self.hold_s) and 0.1 <= self.hold_s <= 5.0):
            raise ConfigError(f"hold_s must be in [0.1, 5] s, got {self.hold_s!r}")


def _probe_forces(
    layout: DomeLayout, k: int, fn: float, ratio: float, angle_deg: float
) -> FloatArray:
    a = math.radians(angle_deg)
    R = layout.R_SK[k]
    return np.asarray(-fn * R[:, 2] + ratio * fn * (math.cos(a) * R[:, 0] + math.sin(a) * R[:, 1]))


def _angle_deg(a: FloatArray, b: FloatArray) -> float:
    return math.degrees(math.atan2(float(np.linalg.norm(np.cross(a, b))), float(a @ b)))


def probe_metrics(
    layout: DomeLayout, probes: list[tuple[int, PressResult]], normal_range_n: float
) -> dict[str, Any]:
    """Reconstruction errors of a list of (probed element, press) against the known forces."""
    per: dict[int, dict[str, list[float]]] = {}
    e_norm, e_dir, e_el, share, solver_err = [], [], [], [], []
    for k, r in probes:
        n = layout.n_S[k]
        F = r.applied_force_S
        rec = r.reading.element_force_S.sum(axis=0)
        en = float(-(rec @ n) - (-(F @ n)))
        st, sr = F - (F @ n) * n, rec - (rec @ n) * n
        ed = _angle_deg(st, sr)
        e_norm.append(en)
        e_dir.append(ed)
        d = per.setdefault(k, {"normal": [], "dir": []})
        d["normal"].append(en)
        d["dir"].append(ed)
        ideal_fn = -np.einsum("kj,kj->k", r.ideal_element_forces_S, layout.n_S)
        on = ideal_fn > 0.02
        e_el.extend((r.reading.normal_force_n[on] - ideal_fn[on]).tolist())
        share.append(float(ideal_fn[k] / max(ideal_fn.sum(), 1e-12)))
        solver_err.append(float(np.linalg.norm(r.solver_force_S - F)))

    def rms(x: list[float]) -> float:
        return float(np.sqrt(np.mean(np.square(x)))) if x else float("nan")

    per_element = [
        {
            "element": k,
            "ring": int(layout.ring_of[k]),
            "probes": len(v["normal"]),
            "normal_force_rms_error_n": rms(v["normal"]),
            "normal_force_rms_error_pct": 100.0 * rms(v["normal"]) / normal_range_n,
            "shear_direction_rms_error_deg": rms(v["dir"]),
        }
        for k, v in sorted(per.items())
    ]
    worst_n = max(per_element, key=lambda d: d["normal_force_rms_error_n"])
    worst_d = max(per_element, key=lambda d: d["shear_direction_rms_error_deg"])
    return {
        "probes": len(probes),
        "elements_probed": len(per),
        "normal_force_rms_error_n": rms(e_norm),
        "normal_force_rms_error_pct": 100.0 * rms(e_norm) / normal_range_n,
        "normal_force_bias_n": float(np.mean(e_norm)),
        "shear_direction_rms_error_deg": rms(e_dir),
        "shear_direction_max_error_deg": float(np.max(e_dir)),
        "worst_element_normal_rms_error_n": worst_n["normal_force_rms_error_n"],
        "worst_element_normal": worst_n["element"],
        "worst_element_shear_rms_error_deg": worst_d["shear_direction_rms_error_deg"],
        "worst_element_shear": worst_d["element"],
        "element_transduction_rms_error_n": rms(e_el),
        "probed_element_share_mean": float(np.mean(share)),
        "probed_element_share_min": float(np.min(share)),
        "solver_vs_applied_max_n": float(np.max(solver_err)),
        "element_normal_range_n": normal_range_n,
        "per_element": per_element,
    }


LARGE_PROBE_RADIUS_M = 0.01
"""Radius of the large probe of the spread picture, m (wider than the element spacing)."""


def _large_probe_press(
    config: DomeProbeConfig, layout: DomeLayout, rng: np.random.Generator
) -> tuple[int, PressResult]:
    """One press of a large probe (2 N normal, 0.3 shear ratio) on element 1: the spread."""
    rig_cfg = replace(config.rig, probe_radius_m=LARGE_PROBE_RADIUS_M)
    model = build_probe_rig(rig_cfg)
    sensor = OpticalDomeSensor(
        OpticalDomeConfig(name="dome", prefix=DOME_PREFIX, layout=layout), model
    )
    k = 1
    F = _probe_forces(layout, k, 2.0, 0.3, 0.0)
    return k, ProbeRig(model, sensor).press(layout.n_S[k], F, rng, hold_s=config.hold_s)


def _elements(config: DomeProbeConfig, layout: DomeLayout) -> tuple[int, ...]:
    return tuple(int(k) for k in config.elements) or tuple(range(layout.n_elements))


def run_dome_probe(config: DomeProbeConfig, out_dir: Path, show_progress: bool) -> ExperimentResult:
    """Press every (element, force level, shear angle), write results.json and the plots."""
    from inhand.viz.dome import plot_dome_forces, plot_element_map

    rng = np.random.default_rng(config.seed)
    model = build_probe_rig(config.rig)
    layout = DomeLayout(radius_m=config.rig.dome.radius_m)
    sensor = OpticalDomeSensor(
        OpticalDomeConfig(name="dome", prefix=DOME_PREFIX, layout=layout), model
    )
    rig = ProbeRig(model, sensor)
    elements = _elements(config, layout)
    cases = [
        (k, fn, a)
        for k in elements
        for fn in config.normal_forces_n
        for a in config.shear_angles_deg
    ]
    probes: list[tuple[int, PressResult]] = []
    t0 = time.perf_counter()
    for k, fn, a in tqdm(cases, desc=NAME, unit="press", disable=not show_progress, leave=False):
        F = _probe_forces(layout, k, fn, config.shear_ratio, a)
        probes.append((k, rig.press(layout.n_S[k], F, rng, hold_s=config.hold_s)))
    wall = time.perf_counter() - t0
    normal_range = sensor.config.transduction.normal_range_n
    metrics = probe_metrics(layout, probes, normal_range)
    metrics["wall_s"] = wall
    ok_n = metrics["normal_force_rms_error_pct"] <= config.normal_error_limit_pct
    ok_d = metrics["shear_direction_rms_error_deg"] <= config.shear_error_limit_deg
    reasons = []
    if not ok_n:
        reasons.append(
            f"normal RMS error {metrics['normal_force_rms_error_pct']:.2f} % of range > "
            f"{config.normal_error_limit_pct:g} %"
        )
    if not ok_d:
        reasons.append(
            f"shear direction RMS error {metrics['shear_direction_rms_error_deg']:.2f} deg > "
            f"{config.shear_error_limit_deg:g} deg"
        )
    per = metrics["per_element"]
    normal_map = np.full(layout.n_elements, np.nan)
    dir_map = np.full(layout.n_elements, np.nan)
    for d in per:
        normal_map[d["element"]] = d["normal_force_rms_error_n"]
        dir_map[d["element"]] = d["shear_direction_rms_error_deg"]
    artifacts: list[str] = []
    spread_k, spread = _large_probe_press(config, layout, rng)
    fn_spread = spread.reading.normal_force_n
    metrics["large_probe_total_normal_n"] = float(fn_spread.sum())
    metrics["large_probe_max_element_n"] = float(fn_spread.max())
    metrics["large_probe_elements_loaded"] = int(np.count_nonzero(fn_spread))
    metrics["large_probe_total_over_max_element"] = float(
        fn_spread.sum() / max(float(fn_spread.max()), 1e-12)
    )
    if config.plots:
        show_k, show = max(
            probes, key=lambda p: (layout.ring_of[p[0]], -abs(p[1].applied_force_S[0]))
        )
        artifacts += [
            plot_dome_forces(
                layout,
                show.reading.element_force_S,
                out_dir / "dome_forces.png",
                title=f"dome reading, probe on element {show_k}: known force "
                f"{np.array2string(show.applied_force_S, precision=2)} N (S)",
                reference_force_S=show.applied_force_S,
            ).name,
            plot_element_map(
                layout, normal_map, out_dir / "normal_error_map.png",
                label="normal force RMS error [N]", title="per-element normal force RMS error",
            ).name,
            plot_element_map(
                layout, dir_map, out_dir / "shear_direction_error_map.png",
                label="shear direction RMS error [deg]", title="per-element shear direction error",
            ).name,
        ]  # fmt: skip
        artifacts.append(
            plot_dome_forces(
                layout,
                spread.reading.element_force_S,
                out_dir / "dome_spread.png",
                title=f"a {LARGE_PROBE_RADIUS_M * 1e3:g} mm probe on element {spread_k}: "
                f"total normal {fn_spread.sum():.2f} N over {np.count_nonzero(fn_spread)} elements",
                reference_force_S=spread.applied_force_S,
            ).name
        )
    result = ExperimentResult(
        experiment=NAME,
        status="ok" if not reasons else "failed",
        failure_reason="; ".join(reasons),
        seed=config.seed,
        config=config,
        object={"probe": "sphere", "radius_m": config.rig.probe_radius_m},
        metrics=metrics,
        artifacts=artifacts,
    )
    result.write(out_dir)
    rows = [[k, v] for k, v in metrics.items() if k != "per_element"]
    print(f"{NAME}: {len(probes)} presses on {len(elements)} elements, seed {config.seed}")
    print(format_table(["metric", "value"], rows))
    print(f"status: {result.status}" + (f" ({result.failure_reason})" if reasons else ""))
    print(
        f"wrote {out_dir / 'results.json'}" + (f" and {', '.join(artifacts)}" if artifacts else "")
    )
    return result


def bench_optical_dome() -> dict[str, float]:
    """Cost of the dome sensor per physics step and per 30 Hz frame beside the bare step (us)."""
    model = build_probe_rig(ProbeRigConfig())
    sensor = OpticalDomeSensor(OpticalDomeConfig(name="dome", prefix=DOME_PREFIX), model)
    return time_dome_sensor(ProbeRig(model, sensor), np.random.default_rng(0))


def _floats(text: str, what: str) -> tuple[float, ...]:
    try:
        return tuple(float(v) for v in text.split(","))
    except ValueError:
        raise ConfigError(f"{what} {text!r} is not a comma-separated list of numbers") from None


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=int, default=0, help="seed of the sensor noise")
    p.add_argument("--out", default="out/dome-probe", help="output folder")
    p.add_argument("--elements", default="all", help="element indices K1,K2,... or 'all'")
    p.add_argument("--normal", default="0.8,2.0", help="normal force levels, N (in (0, 3])")
    p.add_argument("--shear-ratio", type=float, default=0.3, help="shear / normal, (0, 0.8]")
    p.add_argument("--angles", default="0,90,180,270", help="shear angles from x_K, deg")
    p.add_argument("--hold", type=float, default=0.2, help="hold time per press, s")


def _from_args(args: argparse.Namespace) -> DomeProbeConfig:
    if args.elements.strip().lower() == "all":
        elements: tuple[int, ...] = ()
    else:
        try:
            elements = tuple(int(v) for v in args.elements.split(","))
        except ValueError:
            raise ConfigError(
                f"--elements {args.elements!r} must be 'all' or integers K1,K2,..."
            ) from None
    return DomeProbeConfig(
        seed=args.seed,
        elements=elements,
        normal_forces_n=_floats(args.normal, "--normal"),
        shear_ratio=args.shear_ratio,
        shear_angles_deg=_floats(args.angles, "--angles"),
        hold_s=args.hold,
    )


register(
    ExperimentEntry(
        name=NAME,
        summary="s4: optical 3-axis dome pressed at known elements with known forces",
        add_arguments=_add_arguments,
        from_args=_from_args,
        run=run_dome_probe,
        default_config=DomeProbeConfig,
    )
)
