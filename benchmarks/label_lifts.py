"""Lift rate of stored scene labels: labelled grasps executed in their own scene in MuJoCo.

    python benchmarks/label_lifts.py [--data-dir data] [--config conf/default.yaml] [--views 20] [--per-view 10]

For each of the first --views stored views, up to --per-view distinct labelled grasps
(point, type) are executed in the settled scene (``hgc.sim.scene_grasp``: open hand at the
pose, close to the labelled joints, squeeze, lift 25 cm; success = the object rose > 20 cm).
Ends with one line of JSON.
"""

from __future__ import annotations

import argparse
import json
import time

import mujoco
import numpy as np

from hgc.config import load_config
from hgc.geometry import make_pose, quat_to_matrix
from hgc.hand import load_hand
from hgc.io.scenes import SceneStore
from hgc.objects import ObjectLibrary
from hgc.sim.scene_grasp import SceneGraspWorld


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data-dir", default="data")
    p.add_argument("--config", default="conf/default.yaml")
    p.add_argument("--views", type=int, default=20)
    p.add_argument("--per-view", type=int, default=10)
    args = p.parse_args()
    cfg = load_config(args.config)
    hand, lib = load_hand(cfg.hand.name), ObjectLibrary(args.data_dir)
    store = SceneStore(args.data_dir, split="train")
    rng = np.random.default_rng(0)
    wins, per_type = [], {k: [] for k in range(5)}
    t0 = time.perf_counter()
    for i in range(min(args.views, store.num_views)):
        v = store.view(i)
        points, types = np.nonzero(v.graspable)
        if len(points) == 0:
            continue
        # One execution per distinct labelled grasp (many cloud points share a grasp).
        keys = {}
        for n, c in zip(points, types, strict=True):
            keys.setdefault((tuple(np.round(v.positions[n, c], 5)), int(c)), (n, c))
        chosen = list(keys.values())
        chosen = [chosen[j] for j in rng.permutation(len(chosen))[: args.per_view]]
        records = [lib.get(oid) for oid, _ in v.objects]
        world = SceneGraspWorld(hand, records, np.stack([T for _, T in v.objects]), cfg.scenes.table_half_extent)
        d = mujoco.MjData(world.model)
        for n, c in chosen:
            P = make_pose(quat_to_matrix(v.quaternions[n, c]), v.positions[n, c])
            ok = world.execute(d, P, int(c), int(v.object_index[n]), v.joints[n, c]).success
            wins.append(ok)
            per_type[int(c)].append(ok)
        print(f"{v.view_id}: {sum(wins[-len(chosen):])}/{len(chosen)} lifted")
    figures = {"lift_rate": round(float(np.mean(wins)), 3) if wins else None, "executions": len(wins),
               "lift_rate_per_type": [round(float(np.mean(x)), 3) if x else None for x in per_type.values()],
               "executions_per_type": [len(x) for x in per_type.values()],
               "seconds": round(time.perf_counter() - t0, 1)}
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
