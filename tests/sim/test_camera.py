"""Depth cameras: geometry of poses and intrinsics, GL and ray-cast depth, point clouds."""

import warnings

import mujoco
import numpy as np
import pytest

from hgc.geometry.pinhole import Intrinsics, project_points
from hgc.perception.depth_cloud import crop_region, crop_workspace, depth_to_points, sample_points
from hgc.rng import make_rng
from hgc.sim import camera as cam
from hgc.sim.camera import (
    DepthRenderer,
    add_depth_noise,
    look_at,
    render_depth,
    sample_camera_poses,
)

TABLE_HALF = np.array([0.3, 0.3, 0.02])  # m, the table box; its top face is the plane z = 0
TABLE_CENTRE = np.array([0.0, 0.0, -0.02])
BOX_HALF = np.array([0.05, 0.04, 0.03])  # m, an object box resting on the table
BOX_CENTRE = np.array([0.05, -0.02, 0.03])
SURFACE_TOL = 0.002  # m, back-projected points must lie this close to a true surface



def _v(a):
    return " ".join(map(str, a))


XML = f"""<mujoco><worldbody>
<geom name="table" type="box" size="{_v(TABLE_HALF)}" pos="{_v(TABLE_CENTRE)}" group="0"/>
<body name="obj" pos="{_v(BOX_CENTRE)}"><freejoint/>
  <geom name="box" type="box" size="{_v(BOX_HALF)}" group="3"/></body>
<geom name="hidden" type="sphere" size="0.05" pos="-0.15 0.1 0.05" group="5"/>
</worldbody></mujoco>"""


@pytest.fixture(scope="module")
def scene():
    model = mujoco.MjModel.from_xml_string(XML)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


@pytest.fixture(scope="module")
def pose():
    return look_at([0.45, -0.35, 0.5], [0.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def gl_renderer(scene):
    model, _ = scene
    try:
        r = DepthRenderer(model, Intrinsics.from_fovy(320, 240, 45.0), backend="gl")
    except Exception as e:  # no GL context on this machine
        pytest.skip(f"OpenGL not available: {e}")
    yield r
    r.close()


def _box_sdf(p, centre, half):
    q = np.abs(p - centre) - half
    return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)


def _check_surfaces(model, depth, geom, k, pose):
    assert depth.dtype == np.float32 and geom.dtype == np.int32 and depth.shape == (k.height, k.width)
    assert ((depth > 0) == (geom >= 0)).all()
    pts, pix = depth_to_points(depth, k, pose)
    assert pts.dtype == np.float32 and pix.dtype == np.int64 and len(pts) == (depth > 0).sum()
    ids = geom.ravel()[pix]
    box_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "box")
    table_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "table")
    assert set(np.unique(ids)) == {box_id, table_id}  # the group-5 sphere is not seen
    on_box = np.abs(_box_sdf(pts[ids == box_id], BOX_CENTRE, BOX_HALF))
    on_table = np.abs(_box_sdf(pts[ids == table_id], TABLE_CENTRE, TABLE_HALF))
    assert on_box.max() < SURFACE_TOL and on_table.max() < SURFACE_TOL
    assert (ids == box_id).sum() > 0.03 * len(ids)


def test_intrinsics_from_fovy():
    k = Intrinsics.from_fovy(640, 480, 45.0)
    assert k.fx == k.fy and k.cx == 319.5 and k.cy == 239.5
    assert np.isclose((k.cy + 0.5) / k.fy, np.tan(np.deg2rad(22.5)))  # top image edge at fovy / 2
    assert np.allclose(k.matrix, [[k.fx, 0, k.cx], [0, k.fy, k.cy], [0, 0, 1]])
    with pytest.raises(ValueError, match="scenes.fovy"):
        Intrinsics.from_fovy(64, 48, 0.0)


def test_project_back_project_round_trip(pose):
    k = Intrinsics(200, 100, 150.0, 160.0, 97.0, 52.0)
    depth = np.zeros((100, 200), dtype=np.float32)
    depth[21, 37] = 0.8
    pts, pix = depth_to_points(depth, k, pose)
    assert pix.tolist() == [21 * 200 + 37]
    uv, z = project_points(pts.astype(float), k, pose)
    assert np.allclose(uv, [[37, 21]], atol=1e-3) and np.allclose(z, 0.8, atol=1e-6)
    world = np.array([[0.1, -0.05, 0.02]])  # and the other way: world -> pixel -> world
    uv, z = project_points(world, k, pose)
    p_cam = (world - pose[:3, 3]) @ pose[:3, :3]
    assert np.allclose(k.matrix @ p_cam[0] / p_cam[0, 2], [uv[0, 0], uv[0, 1], 1.0])
    ray = np.linalg.inv(k.matrix) @ [uv[0, 0], uv[0, 1], 1.0] * z[0]
    assert np.allclose(pose[:3, :3] @ ray + pose[:3, 3], world[0], atol=1e-9)


def test_look_at_orientation():
    eye, target = np.array([0.6, 0.2, 0.5]), np.array([0.0, 0.1, 0.0])
    p = look_at(eye, target)
    R = p[:3, :3]
    assert np.allclose(R.T @ R, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)
    assert np.allclose(p[:3, 3], eye)
    assert np.allclose(R[:, 2], (target - eye) / np.linalg.norm(target - eye))  # optical z toward the target
    assert R[2, 1] < -0.5 and abs(R[2, 0]) < 1e-12  # image y points down (world -z), image x is level
    uv, z = project_points(target[None], Intrinsics.from_fovy(64, 48, 45.0), p)
    assert np.allclose(uv, [[31.5, 23.5]]) and z[0] > 0  # the target is at the image centre
    top = look_at([0.0, 0.0, 1.0], [0.0, 0.0, 0.0])  # straight down: still a proper rotation
    assert np.allclose(top[:3, 2], [0, 0, -1]) and np.isclose(np.linalg.det(top[:3, :3]), 1.0)


def test_sample_camera_poses_ranges_and_seed():
    poses = sample_camera_poses(make_rng(3, "cams"), 200, (0.7, 1.0), (35.0, 75.0))
    assert poses.shape == (200, 4, 4)
    eye = poses[:, :3, 3]
    dist = np.linalg.norm(eye, axis=1)
    elev = np.degrees(np.arcsin(eye[:, 2] / dist))
    assert dist.min() >= 0.7 and dist.max() <= 1.0 and elev.min() >= 35.0 - 1e-9 and elev.max() <= 75.0 + 1e-9
    az = np.arctan2(eye[:, 1], eye[:, 0])
    assert np.histogram(az, bins=4, range=(-np.pi, np.pi))[0].min() > 25  # azimuth covers the circle
    assert np.allclose(poses[:, :3, 2], -eye / dist[:, None])  # optical axis toward the target
    again = sample_camera_poses(make_rng(3, "cams"), 200, (0.7, 1.0), (35.0, 75.0))
    assert np.array_equal(poses, again)
    with pytest.raises(ValueError, match="scenes.camera_distance"):
        sample_camera_poses(make_rng(0), 1, (1.0, 0.5), (35.0, 75.0))


def test_sample_camera_poses_look_at_the_region_centre():
    target = np.array([0.12, -0.08, 0.0])
    poses = sample_camera_poses(make_rng(4, "cams"), 50, (0.7, 1.0), (35.0, 75.0), target=target)
    offset = poses[:, :3, 3] - target
    dist = np.linalg.norm(offset, axis=1)
    assert dist.min() >= 0.7 and dist.max() <= 1.0
    assert np.allclose(poses[:, :3, 2], -offset / dist[:, None])  # optical axis through the target
    uv, z = project_points(target[None], Intrinsics.from_fovy(64, 48, 45.0), poses[0])
    assert np.allclose(uv, [[31.5, 23.5]]) and z[0] > 0  # the target is at the image centre


def test_raycast_points_lie_on_surfaces(scene, pose):
    model, data = scene
    k = Intrinsics.from_fovy(160, 120, 45.0)
    depth, geom = render_depth(model, data, pose, k, backend="raycast")
    _check_surfaces(model, depth, geom, k, pose)
    assert (depth == 0).any()  # the table does not fill the image: background stays 0


def test_gl_points_lie_on_surfaces_and_match_raycast(scene, pose, gl_renderer):
    model, data = scene
    k = gl_renderer.intrinsics
    dg, gg = gl_renderer.render(data, pose)
    _check_surfaces(model, dg, gg, k, pose)
    dr, gr = render_depth(model, data, pose, k, backend="raycast")
    both = (dg > 0) & (dr > 0)
    same = both & (gg == gr)
    assert np.abs(dg - dr)[same].max() < SURFACE_TOL
    assert (np.abs(dg - dr)[both] < SURFACE_TOL).mean() > 0.995  # the rest: silhouette pixels
    assert (gg == gr).mean() > 0.98


def test_gl_off_centre_intrinsics_match_raycast(scene, pose):
    model, data = scene
    k = Intrinsics(96, 64, 70.0, 70.0, 40.0, 35.0)
    try:
        dg, gg = render_depth(model, data, pose, k, backend="gl")
    except Exception as e:
        pytest.skip(f"OpenGL not available: {e}")
    dr, gr = render_depth(model, data, pose, k, backend="raycast")
    same = (dg > 0) & (gg == gr)
    assert (gg == gr).mean() > 0.98 and np.abs(dg - dr)[same].max() < SURFACE_TOL
    with pytest.raises(ValueError, match="square pixels"):
        DepthRenderer(model, Intrinsics(96, 64, 70.0, 75.0, 40.0, 35.0), backend="gl")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # auto picks ray casting for non-square pixels, without a GL warning
        assert DepthRenderer(model, Intrinsics(96, 64, 70.0, 75.0, 40.0, 35.0), backend="auto").backend == "raycast"
    assert cam._gl_state["ok"] is not False


def test_gl_leaves_model_visual_settings(scene, gl_renderer):
    model, _ = scene
    assert model.vis.quality.offsamples == mujoco.MjModel.from_xml_string(XML).vis.quality.offsamples


def test_auto_falls_back_to_raycast_with_one_warning(scene, pose, monkeypatch):
    model, data = scene
    k = Intrinsics.from_fovy(48, 32, 45.0)

    def broken(*args, **kwargs):
        raise RuntimeError("no display")

    monkeypatch.setattr(cam, "_gl_state", {"ok": None, "warned": False})
    monkeypatch.setattr(cam.mujoco, "Renderer", broken)
    with pytest.warns(RuntimeWarning, match="scenes.renderer"):
        r = DepthRenderer(model, k, backend="auto")
    assert r.backend == "raycast"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a second renderer neither retries GL nor warns again
        depth, _ = render_depth(model, data, pose, k, backend="auto")
    assert np.array_equal(depth, render_depth(model, data, pose, k, backend="raycast")[0])
    with pytest.raises(ValueError, match="scenes.renderer"):
        DepthRenderer(model, k, backend="vulkan")


def test_depth_noise_is_seeded_and_keeps_invalid_pixels():
    depth = np.zeros((40, 50), dtype=np.float32)
    depth[5:30, 10:45] = 0.8
    a = add_depth_noise(depth, make_rng(7, "noise"), 0.001)
    b = add_depth_noise(depth, make_rng(7, "noise"), 0.001)
    c = add_depth_noise(depth, make_rng(8, "noise"), 0.001)
    assert a.dtype == np.float32 and np.array_equal(a, b) and not np.array_equal(a, c)
    assert (a[depth == 0] == 0).all() and (a[depth > 0] > 0).all()
    assert 0.0007 < np.std(a[depth > 0] - 0.8) < 0.0013
    assert np.array_equal(add_depth_noise(depth, make_rng(0), 0.0), depth)
    assert depth.max() == np.float32(0.8)  # the input is not modified


def test_crop_region_keeps_the_square_around_the_centre():
    centre, h = np.array([0.125, -0.0625]), 0.1875  # binary fractions: the edge point is exact
    pts = np.array([
        [0.125, -0.0625, 0.0],  # the centre
        [0.125 + 0.18, -0.0625 - 0.18, 0.3],  # inside, near a corner (height is not tested here)
        [0.125 + 0.1875, -0.0625, 0.0],  # on the edge: kept
        [0.125 + 0.1925, -0.0625, 0.0],  # 5 mm beyond x
        [0.125, -0.0625 - 0.1925, 0.0],  # 5 mm beyond y
        [0.0, 0.0, -1.0],  # inside in x, y, far below: kept (crop_workspace cuts it)
        [-0.2, 0.2, 0.0],  # outside both
    ])
    assert crop_region(pts, centre, h).tolist() == [True, True, True, False, False, True, False]
    both = crop_workspace(pts, 0.5) & crop_region(pts, centre, h)
    assert both.tolist() == [True, True, True, False, False, False, False]
    assert crop_region(pts.astype(np.float32), (0.0, 0.0), 0.5).all()
    with pytest.raises(ValueError, match="scenes.crop_extent"):
        crop_region(pts, (0.0, 0.0, 0.0), h)
    with pytest.raises(ValueError, match="scenes.crop_extent"):
        crop_region(pts, centre, 0.0)


def test_crop_workspace_and_sample_points():
    pts = np.array([[0.0, 0.0, 0.0], [0.49, -0.49, 0.3], [0.51, 0.0, 0.1], [0.0, 0.0, -0.02], [0.0, 0.0, 0.6],
                    [0.0, 0.0, -0.005]])
    assert crop_workspace(pts, 0.5).tolist() == [True, True, False, False, False, True]
    idx = sample_points(100, 30, make_rng(1))
    assert idx.dtype == np.int64 and len(np.unique(idx)) == 30 and idx.max() < 100
    assert np.array_equal(idx, sample_points(100, 30, make_rng(1)))
    few = sample_points(10, 25, make_rng(1))
    assert len(few) == 25 and set(few.tolist()) == set(range(10))  # every point once, then repeats
    with pytest.raises(ValueError, match="scenes.workspace"):
        sample_points(0, 5, make_rng(1))
