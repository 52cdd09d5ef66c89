"""Closed-form finger IK: round trips against forward kinematics, limits, search and fallback."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from inhand.errors import ConfigError, ModelError
from inhand.kinematics.chain import SerialChain, forward_kinematics
from inhand.kinematics.finger_ik import IkResult, solve_finger_ik
from inhand.kinematics.hand import FingerKind, FingerKinematics
from inhand.models.hands.allegro import allegro_kinematics

HAND = allegro_kinematics()
FINGERS = [f.name for f in HAND.fingers]


def _fk(f: FingerKinematics, q: np.ndarray, p_L: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    X = forward_kinematics(f.chain, q)
    return X[:3, :3] @ p_L + X[:3, 3], X[:3, 2]


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _assert_valid(f: FingerKinematics, r: IkResult) -> None:
    assert r.q.shape == (4,) and np.all(np.isfinite(r.q))
    assert np.all(r.q >= f.chain.lower) and np.all(r.q <= f.chain.upper)
    assert math.isfinite(r.position_error_m) and math.isfinite(r.orientation_error_rad)


def _lead(f: FingerKinematics) -> int:
    return 1 if f.kind is FingerKind.THUMB else 0


@pytest.mark.parametrize("name", FINGERS)
def test_round_trip_position(name: str) -> None:
    f, rng = HAND.finger(name), np.random.default_rng(10)
    for _ in range(100):
        q = rng.uniform(f.chain.lower, f.chain.upper)
        p_L = f.tip_center_L + rng.normal(0.0, 0.006, 3)  # also off L's x-z plane
        p_W, _ = _fk(f, q, p_L)
        q_cur = np.clip(q + rng.normal(0.0, 0.3, 4), f.chain.lower, f.chain.upper)
        r = solve_finger_ik(f, p_W, p_L, q_cur)
        _assert_valid(f, r)
        assert r.reachable and r.orientation_error_rad == 0.0
        assert np.linalg.norm(_fk(f, r.q, p_L)[0] - p_W) < 1e-6
        assert r.position_error_m < 1e-6


@pytest.mark.parametrize("name", ["index", "middle", "ring"])
def test_round_trip_with_orientation_reproduces_the_distal_z_axis(name: str) -> None:
    f, rng = HAND.finger(name), np.random.default_rng(11)
    for _ in range(100):
        q = rng.uniform(f.chain.lower, f.chain.upper)
        p_W, z_W = _fk(f, q, f.tip_center_L)
        q_cur = np.clip(q + rng.normal(0.0, 0.3, 4), f.chain.lower, f.chain.upper)
        r = solve_finger_ik(f, p_W, f.tip_center_L, q_cur, z_W_target=3.0 * z_W)
        _assert_valid(f, r)
        assert r.reachable and r.orientation_error_rad < 1e-9
        p_ik, z_ik = _fk(f, r.q, f.tip_center_L)
        assert np.linalg.norm(p_ik - p_W) < 1e-6
        np.testing.assert_allclose(z_ik, z_W, atol=1e-6)


@pytest.mark.parametrize("name", FINGERS)
def test_the_current_configuration_is_returned_when_it_reaches(name: str) -> None:
    f, rng = HAND.finger(name), np.random.default_rng(12)
    for _ in range(50):
        q = rng.uniform(f.chain.lower, f.chain.upper)
        p_W, z_W = _fk(f, q, f.tip_center_L)
        z = None if f.kind is FingerKind.THUMB else z_W
        r = solve_finger_ik(f, p_W, f.tip_center_L, q, z_W_target=z)
        np.testing.assert_allclose(r.q, q, atol=1e-7)


@pytest.mark.parametrize("name", FINGERS)
def test_the_search_takes_the_nearest_feasible_parameter(name: str) -> None:
    """Without an orientation target a FINGER keeps phi and a THUMB keeps q0 as near as it can:
    never farther than the configuration the target came from (which is feasible)."""
    f, rng = HAND.finger(name), np.random.default_rng(13)
    lead = _lead(f)

    def param(q: np.ndarray) -> float:
        return float(q[0]) if lead else float(np.sum(q[1:]))

    for _ in range(100):
        q = rng.uniform(f.chain.lower, f.chain.upper)
        p_W, _ = _fk(f, q, f.tip_center_L)
        q_cur = np.clip(q + rng.normal(0.0, 0.5, 4), f.chain.lower, f.chain.upper)
        r = solve_finger_ik(f, p_W, f.tip_center_L, q_cur)
        assert r.reachable
        moved = abs(_wrap(param(r.q) - param(q_cur)))
        assert moved <= abs(_wrap(param(q) - param(q_cur))) + 1e-7
        if lead:
            assert r.q[0] == q_cur[0] or moved > 0  # held unless it had to move


def test_thumb_holds_its_leading_joint_when_it_can() -> None:
    f, rng = HAND.finger("thumb"), np.random.default_rng(14)
    for _ in range(50):
        q = rng.uniform(f.chain.lower, f.chain.upper)
        p_W, _ = _fk(f, q, f.tip_center_L)
        step = np.array([0.0, *rng.normal(0.0, 0.3, 3)])  # q0 as it was
        q_cur = np.clip(q + step, f.chain.lower, f.chain.upper)
        r = solve_finger_ik(f, p_W, f.tip_center_L, q_cur)
        assert r.reachable and r.q[0] == q_cur[0]


@pytest.mark.parametrize("name", ["index", "middle", "ring"])
def test_an_unreachable_orientation_moves_phi_to_the_limit(name: str) -> None:
    f, rng = HAND.finger(name), np.random.default_rng(15)
    checked = 0
    for _ in range(100):
        q = rng.uniform(f.chain.lower, f.chain.upper)
        p_W, z_W = _fk(f, q, f.tip_center_L)
        z_bad = -z_W  # phi + pi: never inside the flexion limits' sum together with this point
        r = solve_finger_ik(f, p_W, f.tip_center_L, q, z_W_target=z_bad)
        _assert_valid(f, r)
        assert r.reachable and r.position_error_m < 1e-6
        assert 0.0 < r.orientation_error_rad <= math.pi + 1e-9
        # the nearest phi is on the feasible set's boundary: a joint at a limit or reach's end
        at_limit = np.min(np.minimum(r.q - f.chain.lower, f.chain.upper - r.q)) < 1e-7
        straight = abs(r.q[2]) < 1e-5  # the elbow straight: the end of the 2R chain's reach
        checked += int(at_limit or straight)
    assert checked == 100


def test_orientation_window_zero_still_solves_the_position() -> None:
    f = HAND.finger("index")
    q = np.array([0.1, 0.6, 0.5, 0.4])
    p_W, z_W = _fk(f, q, f.tip_center_L)
    r = solve_finger_ik(f, p_W, f.tip_center_L, q, z_W_target=-z_W, orientation_window_rad=0.0)
    assert r.reachable and r.position_error_m < 1e-6 and r.orientation_error_rad > 0.1


@pytest.mark.parametrize("name", FINGERS)
def test_unreachable_targets_give_the_least_error_configuration(name: str) -> None:
    f, rng = HAND.finger(name), np.random.default_rng(16)
    samples = rng.uniform(f.chain.lower, f.chain.upper, size=(4000, 4))
    tips = np.array([_fk(f, q, f.tip_center_L)[0] for q in samples])
    for scale in (0.03, 0.1, 1.0):
        for _ in range(10):
            q = rng.uniform(f.chain.lower, f.chain.upper)
            p_W = _fk(f, q, f.tip_center_L)[0] + rng.normal(0.0, scale, 3)
            best = float(np.min(np.linalg.norm(tips - p_W, axis=1)))
            r = solve_finger_ik(f, p_W, f.tip_center_L, q)
            _assert_valid(f, r)
            err = float(np.linalg.norm(_fk(f, r.q, f.tip_center_L)[0] - p_W))
            assert r.position_error_m == pytest.approx(err, abs=1e-12)
            assert r.reachable == (err < 1e-5)
            assert err <= best * (1.0 + 1e-3) + 1e-6  # as good as 4000 samples, to 0.1 %
    far = solve_finger_ik(f, [1.0, -2.0, 3.0], f.tip_center_L, f.chain.lower)
    _assert_valid(f, far)
    assert not far.reachable and far.position_error_m > 3.0


def test_current_configuration_outside_the_limits_is_clipped() -> None:
    f = HAND.finger("middle")
    q = np.array([0.0, 0.5, 0.5, 0.5])
    p_W, _ = _fk(f, q, f.tip_center_L)
    r = solve_finger_ik(f, p_W, f.tip_center_L, f.chain.upper + 0.3)
    _assert_valid(f, r)
    assert r.reachable


@pytest.mark.parametrize(
    ("args", "kwargs", "bad"),
    [
        (([0, 0, 0.1, 0], [0, 0, 0.029], [0] * 4), {}, "p_W_target"),
        (([0, 0, 0.1], [0, 0, math.nan], [0] * 4), {}, "p_L"),
        (([0, 0, 0.1], [0, 0, 0.029], [0] * 3), {}, "q_current"),
        (([0, 0, math.inf], [0, 0, 0.029], [0] * 4), {}, "p_W_target"),
        (([0, 0, 0.1], [0, 0, 0.029], [0] * 4), {"z_W_target": [0, 0, 0]}, "z_W_target"),
        (([0, 0, 0.1], [0, 0, 0.029], [0] * 4), {"z_W_target": [0, 1]}, "z_W_target"),
        (([0, 0, 0.1], [0, 0, 0.029], [0] * 4), {"tol_m": 0.0}, "tol_m"),
    ],
)
def test_malformed_input_raises_config_error(args: tuple, kwargs: dict, bad: str) -> None:
    with pytest.raises(ConfigError, match=bad):
        solve_finger_ik(HAND.finger("index"), *args, **kwargs)
    # the same values as tuples (the controller's per-tick form) are judged alike
    as_tuples = tuple(tuple(float(v) for v in a) for a in args)
    kw = {k: tuple(float(x) for x in v) if isinstance(v, list) else v for k, v in kwargs.items()}
    with pytest.raises(ConfigError, match=bad):
        solve_finger_ik(HAND.finger("index"), *as_tuples, **kw)


@pytest.mark.parametrize("name", FINGERS)
def test_float_tuples_solve_as_arrays_do(name: str) -> None:
    """Issue 13: the controller hands the IK float tuples; the answer is the arrays' bit for
    bit, and a tuple of non-numbers is a ConfigError naming it."""
    f = HAND.finger(name)
    q = 0.5 * (f.chain.lower + f.chain.upper)
    p_W, _ = _fk(f, q + 0.1, f.tip_center_L)
    a = solve_finger_ik(f, p_W, f.tip_center_L, q)
    t = solve_finger_ik(f, tuple(p_W.tolist()), tuple(f.tip_center_L.tolist()), tuple(q.tolist()))
    assert a.q.tobytes() == t.q.tobytes() and a.position_error_m == t.position_error_m
    with pytest.raises(ConfigError, match="p_W_target"):
        solve_finger_ik(f, ("a", "b", "c"), f.tip_center_L, q)


def test_a_chain_of_another_structure_is_a_model_error() -> None:
    f = HAND.finger("index")
    joints = list(f.chain.joints)
    joints[2] = dataclasses.replace(joints[2], axis_J=np.array([1.0, 0.0, 0.0]))
    odd = dataclasses.replace(f, chain=SerialChain(name="odd", joints=tuple(joints)))
    with pytest.raises(ModelError, match="plane joint"):
        solve_finger_ik(odd, [0.0, 0.0, 0.1], f.tip_center_L, np.zeros(4))
