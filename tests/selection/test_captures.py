"""hgc predict on real RGB-D captures (examples/captures: a RealSense D435 over cluttered tables),
end to end through the command line, with the table frame found from the depth; and that frame
against a hand-made one (a plane fitted with numpy to pixels marked as bare table)."""

import json
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from hgc.config import load_config
from hgc.io.camera_input import parse_intrinsics, read_camera_pose, read_depth, read_mask
from hgc.perception.camera_cloud import camera_cloud, camera_pose_from_depth
from hgc.perception.objects import cloud_labels

POINTS = 20000  # per 45 cm square of table (scenes.points_per_view): the drawn workspaces are ~1.8 of them
# capture -> clusters with a passing grasp at least, as the shipped pair gives them (docs/predict.md
# counts the real objects by hand; the pair retrained in issue 37 reaches 5, 3 and 6 where the one
# before reached 8, 5 and 6)
CAPTURES = {"cleargrasp-real-123": 5, "cleargrasp-real-080": 3, "cleargrasp-real-130": 3}
SLOW = {"cleargrasp-real-080", "cleargrasp-real-130"}  # one capture in the default run, all in the slow one
SAME_CLUSTER_SHARE = 0.97  # of a cluster's points: the share the other frame's matching cluster holds


def _params():
    return [pytest.param(n, marks=[pytest.mark.slow] if n in SLOW else []) for n in CAPTURES]


@pytest.mark.parametrize("name", _params())
def test_predict_gives_grasps_on_the_objects_of_a_real_capture(name, repo_root, tmp_path):
    d = repo_root / "examples" / "captures" / name
    r = subprocess.run([sys.executable, "-m", "flows.predict", "--depth", str(d / "depth.png"), "--intrinsics",
                        str(d / "intrinsics.json"), "--color", str(d / "color.jpg"), "--camera-pose", "auto",
                        "--workspace-mask", str(d / "workspace_mask.png"),
                        "--set", "train.device=cpu", "--top", "40", "--out", str(tmp_path)],
                       cwd=repo_root, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    out = json.loads((tmp_path / "grasps.json").read_text())
    assert out["camera_pose_source"].startswith("auto")
    with_grasp = [c for c in out["clusters"] if c["ranks"]]
    assert len(with_grasp) >= CAPTURES[name], [(c["cluster"], c["ranks"]) for c in out["clusters"]]
    mask = np.asarray(Image.open(d / "workspace_mask.png")) > 0
    cloud = np.load(tmp_path / "grasps.npz")["cloud"]
    pose = np.asarray(out["camera_to_table"])
    k = json.loads((d / "intrinsics.json").read_text())
    for g in out["grasps"]:
        assert g["passed"] and g["cluster"] >= 0
        assert g["point"][2] > 0.005  # on an object, not on the table
        cam = np.linalg.inv(pose) @ np.append(g["point"], 1.0)  # its pixel: inside the drawn workspace
        u, v = k["fx"] * cam[0] / cam[2] + k["cx"], k["fy"] * cam[1] / cam[2] + k["cy"]
        assert mask[int(round(v)), int(round(u))], (u, v)
    left_out = {c["cluster"] for c in out["left_out"]}
    assert not left_out & {g["cluster"] for g in out["grasps"]}
    assert len(cloud) > 1.5 * POINTS  # sampled at the training density over the drawn workspace
    assert Image.open(out["picture"]).width == 1280  # drawn on the colour image, at its size


def test_the_table_frame_from_the_depth_gives_the_clusters_of_the_hand_made_one(repo_root):
    """The same sampled pixels, put in the table frame by the hand-made pose and by the one found
    from the depth, split into the same clusters (each matched cluster shares nearly all its
    points), and the two frames' table planes agree within a few millimetres and a degree."""
    d = repo_root / "examples" / "captures" / "cleargrasp-real-123"
    cfg = load_config(None, [f"scenes.points_per_view={POINTS}"])
    depth = read_depth(d / "depth.png")
    k = parse_intrinsics(str(d / "intrinsics.json"), depth.shape[1], depth.shape[0])
    mask = read_mask(d / "workspace_mask.png", depth.shape)
    hand = read_camera_pose(d / "camera_pose.json")
    auto = camera_pose_from_depth(depth, k)
    c = camera_cloud(depth, k, hand, cfg.scenes, mask=mask)
    to_auto = auto @ np.linalg.inv(hand)
    in_auto = (c.points.astype(float) @ to_auto[:3, :3].T + to_auto[:3, 3]).astype(np.float32)
    assert np.degrees(np.arccos(np.clip(to_auto[2, 2], -1, 1))) < 1.0
    assert np.abs(in_auto[np.abs(c.points[:, 2]) < 0.002, 2]).mean() < 0.004  # the hand-made table at z ~ 0
    a, _, _ = cloud_labels(cfg.segmentation, c.points, c.pixels, depth.shape, None, 0, 0.35)
    b, _, _ = cloud_labels(cfg.segmentation, in_auto, c.pixels, depth.shape, None, 0, 0.35)
    assert len(np.unique(a[a >= 0])) == len(np.unique(b[b >= 0]))
    for lab in np.unique(a[a >= 0]):
        mine = a == lab
        best = np.bincount(b[mine & (b >= 0)]).max(initial=0)
        assert best >= SAME_CLUSTER_SHARE * mine.sum(), (lab, best, mine.sum())
