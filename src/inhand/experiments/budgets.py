"""Each method's tick budget: the share of its control period a controller tick may take.

One table (docs/performance.md) read by every benchmark's criterion and by ``inhand bench all``.
A budget is a p99 (or, where said, a p50) of the controller's work per tick, as the loop
measures it, against a stated fraction of the period the method runs at on hardware: the
tick must leave the rest of the period to the transport, the servos and the operating system.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from inhand.checks import check_fields
from inhand.errors import ConfigError
from inhand.experiments.criteria import Criterion, at_most

__all__ = ["BUDGETS", "TickBudget", "budget_criterion", "budget_for"]


@dataclass(frozen=True, kw_only=True)
class TickBudget:
    """One method's budget.

    Attributes:
        method: the paper and method, e.g. ``"s1 reorient"``.
        bench: the ``inhand bench`` name that measures it.
        metric: the benchmark metric the budget bounds, us.
        period_s: the control period the budget is a share of, s.
        share: the fraction of the period the metric may take, in (0, 1].
        why: where the period comes from and why this share.
    """

    method: str
    bench: str
    metric: str
    period_s: float
    share: float
    why: str

    def __post_init__(self) -> None:
        check_fields(self, positive=("period_s", "share"))
        if self.share > 1.0:
            raise ConfigError(f"{self.method}: share must be in (0, 1], got {self.share}")

    @property
    def budget_us(self) -> float:
        """The bound, us."""
        return self.share * self.period_s * 1e6


BUDGETS: tuple[TickBudget, ...] = (
    TickBudget(
        method="s1 reorient", bench="reorient", metric="controller_tick_p99_us",
        period_s=0.010, share=0.1,
        why="s1 runs at 100 Hz; a tenth of the period (issue 13), so the same code could run "
        "inside the Allegro's 333 Hz CAN cycle",
    ),
    TickBudget(
        method="s2 visuotactile", bench="visuotactile", metric="controller_tick_p99_us",
        period_s=0.008, share=0.5,
        why="s2 drives the KUKA arms through FRI at 125 Hz; half the 8 ms period",
    ),
    TickBudget(
        method="s3 rigidity", bench="rigidity", metric="controller_tick_p99_us",
        period_s=0.020, share=0.5,
        why="s3 gives no rate (its camera runs at 30 Hz); half the 20 ms period of our 50 Hz",
    ),
    TickBudget(
        method="s4 threshold (sample)", bench="threshold", metric="sample_p99_us",
        period_s=0.025, share=0.1,
        why="s4 Table 2's 25 ms sample period; a tenth of it",
    ),
    TickBudget(
        method="s4 threshold (servo)", bench="threshold", metric="servo_tick_p99_us",
        period_s=0.0025, share=0.5,
        why="the 2.5 ms servo ticks between samples; half of one",
    ),
    TickBudget(
        method="s5 haptic", bench="haptic", metric="tracker_update_p50_us",
        period_s=0.005, share=1.0,
        why="s5 states no control period (only 1000 Hz F/T recording, App. A.2): the median "
        "update fits the 5 ms tick it runs at here",
    ),
)  # fmt: skip


def budget_for(bench: str, metric: str) -> TickBudget:
    """The budget of ``bench``'s ``metric``; ConfigError naming what exists."""
    for b in BUDGETS:
        if b.bench == bench and b.metric == metric:
            return b
    known = ", ".join(f"{b.bench}:{b.metric}" for b in BUDGETS)
    raise ConfigError(f"no budget for {bench}:{metric}; budgets exist for {known}")


def budget_criterion(bench: str, metric: str, metrics: Mapping[str, object]) -> Criterion:
    """The criterion ``metrics[metric] <= budget`` of ``bench``'s budget for ``metric``."""
    b = budget_for(bench, metric)
    value = metrics.get(metric)
    share = f"{b.share:g} x {b.period_s * 1e3:g} ms"
    number = float(value) if isinstance(value, (int, float)) else None
    return at_most(metric, number, b.budget_us, f"{share}: {b.why}")
