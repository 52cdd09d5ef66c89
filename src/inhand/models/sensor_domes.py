"""MjSpec helper: an optical three-axis tactile dome (s4 Sec. III) on a body.

What it adds to the body (all names start with ``prefix``):

- ``<prefix>pad``: the colliding geom, a sphere of radius ``radius_m`` centred on the dome centre
  (the half below the mounting plane sits inside the fingertip), with soft contact parameters and
  ``priority=1`` so that its solref / solimp win over the other geom's (MuJoCo's mixing rule).
  Soft contacts give mm-scale, multi-taxel footprints (FACTS, MuJoCo 4.0.1, tactile sensor).
- ``<prefix>skin``: a non-colliding mesh geom over the pad, MuJoCo's builtin ``wedge`` mesh
  (res x res vertices, fov 90 x 88 deg: practically a hemisphere) scaled to the pad radius. It
  carries the sensing geometry only: every vertex is a taxel.
- ``<prefix>tactile``: MuJoCo's built-in ``tactile`` sensor on that mesh: per taxel the
  penetration depth of whatever touches the pad (m), then two blocks of tangential slip speeds.
- ``<prefix>site``: the sensor frame S at the dome centre, z along the dome axis, outward.

The builtin wedge faces its geom's -z, so the skin geom is turned 180 deg about x: its taxels
then cover the hemisphere z_S >= 0. The 41 sensing elements of the dome are a property of the
device (:mod:`inhand.sensors.optical_dome`), not of the model: they group these taxels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco

from inhand.errors import ConfigError
from inhand.models.tactile_skin import add_skin_geom, add_tactile_sensor

__all__ = ["DomeGeometry", "DomeNames", "add_optical_dome", "dome_names"]


@dataclass(frozen=True, kw_only=True)
class DomeGeometry:
    """The simulated dome.

    Attributes:
        radius_m: dome (and pad sphere) radius, m. Default 12 mm: our choice, an Allegro-size
            fingertip; s4 gives no dimension.
        taxel_resolution: wedge resolution per direction (res x res taxels). Odd puts a taxel
            at the pole. Default 25 (625 taxels, about 15 per element; spacing ~1 mm at 12 mm
            radius). Cost grows with it: ~0.03 us per taxel per touching primitive (FACTS).
        solref: contact (time constant s, damping ratio) of the pad. Default (0.005, 1): the
            tuned s4 value of FACTS.
        solimp: contact impedance (dmin, dmax, width m, midpoint, power). Default
            (0, 0.95, 0.003, 0.5, 2): the soft-fingertip setting of FACTS (mm-scale footprints).
        friction: (sliding, torsional, rolling) friction of the pad (silicone on most things:
            1.0 sliding, our choice).
        rgba: colour of the pad.
    """

    radius_m: float = 0.012
    taxel_resolution: int = 25
    solref: tuple[float, float] = (0.005, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.0, 0.95, 0.003, 0.5, 2.0)
    friction: tuple[float, float, float] = (1.0, 0.005, 0.0001)
    rgba: tuple[float, float, float, float] = (0.85, 0.85, 0.9, 0.6)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.radius_m) and 0.001 <= self.radius_m <= 0.1):
            raise ConfigError(f"radius_m must be in [0.001, 0.1] m, got {self.radius_m}")
        if not (isinstance(self.taxel_resolution, int) and 5 <= self.taxel_resolution <= 81):
            raise ConfigError(
                f"taxel_resolution must be an integer in [5, 81], got {self.taxel_resolution!r}"
            )
        if len(self.solref) != 2 or not all(math.isfinite(v) for v in self.solref):
            raise ConfigError(f"solref must be two finite numbers, got {self.solref!r}")
        if len(self.solimp) != 5 or not all(math.isfinite(v) for v in self.solimp):
            raise ConfigError(f"solimp must be five finite numbers, got {self.solimp!r}")
        if len(self.friction) != 3 or not all(math.isfinite(v) and v >= 0 for v in self.friction):
            raise ConfigError(f"friction must be three finite values >= 0, got {self.friction!r}")


@dataclass(frozen=True)
class DomeNames:
    """Names of the elements :func:`add_optical_dome` adds (pad geom, skin geom and mesh,
    tactile sensor, sensor-frame site)."""

    pad_geom: str
    skin_geom: str
    mesh: str
    tactile_sensor: str
    site: str


def dome_names(prefix: str) -> DomeNames:
    """The names :func:`add_optical_dome` uses for ``prefix``."""
    return DomeNames(
        pad_geom=f"{prefix}pad",
        skin_geom=f"{prefix}skin",
        mesh=f"{prefix}skin_mesh",
        tactile_sensor=f"{prefix}tactile",
        site=f"{prefix}site",
    )


def add_optical_dome(
    spec: mujoco.MjSpec,
    body: mujoco.MjsBody,
    *,
    prefix: str,
    geometry: DomeGeometry | None = None,
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0),
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0),
) -> DomeNames:
    """Add a dome sensor to ``body`` of ``spec``: pad, skin mesh, tactile sensor and site S.

    Args:
        spec: the spec that owns ``body`` (meshes and sensors are spec-level).
        body: the body the dome is fixed to (e.g. a fingertip link).
        prefix: name prefix, unique in the spec (e.g. ``"f1_dome_"``).
        geometry: the dome's size, taxels and contact (defaults: :class:`DomeGeometry`).
        pos: dome centre in the body frame, m.
        quat: orientation of S in the body frame, wxyz (z_S is the dome axis).

    Returns:
        The names of what was added.
    """
    if not prefix:
        raise ConfigError("add_optical_dome needs a non-empty prefix")
    geo = geometry or DomeGeometry()
    names = dome_names(prefix)
    r = geo.radius_m
    res = geo.taxel_resolution
    mesh = spec.add_mesh(name=names.mesh)
    mesh.make_wedge(resolution=[res, res], fov=[90.0, 88.0], gamma=0.0)
    mesh.scale = [r, r, r]
    body.add_site(name=names.site, pos=list(pos), quat=list(quat), size=[0.001, 0.0, 0.0])
    frame = body.add_frame(pos=list(pos), quat=list(quat))
    frame.add_geom(
        name=names.pad_geom,
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[r, 0.0, 0.0],
        solref=list(geo.solref),
        solimp=list(geo.solimp),
        friction=list(geo.friction),
        priority=1,
        condim=3,
        rgba=list(geo.rgba),
    )
    # the wedge faces -z: flipped, it covers z_S >= 0
    add_skin_geom(frame, name=names.skin_geom, mesh=names.mesh, rgba=(0.2, 0.4, 0.9, 0.3))
    add_tactile_sensor(spec, name=names.tactile_sensor, mesh=names.mesh, skin_geom=names.skin_geom)
    return names
