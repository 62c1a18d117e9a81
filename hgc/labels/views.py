"""Labelled views of one cluttered scene: drop -> depth views -> point clouds -> labels.

Deterministic: scene ``k`` of a split draws everything (objects, drop, cameras, noise,
sampling, table negatives) from ``make_rng(seed, "scenes", split, k)``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from hgc.config import Config, ScenesConfig
from hgc.geometry.pinhole import Intrinsics
from hgc.grasps.synthesis import object_finished
from hgc.hand import Hand
from hgc.io.scene_trials import scene_trials_table, write_scene_trials
from hgc.io.scenes import SceneView, batch_lock, finished_batches, write_scene_batch
from hgc.labels.broadcast import broadcast_labels, unlabelled
from hgc.labels.scene_grasps import ObjectLabels, label_scene
from hgc.objects import ObjectLibrary
from hgc.perception.depth_cloud import crop_region, crop_workspace, depth_to_points, preprocess_depth, sample_cloud
from hgc.rng import make_rng
from hgc.sim.camera import DepthRenderer, add_depth_noise, sample_camera_poses
from hgc.sim.drop import SettledScene, SettleError, scene_mjcf, settle
from hgc.sim.sensor_noise import structured_light

OBJECT_REDRAWS = 2  # new object sets tried when a set will not settle (after settle's own pose redraws)
SEEN_GROUPS = (0, 3)  # geom groups the camera sees: the table (0) and objects' collision parts (3)


@dataclass(frozen=True)
class SceneTimes:
    """Seconds spent per stage of one scene."""

    drop: float
    render: float
    label: float


def scene_object_pool(root, library: ObjectLibrary, split: str) -> list[str]:
    """Every object of the library's ``split``; each must have its grasp trials finished.

    The pool is the split, not whatever the grasp store holds at the moment: scenes made
    while a grasps run is still going would otherwise depend on how far it got.
    Raises: FileNotFoundError naming the objects not finished and the command to run.
    """
    pool = library.ids(split)
    if not pool:
        raise FileNotFoundError(f"no {split} objects in the library under {root}; build it with "
                                "`python -m flows.objects` (objects.test_fraction sets the split)")
    unfinished = [oid for oid in pool if not object_finished(root, oid)]
    if unfinished:
        shown = ", ".join(unfinished[:3]) + (f" and {len(unfinished) - 3} more" if len(unfinished) > 3 else "")
        raise FileNotFoundError(f"{len(unfinished)} of {len(pool)} {split} objects under {root} have unfinished "
                                f"grasp trials ({shown}); run `python -m flows.grasps` first")
    return pool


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


def make_scene_views(root, hand: Hand, library: ObjectLibrary, split: str, scene_index: int,
                     cfg: Config) -> tuple[list[SceneView], SceneTimes, dict[str, list]]:
    """Every labelled view of scene ``scene_index`` of ``split``, and the columns of its grasp trials."""
    sc = cfg.scenes
    rng = make_rng(cfg.run.seed, "scenes", split, scene_index)
    pool = scene_object_pool(root, library, split)
    t0 = time.perf_counter()
    ids, records, settled = settle_objects(library, pool, sc.objects_per_scene, sc, rng)
    t1 = time.perf_counter()
    scene_id = f"{split}-{scene_index:05d}"
    labels, trials = label_scene(root, hand, records, settled.poses, cfg, scene_id, rng)
    t2 = time.perf_counter()
    views, render_s = _render_views(records, ids, settled, cfg, rng, scene_id, labels)
    t3 = time.perf_counter()
    return views, SceneTimes(drop=t1 - t0, render=render_s, label=(t2 - t1) + (t3 - t2 - render_s)), trials


def render_views(records: list, ids: list[str], settled: SettledScene, cfg: Config, rng: np.random.Generator,
                 scene_id: str, labels: list[ObjectLabels] | None = None,
                 num_views: int | None = None) -> list[SceneView]:
    """The depth views of a settled scene as point clouds, labelled when ``labels`` is given.

    Draws from ``rng`` in this order: the cameras, then per view the depth noise, the point
    sample and (with labels) the sampled table negatives.

    Args:
        records, ids: the scene objects (``ObjectRecord``) and their ids, in scene order.
        settled: their resting poses (``settled.poses`` (m, 4, 4) object -> world, m), region
            centre and crop size.
        labels: per object, from ``label_scene``; None = unlabelled views (graspable and
            labelled all False, NaN poses, joints and scores), e.g. for evaluation scenes.
        num_views: cameras to sample; None = ``scenes.num_views``.
    Returns:
        One :class:`SceneView` per camera, ``view_id`` ``<scene_id>-v<k>``.
    """
    return _render_views(records, ids, settled, cfg, rng, scene_id, labels, num_views)[0]


def _render_views(records, ids, settled, cfg, rng, scene_id, labels=None, num_views=None) -> tuple[list, float]:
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
            if labels is None:
                lab = unlabelled(len(pts))
            else:
                lab = broadcast_labels(pts, obj_index, labels, sc.label_radius, sc.table_negative_rate, rng)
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


def make_batch(root, hand: Hand, library: ObjectLibrary, split: str, batch: int, cfg: Config, log=print) -> dict:
    """Generate and store one batch of scenes (atomic: the batch is on disk whole or not at all).

    Runs under the batch's lock (``hgc.io.scenes.batch_lock``): when another run on the same
    data directory is writing the batch, waits for it, and skips a batch found finished.

    Returns counts for the summary: scenes, views, points, labelled points, positives per
    type, and seconds per stage (all zero for a batch another run stored).
    """
    def waiting() -> None:
        log(f"{split} batch {batch}: another run is writing it; waiting")

    with batch_lock(root, split, batch, on_wait=waiting):
        if batch in finished_batches(root, split):
            log(f"{split} batch {batch}: already stored")
            return batch_stats(split, batch, [], [], {})
        total = cfg.scenes.num_scenes(split)
        views, times, trials = [], [], {}
        for k in batch_scenes(total, cfg.scenes.scenes_per_batch, batch):
            v, t, tr = make_scene_views(root, hand, library, split, k, cfg)
            views += v
            times.append(t)
            for name, col in tr.items():
                trials.setdefault(name, []).extend(col)
            log(f"{split} scene {k + 1}/{total}: {len(v)} views, {sum(tr['success'])}/{len(tr['success'])} "
                f"grasps lifted, {int(sum(x.graspable.sum() for x in v))} positive (point, type) labels")
        write_scene_trials(root, split, batch, scene_trials_table(trials))
        write_scene_batch(root, split, batch, views)
    return batch_stats(split, batch, views, times, trials)


def batch_stats(split: str, batch: int, views: list[SceneView], times: list[SceneTimes],
                trials: dict[str, list]) -> dict:
    """The summary counts of :func:`make_batch` for the views, stage times and trial columns it made."""
    return {
        "split": split, "batch": batch, "scenes": len(times), "views": len(views),
        "points": int(sum(len(v.points) for v in views)),
        "labelled": int(sum(v.labelled.sum() for v in views)),
        "positives": [int(sum(v.graspable[:, c].sum() for v in views)) for c in range(5)],
        "drop_s": sum(t.drop for t in times), "render_s": sum(t.render for t in times),
        "label_s": sum(t.label for t in times),
        "trials": len(trials.get("success", [])), "lifted": int(sum(trials.get("success", []))),
    }


def make_stored_batch(root, split: str, batch: int, cfg: Config) -> dict:
    """:func:`make_batch` loading the hand and library itself: the unit of a worker process
    (``hgc.parallel``). Progress lines go to stdout."""
    from hgc.hand import load_hand

    return make_batch(root, load_hand(cfg.hand.name), ObjectLibrary(root), split, batch, cfg,
                      log=lambda line: print(line, flush=True))
