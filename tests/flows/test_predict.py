"""flows.predict: depth camera files in, ranked grasps out, checked against the evaluation's
selection on the same cloud made in memory; its options and its picture. The scene is a box on
a table (tests/box_camera.py); the camera input itself: tests/perception/test_camera_cloud.py."""

import json

import numpy as np
import pytest
from PIL import Image

from hgc.config import load_config
from hgc.io.camera_input import CameraInputError
from hgc.perception.camera_cloud import cloud_from_depth
from tests.box_camera import BOX_CENTRE, BOX_HALF, SURFACE_TOL, box_sdf, write_box_camera


@pytest.fixture(scope="module")
def camera(tmp_path_factory):
    """(folder with depth.png / depth.npy / depth_mm.npy / pose.json / pose_quat.json, depth m,
    intrinsics, camera -> table pose) of a box on the table (tests/box_camera.py)."""
    return write_box_camera(tmp_path_factory.mktemp("camera"))


def _one_line(excinfo, *words):
    msg = str(excinfo.value)
    assert "\n" not in msg and all(w in msg for w in words), msg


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
    out = predict_depth(cfg, CameraInput(d / "depth.npy", f"{k.fx},{k.fy},{k.cx},{k.cy}", d / "pose.json",
                                         centre=(0.0, 0.0)), tmp_path,
                        top=5)
    cloud = cloud_from_depth(depth.astype(np.float32), k, pose, cfg.scenes, seed=0)
    labels = segment_objects(cloud)
    on_box = box_sdf(cloud.astype(float), BOX_CENTRE, BOX_HALF) < SURFACE_TOL
    box = labels[on_box & (cloud[:, 2] > 0.01)]  # the box above the table band: one cluster (a few strays: none)
    assert set(np.unique(box)) <= {-1, 0} and np.mean(box == 0) > 0.9, np.mean(box == 0)
    assert np.all(labels[cloud[:, 2] < 0.002] == -1)  # the table: no cluster
    expected = select_on_cloud(CloudView(cloud, labels, pose, "predict-0"), evaluation_predictor(None, cfg.selection),
                               evaluation_scorer(cfg.selection), load_hand(), cfg).passed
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
                                         segmentation=d / "ids.png", centre=(0.0, 0.0)), tmp_path, top=5)
    assert out["objects"].startswith("given") and [c["cluster"] for c in out["clusters"]] == [6]
    assert all(g["cluster"] == 6 for g in out["grasps"] + out["rejected"])
    Image.fromarray(ids[:-1]).save(d / "small.png")
    with pytest.raises(CameraInputError) as e:
        predict_depth(cfg, CameraInput(d / "depth.npy", f"{k.fx},{k.fy},{k.cx},{k.cy}", d / "pose.json",
                                       segmentation=d / "small.png"), tmp_path)
    _one_line(e, "--segmentation", "shape")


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
    assert out["points"] >= cfg.scenes.points_per_view and len(best) >= 2  # the whole table, at the views' density
    assert all(g["point"][2] > 0.005 for g in best), [g["point"] for g in best]  # on objects, not the table
    assert all(g["position"][2] > 0.0 for g in best)
    assert all(g["passed"] and g["cluster"] >= 0 for g in best)  # every ranked grasp passed the checks
    per_cluster = [sum(g["cluster"] == c["cluster"] for g in best) for c in out["clusters"]]
    assert max(per_cluster) <= cfg.selection.per_object and len(out["clusters"]) >= 2
    assert out["rejected"] and all(g["failed_check"] in ("pregrasp", "sweep") for g in out["rejected"])


def test_negative_numbers_are_values_of_every_option():
    from flows.options import joined_negative_values
    from flows.predict import build_parser

    argv = ["--depth", "d.png", "--workspace-centre", "-0.1,0.0", "--workspace", "-0.2,-0.2,0.2,0.1", "--seed", "-3"]
    assert joined_negative_values(argv)[2:5] == ["--workspace-centre=-0.1,0.0", "--workspace=-0.2,-0.2,0.2,0.1",
                                                 "--seed=-3"]
    ns = build_parser().parse_args(joined_negative_values(argv))
    assert ns.workspace_centre == "-0.1,0.0" and ns.workspace == "-0.2,-0.2,0.2,0.1" and ns.seed == -3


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
