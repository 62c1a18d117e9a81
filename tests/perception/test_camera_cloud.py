"""Depth image in, grasps out: files and conventions checked against the scene's true surfaces,
the file path against the in-memory cloud path, and every bad input refused in one line."""

import json

import mujoco
import numpy as np
import pytest
from PIL import Image

from hgc.config import load_config
from hgc.geometry import matrix_to_quat
from hgc.geometry.pinhole import Intrinsics
from hgc.io.camera_input import CameraInputError, check_pose, parse_intrinsics, read_camera_pose, read_depth
from hgc.perception.camera_cloud import cloud_from_depth
from hgc.sim.camera import look_at, render_depth

BOX_HALF = np.array([0.05, 0.04, 0.03])  # m, a box resting on the table top (z = 0)
BOX_CENTRE = np.array([0.03, -0.02, 0.03])
XML = f"""<mujoco><worldbody>
<geom type="box" size="0.4 0.4 0.02" pos="0 0 -0.02" group="0"/>
<geom type="box" size="{' '.join(map(str, BOX_HALF))}" pos="{' '.join(map(str, BOX_CENTRE))}" group="3"/>
</worldbody></mujoco>"""
SURFACE_TOL = 0.002  # m, as the camera tests
PNG_STEP = 0.0005  # m, half a millimetre: the rounding of a 16-bit PNG in mm


def _box_sdf(p, centre, half):
    q = np.abs(p - centre) - half
    return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)


@pytest.fixture(scope="module")
def camera(tmp_path_factory):
    """(folder with depth.png / depth.npy / depth_mm.npy / pose.json / pose_quat.json, depth m,
    intrinsics, camera -> table pose) of a box on the table."""
    model = mujoco.MjModel.from_xml_string(XML)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    k = Intrinsics(160, 120, 150.0, 152.0, 81.0, 58.5)  # not square, off centre: the raycaster renders it
    pose = look_at([0.35, -0.3, 0.45], [0.0, 0.0, 0.0])
    depth, _ = render_depth(model, data, pose, k, backend="raycast")
    d = tmp_path_factory.mktemp("camera")
    Image.fromarray(np.round(depth * 1000).astype(np.uint16)).save(d / "depth.png")
    np.save(d / "depth.npy", depth.astype(np.float32))
    np.save(d / "depth_mm.npy", depth.astype(np.float32) * 1000)
    (d / "pose.json").write_text(json.dumps({"camera_to_table": pose.tolist()}))
    (d / "pose_quat.json").write_text(json.dumps({"position": pose[:3, 3].tolist(),
                                                  "quaternion_wxyz": matrix_to_quat(pose[:3, :3]).tolist()}))
    return d, depth.astype(np.float64), k, pose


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
        on_box = np.abs(_box_sdf(pts.astype(float), BOX_CENTRE, BOX_HALF))
        on_table = np.abs(pts[:, 2])
        assert np.minimum(on_box, on_table).max() < SURFACE_TOL + slack
        assert (on_box < SURFACE_TOL + slack).mean() > 0.05  # the box is seen, not only the table


def test_depth_files_give_the_selection_of_the_cloud_path(camera, tmp_path):
    """flows.predict's function on the files gives exactly the evaluation's selection on the cloud
    made in memory, its clusters found from that cloud: the box is one cluster, the table none."""
    from flows.predict import predict_depth
    from hgc.hand import load_hand
    from hgc.io.camera_input import CameraInput
    from hgc.perception.segmentation import segment_objects
    from hgc.selection.cloud_selection import CloudView, select_on_cloud
    from hgc.selection.methods import evaluation_predictor, evaluation_scorer

    d, depth, k, pose = camera
    cfg = load_config(None, ["scenes.points_per_view=2048", "train.device=cpu"])
    out = predict_depth(cfg, CameraInput(d / "depth.npy", f"{k.fx},{k.fy},{k.cx},{k.cy}", d / "pose.json"), tmp_path,
                        top=5)
    cloud = cloud_from_depth(depth.astype(np.float32), k, pose, cfg.scenes, seed=0)
    labels = segment_objects(cloud)
    on_box = _box_sdf(cloud.astype(float), BOX_CENTRE, BOX_HALF) < SURFACE_TOL
    box = labels[on_box & (cloud[:, 2] > 0.01)]  # the box above the table band: one cluster (a few strays: none)
    assert set(np.unique(box)) <= {-1, 0} and np.mean(box == 0) > 0.9, np.mean(box == 0)
    assert np.all(labels[cloud[:, 2] < 0.002] == -1)  # the table: no cluster
    expected = select_on_cloud(CloudView(cloud, labels, pose, "predict-0"), evaluation_predictor(None, cfg.evaluate),
                               evaluation_scorer(cfg.evaluate), load_hand(), cfg).passed
    assert out["grasps_total"] == len(expected) > 0
    got = out["grasps"]
    assert [g["type"] for g in got] == expected.types.tolist() and all(g["cluster"] == 0 for g in got)
    assert np.allclose([g["position"] for g in got], expected.positions, atol=1e-6)
    assert np.allclose([g["score"] for g in got], expected.scores, atol=1e-6)
    triples = np.load(tmp_path / "grasps.npz")
    assert triples["grasp_qpos"].shape == (len(expected), 27)
    assert np.allclose(triples["grasp_qpos"][:, :3], expected.positions, atol=1e-6)  # table frame
    assert (tmp_path / "grasps.png").stat().st_size > 10_000
    assert json.loads((tmp_path / "grasps.json").read_text())["grasps_total"] == len(expected)


def test_a_given_segmentation_names_the_objects(camera, tmp_path):
    """--segmentation: a label image of the depth image's pixels (0 = no object) makes the objects;
    a label image of another size is refused naming the option."""
    from flows.predict import predict_depth
    from hgc.io.camera_input import CameraInput

    d, depth, k, pose = camera
    cfg = load_config(None, ["scenes.points_per_view=2048", "train.device=cpu"])
    ids = np.zeros(depth.shape, np.uint8)
    ids[depth < np.percentile(depth[depth > 0], 30)] = 7  # the nearest pixels: "object 7"
    Image.fromarray(ids).save(d / "ids.png")
    out = predict_depth(cfg, CameraInput(d / "depth.npy", f"{k.fx},{k.fy},{k.cx},{k.cy}", d / "pose.json",
                                         segmentation=d / "ids.png"), tmp_path, top=5)
    assert out["objects"].startswith("given") and [c["cluster"] for c in out["clusters"]] == [6]
    assert all(g["cluster"] == 6 for g in out["grasps"] + out["rejected"])
    Image.fromarray(ids[:-1]).save(d / "small.png")
    with pytest.raises(CameraInputError) as e:
        predict_depth(cfg, CameraInput(d / "depth.npy", f"{k.fx},{k.fy},{k.cx},{k.cy}", d / "pose.json",
                                       segmentation=d / "small.png"), tmp_path)
    _one_line(e, "--segmentation", "shape")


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


def test_the_shipped_example_view_gives_grasps_on_its_objects(repo_root, tmp_path):
    """The repo's example depth camera files (a test view of the default data) through the
    shipped model: grasps are predicted at points on the objects, above the table top, with
    the hand above the table."""
    from flows.predict import predict_depth
    from hgc.io.camera_input import CameraInput

    ex = repo_root / "examples" / "depth-camera"
    cfg = load_config(None, ["train.device=cpu"])
    out = predict_depth(cfg, CameraInput(ex / "depth.png", (ex / "intrinsics.txt").read_text().strip(),
                                         ex / "camera_pose.json"), tmp_path, top=10)
    best = out["grasps"]
    assert out["points"] == cfg.scenes.points_per_view and len(best) >= 2
    assert all(g["point"][2] > 0.005 for g in best), [g["point"] for g in best]  # on objects, not the table
    assert all(g["position"][2] > 0.0 for g in best)
    assert all(g["passed"] and g["cluster"] >= 0 for g in best)  # every ranked grasp passed the checks
    per_cluster = [sum(g["cluster"] == c["cluster"] for g in best) for c in out["clusters"]]
    assert max(per_cluster) <= cfg.evaluate.per_object and len(out["clusters"]) >= 2
    assert out["rejected"] and all(g["failed_check"] in ("pregrasp", "sweep") for g in out["rejected"])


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


def test_negative_numbers_are_values_of_every_option():
    from flows.options import joined_negative_values
    from flows.predict import build_parser

    argv = ["--depth", "d.png", "--workspace-centre", "-0.1,0.0", "--workspace", "-0.2,-0.2,0.2,0.1", "--seed", "-3"]
    assert joined_negative_values(argv)[2:5] == ["--workspace-centre=-0.1,0.0", "--workspace=-0.2,-0.2,0.2,0.1",
                                                 "--seed=-3"]
    ns = build_parser().parse_args(joined_negative_values(argv))
    assert ns.workspace_centre == "-0.1,0.0" and ns.workspace == "-0.2,-0.2,0.2,0.1" and ns.seed == -3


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


def test_the_picture_draws_on_the_colour_image(camera, tmp_path):
    """With --color the picture's top is the colour image (scaled to >= 640 px wide) with the box
    outlined in its cluster's colour, above the 3D view."""
    from flows.predict import predict_depth
    from hgc.io.camera_input import CameraInput
    from hgc.viz.camera_picture import MIN_WIDTH
    from hgc.viz.hand_render import label_rgba

    d, depth, k, pose = camera
    colour = np.full((*depth.shape, 3), (30, 60, 200), np.uint8)  # a blue picture
    Image.fromarray(colour).save(d / "color.png")
    cfg = load_config(None, ["scenes.points_per_view=2048", "train.device=cpu"])
    out = predict_depth(cfg, CameraInput(d / "depth.npy", f"{k.fx},{k.fy},{k.cx},{k.cy}", d / "pose.json",
                                         color=d / "color.png"), tmp_path, top=5)
    img = np.asarray(Image.open(out["picture"]).convert("RGB"))
    scale = MIN_WIDTH / depth.shape[1]
    top = img[: round(depth.shape[0] * scale)]
    assert img.shape[1] == MIN_WIDTH and img.shape[0] > top.shape[0]  # the 3D view below
    assert (np.abs(top.astype(int) - (30, 60, 200)).sum(-1) < 30).mean() > 0.5  # mostly the colour image
    box = label_rgba([0])[0, :3].astype(int)
    assert (np.abs(top.astype(int) - box).sum(-1) < 40).sum() > 50  # the cluster's outline
