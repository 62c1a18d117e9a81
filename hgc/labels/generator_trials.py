"""HGC-Net's own candidates, executed in the training scenes: the evaluator's on-generator data.

The label stage executes candidates made from the objects' meshes and the cloud sampler;
at test time the evaluator ranks HGC-Net's decoded grasps, which it has never seen executed.
GraspGen trains its discriminator on its generator's own outputs, executed and labelled;
this stage does that for HGC-Net. Per stored view of a batch of training scenes:

1. HGC-Net proposes from the view's cloud (the evaluation's decoding, ``evaluate.min_score``
   / ``max_candidates`` / ``top_bins``), ranked by its own score (never the evaluator's:
   the data must not depend on the model it trains);
2. the cloud checks (``evaluate.pregrasp_check`` / ``sweep_check``) keep the best
   ``evaluator.generator_per_object`` passing candidates of every object;
3. each is executed in the settled scene by the evaluation's protocol (``hgc.eval.protocol``),
   simulated as cheaply as the label stage (``scenes.execution``);
4. with ``evaluator.soft_trials`` = K > 0, each is executed K more times (:func:`soft_lifts`),
   each time with the palm off by one small pose error (:data:`SOFT_POSE_ERRORS`) and the
   sliding friction of the hand and the objects drawn from :data:`SOFT_FRICTION`. Its soft
   label is the share of its 1 + K executions that lifted (Get a Grip's soft labels): a grasp
   that holds only exactly as sent, or only at friction 1, scores low.

One row per execution (``hgc.io.scene_trials.GENERATOR_TRIAL_SCHEMA``), with the pose it was
sent to in the object's frame, so that every view of the scene can see it as a sample
(``hgc.train.evaluator_data``).
"""

from __future__ import annotations

import time
from collections import defaultdict

import mujoco
import numpy as np
import pyarrow as pa

from hgc.geometry import matrix_to_quat
from hgc.grasps.perturbation import perturb_poses
from hgc.io.scene_trials import GENERATOR_TRIAL_SCHEMA
from hgc.rng import make_rng
from hgc.sim.dexgraspbench import set_friction
from hgc.sim.execution_settings import execution_settings

# The soft-label re-executions' pose errors, one per re-execution in turn (random signs and
# directions): what a calibrated arm and a single view's cloud miss a sent grasp by (a few mm
# and degrees; turns about the target's centre, as an error in the object's pose would be).
SOFT_POSE_ERRORS = (("tilt", np.deg2rad(5.0)), ("sideways", 0.005), ("inplane", np.deg2rad(5.0)), ("depth", 0.005))
# Sliding friction of the hand's and the objects' geoms, drawn uniformly per re-execution:
# rubber-like fingertips on plastic, cardboard and metal (~0.5-1.0; MuJoCo's default is 1.0).
SOFT_FRICTION = (0.5, 1.0)


def generator_method(predictor, hand, cfg):
    """HGC-Net's candidates on a view, ranked by its own score, after the evaluation's cloud
    checks up to ``evaluator.generator_per_object`` per object."""
    from hgc.eval.methods import hgc_method_from_config

    ev = cfg.evaluate.replace(candidates="hgc", ranker="score", per_object=cfg.evaluator.generator_per_object)
    return hgc_method_from_config(predictor, hand, cfg.replace(evaluate=ev))


def batch_views(store, batch: int, views_per_scene: int) -> list[int]:
    """Indices of the store's views of scene batch ``batch``: the first ``views_per_scene`` of
    each scene (0 = all of them)."""
    meta = store.metadata()
    batches = meta["batch"].to_numpy()
    view_index = meta["view_index"].to_numpy()
    keep = (batches == batch) & ((view_index < views_per_scene) if views_per_scene else True)
    return np.flatnonzero(keep).tolist()


def soft_lifts(world, d: mujoco.MjData, palm: np.ndarray, type_index: int, target: int, joints: np.ndarray,
               trials: int, rng: np.random.Generator) -> int:
    """How many of ``trials`` re-executions of one grasp lift (module docstring, step 4).

    Args: world: the scene (``SceneGraspWorld``), its friction restored on return. palm: (4, 4)
        palm -> world as sent. target: scene index of the object. joints: (20,) rad as sent.
    """
    m = world.model
    geoms = np.flatnonzero(world.idx.hand_body[m.geom_bodyid] | np.isin(m.geom_bodyid, world.object_bodies))
    built = m.geom_friction[geoms, 0].copy()
    centre = world.poses[target][:3, 3]
    lifted = 0
    try:
        for j in range(trials):
            kind, amount = SOFT_POSE_ERRORS[j % len(SOFT_POSE_ERRORS)]
            pose = perturb_poses(palm[None], centre[None], kind, amount, rng)[0]
            set_friction(m, geoms, float(rng.uniform(*SOFT_FRICTION)))
            lifted += bool(world.execute(d, pose, type_index, target, joints).success)
    finally:
        m.geom_friction[geoms, 0] = built
    return lifted


def attempts_table(attempts, store, indices, soft: dict | None = None) -> pa.Table:
    """``GENERATOR_TRIAL_SCHEMA`` rows of executed attempts (``hgc.eval.protocol.Attempt``), each
    with its rank among its object's attempts in its view; ``soft``: attempt position ->
    (re-executions, lifted) from :func:`soft_lifts`."""
    scene_of = {store.view(int(i)).view_id: store.view(int(i)).scene_id for i in indices}
    rows, rank = [], {}
    for n, a in enumerate(attempts):
        if a.object_index < 0:
            continue
        trials, lifted = (soft or {}).get(n, (0, 0))
        key = (a.view_id, a.object_index)
        rank[key] = rank.get(key, -1) + 1
        aim = np.linalg.inv(a.object_pose) @ a.palm_pose  # palm -> object at rest
        rows.append({"scene_id": scene_of[a.view_id], "view_id": a.view_id, "object_index": a.object_index,
                     "object_id": a.object_id, "type": a.type, "rank": rank[key], "score": a.score,
                     "aim_position": aim[:3, 3].tolist(), "aim_quaternion": matrix_to_quat(aim[:3, :3]).tolist(),
                     "joints": np.asarray(a.joints, dtype=float).tolist(), "success": a.success,
                     "outcome": a.outcome, "lift": a.lift, "soft_trials": trials, "soft_lifted": lifted})
    return pa.Table.from_pylist(rows, schema=GENERATOR_TRIAL_SCHEMA)


def execute_generator_batch(store, batch: int, hand, library, propose, cfg, log=None) -> tuple[pa.Table, dict]:
    """Execute ``propose``'s candidates (:func:`generator_method`) on the views of one batch of
    training scenes; returns the rows and the batch's figures."""
    from hgc.eval.protocol import evaluate_views

    ec = cfg.evaluator
    indices = batch_views(store, batch, ec.generator_views)
    t0 = time.perf_counter()
    result = evaluate_views(store, indices, hand, library, propose, cfg.scenes.table_half_extent,
                            per_object=ec.generator_per_object, mode="approach", log=log,
                            settings=execution_settings(cfg.scenes.execution))
    soft = soft_labels(store, indices, result["attempts"], hand, library, cfg) if ec.soft_trials else None
    table = attempts_table(result["attempts"], store, indices, soft)
    lifted = table["success"].to_numpy(zero_copy_only=False)
    soft_n = int(np.sum(table["soft_trials"].to_numpy()))
    return table, {"batch": batch, "views": len(indices), "executions": len(table) + soft_n,
                   "candidates": len(table), "lifted": int(lifted.sum()), "soft_executions": soft_n,
                   "soft_lifted": int(np.sum(table["soft_lifted"].to_numpy())),
                   "propose_s": float(np.sum(result["propose_s"])), "seconds": time.perf_counter() - t0}


def soft_labels(store, indices, attempts, hand, library, cfg) -> dict[int, tuple[int, int]]:
    """attempt position -> (``evaluator.soft_trials``, lifted) for every attempt on an object, each
    scene's re-executions drawn from ``make_rng(run.seed, "soft", scene_id)``."""
    from hgc.sim.scene_grasp import SceneGraspWorld

    trials = cfg.evaluator.soft_trials
    views = {}
    for i in indices:
        v = store.view(int(i))
        views[v.view_id] = v
    by_scene = defaultdict(list)
    for n, a in enumerate(attempts):
        if a.object_index >= 0:
            by_scene[views[a.view_id].scene_id].append(n)
    out = {}
    for scene_id, rows in by_scene.items():
        v = views[attempts[rows[0]].view_id]
        world = SceneGraspWorld(hand, [library.get(o) for o, _ in v.objects], np.stack([p for _, p in v.objects]),
                                cfg.scenes.table_half_extent, settings=execution_settings(cfg.scenes.execution))
        d, rng = mujoco.MjData(world.model), make_rng(cfg.run.seed, "soft", scene_id)
        for n in rows:
            a = attempts[n]
            out[n] = (trials, soft_lifts(world, d, a.palm_pose, a.type, a.object_index, a.joints, trials, rng))
    return out


def run_generator_batch(data_dir: str, batch: int, cfg, checkpoint: str | None = None) -> dict:
    """One unit of ``flows.generator_trials``: execute HGC-Net's candidates (``checkpoint``, None =
    the shipped model) on train batch ``batch`` and store them (``write_generator_trials``)."""
    import torch

    from hgc.eval.methods import evaluation_predictor
    from hgc.hand import load_hand
    from hgc.io import SceneStore
    from hgc.io.scene_trials import write_generator_trials
    from hgc.objects import ObjectLibrary

    torch.set_num_threads(1)  # one core per unit: the units are the parallelism
    hand = load_hand(cfg.hand.name)
    store = SceneStore(data_dir, "train")
    propose = generator_method(evaluation_predictor(checkpoint, cfg.evaluate, cfg.train.device), hand, cfg)
    table, figures = execute_generator_batch(store, batch, hand, ObjectLibrary(data_dir), propose, cfg)
    write_generator_trials(data_dir, "train", batch, table)
    return figures
