"""The tactile array: images consistent with the solver's force, footprints, stages, a dome."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from inhand.errors import ConfigError, SensorError
from inhand.models.sensor_mounts import add_tactile_dome, add_tactile_pad
from inhand.sensors.skin_area import grid_vertex_areas_m2
from inhand.sensors.tactile_array import (
    FoamSpreading,
    TactileArrayConfig,
    TactileArraySensor,
)
from inhand.sim.probe import PAD_NAME, ProbeRig, ProbeRigConfig, build_probe_rig

IDEAL = {"noise_std_n": 0.0, "threshold_n": 0.0, "delay_s": 0.0}


def _pressed_rig(x: float, y: float, force: float, oversample: int = 4) -> ProbeRig:
    rig = ProbeRig(build_probe_rig(ProbeRigConfig(oversample=oversample)))
    rig.place(x, y)
    rig.press(x, y, force, 120)
    return rig


@pytest.mark.parametrize("width", [0.0, 0.6])
@pytest.mark.parametrize("oversample", [1, 4])
def test_image_sums_to_the_solver_normal_force(width: float, oversample: int) -> None:
    rig = _pressed_rig(0.0035, -0.0011, 1.5, oversample)
    cfg = TactileArrayConfig(name=PAD_NAME, spreading_width_taxels=width, **IDEAL)
    s = TactileArraySensor(cfg, rig.model)
    f_solver = s.normal_force_n(rig.data)
    assert f_solver == pytest.approx(1.5, rel=0.02)  # gravity off: the commanded press
    img = s.ideal_force_n(rig.data)
    assert img.sum() == pytest.approx(f_solver, rel=1e-9)
    assert np.all(img >= 0.0)


def test_spreading_lights_neighbours_and_moves_the_centroid_sub_taxel() -> None:
    # probe 1.25 mm right of a taxel centre: binning puts everything on that taxel,
    # the foam shares it with the right neighbour in proportion
    x_true = 0.0025 + 0.00125
    rig = _pressed_rig(x_true, 0.0025, 1.0)
    out = {}
    for width in (0.0, 0.6):
        cfg = TactileArrayConfig(name=PAD_NAME, spreading_width_taxels=width, **IDEAL)
        img = TactileArraySensor(cfg, rig.model).ideal_force_n(rig.data)
        cx = float(np.sum(img.sum(axis=0) * (np.arange(16) - 7.5) * 0.005) / img.sum())
        out[width] = (int(np.count_nonzero(img > 0.01)), cx)
    assert out[0.0][0] == 1 and out[0.0][1] == pytest.approx(0.0025, abs=1e-9)
    assert out[0.6][0] >= 3
    assert abs(out[0.6][1] - x_true) < 0.6 * abs(out[0.0][1] - x_true)


def test_foam_spreading_conserves_force_at_the_edge_and_bins_without_width() -> None:
    c = np.stack(np.meshgrid((np.arange(4) - 1.5) * 0.005, (np.arange(4) - 1.5) * 0.005), -1)
    centres = np.concatenate([c.reshape(-1, 2), np.zeros((16, 1))], axis=1)
    corner = np.array([[0.0099, 0.0099, 0.0]])
    for kernel in ("boussinesq", "gaussian"):
        f = FoamSpreading(centres, 0.004, kernel)(corner, np.array([2.0]))  # type: ignore[arg-type]
        assert f.sum() == pytest.approx(2.0, rel=1e-12)
        assert np.argmax(f) == 15 and np.count_nonzero(f > 0.01) > 1
    binned = FoamSpreading(centres, 0.0)(corner, np.array([2.0]))
    assert binned[15] == 2.0 and np.count_nonzero(binned) == 1


def test_flat_box_lights_its_whole_overlap_despite_few_contact_points() -> None:
    """MuJoCo issue 1922: a flat object gives few contact points; the depths give the patch."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.option.timestep = 0.001
    add_tactile_pad(spec.worldbody.add_body(name="base"), name="pad")
    box = spec.worldbody.add_body(name="box", pos=[0.0051, -0.0024, 0.0055])
    box.add_freejoint()
    box.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.01, 0.01, 0.005], mass=0.3)
    model = spec.compile()
    data = mujoco.MjData(model)
    for _ in range(300):
        mujoco.mj_step(model, data)
    cfg = TactileArrayConfig(name="pad", spreading_width_taxels=0.0, **IDEAL)
    s = TactileArraySensor(cfg, model)
    assert np.count_nonzero(s.depths_m(data) > 0) == 16
    _, f_c = s.contacts(data)
    assert len(f_c) <= 8
    img = s.ideal_force_n(data)
    assert img.sum() == pytest.approx(0.3 * 9.81, rel=0.02)
    # the lit taxels are exactly those under the box (centres inside its 20 x 20 mm footprint)
    xs = (np.arange(16) - 7.5) * 0.005
    p_box = data.xpos[model.body("box").id]
    inside_x = np.abs(xs - p_box[0]) < 0.01
    inside_y = np.abs(xs - p_box[1]) < 0.01
    expected = np.outer(inside_y, inside_x)
    assert expected.sum() == 16
    np.testing.assert_array_equal(img > 0, expected)


def test_stages_threshold_saturation_noise_and_delay() -> None:
    rig = _pressed_rig(0.0025, 0.0025, 1.5)
    cfg = TactileArrayConfig(
        name=PAD_NAME, rate_hz=1000.0, delay_s=0.002, threshold_n=0.05, range_n=0.5
    )
    s = TactileArraySensor(cfg, rig.model)
    rng = np.random.default_rng(3)
    first = s.read(rig.data, rng)
    assert not first.valid and not first.force_n.any()
    images = []
    rig.press(0.0025, 0.0025, 1.5, 5, lambda d: images.append(s.read(d, rng)))
    img = images[-1]
    assert img.valid and img.saturated
    assert img.force_n.max() == pytest.approx(cfg.range_n)
    assert np.all((img.force_n == 0.0) | (img.force_n >= cfg.threshold_n))
    q = img.force_n / cfg.resolution_n
    np.testing.assert_allclose(q, np.round(q), atol=1e-6)
    assert img.t == pytest.approx(float(rig.data.time) - 0.002, abs=1e-9)


def test_dome_reads_with_taxel_positions_and_the_solver_force() -> None:
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.option.timestep = 0.001
    add_tactile_dome(spec.worldbody.add_body(name="tip"), name="dome", radius_m=0.01)
    block = spec.worldbody.add_body(name="block", pos=[0.0, 0.0, 0.0155])
    block.add_joint(type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0.0, 0.0, 1.0])
    block.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.01, 0.01, 0.005], mass=0.2)
    model = spec.compile()
    data = mujoco.MjData(model)
    for _ in range(200):
        mujoco.mj_step(model, data)
    s = TactileArraySensor(
        TactileArrayConfig(name="dome", rows=9, cols=9, pitch_m=0.002, **IDEAL), model
    )
    img = s.read(data, np.random.default_rng(0))
    assert img.taxel_p_P is not None and img.taxel_p_P.shape == (9, 9, 3)
    assert s.ideal_force_n(data).sum() == pytest.approx(s.normal_force_n(data), rel=1e-9)
    assert img.force_n.sum() == pytest.approx(s.normal_force_n(data), abs=81 * 0.001)
    assert s.normal_force_n(data) == pytest.approx(0.2 * 9.81, rel=0.05)
    top = np.unravel_index(np.argmax(img.force_n), img.force_n.shape)
    assert img.taxel_p_P[top][2] > 0.009  # the load sits on the pole


def test_grid_vertex_areas_are_quarters_of_the_cells_around_each_vertex() -> None:
    x, y = np.meshgrid([0.0, 1.0, 3.0], [0.0, 2.0])  # cells 1 x 2 and 2 x 2
    p = np.stack([x, y, np.zeros_like(x)], axis=-1)
    np.testing.assert_allclose(grid_vertex_areas_m2(p), [[0.5, 1.5, 1.0], [0.5, 1.5, 1.0]])
    with pytest.raises(ConfigError, match=r"\(3, 3\)"):
        grid_vertex_areas_m2(np.zeros((3, 3)))


def _dome_vertex_areas(resolution: int) -> np.ndarray:
    spec = mujoco.MjSpec()
    add_tactile_dome(spec.worldbody.add_body(name="tip"), name="d", radius_m=0.01,
                     resolution=(resolution, resolution))  # fmt: skip
    model = spec.compile()
    cfg = TactileArrayConfig(name="d", rows=resolution, cols=resolution, pitch_m=0.002, **IDEAL)
    return TactileArraySensor(cfg, model)._vertex_area_m2


def test_dome_vertices_weigh_by_the_skin_area_they_stand_for() -> None:
    totals = [float(_dome_vertex_areas(n).sum()) for n in (9, 17, 33)]
    # finer grids of the same patch: flat cells under the sphere, converging from below
    assert totals[0] < totals[1] < totals[2]
    assert totals[2] - totals[1] < 0.6 * (totals[1] - totals[0])
    coarse = _dome_vertex_areas(9)
    assert coarse.max() > 3.0 * coarse.min()  # the wedge's cells are far from equal


def test_configuration_errors() -> None:
    with pytest.raises(ConfigError):
        TactileArrayConfig(name="pad", threshold_n=5.0, range_n=4.0)
    with pytest.raises(ConfigError):
        TactileArrayConfig(name="pad", spreading_width_taxels=-1.0)
    with pytest.raises(ConfigError):
        TactileArrayConfig(name="")
    model = build_probe_rig(ProbeRigConfig(oversample=1))
    with pytest.raises(SensorError, match="exceeds the physics rate"):
        TactileArraySensor(TactileArrayConfig(name=PAD_NAME, rate_hz=1900.0), model)
    with pytest.raises(SensorError, match="expected"):
        TactileArraySensor(TactileArrayConfig(name=PAD_NAME, rows=8), model)
    with pytest.raises(SensorError, match="no site named"):
        TactileArraySensor(TactileArrayConfig(name="left_pad"), model)
