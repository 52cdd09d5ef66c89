import pytest

from inhand.control.force_law import push_distance


def test_s1_force_law_signs_and_magnitude():
    # s1 Sec. III: delta = +lambda|e| for e <= 0, -lambda|e| for e > 0
    assert push_distance(3.0, 5.0, 0.001, 1.0) == pytest.approx(0.002)
    assert push_distance(7.5, 5.0, 0.001, 1.0) == pytest.approx(-0.0025)
    assert push_distance(5.0, 5.0, 0.001, 1.0) == 0.0


def test_push_is_bounded_per_tick():
    assert push_distance(0.0, 5.0, 0.001, 0.001) == pytest.approx(0.001)
    assert push_distance(50.0, 5.0, 0.001, 0.001) == pytest.approx(-0.001)
