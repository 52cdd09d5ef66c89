"""s2 Eq. 1 on synthetic images: largest region, its force sum and force-weighted centroid."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from inhand.errors import ConfigError, SensorError
from inhand.estimation.contact_blob import blob_point_W, estimate_contact_blob
from inhand.sensors.readings import TactileImage
from inhand.spatial.transforms import make, rotz

PITCH = 0.005


def _image(f: np.ndarray, **kw: object) -> TactileImage:
    return TactileImage(t=0.5, force_n=f, pitch_m=PITCH, frame="pad", **kw)  # type: ignore[arg-type]


def test_largest_region_force_and_weighted_centroid() -> None:
    f = np.zeros((8, 8))
    f[2, 3], f[2, 4], f[3, 3] = 0.3, 0.1, 0.2  # 3 taxels: the contact
    f[6, 6], f[6, 7] = 0.9, 0.9  # 2 taxels, more force: spurious, smaller region
    f[0, 7] = 0.004  # below the threshold
    blob = estimate_contact_blob(_image(f), threshold_n=0.01)
    assert blob.valid and blob.n_taxels == 3 and blob.n_regions == 2
    assert blob.force_n == pytest.approx(0.6)
    x = lambda j: (j - 3.5) * PITCH  # noqa: E731
    y = lambda i: (i - 3.5) * PITCH  # noqa: E731
    cx = (0.3 * x(3) + 0.1 * x(4) + 0.2 * x(3)) / 0.6
    cy = (0.3 * y(2) + 0.1 * y(2) + 0.2 * y(3)) / 0.6
    np.testing.assert_allclose(blob.centroid_P, [cx, cy], atol=1e-15)
    assert blob.t == 0.5 and blob.frame == "pad"


def test_connectivity_decides_whether_diagonals_join() -> None:
    f = np.zeros((5, 5))
    f[1, 1] = f[2, 2] = f[3, 3] = 0.5
    assert estimate_contact_blob(_image(f), threshold_n=0.1).n_taxels == 3
    four = estimate_contact_blob(_image(f), threshold_n=0.1, connectivity=4)
    assert four.n_taxels == 1 and four.n_regions == 3


def test_empty_or_invalid_images_give_an_invalid_blob() -> None:
    f = np.full((4, 4), 0.005)
    assert not estimate_contact_blob(_image(f), threshold_n=0.01).valid
    g = np.ones((4, 4))
    blob = estimate_contact_blob(_image(g, valid=False), threshold_n=0.01)
    assert not blob.valid and blob.force_n == 0.0
    with pytest.raises(ConfigError):
        blob_point_W(blob, np.eye(4))
    with pytest.raises(ConfigError):
        estimate_contact_blob(_image(g), threshold_n=-1.0)


def test_malformed_images_raise_naming_the_problem() -> None:
    with pytest.raises(SensorError, match="2D grid"):
        estimate_contact_blob(_image(np.ones(16)), threshold_n=0.01)
    bad_layout = replace(_image(np.ones((4, 4))), taxel_p_P=np.zeros((3, 4, 3)))
    with pytest.raises(SensorError, match="do not match"):
        estimate_contact_blob(bad_layout, threshold_n=0.01)
    g = np.ones((4, 4))
    g[1, 2] = np.nan
    with pytest.raises(SensorError, match="1 non-finite"):
        estimate_contact_blob(_image(g), threshold_n=0.01)
    assert not estimate_contact_blob(_image(g, valid=False), threshold_n=0.01).valid


def test_point_in_W_through_the_pad_pose() -> None:
    f = np.zeros((4, 4))
    f[0, 3] = 1.0  # taxel at (1.5 p, -1.5 p) in P
    blob = estimate_contact_blob(_image(f), threshold_n=0.01)
    X_WP = make(rotz(np.pi / 2)[:3, :3], [0.1, 0.2, 0.3])
    p_W = blob_point_W(blob, X_WP)
    np.testing.assert_allclose(p_W, [0.1 + 1.5 * PITCH, 0.2 + 1.5 * PITCH, 0.3], atol=1e-15)


def test_curved_array_centroid_is_three_dimensional() -> None:
    p = np.zeros((1, 3, 3))
    p[0, :, 0] = [-0.01, 0.0, 0.01]
    p[0, :, 2] = [0.005, 0.01, 0.005]
    f = np.array([[0.0, 1.0, 1.0]])
    blob = estimate_contact_blob(_image(f, taxel_p_P=p), threshold_n=0.01)
    np.testing.assert_allclose(blob.centroid_P, [0.005, 0.0, 0.0075])
    np.testing.assert_allclose(blob_point_W(blob, np.eye(4)), [0.005, 0.0, 0.0075])


def test_shear_is_summed_over_the_region_only() -> None:
    f = np.zeros((8, 8))
    f[2, 3], f[2, 4], f[3, 3] = 0.3, 0.1, 0.2  # the contact
    f[6, 6], f[6, 7] = 0.9, 0.9  # spurious, smaller region
    s = np.zeros((8, 8, 3))
    s[2, 3], s[2, 4], s[3, 3] = [0.15, 0.0, 0.0], [0.05, 0.0, 0.0], [0.1, 0.02, 0.0]
    s[6, 6], s[6, 7] = [0.0, 0.5, 0.0], [0.0, 0.5, 0.0]
    blob = estimate_contact_blob(_image(f, shear_P=s), threshold_n=0.01)
    np.testing.assert_allclose(blob.shear_P, [0.3, 0.02, 0.0], atol=1e-15)  # type: ignore[arg-type]
    assert estimate_contact_blob(_image(f), threshold_n=0.01).shear_P is None
    empty = estimate_contact_blob(_image(np.zeros((8, 8)), shear_P=s), threshold_n=0.01)
    assert not empty.valid
    np.testing.assert_array_equal(empty.shear_P, np.zeros(3))  # type: ignore[arg-type]
    with pytest.raises(SensorError, match=r"shear of shape \(8, 8, 2\)"):
        estimate_contact_blob(_image(f, shear_P=s[..., :2]), threshold_n=0.01)
    bad = s.copy()
    bad[0, 0, 0] = np.nan
    with pytest.raises(SensorError, match="non-finite shear"):
        estimate_contact_blob(_image(f, shear_P=bad), threshold_n=0.01)


def test_hysteresis_grows_the_region_to_its_low_tails_only() -> None:
    f = np.zeros((8, 8))
    f[3, 3], f[3, 4] = 1.0, 0.5  # above the threshold
    f[3, 2], f[4, 4], f[4, 5] = 0.006, 0.007, 0.006  # the contact's tails, under it
    f[0, 7] = 0.008  # an isolated low taxel: not part of the contact
    plain = estimate_contact_blob(_image(f), threshold_n=0.01)
    assert plain.n_taxels == 2 and plain.force_n == pytest.approx(1.5)
    grown = estimate_contact_blob(_image(f), threshold_n=0.01, grow_threshold_n=0.004)
    assert grown.n_taxels == 5 and grown.force_n == pytest.approx(1.519)
    assert not grown.mask[0, 7]
    with pytest.raises(ConfigError, match="grow_threshold_n"):
        estimate_contact_blob(_image(f), threshold_n=0.01, grow_threshold_n=0.02)
