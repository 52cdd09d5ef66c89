"""The press test's fault says which finger gave no stiffness, in words and mm/N."""

from __future__ import annotations

import numpy as np

from inhand.control.rigidity import _k_fault
from inhand.models.hands.leap import leap_kinematics


def test_the_fault_names_the_fingers_without_a_stiffness() -> None:
    fingers = tuple(leap_kinematics().fingers)
    k = np.array([0.0041, np.nan, 0.0027, -1.0])[: len(fingers)]
    text = _k_fault(fingers, k)
    names = [f.name for f in fingers]
    assert f"no stiffness for {names[1]}, {names[3]}" in text
    assert f"{names[0]} 4.10" in text and f"{names[2]} 2.70" in text
    assert "nan" not in text and "[" not in text
