"""Which IK structure a finger has: the Allegro closed forms, or a finger that brings its own."""

from __future__ import annotations

import enum

__all__ = ["FingerKind"]


class FingerKind(enum.Enum):
    """Which closed-form IK structure a finger has.

    FINGER: j0 rotates the working plane about the finger's long axis (z), then flexion joints
        about y lie in that plane (Allegro index / middle / ring).
    THUMB: one extra leading joint (abduction) before a FINGER-like chain; the closed-form IK
        keeps it at its current value and solves the rest for position only (s1 Sec. III).
    GENERIC: no closed form: the finger's :class:`~inhand.kinematics.hand.FingerKinematics`
        carries its own IK solver (e.g. :class:`~inhand.kinematics.dls_ik.DlsIk`); controllers
        treat it as neither a FINGER (no orientation target) nor a THUMB (no held joint).
    """

    FINGER = "finger"
    THUMB = "thumb"
    GENERIC = "generic"
