"""The rigid contact framework of s3 (Section II.B, Eq. 3) and its TRD metric (Section III.B.1).

The contacts are the vertices V = {0, ..., m-1} of a graph G = (V, E) whose edges (i, j) fix the
distances ||p_i - p_j||. Differentiating d_ij^2 = ||p_i - p_j||^2 gives one row per edge of the
rigidity matrix R(p) (|E| x 3m)::

    (p_i - p_j) . (v_i - v_j) = 0   <=>   row_ij = [0 .. (p_i - p_j) .. (p_j - p_i) .. 0]
                                                      block i         block j

so s3 Eq. 3, ``R(p) v = 0``, keeps every edge length constant to first order. Every rigid-body
velocity field v_i = w x p_i + u satisfies it. The framework is *infinitesimally rigid* when
these are the only solutions, i.e. rank R = 3m - dim(rigid fields of the points):

- m >= 3 points not all on one line: the rigid fields span 6 dimensions, rank R = 3m - 6;
- one point: 3 (translations), rank 0 (rigid, trivially);
- two distinct points: 5 (the spin about their line moves neither), rank 1: one edge;
- m >= 3 collinear points: 5, so rank 3m - 5 would be needed but R has rank <= m - 1 (every
  row lies along the line): never infinitesimally rigid (the points can bend off the line to
  first order); coincident points give a zero row and are not rigid either.

Positions are in any one frame (the hand's base frame B in s3), m; velocities in m/s.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.errors import ConfigError

__all__ = [
    "ContactGraph",
    "complete_graph",
    "edge_lengths",
    "is_infinitesimally_rigid",
    "project_to_rigid",
    "rigid_velocity_fields",
    "rigidity_matrix",
    "total_relative_deviation_pct",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class ContactGraph:
    """The contact graph G = (V, E) of s3 Sec. II.B.

    Attributes:
        num_vertices: m, the number of contacts (vertices 0 .. m-1).
        edges: the distance constraints as index pairs (i, j), i != j, each pair at most once
            (in either order).
    """

    num_vertices: int
    edges: tuple[tuple[int, int], ...]

    def __post_init__(self) -> None:
        m = self.num_vertices
        if isinstance(m, bool) or not isinstance(m, int | np.integer) or m < 1:
            raise ConfigError(f"ContactGraph.num_vertices must be an integer >= 1, got {m!r}")
        seen: set[frozenset[int]] = set()
        for edge in self.edges:
            if len(edge) != 2 or not all(isinstance(k, int | np.integer) for k in edge):
                raise ConfigError(f"ContactGraph.edges holds {edge!r}, not a pair of indices")
            i, j = int(edge[0]), int(edge[1])
            if not (0 <= i < m and 0 <= j < m) or i == j:
                raise ConfigError(
                    f"ContactGraph.edges holds {edge!r}: need two different indices in [0, {m})"
                )
            key = frozenset((i, j))
            if key in seen:
                raise ConfigError(f"ContactGraph.edges holds {edge!r} more than once")
            seen.add(key)

    @property
    def num_edges(self) -> int:
        """|E|."""
        return len(self.edges)

    def index_arrays(self) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        """The edges' first and second indices as two integer arrays, each (|E|,)."""
        if not self.edges:
            return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)
        e = np.asarray(self.edges, dtype=np.intp)
        return e[:, 0], e[:, 1]


def complete_graph(m: int) -> ContactGraph:
    """K_m: every pair of the m contacts joined (s3 Fig. 3 for m = 4: six edges)."""
    return ContactGraph(num_vertices=m, edges=tuple(combinations(range(m), 2)))


def _points(p: ArrayLike, graph: ContactGraph | None = None, name: str = "p") -> FloatArray:
    a = np.asarray(p, dtype=float)
    if a.ndim != 2 or a.shape[1] != 3 or not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} must be finite points of shape (m, 3), got shape {a.shape}")
    if graph is not None and a.shape[0] != graph.num_vertices:
        raise ConfigError(
            f"{name} holds {a.shape[0]} points but the graph has {graph.num_vertices} vertices"
        )
    return a


def rigidity_matrix(p: ArrayLike, graph: ContactGraph) -> FloatArray:
    """R(p) of s3 Eq. 3, shape (|E|, 3m), m (see the module docstring for its rows).

    Args:
        p: contact positions, m, shape (m, 3).
        graph: the contact graph on those m points.
    """
    P = _points(p, graph)
    m, k = graph.num_vertices, graph.num_edges
    i, j = graph.index_arrays()
    d = P[i] - P[j]  # (k, 3)
    R = np.zeros((k, m, 3))
    rows = np.arange(k)
    R[rows, i] = d
    R[rows, j] = -d
    return R.reshape(k, 3 * m)


def rigid_velocity_fields(p: ArrayLike) -> FloatArray:
    """A basis of the rigid-body velocity fields of the points, shape (3m, 6).

    Column c is the stacked field v_i = u + w x (p_i - p_bar) for the unit twist (u, w) = e_c,
    with p_bar the centroid; rotations are scaled by the points' spread so both halves have the
    same size (the span, hence the rank, does not change).
    """
    P = _points(p)
    c = P - P.mean(axis=0)
    scale = float(np.max(np.linalg.norm(c, axis=1))) if len(P) > 1 else 0.0
    c = c / scale if scale > 0.0 else c
    m = len(P)
    T = np.zeros((m, 3, 6))
    T[:, :, :3] = np.eye(3)
    # w x c = -[c]x w: the columns of -[c_i]x
    T[:, 0, 4], T[:, 0, 5] = c[:, 2], -c[:, 1]
    T[:, 1, 3], T[:, 1, 5] = -c[:, 2], c[:, 0]
    T[:, 2, 3], T[:, 2, 4] = c[:, 1], -c[:, 0]
    return T.reshape(3 * m, 6)


def _rank(A: FloatArray, rtol: float) -> int:
    if A.size == 0:
        return 0
    s = np.linalg.svd(A, compute_uv=False)
    return int(np.sum(s > rtol * s[0])) if s[0] > 0.0 else 0


def is_infinitesimally_rigid(p: ArrayLike, graph: ContactGraph, *, rtol: float = 1e-8) -> bool:
    """True when the only solutions of R(p) v = 0 (s3 Eq. 3) are rigid-body motions.

    That is rank R = 3m - dim(rigid fields): 3m - 6 for m >= 3 points not on one line, 0 for one
    point, 1 for two distinct points; collinear (m >= 3) or coincident points are never rigid
    (module docstring). Ranks count singular values above ``rtol`` times the largest, so nearly
    collinear points read as collinear.
    """
    P = _points(p, graph)
    R = rigidity_matrix(P, graph)
    dof = _rank(rigid_velocity_fields(P), rtol)
    return _rank(R, rtol) == 3 * len(P) - dof


def project_to_rigid(
    p: ArrayLike, graph: ContactGraph, v: ArrayLike, *, rcond: float = 1e-10
) -> FloatArray:
    """The velocities nearest to v (least squares over all 3m components) with R(p) v = 0.

    The orthogonal projection onto the null space of R (s3 Eq. 3): ``v - R^+ R v``, computed as
    v less the minimum-norm least-squares solution x of ``R x = R v``. It is idempotent and leaves
    every field that keeps the edge lengths (rigid fields, and any flex of a non-rigid graph)
    unchanged. Singular values below ``rcond`` times the largest count as zero.

    Args:
        p: contact positions, m, shape (m, 3).
        graph: the contact graph.
        v: fingertip velocities, m/s, shape (m, 3).

    Returns:
        The projected velocities, m/s, shape (m, 3).
    """
    P = _points(p, graph)
    V = _points(v, graph, name="v")
    if graph.num_edges == 0:
        return V.copy()
    R = rigidity_matrix(P, graph)
    x = np.linalg.lstsq(R, R @ V.reshape(-1), rcond=rcond)[0]
    return np.asarray(V - x.reshape(V.shape), dtype=float)


def edge_lengths(p: ArrayLike, graph: ContactGraph) -> FloatArray:
    """d_ij = ||p_i - p_j|| for every edge, m, shape (|E|,)."""
    P = _points(p, graph)
    i, j = graph.index_arrays()
    return np.asarray(np.linalg.norm(P[i] - P[j], axis=1), dtype=float)


def total_relative_deviation_pct(d: ArrayLike, d0: ArrayLike) -> FloatArray:
    """TRD of s3 Sec. III.B.1: sum over edges of |d_ij - d0_ij| / d0_ij, times 100, %.

    Args:
        d: edge lengths now, m, shape (..., |E|) (leading axes, e.g. time, are kept).
        d0: the initial edge lengths, m, shape (|E|,), all > 0.

    Returns:
        TRD, %, shape (...) (a 0-d array for one configuration).
    """
    D = np.asarray(d, dtype=float)
    D0 = np.asarray(d0, dtype=float)
    if D0.ndim != 1 or D.shape[-1:] != D0.shape:
        raise ConfigError(f"d (shape {D.shape}) must end in the shape of d0 {D0.shape}")
    if not (np.all(np.isfinite(D0)) and np.all(D0 > 0.0)):
        raise ConfigError(f"initial edge lengths d0 must be finite and > 0 m, got {D0!r}")
    return np.asarray(np.sum(np.abs(D - D0) / D0, axis=-1) * 100.0, dtype=float)
