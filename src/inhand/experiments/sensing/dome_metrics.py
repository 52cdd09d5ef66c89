"""Metrics of the ``dome-probe`` campaign: the known probe forces and the reconstruction errors.

- normal force: ``-n_k . sum_j f_j`` (the reconstructed total along the probed element's normal)
  against ``-n_k . F``; RMS per probed element and overall, in N and in % of the element's
  normal range.
- shear direction: the angle between the tangential parts of the reconstructed total and of F;
  RMS per element and overall.
- the transduction alone (each loaded element's reported normal force against its simulated
  share of the solver force), and how much of the force the probed element carries.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inhand.sensors.dome_layout import DomeLayout
from inhand.sim.dome_probe_rig import PressResult

__all__ = ["METRIC_MEANINGS", "probe_force_S", "probe_metrics", "spread_metrics"]

METRIC_MEANINGS: Mapping[str, str] = MappingProxyType(
    {
        "probes": "presses made (element x force x shear)",
        "normal_force_rms_error_n": "reconstructed normal force against the known one (judged)",
        "normal_force_rms_error_pct": "the same, in % of an element's normal range",
        "normal_force_bias_n": "mean of that error",
        "shear_direction_rms_error_deg": "angle of reconstructed against known shear (judged)",
        "shear_direction_max_error_deg": "the largest such angle",
        "worst_element_normal": "the element with the largest normal error",
        "worst_element_shear": "the element with the largest shear error",
        "element_transduction_rms_error_n": "each loaded element against its simulated share",
        "probed_element_share_mean": "share of the force on the probed element",
        "solver_vs_applied_max_n": "physics check: solver force against the applied one",
        "element_normal_range_n": "an element's normal force range",
        "wall_s": "wall time of the campaign",
        "large_probe_total_over_max_element": "a wide probe: total over the largest element",
    }
)
"""What a dome-probe metric means, shown beside it in the summary."""

FloatArray = NDArray[np.float64]


def probe_force_S(
    layout: DomeLayout, k: int, fn: float, ratio: float, angle_deg: float
) -> FloatArray:
    """The known force on element ``k``: ``fn`` along -n_k plus ``ratio * fn`` of shear at
    ``angle_deg`` from x_K in the element's tangent plane, N, in the dome frame S."""
    a = math.radians(angle_deg)
    R = layout.R_SK[k]
    return np.asarray(-fn * R[:, 2] + ratio * fn * (math.cos(a) * R[:, 0] + math.sin(a) * R[:, 1]))


def _angle_deg(a: FloatArray, b: FloatArray) -> float:
    return math.degrees(math.atan2(float(np.linalg.norm(np.cross(a, b))), float(a @ b)))


def _rms(x: list[float]) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x else float("nan")


def _press_errors(layout: DomeLayout, k: int, r: PressResult) -> tuple[float, float]:
    """(normal force error N, shear direction error deg) of one press on element ``k``."""
    n = layout.n_S[k]
    F = r.applied_force_S
    rec = r.reading.element_force_S.sum(axis=0)
    en = float(-(rec @ n) - (-(F @ n)))
    st, sr = F - (F @ n) * n, rec - (rec @ n) * n
    return en, _angle_deg(st, sr)


def _per_element(
    layout: DomeLayout, per: dict[int, dict[str, list[float]]], normal_range_n: float
) -> list[dict[str, Any]]:
    return [
        {
            "element": k,
            "ring": int(layout.ring_of[k]),
            "probes": len(v["normal"]),
            "normal_force_rms_error_n": _rms(v["normal"]),
            "normal_force_rms_error_pct": 100.0 * _rms(v["normal"]) / normal_range_n,
            "shear_direction_rms_error_deg": _rms(v["dir"]),
        }
        for k, v in sorted(per.items())
    ]


def probe_metrics(
    layout: DomeLayout, probes: list[tuple[int, PressResult]], normal_range_n: float
) -> dict[str, Any]:
    """Reconstruction errors of a list of (probed element, press) against the known forces."""
    per: dict[int, dict[str, list[float]]] = {}
    e_norm, e_dir, e_el, share, solver_err = [], [], [], [], []
    for k, r in probes:
        en, ed = _press_errors(layout, k, r)
        e_norm.append(en)
        e_dir.append(ed)
        d = per.setdefault(k, {"normal": [], "dir": []})
        d["normal"].append(en)
        d["dir"].append(ed)
        ideal_fn = -np.einsum("kj,kj->k", r.ideal_element_forces_S, layout.n_S)
        on = ideal_fn > 0.02
        e_el.extend((r.reading.normal_force_n[on] - ideal_fn[on]).tolist())
        share.append(float(ideal_fn[k] / max(ideal_fn.sum(), 1e-12)))
        solver_err.append(float(np.linalg.norm(r.solver_force_S - r.applied_force_S)))
    per_element = _per_element(layout, per, normal_range_n)
    worst_n = max(per_element, key=lambda d: d["normal_force_rms_error_n"])
    worst_d = max(per_element, key=lambda d: d["shear_direction_rms_error_deg"])
    return {
        "probes": len(probes),
        "elements_probed": len(per),
        "normal_force_rms_error_n": _rms(e_norm),
        "normal_force_rms_error_pct": 100.0 * _rms(e_norm) / normal_range_n,
        "normal_force_bias_n": float(np.mean(e_norm)),
        "shear_direction_rms_error_deg": _rms(e_dir),
        "shear_direction_max_error_deg": float(np.max(e_dir)),
        "worst_element_normal_rms_error_n": worst_n["normal_force_rms_error_n"],
        "worst_element_normal": worst_n["element"],
        "worst_element_shear_rms_error_deg": worst_d["shear_direction_rms_error_deg"],
        "worst_element_shear": worst_d["element"],
        "element_transduction_rms_error_n": _rms(e_el),
        "probed_element_share_mean": float(np.mean(share)),
        "probed_element_share_min": float(np.min(share)),
        "solver_vs_applied_max_n": float(np.max(solver_err)),
        "element_normal_range_n": normal_range_n,
        "per_element": per_element,
    }


def spread_metrics(press: PressResult) -> dict[str, Any]:
    """How a large probe's force spreads over the elements (``large_probe_*``)."""
    fn = press.reading.normal_force_n
    return {
        "large_probe_total_normal_n": float(fn.sum()),
        "large_probe_max_element_n": float(fn.max()),
        "large_probe_elements_loaded": int(np.count_nonzero(fn)),
        "large_probe_total_over_max_element": float(fn.sum() / max(float(fn.max()), 1e-12)),
    }
