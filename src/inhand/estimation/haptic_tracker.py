"""The haptic object-pose tracker of s5 (Sec. 4-5, Algorithm 1, Eqs. 11-14) as a pure estimator.

``update_haptic_tracker(state, readings) -> state`` on frozen state, fed once per control tick
with what a robot has: the wrist F/T readings of both hands, the joint encoders (the hand poses
through the arms' forward kinematics, Eq. 8) and a start pose measurement (s5 Sec. 5: motion
capture at t0; :mod:`inhand.estimation.start_pose`). Per tick it gives each hand's object
orientation by Eqs. 4-6 and, from t0 on, each hand's Algorithm 1 pose with its covariance and the
fused pose (Eq. 14). The math is :mod:`inhand.estimation.haptic_tracking`'s, rewritten in plain
floats for the loop (tests check both give the same numbers).

**Start (Algorithm 1's "Require" line).** alpha_h0 is Eq. 4 on the mean wrench over
``init_window_s`` ending at t0 (the grasp is still then), with variance ``g0^T (Sigma_W / n)
g0``; the hand pose at t0 is the encoders' at the wrench's state time; the object pose at t0 is
the latest valid start measurement taken in that window (the grasp is still, so its pose then is
the pose at t0). Its covariance ``Sigma_0`` is common to both hands: the object pose from hand h
is ``X_W3_t = A_h X_W3_0`` with the rigid ``A_h = X_WH_t Trn Rot X_WH_0^-1``, so a start error
``[dp, dtheta]`` becomes ``[R(theta_t - theta_0) dp, dtheta]`` exactly. Each hand's reported
covariance adds ``B Sigma_0 B^T`` (``B = diag(R(theta_t - theta_0), 1)``); the hands are fused on
their own (independent) covariances and the common term is added to the fused one after.

**Time alignment.** A reading's state may lag its time stamp (``state_lag_s``: one physics step
in MuJoCo, whose sensors are filled before it integrates), and the F/T sensor is sampled
``delay`` before delivery, while the encoders are not: each estimate is formed at its wrench's
state time with the hand pose interpolated there between the last two ticks (so a tick must be
at least the wrench's delay plus lag long: the caller checks it).

Per-hand covariance (:func:`~inhand.estimation.haptic_tracking.estimate_object_pose`): Eq. 13's
``J_W Sigma_W J_W^T``, alpha_h0's variance through ``d pose / d alpha_h0``, the contact model
error along the contact tangent and normal, a diagonal floor, and the start term above.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inhand.checks import check_fields
from inhand.errors import ConfigError
from inhand.estimation.gaussian_fusion import fuse_hand_estimates
from inhand.estimation.haptic_floats import (
    Cov,
    HandTrack,
    Matrix3,
    Pose,
    contact_angle,
    contact_angle_gradient,
    fuse_separate,
    hand_estimate,
    pose_between,
    quadratic_form,
    start_covariance,
    wrap,
)
from inhand.estimation.haptic_tracking import HandPoseEstimate, check_covariance
from inhand.estimation.start_pose import StartPose, StartPoseSource, planar_start_pose
from inhand.kinematics.planar_arm import PlanarArm, planar_arm_pose
from inhand.sensors.readings import JointState, PoseMeasurement, Reading, Wrench

__all__ = [
    "HapticEstimate",
    "HapticReadings",
    "HapticTrackerConfig",
    "HapticTrackerState",
    "initial_haptic_tracker",
    "update_haptic_tracker",
]

FloatArray = NDArray[np.float64]


def _matrix3(S: ArrayLike, name: str) -> Matrix3:
    M = check_covariance(S, 3, name).tolist()
    return tuple((r[0], r[1], r[2]) for r in M)


@dataclass(frozen=True, kw_only=True)
class HapticTrackerConfig:
    """The tracker's fixed numbers: the robot's, the sensors' and the contact model's.

    Attributes:
        arms: the two arms' kinematics (Eq. 8); the joint vector is arm 1's two joints, then arm
            2's.
        r0_m: hand radius, m, > 0.
        sigma_W: per hand the wrench covariance of Eq. 11 [f_x N, f_y N, tau N m], (3, 3).
        t0_s: time tracking starts from, s; None: no tracking (Eq. 6's orientation only).
        init_window_s: alpha_h0 comes from the mean wrench over this window ending at t0, s,
            and the start pose must have been measured in it, > 0.
        state_lag_s: how far a reading's state lags its time stamp, s, >= 0.
        min_force_n: force norm below which a wrench gives no contact, N, >= 0.
        slip_std_m: contact model error along each contact tangent since t0, std, m, >= 0.
        normal_std_m: the same along each contact normal, m, >= 0.
        floor_angle_std_deg: orientation model error of each hand, std, deg, >= 0.
        side_offset_rad: per hand, the angle added to the contact tangent's direction to get
            the object's heading by Eq. 6 (hand 1 touches the side a1a2 along +y of the object:
            -pi/2; hand 2 the side a3a4 along -y: +pi/2), rad.
        joint_fusion: fuse the whole 3x3 pose covariances (beyond s5) instead of position and
            orientation apart (Eq. 14 as s5 states it).
        start: the start pose measurement's frame and accuracy (None only without tracking).
    """

    arms: tuple[PlanarArm, PlanarArm]
    r0_m: float
    sigma_W: tuple[FloatArray, FloatArray]
    t0_s: float | None
    init_window_s: float = 0.2
    state_lag_s: float = 0.0
    min_force_n: float = 1.0
    slip_std_m: float = 0.0
    normal_std_m: float = 0.0
    floor_angle_std_deg: float = 0.0
    side_offset_rad: tuple[float, float] = (-0.5 * math.pi, 0.5 * math.pi)
    joint_fusion: bool = False
    start: StartPoseSource | None = None
    _S: tuple[Matrix3, Matrix3] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if len(self.arms) != 2 or len(self.sigma_W) != 2 or len(self.side_offset_rad) != 2:
            raise ConfigError("the tracker needs two arms, two Sigma_W and two side offsets")
        check_fields(
            self,
            positive=("r0_m", "init_window_s"),
            non_negative=(
                "state_lag_s",
                "min_force_n",
                "slip_std_m",
                "normal_std_m",
                "floor_angle_std_deg",
            ),
            finite=("t0_s",),  # None: no tracking
        )
        if self.t0_s is not None and self.start is None:
            raise ConfigError("tracking from t0 needs a start pose source (start=...)")
        S = (_matrix3(self.sigma_W[0], "sigma_W[0]"), _matrix3(self.sigma_W[1], "sigma_W[1]"))
        object.__setattr__(self, "_S", S)

    @property
    def model_var(self) -> Pose:
        """The contact model's variances (along the tangent m^2, the normal m^2, the angle
        floor rad^2)."""
        return (
            self.slip_std_m**2,
            self.normal_std_m**2,
            math.radians(self.floor_angle_std_deg) ** 2,
        )


@dataclass(frozen=True, kw_only=True)
class HapticReadings:
    """What the tracker reads in one tick.

    Attributes:
        joints: the encoders; its ``t`` is the tick's time, s.
        wrenches: per hand the latest wrist F/T reading (anything but a valid
            :class:`~inhand.sensors.readings.Wrench` counts as none); force and torque in the
            hand frame H, the force the object exerts on the hand.
        start_pose: the latest start pose reading (a :class:`PoseMeasurement`), or None.
    """

    joints: JointState
    wrenches: tuple[Reading | None, Reading | None]
    start_pose: Reading | None = None


@dataclass(frozen=True, kw_only=True)
class HapticEstimate:
    """The tracker's output of one tick.

    Attributes:
        t: the tick's time, s.
        X_WH: both hands' poses at t from the encoders (Eq. 8), [x, y, theta] m, m, rad.
        wrench_t: per hand, the state time its wrench describes, s (NaN: no valid reading).
        theta_haptic: per hand, the object heading by Eqs. 4-6 at wrench_t, rad (NaN: no
            contact).
        hands: per hand, its Algorithm 1 estimate at wrench_t (None: not tracking).
        fused: the fused estimate (Eq. 14, plus the common start term), at hand 1's wrench_t;
            None unless both hands estimated.
    """

    t: float
    X_WH: tuple[Pose, Pose]
    wrench_t: tuple[float, float]
    theta_haptic: tuple[float, float]
    hands: tuple[HandPoseEstimate | None, HandPoseEstimate | None] = (None, None)
    fused: HandPoseEstimate | None = None


@dataclass(frozen=True, kw_only=True)
class HapticTrackerState:
    """Everything the tracker carries from one tick to the next.

    Attributes:
        config: the fixed numbers.
        t: the last tick's time, s (NaN before the first).
        X_WH: the last tick's hand poses (None before the first).
        init_sums: per hand (sum f_x N, sum f_y N, sum tau N m, count) over the start window.
        start: the latest start pose measured in the start window (None: none yet).
        tracks: per hand its start configuration (None: not started).
        failure: why tracking could not start ("" when it did or has not tried).
        estimate: the last tick's output (None before the first).
    """

    config: HapticTrackerConfig
    t: float = math.nan
    X_WH: tuple[Pose, Pose] | None = None
    init_sums: tuple[tuple[float, float, float, int], ...] = ((0.0, 0.0, 0.0, 0),) * 2
    start: StartPose | None = None
    tracks: tuple[HandTrack | None, HandTrack | None] = (None, None)
    failure: str = ""
    estimate: HapticEstimate | None = None

    @property
    def tracking(self) -> bool:
        """True once both hands have started."""
        return self.tracks[0] is not None and self.tracks[1] is not None


def initial_haptic_tracker(config: HapticTrackerConfig) -> HapticTrackerState:
    """A tracker that has seen nothing yet."""
    return HapticTrackerState(config=config)


def _estimate(pose: Pose, cov: Cov, d: float = 0.0) -> HandPoseEstimate:
    return HandPoseEstimate(True, np.array(pose), np.array(cov), d)


def _invalid() -> HandPoseEstimate:
    return HandPoseEstimate(False, np.zeros(3), np.zeros((3, 3)))


def _added(A: Cov, B: Cov) -> Cov:
    return [[A[r][c] + B[r][c] for c in range(3)] for r in range(3)]


def _plus_start(cov: Cov, start: StartPose, theta_t: float) -> Cov:
    """A covariance plus the common start term at heading theta_t (module docstring)."""
    return _added(cov, start_covariance(start.cov.tolist(), float(start.pose[2]), theta_t))


def _fuse(cfg: HapticTrackerConfig, own: list[tuple[bool, Pose, Cov]]) -> tuple[Pose, Cov] | None:
    """The hands' estimates fused on their own covariances (None: no valid one / undefined)."""
    valid = [(p, c) for ok, p, c in own if ok]
    if not valid:
        return None
    if cfg.joint_fusion or len(valid) == 1:
        ests = [HandPoseEstimate(True, np.array(p), np.array(c)) for p, c in valid]
        try:
            f = fuse_hand_estimates(ests, joint=cfg.joint_fusion)
        except ConfigError:  # both exact along one direction: the product is undefined
            return None
        return (float(f.pose[0]), float(f.pose[1]), float(f.pose[2])), f.cov.tolist()
    return fuse_separate(valid[0], valid[1])


# -- the update ----------------------------------------------------------------------------------


def _wrench(reading: Reading | None, lag: float) -> tuple[Pose, float] | None:
    """((f_x, f_y, tau_z), state time) of a valid wrench reading, else None."""
    if not isinstance(reading, Wrench) or not reading.valid:
        return None
    f, tq = reading.force_S, reading.torque_S
    return (float(f[0]), float(f[1]), float(tq[2])), float(reading.t) - lag


def _theta_haptic(cfg: HapticTrackerConfig, i: int, w: Pose, X_WH_w: Pose) -> float:
    """Eq. 6: the object heading from the contact tangent, with the hand where the wrench was."""
    alpha = contact_angle(w[0], w[1], w[2], cfg.r0_m, cfg.min_force_n)
    if alpha is None:
        return math.nan
    side = wrap(math.atan2(math.cos(alpha), -math.sin(alpha)))  # atan2(t_y, t_x)
    return wrap(X_WH_w[2] + side + cfg.side_offset_rad[i])


def _start_track(
    cfg: HapticTrackerConfig,
    i: int,
    sums: tuple[float, float, float, int],
    X_WH_0: Pose,
    start: StartPose,
) -> HandTrack | None:
    """Hand i's start configuration from the window's mean wrench (None: no contact at t0, or
    a purely tangential force)."""
    fx, fy, tau, n = sums
    w = (fx / n, fy / n, tau / n)
    alpha0 = contact_angle(*w, cfg.r0_m, cfg.min_force_n)
    g = contact_angle_gradient(*w, cfg.r0_m)
    if alpha0 is None or g is None:  # no contact, or a purely tangential force
        return None
    var0 = quadratic_form(g, cfg._S[i]) / n
    x3, y3, th3 = (float(v) for v in start.pose)
    c, s = math.cos(X_WH_0[2]), math.sin(X_WH_0[2])
    dx, dy = x3 - X_WH_0[0], y3 - X_WH_0[1]
    X_H3_0 = (c * dx + s * dy, -s * dx + c * dy, wrap(th3 - X_WH_0[2]))
    return HandTrack(alpha0_rad=alpha0, alpha0_var_rad2=var0, X_H3_0=X_H3_0)


def _hand_poses(cfg: HapticTrackerConfig, joints: JointState) -> tuple[Pose, Pose]:
    q = np.asarray(joints.q, dtype=float)
    if q.shape != (4,) or not np.all(np.isfinite(q)):
        raise ConfigError(f"the tracker reads 4 finite joint angles (2 per arm), got {joints.q!r}")
    p1 = planar_arm_pose(cfg.arms[0], q[:2]).tolist()
    p2 = planar_arm_pose(cfg.arms[1], q[2:]).tolist()
    return (p1[0], p1[1], p1[2]), (p2[0], p2[1], p2[2])


def _newer_start(state: HapticTrackerState, reading: Reading | None) -> StartPose | None:
    """The start pose to keep: the reading's if it is a valid measurement in the start window
    newer than the one kept (and tracking has not started), else the one kept."""
    cfg, kept = state.config, state.start
    if (
        cfg.t0_s is None
        or cfg.start is None
        or state.tracks != (None, None)
        or not isinstance(reading, PoseMeasurement)
        or not reading.valid
        or reading.t < cfg.t0_s - cfg.init_window_s - 1e-9
        or (kept is not None and reading.t <= kept.t)
    ):
        return kept
    return planar_start_pose(reading, cfg.start)


def _started(
    state: HapticTrackerState,
    t: float,
    wrenches: list[tuple[Pose, float] | None],
    X_w: list[Pose],
    start: StartPose | None,
) -> tuple[tuple[tuple[float, float, float, int], ...], tuple[HandTrack | None, ...], str]:
    """The start window's wrench sums, the hands' start configurations and a failure."""
    cfg = state.config
    sums, tracks, failure = list(state.init_sums), list(state.tracks), state.failure
    if cfg.t0_s is None:
        return state.init_sums, state.tracks, failure
    for i, w in enumerate(wrenches):
        if w is None:
            continue
        if t >= cfg.t0_s - cfg.init_window_s and tracks[i] is None:
            fx, fy, tau, n = sums[i]
            sums[i] = (fx + w[0][0], fy + w[0][1], tau + w[0][2], n + 1)
        if t < cfg.t0_s - 1e-9 or tracks[i] is not None or failure:
            continue
        if start is None:
            failure = f"no valid start pose measured in the {cfg.init_window_s} s before t0"
            continue
        tracks[i] = _start_track(cfg, i, sums[i], X_w[i], start)
        if tracks[i] is None:
            fx, fy, tau, n = sums[i]
            failure = (
                f"hand {i + 1}: no valid contact at t0 (mean wrench f=({fx / n:.4g}, "
                f"{fy / n:.4g}) N, tau={tau / n:.4g} N m over {n} samples)"
            )
    return tuple(sums), (tracks[0], tracks[1]), failure


def _tracked(
    cfg: HapticTrackerConfig,
    tracks: tuple[HandTrack | None, ...],
    start: StartPose | None,
    wrenches: list[tuple[Pose, float] | None],
    X_w: list[Pose],
) -> tuple[tuple[HandPoseEstimate | None, HandPoseEstimate | None], HandPoseEstimate | None]:
    """Each started hand's estimate (with the start term) and, given both, the fused one."""
    own: list[tuple[bool, Pose, Cov] | None] = [None, None]
    hands: list[HandPoseEstimate | None] = [None, None]
    for i, (track, w) in enumerate(zip(tracks, wrenches, strict=True)):
        if track is None or w is None or start is None:
            continue
        ok, pose, cov, d = hand_estimate(
            track, X_w[i], w[0], cfg._S[i], cfg.r0_m, cfg.min_force_n, cfg.model_var
        )
        own[i] = (ok, pose, cov)
        hands[i] = _estimate(pose, _plus_start(cov, start, pose[2]), d) if ok else _invalid()
    if own[0] is None or own[1] is None or start is None:
        return (hands[0], hands[1]), None
    fused = _fuse(cfg, [own[0], own[1]])
    if fused is None:
        return (hands[0], hands[1]), _invalid()
    pose, cov = fused
    return (hands[0], hands[1]), _estimate(pose, _plus_start(cov, start, pose[2]))


def update_haptic_tracker(
    state: HapticTrackerState, readings: HapticReadings
) -> HapticTrackerState:
    """The state after one tick's readings; its ``estimate`` is this tick's output.

    Raises:
        ConfigError: a joint vector that is not 4 finite angles.
        SensorError: a start pose reading marked valid that is malformed.
    """
    cfg = state.config
    t = float(readings.joints.t)
    X_WH = _hand_poses(cfg, readings.joints)
    wrenches = [_wrench(r, cfg.state_lag_s) for r in readings.wrenches]
    X_w, theta, w_t = [], [], []
    for i, w in enumerate(wrenches):
        X = X_WH[i]
        if w is not None and state.X_WH is not None:  # the hand where the wrench was
            X = pose_between(state.t, state.X_WH[i], t, X, w[1])
        X_w.append(X)
        theta.append(math.nan if w is None else _theta_haptic(cfg, i, w[0], X))
        w_t.append(math.nan if w is None else w[1])
    start = _newer_start(state, readings.start_pose)
    sums, tracks, failure = _started(state, t, wrenches, X_w, start)
    hands, fused = _tracked(cfg, tracks, start, wrenches, X_w)
    estimate = HapticEstimate(
        t=t,
        X_WH=X_WH,
        wrench_t=(w_t[0], w_t[1]),
        theta_haptic=(theta[0], theta[1]),
        hands=hands,
        fused=fused,
    )
    return HapticTrackerState(
        config=cfg,
        t=t,
        X_WH=X_WH,
        init_sums=sums,
        start=start,
        tracks=(tracks[0], tracks[1]),
        failure=failure,
        estimate=estimate,
    )
