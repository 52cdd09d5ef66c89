"""Whether the hands still hold the object: a haptic trial ends when the object leaves them.

Judged on Truth (the object's pose and contacts, which only an experiment may read) and on the
hands' centres from the encoders through the arms' kinematics (Eq. 8). A squeeze between two
discs holds the object only while both touch it, and a disc can touch it only while the
object's centre lies within ``r0 + R`` of the disc's centre (R the object's bounding radius:
its farthest point from its centre). So the object has left the hands when, while the script
holds it:

- its centre is farther than that from either hand's centre (that hand cannot touch it), or
- neither hand has touched it for ``no_contact_s`` (a grasp that only chatters for a few
  milliseconds after a shove, as the ``--slip-at`` one does, is not lost).

A trial that ends so is a failure of the trial (the object was not manipulated any more), not
a figure of the tracker: :func:`~.run.run_trial` stops and reports it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inhand.checks import check_fields
from inhand.errors import ConfigError

__all__ = ["NO_CONTACT_S", "HoldCheck", "HoldWatch"]

FloatArray = NDArray[np.float64]

NO_CONTACT_S = 0.1
"""Longest time neither hand may touch the object while the script holds it, s: 20 control
ticks of 5 ms. The default shove's chatter leaves both hands off for at most 2 ticks in a row
(one hand for 13; 4 N at 1.5-4.5 s of the default script), an 8 N shove for 4 (one for 25)."""


@dataclass(frozen=True, kw_only=True)
class HoldCheck:
    """When the object counts as having left the hands.

    Attributes:
        start_s: time from which the hands hold the object (the script's t0), s.
        end_s: time until which they do (the script's release; its end when it never lets go), s.
        reach_m: farthest a hand's centre can be from the object's centre while that hand
            touches it (hand radius r0 + the object's bounding radius), m.
        no_contact_s: longest time neither hand may touch the object, s.
    """

    start_s: float
    end_s: float
    reach_m: float
    no_contact_s: float = NO_CONTACT_S

    def __post_init__(self) -> None:
        check_fields(self, positive=("reach_m", "no_contact_s"), non_negative=("start_s", "end_s"))
        if not self.end_s > self.start_s:
            raise ConfigError(
                f"HoldCheck.end_s {self.end_s} s must be after start_s {self.start_s} s"
            )

    def holding(self, t: float) -> bool:
        """Whether the script holds the object at time t, s."""
        return self.start_s <= t <= self.end_s


class HoldWatch:
    """Watches a trial tick by tick; :attr:`reason` says when and why the object left the hands
    ("" while it is held)."""

    def __init__(self, check: HoldCheck) -> None:
        self.check = check
        self.reason = ""
        self._last_touch_s = check.start_s

    def update(
        self,
        t: float,
        p_WO: FloatArray,
        p_WH: tuple[FloatArray, FloatArray],
        in_contact: tuple[bool, bool],
    ) -> str:
        """One tick at time t, s: the object's centre p_WO and the hands' centres p_WH in the
        plane, m, and whether each hand touches it (Truth). Returns :attr:`reason`."""
        c = self.check
        if self.reason or not c.holding(t):
            return self.reason
        if any(in_contact):
            self._last_touch_s = t
        dist = [math.dist(p_WO[:2], p[:2]) for p in p_WH]
        far = max(range(2), key=lambda i: dist[i])
        if dist[far] > c.reach_m:
            self.reason = (
                f"the object left the hands at t = {t:.3f} s: its centre is "
                f"{dist[far] * 1e3:.0f} mm from hand {far + 1}'s, beyond the "
                f"{c.reach_m * 1e3:.0f} mm at which that hand can touch it"
            )
        elif t - self._last_touch_s >= c.no_contact_s - 1e-9:
            self.reason = (
                f"the object left the hands at t = {t:.3f} s: neither hand has touched it "
                f"since t = {self._last_touch_s:.3f} s"
            )
        return self.reason
