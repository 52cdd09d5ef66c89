"""Unknown objects for the simulator: primitive and convex-hull bodies, random draws, a catalog.

"Unknown" means the controller is not told: the simulator still needs a body. An
:class:`ObjectSpec` describes one rigid object in its own frame O (geometry in MuJoCo geom
``size`` semantics, mass, sliding friction, optional crush force); :func:`add_object` adds it to an
``mujoco.MjSpec`` as a free body; :func:`random_object` draws one from a seeded generator within
:class:`ObjectRanges`; :data:`CATALOG` holds named objects, including the papers' ones.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Literal, get_args

import mujoco
import numpy as np

from inhand.errors import ConfigError, ModelError

__all__ = [
    "CATALOG",
    "DEFAULT_RANGES",
    "ObjectRanges",
    "ObjectSpec",
    "Shape",
    "add_object",
    "get_object",
    "random_object",
]

Shape = Literal["box", "cylinder", "sphere", "ellipsoid", "capsule", "hull"]
SHAPES: tuple[str, ...] = get_args(Shape)
_G = mujoco.mjtGeom
# shape -> (number of size values, their meaning, MuJoCo geom type)
_SHAPE_INFO = {
    "box": (3, "half-extents (x, y, z)", _G.mjGEOM_BOX),
    "cylinder": (2, "(radius, half-length)", _G.mjGEOM_CYLINDER),
    "sphere": (1, "(radius,)", _G.mjGEOM_SPHERE),
    "ellipsoid": (3, "semi-axes (x, y, z)", _G.mjGEOM_ELLIPSOID),
    "capsule": (2, "(radius, half-length of the cylindrical part)", _G.mjGEOM_CAPSULE),
    "hull": (0, "() (the geometry is in vertices)", _G.mjGEOM_MESH),
}
_MAX_SIZE_M = 1.0
_MAX_MASS_KG = 50.0
_MAX_FRICTION = 5.0
_TORSIONAL_FRICTION_M = 0.005  # MuJoCo's default torsional coefficient, used with condim 4
_ROLLING_FRICTION_M = 0.0001  # MuJoCo's default; inactive at condim 4


def _check_range(name: str, value: float, low: float, high: float, *, low_open: bool) -> None:
    ok = math.isfinite(value) and (value > low if low_open else value >= low) and value <= high
    if not ok:
        bracket = "(" if low_open else "["
        raise ConfigError(f"{name} must be in {bracket}{low:g}, {high:g}], got {value!r}")


@dataclass(frozen=True, kw_only=True)
class ObjectSpec:
    """One rigid object, in its own frame O.

    Attributes:
        name: a label for logs and results (not the MuJoCo body name).
        shape: one of ``SHAPES``.
        size: MuJoCo geom ``size`` of the primitive, m: box half-extents (3), cylinder
            (radius, half-length), sphere (radius,), ellipsoid semi-axes (3), capsule (radius,
            half-length of the cylinder part); ``()`` for a hull. Each in (0, 1] m.
        vertices: hull only: points in frame O, m, at least 4 and not coplanar. MuJoCo builds
            their convex hull.
        mass: total mass, kg, in (0, 50].
        friction: sliding friction coefficient, in (0, 5].
        crush_force: contact force above which the object counts as broken, N; None for an
            unbreakable object.
        rgba: colour, four values in [0, 1].
    """

    name: str
    shape: Shape
    size: tuple[float, ...] = ()
    vertices: tuple[tuple[float, float, float], ...] = ()
    mass: float
    friction: float
    crush_force: float | None = None
    rgba: tuple[float, float, float, float] = (0.85, 0.55, 0.25, 1.0)

    def __post_init__(self) -> None:
        if not self.name:
            raise ConfigError("ObjectSpec.name must be a non-empty string, got ''")
        if self.shape not in SHAPES:
            raise ConfigError(f"ObjectSpec.shape must be one of {SHAPES}, got {self.shape!r}")
        size = tuple(float(s) for s in self.size)
        n_size, meaning, _ = _SHAPE_INFO[self.shape]
        if len(size) != n_size:
            raise ConfigError(
                f"ObjectSpec.size of a {self.shape} must be {meaning}, {n_size} values, "
                f"got {self.size!r}"
            )
        for i, s in enumerate(size):
            _check_range(f"ObjectSpec.size[{i}] (m)", s, 0.0, _MAX_SIZE_M, low_open=True)
        verts = tuple(tuple(float(c) for c in v) for v in self.vertices)
        if self.shape == "hull":
            _check_hull(verts)
        elif verts:
            raise ConfigError(f"ObjectSpec.vertices is for shape 'hull' only, got {self.shape!r}")
        _check_range("ObjectSpec.mass (kg)", float(self.mass), 0.0, _MAX_MASS_KG, low_open=True)
        _check_range("ObjectSpec.friction", float(self.friction), 0.0, _MAX_FRICTION, low_open=True)
        if self.crush_force is not None:
            _check_range(
                "ObjectSpec.crush_force (N)", float(self.crush_force), 0.0, math.inf, low_open=True
            )
        rgba = tuple(float(c) for c in self.rgba)
        if len(rgba) != 4 or not all(0.0 <= c <= 1.0 for c in rgba):
            raise ConfigError(f"ObjectSpec.rgba must be 4 values in [0, 1], got {self.rgba!r}")
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "vertices", verts)
        object.__setattr__(self, "rgba", rgba)

    @property
    def bounding_radius(self) -> float:
        """Radius of the smallest sphere about the origin of O that contains the object, m."""
        s = self.size
        match self.shape:
            case "box":
                return math.sqrt(s[0] ** 2 + s[1] ** 2 + s[2] ** 2)
            case "cylinder":
                return math.hypot(s[0], s[1])
            case "sphere":
                return s[0]
            case "ellipsoid":
                return max(s)
            case "capsule":
                return s[0] + s[1]
            case _:
                return float(np.max(np.linalg.norm(np.asarray(self.vertices), axis=1)))

    def describe(self) -> dict[str, Any]:
        """A JSON-friendly summary (SI units in the keys) for results files."""
        return {
            "name": self.name,
            "shape": self.shape,
            "size_m": list(self.size),
            "n_vertices": len(self.vertices),
            "mass_kg": float(self.mass),
            "friction": float(self.friction),
            "crush_force_n": None if self.crush_force is None else float(self.crush_force),
            "bounding_radius_m": self.bounding_radius,
        }


def _check_hull(verts: tuple[tuple[float, ...], ...]) -> None:
    if len(verts) < 4 or any(len(v) != 3 for v in verts):
        raise ConfigError(
            f"ObjectSpec.vertices of a hull must be at least 4 points (x, y, z), got {len(verts)}"
        )
    V = np.asarray(verts, dtype=float)
    if not np.all(np.isfinite(V)) or np.max(np.abs(V)) > _MAX_SIZE_M:
        raise ConfigError(f"ObjectSpec.vertices must be finite and within 1 m of O, got {V}")
    sv = np.linalg.svd(V - V.mean(axis=0), compute_uv=False)
    if sv[2] <= 1e-6 * max(sv[0], 1e-12):
        raise ConfigError(
            f"ObjectSpec.vertices must span 3-D (not coplanar), singular values {sv.tolist()}"
        )


@dataclass(frozen=True, kw_only=True)
class ObjectRanges:
    """Ranges of :func:`random_object` (our choice, sized for an Allegro right hand).

    An Allegro right hand grasps between the thumb and the opposing fingers at a characteristic
    width of about 40-70 mm (power and precision grasps; our estimate from its ~0.1 m fingers and
    ~14 mm tips, not a paper's number); lengths along the other axis go to 90 mm. Each pair is
    (low, high), drawn uniformly.

    Attributes:
        width_m: full width across the grasp, m: box x/y edges, cylinder / capsule / sphere
            diameter, ellipsoid and hull x/y axes.
        length_m: full length along the object's z, m: box z edge, cylinder length, ellipsoid and
            hull z axis.
        capsule_half_length_m: half-length of a capsule's cylindrical part, m.
        mass_kg: mass, kg.
        friction: sliding friction coefficient.
        hull_points: number of hull points, inclusive.
        hull_perturbation: relative radial perturbation of hull points about the ellipsoid.
    """

    width_m: tuple[float, float] = (0.040, 0.070)
    length_m: tuple[float, float] = (0.040, 0.090)
    capsule_half_length_m: tuple[float, float] = (0.005, 0.020)
    mass_kg: tuple[float, float] = (0.05, 0.20)
    friction: tuple[float, float] = (0.6, 1.2)
    hull_points: tuple[int, int] = (12, 20)
    hull_perturbation: float = 0.15

    def __post_init__(self) -> None:
        for name in ("width_m", "length_m", "capsule_half_length_m", "mass_kg", "friction"):
            low, high = getattr(self, name)
            if not (math.isfinite(low) and math.isfinite(high) and 0.0 < low <= high):
                raise ConfigError(f"ObjectRanges.{name} must be 0 < low <= high, got {(low, high)}")
        n0, n1 = self.hull_points
        if not 4 <= n0 <= n1:
            raise ConfigError(f"ObjectRanges.hull_points must be 4 <= low <= high, got {(n0, n1)}")
        _check_range(
            "ObjectRanges.hull_perturbation", self.hull_perturbation, 0.0, 0.5, low_open=False
        )


DEFAULT_RANGES = ObjectRanges()


def random_object(rng: np.random.Generator, *, ranges: ObjectRanges = DEFAULT_RANGES) -> ObjectSpec:
    """Draw a random object: shape uniform over ``SHAPES``, sizes, mass, friction within ranges.

    Each quantity is its own draw from ``rng`` (shape, sizes, mass, friction, hull points), so
    the same seed reproduces the object. A hull is 12-20 points on an ellipsoid whose semi-axes
    are drawn like an ellipsoid's, each point's radius scaled by 1 + U(-p, p) (p =
    ``hull_perturbation``). Random objects are unbreakable.
    """
    shape: Shape = SHAPES[int(rng.integers(len(SHAPES)))]  # type: ignore[assignment]
    half_w = 0.5 * rng.uniform(*ranges.width_m, size=2)
    half_l = 0.5 * float(rng.uniform(*ranges.length_m))
    size: tuple[float, ...] = ()
    vertices: tuple[tuple[float, float, float], ...] = ()
    match shape:
        case "box" | "ellipsoid":
            size = (float(half_w[0]), float(half_w[1]), half_l)
        case "cylinder":
            size = (float(half_w[0]), half_l)
        case "sphere":
            size = (float(half_w[0]),)
        case "capsule":
            size = (float(half_w[0]), float(rng.uniform(*ranges.capsule_half_length_m)))
        case _:
            n = int(rng.integers(ranges.hull_points[0], ranges.hull_points[1] + 1))
            dirs = rng.normal(size=(n, 3))
            dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
            p = ranges.hull_perturbation
            radial = 1.0 + rng.uniform(-p, p, size=(n, 1))
            pts = dirs * np.array([half_w[0], half_w[1], half_l]) * radial
            vertices = tuple((float(x), float(y), float(z)) for x, y, z in pts)
    mass = float(rng.uniform(*ranges.mass_kg))
    mu = float(rng.uniform(*ranges.friction))
    name = f"random_{shape}"
    return ObjectSpec(name=name, shape=shape, size=size, vertices=vertices, mass=mass, friction=mu)


# name, shape, size (geom semantics, m), mass (kg), mu, crush force (N); sources in CATALOG.
_CATALOG_ROWS: tuple[tuple[str, Shape, tuple[float, ...], float, float, float | None], ...] = (
    ("cube_50", "box", (0.025, 0.025, 0.025), 0.1, 1.0, None),
    ("cylinder_60", "cylinder", (0.03, 0.04), 0.1, 1.0, None),
    ("sphere_55", "sphere", (0.0275,), 0.1, 1.0, None),
    ("box_40x60x70", "box", (0.02, 0.03, 0.035), 0.1, 1.0, None),
    ("egg", "ellipsoid", (0.0215, 0.0215, 0.0285), 0.0525, 0.6, 25.0),
    ("cup_empty", "cylinder", (0.035, 0.045), 0.008, 0.65, 1.5),
    ("cup_water", "cylinder", (0.035, 0.045), 0.058, 0.65, 1.5),
    ("wood_block", "box", (0.025, 0.025, 0.025), 0.1, 0.5, None),
    ("paper_box", "box", (0.02, 0.02, 0.02), 0.0005, 0.6, 1.5),
    ("pad_box_160", "box", (0.08, 0.03, 0.03), 0.2, 1.0, None),
    ("pad_box_120", "box", (0.06, 0.035, 0.035), 0.25, 0.9, None),
    ("pad_cylinder_120", "cylinder", (0.06, 0.035), 0.2, 1.0, None),
)

CATALOG: Mapping[str, ObjectSpec] = MappingProxyType(
    {
        name: ObjectSpec(name=name, shape=shape, size=size, mass=m, friction=mu, crush_force=fc)
        for name, shape, size, m, mu, fc in _CATALOG_ROWS
    }
)
"""Named objects (read-only). Where each number comes from:

  cube_50 .. box_40x60x70: ours, sized for an Allegro grasp (cube_50 is the reorient default).
  egg: s3 Sec. III.3 gives 0.0525 kg and mu 0.6; the 43 x 43 x 57 mm size and the 25 N crush
    force (the low end of quasi-static raw-egg breaking loads) are ours.
  cup_empty / cup_water: s3 Sec. III.2 gives 0.008 / 0.058 kg and mu 0.65; r 35 mm x 90 mm and
    the 1.5 N crush force are ours (FACTS, s3 prototype).
  wood_block: s4 Sec. VI, "a cubic shape wood block"; 50 mm, 0.1 kg (800 kg/m^3), mu 0.5 ours.
  paper_box: s4 Sec. VI, cube-shaped thin paper box of "about 0.5 grams"; 40 mm, mu 0.6 and
    the 1.5 N crush force are ours (FACTS, s4 prototype).
  pad_box_160 .. pad_cylinder_120: ours, sized for s2's 8 x 8 cm pads (x across the squeeze;
    pad_box_160 is the visuotactile default: the 0.2 kg, mu 1 box of FACTS's s2 prototype).
"""


def get_object(name: str) -> ObjectSpec:
    """The catalog object ``name``.

    Raises:
        ConfigError: for an unknown name; the message lists the names that exist.
    """
    if name not in CATALOG:
        close = difflib.get_close_matches(name, CATALOG, n=3)
        hint = f" (did you mean {', '.join(close)}?)" if close else ""
        raise ConfigError(f"unknown object {name!r}{hint}; catalog: {', '.join(sorted(CATALOG))}")
    return CATALOG[name]


def _vec(name: str, value: Sequence[float], n: int) -> list[float]:
    v = [float(x) for x in value]
    if len(v) != n or not all(math.isfinite(x) for x in v):
        raise ConfigError(f"{name} must be {n} finite numbers, got {value!r}")
    return v


def add_object(
    spec: mujoco.MjSpec,
    obj: ObjectSpec,
    *,
    pos_W: Sequence[float],
    quat_wxyz: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
    body_name: str = "object",
) -> mujoco.MjsBody:
    """Add ``obj`` to ``spec`` as a free body in the world, frame O = the body frame.

    The body ``body_name`` gets a free joint ``f"{body_name}_joint"`` and one geom
    ``f"{body_name}_geom"`` (for a hull, a mesh ``f"{body_name}_mesh"`` of the vertices; MuJoCo
    uses their convex hull). The geom's ``mass`` sets the body's total mass exactly (inertia
    from the geometry, uniform density); friction (mu, 0.005 m torsional, 1e-4 m rolling) with
    condim 4. Independent of ``spec.compiler.degree`` (orientation is a quaternion).

    Args:
        spec: the scene being built.
        obj: the object.
        pos_W: initial position of O in the world, m.
        quat_wxyz: initial orientation of O in the world (normalised here).
        body_name: MuJoCo body name; must not exist yet.

    Raises:
        ConfigError: bad pose. ModelError: the body or mesh name is taken.
    """
    pos = _vec("pos_W", pos_W, 3)
    quat = np.asarray(_vec("quat_wxyz", quat_wxyz, 4))
    if np.linalg.norm(quat) < 1e-9:
        raise ConfigError(f"quat_wxyz must be non-zero, got {list(quat_wxyz)!r}")
    for kind, name in (
        ("body", body_name),
        ("geom", f"{body_name}_geom"),
        ("joint", f"{body_name}_joint"),
    ):
        if getattr(spec, kind)(name) is not None:
            raise ModelError(f"the spec already has a {kind} named {name!r}")
    geom_kw: dict[str, Any] = {}
    if obj.shape == "hull":
        mesh_name = f"{body_name}_mesh"
        if spec.mesh(mesh_name) is not None:
            raise ModelError(f"the spec already has a mesh named {mesh_name!r}")
        spec.add_mesh(name=mesh_name, uservert=np.asarray(obj.vertices).ravel().tolist())
        geom_kw["meshname"] = mesh_name
    else:
        geom_kw["size"] = list(obj.size) + [0.0] * (3 - len(obj.size))
    body = spec.worldbody.add_body(name=body_name, pos=pos, quat=(quat / np.linalg.norm(quat)))
    body.add_freejoint(name=f"{body_name}_joint")
    body.add_geom(
        name=f"{body_name}_geom",
        type=_SHAPE_INFO[obj.shape][2],
        mass=float(obj.mass),
        friction=[float(obj.friction), _TORSIONAL_FRICTION_M, _ROLLING_FRICTION_M],
        condim=4,
        rgba=list(obj.rgba),
        **geom_kw,
    )
    return body
