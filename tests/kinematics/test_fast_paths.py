"""The kinematics fast paths (plain floats, batched candidates) against their reference forms.

Issue 13: every fast path keeps its reference and a test holds them equal. The references here
are the numpy forms the fast paths replaced: the 4x4 frame products of ``joint_frames``, numpy's
Rodrigues formula, and the closed-form IK's candidate search branch by branch.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from inhand.kinematics import finger_ik as fik
from inhand.kinematics.chain import forward_kinematics, joint_frames, point_jacobian
from inhand.models.hands.allegro import allegro_kinematics
from inhand.models.hands.leap import leap_kinematics
from inhand.spatial.rotations import axis_angle_to_matrix, normalize_axis, skew, so3_exp

HANDS = [allegro_kinematics(), leap_kinematics()]
FINGERS = [f for hand in HANDS for f in hand.fingers]


def _reference_jacobian(chain, q, p_L):
    frames = joint_frames(chain, q)
    p_B = frames[-1][:3, :3] @ p_L + frames[-1][:3, 3]
    pairs = zip(chain.joints, frames, strict=True)
    cols = [np.cross(X[:3, :3] @ j.axis_J, p_B - X[:3, 3]) for j, X in pairs]
    return np.column_stack(cols)


def _assert_float_kinematics_match(chain, rng, atol: float) -> None:
    for _ in range(50):
        q = rng.uniform(chain.lower, chain.upper)
        p_L = rng.normal(scale=0.02, size=3)
        np.testing.assert_allclose(
            forward_kinematics(chain, q), joint_frames(chain, q)[-1], rtol=0, atol=atol
        )
        np.testing.assert_allclose(
            point_jacobian(chain, q, p_L), _reference_jacobian(chain, q, p_L), rtol=0, atol=atol
        )


@pytest.mark.parametrize("finger", FINGERS, ids=lambda f: f.name)
def test_float_fk_and_jacobian_equal_the_frame_products(finger) -> None:
    # equal to rounding: a few ulp of entries of size 1 (rotations) and 0.1 m (positions)
    _assert_float_kinematics_match(finger.chain, np.random.default_rng(3), atol=4e-15)


def test_the_fk_cache_answers_for_the_q_it_is_asked() -> None:
    chain = FINGERS[0].chain
    q1, q2, q3 = (np.full(4, v) for v in (0.1, 0.2, 0.3))
    for q in (q1, q2, q1, q3, q2, q1):  # two remembered, the third evicts the oldest
        np.testing.assert_allclose(
            forward_kinematics(chain, q), joint_frames(chain, q)[-1], rtol=0, atol=1e-15
        )


def _reference_so3_exp(w):
    theta = float(np.linalg.norm(w))
    K = skew(w)
    if theta < 1e-8:
        return np.eye(3) + K + 0.5 * K @ K
    return np.eye(3) + np.sin(theta) / theta * K + (1.0 - np.cos(theta)) / theta**2 * K @ K


@pytest.mark.parametrize("scale", [1e-10, 1e-6, 0.3, 3.0])
def test_float_so3_exp_equals_numpy_rodrigues(scale: float) -> None:
    rng = np.random.default_rng(4)
    for _ in range(50):
        w = rng.normal(size=3) * scale
        np.testing.assert_allclose(so3_exp(w), _reference_so3_exp(w), rtol=0, atol=4e-15)
        u, a = rng.normal(size=3), float(rng.uniform(-3, 3))
        np.testing.assert_allclose(
            axis_angle_to_matrix(u, a), so3_exp(normalize_axis(u) * a), rtol=0, atol=4e-15
        )


def _reference_branches(st, t_W, p_L, s):
    """The closed form's branches on numpy arrays as they were written before the float and
    batched forms (s: the parameter arrays, per side for a FINGER)."""
    R, p = fik._plane_frame(st, s if st.lead else 0.0)
    tx, ty, tz = np.einsum("...ji,...j->i...", R, t_W - p)
    px, py, pz = p_L
    tz, disc = tz - st.d0, tx * tx + ty * ty - py * py
    x_abs, l1 = np.sqrt(np.maximum(disc, 0.0)), st.links[0]
    l2, offset = (math.hypot(px, pz), math.atan2(px, pz)) if st.lead else (st.links[1], 0.0)
    out = []
    for i in (0, 1):
        xP = (1.0 - 2.0 * i) * x_abs
        theta = fik._wrap(np.arctan2(ty, tx) - np.arctan2(py, xP))
        wx, wz = xP, tz
        if not st.lead:
            c, sn = np.cos(s[i]), np.sin(s[i])
            wx, wz = xP - (px * c + pz * sn), tz - (pz * c - px * sn)
        cos2 = (wx * wx + wz * wz - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
        excess = np.maximum(np.abs(cos2) - 1.0, -disc)
        b_abs = np.arccos(np.clip(cos2, -1.0, 1.0))
        for e in (0, 1):
            b = (1.0 - 2.0 * e) * b_abs
            a1 = fik._wrap(np.arctan2(wx, wz) - np.arctan2(l2 * np.sin(b), l1 + l2 * np.cos(b)))
            angles = [s, theta, a1, fik._wrap(b - offset)] if st.lead else [theta, a1, b]
            if not st.lead:
                angles.append(fik._wrap(s[i] - a1 - b))
            out.append((2 * i + e, angles, excess))
    return out


def _reference_search(st, t_W, p_L, centre, window):
    """The candidate search as it was, branch by branch (before the candidates were batched)."""
    lo, hi = (st.lo[0], st.hi[0]) if st.lead else (sum(st.lo[1:]), sum(st.hi[1:]))
    grids = [np.concatenate([np.linspace(lo, hi, fik._COARSE), c + fik._NEAR]) for c in centre]
    n, near_miss, miss, best, score = len(grids[0]), None, np.inf, None, np.inf
    t_f = tuple(t_W.tolist())
    for k, angles, excess in _reference_branches(st, t_W, p_L, grids[0] if st.lead else grids):
        to_c = fik._wrap(centre[k // 2] - grids[k // 2])
        viol = np.broadcast_to(
            np.max(np.broadcast_arrays(*fik._violation(np, st, angles, excess)), 0), n
        )
        if float(np.min(viol)) < miss:
            i = int(np.argmin(viol))
            miss, near_miss = float(viol[i]), [float(np.broadcast_to(x, n)[i]) for x in angles]
        ok = (viol <= fik._TOL) & (np.abs(to_c) <= window)
        if ok.any():
            i = int(np.argmin(np.where(ok, np.abs(to_c), np.inf)))
            a = float(grids[k // 2][i])
            q = [float(np.broadcast_to(x, n)[i]) for x in angles]
            x, q = fik._to_boundary(st, t_f, p_L, k, a, a + float(to_c[i]), q)
            if abs(fik._wrap(centre[k // 2] - x)) < score:
                best, score = q, abs(fik._wrap(centre[k // 2] - x))
    clip = None if near_miss is None else np.clip(near_miss, st.lower, st.upper)
    return (None if best is None else np.clip(best, st.lower, st.upper)), clip


@pytest.mark.parametrize("name", ["index", "thumb"])
def test_the_batched_search_equals_the_branch_by_branch_one(name: str) -> None:
    finger = allegro_kinematics().finger(name)
    st = fik._structure(finger.chain, finger.kind)
    rng = np.random.default_rng(5)
    p_L = finger.tip_center_L.tolist()
    found = 0
    for _ in range(60):
        q = rng.uniform(finger.chain.lower, finger.chain.upper)
        t_W = forward_kinematics(finger.chain, q)[:3, :3] @ finger.tip_center_L + (
            forward_kinematics(finger.chain, q)[:3, 3] + rng.normal(scale=0.01, size=3)
        )
        centre = tuple(rng.uniform(-math.pi, math.pi, size=2).tolist())
        window = float(rng.choice([0.3, math.pi]))
        got, ref = (
            fik._search_grid(st, t_W, p_L, centre, window),
            _reference_search(st, t_W, p_L, centre, window),
        )
        for a, b in zip(got, ref, strict=True):
            assert (a is None) == (b is None)
            if a is not None:
                np.testing.assert_array_equal(a, b)
        found += got[0] is not None
    assert found > 10  # the comparison covered solutions, not only misses


def _numpy_is_libm() -> bool:
    """Whether numpy's float64 sqrt, sin, cos, arccos and arctan2 give Python's ``math``
    results bit for bit here. They do where numpy uses its scalar loops (no AVX-512 on the
    development VM); its SIMD versions elsewhere may differ in the last bit, and then the
    nearest-first search (floats) and the full grid (numpy) agree only to rounding."""
    rng = np.random.default_rng(0)
    x, y, u = rng.uniform(-4, 4, 4096), rng.uniform(-4, 4, 4096), rng.uniform(-1, 1, 4096)
    xs, ys, us = x.tolist(), y.tolist(), u.tolist()
    return (
        np.arctan2(x, y).tolist() == [math.atan2(a, b) for a, b in zip(xs, ys, strict=True)]
        and np.arccos(u).tolist() == [math.acos(v) for v in us]
        and np.sin(x).tolist() == [math.sin(v) for v in xs]
        and np.cos(x).tolist() == [math.cos(v) for v in xs]
        and np.sqrt(np.abs(x)).tolist() == [math.sqrt(abs(v)) for v in xs]
    )


NUMPY_IS_LIBM = _numpy_is_libm()


def _same(a, b) -> bool:
    """Both None, or arrays equal bit for bit (to 1e-12 where numpy's functions are not
    libm's, see :func:`_numpy_is_libm`)."""
    if a is None or b is None:
        return a is None and b is None
    if not NUMPY_IS_LIBM:
        return a.shape == b.shape and bool(np.allclose(a, b, rtol=0, atol=1e-12))
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def _search_cases(finger, rng, n):
    """(t_W, p_L, centre, window) near and beyond the finger's reach, centres anywhere or near
    the phi / q0 of the configuration the target came from."""
    chain, lead = finger.chain, int(finger.kind is fik.FingerKind.THUMB)
    for _ in range(n):
        q = rng.uniform(chain.lower, chain.upper)
        p_L = finger.tip_center_L + rng.normal(scale=0.004, size=3)
        X = forward_kinematics(chain, q)
        t_W = X[:3, :3] @ p_L + X[:3, 3] + rng.normal(scale=rng.choice([0.0, 0.003, 0.01, 0.04]))
        own = float(q[0]) if lead else float(np.sum(q[1:]))
        c = own + rng.normal(scale=0.3, size=2) if rng.random() < 0.5 else rng.uniform(-4, 4, 2)
        centre = (float(c[0]), float(c[0] if lead else c[1]))
        yield t_W, p_L.tolist(), centre, float(rng.choice([0.01, 0.3, 1.0, math.pi]))


@pytest.mark.parametrize("ranks", [(1, 0), (1, 24), (fik._RANKS, fik._SURVIVORS)])
@pytest.mark.parametrize("name", ["index", "ring", "thumb"])
def test_the_nearest_first_search_equals_the_full_grid_bit_for_bit(
    name: str, ranks: tuple[int, int], monkeypatch: pytest.MonkeyPatch
) -> None:
    """The search as it answers (nearest candidates first, in floats, for a FINGER) against the
    full-grid search and the branch-by-branch reference: the same solution bit for bit, and
    without one the same nearest-to-feasible candidate (with one, it is not wanted)."""
    finger = allegro_kinematics().finger(name)
    st = fik._structure(finger.chain, finger.kind)
    monkeypatch.setattr(fik, "_RANKS", ranks[0])
    monkeypatch.setattr(fik, "_SURVIVORS", ranks[1])
    grid_calls = []
    full_grid = fik._search_grid
    monkeypatch.setattr(fik, "_search_grid", lambda *a: grid_calls.append(1) or full_grid(*a))
    hits = misses = 0
    for t_W, p_L, centre, window in _search_cases(finger, np.random.default_rng(9), 150):
        got = fik._search(st, t_W, p_L, centre, window)
        want, ref = (
            full_grid(st, t_W, p_L, centre, window),
            _reference_search(st, t_W, p_L, centre, window),
        )
        assert _same(got[0], want[0]) and _same(want[0], ref[0])
        if got[0] is None:
            assert _same(got[1], want[1]) and _same(want[1], ref[1])
        hits, misses = hits + (got[0] is not None), misses + (got[0] is None)
    assert hits > 30 and misses > 15  # both outcomes were compared
    if st.lead:
        assert len(grid_calls) == 150  # a THUMB's search is the full grid's
    else:
        assert misses <= len(grid_calls) <= 150 - 20  # the grid answered only some of the hits


@pytest.mark.parametrize("name", ["index", "thumb"])
def test_the_float_branches_equal_the_batched_ones_bit_for_bit(name: str) -> None:
    """The nearest-first search takes a FINGER's candidates from the float branches where the
    full grid takes them from the batched ones: equal bit for bit (numpy's elementwise
    functions as the scalar ones), per branch and per plane side; and the per-branch forms
    (:func:`_branch`, the in-limit test) as the all-branch float form."""
    finger = allegro_kinematics().finger(name)
    st = fik._structure(finger.chain, finger.kind)
    rng = np.random.default_rng(12)
    for t_W, p_L, centre, _ in _search_cases(finger, rng, 60):
        t_f = tuple(t_W.tolist())
        s = rng.uniform(-3.0, 3.0, size=(2, 9))
        grids = [s[0], s[0]] if st.lead else [s[0], s[1]]
        batched, excess = fik._branches_batched(st, t_W, p_L, grids)
        for j in range(9):
            par = float(s[0, j]) if st.lead else (float(s[0, j]), float(s[1, j]))
            branches = fik._branches_f(st, t_f, p_L, par)
            for k, a, e in branches:
                ref_v = fik._violation(fik._SCALAR, st, a, e)
                v, a_k = fik._branch(st, t_f, p_L, par if st.lead else par[k // 2], k)
                assert (v, a_k) == (ref_v, a)
                assert all(
                    math.copysign(1, x) == math.copysign(1, y)
                    for x, y in zip(v, ref_v, strict=True)
                )
                if not st.lead:  # the float and batched forms of a FINGER's branch
                    got = [float(x[k, j]) for x in batched] + [float(excess[k, j])]
                    if NUMPY_IS_LIBM:
                        assert got == [*a, e]
                    else:
                        assert got == pytest.approx([*a, e], rel=0, abs=1e-12)
            assert fik._in_limits(st, t_f, p_L, par) == _reference_in_limits(st, t_f, p_L, par)
        if not st.lead:  # the search's plane work per side as the float branches' own
            plane = fik._finger_plane(st, t_f, p_L)
            for k, a, e in fik._branches_f(st, t_f, p_L, centre):
                ((e3, a_k),) = fik._finger_side(st, p_L, plane, k // 2, centre[k // 2], [k])
                assert (e3, a_k) == (1e3 * e, a)


def _reference_point(st, q, p_L):
    """p_W of p_L at q as it was written before the loop over the links was unrolled."""
    (px, py, pz), x, z, c = p_L, 0.0, st.d0, 0.0
    flex = q[st.lead + 1 :]
    for k, a in enumerate(flex):
        c += a
        cc, sc = math.cos(c), math.sin(c)
        if k < len(flex) - 1:
            x, z = x + st.links[k] * sc, z + st.links[k] * cc
        else:
            x, z = x + px * cc + pz * sc, z + pz * cc - px * sc
    ct, stt = math.cos(q[st.lead]), math.sin(q[st.lead])
    x_P, y_P = ct * x - stt * py, stt * x + ct * py
    R, o = fik._plane_f(st, q[0] if st.lead else 0.0)
    return tuple(R[3 * i] * x_P + R[3 * i + 1] * y_P + R[3 * i + 2] * z + o[i] for i in range(3))


@pytest.mark.parametrize("name", ["index", "thumb"])
def test_the_float_point_and_clip_equal_their_written_out_forms(name: str) -> None:
    finger = allegro_kinematics().finger(name)
    st = fik._structure(finger.chain, finger.kind)
    rng = np.random.default_rng(13)
    for _ in range(200):
        q = rng.uniform(st.lower - 0.3, st.upper + 0.3).tolist()
        p_L = rng.normal(scale=0.02, size=3).tolist()
        assert fik._point_f(st, q, p_L) == _reference_point(st, q, p_L)
        want = [min(max(x, lo), hi) for x, lo, hi in zip(q, st.lo, st.hi, strict=True)]
        assert fik._clip_f(q, st.lo, st.hi) == want


def _reference_in_limits(st, t_W, p_L, s):
    """The in-limit solutions as they were written before the plane work was shared."""
    out, lo_hi = [], list(zip(st.lo, st.hi, strict=True))
    for _, a, excess in fik._branches_f(st, t_W, p_L, s):
        if 1e3 * excess <= fik._TOL and all(
            lo - fik._TOL <= x <= hi + fik._TOL for x, (lo, hi) in zip(a, lo_hi, strict=True)
        ):
            out.append([min(max(x, lo), hi) for x, (lo, hi) in zip(a, lo_hi, strict=True)])
    return out


@pytest.mark.parametrize("name", ["index", "thumb"])
def test_float_and_batched_branches_equal_the_array_form(name: str) -> None:
    """The per-tick float branches and the search's batched ones against the array form."""
    finger = allegro_kinematics().finger(name)
    st = fik._structure(finger.chain, finger.kind)
    rng = np.random.default_rng(6)
    p_L = finger.tip_center_L.tolist()
    for _ in range(40):
        t_W = (
            rng.normal(scale=0.05, size=3)
            + forward_kinematics(finger.chain, rng.uniform(finger.chain.lower, finger.chain.upper))[
                :3, 3
            ]
        )
        s = rng.uniform(-2.0, 2.0, size=(2, 5))
        grids = [s[0], s[0]] if st.lead else [s[0], s[1]]
        ref = _reference_branches(st, t_W, p_L, s[0] if st.lead else grids)
        batched, excess = fik._branches_batched(st, t_W, p_L, grids)
        for k, angles, e in ref:
            np.testing.assert_allclose(excess[k], np.broadcast_to(e, 5), rtol=0, atol=1e-12)
            for got, want in zip(batched, angles, strict=True):
                np.testing.assert_allclose(got[k], np.broadcast_to(want, 5), rtol=0, atol=1e-12)
        for j in range(5):  # the float form, one candidate at a time
            par = float(s[0, j]) if st.lead else (float(s[0, j]), float(s[1, j]))
            for (_, a, e), (_, a_ref, e_ref) in zip(
                fik._branches_f(st, tuple(t_W.tolist()), p_L, par), ref, strict=True
            ):
                assert e == pytest.approx(float(np.broadcast_to(e_ref, 5)[j]), abs=1e-12)
                want = [float(np.broadcast_to(x, 5)[j]) for x in a_ref]
                np.testing.assert_allclose(a, want, rtol=0, atol=1e-12)


def test_the_force_laws_float_stiffness_equals_fingertip_stiffness() -> None:
    from inhand.control.force_law import fingertip_stiffness, force_gain

    hand = allegro_kinematics()
    rng = np.random.default_rng(7)
    for f in hand.fingers:
        for _ in range(20):
            q = rng.uniform(f.chain.lower, f.chain.upper)
            n = rng.normal(size=3)
            n /= np.linalg.norm(n)
            J = point_jacobian(f.chain, q, f.tip_center_L)
            k = fingertip_stiffness(
                J, n, hand.servo_stiffness_nm_per_rad, hand.tip_compliance_m_per_n
            )
            assert force_gain(hand, f, q, n, 1e-4, 0.05) == pytest.approx(0.05 / k, rel=1e-12)


def test_fingertip_states_from_force_readings_equal_the_checked_estimate() -> None:
    """read_fingertips' float path against estimate_fingertip_contact with the sensor frame at
    the dome centre and the 4x4 FK, for valid, weak and invalid readings."""
    from inhand.control.fingertips import read_fingertips
    from inhand.control.interface import Observation
    from inhand.estimation.fingertip_contact import estimate_fingertip_contact
    from inhand.sensors.readings import Force3, JointState
    from inhand.spatial.transforms import make

    hand = allegro_kinematics()
    rng = np.random.default_rng(8)
    for trial in range(20):
        q = rng.uniform(hand.lower, hand.upper)
        forces = {f.sensor: rng.normal(scale=[2.0, 0.01][trial % 2], size=3) for f in hand.fingers}
        readings = {s: Force3(t=0.0, valid=trial % 5 != 0, force_S=v) for s, v in forces.items()}
        obs = Observation(t=0.0, joints=JointState(t=0.0, q=q), q_command=q, readings=readings)
        tips = read_fingertips(hand, obs, min_force_n=0.3)
        for f in hand.fingers:
            ref = estimate_fingertip_contact(
                readings[f.sensor], center_L=f.tip_center_L, radius=f.tip_radius,
                X_LS=make(p=f.tip_center_L), min_force_n=0.3,
            )  # fmt: skip
            X = forward_kinematics(f.chain, q[list(f.joint_indices)])
            got = tips[f.name]
            assert got.contact.valid == ref.valid
            assert got.contact.force_n == pytest.approx(ref.force_n, abs=1e-15)
            np.testing.assert_allclose(got.contact.p_L, ref.p_L, rtol=0, atol=1e-15)
            np.testing.assert_allclose(got.X_WL, X, rtol=0, atol=1e-15)
            p_L = ref.p_L if ref.valid else f.tip_center_L
            np.testing.assert_allclose(got.p_W, X[:3, :3] @ p_L + X[:3, 3], rtol=0, atol=1e-15)
            n_W = X[:3, :3] @ ref.normal_L if ref.valid else np.zeros(3)
            np.testing.assert_allclose(got.normal_W, n_W, rtol=0, atol=1e-15)


def _tilted_chain(axes):
    """A chain through every kind of joint axis: +-x, +-y, +-z and general, turned frames."""
    from inhand.kinematics.chain import RevoluteJoint, SerialChain

    rng = np.random.default_rng(11)
    joints = []
    for i, axis in enumerate(axes):
        X = np.eye(4)
        X[:3, :3] = axis_angle_to_matrix(normalize_axis(rng.normal(size=3)), rng.uniform(-1, 1))
        X[:3, 3] = rng.normal(scale=0.03, size=3)
        joints.append(RevoluteJoint(name=f"j{i}", X_PJ=X, axis_J=np.asarray(axis, dtype=float),
                                    lower=-2.0, upper=2.0))  # fmt: skip
    return SerialChain(name="tilted", joints=tuple(joints))


@pytest.mark.parametrize(
    "axes",
    [
        [(1, 0, 0), (0, -1, 0), (0, 0, 1), (-1, 0, 0), (0, 1, 0), (0, 0, -1)],
        [(0.3, -0.5, 0.8), (0, 0, 1), (1, 2, 3), (0, -1, 0)],
    ],
    ids=["axis-aligned", "general"],
)
def test_float_fk_of_aligned_and_general_axes_equals_the_frame_products(axes) -> None:
    # six turned joints in a row: the rounding of their products adds up to a few 1e-15
    _assert_float_kinematics_match(_tilted_chain(axes), np.random.default_rng(5), atol=1e-14)
