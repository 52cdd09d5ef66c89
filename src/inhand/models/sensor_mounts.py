"""MjSpec mount helpers for tactile arrays: a flat pad (s2 Sec. II) and a hemispherical dome.

Each mount adds, into a child body welded to ``body`` (no joint, so the sensor sees the same weld
body's contacts):

- a colliding primitive with soft contact parameters (box for the pad, sphere for the dome), so
  that a contact interpenetrates by a fraction of a millimetre and MuJoCo's ``tactile`` depths
  light a footprint with area (FACTS: with default stiff contacts the depth is ~15 um and only
  1-4 taxels light);
- a non-colliding skin mesh over it (builtin ``plate`` or ``wedge``; every vertex is a taxel);
- MuJoCo's built-in ``tactile`` sensor on the skin (3N values: depths, then two slip blocks);
- a site that is the mount frame P: for the pad at the centre of the sensing face, z out of the
  face (towards the object), x along the columns, y along the rows; for the dome at the sphere
  centre, z through the pole.

The builtin meshes sense towards their own -z (the plate lies at z = -scale_z, the wedge's pole
is at -z), so the skin geom is turned 180 deg about x against P. The compiler re-centres and
re-orients meshes; consumers therefore take vertex positions from the compiled model
(``model.mesh_vert`` through ``geom_pos`` / ``geom_quat``), never from the builder's numbers.

Every element name is derived from the mount ``name`` (see :func:`tactile_element_names`); a
prefix added when the robot is attached applies in front of ``name``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco

from inhand.errors import ConfigError
from inhand.models.tactile_skin import add_skin_geom, add_tactile_sensor

__all__ = [
    "DOME_SOLIMP",
    "DOME_SOLREF",
    "PAD_SOLIMP",
    "PAD_SOLREF",
    "TactileElementNames",
    "add_tactile_dome",
    "add_tactile_pad",
    "tactile_element_names",
]

PAD_SOLREF: tuple[float, float] = (0.005, 1.0)
"""Pad contact (time constant s, damping ratio). With :data:`PAD_SOLIMP` a 1 N push of a 10 g,
1 mm radius probe sinks ~0.8 mm (measured in tests/models/test_sensor_mounts.py's setting): a
foam-like footprint of about the probe's size instead of a 15 um point."""
PAD_SOLIMP: tuple[float, float, float] = (0.9, 0.95, 0.001)
"""Pad contact impedance (dmin, dmax, width m)."""
DOME_SOLREF: tuple[float, float] = (0.005, 1.0)
"""Dome contact (time constant s, damping ratio)."""
DOME_SOLIMP: tuple[float, float, float] = (0.0, 0.95, 0.003)
"""Dome contact impedance (FACTS: soft fingertip contacts ``0 0.95 0.003`` give mm footprints)."""


@dataclass(frozen=True, kw_only=True)
class TactileElementNames:
    """Names of the model elements of one tactile mount called ``name``.

    Attributes:
        body: the child body welded to the carrier.
        site: the mount frame P.
        pad_geom: the colliding primitive whose contacts carry the force.
        skin_geom: the non-colliding skin mesh geom.
        mesh: the skin mesh (every vertex a taxel).
        sensor: MuJoCo's ``tactile`` sensor.
    """

    body: str
    site: str
    pad_geom: str
    skin_geom: str
    mesh: str
    sensor: str


def tactile_element_names(name: str) -> TactileElementNames:
    """The element names a mount called ``name`` creates (``name`` may carry a prefix)."""
    return TactileElementNames(
        body=f"{name}_body",
        site=f"{name}_site",
        pad_geom=f"{name}_pad",
        skin_geom=f"{name}_skin",
        mesh=f"{name}_skin_mesh",
        sensor=f"{name}_taxels",
    )


def _check_pose(pos: tuple[float, ...], quat: tuple[float, ...]) -> None:
    if len(pos) != 3 or not all(math.isfinite(v) for v in pos):
        raise ConfigError(f"pos must be three finite numbers (m), got {pos!r}")
    if len(quat) != 4 or not all(math.isfinite(v) for v in quat) or math.hypot(*quat) < 1e-9:
        raise ConfigError(f"quat must be a finite non-zero wxyz quaternion, got {quat!r}")


def _check_contact(solref: tuple[float, float], solimp: tuple[float, float, float]) -> None:
    if len(solref) != 2 or not all(math.isfinite(v) for v in solref):
        raise ConfigError(f"solref must be two finite numbers, got {solref!r}")
    if len(solimp) != 3 or not (0.0 <= solimp[0] <= solimp[1] < 1.0 and solimp[2] > 0.0):
        raise ConfigError(
            f"solimp must be (dmin, dmax, width) with 0<=dmin<=dmax<1, width>0, got {solimp!r}"
        )


def _mount(
    body: mujoco.MjsBody,
    child: mujoco.MjSpec,
    name: str,
    pos: tuple[float, float, float],
    quat: tuple[float, float, float, float],
) -> TactileElementNames:
    frame = body.add_frame(pos=list(pos), quat=list(quat))
    frame.attach_body(child.worldbody.first_body(), f"{name}_", "")
    return tactile_element_names(name)


def _child_spec(
    pad_type: mujoco.mjtGeom,
    pad_size: list[float],
    *,
    pad_pos: list[float],
    friction: float,
    solref: tuple[float, float],
    solimp: tuple[float, float, float],
    mass_kg: float,
) -> tuple[mujoco.MjSpec, mujoco.MjsMesh]:
    """The mount as a spec to attach: body, site P, colliding pad, skin geom and sensor.

    The skin geom sits at ``pad_pos`` (the plate's back face is the box centre; the wedge's
    centre is the sphere's), flipped so it senses out of P's +z. Returns the spec and its skin
    mesh, whose shape the caller makes.
    """
    child = mujoco.MjSpec()
    child.compiler.degree = False
    skin_mesh = child.add_mesh(name="skin_mesh")
    mount = child.worldbody.add_body(name="body")
    add_tactile_sensor(child, name="taxels", mesh="skin_mesh", skin_geom="skin")
    mount.add_site(name="site", size=[0.002, 0.0, 0.0])
    pad = mount.add_geom(
        name="pad",
        type=pad_type,
        size=pad_size,
        pos=pad_pos,
        friction=[friction, 0.005, 0.0001],
        rgba=[0.25, 0.25, 0.3, 1.0],
    )
    pad.solref = list(solref)
    pad.solimp[:3] = list(solimp)
    _set_mass(pad, mass_kg)
    add_skin_geom(mount, name="skin", mesh="skin_mesh", pos=pad_pos, rgba=(0.9, 0.6, 0.2, 0.3))
    return child, skin_mesh


def add_tactile_pad(
    body: mujoco.MjsBody,
    *,
    name: str,
    rows: int = 16,
    cols: int = 16,
    pitch_m: float = 0.005,
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0),
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0),
    thickness_m: float = 0.005,
    oversample: int = 1,
    solref: tuple[float, float] = PAD_SOLREF,
    solimp: tuple[float, float, float] = PAD_SOLIMP,
    friction: float = 1.0,
    mass_kg: float = 0.0,
) -> TactileElementNames:
    """Add a flat tactile pad (s2's 16 x 16 array, 5 mm pitch) to ``body``.

    Args:
        body: the carrier body (e.g. an arm's end effector).
        name: mount name; element names follow :func:`tactile_element_names`.
        rows, cols: taxels along P's y and x.
        pitch_m: taxel spacing, m.
        pos: sensing-face centre in the carrier frame, m.
        quat: orientation of P in the carrier frame, wxyz; P's z points out of the face.
        thickness_m: pad thickness behind the face (the colliding box), m.
        oversample: skin vertices per taxel along each axis (1: one depth sample per taxel).
            More samples resolve a footprint smaller than a taxel (a 2 mm probe on 5 mm taxels)
            at ~0.03 us per vertex per contacting primitive (FACTS).
        solref, solimp: contact parameters of the pad box (see :data:`PAD_SOLREF`).
        friction: sliding friction coefficient of the pad.
        mass_kg: mass of the pad box (0: massless, merged into the carrier's weld body).

    Returns:
        The names of the elements added.
    """
    if rows < 1 or cols < 1 or oversample < 1:
        raise ConfigError(f"rows, cols, oversample must be >= 1, got {rows}, {cols}, {oversample}")
    if not (
        math.isfinite(pitch_m) and pitch_m > 0 and math.isfinite(thickness_m) and thickness_m > 0
    ):
        raise ConfigError(f"pitch_m and thickness_m must be > 0 m, got {pitch_m}, {thickness_m}")
    _check_pose(pos, quat)
    _check_contact(solref, solimp)
    hx, hy, hz = cols * pitch_m / 2, rows * pitch_m / 2, thickness_m / 2
    # the plate lies at the skin's z = -hz and senses towards -z: flipped, at P's z = -hz,
    # it lies on the face (P's z = 0) and senses out of it
    child, skin_mesh = _child_spec(
        mujoco.mjtGeom.mjGEOM_BOX,
        [hx, hy, hz],
        pad_pos=[0.0, 0.0, -hz],
        friction=friction,
        solref=solref,
        solimp=solimp,
        mass_kg=mass_kg,
    )
    skin_mesh.make_plate([cols * oversample, rows * oversample])
    skin_mesh.scale = [hx, hy, hz]
    return _mount(body, child, name, pos, quat)


def _set_mass(geom: mujoco.MjsGeom, mass_kg: float) -> None:
    """The colliding primitive's mass: ``mass_kg``, or none at all for 0 (not its density's)."""
    if not (math.isfinite(mass_kg) and mass_kg >= 0):
        raise ConfigError(f"mass_kg must be finite and >= 0 kg, got {mass_kg}")
    if mass_kg > 0:
        geom.mass = mass_kg
    else:
        geom.mass = 0.0
        geom.density = 0.0


def add_tactile_dome(
    body: mujoco.MjsBody,
    *,
    name: str,
    radius_m: float,
    resolution: tuple[int, int] = (9, 9),
    fov_deg: tuple[float, float] = (90.0, 88.0),
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0),
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0),
    solref: tuple[float, float] = DOME_SOLREF,
    solimp: tuple[float, float, float] = DOME_SOLIMP,
    friction: float = 1.0,
    mass_kg: float = 0.0,
) -> TactileElementNames:
    """Add a hemispherical tactile dome (builtin ``wedge`` mesh) for a round fingertip.

    The taxel "image" is the wedge's vertex grid, ``resolution`` = (rows, cols) in mesh vertex
    order; an odd resolution puts a taxel at the pole (FACTS: ``wedge "N N 90 88 0"`` is
    practically a hemisphere).

    Args:
        body: the carrier body (e.g. an Allegro distal link).
        name: mount name; element names follow :func:`tactile_element_names`.
        radius_m: dome (and colliding sphere) radius, m.
        resolution: wedge (res_phi, res_theta) vertices; rows x cols of the image.
        fov_deg: wedge fields of view (phi in (0, 180], theta in (0, 90)), deg.
        pos: dome centre in the carrier frame, m.
        quat: orientation of P in the carrier frame, wxyz; P's z points through the pole.
        solref, solimp: contact parameters of the sphere (see :data:`DOME_SOLIMP`).
        friction: sliding friction coefficient.
        mass_kg: mass of the sphere (0: massless, merged into the carrier).

    Returns:
        The names of the elements added.
    """
    if not (math.isfinite(radius_m) and radius_m > 0):
        raise ConfigError(f"radius_m must be > 0 m, got {radius_m}")
    if len(resolution) != 2 or min(resolution) < 2:
        raise ConfigError(f"resolution must be two integers >= 2, got {resolution!r}")
    if not (0 < fov_deg[0] <= 180 and 0 < fov_deg[1] < 90):
        raise ConfigError(f"fov_deg must be (0, 180] x (0, 90) deg, got {fov_deg!r}")
    _check_pose(pos, quat)
    _check_contact(solref, solimp)
    child, skin_mesh = _child_spec(
        mujoco.mjtGeom.mjGEOM_SPHERE,
        [radius_m, 0.0, 0.0],
        pad_pos=[0.0, 0.0, 0.0],
        friction=friction,
        solref=solref,
        solimp=solimp,
        mass_kg=mass_kg,
    )
    skin_mesh.make_wedge([int(resolution[0]), int(resolution[1])], list(fov_deg), 0.0)
    skin_mesh.scale = [radius_m] * 3
    return _mount(body, child, name, pos, quat)
