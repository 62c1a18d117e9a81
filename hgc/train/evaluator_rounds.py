"""Rounds on the evaluator's own mistakes: run the selection on training scenes, execute, learn.

One round (``evaluator.rounds`` of them after the first training):

1. On ``evaluator.round_scenes`` training scenes (taken in turn, validation scenes never),
   the current selection (candidates -> evaluator -> cloud checks -> top ``selection.per_object``
   per object) proposes grasps from each view's cloud; they are executed in MuJoCo by the
   evaluation's protocol. These are the grasps the evaluator believed in: its mistakes.
2. Exploration: ``evaluator.explore_per_object`` more grasps per object and view from the
   cloud sampler in random order (after the same checks): outcomes of grasps it would not pick.
3. Every execution becomes a sample seen from the view it was proposed in (``grasp_samples``),
   added to the training samples; the evaluator is trained again from scratch on all of them.

The simulator judges only what the cloud-only selection sent; it never picks a grasp.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from hgc.eval.protocol import score_views
from hgc.selection.proposals import propose_views
from hgc.train.evaluator_data import ExecutionSamples, grasp_samples


def round_scene_views(store, train_indices: list[int], round_index: int, scenes_per_round: int) -> list[int]:
    """The views of round ``round_index``'s scenes (1-based): the train scenes in scene-id order, in turn."""
    ids = store.metadata()["scene_id"].to_pylist()
    scenes = sorted({ids[i] for i in train_indices})
    start = ((round_index - 1) * scenes_per_round) % max(len(scenes), 1)
    chosen = {scenes[(start + k) % len(scenes)] for k in range(min(scenes_per_round, len(scenes)))}
    return [i for i in train_indices if ids[i] in chosen]


def attempts_to_samples(store, indices: list[int], attempts, num_points: int, seed: int) -> ExecutionSamples | None:
    """The samples of executed attempts (``hgc.eval.protocol.Attempt``), each seen from its own view."""
    by_view = defaultdict(list)
    for a in attempts:
        by_view[a.view_id].append(a)
    parts = []
    for i in indices:
        view = store.view(int(i))
        mine = by_view.get(view.view_id)
        if not mine:
            continue
        parts.append(grasp_samples(view, np.stack([a.palm_pose for a in mine]),
                                   np.array([a.object_index for a in mine]), np.array([a.type for a in mine]),
                                   np.array([a.success for a in mine]), np.array([a.outcome for a in mine]),
                                   num_points, np.random.default_rng((seed, int(i)))))
    return ExecutionSamples.concat(parts) if parts else None


def run_round(store, indices: list[int], hand, library, select, explore, cfg, seed: int,
              log=None, crop_factor: int = 1) -> tuple[ExecutionSamples | None, dict]:
    """Execute the selection's picks (``select``: view -> ranked GraspSet) and the exploration's
    (``explore``) on the views ``indices``; returns their samples (crops of ``crop_factor`` x
    ``evaluator.num_points`` points, as the training set's) and the round's figures."""
    ev = cfg.evaluate
    picked = score_views(store, propose_views(store, indices, select, cfg.selection.per_object), hand, library,
                         cfg.scenes.table_half_extent, mode=ev.mode, friction=ev.friction, log=log).attempts
    explored = score_views(store, propose_views(store, indices, explore, cfg.evaluator.explore_per_object), hand,
                           library, cfg.scenes.table_half_extent, mode=ev.mode,
                           friction=ev.friction).attempts if cfg.evaluator.explore_per_object else []
    samples = attempts_to_samples(store, indices, picked + explored, cfg.evaluator.num_points * crop_factor, seed)
    figures = {"picked": len(picked), "picked_lifted": int(sum(a.success for a in picked)),
               "explored": len(explored), "explored_lifted": int(sum(a.success for a in explored)),
               "views": len(indices)}
    return samples, figures
