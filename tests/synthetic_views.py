"""Views built in code for the model, training and picture tests (no simulation).

A view is a table patch and one box; the box's top points are graspable with a top-down
grasp of type 0, its side points with a side grasp of type 4 aimed at the box's axis.
The labels put the type's closing point on the approach line through the point, so the
encoding round-trips exactly. Written to disk they make a real :class:`hgc.io.SceneStore`.
"""

from __future__ import annotations

import numpy as np

from hgc.geometry import make_pose, matrix_to_quat
from hgc.grasps.encoding import GraspCodec, rotation_from_angles
from hgc.io.scenes import SceneView, write_scene_batch

BOX = np.array([0.06, 0.06, 0.08])  # m, box size
DEPTH = 0.025  # m, closing point beyond the surface


def synthetic_view(codec: GraspCodec, rng: np.random.Generator, n: int = 1024, scene_id: str = "s0",
                   view_id: str = "s0-v0") -> SceneView:
    centre = np.r_[rng.uniform(-0.08, 0.08, 2), BOX[2] / 2]
    n_obj = n // 2
    table = np.c_[rng.uniform(-0.15, 0.15, (n - n_obj, 2)), np.zeros(n - n_obj)]
    face = rng.integers(0, 5, n_obj)  # 0: top, 1-4: sides +x -x +y -y
    u = rng.uniform(-0.5, 0.5, (n_obj, 3)) * BOX
    normals = np.array([[0, 0, 1], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], float)[face]
    obj = centre + np.where(normals != 0, normals * BOX / 2, u)
    points = np.vstack([table, obj]).astype(np.float32)
    N = len(points)
    graspable = np.zeros((N, 5), bool)
    labelled = np.zeros(N, bool)
    labelled[n - n_obj:] = True
    labelled[: n - n_obj] = rng.uniform(size=n - n_obj) < 0.05
    positions = np.full((N, 5, 3), np.nan, np.float32)
    quats = np.full((N, 5, 4), np.nan, np.float32)
    joints = np.full((N, 5, 20), np.nan, np.float32)
    scores = np.full((N, 5), np.nan, np.float32)
    idx = np.arange(n - n_obj, N)
    top, side = idx[face == 0], idx[face > 0]
    for ids, c, el in ((top, 0, 0.0), (side, 4, np.pi / 2)):
        a_xy = -normals[ids - (n - n_obj)][:, :2]  # sides: approach along the inward normal
        az = np.mod(np.arctan2(-a_xy[:, 1], -a_xy[:, 0]), 2 * np.pi) if el else np.zeros(len(ids))
        R = rotation_from_angles(az, np.full(len(ids), el), np.zeros(len(ids)))
        anchor = points[ids].astype(float) + DEPTH * R[:, :, 2]
        positions[ids, c] = anchor - np.einsum("kij,j->ki", R, codec.closing_points[c])
        quats[ids, c] = matrix_to_quat(R)
        joints[ids, c] = codec.joint_init[c] + 0.5 * (codec.joint_final[c] - codec.joint_init[c])
        scores[ids, c] = 1.0
        graspable[ids, c] = True
    object_index = np.where(np.arange(N) >= n - n_obj, 0, -1).astype(np.int16)
    cam = make_pose(np.diag([1.0, -1.0, -1.0]), np.array([0.0, 0.0, 0.8]))
    return SceneView(points=points, graspable=graspable, positions=positions, quaternions=quats, joints=joints,
                     object_index=object_index, objects=[("box_000", make_pose(np.eye(3), centre))],
                     camera_pose=cam, labelled=labelled, scores=scores, view_id=view_id, scene_id=scene_id)


def write_synthetic_store(root, codec: GraspCodec, scenes: int, views_per_scene: int = 2, n: int = 1024,
                          split: str = "train", seed: int = 0) -> None:
    """``scenes`` scenes of ``views_per_scene`` views each, one batch per scene."""
    rng = np.random.default_rng(seed)
    for s in range(scenes):
        sid = f"{split}-{s:05d}"
        views = [synthetic_view(codec, rng, n, sid, f"{sid}-v{v}") for v in range(views_per_scene)]
        write_scene_batch(root, split, s, views)


def write_resting_pair_view(root, xs: tuple[float, float], points: int, camera_pose: np.ndarray) -> list:
    """A stored test view (``test-00000-v0``) of the smoke config's box and cylinder resting on the
    table at x = ``xs`` (m), each seen as ``points`` surface samples, with a table patch of as many
    (object_index -1, 0, 1 in that order); builds the two-object library into ``root`` first.

    Args: camera_pose: (4, 4) camera -> world of the view. Returns: the objects as (object_id, pose).
    """
    from pathlib import Path

    import trimesh

    from hgc.config import load_config
    from hgc.objects import ObjectLibrary, build_library

    cfg = load_config(Path(__file__).resolve().parents[1] / "conf" / "smoke.yaml",
                      ["objects.families=[box, cylinder]", "objects.num_objects=2", "objects.test_fraction=0.0"])
    build_library(cfg, root, seed=0)
    lib = ObjectLibrary(root)
    rng = np.random.default_rng(0)
    objects, clouds = [], []
    for oid, x in zip(lib.ids(), xs, strict=True):
        mesh = lib.get(oid).mesh
        pose = make_pose(np.eye(3), np.array([x, 0.0, -mesh.bounds[0, 2]]))  # resting on z = 0
        objects.append((oid, pose))
        clouds.append(trimesh.sample.sample_surface(mesh, points, seed=int(rng.integers(1 << 31)))[0] + pose[:3, 3])
    table = np.c_[rng.uniform(-0.2, 0.2, (points, 2)), np.zeros(points)]
    cloud = np.vstack([table, *clouds]).astype(np.float32)
    n, nan = len(cloud), np.float32(np.nan)
    view = SceneView(points=cloud, graspable=np.zeros((n, 5), bool), positions=np.full((n, 5, 3), nan),
                     quaternions=np.full((n, 5, 4), nan), joints=np.full((n, 5, 20), nan),
                     object_index=np.repeat(np.arange(-1, 2), points).astype(np.int16), objects=objects,
                     camera_pose=np.asarray(camera_pose, float), labelled=np.zeros(n, bool),
                     scores=np.full((n, 5), nan), view_id="test-00000-v0", scene_id="test-00000")
    write_scene_batch(root, "test", 0, [view])
    return objects
