"""Evaluation in MuJoCo: grasps chosen per view, executed in the settled scene, counted.

Per view of a stored split (``hgc.io.SceneStore``): a method proposes ranked grasps; each
grasp belongs to the scene object under its cloud point (the view's ``object_index``, the
simulated segmentation); the best ``per_object`` grasps of every object are executed from
the resting scene by the data stages' one execution (``SceneGraspWorld.execute``:
pre-grasp, guarded approach along the approach axis, a collision on the way fails, close,
squeeze, lift 20 cm). Success: the object rose over 20 cm and stays in the hand.

- success rate (SR) = successful attempts / attempts;
- completion rate (CR) = (view, object) pairs with a successful attempt / (view, object)
  pairs of the views' objects (an object no grasp was proposed for counts as not completed).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from hgc.grasps.grasp_set import GraspSet
from hgc.hand import Hand
from hgc.objects import ObjectLibrary
from hgc.sim.scene_grasp import SceneGraspWorld

PER_OBJECT = 2  # grasps executed per object and view (paper: top 2)


@dataclass(frozen=True)
class Attempt:
    view_id: str
    object_index: int
    object_id: str
    type: int
    score: float
    success: bool
    outcome: str
    lift: float


def pick_per_object(grasps: GraspSet, object_index: np.ndarray, per_object: int = PER_OBJECT) -> list[tuple[int, int]]:
    """(object, grasp row) pairs: the best ``per_object`` grasps of each object, in rank order.

    Args: grasps: ranked best first. object_index: (N,) int16 of the cloud (-1 = table).
    """
    owner = np.asarray(object_index)[grasps.point_indices]
    out, taken = [], {}
    for k, o in enumerate(owner.tolist()):
        if o < 0 or taken.get(o, 0) >= per_object:
            continue
        taken[o] = taken.get(o, 0) + 1
        out.append((o, k))
    return out


def evaluate_views(store, indices, hand: Hand, library: ObjectLibrary, propose: Callable, table_half_extent: float,
                   per_object: int = PER_OBJECT, log: Callable[[str], None] | None = None) -> dict:
    """Run the protocol on the store's views ``indices``.

    Args:
        propose: view -> GraspSet (ranked); the time it takes is the method's time per view.
    Returns: {"attempts": [Attempt], "pairs": (view, object) count, "propose_s": [s per view],
        "scenes": number of scenes}.
    """
    attempts: list[Attempt] = []
    propose_s, pairs, scenes = [], 0, set()
    world, world_scene = None, None  # one scene's world at a time (a scene's views are stored together)
    for n, i in enumerate(indices):
        v = store.view(int(i))
        if v.scene_id != world_scene:
            records = [library.get(oid) for oid, _ in v.objects]
            world = SceneGraspWorld(hand, records, np.stack([p for _, p in v.objects]), table_half_extent)
            world_scene = v.scene_id
        scenes.add(v.scene_id)
        pairs += len(v.objects)
        t0 = time.perf_counter()
        grasps = propose(v)
        propose_s.append(time.perf_counter() - t0)
        d = mujoco.MjData(world.model)
        poses = grasps.palm_poses()
        for o, k in pick_per_object(grasps, v.object_index, per_object):
            r = world.execute(d, poses[k], int(grasps.types[k]), o, grasps.joints[k])
            attempts.append(Attempt(v.view_id, o, v.objects[o][0], int(grasps.types[k]), float(grasps.scores[k]),
                                    bool(r.success), r.outcome, float(r.lift)))
        if log:
            done = [a for a in attempts if a.view_id == v.view_id]
            log(f"[{n + 1}/{len(indices)}] {v.view_id}: {sum(a.success for a in done)}/{len(done)} lifted")
    return {"attempts": attempts, "pairs": pairs, "propose_s": propose_s, "scenes": len(scenes)}


def summarize(method: str, result: dict, type_names: list[str]) -> dict:
    """The contract's figures (rates as fractions) plus per-type rows and outcome counts."""
    att = result["attempts"]
    ok = np.array([a.success for a in att], dtype=bool)
    done = {(a.view_id, a.object_index) for a in att if a.success}
    per_type = {}
    for c, name in enumerate(type_names):
        mine = [a for a in att if a.type == c]
        per_type[name] = {"attempts": len(mine),
                          "success_rate": float(np.mean([a.success for a in mine])) if mine else None}
    outcomes: dict[str, int] = {}
    for a in att:
        outcomes[a.outcome] = outcomes.get(a.outcome, 0) + 1
    return {
        "method": method,
        "success_rate": float(ok.mean()) if len(ok) else 0.0,
        "completion_rate": len(done) / result["pairs"] if result["pairs"] else 0.0,
        "interpenetration_cm3": None,  # not measured yet (issue 9: voxel overlap of the closed hand)
        "time_per_view_s": float(np.mean(result["propose_s"])) if result["propose_s"] else 0.0,
        "attempts": len(att),
        "objects": result["pairs"],
        "scenes": result["scenes"],
        "views": len(result["propose_s"]),
        "per_type": per_type,
        "outcomes": outcomes,
    }
