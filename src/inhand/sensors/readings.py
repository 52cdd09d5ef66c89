"""Hardware-agnostic, timestamped sensor readings.

A reading carries what a real device would report and nothing more, so estimators run unchanged
on recorded data from a real robot. Every reading has the time it was sampled (s, on the robot's
clock) and a validity flag: a dropped, saturated-out or not-yet-available sample is ``valid=False``
rather than a stale or NaN value.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Force3",
    "JointEffort",
    "JointState",
    "OpticalDomeReading",
    "PoseMeasurement",
    "Reading",
    "TactileImage",
    "Wrench",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class Reading:
    """Base of every reading.

    Attributes:
        t: time the sample was taken, s.
        valid: False when the device had no usable sample (no data yet, dropout, fault).
    """

    t: float
    valid: bool = True


@dataclass(frozen=True, kw_only=True)
class JointState(Reading):
    """Joint encoder positions.

    Attributes:
        q: joint positions, rad, shape (n,).
        names: joint names, in the order of ``q``.
    """

    q: FloatArray
    names: tuple[str, ...] = field(default=())


@dataclass(frozen=True, kw_only=True)
class JointEffort(Reading):
    """Joint torques the servos report (e.g. a Dynamixel's present current times its torque
    constant).

    Attributes:
        tau: torque each servo applies to its joint, N m, shape (n,) (positive along the
            joint's axis).
        names: joint names, in the order of ``tau``.
        saturated: True when any servo was at its torque limit (the contact may push harder
            than the reading says).
    """

    tau: FloatArray
    names: tuple[str, ...] = field(default=())
    saturated: bool = False


@dataclass(frozen=True, kw_only=True)
class Force3(Reading):
    """A three-axis force sensor sample (e.g. an OptoForce fingertip dome).

    Attributes:
        force_S: force the environment exerts on the sensor, N, expressed in the sensor frame S,
            shape (3,).
        frame: name of the sensor frame S.
        saturated: True when an axis was clipped at the measuring range (the value is then the
            range limit on that axis, still ``valid``).
    """

    force_S: FloatArray
    frame: str = ""
    saturated: bool = False


@dataclass(frozen=True, kw_only=True)
class Wrench(Reading):
    """A six-axis force/torque sensor sample (e.g. an ATI Mini40 at a wrist).

    Attributes:
        force_S: force the environment exerts on the sensor's tool side, N, in the sensor
            frame S, shape (3,).
        torque_S: torque about the origin of S, N m, in S, shape (3,).
        frame: name of the sensor frame S.
        saturated: True when an axis was clipped at its measuring range.
    """

    force_S: FloatArray
    torque_S: FloatArray
    frame: str = ""
    saturated: bool = False


@dataclass(frozen=True, kw_only=True)
class TactileImage(Reading):
    """A tactile array sample: one normal force per taxel, and on a three-axis skin its shear.

    Attributes:
        force_n: per-taxel normal force, N, shape (rows, cols); row i, column j sits at
            ``((j - (cols - 1) / 2) * pitch_m, (i - (rows - 1) / 2) * pitch_m, 0)`` in the pad
            frame P (x along columns, y along rows, z out of the sensing face).
        pitch_m: taxel spacing, m.
        frame: name of the pad frame P.
        saturated: True when any taxel was clipped at its range (either channel).
        taxel_p_P: optional per-taxel positions in P, m, shape (rows, cols, 3), for a curved
            array (a dome); None: the flat grid above.
        taxel_n_P: optional per-taxel outward unit normals in P, shape (rows, cols, 3); None:
            every normal is P's z.
        shear_P: optional per-taxel tangential (friction) force the environment exerts on the
            taxel, N, a 3-vector in P, shape (rows, cols, 3): the taxel's share of the
            contact's friction, tangential to the contact (not projected into the taxel's own
            tangent plane), so over a contact region it sums to the contact's tangential force
            as ``force_n`` sums to its normal force (:mod:`inhand.sensors.taxel_shear`). Zero
            where ``force_n`` is zero. None: a pressure-only array (no shear channel).
    """

    force_n: FloatArray
    pitch_m: float
    frame: str = ""
    saturated: bool = False
    taxel_p_P: FloatArray | None = None
    taxel_n_P: FloatArray | None = None
    shear_P: FloatArray | None = None


@dataclass(frozen=True, kw_only=True)
class PoseMeasurement(Reading):
    """A measured 6D pose of a frame B in a reference frame A (e.g. a fiducial seen by a camera).

    Attributes:
        p_AB: position of B in A, m, shape (3,).
        quat_AB: orientation of B in A, unit quaternion wxyz, shape (4,).
        frame: name of the measured frame B.
        reference: name of the reference frame A.
    """

    p_AB: FloatArray
    quat_AB: FloatArray
    frame: str = ""
    reference: str = ""


@dataclass(frozen=True, kw_only=True)
class OpticalDomeReading(Reading):
    """One camera frame of an optical three-axis tactile dome (s4 Sec. III), per element.

    Element k sits at ``layout.p_S[k]`` of the dome's
    :class:`~inhand.sensors.dome_layout.DomeLayout`, with its own frame K_k (z_K the outward
    normal, x_K / y_K tangent).

    Attributes:
        element_force_S: force the environment exerts on each element, N, in the sensor frame S,
            shape (n, 3) (pressing gives a component along -n_k).
        normal_force_n: compressive normal force per element, N, >= 0, shape (n,): Fz = g(G)
            of s4 Eq. 2.
        shear_force_K: shear per element (Fx, Fy) = (f(u_x), f(u_y)), N, in the element frames,
            shape (n, 2).
        grey_value: integrated grey value G of each element's contact image (grey levels x
            pixels, after the dark threshold), shape (n,).
        centroid_displacement: centroid displacement u = (u_x, u_y) of each element's contact
            image (s4 Eq. 1), m, in the element frames, shape (n, 2); zero where G is zero.
        frame: name of the sensor frame S.
        saturated: per element, True when G or u was clipped at the element's range, shape (n,).
        slip_speed_m_s: per element, how fast the object slides over it, m/s, shape (n,): the
            load-weighted mean tangential speed of its taxels (MuJoCo's tactile slip channel).
            It sees steady creep, which leaves the centroids still (FACTS, s4).
    """

    element_force_S: FloatArray
    normal_force_n: FloatArray
    shear_force_K: FloatArray
    grey_value: FloatArray
    centroid_displacement: FloatArray
    frame: str = ""
    saturated: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(0, dtype=bool))
    slip_speed_m_s: FloatArray = field(default_factory=lambda: np.zeros(0))
