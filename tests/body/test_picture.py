"""The figure's picture (posplan.body.picture)."""

from __future__ import annotations

import numpy as np
import pytest

from posplan.body import Pose, build_body
from posplan.body.picture import draw_figure, stadium
from posplan.errors import UsageError

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def pose():
    body = build_body()
    return Pose(body, body.neutral())


def test_writes_a_png_and_no_temporary_file(tmp_path, pose):
    path = tmp_path / "figure.png"
    assert draw_figure(pose, path) == path
    data = path.read_bytes()
    assert data.startswith(PNG) and len(data) > 10_000
    assert [p.name for p in tmp_path.iterdir()] == ["figure.png"]


def test_overwrites_an_existing_file(tmp_path, pose):
    path = tmp_path / "figure.png"
    path.write_bytes(b"old")
    draw_figure(pose, str(path))
    assert path.read_bytes().startswith(PNG)
    assert [p.name for p in tmp_path.iterdir()] == ["figure.png"]


def test_a_missing_folder_is_a_clear_error(tmp_path, pose):
    target = tmp_path / "nowhere" / "figure.png"
    with pytest.raises(UsageError, match="nowhere.*does not exist"):
        draw_figure(pose, target)
    with pytest.raises(UsageError, match="is a folder"):
        draw_figure(pose, tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_stadium_is_the_capsule_outline():
    p, q = np.array([0.0, 0.0]), np.array([1.0, 0.0])
    outline = stadium(p, q, 0.25)
    # Every outline point is at the radius from the segment.
    t = np.clip(outline[:, 0], 0.0, 1.0)
    dist = np.hypot(outline[:, 0] - t, outline[:, 1])
    assert np.allclose(dist, 0.25)
    assert outline[:, 0].min() == pytest.approx(-0.25)
    assert outline[:, 0].max() == pytest.approx(1.25)
    circle = stadium(p, p, 0.5)
    assert np.allclose(np.hypot(circle[:, 0], circle[:, 1]), 0.5)
