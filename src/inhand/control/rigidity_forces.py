"""Contact force planning by graph rigidity (s3 Sec. II.C): f_c = f_ope + f_int,R + f_int,mu.

A control helper (no controller): from m point contacts with friction it plans the force each
finger applies to the object, all in the hand's base frame B. It knows no object shape: the
contact positions come from the fingertips, the inward normals are the controller's estimates.

- **Grasp matrix** (s3 Eq. 2): ``G = [[I, ..., I], [[p_1 - p_o]x, ..., [p_m - p_o]x]]`` (6 x 3m),
  forces in B, torques about the object's reference point p_o, so ``G f_c`` is the net wrench
  the fingers put on the object.
- **Manipulation force** f_ope: the minimum-norm solution of ``G f = w`` for the wrench w the
  quasi-static object dynamics need (Eq. 2 with V_o' = a, C_o = 0, g_o = -M g: w = M (a - g),
  zero torque; :func:`quasi_static_wrench`). G's null space holds exactly the internal forces
  (those with zero net wrench), so the minimum-norm solution ``G^+ w`` is the one with no
  internal part: it is the least force that carries the load, and the split into manipulation
  and internal forces is unique and orthogonal, leaving every squeeze to the two terms below.
- **Rigidity internal force** f_int,R: pairwise central forces along the graph's edges,
  ``f_int,R = -R(p)^T lambda`` with R of Eq. 3 and lambda >= 0 (N/m): edge (i, j) pulls contact
  i towards j by ``lambda_ij (p_j - p_i)`` and j towards i by the opposite force, a squeeze (the
  paper writes R^T lambda; with R's rows as in Eq. 3 that sign would make lambda >= 0 a pull
  outwards). Each edge's pair of forces is equal, opposite and on one line, so the net wrench is
  zero (``G R^T = 0``: G's rows are rigid velocity fields, which R annihilates). lambda is the
  bounded least-squares fit of every contact's normal component ``n_i . f_int,R,i`` to the
  desired squeeze, with a small ridge term that makes it unique and smooth from tick to tick.
- **Friction internal force** f_int,mu: the minimum-norm internal force (``G f_int,mu = 0``)
  that brings every total force f_c,i into its friction cone about n_i (linearised by a pyramid
  inscribed in the cone of ``(1 - friction_margin) mu``), with normal component between a floor
  and the object's admissible force f_max. A QP over a basis of G's null space, solved by DAQP
  through qpsolvers. When no such force exists the plan is flagged infeasible with a reason and
  holds ``f_ope + f_int,R`` (never raised: it is an expected condition in the loop).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import qpsolvers
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import lsq_linear

from inhand.checks import check_fields, check_int
from inhand.errors import ConfigError
from inhand.spatial.rigidity import ContactGraph, complete_graph, rigidity_matrix

__all__ = [
    "ContactForcePlan",
    "RigidityForceConfig",
    "grasp_matrix",
    "plan_contact_forces",
    "quasi_static_wrench",
]

FloatArray = NDArray[np.float64]

# relative tolerances: G's rank, and how far a QP answer may sit outside its own constraints
_RANK_RTOL = 1e-9
_QP_SLACK = 1e-7
_RIDGE = 1e-3


@dataclass(frozen=True, kw_only=True)
class RigidityForceConfig:
    """Settings of the s3 contact force planner (Sec. II.C).

    Attributes:
        mu: Coulomb friction coefficient between fingertip and object, dimensionless (s3 sets
            it from the material: egg 0.6, cup 0.65).
        friction_margin: fraction of mu held back, in [0, 1): the cones use
            ``(1 - friction_margin) mu``.
        f_max_n: the object's admissible normal force per contact, N (its crush force with a
            margin); every planned normal component stays at or below it.
        squeeze_n: the normal component each contact's rigidity internal force aims at, N.
        floor_n: the least normal component of every total contact force, N (keeps contact).
        pyramid_sides: sides of the pyramid inscribed in each friction cone (>= 3).
        solver: the qpsolvers solver of the friction QP (must be installed).
    """

    mu: float
    friction_margin: float = 0.2
    f_max_n: float
    squeeze_n: float
    floor_n: float = 0.05
    pyramid_sides: int = 8
    solver: str = "daqp"

    def __post_init__(self) -> None:
        check_fields(self, positive=("mu", "f_max_n"), non_negative=("squeeze_n", "floor_n"))
        check_fields(self, non_negative=("friction_margin",))
        check_int(self, "pyramid_sides", minimum=3)
        who = type(self).__name__
        if self.friction_margin >= 1.0:
            raise ConfigError(f"{who}.friction_margin must be < 1, got {self.friction_margin!r}")
        if self.squeeze_n > self.f_max_n:
            raise ConfigError(
                f"{who}.squeeze_n ({self.squeeze_n!r} N) must not exceed f_max_n "
                f"({self.f_max_n!r} N)"
            )
        if self.floor_n >= self.f_max_n:
            raise ConfigError(
                f"{who}.floor_n ({self.floor_n!r} N) must be below f_max_n ({self.f_max_n!r} N)"
            )
        if self.solver not in qpsolvers.available_solvers:
            raise ConfigError(
                f"{who}.solver {self.solver!r} is not installed; "
                f"available: {qpsolvers.available_solvers}"
            )

    @property
    def mu_effective(self) -> float:
        """The cones' friction coefficient, ``(1 - friction_margin) mu``."""
        return (1.0 - self.friction_margin) * self.mu


@dataclass(frozen=True, kw_only=True)
class ContactForcePlan:
    """One plan of s3 Sec. II.C, all forces applied by the fingers on the object, in B.

    Attributes:
        f_ope_B: manipulation force per contact, N, (m, 3).
        f_int_R_B: rigidity internal force per contact, N, (m, 3).
        f_int_mu_B: friction internal force per contact, N, (m, 3) (zeros when infeasible).
        f_c_B: the total ``f_ope + f_int,R + f_int,mu``, N, (m, 3).
        lambda_n_per_m: the edges' squeeze multipliers, N/m, (|E|,), all >= 0.
        normal_forces_n: ``n_i . f_c,i`` per contact, N, (m,).
        feasible: True when f_c carries the wrench with every contact in its cone between the
            floor and f_max.
        reason: why the plan is infeasible ("" when feasible).
        residual_wrench_B: ``G f_c - w``, force N then torque N m about p_o, (6,).
    """

    f_ope_B: FloatArray
    f_int_R_B: FloatArray
    f_int_mu_B: FloatArray
    f_c_B: FloatArray
    lambda_n_per_m: FloatArray
    normal_forces_n: FloatArray
    feasible: bool
    reason: str
    residual_wrench_B: FloatArray


def quasi_static_wrench(mass_kg: float, g_B: ArrayLike, a_B: ArrayLike | None = None) -> FloatArray:
    """w = M (a - g), zero torque: the wrench G f_c must supply (s3 Eq. 2, quasi-static).

    Args:
        mass_kg: the object's measured mass M, kg.
        g_B: gravity in B, m/s^2 (e.g. (0, 0, -9.81) with the palm up and z up).
        a_B: the object's planned acceleration in B, m/s^2 (default 0).
    """
    if not (math.isfinite(mass_kg) and mass_kg >= 0.0):
        raise ConfigError(f"mass_kg must be finite and >= 0 kg, got {mass_kg!r}")
    g = _vec3(g_B, "g_B")
    a = np.zeros(3) if a_B is None else _vec3(a_B, "a_B")
    return np.concatenate([mass_kg * (a - g), np.zeros(3)])


def grasp_matrix(p_BC: ArrayLike, p_BO: ArrayLike) -> FloatArray:
    """G of s3 Eq. 2 for point contacts, (6, 3m): ``G f = (sum f_i, sum (p_i - p_o) x f_i)``.

    Args:
        p_BC: contact positions in B, m, (m, 3).
        p_BO: the object's reference point in B, m, (3,) (torques are taken about it).
    """
    P = _contacts(p_BC)
    r = P - _vec3(p_BO, "p_BO")
    m = len(P)
    G = np.zeros((6, m, 3))
    G[0:3] = np.eye(3)[:, None, :]
    # rows 3..5 of block i are [r_i]x
    G[3, :, 1], G[3, :, 2] = -r[:, 2], r[:, 1]
    G[4, :, 0], G[4, :, 2] = r[:, 2], -r[:, 0]
    G[5, :, 0], G[5, :, 1] = -r[:, 1], r[:, 0]
    return G.reshape(6, 3 * m)


def plan_contact_forces(
    p_BC: ArrayLike,
    p_BO: ArrayLike,
    n_BC: ArrayLike,
    w_B: ArrayLike,
    config: RigidityForceConfig,
    *,
    graph: ContactGraph | None = None,
) -> ContactForcePlan:
    """f_c = f_ope + f_int,R + f_int,mu for m point contacts with friction (s3 Sec. II.C).

    Args:
        p_BC: contact positions in B, m, (m, 3).
        p_BO: the object's reference point in B, m, (3,).
        n_BC: inward contact normal estimates in B, (m, 3) (normalised here).
        w_B: the wrench the fingers must put on the object, force N then torque N m about
            p_o, (6,) (:func:`quasi_static_wrench`).
        config: the planner's settings.
        graph: the contact graph (default: complete on the m contacts, s3 Fig. 3).

    Returns:
        The plan; infeasible plans carry a reason and ``f_c = f_ope + f_int,R``.
    """
    P = _contacts(p_BC)
    m = len(P)
    N = _normals(n_BC, m)
    w = np.asarray(w_B, dtype=float)
    if w.shape != (6,) or not np.all(np.isfinite(w)):
        raise ConfigError(f"w_B must be a finite wrench of shape (6,), got {w_B!r}")
    g = complete_graph(m) if graph is None else graph
    if g.num_vertices != m:
        raise ConfigError(f"graph has {g.num_vertices} vertices for {m} contacts")

    G = grasp_matrix(P, p_BO)
    U, s, Vt = np.linalg.svd(G)  # G = U diag(s) Vt; Vt's last rows span the null space
    rank = int(np.sum(s > _RANK_RTOL * s[0]))
    f_ope = Vt[:rank].T @ ((U[:, :rank].T @ w) / s[:rank])  # G^+ w, minimum norm
    null_basis = Vt[rank:].T  # (3m, 3m - rank), orthonormal
    lam, f_int_R = _rigidity_internal_force(P, N, g, config.squeeze_n)
    base = f_ope + f_int_R

    residual = G @ base - w
    reason = ""
    if np.linalg.norm(residual) > 1e-9 * max(1.0, float(np.linalg.norm(w))):
        reason = (
            f"the contacts cannot carry the wrench (grasp matrix rank {rank} < 6, "
            f"residual {np.linalg.norm(residual):.3g})"
        )
    x = None if reason else _friction_qp(base, N, null_basis, config)
    if x is None:
        if not reason:
            reason = _infeasible_reason(w, m, config)
        f_int_mu = np.zeros(3 * m)
    else:
        f_int_mu = null_basis @ x
    f_c = base + f_int_mu
    F = f_c.reshape(m, 3)
    return ContactForcePlan(
        f_ope_B=f_ope.reshape(m, 3),
        f_int_R_B=f_int_R.reshape(m, 3),
        f_int_mu_B=f_int_mu.reshape(m, 3),
        f_c_B=F,
        lambda_n_per_m=lam,
        normal_forces_n=np.einsum("ij,ij->i", F, N),
        feasible=not reason,
        reason=reason,
        residual_wrench_B=G @ f_c - w,
    )


def _rigidity_internal_force(
    P: FloatArray, N: FloatArray, graph: ContactGraph, squeeze_n: float
) -> tuple[FloatArray, FloatArray]:
    """lambda >= 0 and f_int,R = -R^T lambda (3m,), normals fitted to the squeeze by least
    squares with a small ridge (s3 Sec. II.C, "constrained least-squares")."""
    m, k = len(P), graph.num_edges
    if k == 0 or squeeze_n == 0.0:
        return np.zeros(k), np.zeros(3 * m)
    RT = rigidity_matrix(P, graph).T  # (3m, k)
    # row i of A: n_i . (f_int,R)_i per unit lambda
    A = -np.einsum("ij,ijk->ik", N, RT.reshape(m, 3, k))
    ridge = _RIDGE * float(np.linalg.norm(A, 2))
    A_aug = np.vstack([A, ridge * np.eye(k)])
    b_aug = np.concatenate([np.full(m, float(squeeze_n)), np.zeros(k)])
    lam = np.asarray(lsq_linear(A_aug, b_aug, bounds=(0.0, np.inf), method="bvls").x)
    return lam, -RT @ lam


def _friction_qp(
    base: FloatArray, N: FloatArray, Z: FloatArray, config: RigidityForceConfig
) -> FloatArray | None:
    """z minimising ||Z z|| with every ``base_i + (Z z)_i`` in its cone, floor <= normal <=
    f_max; None when infeasible. Z is an orthonormal basis of G's null space, so Z z is an
    internal force and ||Z z|| = ||z||."""
    m, nz = len(N), Z.shape[1]
    C, h = _constraint_rows(N, config), _constraint_bounds(config)  # C_i f_i <= h
    rhs = (h[None, :] - np.einsum("irk,ik->ir", C, base.reshape(m, 3))).reshape(-1)
    slack = _QP_SLACK * max(1.0, config.f_max_n)
    if nz == 0:
        return np.zeros(0) if np.all(rhs >= -slack) else None
    A = np.einsum("irk,ikz->irz", C, Z.reshape(m, 3, nz)).reshape(len(rhs), nz)
    z = qpsolvers.solve_qp(np.eye(nz), np.zeros(nz), A, rhs, solver=config.solver)
    if z is None or not np.all(np.isfinite(z)) or np.any(A @ z - rhs > slack):
        return None
    return np.asarray(z, dtype=float)


def _constraint_rows(N: FloatArray, config: RigidityForceConfig) -> FloatArray:
    """Rows C (m, s + 2, 3) with C_i f <= h (:func:`_constraint_bounds`): the s faces of the
    pyramid inscribed in the cone of mu_eff about n_i (t . f <= mu_eff cos(pi / s) n . f for the
    face normals t), then -n . f <= -floor and n . f <= f_max."""
    s = config.pyramid_sides
    T1, T2 = _tangents(N)
    ang = 2.0 * np.pi * (np.arange(s) + 0.5) / s
    t = np.cos(ang)[None, :, None] * T1[:, None, :] + np.sin(ang)[None, :, None] * T2[:, None, :]
    faces = t - config.mu_effective * math.cos(math.pi / s) * N[:, None, :]
    return np.concatenate([faces, -N[:, None, :], N[:, None, :]], axis=1)


def _constraint_bounds(config: RigidityForceConfig) -> FloatArray:
    """h (s + 2,): 0 for the pyramid's faces, then -floor and f_max, N."""
    return np.concatenate([np.zeros(config.pyramid_sides), [-config.floor_n, config.f_max_n]])


def _tangents(N: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Two unit tangents per normal, (m, 3) each, orthonormal with n."""
    helper = np.where(np.abs(N[:, [0]]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    T1 = np.cross(N, helper)
    T1 /= np.linalg.norm(T1, axis=1, keepdims=True)
    return T1, np.cross(N, T1)


def _infeasible_reason(w: FloatArray, m: int, config: RigidityForceConfig) -> str:
    """Why the friction QP found no internal force, with the numbers that say it."""
    friction = m * config.mu_effective * config.f_max_n
    return (
        "friction QP infeasible: no internal force puts every contact inside its cone "
        f"(mu_eff {config.mu_effective:.3g}) with normal force in [{config.floor_n:.3g}, "
        f"{config.f_max_n:.3g}] N; load force {np.linalg.norm(w[:3]):.3g} N, while {m} contacts "
        f"at f_max give at most {friction:.3g} N of friction"
    )


def _vec3(v: ArrayLike, name: str) -> FloatArray:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} must be a finite vector of shape (3,), got {v!r}")
    return a


def _contacts(p: ArrayLike) -> FloatArray:
    a = np.asarray(p, dtype=float)
    if a.ndim != 2 or a.shape[1] != 3 or len(a) == 0 or not np.all(np.isfinite(a)):
        raise ConfigError(f"p_BC must be finite contact positions (m >= 1, 3), got {a.shape}")
    return a


def _normals(n: ArrayLike, m: int) -> FloatArray:
    a = np.asarray(n, dtype=float)
    if a.shape != (m, 3) or not np.all(np.isfinite(a)):
        raise ConfigError(f"n_BC must be finite normals of shape ({m}, 3), got shape {a.shape}")
    norm = np.linalg.norm(a, axis=1, keepdims=True)
    if np.any(norm < 1e-9):
        raise ConfigError(f"n_BC holds a zero normal: {a!r}")
    return np.asarray(a / norm, dtype=float)
