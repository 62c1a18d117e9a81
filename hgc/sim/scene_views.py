"""A cluttered scene's making, one home for the data stages and the benchmark: objects drawn and
dropped to rest (``hgc.sim.drop``), depth views from random cameras, each turned into the
network's cloud by the perception layer (``hgc.perception.depth_cloud``).

The labels stage (``hgc.labels.views``) labels these views through :func:`render_views`' ``label``
hook, so that the random stream is the same with and without labels: the cameras, then per
view the depth noise, the point sample and the label's draws.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import mujoco
import numpy as np

from hgc.config import Config, ScenesConfig
from hgc.geometry.pinhole import Intrinsics
from hgc.io.scene_view import unlabelled
from hgc.io.scenes import SceneView
from hgc.objects import ObjectLibrary
from hgc.perception.depth_cloud import crop_region, crop_workspace, depth_to_points, preprocess_depth, sample_cloud
from hgc.sim.camera import DepthRenderer, add_depth_noise, sample_camera_poses
from hgc.sim.drop import SettledScene, SettleError, scene_mjcf, settle
from hgc.sim.sensor_noise import structured_light

OBJECT_REDRAWS = 2  # new object sets tried when a set will not settle (after settle's own pose redraws)
SEEN_GROUPS = (0, 3)  # geom groups the camera sees: the table (0) and objects' collision parts (3)


def draw_ids(pool: Sequence[str], count: int, rng: np.random.Generator, repeat: bool = False) -> list[str]:
    """``count`` object ids of ``pool``, distinct; at most all of ``pool``, unless ``repeat``: then
    every object once plus random repeats up to ``count``."""
    if count <= len(pool) or not repeat:
        return [str(i) for i in rng.choice(list(pool), size=min(count, len(pool)), replace=False)]
    extra = rng.choice(list(pool), size=count - len(pool), replace=True)
    return [str(i) for i in rng.permutation(np.concatenate([list(pool), extra]))]


def settle_objects(library: ObjectLibrary, pool: Sequence[str], count: int, sc: ScenesConfig,
                   rng: np.random.Generator, repeat: bool = False) -> tuple[list[str], list, SettledScene]:
    """Draw ``count`` objects of ``pool`` (:func:`draw_ids`) and drop them to rest.

    A set that will not settle is replaced by a new draw (``OBJECT_REDRAWS`` times, after
    ``settle``'s own pose redraws), as for the dataset's scenes.

    Returns: (object ids, records, settled scene), in scene order.
    Raises: SettleError from the last draw.
    """
    attempt = 0
    while True:
        ids = draw_ids(pool, count, rng, repeat)
        records = [library.get(i) for i in ids]
        try:
            return ids, records, settle(records, sc, rng)
        except SettleError:
            attempt += 1
            if attempt > OBJECT_REDRAWS:
                raise


def render_views(records: list, ids: list[str], settled: SettledScene, cfg: Config, rng: np.random.Generator,
                 scene_id: str, num_views: int | None = None, label: Callable | None = None) -> list[SceneView]:
    """The depth views of a settled scene as point clouds, labelled when ``labels`` is given.

    Draws from ``rng`` in this order: the cameras, then per view the depth noise, the point
    sample and what ``label`` draws (the labels stage's sampled table negatives).

    Args:
        records, ids: the scene objects (``ObjectRecord``) and their ids, in scene order.
        settled: their resting poses (``settled.poses`` (m, 4, 4) object -> world, m), region
            centre and crop size.
        num_views: cameras to sample; None = ``scenes.num_views``.
        label: ``label(points (P, 3) float32, object_index (P,) int16, rng)`` -> the view's point
            labels (``hgc.labels.broadcast_labels``' fields); None = unlabelled views (graspable and
            labelled all False, NaN poses, joints and scores), e.g. for evaluation scenes.
    Returns:
        One :class:`SceneView` per camera, ``view_id`` ``<scene_id>-v<k>``.
    """
    return render_views_timed(records, ids, settled, cfg, rng, scene_id, num_views, label)[0]


def render_views_timed(records, ids, settled, cfg, rng, scene_id, num_views=None,
                       label: Callable | None = None) -> tuple[list, float]:
    """:func:`render_views` and the seconds spent in the renderer itself."""
    sc = cfg.scenes
    model, data, intr = _camera_scene(records, settled.poses, sc)
    # Geom -> scene object index (-1: the table or anything else).
    body_to_object = np.full(model.nbody, -1, dtype=np.int16)
    for i in range(len(records)):
        body_to_object[model.body(f"obj{i}").id] = i
    geom_to_object = body_to_object[model.geom_bodyid]
    n_views = sc.num_views if num_views is None else num_views
    cameras = sample_camera_poses(rng, n_views, sc.camera_distance, sc.camera_elevation, target=settled.target)
    objects = [(oid, settled.poses[i]) for i, oid in enumerate(ids)]
    views = []
    render_s = 0.0
    with DepthRenderer(model, intr, backend=sc.renderer, geom_groups=SEEN_GROUPS) as renderer:
        for v, cam in enumerate(cameras):
            r0 = time.perf_counter()
            depth, gid = renderer.render(data, cam)
            render_s += time.perf_counter() - r0
            if sc.sensor == "structured_light":
                seen = np.where(gid >= 0, geom_to_object[np.maximum(gid, 0)], -1).reshape(depth.shape)
                depth = structured_light(depth, seen, rng)
            else:
                depth = add_depth_noise(depth, rng, sc.depth_noise)
            pts, pix = depth_to_points(preprocess_depth(depth, sc.depth_filter), intr, cam)
            keep = crop_workspace(pts, sc.workspace) & crop_region(pts, settled.centre, settled.crop_half_extent)
            if not keep.any():
                raise RuntimeError(f"{scene_id} view {v}: no points in the workspace; check scenes.camera_distance "
                                   f"and scenes.workspace")
            pts, pix = sample_cloud(pts, pix, keep, sc.points_per_view, rng)
            obj_index = geom_to_object[gid.reshape(-1)[pix]]
            lab = unlabelled(len(pts)) if label is None else label(pts, obj_index, rng)
            views.append(SceneView(
                points=pts.astype(np.float32), graspable=lab.graspable, positions=lab.positions,
                quaternions=lab.quaternions, joints=lab.joints, object_index=obj_index.astype(np.int16),
                objects=objects, camera_pose=cam.astype(np.float64), labelled=lab.labelled, scores=lab.scores,
                view_id=f"{scene_id}-v{v}", scene_id=scene_id, view_index=v))
    return views, render_s


def _camera_scene(records: list, poses: np.ndarray,
                  sc: ScenesConfig) -> tuple[mujoco.MjModel, mujoco.MjData, Intrinsics]:
    """(model, data at rest, intrinsics) of the objects at ``poses`` on the table, as the views' camera sees it."""
    model = mujoco.MjModel.from_xml_string(scene_mjcf(records, np.asarray(poses), sc.table_half_extent))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data, Intrinsics.from_fovy(sc.width, sc.height, sc.fovy)


def scene_depth(records: list, poses: np.ndarray, camera_pose: np.ndarray,
                sc: ScenesConfig) -> tuple[np.ndarray, Intrinsics]:
    """The depth image of objects ``records`` at ``poses`` (m, 4, 4) on the table, seen from
    ``camera_pose`` (4, 4) camera -> table with the views' camera (``scenes.width`` / ``height`` /
    ``fovy``), without noise: (H, W) float m (0 = nothing seen) and the intrinsics."""
    model, data, intr = _camera_scene(records, poses, sc)
    with DepthRenderer(model, intr, backend=sc.renderer, geom_groups=SEEN_GROUPS) as renderer:
        depth, _ = renderer.render(data, camera_pose)
    return np.asarray(depth, dtype=np.float64), intr


def view_depth(view: SceneView, library: ObjectLibrary, sc: ScenesConfig) -> tuple[np.ndarray, Intrinsics]:
    """A stored view's depth image rendered again from its camera (:func:`scene_depth`): what a
    robot's depth camera would give there, before the views' noise and sampling."""
    records = [library.get(oid) for oid, _ in view.objects]
    return scene_depth(records, np.stack([p for _, p in view.objects]), view.camera_pose, sc)


def batch_scenes(split_total: int, per_batch: int, batch: int) -> range:
    """Scene indices of ``batch`` when ``split_total`` scenes are cut into batches of ``per_batch``."""
    return range(batch * per_batch, min((batch + 1) * per_batch, split_total))
