"""The KUKA LBR iiwa 14 as numbers: link offsets, joint axes and limits, masses, inertias, torques.

Source: MuJoCo Menagerie ``kuka_iiwa_14/iiwa14.xml`` (BSD-3-Clause, derived from Drake's iiwa14
URDF): every body offset (``pos``, ``quat`` wxyz, unnormalised as written there), every joint
axis (z of its link), joint range, link mass, centre of mass and diagonal inertia below is that
file's. The torque limits are not in that file (its actuators have no ``forcerange``): they are
KUKA's maximum joint torques of the LBR iiwa 14 R820 (320, 320, 176, 176, 110, 40, 40 N m), from
the axis-data table on p. 30 of KUKA's "Sensitive robotics_LBR iiwa" brochure, as recorded in
Drake's ``manipulation/models/iiwa_description/README.md`` (BSD-3-Clause).
The servo gains are the Menagerie actuators' (``gainprm 2000``, ``biasprm 0 -2000 -200``).

Paper s2 used two KUKA LWR arms (Sec. IV); the iiwa 14 (the LWR's successor, the same 7-DOF
layout) stands in for them because its numbers are published under a free licence.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "ARMATURE_KGM2",
    "BASE_COM_M",
    "BASE_INERTIA_KGM2",
    "BASE_MASS_KG",
    "FLANGE_Z_M",
    "KP_NM_PER_RAD",
    "KV_NMS_PER_RAD",
    "LINKS",
    "IiwaLink",
]


@dataclass(frozen=True, kw_only=True)
class IiwaLink:
    """One moving link i of the arm (its joint i turns it about its own z).

    Attributes:
        pos_m: origin of link i in link i-1 (link 0 the arm's base), m.
        quat_wxyz: orientation of link i in link i-1, wxyz (not normalised).
        lower_rad: lower limit of joint i, rad.
        upper_rad: upper limit of joint i, rad.
        torque_limit_nm: rated maximum torque of joint i, N m.
        mass_kg: link mass, kg.
        com_m: centre of mass in link i, m.
        inertia_kgm2: diagonal inertia about the centre of mass, kg m^2.
    """

    pos_m: tuple[float, float, float]
    quat_wxyz: tuple[float, float, float, float]
    lower_rad: float
    upper_rad: float
    torque_limit_nm: float
    mass_kg: float
    com_m: tuple[float, float, float]
    inertia_kgm2: tuple[float, float, float]


_Q_YZ = (0.0, 0.0, 1.0, 1.0)  # 180 deg about (y + z): z -> y, y -> z
_Q_X = (1.0, 1.0, 0.0, 0.0)  # 90 deg about x
_J1 = 2.96706  # joints 1, 3, 5: +-170 deg
_J2 = 2.0944  # joints 2, 4, 6: +-120 deg
_J7 = 3.05433  # joint 7: +-175 deg

LINKS: tuple[IiwaLink, ...] = (
    IiwaLink(
        pos_m=(0.0, 0.0, 0.1575),
        quat_wxyz=(1.0, 0.0, 0.0, 0.0),
        lower_rad=-_J1,
        upper_rad=_J1,
        torque_limit_nm=320.0,
        mass_kg=5.76,
        com_m=(0.0, -0.03, 0.12),
        inertia_kgm2=(0.0333, 0.033, 0.0123),
    ),
    IiwaLink(
        pos_m=(0.0, 0.0, 0.2025),
        quat_wxyz=_Q_YZ,
        lower_rad=-_J2,
        upper_rad=_J2,
        torque_limit_nm=320.0,
        mass_kg=6.35,
        com_m=(0.0003, 0.059, 0.042),
        inertia_kgm2=(0.0305, 0.0304, 0.011),
    ),
    IiwaLink(
        pos_m=(0.0, 0.2045, 0.0),
        quat_wxyz=_Q_YZ,
        lower_rad=-_J1,
        upper_rad=_J1,
        torque_limit_nm=176.0,
        mass_kg=3.5,
        com_m=(0.0, 0.03, 0.13),
        inertia_kgm2=(0.025, 0.0238, 0.0076),
    ),
    IiwaLink(
        pos_m=(0.0, 0.0, 0.2155),
        quat_wxyz=_Q_X,
        lower_rad=-_J2,
        upper_rad=_J2,
        torque_limit_nm=176.0,
        mass_kg=3.5,
        com_m=(0.0, 0.067, 0.034),
        inertia_kgm2=(0.017, 0.0164, 0.006),
    ),
    IiwaLink(
        pos_m=(0.0, 0.1845, 0.0),
        quat_wxyz=_Q_YZ,
        lower_rad=-_J1,
        upper_rad=_J1,
        torque_limit_nm=110.0,
        mass_kg=3.5,
        com_m=(0.0001, 0.021, 0.076),
        inertia_kgm2=(0.01, 0.0087, 0.00449),
    ),
    IiwaLink(
        pos_m=(0.0, 0.0, 0.2155),
        quat_wxyz=_Q_X,
        lower_rad=-_J2,
        upper_rad=_J2,
        torque_limit_nm=40.0,
        mass_kg=1.8,
        com_m=(0.0, 0.0006, 0.0004),
        inertia_kgm2=(0.0049, 0.0047, 0.0036),
    ),
    IiwaLink(
        pos_m=(0.0, 0.081, 0.0),
        quat_wxyz=_Q_YZ,
        lower_rad=-_J7,
        upper_rad=_J7,
        torque_limit_nm=40.0,
        mass_kg=1.2,
        com_m=(0.0, 0.0, 0.02),
        inertia_kgm2=(0.001, 0.001, 0.001),
    ),
)
"""Links 1..7, base to flange."""

BASE_MASS_KG = 5.0
"""Mass of the arm's base (link 0), kg."""
BASE_COM_M: tuple[float, float, float] = (-0.1, 0.0, 0.07)
"""Centre of mass of link 0 in its frame, m."""
BASE_INERTIA_KGM2: tuple[float, float, float] = (0.05, 0.06, 0.03)
"""Diagonal inertia of link 0, kg m^2."""
FLANGE_Z_M = 0.045
"""The tool flange (Menagerie's ``attachment_site``) along link 7's z, m."""
KP_NM_PER_RAD = 2000.0
"""Joint position servo stiffness, N m/rad."""
KV_NMS_PER_RAD = 200.0
"""Joint position servo damping, N m s/rad."""
ARMATURE_KGM2 = 0.2
"""Reflected rotor inertia per joint, kg m^2: our estimate (the Menagerie and Drake models give
none; a harmonic-drive joint's motor inertia times its ~100:1 ratio squared is of this order).
It also keeps MuJoCo's implicit servo damping, which the contact solver does not see, from
spinning a held object (docs/visuotactile.md, "Beyond the paper")."""
