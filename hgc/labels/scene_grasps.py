"""Object grasps moved into a settled scene and checked for collision with the rest of it.

For each scene object, its successful single-object grasps (``hgc.io.read_object_grasps``)
are moved into the world by the object's pose. A grasp is kept when the hand touches
neither the table nor any *other* object in two configurations:

- the type's **initial preset** at the grasp pose (the hand must be able to get there
  open: execution starts from it), and
- the **recorded joints** after closing (the grasp itself).

Contact with the grasped object is expected in the second and is not checked (the MuJoCo
trial already accepted it). The approach path to the pose is not checked (as in the paper).

Per (surface point, type) only the best collision-free grasp is kept, by the documented
rule :func:`grasp_score`: the most stable trial (least slip and turn under the shake).
"""

from __future__ import annotations

from dataclasses import dataclass

import fcl
import numpy as np

from hgc.geometry import make_pose, matrix_to_quat, quat_to_matrix
from hgc.hand import Hand
from hgc.hand.collision import make_manager
from hgc.io.grasps import read_object_grasps
from hgc.objects.collision import fcl_objects
from hgc.sim.drop import TABLE_THICKNESS
from hgc.sim.grasp_trial import KEEP_SLIP, KEEP_TURN

NUM_TYPES = 5


@dataclass(frozen=True)
class ObjectLabels:
    """Label points of one scene object, world frame.

    points: (P, 3) float m, the object's grasp-sampling surface points.
    graspable: (P, 5) bool. position: (P, 5, 3) m, quaternion: (P, 5, 4) [w, x, y, z] palm
    pose; joints: (P, 5, 20) rad; score: (P, 5) in (0, 1]; NaN where not graspable.
    checked / kept: number of grasps tested with FCL / found collision-free.
    """

    points: np.ndarray
    graspable: np.ndarray
    position: np.ndarray
    quaternion: np.ndarray
    joints: np.ndarray
    score: np.ndarray
    checked: int
    kept: int


def grasp_score(displacement: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Stability score of successful trials: 1 - max(slip / KEEP_SLIP, turn / KEEP_TURN), in [0, 1]."""
    return 1.0 - np.maximum(np.asarray(displacement) / KEEP_SLIP, np.asarray(rotation) / KEEP_TURN)


def table_fcl(table_half_extent: float) -> fcl.CollisionObject:
    """The table box (top at z = 0) as an FCL object."""
    box = fcl.Box(2 * table_half_extent, 2 * table_half_extent, TABLE_THICKNESS)
    return fcl.CollisionObject(box, fcl.Transform(np.eye(3), np.array([0.0, 0.0, -TABLE_THICKNESS / 2])))


def _surface_points(table) -> tuple[np.ndarray, np.ndarray]:
    """Unique (point_id, point) pairs of an object's grasp table (object frame)."""
    pid = np.asarray(table["point_id"].to_numpy())
    pts = np.asarray(table["point"].to_pylist(), dtype=float).reshape(-1, 3)
    ids, first = np.unique(pid, return_index=True)
    return ids, pts[first]


def label_object(root, hand: Hand, object_id: str, pose: np.ndarray,
                 obstacles: list[fcl.CollisionObject]) -> ObjectLabels:
    """Best collision-free grasp per (surface point, type) of one object at ``pose`` (4, 4)."""
    t = read_object_grasps(root, object_id)
    point_ids, local_points = _surface_points(t)
    P = len(point_ids)
    out_g = np.zeros((P, NUM_TYPES), dtype=bool)
    out_p = np.full((P, NUM_TYPES, 3), np.nan)
    out_q = np.full((P, NUM_TYPES, 4), np.nan)
    out_j = np.full((P, NUM_TYPES, 20), np.nan)
    out_s = np.full((P, NUM_TYPES), np.nan)
    world_points = local_points @ pose[:3, :3].T + pose[:3, 3]
    ok = np.asarray(t["success"].to_numpy(zero_copy_only=False))
    checked = kept = 0
    if ok.any():
        sel = np.flatnonzero(ok)
        pid = np.asarray(t["point_id"].to_numpy())[sel]
        typ = np.asarray(t["type"].to_numpy())[sel].astype(int)
        score = grasp_score(t["displacement"].to_numpy()[sel], t["rotation"].to_numpy()[sel])
        pos = np.asarray(t["position"].to_pylist(), dtype=float)[sel]
        quat = np.asarray(t["quaternion"].to_pylist(), dtype=float)[sel]
        joints = np.asarray(t["joints"].to_pylist(), dtype=float)[sel]
        palm = pose[None] @ make_pose(quat_to_matrix(quat), pos)  # (K, 4, 4) palm -> world
        row = np.searchsorted(point_ids, pid)
        init = hand.init_joints(typ)
        # Candidates in order: by (point, type), best score first; the first free one wins.
        order = np.lexsort((-score, typ, row))
        manager = make_manager(obstacles)
        collider = hand.collider()
        done = np.zeros((P, NUM_TYPES), dtype=bool)
        for k in order:
            r, c = row[k], typ[k]
            if done[r, c]:
                continue
            checked += 1
            free = True
            for q in (init[k], joints[k]):
                collider.set_configuration(palm[k], q)
                if collider.hits(manager):
                    free = False
                    break
            if not free:
                continue
            kept += 1
            done[r, c] = True
            out_g[r, c] = True
            out_p[r, c] = palm[k, :3, 3]
            out_q[r, c] = matrix_to_quat(palm[k, :3, :3])
            out_j[r, c] = joints[k]
            out_s[r, c] = score[k]
    return ObjectLabels(world_points, out_g, out_p, out_q, out_j, out_s, checked, kept)


def label_scene(root, hand: Hand, records: list, poses: np.ndarray, table_half_extent: float) -> list[ObjectLabels]:
    """Labels of every object of a settled scene (records and poses in scene order)."""
    parts = [fcl_objects(rec, T) for rec, T in zip(records, poses, strict=True)]
    table = table_fcl(table_half_extent)
    out = []
    for i, rec in enumerate(records):
        obstacles = [table] + [o for j, objs in enumerate(parts) if j != i for o in objs]
        out.append(label_object(root, hand, rec.object_id, poses[i], obstacles))
    return out
