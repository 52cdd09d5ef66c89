"""Object-pose tracking by rolling contact on a circular hand (s5 Section 4, Algorithm 1).

Frames (planar, all poses are ``[x, y, theta]`` in m, m, rad): W is the plane's fixed frame
(s5's common frame {0}); H is one hand's frame (s5's {1} or {2}), at the centre of its
circular rim of radius r0; frame 3 is the object's frame. ``X_W3_0`` is the object pose at t0
(e.g. from vision), ``X_WH_0`` and ``X_WH_t`` the hand pose at t0 and t from the arm's forward
kinematics, and ``(f_H, tau_H)`` the wrench the object exerts on the hand, in H, about the hand
centre (see :mod:`inhand.estimation.wrench_contact`).

Algorithm 1: with ``alpha_t = alpha*(f_H, tau_H)`` and ``d = alpha_t - alpha_0`` (wrapped to
(-pi, pi]), the object's pose relative to the hand rolls as::

    X_H3_t = Trn(-r0 d t(alpha_t)) Rot(d) X_H3_0,      X_H3_0 = X_WH_0^-1 X_W3_0
    X_W3_t = X_WH_t X_H3_t

i.e. a rotation by d about the hand centre, then a back-shift along the new contact tangent by
the rolled arc length. This is exactly the relative motion of a straight side rolling on the
rim without slip: the object's material point at the contact has zero velocity relative to the
hand all along the path (checked in the tests on an independently generated rolling motion).

What the rolling assumption needs (the tracker cannot tell when they fail):

- **No slip.** The arc length rolled on the rim equals the distance travelled along the object
  side; any sliding or creep shows up one-to-one as position error along the side, and is not
  in the covariance. In MuJoCo this needs tuned contacts (FACTS, s5: elliptic cones, high
  impratio, stiff solref; rolling friction off, condim 3).
- **No loss of contact.** alpha is integrated from t0, so the contact must persist between t0
  and t; after a break of contact the relation to ``alpha_0`` is lost and tracking must be
  re-initialised from a new pose measurement.
- **A straight object side** on each hand, touching the rim at one point, for the whole motion
  (the contact may not reach a vertex or another side), a rigid object and a rigid circular
  rim of known radius r0 (penetration shrinks the effective radius).
- **Less than a half turn of rolling** from t0: alpha* is an absolute angle on the rim, so the
  rolled angle is taken as ``wrap(alpha_t - alpha_0)`` in (-pi, pi]; a roll past +-pi would be
  read as the opposite roll (re-initialise before that).
- **A pure contact force** (no contact moment) pushing into the hand, in the plane, and
  quasi-static motion, so that the wrist wrench is the contact wrench (the hand's own weight and
  inertia compensated).

Uncertainty. The covariance of one hand's pose estimate is the sum of independent terms:

1. **The wrench at t** (Eqs. 11-13): the pose depends on the wrench only through alpha_t, so
   the Jacobian ``J_W = (d pose/d alpha_t) (d alpha*/d W)^T`` of Eq. 12 has rank 1 and
   ``J_W Sigma_W J_W^T`` (Eq. 13) is singular.
2. **The initial contact angle alpha_h0** (beyond the paper, which treats it as exact): it is
   estimated once from the wrench at t0, so its error is one constant bias over the whole track,
   fully correlated in time. Its variance ``g0^T Sigma_W0 g0`` (``g0 = d alpha*/d W`` at t0,
   ``Sigma_W0`` the covariance of the wrench used at t0: ``Sigma_W / n`` for a mean of n
   independent samples) is carried in :class:`HapticTrackInit` and propagated here through
   ``d pose/d alpha_h0`` (:func:`initial_angle_jacobian`), a second direction: together with 1.
   the covariance has rank 2 once the object has rolled (at d = 0 the two directions are
   opposite).
3. **Contact model error** (optional): ``slip_std_m`` along the contact tangent (the object
   side: creep of the soft contact, which Algorithm 1 takes as zero), ``normal_std_m`` along the
   contact normal (penetration changes), and ``cov_floor``, a diagonal floor. Their sizes are
   not the method's but the contact's: measure them (the haptic-dual experiment does, against
   truth, on calibration seeds) rather than pick them.

Not included here: the initial object pose ``X_W3_0`` is taken as exact. Its error is common to
all hands, so it belongs after fusing them, not in each hand's covariance:
:mod:`inhand.estimation.haptic_tracker` adds it there (and to each hand's reported covariance).
The hand pose from the encoders is exact too (its error enters ``X_WH_0`` and ``X_WH_t``; add it
through the arm's Jacobian if the encoders are noisy).

The tracker's loop uses the same math in plain floats (:mod:`inhand.estimation.haptic_floats`);
these functions check their inputs and are the reference it is tested against.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.checks import check_fields
from inhand.errors import ConfigError, SensorError
from inhand.estimation.wrench_contact import (
    DEFAULT_MIN_FORCE_N,
    DEFAULT_RATIO_TOL,
    CircularContact,
    contact_angle_gradient,
    estimate_circular_contact,
)
from inhand.spatial.se2 import rot2, se2_from_params, se2_inv, se2_params, wrap_angle

__all__ = [
    "HandPoseEstimate",
    "HapticTrackInit",
    "check_covariance",
    "estimate_object_pose",
    "init_haptic_track",
    "initial_angle_jacobian",
    "track_object_pose",
    "tracking_jacobian",
]

FloatArray = NDArray[np.float64]


def _frozen_pose(v: ArrayLike, name: str) -> FloatArray:
    se2_from_params(v, name=name)  # validates: a finite (3,) vector
    a = np.array(v, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class HapticTrackInit:
    """The initial hand-object configuration of one hand (Algorithm 1's "Require" line).

    Attributes:
        alpha_h0_rad: contact angle on the hand's rim at t0, rad (Eq. 4 at t0).
        X_W3_0: object pose [x, y, theta] at t0 in W, m, m, rad, shape (3,).
        X_WH_0: hand pose [x, y, theta] at t0 in W, m, m, rad, shape (3,).
        alpha_h0_var_rad2: variance of alpha_h0, rad^2, >= 0 (0: taken as exact, as s5 does).
    """

    alpha_h0_rad: float
    X_W3_0: FloatArray
    X_WH_0: FloatArray
    alpha_h0_var_rad2: float = 0.0

    def __post_init__(self) -> None:
        check_fields(self, non_negative=("alpha_h0_var_rad2",), finite=("alpha_h0_rad",))
        object.__setattr__(self, "alpha_h0_rad", float(self.alpha_h0_rad))
        object.__setattr__(self, "alpha_h0_var_rad2", float(self.alpha_h0_var_rad2))
        object.__setattr__(self, "X_W3_0", _frozen_pose(self.X_W3_0, "X_W3_0"))
        object.__setattr__(self, "X_WH_0", _frozen_pose(self.X_WH_0, "X_WH_0"))

    @property
    def X_H3_0(self) -> FloatArray:
        """The object's pose in the hand frame at t0 as a 3x3 SE(2) matrix (Phi'_30)."""
        return se2_inv(se2_from_params(self.X_WH_0)) @ se2_from_params(self.X_W3_0)


@dataclass(frozen=True)
class HandPoseEstimate:
    """One hand's estimate of the object pose in W (Algorithm 1 + Eq. 13), or a fused one.

    Attributes:
        valid: False when the hand had no usable contact (the other fields are then zeros).
        pose: object pose [x, y, theta] in W, m, m, rad (theta in (-pi, pi]), shape (3,).
        cov: covariance of pose, (m^2, m^2, rad^2 on the diagonal), shape (3, 3), symmetric PSD.
        delta_alpha_rad: rolled angle alpha_t - alpha_0 on the rim, rad (0 when not valid or
            fused).
    """

    valid: bool
    pose: FloatArray
    cov: FloatArray
    delta_alpha_rad: float = 0.0

    def __post_init__(self) -> None:
        pose = np.array(self.pose, dtype=float)
        cov = np.array(self.cov, dtype=float)
        if pose.shape != (3,) or cov.shape != (3, 3):
            raise ConfigError(
                f"pose must have shape (3,) and cov (3, 3), got {pose.shape} and {cov.shape}"
            )
        if not (np.all(np.isfinite(pose)) and np.all(np.isfinite(cov))):
            raise ConfigError(f"pose and cov must be finite, got {pose!r} and {cov!r}")
        object.__setattr__(self, "pose", pose)
        object.__setattr__(self, "cov", cov)


def check_covariance(S: ArrayLike, k: int, name: str = "cov") -> FloatArray:
    """A validated, symmetrised copy of a k x k covariance matrix.

    Raises:
        ConfigError: S is not a finite (k, k) array, is not symmetric (to 1e-9 relative), or
            has an eigenvalue below -1e-9 times its largest (not positive semi-definite).
    """
    M = np.asarray(S, dtype=float)
    if M.shape != (k, k) or not np.all(np.isfinite(M)):
        raise ConfigError(f"{name} must be a finite ({k}, {k}) covariance, got {S!r}")
    scale = max(float(np.max(np.abs(M))), np.finfo(float).tiny)
    if np.max(np.abs(M - M.T)) > 1e-9 * scale:
        raise ConfigError(f"{name} must be symmetric, got {M.tolist()}")
    M = 0.5 * (M + M.T)
    eig = np.linalg.eigvalsh(M)
    if eig[0] < -1e-9 * max(float(eig[-1]), 0.0):
        raise ConfigError(
            f"{name} must be positive semi-definite, got eigenvalues {eig.tolist()} of {M.tolist()}"
        )
    return M


def init_haptic_track(
    f_H0: ArrayLike,
    tau_H0: float,
    X_W3_0: ArrayLike,
    X_WH_0: ArrayLike,
    r0_m: float,
    *,
    Sigma_W0: ArrayLike | None = None,
    min_force_n: float = DEFAULT_MIN_FORCE_N,
    ratio_tol: float = DEFAULT_RATIO_TOL,
) -> HapticTrackInit:
    """The initial configuration from the wrench at t0 and the poses at t0 (alpha_h0 by Eq. 4).

    Args:
        f_H0: force the object exerts on the hand at t0, in H, N, shape (2,).
        tau_H0: its torque about the hand centre, N m.
        X_W3_0: object pose at t0 in W, [x, y, theta], shape (3,).
        X_WH_0: hand pose at t0 in W, [x, y, theta], shape (3,).
        r0_m: hand radius, m, > 0.
        Sigma_W0: covariance of (f_H0, tau_H0) as in Eq. 11, shape (3, 3): ``Sigma_W / n`` when
            they are the mean of n independent samples. Gives ``alpha_h0_var_rad2 =
            g^T Sigma_W0 g`` with ``g = d alpha*/d W`` at t0. None: alpha_h0 taken as exact.
        min_force_n, ratio_tol: as in :func:`estimate_circular_contact`.

    Raises:
        ConfigError: bad shapes or values, a non-symmetric or non-PSD Sigma_W0.
        SensorError: a non-finite wrench, no valid contact at t0, or (with Sigma_W0) a purely
            tangential force at t0.
    """
    contact = estimate_circular_contact(
        f_H0, tau_H0, r0_m, min_force_n=min_force_n, ratio_tol=ratio_tol
    )
    if not contact.valid:
        raise SensorError(
            f"no valid contact at t0 to initialise tracking from: |f|={contact.force_norm_n!r} N "
            f"(min {min_force_n!r} N), tau={tau_H0!r} N m, r0={r0_m!r} m"
        )
    var0 = 0.0
    if Sigma_W0 is not None:
        g0 = contact_angle_gradient(f_H0, tau_H0, r0_m)
        var0 = float(g0 @ check_covariance(Sigma_W0, 3, "Sigma_W0") @ g0)
    return HapticTrackInit(
        alpha_h0_rad=contact.alpha_rad,
        X_W3_0=np.asarray(X_W3_0, dtype=float),
        X_WH_0=np.asarray(X_WH_0, dtype=float),
        alpha_h0_var_rad2=var0,
    )


def _contact(
    f_H: ArrayLike, tau_H: float, r0_m: float, min_force_n: float, ratio_tol: float
) -> CircularContact:
    contact = estimate_circular_contact(
        f_H, tau_H, r0_m, min_force_n=min_force_n, ratio_tol=ratio_tol
    )
    if not contact.valid:
        raise SensorError(
            f"no valid contact on the hand: |f|={contact.force_norm_n!r} N (min "
            f"{min_force_n!r} N), tau={tau_H!r} N m, r0={r0_m!r} m; use estimate_object_pose "
            "for a validity flag instead"
        )
    return contact


def _rolled_pose(
    init: HapticTrackInit, X_WH_t: ArrayLike, alpha_t: float, r0: float
) -> tuple[FloatArray, FloatArray, float, FloatArray]:
    """Algorithm 1: the object pose in W, d pose/d alpha_t (3,), delta alpha, d pose/d alpha_0.

    With ``p' = R(d) p0 - r0 d t(alpha_t)``, ``theta' = theta0 + d`` and ``d = alpha_t -
    alpha_0``: ``d p'/d d = J R(d) p0 - r0 t`` (J the +90 deg rotation), and alpha_t also moves
    the tangent, ``-r0 d t'(alpha_t) = r0 d n``. So ``d pose/d alpha_0 = -d pose/d d`` and
    ``d pose/d alpha_t = d pose/d d + [R_WH r0 d n, 0]``.
    """
    T_WH = se2_from_params(X_WH_t, name="X_WH_t")
    X_H30 = init.X_H3_0
    d = float(wrap_angle(alpha_t - init.alpha_h0_rad))
    t = np.array([-np.sin(alpha_t), np.cos(alpha_t)])  # t'(alpha_t), Eq. 5
    n = np.array([np.cos(alpha_t), np.sin(alpha_t)])
    Rot = np.eye(3)
    Rot[:2, :2] = rot2(d)  # rotation about the hand centre
    Trn = np.eye(3)
    Trn[:2, 2] = -r0 * d * t  # back-shift along the tangent
    X_H3t = Trn @ Rot @ X_H30
    pose = se2_params(T_WH @ X_H3t)
    # d/d alpha of p' = R(d) p0 - r0 d t(alpha): J R(d) p0 - r0 t + r0 d n (t' = -n); theta' = 1.
    Rp0 = rot2(d) @ X_H30[:2, 2]
    dp_dd = np.array([-Rp0[1], Rp0[0]]) - r0 * t
    dpose = np.append(T_WH[:2, :2] @ (dp_dd + r0 * d * n), 1.0)
    dpose0 = -np.append(T_WH[:2, :2] @ dp_dd, 1.0)
    return pose, dpose, d, dpose0


def _radius(r0_m: float) -> float:
    if not (np.isfinite(r0_m) and r0_m > 0.0):
        raise ConfigError(f"r0_m must be a finite hand radius > 0 m, got {r0_m!r}")
    return float(r0_m)


def _roll(
    init: HapticTrackInit,
    X_WH_t: ArrayLike,
    f_H: ArrayLike,
    tau_H: float,
    r0_m: float,
    min_force_n: float,
    ratio_tol: float,
) -> tuple[CircularContact, float, tuple[FloatArray, FloatArray, float, FloatArray]]:
    """Algorithm 1 at a contact that must be valid: (the contact, r0, :func:`_rolled_pose`)."""
    r0 = _radius(r0_m)
    contact = _contact(f_H, tau_H, r0, min_force_n, ratio_tol)
    return contact, r0, _rolled_pose(init, X_WH_t, contact.alpha_rad, r0)


def track_object_pose(
    init: HapticTrackInit,
    X_WH_t: ArrayLike,
    f_H: ArrayLike,
    tau_H: float,
    r0_m: float,
    *,
    min_force_n: float = DEFAULT_MIN_FORCE_N,
    ratio_tol: float = DEFAULT_RATIO_TOL,
) -> FloatArray:
    """The object pose [x, y, theta] in W at t by Algorithm 1, shape (3,), theta in (-pi, pi].

    Args:
        init: the configuration at t0 (:func:`init_haptic_track`).
        X_WH_t: hand pose at t in W, [x, y, theta], shape (3,).
        f_H: force the object exerts on the hand at t, in H at t, N, shape (2,).
        tau_H: its torque about the hand centre, N m.
        r0_m: hand radius, m, > 0.
        min_force_n, ratio_tol: as in :func:`estimate_circular_contact`.

    Raises:
        ConfigError: bad shapes or values.
        SensorError: a non-finite wrench or no valid contact at t.
    """
    return _roll(init, X_WH_t, f_H, tau_H, r0_m, min_force_n, ratio_tol)[2][0]


def tracking_jacobian(
    init: HapticTrackInit,
    X_WH_t: ArrayLike,
    f_H: ArrayLike,
    tau_H: float,
    r0_m: float,
    *,
    min_force_n: float = DEFAULT_MIN_FORCE_N,
    ratio_tol: float = DEFAULT_RATIO_TOL,
) -> FloatArray:
    """J_W = d[x, y, theta]/d[f_x, f_y, tau] of Algorithm 1 (Eq. 12), analytic, shape (3, 3).

    The pose depends on the wrench only through alpha_t, so ``J = (d pose/d alpha_t) (d alpha*/
    d W)^T``, a rank-1 matrix: rows in m/N, m/N, m/(N m) for x, y and rad/N, rad/(N m) for
    theta.

    Raises:
        ConfigError: bad shapes or values.
        SensorError: a non-finite wrench, no valid contact at t, or a purely tangential force
            (|tau| = r0 |f|, where alpha* is not differentiable).
    """
    _, r0, (_, dpose, _, _) = _roll(init, X_WH_t, f_H, tau_H, r0_m, min_force_n, ratio_tol)
    return np.outer(dpose, contact_angle_gradient(f_H, tau_H, r0))


def initial_angle_jacobian(
    init: HapticTrackInit,
    X_WH_t: ArrayLike,
    f_H: ArrayLike,
    tau_H: float,
    r0_m: float,
    *,
    min_force_n: float = DEFAULT_MIN_FORCE_N,
    ratio_tol: float = DEFAULT_RATIO_TOL,
) -> FloatArray:
    """d[x, y, theta]/d alpha_h0 of Algorithm 1 at t, analytic, shape (3,): m/rad, m/rad, 1.

    alpha_h0 enters only through the rolled angle d = alpha_t - alpha_h0, so this is minus the
    derivative with respect to d (the tangent t(alpha_t) does not depend on it).

    Raises:
        ConfigError: bad shapes or values.
        SensorError: a non-finite wrench or no valid contact at t.
    """
    return _roll(init, X_WH_t, f_H, tau_H, r0_m, min_force_n, ratio_tol)[2][3]


def _invalid_estimate() -> HandPoseEstimate:
    return HandPoseEstimate(False, np.zeros(3), np.zeros((3, 3)))


def estimate_object_pose(
    init: HapticTrackInit,
    X_WH_t: ArrayLike,
    f_H: ArrayLike,
    tau_H: float,
    r0_m: float,
    Sigma_W: ArrayLike,
    *,
    cov_floor: ArrayLike | None = None,
    slip_std_m: float = 0.0,
    normal_std_m: float = 0.0,
    min_force_n: float = DEFAULT_MIN_FORCE_N,
    ratio_tol: float = DEFAULT_RATIO_TOL,
) -> HandPoseEstimate:
    """One hand's object pose and covariance: Algorithm 1, Eq. 13 plus the terms below.

    ``cov = J_W Sigma_W J_W^T + j0 j0^T var(alpha_h0) + slip_std^2 t_W t_W^T +
    normal_std^2 n_W n_W^T + diag(cov_floor)`` where ``J_W`` is Eq. 12's Jacobian, ``j0`` is
    :func:`initial_angle_jacobian`, ``var(alpha_h0)`` is ``init.alpha_h0_var_rad2`` and t_W,
    n_W are the contact tangent and normal at t in W (zero in the angle row). Eq. 13's position
    covariance and orientation variance are the blocks ``cov[:2, :2]`` and ``cov[2, 2]`` of
    the first term; the cross terms are kept here.

    Args:
        init, X_WH_t, f_H, tau_H, r0_m: as in :func:`track_object_pose`.
        Sigma_W: covariance of the wrench [f_x, f_y, tau] (Eq. 11), N^2, N^2 N m, (N m)^2,
            shape (3, 3), symmetric PSD.
        cov_floor: model-error variances added to the diagonal, [m^2, m^2, rad^2], shape (3,),
            >= 0 (None: none).
        slip_std_m: std of the object's creep along the contact tangent since t0, m, >= 0.
        normal_std_m: std of the object's displacement along the contact normal since t0
            (penetration changes), m, >= 0.
        min_force_n, ratio_tol: as in :func:`estimate_circular_contact`.

    Returns:
        The estimate; ``valid=False`` with zero fields when there is no valid contact or the
        force is purely tangential (an expected condition inside a loop, not an error).

    Raises:
        ConfigError: bad shapes, a non-symmetric or non-PSD Sigma_W, a negative floor, r0 <= 0.
        SensorError: a non-finite wrench.
    """
    r0 = _radius(r0_m)
    S = check_covariance(Sigma_W, 3, "Sigma_W")
    floor = np.zeros(3)
    if cov_floor is not None:
        floor = np.asarray(cov_floor, dtype=float)
        if floor.shape != (3,) or not np.all(np.isfinite(floor)) or np.any(floor < 0.0):
            raise ConfigError(
                f"cov_floor must be three finite variances >= 0 [m^2, m^2, rad^2], got "
                f"{cov_floor!r}"
            )
    for name, v in (("slip_std_m", slip_std_m), ("normal_std_m", normal_std_m)):
        if not (np.isfinite(v) and v >= 0.0):
            raise ConfigError(f"{name} must be a finite std >= 0 m, got {v!r}")
    se2_from_params(X_WH_t, name="X_WH_t")
    contact = estimate_circular_contact(
        f_H, tau_H, r0, min_force_n=min_force_n, ratio_tol=ratio_tol
    )
    if not contact.valid:
        return _invalid_estimate()
    try:
        grad = contact_angle_gradient(f_H, tau_H, r0)
    except SensorError:  # purely tangential: alpha* has no finite derivative
        return _invalid_estimate()
    pose, dpose, d, dpose0 = _rolled_pose(init, X_WH_t, contact.alpha_rad, r0)
    cov = float(grad @ S @ grad) * np.outer(dpose, dpose)  # = J S J^T with J = dpose grad^T
    cov += init.alpha_h0_var_rad2 * np.outer(dpose0, dpose0)
    if slip_std_m > 0.0 or normal_std_m > 0.0:
        R_WH = rot2(float(np.asarray(X_WH_t, dtype=float)[2]))
        t_W = np.append(R_WH @ contact.t_H, 0.0)
        n_W = np.append(R_WH @ contact.n_H, 0.0)
        cov += slip_std_m**2 * np.outer(t_W, t_W) + normal_std_m**2 * np.outer(n_W, n_W)
    cov = 0.5 * (cov + cov.T) + np.diag(floor)
    return HandPoseEstimate(True, pose, cov, d)
