"""The hand's geometry at grasps over a labelled cloud, rendered in MuJoCo (hgc.viz.hand_render).

A cloud built in code (no library, no simulation): a table patch (label -1) and two balls of
points (labels 0 and 1), a top-down grasp above each ball. The checks project known world
points with the tile's own camera and look for the colours there.
"""

import numpy as np
import pytest
from PIL import Image

from hgc.geometry import matrix_to_quat
from hgc.geometry.pinhole import Intrinsics, project_points
from hgc.grasps.grasp_set import GraspSet
from hgc.hand import load_hand
from hgc.sim.camera import look_at
from hgc.viz.hand_render import (
    LEGEND_PAD,
    LEGEND_ROW,
    TILE_HEIGHT,
    TILE_WIDTH,
    cloud_hands_picture,
    fit_intrinsics,
    label_rgba,
    look_from_above,
    render_cloud_hands,
)
from hgc.viz.scene_export import GREY_RGBA, type_rgba

TYPES = (4, 3)  # medium wrap (blue), precision sphere (green)
BALLS = np.array([[-0.12, 0.0, 0.04], [0.12, 0.0, 0.04]])  # m, centres of the two labelled balls
BALL_RADIUS = 0.035  # m
PALM_HEIGHT = 0.16  # m of the palm origin above each ball's centre (the open hand clear of it)
POINTS_PER_PART = 500
EYE = np.array([0.5, -0.5, 0.6])  # m, the view camera
WINDOW = 6  # px, half side of the square searched around a projected point
BACKGROUND = 60  # brightest channel of a pixel at most this: the black background


@pytest.fixture(scope="module")
def cloud():
    """(points, labels, grasps, hand): table patch + two balls, a top-down grasp above each ball."""
    rng = np.random.default_rng(3)
    table = np.c_[rng.uniform(-0.25, 0.25, (POINTS_PER_PART, 2)), np.zeros(POINTS_PER_PART)]
    balls = []
    for c in BALLS:
        d = rng.normal(size=(POINTS_PER_PART, 3))
        balls.append(c + BALL_RADIUS * d / np.linalg.norm(d, axis=1, keepdims=True))
    points = np.vstack([table, *balls])
    labels = np.repeat([-1, 0, 1], POINTS_PER_PART)
    hand = load_hand()
    down = np.diag([1.0, -1.0, -1.0])  # palm +z (the approach axis) along world -z
    grasps = GraspSet(BALLS + (0.0, 0.0, PALM_HEIGHT), np.tile(matrix_to_quat(down), (2, 1)),
                      hand.init_joints(np.array(TYPES)), np.array(TYPES), np.array([0.9, 0.6]),
                      np.array([POINTS_PER_PART, 2 * POINTS_PER_PART]))
    return points, labels, grasps, hand


def type_hue(img: np.ndarray, type_index: int) -> np.ndarray:
    """(H, W) bool: the type colour's dominant channel (blue, green) leads the others clearly."""
    c = int(np.argmax(type_rgba([type_index])[0, :3]))
    a, b = [i for i in range(3) if i != c]
    img = img.astype(int)
    return (img[..., c] > img[..., a] + 25) & (img[..., c] > img[..., b] + 25)


def around(mask: np.ndarray, uv: np.ndarray) -> int:
    """Pixels of ``mask`` within WINDOW of pixel ``uv`` (u = column, v = row)."""
    u, v = np.round(uv).astype(int)
    return int(mask[max(v - WINDOW, 0):v + WINDOW + 1, max(u - WINDOW, 0):u + WINDOW + 1].sum())


def palm_centres(grasps: GraspSet, hand) -> np.ndarray:
    poses = grasps.palm_poses()
    return poses[:, :3, :3] @ hand.palm_center + poses[:, :3, 3]


def test_each_hand_is_drawn_in_its_type_colour_where_its_palm_projects(cloud):
    points, labels, grasps, hand = cloud
    intr = Intrinsics.from_fovy(320, 240, 50.0)
    pose = look_at(EYE, np.zeros(3))
    tiles, cameras = render_cloud_hands(points, labels, grasps, hand, pose, intrinsics=intr)
    assert [t.shape for t in tiles] == [(240, 320, 3)] * 2
    assert np.allclose(cameras[0][0], pose) and cameras[0][1] == intr
    bare, _ = render_cloud_hands(points, labels, GraspSet.empty(), hand, pose, intrinsics=intr)
    centres = palm_centres(grasps, hand)
    for tile, empty, (cam_pose, cam_intr) in zip(tiles, bare, cameras, strict=True):
        uv, _ = project_points(centres, cam_intr, cam_pose)
        for r, t in enumerate(TYPES):
            assert around(type_hue(tile, t), uv[r]) > WINDOW ** 2, f"grasp {r}: no {hand.type_names[t]} colour"
            assert not type_hue(empty, t).any()  # without grasps no pixel has a hand's colour
    # the other grasp's type colour is not at a palm: each hand has its own colour
    uv, _ = project_points(centres, cameras[1][1], cameras[1][0])
    assert around(type_hue(tiles[1], TYPES[1]), uv[0]) == 0 and around(type_hue(tiles[1], TYPES[0]), uv[1]) == 0


def test_points_take_their_label_colour_and_the_table_is_grey(cloud):
    points, labels, _, hand = cloud
    pose = look_at(EYE, np.zeros(3))
    tiles, cameras = render_cloud_hands(points, labels, GraspSet.empty(), hand, pose)
    top, (top_pose, top_intr) = tiles[1], cameras[1]
    # the top of each ball, seen from above: lit, so brighter or darker, but of the label's hue
    uv, _ = project_points(BALLS + (0.0, 0.0, BALL_RADIUS), top_intr, top_pose)
    for lab, p in zip((0, 1), uv, strict=True):
        u, v = np.round(p).astype(int)
        patch = top[v - WINDOW:v + WINDOW + 1, u - WINDOW:u + WINDOW + 1].reshape(-1, 3).astype(float)
        lit = patch[patch.max(1) > BACKGROUND]  # the spheres, not the black between them
        assert len(lit) > WINDOW ** 2, f"label {lab}: no points drawn over the ball"
        want, got = label_rgba([lab])[0, :3].astype(float), lit.mean(0)
        assert np.corrcoef(got, want)[0, 1] > 0.9, f"label {lab}: {got} is not the hue of {want}"
        assert np.ptp(got) > 15  # not grey
    uv, _ = project_points(points[labels == -1], top_intr, top_pose)  # the table points in view: grey
    h, w = top.shape[:2]
    inside = np.round(uv[(uv[:, 0] >= 0) & (uv[:, 0] < w - 1) & (uv[:, 1] >= 0) & (uv[:, 1] < h - 1)]).astype(int)
    at = top[inside[:, 1], inside[:, 0]].astype(int)
    drawn = at[at.max(1) > BACKGROUND]
    assert len(drawn) > 20 and np.median(np.ptp(drawn, axis=1)) < 10
    assert np.array_equal(label_rgba([-1, 0, 11])[0], GREY_RGBA)
    assert np.array_equal(label_rgba([0])[0], label_rgba([11])[0])  # the palette repeats after its colours


def test_picture_is_two_tiles_over_a_legend_with_every_colour(cloud, tmp_path):
    points, labels, grasps, hand = cloud
    path = cloud_hands_picture(points, labels, grasps, hand, tmp_path / "cloud.png", look_at(EYE, np.zeros(3)))
    img = Image.open(path)
    assert img.mode == "P" and path.stat().st_size < 150_000  # a palette PNG: small
    rgb = np.asarray(img.convert("RGB")).astype(int)
    rows = len(grasps) + 3  # one per grasp, then table, label 0, label 1, in three columns under the title's line
    assert rgb.shape == (TILE_HEIGHT + 2 * LEGEND_PAD + (1 + int(np.ceil(rows / 3))) * LEGEND_ROW, 2 * TILE_WIDTH, 3)
    legend = rgb[TILE_HEIGHT:]
    exact = [type_rgba([t])[0, :3] for t in TYPES] + [label_rgba([lab])[0, :3] for lab in (-1, 0, 1)]
    for colour in exact:  # kept in the palette exactly
        assert np.any(np.all(legend == colour, axis=-1)), colour
    assert all(type_hue(rgb[:TILE_HEIGHT], t).sum() > 500 for t in TYPES)
    one = np.asarray(Image.open(cloud_hands_picture(points, labels, grasps, hand, tmp_path / "one.png",
                                                    look_at(EYE, np.zeros(3)), max_grasps=1)).convert("RGB"))
    assert type_hue(one, TYPES[0]).sum() > 500 and type_hue(one, TYPES[1]).sum() == 0


def test_fitted_cameras_frame_the_content_and_a_camera_behind_it_is_named():
    content = np.array([[-0.1, -0.05, 0.0], [0.1, 0.05, 0.0], [0.0, 0.0, 0.2]])
    for pose in (look_at(EYE, np.zeros(3)), look_from_above(content)):
        intr = fit_intrinsics(content, pose, 300, 200, margin=0.1)
        uv, z = project_points(content, intr, pose)
        assert np.all(z > 0)
        assert uv[:, 0].min() >= 29 and uv[:, 0].max() <= 270 and uv[:, 1].min() >= 19 and uv[:, 1].max() <= 180
        assert np.isclose(uv[:, 0].min() + uv[:, 0].max(), 299) and np.isclose(uv[:, 1].min() + uv[:, 1].max(), 199)
    top = look_from_above(content)
    assert np.allclose(top[:3, 2], (0, 0, -1)) and top[2, 3] > content[:, 2].max()
    with pytest.raises(ValueError, match="behind the camera"):
        fit_intrinsics(content, look_at(np.array([0.0, 0.0, 0.5]), np.array([0.0, 0.0, 1.5])), 300, 200)  # upward
