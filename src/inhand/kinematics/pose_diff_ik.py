"""Per-tick differential pose IK for several tip sites at once, with ``mink``.

The "inverse hand kinematics module" of s2 (Sec. III-B, Fig. 6) that turns tip motions into
joint velocities, here for tip poses. One QP per control tick: a ``FrameTask`` per tip site,
a small posture task pulling toward a nominal posture (away from singularities), and one joint
box: mink's ``ConfigurationLimit`` (gain, margin from the limits) with every bound clipped to
the joint speed cap. Stacking mink's ``VelocityLimit`` beside it instead makes the QP
infeasible once a joint is inside the margin band (the limit asks for a faster return than the
cap allows); the clipped box returns such a joint at the cap.

The model is the robot's own kinematic model (for ``kuka-pair``: ``build_kuka_pair().compile()``),
its world frame the robot base frame B; never the simulated world. Tasks and limits are built
once; each call updates the configuration and sets the targets.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass

import mink
import mujoco
import numpy as np
import qpsolvers
from numpy.typing import ArrayLike, NDArray

from inhand.checks import check_fields
from inhand.errors import ConfigError, ModelError

__all__ = ["PoseDiffIk", "PoseDiffIkConfig"]

FloatArray = NDArray[np.float64]

_ROTATION_TOL = 1e-6
"""Largest entry of R - R(q(R)) accepted in a target (q(R) its quaternion): how far its 3 x 3
block may be from a rotation."""


@dataclass(frozen=True, kw_only=True)
class PoseDiffIkConfig:
    """Weights and limits of :class:`PoseDiffIk`.

    Attributes:
        position_cost: weight of each site's position error, 1/m.
        orientation_cost: weight of each site's orientation error, 1/rad.
        lm_damping: Levenberg-Marquardt damping on the QP Hessian's diagonal (mink's
            ``solve_ik`` damping), in units of the squared task costs.
        posture_cost: weight pulling every joint toward the nominal posture, 1/rad.
        posture_gain: fraction of the posture error the null-space pull closes per call, in
            [0, 1] (time constant dt / posture_gain: 0.4 s at 125 Hz for 0.02); the pull moves
            joints only where the tip tasks leave them free, so at gain 1 it would swing them at
            the speed cap.
        limit_gain: fraction of the distance to a joint bound a step may cover, in (0, 1].
        joint_margin_rad: distance kept from each joint's limits, rad (mink's
            ``min_distance_from_limits``).
        max_joint_speed_rad_s: the cap on every joint's speed, rad/s; None for none.
        solver: the QP solver, a name qpsolvers knows and has installed.
    """

    position_cost: float = 1.0
    orientation_cost: float = 0.5
    lm_damping: float = 1e-6
    posture_cost: float = 1e-3
    posture_gain: float = 0.02
    limit_gain: float = 0.5
    joint_margin_rad: float = 0.05
    max_joint_speed_rad_s: float | None = 1.0
    solver: str = "daqp"

    def __post_init__(self) -> None:
        check_fields(
            self,
            positive=("position_cost", "limit_gain", "max_joint_speed_rad_s"),
            non_negative=(
                "orientation_cost",
                "lm_damping",
                "posture_cost",
                "posture_gain",
                "joint_margin_rad",
            ),
        )
        for name in ("limit_gain", "posture_gain"):
            if getattr(self, name) > 1.0:
                raise ConfigError(
                    f"PoseDiffIkConfig.{name} must be <= 1, got {getattr(self, name)!r}"
                )
        if self.solver not in qpsolvers.available_solvers:
            raise ConfigError(
                f"PoseDiffIkConfig.solver {self.solver!r} is not installed; "
                f"available: {qpsolvers.available_solvers}"
            )


class _SpeedCappedJointBox(mink.Limit):
    """mink's ConfigurationLimit with each bound clipped to +-max speed * dt (always feasible).

    The configuration limit's rows bound dq above by gain (q_max - q) and below by
    gain (q_min - q); clipping both to [-v dt, v dt] keeps lower <= upper, so a joint deep in
    the margin band is sent back at the cap rather than making the QP infeasible.
    """

    def __init__(self, model: mujoco.MjModel, config: PoseDiffIkConfig) -> None:
        self._position = mink.ConfigurationLimit(
            model, gain=config.limit_gain, min_distance_from_limits=config.joint_margin_rad
        )
        self._speed = config.max_joint_speed_rad_s
        free = np.setdiff1d(np.arange(model.nv), self._position.indices)
        self._free_G = np.vstack([np.eye(model.nv)[free], -np.eye(model.nv)[free]])

    def compute_qp_inequalities(
        self, configuration: mink.Configuration, dt: float
    ) -> mink.Constraint:
        box = self._position.compute_qp_inequalities(configuration, dt)
        if self._speed is None:
            return box
        cap = self._speed * dt
        G = box.G if box.G is not None else np.zeros((0, configuration.model.nv))
        h = np.clip(box.h, -cap, cap) if box.h is not None else np.zeros(0)
        if self._free_G.shape[0]:  # unlimited joints: the speed cap alone
            G = np.vstack([G, self._free_G])
            h = np.concatenate([h, np.full(self._free_G.shape[0], cap)])
        return mink.Constraint(G=G, h=h)


def _checked_model(
    model: mujoco.MjModel, sites: Sequence[str], nominal_q: ArrayLike, margin_rad: float
) -> FloatArray:
    """ModelError / ConfigError unless the model, sites and nominal posture fit; the posture."""
    if model.nq != model.nv:
        raise ModelError(
            f"PoseDiffIk needs hinge / slide joints only (nq == nv), got nq {model.nq}, "
            f"nv {model.nv}"
        )
    if isinstance(sites, str) or len(sites) == 0 or len(set(sites)) != len(sites):
        raise ConfigError(f"sites must be a non-empty sequence of distinct names, got {sites!r}")
    names = [model.site(i).name for i in range(model.nsite)]
    unknown = [s for s in sites if s not in names]
    if unknown:
        raise ModelError(f"model has no site {unknown}; its sites are {names}")
    q_nom = _joint_vector(model, nominal_q, "nominal_q")
    limited = np.flatnonzero(model.jnt_limited)
    lower, upper = model.jnt_range[limited, 0], model.jnt_range[limited, 1]
    narrow = [model.joint(j).name for j in limited[upper - lower <= 2 * margin_rad]]
    if narrow:
        raise ModelError(f"joints {narrow} have a range <= 2 x joint_margin_rad ({margin_rad})")
    q_lim = q_nom[model.jnt_qposadr[limited]]
    if np.any(q_lim < lower) or np.any(q_lim > upper):
        raise ConfigError(f"nominal_q must lie inside the joint limits, got {nominal_q!r}")
    return q_nom


def _joint_vector(model: mujoco.MjModel, q: ArrayLike, name: str) -> FloatArray:
    v = np.asarray(q, dtype=float)
    if v.shape != (model.nq,) or not np.all(np.isfinite(v)):
        raise ConfigError(f"{name} must be {model.nq} finite numbers (rad), got {q!r}")
    return v


class PoseDiffIk:
    """Joint velocities that move several tip sites toward target poses, one QP per tick.

    Holds a mink Configuration on the robot-only model as scratch (updated from ``q`` on every
    call); the targets are poses X_BT of each tip frame T in the model's world frame B.

    Attributes:
        sites: the tip site names, in the order targets are given.
        failures: QP solves that found no solution (each answered with zero velocities).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        sites: Sequence[str],
        *,
        nominal_q: ArrayLike,
        config: PoseDiffIkConfig,
    ) -> None:
        """Build the tasks and limits once.

        Args:
            model: the robot's kinematic model (world frame = robot base frame B).
            sites: the tip site names.
            nominal_q: the posture the posture task pulls toward, rad, shape (model.nq,),
                inside the joint limits.
            config: weights and limits.

        Raises:
            ModelError: a site the model lacks (the message lists those it has), a ball or
                free joint, a joint range narrower than twice the margin.
            ConfigError: malformed ``sites`` or ``nominal_q``.
        """
        q_nom = _checked_model(model, sites, nominal_q, config.joint_margin_rad)
        self.sites: tuple[str, ...] = tuple(sites)
        self.failures = 0
        self._model = model
        self._config = config
        self._site_ids = [model.site(s).id for s in self.sites]
        self._configuration = mink.Configuration(model, q_nom)
        costs = {"position_cost": config.position_cost, "orientation_cost": config.orientation_cost}
        self._frame_tasks = [mink.FrameTask(s, "site", **costs) for s in self.sites]
        posture = mink.PostureTask(model, cost=config.posture_cost, gain=config.posture_gain)
        posture.set_target(q_nom)
        self._tasks: list[mink.Task] = [*self._frame_tasks, posture]
        self._limits: list[mink.Limit] = [_SpeedCappedJointBox(model, config)]

    def velocities(self, q: ArrayLike, targets_X_BT: Sequence[ArrayLike], dt: float) -> FloatArray:
        """One QP solve: joint velocities so that ``q + qdot * dt`` moves every site toward its
        target (dead-beat within the speed cap and the joint box; a far target gives a capped
        velocity, not an exception).

        Args:
            q: the measured joint positions, rad, shape (model.nq,).
            targets_X_BT: one target pose per site (in ``sites`` order), 4 x 4 homogeneous
                transforms in B, m.
            dt: the control period the velocity is integrated over, s.

        Returns:
            qdot, rad/s, shape (model.nq,), finite; zeros when the QP has no solution (counted
            in ``failures``).

        Raises:
            ConfigError: malformed ``q``, targets or ``dt``.
        """
        q_now = _joint_vector(self._model, q, "q")
        if isinstance(dt, bool) or not (isinstance(dt, numbers.Real) and 0 < dt < math.inf):
            raise ConfigError(f"dt must be finite and > 0 (s), got {dt!r}")
        targets = self._targets(targets_X_BT)
        self._configuration.update(q_now)
        for task, X_BT in zip(self._frame_tasks, targets, strict=True):
            task.set_target(X_BT)
        try:
            qdot = mink.solve_ik(
                self._configuration,
                self._tasks,
                dt,
                self._config.solver,
                damping=self._config.lm_damping,
                safety_break=False,
                limits=self._limits,
            )
        except mink.NoSolutionFound:
            qdot = np.full(self._model.nv, math.nan)
        if not np.all(np.isfinite(qdot)):
            self.failures += 1
            return np.zeros(self._model.nv)
        cap = self._config.max_joint_speed_rad_s
        if cap is not None:  # the QP meets its bounds to the solver's tolerance only
            qdot = np.clip(qdot, -cap, cap)
        return np.asarray(qdot, dtype=float)

    def tip_poses(self, q: ArrayLike) -> list[FloatArray]:
        """Forward kinematics: X_BT of every site at ``q`` (rad), 4 x 4, m."""
        self._configuration.update(_joint_vector(self._model, q, "q"))
        data = self._configuration.data
        poses = []
        for i in self._site_ids:
            X = np.eye(4)
            X[:3, :3] = data.site_xmat[i].reshape(3, 3)
            X[:3, 3] = data.site_xpos[i]
            poses.append(X)
        return poses

    def _targets(self, targets_X_BT: Sequence[ArrayLike]) -> list[mink.SE3]:
        try:
            X = np.asarray(targets_X_BT, dtype=float)  # (n, 4, 4)
        except ValueError:
            X = np.zeros(0)
        if X.shape != (len(self.sites), 4, 4):
            raise ConfigError(
                f"need one finite 4 x 4 target pose per site {self.sites}, got {targets_X_BT!r}"
            )
        out = []
        for site, X_BT in zip(self.sites, X, strict=True):
            wxyz = _rotation_quat(X_BT)
            if wxyz is None:
                raise ConfigError(
                    f"target of {site} must be a finite rigid transform (rotation, last row "
                    f"0 0 0 1), got {X_BT.tolist()}"
                )
            out.append(mink.SE3(wxyz_xyz=np.concatenate([wxyz, X_BT[:3, 3]])))
        return out


def _rotation_quat(X: FloatArray) -> FloatArray | None:
    """The wxyz quaternion of a 4 x 4 rigid transform's rotation; None if X is not one (a
    3 x 3 block is a rotation iff it survives the round trip through its quaternion)."""
    if not (np.isfinite(X).all() and X[3].tolist() == [0.0, 0.0, 0.0, 1.0]):
        return None
    wxyz, R = np.empty(4), np.empty(9)
    block = X[:3, :3].ravel()
    mujoco.mju_mat2Quat(wxyz, block)
    mujoco.mju_quat2Mat(R, wxyz)
    return wxyz if np.abs(R - block).max() <= _ROTATION_TOL else None
