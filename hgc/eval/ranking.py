"""Ranking concrete candidates with the grasp evaluator (the selection's ranker step).

The selection (``hgc.eval.methods``): candidates (HGC-Net, the cloud sampler, or both) ->
ranker -> cloud checks -> the top ``per_object`` of every object. With the evaluator as the
ranker, the first ``per_object`` candidates of every object and source (in the source's own
order) are scored by P(lift) (``hgc.model.evaluator_scorer``) and re-ranked by it; the rest
are dropped.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial import cKDTree

from hgc.grasps.grasp_set import GraspSet


def first_per_object(grasps: GraspSet, owner: np.ndarray, per_object: int) -> np.ndarray:
    """Sorted row indices of the first ``per_object`` grasps of every object (owner >= 0)."""
    rows = [np.flatnonzero(owner == o)[:per_object] for o in np.unique(owner[owner >= 0])]
    return np.sort(np.concatenate(rows)) if rows else np.zeros(0, dtype=int)


def rank_by_evaluator(scorer, sources: list[GraspSet], points: np.ndarray, object_index: np.ndarray,
                      per_object: int, tree: cKDTree | None = None, fallback: bool = False) -> GraspSet:
    """The first ``per_object`` grasps of every object of each source, pooled, best P(lift)
    first; their ``scores`` become the evaluator's P(lift).

    Args: scorer: an ``EvaluatorScorer``. sources: ranked GraspSets of one cloud (world frame).
        points: (N, 3) float m, the cloud. object_index: (N,) int (-1 = table).
        fallback: the sources' other grasps follow the scored ones, in their sources' order,
            with score 0 (``evaluate.rank_fallback``): an object whose scored grasps all fail
            the cloud checks still gets a grasp.
    """
    object_index = np.asarray(object_index)
    kept, rest = [], []
    for g in sources:
        if len(g):
            rows = first_per_object(g, object_index[g.point_indices], per_object)
            kept.append(g.select(rows))
            others = np.setdiff1d(np.arange(len(g)), rows)
            rest.append(g.select(others[object_index[g.point_indices[others]] >= 0]))
    pool = GraspSet.concat(kept)
    if len(pool) == 0:
        return pool
    p = scorer.score(points, object_index, pool, object_index[pool.point_indices], tree=tree)
    order = np.argsort(-p, kind="stable")
    ranked = dataclasses.replace(pool.select(order), scores=p[order])
    if not fallback:
        return ranked
    tail = GraspSet.concat(rest)
    return GraspSet.concat([ranked, dataclasses.replace(tail, scores=np.zeros(len(tail)))])
