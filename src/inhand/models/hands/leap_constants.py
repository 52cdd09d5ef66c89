"""Numbers of the LEAP-like right hand (:mod:`inhand.models.hands.leap`): names, one finger's
kinematics, where the four fingers sit on the palm, masses, servos, contacts, grasp layout.

Source: MuJoCo Menagerie ``leap_hand/right_hand.xml`` (MIT licence, Copyright 2023 Ananye
Agarwal; the LEAP Hand of Shaw, Agarwal and Pathak, RSS 2023, Carnegie Mellon University). Its
numbers, read as numbers (no file copied, no meshes): the finger's link offsets, joint axes and
ranges, the 45.4 mm finger spacing, link and palm masses, link collision boxes, joint damping
and friction loss, position-servo gains. Ours: the fingertip sphere, fitted to Menagerie's tip
pad (``tip.obj``: 20.8 x 24.2 mm cross-section, rounded end 50 mm beyond the dip axis); the
thumb, which as in the s3 paper's modified hand ("each finger shares a uniform kinematic
structure", Sec. III.A) is a fourth LEAP finger, mounted on the palm opposite the other three;
the palm box, the grasp layout and the contact settings.

Frames. The palm frame {W} follows the project's convention for hands: x the palm normal
(out of the grasping side), y across the fingers from ring to index, z along the fingers. Its
origin is where the middle finger's mcp axis crosses that finger's mid-plane. Each finger is
mounted in a frame F (origin on its mcp axis in its mid-plane; for index, middle and ring F has
W's axes) and is the same chain in F: the base, proximal, medial and distal links with
Menagerie's body frames (their quaternions rounded to the exact right angles they stand for).
Every joint turns about its link frame's -z; positive angles flex the finger towards the palm
normal (mcp, pip, dip) or turn it towards its mount frame's -y (rot). At q = 0 a finger lies
straight along F's z: pip 53.1 mm, dip 89.2 mm and the fingertip centre 127.2 mm out.
"""

from __future__ import annotations

import math

__all__ = [
    "ACTUATOR_NAMES",
    "DISTAL_CAPSULE",
    "FINGER_JOINTS",
    "FINGER_LINKS",
    "FINGER_MOUNTS",
    "FINGER_NAMES",
    "GRASP_CENTER",
    "GRASP_LATERAL_OFFSET",
    "GRASP_OPENING",
    "JOINT_DAMPING",
    "JOINT_FRICTIONLOSS",
    "JOINT_NAMES",
    "KP",
    "KV",
    "LINK_BOXES",
    "LINK_MASSES",
    "LINK_NAMES",
    "PALM_BOX",
    "PALM_MASS",
    "THUMB_MOUNT_Z",
    "TIP_CENTER_L",
    "TIP_CONDIM",
    "TIP_FRICTION",
    "TIP_GEOM_NAMES",
    "TIP_RADIUS",
    "TIP_SITE_NAMES",
    "TIP_SOLIMP",
    "TIP_SOLMIX",
    "TIP_SOLREF",
    "Link",
]

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]

FINGER_NAMES: tuple[str, ...] = ("index", "middle", "ring", "thumb")
FINGER_JOINTS: tuple[str, ...] = ("mcp", "rot", "pip", "dip")
"""Per finger, base to tip: mcp flexion, rot abduction, pip and dip flexion (Menagerie's)."""
LINK_NAMES: tuple[str, ...] = ("base", "proximal", "medial", "distal")
"""The links the joints move (Menagerie's bs, px, md, ds)."""
JOINT_NAMES: tuple[str, ...] = tuple(f"{f}_{j}" for f in FINGER_NAMES for j in FINGER_JOINTS)
ACTUATOR_NAMES: tuple[str, ...] = JOINT_NAMES
TIP_GEOM_NAMES: tuple[str, ...] = tuple(f"{f}_tip" for f in FINGER_NAMES)
TIP_SITE_NAMES: tuple[str, ...] = TIP_GEOM_NAMES

# -- one finger ---------------------------------------------------------------------------------
Link = tuple[Vec3, Quat, tuple[float, float]]
"""A link: its frame's position (m) and orientation in its parent at q = 0, its joint's range
(rad); the joint turns about the link frame's -z."""
_H = math.sqrt(0.5)
FINGER_LINKS: tuple[Link, ...] = (
    ((0.0, 0.0149, 0.0), (_H, _H, 0.0, 0.0), (-0.314, 2.23)),
    ((-0.0122, 0.0381, 0.0145), (0.5, -0.5, -0.5, 0.5), (-1.047, 1.047)),
    ((0.015, 0.0143, -0.013), (0.5, 0.5, -0.5, 0.5), (-0.506, 1.885)),
    ((0.0, -0.0361, 0.0002), (1.0, 0.0, 0.0, 0.0), (-0.366, 2.042)),
)
"""Base (in the mount frame F: Menagerie's anchor 14.9 mm beside the finger's mid-plane),
proximal, medial and distal (each in the previous link)."""
LINK_BOXES: tuple[tuple[Vec3, Vec3], ...] = (
    ((0.014, 0.02, 0.01), (-0.027, 0.042, 0.015)),
    ((0.017, 0.013, 0.011), (0.0075, -0.0002, -0.011)),
    ((0.017, 0.025, 0.013), (0.0075, -0.021, 0.015)),
)
"""Collision box (half-extents, centre; m, in the link frame) of the base (its rot motor),
proximal and medial links (Menagerie's largest boxes; the medial one spans all of its boxes)."""
DISTAL_CAPSULE: tuple[float, Vec3, Vec3] = (
    0.0095,
    (-0.0008, -0.004, 0.0145),
    (-0.0008, -0.028, 0.0145),
)
"""The distal link's collision capsule behind the fingertip sphere: radius, from, to (m, in the
distal frame); the sphere stands 2.5 mm proud of it towards the palm side, where tips touch."""
TIP_RADIUS = 0.012
"""Fingertip sphere radius, m: the tip pad's half-width (Menagerie's pad is 20.8 x 24.2 mm)."""
TIP_CENTER_L: Vec3 = (-0.0008, -0.038, 0.0145)
"""Fingertip sphere centre in the distal link frame, m: the centre of the pad's cross-section
(on the finger's mid-plane), one radius short of the pad's end 50 mm beyond the dip axis."""

# -- the hand -----------------------------------------------------------------------------------
FINGER_SPACING = 0.0454
"""Distance between neighbouring fingers' mid-planes, m (Menagerie's)."""
THUMB_MOUNT_Z = -0.12
"""The thumb's mcp axis on the palm's z, m: 120 mm below the fingers' (ours)."""
FINGER_MOUNTS: dict[str, tuple[Vec3, Quat]] = {
    "index": ((0.0, FINGER_SPACING, 0.0), (1.0, 0.0, 0.0, 0.0)),
    "middle": ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)),
    "ring": ((0.0, -FINGER_SPACING, 0.0), (1.0, 0.0, 0.0, 0.0)),
    "thumb": ((0.0, 0.0, THUMB_MOUNT_Z), (0.0, 1.0, 0.0, 0.0)),
}
"""Each finger's mount frame F in {W}: the three fingers side by side at the palm's top edge;
the thumb on the middle finger's mid-plane at the palm's bottom edge, turned 180 deg about the
palm normal so that it extends along -z and flexes towards the palm normal like the others."""
GRASP_CENTER: Vec3 = (0.115, 0.0, THUMB_MOUNT_Z / 2.0)
"""Default grasp centre in {W}, m: 115 mm out along the palm normal, midway between the
fingers' and the thumb's mcp axes (ours)."""
GRASP_LATERAL_OFFSET = 0.028
"""Index and ring fingertips' offset from the grasp centre across the palm, m (ours). Closer,
their medial links (26 mm wide motors) hit the middle finger's around the egg or the cup;
further, closing along z they would graze the 43 mm egg (a 5.5 mm overlap here)."""
GRASP_OPENING = 0.06
"""Default distance of the waiting fingertips from the grasp centre along the palm's z, m:
13 mm clear of the 70 mm cup, 27 mm of the egg (ours)."""
PALM_BOX: tuple[Vec3, Vec3] = ((0.023, 0.058, 0.055), (-0.007, 0.0, -0.06))
"""Palm collision box (half-extents, centre) in {W}, m: Menagerie's palm thickness (its front
face 15.8 mm in front of the mcp axes) and width, as long as the fingers and thumb are apart."""

# -- dynamics -----------------------------------------------------------------------------------
PALM_MASS = 0.237
"""Palm mass, kg (Menagerie)."""
LINK_MASSES: tuple[float, float, float, float] = (0.044, 0.032, 0.037, 0.016)
"""Base, proximal, medial, distal link masses, kg (Menagerie's finger; the thumb has them too)."""
KP = 3.0
"""Position-servo stiffness, N m/rad (Menagerie; the real LEAP runs about 3)."""
KV = 0.01
"""Position-servo velocity gain, N m s/rad (Menagerie)."""
JOINT_DAMPING = 0.03
"""Joint damping, N m s/rad (Menagerie)."""
JOINT_FRICTIONLOSS = 0.001
"""Joint dry friction, N m (Menagerie)."""

# -- fingertip contacts -------------------------------------------------------------------------
TIP_CONDIM = 3
"""Fingertip contact dimension: normal and two tangential (a contact takes the larger of the
tip's and the other geom's, so a catalog object's condim 4 adds torsional friction). Not 4:
with condim 4 and MuJoCo's no-slip solver, a tip pressed on a fixed geom (a table) got bogus
friction forces of 1e5 N and a third of the normal force, because the rot joint, near the
contact normal in a flexed finger, couples the lateral slip and the spin the contact resists."""
TIP_FRICTION: Vec3 = (0.5, 0.005, 0.0001)
"""Fingertip sliding (Menagerie's tip), torsional (m) and rolling (m) friction. The tips have
no contact priority, so a contact takes the larger of the tip's and the object's coefficients:
an object's own friction (the s3 egg's 0.6, the cup's 0.65) holds whenever it is above 0.5."""
TIP_SOLREF: tuple[float, float] = (0.005, 2.0)
"""Fingertip contact time constant (s, >= 2 physics steps) and damping ratio (the Allegro's)."""
TIP_SOLIMP: tuple[float, float, float, float, float] = (0.9, 0.95, 0.001, 0.5, 2.0)
"""Fingertip impedance (d0, dwidth, width m, midpoint, power), the Allegro's pad."""
TIP_SOLMIX = 1000.0
"""Fingertip weight when MuJoCo averages a contact's solref / solimp with the other geom's:
the tip's softness (weight 0.999) sets the contact whatever the object's settings."""
