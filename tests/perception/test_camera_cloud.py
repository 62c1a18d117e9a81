"""Depth image in, cloud out: files and conventions checked against the scene's true surfaces,
and every bad input refused in one line. (The predict flow on these files: tests/flows/test_predict.py.)"""

import json

import numpy as np
import pytest

from hgc.config import load_config
from hgc.io.camera_input import CameraInputError, check_pose, parse_intrinsics, read_camera_pose, read_depth
from hgc.perception.camera_cloud import cloud_from_depth
from tests.box_camera import BOX_CENTRE, BOX_HALF, SURFACE_TOL, box_sdf, write_box_camera

PNG_STEP = 0.0005  # m, half a millimetre: the rounding of a 16-bit PNG in mm


@pytest.fixture(scope="module")
def camera(tmp_path_factory):
    """(folder with depth.png / depth.npy / depth_mm.npy / pose.json / pose_quat.json, depth m,
    intrinsics, camera -> table pose) of a box on the table (tests/box_camera.py)."""
    return write_box_camera(tmp_path_factory.mktemp("camera"))


@pytest.fixture(scope="module")
def scenes_cfg():
    return load_config(None, ["scenes.points_per_view=2048"]).scenes


def test_files_give_points_on_the_true_surfaces(camera, scenes_cfg):
    """PNG in mm and .npy in m, both pose forms: every point lies on the box or the table top
    (a signed distance computed from the scene's geometry, not from the camera code)."""
    d, _, k, _ = camera
    text = f"{k.fx},{k.fy},{k.cx},{k.cy}"
    for depth_file, pose_file, slack in (("depth.png", "pose.json", PNG_STEP), ("depth.npy", "pose_quat.json", 0.0)):
        depth = read_depth(d / depth_file)
        intr = parse_intrinsics(text, depth.shape[1], depth.shape[0])
        pts = cloud_from_depth(depth, intr, read_camera_pose(d / pose_file), scenes_cfg, seed=0)
        assert pts.shape == (scenes_cfg.points_per_view, 3)
        on_box = np.abs(box_sdf(pts.astype(float), BOX_CENTRE, BOX_HALF))
        on_table = np.abs(pts[:, 2])
        assert np.minimum(on_box, on_table).max() < SURFACE_TOL + slack
        assert (on_box < SURFACE_TOL + slack).mean() > 0.05  # the box is seen, not only the table






def _one_line(excinfo, *words):
    msg = str(excinfo.value)
    assert "\n" not in msg and all(w in msg for w in words), msg


def test_bad_inputs_are_refused_naming_what_to_change(camera, scenes_cfg, tmp_path):
    d, depth, k, pose = camera
    with pytest.raises(CameraInputError) as e:  # no valid pixels
        cloud_from_depth(np.zeros_like(depth), k, pose, scenes_cfg)
    _one_line(e, "no valid pixels")
    with pytest.raises(CameraInputError) as e:  # millimetres in a .npy read as metres
        read_depth(d / "depth_mm.npy")
    _one_line(e, "--depth-scale 0.001")
    with pytest.raises(CameraInputError) as e:  # a PNG in mm given a scale of 1e-6
        read_depth(d / "depth.png", 1e-6)
    _one_line(e, "--depth-scale 0.001")
    with pytest.raises(CameraInputError) as e:  # millimetres handed to the Python call
        cloud_from_depth(depth * 1000, k, pose, scenes_cfg)
    _one_line(e, "metres", "0.001")
    np.save(tmp_path / "rgb.npy", np.zeros((4, 4, 3)))
    with pytest.raises(CameraInputError) as e:  # wrong shape
        read_depth(tmp_path / "rgb.npy")
    _one_line(e, "(H, W)")
    with pytest.raises(CameraInputError) as e:
        parse_intrinsics("150,150,80", 160, 120)
    _one_line(e, "--intrinsics", "fx,fy,cx,cy")
    with pytest.raises(CameraInputError) as e:  # principal point of another image size
        parse_intrinsics("300,300,319.5,239.5", 160, 120)
    _one_line(e, "--intrinsics", "outside")
    with pytest.raises(CameraInputError) as e:  # wrong shape for the intrinsics' image
        cloud_from_depth(depth[:, :100], k, pose, scenes_cfg)
    _one_line(e, "intrinsics")
    scaled = pose.copy()
    scaled[:3, :3] *= 1.1
    flipped = pose.copy()
    flipped[:3, 0] *= -1
    for bad in (scaled, flipped):
        with pytest.raises(CameraInputError) as e:
            check_pose(bad)
        _one_line(e, "--camera-pose", "not a rotation")
    (tmp_path / "pose.json").write_text(json.dumps({"camera_to_table": scaled.tolist()}))
    with pytest.raises(CameraInputError) as e:
        read_camera_pose(tmp_path / "pose.json")
    _one_line(e, "--camera-pose", "pose.json")
    away = pose.copy()
    away[:3, 3] += [3.0, 0.0, 0.0]  # the camera pose in another frame: nothing lands on the table
    with pytest.raises(CameraInputError) as e:
        cloud_from_depth(depth, k, away, scenes_cfg)
    _one_line(e, "--camera-pose", "workspace")


def test_cli_refuses_bad_input_in_one_line(camera, repo_root, tmp_path):
    import subprocess
    import sys

    d, _, k, _ = camera
    r = subprocess.run([sys.executable, "-m", "flows.predict", "--depth", str(d / "depth_mm.npy"), "--intrinsics",
                        f"{k.fx},{k.fy},{k.cx},{k.cy}", "--camera-pose", str(d / "pose.json"), "--out", str(tmp_path)],
                       cwd=repo_root, capture_output=True, text=True, timeout=300)
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "--depth-scale 0.001" in lines[0], r.stderr




def test_the_table_frame_found_from_the_depth_puts_the_table_at_z_0_and_the_box_on_it(camera, scenes_cfg):
    """--camera-pose auto, checked against the pose the depth was rendered from: in the found frame
    the true table top lies at z = 0 and the box's top at its true height, z points up, and the
    origin lies in the middle of the table the camera sees (the median of its table pixels)."""
    from hgc.perception.camera_cloud import camera_cloud, camera_pose_from_depth
    from hgc.perception.depth_cloud import depth_to_points

    d, depth, k, pose = camera
    auto = camera_pose_from_depth(depth, k)
    true_to_auto = auto @ np.linalg.inv(pose)  # table frame (true) -> table frame (found)
    assert np.degrees(np.arccos(np.clip(true_to_auto[:3, :3][2] @ [0, 0, 1], -1, 1))) < 1.0  # same up
    pts, _ = depth_to_points(depth, k, pose)  # the true frame
    table = pts[np.abs(pts[:, 2]) < 0.001].astype(float)
    box_top = pts[np.abs(pts[:, 2] - 2 * BOX_HALF[2]) < 0.001].astype(float)
    assert np.abs((table @ true_to_auto[:3, :3].T + true_to_auto[:3, 3])[:, 2]).max() < 0.003
    assert np.allclose((box_top @ true_to_auto[:3, :3].T + true_to_auto[:3, 3])[:, 2], 2 * BOX_HALF[2], atol=0.003)
    origin_in_true = np.linalg.inv(true_to_auto)[:3, 3]
    assert np.linalg.norm(origin_in_true[:2] - np.median(table[:, :2], axis=0)) < 0.02
    assert abs(origin_in_true[2]) < 0.003
    c = camera_cloud(depth, k, None, scenes_cfg)
    assert c.pose_source.startswith("auto") and np.allclose(c.camera_pose, auto)


def test_a_given_pose_that_misses_the_table_is_refused_in_one_line(camera, scenes_cfg):
    from hgc.perception.camera_cloud import camera_cloud

    d, depth, k, pose = camera
    camera_cloud(depth, k, pose, scenes_cfg)  # the true pose passes
    for dz, tilt in ((0.05, 0.0), (0.0, 8.0)):
        off = pose.copy()
        off[2, 3] += dz
        c, s = np.cos(np.radians(tilt)), np.sin(np.radians(tilt))
        off = np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]]) @ off
        with pytest.raises(CameraInputError) as e:
            camera_cloud(depth, k, off, scenes_cfg)
        _one_line(e, "--camera-pose", "auto")


def test_a_drawn_workspace_keeps_only_its_points_and_a_mask_only_its_pixels(camera, scenes_cfg):
    from hgc.perception.camera_cloud import camera_cloud, parse_workspace

    d, depth, k, pose = camera
    rect = parse_workspace("-0.05,-0.08,0.12,0.06")
    c = camera_cloud(depth, k, pose, scenes_cfg, workspace=rect)
    assert (c.points[:, 0] >= -0.05).all() and (c.points[:, 0] <= 0.12).all()
    assert (c.points[:, 1] >= -0.08).all() and (c.points[:, 1] <= 0.06).all()
    mask = np.zeros(depth.shape, bool)
    mask[:, : depth.shape[1] // 2] = True
    m = camera_cloud(depth, k, pose, scenes_cfg, mask=mask)
    assert (m.pixels % depth.shape[1] < depth.shape[1] // 2).all()
    for bad in ("0.1,0,0,0.1", "1,2,3"):
        with pytest.raises(CameraInputError) as e:
            parse_workspace(bad)
        _one_line(e, "--workspace")




def test_a_cluster_taller_than_the_cap_or_floating_is_left_out_and_reported():
    from hgc.perception.objects import leave_out_non_objects

    rng = np.random.default_rng(0)
    cup = rng.uniform([-0.05, -0.05, 0.0], [0.0, 0.0, 0.1], (200, 3))  # 10 cm tall
    post = rng.uniform([0.1, 0.1, 0.0], [0.12, 0.12, 0.6], (200, 3))  # a 60 cm post: a robot's base
    shelf = rng.uniform([0.2, -0.1, 0.15], [0.3, 0.0, 0.2], (200, 3))  # floating 15 cm over the table
    cloud = np.vstack([cup, post, shelf])
    labels = np.repeat([0, 1, 2], 200)
    kept, tall = leave_out_non_objects(cloud, labels, 0.35)
    assert (kept[:200] == 0).all() and (kept[200:] == -1).all()
    assert [t["cluster"] for t in tall] == [1, 2] and tall[0]["top_m"] > 0.5 and tall[0]["mask"][200:400].all()
    assert "taller" in tall[0]["why"] and "not on the table" in tall[1]["why"]
