"""``dome-probe``: the s4 optical dome pressed at known elements with known force vectors.

A spherical probe (:mod:`inhand.sim.dome_probe_rig`) is pressed on the centre of each chosen
element with a known force: a normal part ``F_n`` along -n_k plus a shear part ``ratio * F_n``
in the element's tangent plane at several angles from x_K. After the probe settles, the dome's
reading (30 Hz frame, after noise, quantisation and the calibration curves) is compared with the
known force (:mod:`.dome_metrics`). A last press with a 10 mm probe shows how a contact spreads
over several elements.

Criteria (the sensing issue; s4 prints no accuracy figure for its dome): normal force RMS error
<= 5 % of the element's normal range, shear direction RMS error <= 10 deg.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from inhand.errors import ConfigError
from inhand.experiments.criteria import Criterion, at_most
from inhand.experiments.registry import register
from inhand.experiments.skeleton import Experiment, Outcome, RunContext
from inhand.sensors.dome_layout import DomeLayout
from inhand.sensors.optical_dome import OpticalDomeConfig, OpticalDomeSensor
from inhand.sim.dome_probe_rig import (
    DOME_PREFIX,
    PressResult,
    ProbeRig,
    ProbeRigConfig,
    build_probe_rig,
)

from .dome_metrics import METRIC_MEANINGS, probe_force_S, probe_metrics, spread_metrics

__all__ = [
    "LARGE_PROBE_RADIUS_M",
    "DomeCampaign",
    "DomeProbeConfig",
    "DomeProbeExperiment",
    "probe_metrics",
]

NAME = "dome-probe"
LARGE_PROBE_RADIUS_M = 0.01
"""Radius of the large probe of the spread picture, m (wider than the element spacing)."""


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
        normal_error_limit_pct: criterion on the normal RMS error, % of the range.
        shear_error_limit_deg: criterion on the shear direction RMS error, deg.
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

    def layout(self) -> DomeLayout:
        """The dome's element layout."""
        return DomeLayout(radius_m=self.rig.dome.radius_m)

    def cases(self) -> list[tuple[int, float, float]]:
        """Every press: (element, normal force N, shear angle deg), in run order."""
        elements = tuple(int(k) for k in self.elements) or tuple(range(self.layout().n_elements))
        return [
            (k, fn, a)
            for k in elements
            for fn in self.normal_forces_n
            for a in self.shear_angles_deg
        ]


@dataclass
class DomeCampaign:
    """What a campaign recorded: the layout, every (element, press), the large-probe press."""

    layout: DomeLayout
    probes: list[tuple[int, PressResult]]
    spread: tuple[int, PressResult]


def _rig(config: DomeProbeConfig, layout: DomeLayout, probe_radius_m: float | None) -> ProbeRig:
    rig_cfg = (
        config.rig if probe_radius_m is None else replace(config.rig, probe_radius_m=probe_radius_m)
    )
    model = build_probe_rig(rig_cfg)
    sensor = OpticalDomeSensor(
        OpticalDomeConfig(name="dome", prefix=DOME_PREFIX, layout=layout), model
    )
    return ProbeRig(model, sensor)


def _large_probe_press(
    config: DomeProbeConfig, layout: DomeLayout, rng: np.random.Generator
) -> tuple[int, PressResult]:
    """One press of a large probe (2 N normal, 0.3 shear ratio) on element 1: the spread."""
    rig = _rig(config, layout, LARGE_PROBE_RADIUS_M)
    k = 1
    F = probe_force_S(layout, k, 2.0, 0.3, 0.0)
    return k, rig.press(layout.n_S[k], F, rng, hold_s=config.hold_s)


def plot_campaign(
    config: DomeProbeConfig, campaign: DomeCampaign, metrics: dict[str, Any], out_dir: Path
) -> list[str]:
    """The dome reading of one press, the per-element error maps and the large-probe spread."""
    from inhand.viz.dome import plot_dome_forces, plot_element_map

    layout, probes = campaign.layout, campaign.probes
    normal_map = np.full(layout.n_elements, np.nan)
    dir_map = np.full(layout.n_elements, np.nan)
    for d in metrics["per_element"]:
        normal_map[d["element"]] = d["normal_force_rms_error_n"]
        dir_map[d["element"]] = d["shear_direction_rms_error_deg"]
    show_k, show = max(probes, key=lambda p: (layout.ring_of[p[0]], -abs(p[1].applied_force_S[0])))
    spread_k, spread = campaign.spread
    fn_spread = spread.reading.normal_force_n
    run = f"{NAME}: s4 optical three-axis dome, {len(config.cases())} presses, seed {config.seed}"
    return [
        plot_dome_forces(
            layout, show.reading.element_force_S, out_dir / "dome_forces.png",
            title=f"{run}\nreading of one press, probe on element {show_k}: known force "
            f"{np.array2string(show.applied_force_S, precision=2)} N (S)",
            reference_force_S=show.applied_force_S,
        ).name,
        plot_element_map(
            layout, normal_map, out_dir / "normal_error_map.png",
            label="normal force RMS error [N]",
            title=f"{run}\nper-element normal force RMS error (grey: not pressed)",
        ).name,
        plot_element_map(
            layout, dir_map, out_dir / "shear_direction_error_map.png",
            label="shear direction RMS error [deg]",
            title=f"{run}\nper-element shear direction RMS error (grey: not pressed)",
        ).name,
        plot_dome_forces(
            layout, spread.reading.element_force_S, out_dir / "dome_spread.png",
            title=f"{run}\na {LARGE_PROBE_RADIUS_M * 1e3:g} mm probe on element {spread_k}: "
            f"total normal {fn_spread.sum():.2f} N over {np.count_nonzero(fn_spread)} elements",
            reference_force_S=spread.applied_force_S,
        ).name,
    ]  # fmt: skip


def _floats(text: str, what: str) -> tuple[float, ...]:
    try:
        return tuple(float(v) for v in text.split(","))
    except ValueError:
        raise ConfigError(f"{what} {text!r} is not a comma-separated list of numbers") from None


def _elements(text: str) -> tuple[int, ...]:
    if text.strip().lower() == "all":
        return ()
    try:
        return tuple(int(v) for v in text.split(","))
    except ValueError:
        raise ConfigError(f"--elements {text!r} must be 'all' or integers K1,K2,...") from None


class DomeProbeExperiment(Experiment[DomeProbeConfig]):
    """s4: every (element, normal force, shear angle) pressed with a known force, then read."""

    name = NAME
    summary = "s4: optical 3-axis dome pressed at known elements with known forces"
    metric_descriptions: ClassVar[Mapping[str, str]] = METRIC_MEANINGS

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument("--elements", default="all", help="element indices K1,K2,... or 'all'")
        p.add_argument("--normal", default="0.8,2.0", help="normal force levels, N (in (0, 3])")
        p.add_argument("--shear-ratio", type=float, default=0.3, help="shear / normal, (0, 0.8]")
        p.add_argument("--angles", default="0,90,180,270", help="shear angles from x_K, deg")
        p.add_argument("--hold", type=float, default=0.2, help="hold time per press, s")

    def config_from_args(self, args: argparse.Namespace) -> DomeProbeConfig:
        return DomeProbeConfig(
            seed=args.seed,
            elements=_elements(args.elements),
            normal_forces_n=_floats(args.normal, "--normal"),
            shear_ratio=args.shear_ratio,
            shear_angles_deg=_floats(args.angles, "--angles"),
            hold_s=args.hold,
        )

    def default_config(self) -> DomeProbeConfig:
        return DomeProbeConfig()

    def fast_config(self) -> DomeProbeConfig:
        return DomeProbeConfig(
            elements=(0, 9, 30), normal_forces_n=(1.5,), shear_angles_deg=(0.0, 135.0)
        )

    def run(self, config: DomeProbeConfig, ctx: RunContext) -> Outcome:
        rng = np.random.default_rng(config.seed)
        layout = config.layout()
        rig = _rig(config, layout, None)
        cases = config.cases()
        obj = {"probe": "sphere", "radius_m": config.rig.probe_radius_m}
        done: dict[str, Any] = {"presses_done": 0, "presses": len(cases)}
        ctx.keep(Outcome(metrics=done, object=obj))  # partial: how far the campaign got
        update = ctx.progress(len(cases), "press")
        probes: list[tuple[int, PressResult]] = []
        t0 = time.perf_counter()
        for k, fn, a in cases:
            F = probe_force_S(layout, k, fn, config.shear_ratio, a)
            probes.append((k, rig.press(layout.n_S[k], F, rng, hold_s=config.hold_s)))
            done["presses_done"] = len(probes)
            update(1)
        wall = time.perf_counter() - t0
        metrics = probe_metrics(layout, probes, rig.sensor.config.transduction.normal_range_n)
        metrics["wall_s"] = wall
        spread = _large_probe_press(config, layout, rng)
        metrics |= spread_metrics(spread[1])
        return Outcome(metrics=metrics, object=obj, data=DomeCampaign(layout, probes, spread))

    def criteria(self, config: DomeProbeConfig, outcome: Outcome) -> list[Criterion]:
        m = outcome.metrics
        return [
            at_most(
                "normal_force_rms_error_pct",
                m.get("normal_force_rms_error_pct"),
                config.normal_error_limit_pct,
                "the sensing issue: reconstructed normal force within 5 % of the element range "
                "(s4 prints no dome accuracy)",
            ),
            at_most(
                "shear_direction_rms_error_deg",
                m.get("shear_direction_rms_error_deg"),
                config.shear_error_limit_deg,
                "the sensing issue: shear direction within 10 deg RMS (s4 prints no accuracy)",
            ),
        ]

    def plots(self, config: DomeProbeConfig, outcome: Outcome, out_dir: Path) -> list[str]:
        if not config.plots or not isinstance(outcome.data, DomeCampaign):
            return []
        return plot_campaign(config, outcome.data, dict(outcome.metrics), out_dir)

    def headline(self, config: DomeProbeConfig) -> str:
        n_el = len({k for k, _, _ in config.cases()})
        return f"{NAME}: {len(config.cases())} presses on {n_el} elements, seed {config.seed}"


register(DomeProbeExperiment())
