"""Objects: validation, reproducible random draws, exact mass and resting on a floor in MuJoCo."""

from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pytest

from inhand.errors import ConfigError, ModelError
from inhand.models.objects import (
    CATALOG,
    ObjectRanges,
    ObjectSpec,
    add_object,
    get_object,
    random_object,
)

_RANDOM = [random_object(np.random.default_rng(seed)) for seed in range(30)]


def _scene(obj: ObjectSpec, *, z: float | None = None) -> tuple[mujoco.MjModel, mujoco.MjData]:
    spec = mujoco.MjSpec()
    spec.option.timestep = 0.002
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1])
    z0 = obj.bounding_radius + 0.002 if z is None else z
    add_object(spec, obj, pos_W=(0.0, 0.0, z0))
    model = spec.compile()
    return model, mujoco.MjData(model)


@pytest.mark.parametrize("obj", list(CATALOG.values()) + _RANDOM, ids=lambda o: o.name)
def test_object_has_exact_mass_and_rests_on_floor(obj: ObjectSpec) -> None:
    model, data = _scene(obj)
    body = model.body("object").id
    assert model.body_mass[body] == pytest.approx(obj.mass, rel=1e-12)
    assert model.geom("object_geom").friction[0] == pytest.approx(obj.friction)
    assert model.geom("object_geom").condim == 4
    z0 = float(data.qpos[2])
    for _ in range(250):  # 0.5 s
        mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    assert not np.any(data.warning.number), "MuJoCo warnings"
    floor = model.geom("floor").id
    dists = [c.dist for c in data.contact[: data.ncon] if floor in (c.geom1, c.geom2)]
    assert dists, "object does not touch the floor"
    assert min(dists) > -1e-3, "object sinks into the floor"
    assert data.qpos[2] <= z0 + 1e-6  # it came down, not up
    assert data.qpos[2] > 0.0
    for _ in range(750):  # a body dropped on an unstable face may still topple: settle to 2 s
        mujoco.mj_step(model, data)
    assert np.linalg.norm(data.qvel) < 0.01, "object still moving after 2 s"


def test_hull_is_compiled_as_mesh_with_its_vertices() -> None:
    obj = next(o for o in _RANDOM if o.shape == "hull")
    model, _ = _scene(obj)
    geom = model.geom("object_geom")
    assert int(geom.type[0]) == int(mujoco.mjtGeom.mjGEOM_MESH)
    assert model.mesh_vertnum[model.mesh("object_mesh").id] == len(obj.vertices)
    assert 12 <= len(obj.vertices) <= 20


def test_random_is_reproducible_and_differs_across_seeds() -> None:
    a = random_object(np.random.default_rng(7))
    b = random_object(np.random.default_rng(7))
    assert a == b
    specs = {random_object(np.random.default_rng(s)).describe()["mass_kg"] for s in range(20)}
    assert len(specs) == 20
    shapes = {o.shape for o in _RANDOM}
    assert shapes == {"box", "cylinder", "sphere", "ellipsoid", "capsule", "hull"}


def test_random_objects_fit_the_ranges() -> None:
    r = ObjectRanges()
    for obj in _RANDOM:
        assert r.mass_kg[0] <= obj.mass <= r.mass_kg[1]
        assert r.friction[0] <= obj.friction <= r.friction[1]
        if obj.shape in ("box", "ellipsoid", "cylinder", "sphere", "capsule"):
            width = 2.0 * obj.size[0]
            assert r.width_m[0] <= width <= r.width_m[1]
        assert obj.crush_force is None
        assert obj.bounding_radius < 0.08


def test_random_uses_only_the_given_generator() -> None:
    np.random.seed(0)
    a = random_object(np.random.default_rng(3))
    np.random.seed(1)
    b = random_object(np.random.default_rng(3))
    assert a == b


def test_catalog_papers_numbers() -> None:
    egg = get_object("egg")
    assert (egg.mass, egg.friction, egg.shape) == (0.0525, 0.6, "ellipsoid")
    assert get_object("cup_empty").mass == 0.008
    assert get_object("cup_water").mass == 0.058
    assert get_object("cup_empty").crush_force == 1.5
    assert get_object("paper_box").mass == pytest.approx(0.0005)
    cube = get_object("cube_50")
    assert cube.size == (0.025, 0.025, 0.025) and cube.bounding_radius == pytest.approx(
        0.025 * math.sqrt(3)
    )
    json.dumps([o.describe() for o in CATALOG.values()])  # JSON-friendly


def test_bounding_radius_matches_mujoco_for_primitives() -> None:
    for obj in list(CATALOG.values()) + _RANDOM:
        if obj.shape == "hull":  # MuJoCo's rbound is about the recentred mesh frame, not O
            continue
        model, _ = _scene(obj, z=0.5)
        rbound = model.geom_rbound[model.geom("object_geom").id]
        assert rbound == pytest.approx(obj.bounding_radius, rel=1e-9)


def test_unknown_object_lists_names() -> None:
    with pytest.raises(ConfigError, match=r"'eg'.*egg.*cube_50"):
        get_object("eg")


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"shape": "box", "size": (0.02, 0.02), "mass": 0.1, "friction": 1.0}, r"3 values"),
        ({"shape": "box", "size": (0.02, -0.02, 0.02), "mass": 0.1, "friction": 1.0}, r"-0.02"),
        ({"shape": "sphere", "size": (0.02,), "mass": 0.0, "friction": 1.0}, r"mass.*\(0, 50\]"),
        ({"shape": "sphere", "size": (0.02,), "mass": 0.1, "friction": 9.0}, r"friction.*9.0"),
        ({"shape": "sphere", "size": (0.02,), "mass": 0.1, "friction": 1, "crush_force": -1}, "-1"),
        ({"shape": "cone", "size": (0.02,), "mass": 0.1, "friction": 1.0}, r"'cone'"),
        (
            {
                "shape": "hull",
                "vertices": ((0, 0, 0), (1e-2, 0, 0), (0, 1e-2, 0), (1e-2, 1e-2, 0)),
                "mass": 0.1,
                "friction": 1.0,
            },
            r"coplanar",
        ),
        ({"shape": "hull", "vertices": ((0, 0, 0),), "mass": 0.1, "friction": 1.0}, r"got 1"),
        (
            {
                "shape": "box",
                "size": (0.02,) * 3,
                "vertices": ((0, 0, 0),) * 4,
                "mass": 0.1,
                "friction": 1.0,
            },
            r"'hull' only",
        ),
    ],
)
def test_validation_names_bad_value(kwargs: dict[str, object], pattern: str) -> None:
    with pytest.raises(ConfigError, match=pattern):
        ObjectSpec(name="bad", **kwargs)  # type: ignore[arg-type]


def test_ranges_validation() -> None:
    with pytest.raises(ConfigError, match=r"width_m.*\(0.07, 0.04\)"):
        ObjectRanges(width_m=(0.07, 0.04))
    with pytest.raises(ConfigError, match="hull_points"):
        ObjectRanges(hull_points=(3, 10))


def test_add_object_rejects_duplicates_and_bad_pose() -> None:
    spec = mujoco.MjSpec()
    add_object(spec, get_object("cube_50"), pos_W=(0, 0, 0.1))
    with pytest.raises(ModelError, match="'object'"):
        add_object(spec, get_object("egg"), pos_W=(0, 0, 0.2))
    with pytest.raises(ConfigError, match="pos_W"):
        add_object(spec, get_object("egg"), pos_W=(0, 0), body_name="egg")
    add_object(spec, get_object("egg"), pos_W=(0, 0, 0.2), quat_wxyz=(2, 0, 0, 0), body_name="e")
    model = spec.compile()
    assert model.nbody == 3
    assert model.body_mass[model.body("e").id] == pytest.approx(0.0525)
