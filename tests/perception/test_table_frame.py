"""The table found from the depth when it is small in the view: a coffee table amid carpet (the floor
the largest plane, the table under a fifth of the points) is still the table, the plane nearest the
camera of those parallel to the floor; with no table-like plane at all, one line names the option."""

import numpy as np
import pytest

from hgc.geometry.pinhole import Intrinsics
from hgc.perception.table_frame import TableFrameError, find_table_frame
from hgc.sim.camera import look_at


def _camera_cloud(parts, pose):
    """World points (K, 3) seen by a camera at ``pose`` (camera -> world), in its optical frame."""
    pts = np.vstack(parts)
    return (pts - pose[:3, 3]) @ pose[:3, :3]


def test_a_small_table_above_the_floor_is_the_table():
    rng = np.random.default_rng(0)
    floor = np.c_[rng.uniform(-1.5, 1.5, (30000, 2)), np.full(30000, -0.45)]  # the floor, 45 cm below the top
    table = np.c_[rng.uniform(-0.3, 0.3, (7000, 2)), np.zeros(7000)]  # 15% of the points
    box = rng.uniform([-0.05, -0.05, 0.0], [0.05, 0.05, 0.1], (3000, 3))
    wall = np.c_[np.full(6000, 1.5), rng.uniform(-1.5, 1.5, 6000), rng.uniform(-0.45, 1.0, 6000)]
    pose = look_at([-0.9, 0.0, 0.6], [0.0, 0.0, 0.0])
    frame = find_table_frame(_camera_cloud([floor, table, box, wall], pose), seed=0)
    assert frame.inliers < 0.2
    world_to_table = frame.camera_pose @ np.linalg.inv(pose)
    z = (table @ world_to_table[:3, :3].T + world_to_table[:3, 3])[:, 2]
    assert np.abs(z).max() < 0.005  # the table top is z = 0
    fz = (floor[:100] @ world_to_table[:3, :3].T + world_to_table[:3, 3])[:, 2]
    assert np.allclose(fz, -0.45, atol=0.01)  # and the floor below it


def test_no_plane_at_all_names_the_option():
    rng = np.random.default_rng(1)
    blob = rng.normal(0, 0.3, (20000, 3)) + [0, 0, 1.5]
    with pytest.raises(TableFrameError, match="give --camera-pose FILE"):
        find_table_frame(blob, seed=0)
    assert Intrinsics(4, 4, 1.0, 1.0, 1.0, 1.0).width == 4
