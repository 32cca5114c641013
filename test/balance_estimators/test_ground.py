"""Ground models: heights, normals, projection along gravity."""

from __future__ import annotations

import numpy as np
import pytest

from balance_estimators.errors import ConfigError
from balance_estimators.ground import FlatGround, InclinedPlane, ground_from_config, project


def test_flat_and_inclined_heights() -> None:
    """z = h on flat ground; on a plane n·(p − p0) = 0 with the given upward normal."""
    assert FlatGround(0.2).height(3.0, -1.0) == 0.2
    plane = InclinedPlane((1.0, 0.0, 0.5), (-0.2, 0.1, 1.0))
    for x, y in [(0, 0), (2, -1), (1.5, 3)]:
        p = np.array([x, y, plane.height(x, y)])
        assert np.dot(np.array(plane.normal(x, y)), p - np.array(plane.point)) == pytest.approx(0)
    np.testing.assert_allclose(project(plane, [2.0, 1.0, 5.0]), [2, 1, plane.height(2, 1)])


def test_regions_take_the_highest_containing_patch() -> None:
    """A step: the 10 cm platform wins inside its polygon, the floor elsewhere."""
    g = ground_from_config(
        {
            "type": "regions",
            "regions": [
                {
                    "point": [0, 0, 0],
                    "normal": [0, 0, 1],
                    "polygon": [[-5, -5], [5, -5], [5, 5], [-5, 5]],
                },
                {
                    "point": [0, 0, 0.1],
                    "normal": [0, 0, 1],
                    "polygon": [[1, -1], [2, -1], [2, 1], [1, 1]],
                },
            ],
        }
    )
    assert g.height(1.5, 0.0) == pytest.approx(0.1)
    assert g.height(0.5, 0.0) == pytest.approx(0.0)
    np.testing.assert_allclose(g.heights(np.array([0.5, 1.5]), np.array([0, 0])), [0, 0.1])


def test_bad_ground_config() -> None:
    """Unknown types and downward normals are ConfigErrors."""
    with pytest.raises(ConfigError, match=r"ground\.type"):
        ground_from_config({"type": "sphere"})
    with pytest.raises(ConfigError, match="point up"):
        InclinedPlane((0, 0, 0), (0, 0, -1))
