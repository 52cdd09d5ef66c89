"""The s4 trial's figures for results.json (issue 11: crushed, dropped, peak and crush force,
hardness and whether it was right)."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import numpy as np

from inhand.control.threshold_grasp import PHASES

from .objects import S4Object
from .run import ThresholdTrial

__all__ = ["METRIC_MEANINGS", "trial_metrics"]

METRIC_MEANINGS: Mapping[str, str] = MappingProxyType(
    {
        "completed": "grasped, lifted, then moved (hard) or twisted (soft)",
        "peak_force_n": "largest one-fingertip normal force on the object",
        "crush_force_n": "the object's crush force (- when it cannot break)",
        "hardness": "what the first touch classified the object as",
        "hardness_true": "what the object is",
        "contact_stiffness_est_n_per_m": "fitted from the first press (force against depth)",
        "contact_stiffness_true_n_per_m": "the simulated contact's stiffness",
        "hardness_fit_samples": "samples of the first press in the fit",
        "object_lift_mm": "how far the object truly rose",
        "object_rotation_deg": "how far the object truly turned",
        "f1_final_grip_n": "finger 1's grip force at the end",
        "f1_max_element_to_total": "finger 1: largest dome element's share of its force",
        "f2_final_grip_n": "finger 2's grip force at the end",
        "f2_max_element_to_total": "finger 2: largest dome element's share of its force",
        "object_slip_mm": "object's motion against the fingertips from the release",
        "slip_onsets": "times a finger's slip detector fired",
        "tick_p50_us": "controller tick wall time, median",
        "tick_p99_us": "controller tick wall time, 99th percentile",
    }
)
"""What a threshold metric means, shown beside it in the summary."""


def trial_metrics(trial: ThresholdTrial, obj: S4Object) -> dict[str, Any]:
    """Named figures of one trial, units in the names."""
    h = trial.hardness
    rows = trial.rows
    out: dict[str, Any] = {
        "crushed": trial.crushed,
        "dropped": trial.dropped,
        "completed": trial.completed,
        "peak_force_n": trial.peak_force_n,
        "crush_force_n": obj.spec.crush_force,
        "hardness": h.hardness if h else None,
        "hardness_true": obj.hardness,
        "hardness_correct": bool(h is not None and h.hardness == obj.hardness),
        "contact_stiffness_est_n_per_m": h.contact_stiffness_n_per_m if h else None,
        "contact_stiffness_true_n_per_m": obj.contact_stiffness_n_per_m,
        "hardness_fit_samples": h.n_samples if h else 0,
        "object_lift_mm": trial.object_lift_m * 1e3,
        "object_rotation_deg": trial.object_rotation_deg,
    }
    if len(rows):
        for f in ("f1", "f2"):
            grip = rows.column(f"ctl_{f}_grip_n")
            out[f"{f}_final_grip_n"] = float(grip[-1])
            out[f"{f}_max_element_to_total"] = _spread(rows, f)
        out["object_slip_mm"] = _slip_mm(rows)
        slips = sum(
            float(np.sum(np.diff(rows.column(f"ctl_{f}_slipping")) > 0)) for f in ("f1", "f2")
        )
        out["slip_onsets"] = int(slips)
        tick = np.asarray(trial.tick_wall_s, dtype=float)
        if tick.size:
            out["tick_p50_us"] = float(np.percentile(tick, 50) * 1e6)
            out["tick_p99_us"] = float(np.percentile(tick, 99) * 1e6)
    return out


def _spread(rows: Any, f: str) -> float:
    """Median of (largest element / fingertip total) while the fingertip pushes > 0.2 N."""
    total = np.asarray(rows.column(f"ctl_{f}_total_normal_n"), dtype=float)
    top = np.asarray(rows.column(f"ctl_{f}_max_element_n"), dtype=float)
    m = total > 0.2
    return float(np.median(top[m] / total[m])) if np.any(m) else float("nan")


def _slip_mm(rows: Any) -> float:
    """How far the object moved relative to the fingertips' midpoint from the hand-over's
    release (the first ``move`` sample) to the end, mm (truth against the measured tips)."""
    phase = np.asarray(rows.column("ctl_phase"))
    start = np.flatnonzero(phase >= PHASES.index("move"))
    if start.size == 0:
        return float("nan")
    mid = 0.5 * (rows.column("ctl_f1_tip_B") + rows.column("ctl_f2_tip_B"))
    rel = np.asarray(rows.column("object_p_B")) - mid
    return float(np.linalg.norm(rel[-1] - rel[start[0]]) * 1e3)
