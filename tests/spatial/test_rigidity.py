"""The rigid contact framework of s3 (Sec. II.B, Eq. 3) and TRD (Sec. III.B.1)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from inhand.errors import ConfigError
from inhand.spatial.rigidity import (
    ContactGraph,
    complete_graph,
    edge_lengths,
    is_infinitesimally_rigid,
    project_to_rigid,
    rigid_velocity_fields,
    rigidity_matrix,
    total_relative_deviation_pct,
)
from inhand.spatial.rotations import so3_exp

coord = st.floats(-0.1, 0.1, allow_nan=False, allow_infinity=False)
rate = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)
vec3 = st.tuples(rate, rate, rate).map(np.array)


def points(m_min: int = 1, m_max: int = 7) -> st.SearchStrategy[np.ndarray]:
    return st.integers(m_min, m_max).flatmap(
        lambda m: st.lists(st.tuples(coord, coord, coord), min_size=m, max_size=m).map(np.array)
    )


def _rank_is_clear(R: np.ndarray) -> bool:
    """No singular value of R in the grey zone (1e-12, 1e-6) x the largest: every one is
    either rounding noise or well above the projection's rcond."""
    if R.size == 0:
        return True
    sv = np.linalg.svd(R, compute_uv=False)
    if sv[0] == 0.0:
        return True
    rel = sv / sv[0]
    return not bool(np.any((rel > 1e-12) & (rel < 1e-6)))


def rigid_field(p: np.ndarray, w: np.ndarray, u: np.ndarray) -> np.ndarray:
    return np.cross(w, p) + u


def test_complete_graph_k4_has_the_six_edges_of_fig_3() -> None:
    g = complete_graph(4)
    assert g.num_edges == 6
    assert set(g.edges) == {(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)}
    assert complete_graph(1).edges == ()


def test_rigidity_matrix_rows() -> None:
    p = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 3.0], [0.5, -1.0, 0.25]])
    g = ContactGraph(num_vertices=3, edges=((0, 1), (2, 1)))
    R = rigidity_matrix(p, g)
    assert R.shape == (2, 9)
    assert np.array_equal(R[0], [-1.0, -2.0, -3.0, 1.0, 2.0, 3.0, 0.0, 0.0, 0.0])
    assert np.array_equal(R[1], [0.0, 0.0, 0.0, 0.5, 3.0, 2.75, -0.5, -3.0, -2.75])


@given(points(), vec3, vec3)
def test_every_rigid_field_satisfies_eq_3(p: np.ndarray, w: np.ndarray, u: np.ndarray) -> None:
    g = complete_graph(len(p))
    R = rigidity_matrix(p, g)
    assert np.allclose(R @ rigid_field(p, w, u).reshape(-1), 0.0, atol=1e-12)
    # the basis of rigid fields spans the same fields
    assert np.allclose(R @ rigid_velocity_fields(p), 0.0, atol=1e-12)


@given(points(2), vec3, vec3, st.data())
@settings(max_examples=60)
def test_projection_is_idempotent_nearest_and_keeps_rigid_fields(
    p: np.ndarray, w: np.ndarray, u: np.ndarray, data: st.DataObject
) -> None:
    g = complete_graph(len(p))
    R = rigidity_matrix(p, g)
    # The properties hold where the rank is clear: contacts a nanometre apart, or off a line by
    # one, make singular values between zero and the projection's cut-off (rcond 1e-10), and
    # there which motions keep the edges is a matter of rounding (coincident contacts are the
    # explicit case below).
    assume(_rank_is_clear(R))
    v = np.array(data.draw(st.lists(st.tuples(rate, rate, rate), min_size=len(p), max_size=len(p))))
    Pv = project_to_rigid(p, g, v)
    scale = 1.0 + np.abs(v).max()
    assert np.allclose(R @ Pv.reshape(-1), 0.0, atol=1e-9 * scale)
    assert np.allclose(project_to_rigid(p, g, Pv), Pv, atol=1e-9 * scale)
    # nearest: the removed part is orthogonal to every velocity that keeps the edges
    assert np.allclose((v - Pv).reshape(-1) @ rigid_velocity_fields(p), 0.0, atol=1e-9 * scale)
    vr = rigid_field(p, w, u)
    assert np.allclose(project_to_rigid(p, g, vr), vr, atol=1e-9 * (1.0 + np.abs(vr).max()))


def test_projection_removes_a_pure_stretch() -> None:
    p = np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0]])
    g = complete_graph(2)
    v = np.array([[-1.0, 0.3, 0.0], [1.0, 0.3, 0.2]])
    # the stretch along the edge goes, the common shift along it stays, the side motion stays
    assert np.allclose(project_to_rigid(p, g, v), [[0.0, 0.3, 0.0], [0.0, 0.3, 0.2]])


@pytest.mark.parametrize(
    ("p", "edges", "rigid"),
    [
        ([[0, 0, 0]], (), True),
        ([[0, 0, 0], [1, 0, 0]], ((0, 1),), True),
        ([[0, 0, 0], [1, 0, 0]], (), False),
        ([[0, 0, 0], [0, 0, 0]], ((0, 1),), False),  # coincident: a zero row
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], "K", True),  # triangle: 3 = 3m - 6
        ([[0, 0, 0], [1, 0, 0], [2, 0, 0]], "K", False),  # collinear: bends off the line
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.2, 0.3, 1]], "K", True),  # tetrahedron
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], "K", False),  # coplanar K4 flexes
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.2, 0.3, 1]], ((0, 1), (1, 2), (2, 3)), False),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.2, 0.3, 1], [0.7, -0.4, 0.5]], "K", True),
    ],
)
def test_infinitesimal_rigidity(p: list[list[float]], edges: object, rigid: bool) -> None:
    pts = np.array(p, dtype=float) * 0.03
    g = (
        complete_graph(len(pts))
        if edges == "K"
        else ContactGraph(num_vertices=len(pts), edges=edges)  # type: ignore[arg-type]
    )
    assert is_infinitesimally_rigid(pts, g) is rigid


def test_general_position_k4_has_rank_3m_minus_6() -> None:
    p = np.random.default_rng(3).uniform(-0.05, 0.05, (4, 3))
    assert np.linalg.matrix_rank(rigidity_matrix(p, complete_graph(4))) == 6


@given(points(2), vec3, vec3)
def test_trd_is_zero_under_rigid_motion(p: np.ndarray, axis: np.ndarray, t: np.ndarray) -> None:
    g = complete_graph(len(p))
    d0 = edge_lengths(p, g)
    if np.any(d0 < 1e-6):
        return
    moved = p @ so3_exp(axis).T + t
    assert float(total_relative_deviation_pct(edge_lengths(moved, g), d0)) < 1e-6


@given(st.floats(-0.5, 2.0))
def test_trd_of_a_uniform_stretch_is_exact(s: float) -> None:
    p = np.array([[0.0, 0.0, 0.0], [0.04, 0.0, 0.0], [0.0, 0.03, 0.0], [0.01, 0.01, 0.05]])
    g = complete_graph(4)
    d0 = edge_lengths(p, g)
    stretched = p.mean(axis=0) + (1.0 + s) * (p - p.mean(axis=0))
    # each of the six edges changes by |s| of its length
    assert float(total_relative_deviation_pct(edge_lengths(stretched, g), d0)) == pytest.approx(
        6 * abs(s) * 100.0, abs=1e-9
    )


def test_trd_of_one_stretched_edge_and_over_time() -> None:
    p = np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.0, 0.05, 0.0]])
    g = complete_graph(3)
    d0 = edge_lengths(p, g)
    q = p.copy()
    q[2, 1] += 0.005  # edge (0, 2) +10 %, edge (1, 2) from 50 sqrt(2) to sqrt(50^2 + 55^2) mm
    expected = 10.0 + (np.hypot(0.05, 0.055) / np.hypot(0.05, 0.05) - 1.0) * 100.0
    trd = total_relative_deviation_pct(np.stack([d0, edge_lengths(q, g)]), d0)
    assert trd.shape == (2,)
    assert trd[0] == 0.0
    assert trd[1] == pytest.approx(expected, rel=1e-12)


def test_bad_inputs_name_the_value() -> None:
    with pytest.raises(ConfigError, match="more than once"):
        ContactGraph(num_vertices=3, edges=((0, 1), (1, 0)))
    with pytest.raises(ConfigError, match=r"\(0, 3\)"):
        ContactGraph(num_vertices=3, edges=((0, 3),))
    with pytest.raises(ConfigError, match="num_vertices"):
        ContactGraph(num_vertices=0, edges=())
    with pytest.raises(ConfigError, match="4 points but the graph has 3"):
        rigidity_matrix(np.zeros((4, 3)), complete_graph(3))
    with pytest.raises(ConfigError, match="d0"):
        total_relative_deviation_pct([1.0, 1.0], [1.0, 0.0])
