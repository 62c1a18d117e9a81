"""Labelled views of one cluttered scene: drop -> depth views -> point clouds -> labels.

Deterministic: scene ``k`` of a split draws everything (objects, drop, cameras, noise,
sampling, table negatives) from ``make_rng(seed, "scenes", split, k)``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import mujoco
import numpy as np

from hgc.config import Config
from hgc.hand import Hand
from hgc.io.grasps import grasp_object_ids
from hgc.io.scene_trials import scene_trials_table, write_scene_trials
from hgc.io.scenes import SceneView, write_scene_batch
from hgc.labels.broadcast import broadcast_labels
from hgc.labels.scene_grasps import label_scene
from hgc.objects import ObjectLibrary
from hgc.rng import make_rng
from hgc.sim.camera import (
    DepthRenderer,
    Intrinsics,
    add_depth_noise,
    crop_region,
    crop_workspace,
    depth_to_points,
    sample_camera_poses,
    sample_points,
)
from hgc.sim.drop import SettleError, scene_mjcf, settle

OBJECT_REDRAWS = 2  # new object sets tried when a set will not settle (after settle's own pose redraws)
SEEN_GROUPS = (0, 3)  # geom groups the camera sees: the table (0) and objects' collision parts (3)


@dataclass(frozen=True)
class SceneTimes:
    """Seconds spent per stage of one scene."""

    drop: float
    render: float
    label: float


def scene_object_pool(root, library: ObjectLibrary, split: str) -> list[str]:
    """Objects of ``split`` that have grasp trials (scenes can only label those)."""
    with_grasps = set(grasp_object_ids(root))
    pool = [oid for oid in library.ids(split) if oid in with_grasps]
    if not pool:
        raise FileNotFoundError(f"no {split} objects with grasps under {root}; run `python -m flows.grasps` first")
    return pool


def make_scene_views(root, hand: Hand, library: ObjectLibrary, split: str, scene_index: int,
                     cfg: Config) -> tuple[list[SceneView], SceneTimes, dict[str, list]]:
    """Every labelled view of scene ``scene_index`` of ``split``, and the columns of its grasp trials."""
    sc = cfg.scenes
    rng = make_rng(cfg.run.seed, "scenes", split, scene_index)
    pool = scene_object_pool(root, library, split)
    t0 = time.perf_counter()
    for attempt in range(OBJECT_REDRAWS + 1):
        ids = [str(i) for i in rng.choice(pool, size=min(sc.objects_per_scene, len(pool)), replace=False)]
        records = [library.get(i) for i in ids]
        try:
            settled = settle(records, sc, rng)
            break
        except SettleError:
            if attempt == OBJECT_REDRAWS:
                raise
    t1 = time.perf_counter()
    scene_id = f"{split}-{scene_index:05d}"
    labels, trials = label_scene(root, hand, records, settled.poses, cfg, scene_id, rng)
    t2 = time.perf_counter()
    model = mujoco.MjModel.from_xml_string(scene_mjcf(records, settled.poses, sc.table_half_extent))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    # Geom -> scene object index (-1: the table or anything else).
    body_to_object = np.full(model.nbody, -1, dtype=np.int16)
    for i in range(len(records)):
        body_to_object[model.body(f"obj{i}").id] = i
    geom_to_object = body_to_object[model.geom_bodyid]
    intr = Intrinsics.from_fovy(sc.width, sc.height, sc.fovy)
    cameras = sample_camera_poses(rng, sc.num_views, sc.camera_distance, sc.camera_elevation, target=settled.target)
    objects = [(oid, settled.poses[i]) for i, oid in enumerate(ids)]
    views = []
    render_s = 0.0
    with DepthRenderer(model, intr, backend=sc.renderer, geom_groups=SEEN_GROUPS) as renderer:
        for v, cam in enumerate(cameras):
            r0 = time.perf_counter()
            depth, gid = renderer.render(data, cam)
            render_s += time.perf_counter() - r0
            depth = add_depth_noise(depth, rng, sc.depth_noise)
            pts, pix = depth_to_points(depth, intr, cam)
            keep = crop_workspace(pts, sc.workspace) & crop_region(pts, settled.centre, settled.crop_half_extent)
            pts, pix = pts[keep], pix[keep]
            if len(pts) == 0:
                raise RuntimeError(f"{scene_id} view {v}: no points in the workspace; check scenes.camera_distance "
                                   f"and scenes.workspace")
            pick = sample_points(len(pts), sc.points_per_view, rng)
            pts, pix = pts[pick], pix[pick]
            obj_index = geom_to_object[gid.reshape(-1)[pix]]
            lab = broadcast_labels(pts, obj_index, labels, sc.label_radius, sc.table_negative_rate, rng)
            views.append(SceneView(
                points=pts.astype(np.float32), graspable=lab.graspable, positions=lab.positions,
                quaternions=lab.quaternions, joints=lab.joints, object_index=obj_index.astype(np.int16),
                objects=objects, camera_pose=cam.astype(np.float64), labelled=lab.labelled, scores=lab.scores,
                view_id=f"{scene_id}-v{v}", scene_id=scene_id, view_index=v))
    t3 = time.perf_counter()
    return views, SceneTimes(drop=t1 - t0, render=render_s, label=(t2 - t1) + (t3 - t2 - render_s)), trials


def batch_scenes(split_total: int, per_batch: int, batch: int) -> range:
    """Scene indices of ``batch`` when ``split_total`` scenes are cut into batches of ``per_batch``."""
    return range(batch * per_batch, min((batch + 1) * per_batch, split_total))


def make_batch(root, hand: Hand, library: ObjectLibrary, split: str, batch: int, cfg: Config, log=print) -> dict:
    """Generate and store one batch of scenes (atomic: the batch is on disk whole or not at all).

    Returns counts for the summary: scenes, views, points, labelled points, positives per
    type, and seconds per stage.
    """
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
