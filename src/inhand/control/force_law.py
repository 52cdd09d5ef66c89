"""The s1 fingertip force adjustment law, shared by the grasp and reorientation controllers."""

from __future__ import annotations

__all__ = ["push_distance"]


def push_distance(
    force_n: float, f_desired_n: float, lambda_m_per_n: float, max_push_m: float
) -> float:
    """Signed displacement delta (m) of the fingertip point along the contact normal z_c.

    s1 Sec. II.B and III: with e = f - f_d, delta = +lambda |e| if e <= 0 (push in) and
    -lambda |e| if e > 0 (back off); p_f* = p_f + delta z_c. Applied to the commanded point carried
    over between ticks, this is an integral force controller whose loop gain is about lambda times
    the fingertip stiffness (servo in series with contact), so lambda must follow the servo gains.

    ``max_push_m`` bounds |delta| per tick (beyond the paper): without it a finger that lost
    contact (e = -f_d) would jump lambda * f_d at once.
    """
    e = force_n - f_desired_n
    delta = lambda_m_per_n * abs(e) if e <= 0.0 else -lambda_m_per_n * abs(e)
    return max(-max_push_m, min(max_push_m, delta))
