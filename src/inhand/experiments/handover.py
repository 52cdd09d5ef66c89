"""The hand-over: how long a grasp may take, when the held-out object is let go, how it must hold.

A person holds the object out to the open hand (a soft weld in simulation); the hand closes on
it; the person lets go; the grasp must then hold the object alone.
"""

from __future__ import annotations

from dataclasses import dataclass

from inhand.checks import check_fields

__all__ = ["HandoverConfig"]


@dataclass(frozen=True, kw_only=True)
class HandoverConfig:
    """The hand-over and the holds around the task.

    Attributes:
        grasp_time_limit_s: time allowed to reach a settled grasp, s.
        release_at_time_limit: a grasp that has not settled by the time limit is let go anyway
            when every finger reports contact (a person handing an object over lets go after a
            while), and the release check judges it; False: such a trial fails with "no
            settled grasp". Results say which happened (``grasp_settled``).
        release_settle_s: time the grasp must hold alone after the hand-over is released, s.
        release_max_motion_m: the object may move at most this much while settling, m.
        final_hold_s: time held after the task before "dropped" is judged, s.
    """

    grasp_time_limit_s: float = 4.0
    release_at_time_limit: bool = True
    release_settle_s: float = 0.5
    release_max_motion_m: float = 0.01
    final_hold_s: float = 0.5

    def __post_init__(self) -> None:
        check_fields(
            self,
            positive=("grasp_time_limit_s", "release_settle_s", "release_max_motion_m",
                      "final_hold_s"),
        )  # fmt: skip
