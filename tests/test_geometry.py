import math

import numpy as np
import pytest

from stewart_pin import StewartGeometry


def test_reference_geometry_matches_the_documented_figures():
    g = StewartGeometry()
    # 1.0 m / 0.6 m radii, 20 deg pairs, 1.2 m home height give a 1.371 m leg
    assert g.home_leg_length == pytest.approx(1.3714, abs=1e-4)
    # joint centroids at the frame origins (the convention)
    np.testing.assert_allclose(g.base_joints().mean(axis=0), 0, atol=1e-15)
    np.testing.assert_allclose(g.platform_joints().mean(axis=0), 0, atol=1e-15)
    assert g.moving_mass == 400.0 and g.leg_mass == 23.5


def test_ujoint_frames_point_along_home_legs():
    g = StewartGeometry()
    F = g.ujoint_frames()
    d = g.platform_joints() + [0, 0, g.home_height] - g.base_joints()
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    np.testing.assert_allclose(F[:, :, 2], d, atol=1e-15)
    np.testing.assert_allclose(F[:, 2, 0], 0, atol=1e-15)  # first axis horizontal
    for k in range(6):
        np.testing.assert_allclose(F[k].T @ F[k], np.eye(3), atol=1e-15)


@pytest.mark.parametrize(
    "field, value",
    [
        ("base_radius", -1.0),
        ("platform_mass", 0.0),
        ("payload_mass", -5.0),
        ("stroke_min", math.nan),
        ("ujoint_limit", 2.0),
        ("payload_size", (0.5, 0.5)),
    ],
)
def test_bad_fields_raise_value_error_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        StewartGeometry(**{field: value})


def test_home_outside_stroke_is_refused():
    with pytest.raises(ValueError, match="home leg length"):
        StewartGeometry(stroke_min=1.4, stroke_max=1.7)
