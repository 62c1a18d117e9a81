"""HGC-Net's grasp proposer (network, cloud checks, evaluator, refinement), the cloud sampler, and
the predictor, evaluator and segmenter they are built from.

Each is a function view -> :class:`hgc.grasps.grasp_set.GraspSet`, ranked best first.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial import cKDTree

from hgc.grasps.grasp_set import GraspSet
from hgc.grasps.perturbation import perturb_grasps
from hgc.hand import Hand
from hgc.rng import make_rng
from hgc.selection.cloud_check import pregrasp_free, sweep_free
from hgc.selection.cloud_sampler import sample_cloud_grasps
from hgc.selection.ranking import rank_by_evaluator
from hgc.selection.refinement import Refinement, refine_by_evaluator
from hgc.selection.top_k import pick_per_object


def check_per_object(hand: Hand, grasps: GraspSet, points: np.ndarray, object_index: np.ndarray,
                     per_object: int, clearance: float, sweep: bool = False,
                     sweep_clearance: float = 0.0) -> tuple[list[tuple[int, int]], dict[int, str]]:
    """The cloud checks of :func:`checked_per_object`, with what they found: ((object, row) of
    the best ``per_object`` passing grasps of every object, in rank order; row -> the check
    it failed, "pregrasp" or "sweep", for every grasp checked and refused).

    Args: as :func:`checked_per_object`.
    """
    tree = cKDTree(points)
    failed: dict[int, str] = {}

    def accept(k: int) -> bool:
        one = grasps.select(np.array([k]))
        if not pregrasp_free(hand, one, points, clearance, tree=tree)[0]:
            failed[k] = "pregrasp"
        elif sweep and not sweep_free(hand, one, points, object_index, sweep_clearance, tree=tree)[0]:
            failed[k] = "sweep"
        return k not in failed

    return pick_per_object(grasps, object_index, per_object, accept), failed


def checked_per_object(hand: Hand, grasps: GraspSet, points: np.ndarray, object_index: np.ndarray,
                       per_object: int, clearance: float, sweep: bool = False,
                       sweep_clearance: float = 0.0) -> GraspSet:
    """``grasps`` without those that fail the pre-grasp check (``pregrasp_free``) and, with
    ``sweep``, the check of the way in and the closed hand (``sweep_free``), checked lazily.

    Grasps are checked in rank order, object by object, only until ``per_object`` of an
    object passed (``pick_per_object``'s ``accept``): the ones after that are never executed
    (``hgc.eval.protocol`` executes the best ``per_object`` per object), so they are kept
    unchecked. What the protocol then executes is the same as after checking every grasp,
    at a fraction of the time.

    Args: points: (N, 3) the cloud. object_index: (N,) int (-1 = table: never executed, not checked).
    """
    _, failed = check_per_object(hand, grasps, points, object_index, per_object, clearance, sweep, sweep_clearance)
    keep = np.ones(len(grasps), dtype=bool)
    keep[list(failed)] = False
    return grasps.select(np.flatnonzero(keep))


def hgc_method(predictor, hand: Hand | None = None, clearance: float = 0.0, joint_head: bool = True,
               per_object: int = 2, sweep: bool = False, sweep_clearance: float = 0.0, depth_offset: float = 0.0,
               type_weights=None, sampler=None, use_network: bool = True, scorer=None, rank_per_object: int = 48,
               rank_fallback: bool = False, type_bias=None, refine=None):
    """HGC-Net on the view's cloud (``GraspPredictor.predict``), optionally pooled with other
    candidates and re-ranked by the grasp evaluator.

    Args:
        hand: given, grasps whose open hand at the pre-grasp pose holds cloud points are
            dropped (``hgc.selection.cloud_check.pregrasp_free``, ``evaluate.pregrasp_check``),
            checked lazily up to ``per_object`` passing grasps per object (:func:`checked_per_object`).
        clearance: m around the hand's geoms for that check.
        sweep: also drop grasps whose hand on its way in, or closed at the grasp pose, holds
            points of the table or other objects (``sweep_free``, ``evaluate.sweep_check``),
            with ``sweep_clearance`` m around the hand's geoms (< 0 shrinks them).
        depth_offset: m every grasp is moved along its approach (> 0 deeper) before the checks
            (``evaluate.depth_offset``).
        type_weights: (5,) factors on the scores per type, the grasps re-ranked by the product
            (``evaluate.type_weights``); None or all ones = the network's ranking (NMS leaves
            the grasps sorted by score, and the re-ranking sort is stable).
        joint_head: False = the network's joints are ignored and the hand closes toward the
            type's final preset (what a model without a joint head decodes to).
        sampler: view -> GraspSet, more candidates (:func:`cloud_sampler`; ``evaluate.candidates``
            sampler / both); use_network: False = the sampler's candidates alone.
        scorer: an ``EvaluatorScorer``: the first ``rank_per_object`` candidates of every object
            and source are re-ranked by its P(lift) (``hgc.selection.ranking``, ``evaluate.ranker``);
            None = the sources' own scores, pooled. rank_fallback: the unscored rest follows them.
            type_bias: (5,) log-odds added per type to its P(lift) (``evaluate.type_bias``).
        refine: a ``hgc.selection.refinement.Refinement``: with a scorer, the best ranked grasps of
            every object are refined by a local search on its P(lift) before the checks, drawn
            from ``make_rng(0, "refine", view_id)``; None = no refinement.
    """
    final = predictor.codec.joint_final if predictor is not None else None

    def network(view) -> GraspSet:
        grasps = predictor.predict(view.points)
        if not joint_head:
            grasps = dataclasses.replace(grasps, joints=final[grasps.types].copy())
        if depth_offset:
            grasps = perturb_grasps(grasps, view.points, "depth", depth_offset, np.random.default_rng(0))
        if type_weights is not None and len(grasps):
            scores = grasps.scores * np.asarray(type_weights, dtype=float)[grasps.types]
            order = np.argsort(-scores, kind="stable")
            grasps = dataclasses.replace(grasps.select(order), scores=scores[order])
        return grasps

    def propose(view) -> GraspSet:
        sources = ([network(view)] if use_network else []) + ([sampler(view)] if sampler is not None else [])
        if scorer is not None:
            grasps = rank_by_evaluator(scorer, sources, view.points.astype(float), view.object_index,
                                       rank_per_object, fallback=rank_fallback, type_bias=type_bias)
            if refine is not None:
                grasps = refine_by_evaluator(scorer, grasps, view.points.astype(float), view.object_index, refine.top,
                                             refine.samples, refine.shift, refine.turn,
                                             make_rng(0, "refine", view.view_id), refine.inplane)
        elif len(sources) == 1:
            grasps = sources[0]
        else:
            pooled = GraspSet.concat(sources)
            grasps = pooled.select(np.argsort(-pooled.scores, kind="stable"))
        if hand is None:
            return grasps
        return checked_per_object(hand, grasps, view.points.astype(float), view.object_index, per_object, clearance,
                                  sweep, sweep_clearance)
    return propose


def hgc_method_from_config(predictor, hand: Hand, cfg, scorer=None, checked: bool = True):
    """:func:`hgc_method` with the selection settings of a config's ``evaluate`` section
    (what ``flows.evaluate`` and training's MuJoCo validation both send): its candidate
    source (the sampler in the ``grasps`` section's depths and types and ``scenes.max_approach_tilt``,
    drawn from ``run.seed``) and ranker (``scorer``: the loaded evaluator, needed when
    ``evaluate.ranker`` is evaluator). ``checked`` False: the ranked candidates before the cloud
    checks (the caller checks them: :func:`check_per_object`, as ``flows.predict`` does)."""
    ev = cfg.evaluate
    if ev.ranker == "evaluator" and scorer is None:
        raise ValueError("evaluate.ranker=evaluator needs the grasp evaluator: pass its scorer "
                         "(flows.evaluate loads evaluate.evaluator_checkpoint)")
    sampler = None
    if ev.candidates in ("sampler", "both"):
        sampler = cloud_sampler(hand, ev.sampler_per_object, cfg.grasps.depths, cfg.grasps.types,
                                cfg.scenes.max_approach_tilt, cfg.run.seed)
    return hgc_method(predictor, hand if ev.pregrasp_check and checked else None, ev.pregrasp_clearance, ev.joint_head,
                      ev.per_object, ev.sweep_check, ev.sweep_clearance, ev.depth_offset, ev.type_weights,
                      sampler=sampler, use_network=ev.candidates != "sampler",
                      scorer=scorer if ev.ranker == "evaluator" else None, rank_per_object=ev.rank_per_object,
                      rank_fallback=ev.rank_fallback, type_bias=ev.type_bias, refine=Refinement.from_config(ev))


def evaluation_predictor(checkpoint, ev, device: str = "cpu"):
    """HGC-Net of ``checkpoint`` (None = the shipped one) with the evaluation's decoding
    (``evaluate.min_score`` / ``max_candidates`` / ``top_bins``); None when ``evaluate.candidates``
    is sampler (the network proposes nothing)."""
    if ev.candidates == "sampler":
        return None
    from hgc.model import GraspPredictor

    return GraspPredictor.from_checkpoint(checkpoint, device=device, min_score=ev.min_score,
                                          max_candidates=ev.max_candidates, top_bins=ev.top_bins)


def evaluation_scorer(ev, device: str = "cpu"):
    """The grasp evaluator of ``evaluate.evaluator_checkpoint`` ("" = the shipped one) when
    ``evaluate.ranker`` is evaluator, else None."""
    if ev.ranker != "evaluator":
        return None
    from hgc.model.evaluator_scorer import EvaluatorScorer

    return EvaluatorScorer.from_checkpoint(ev.evaluator_checkpoint or None, device=device)


def cluster_segmenter(ev, seed: int = 0):
    """``points -> clusters``: ``hgc.perception.segmentation.segment_objects`` with the ``evaluate``
    section's ``table_distance`` / ``cluster_radius`` / ``cluster_split``, seeded by ``seed``."""
    from hgc.perception.segmentation import segment_objects

    return lambda points: segment_objects(points, ev.table_distance, ev.cluster_radius, seed=seed,
                                          split=ev.cluster_split)


def view_segmenter(ev, seed: int = 0):
    """:func:`cluster_segmenter` when ``evaluate.segmentation`` is clusters, else None (the views'
    stored segmentation)."""
    return cluster_segmenter(ev, seed) if ev.segmentation == "clusters" else None


def cloud_sampler(hand: Hand, per_object: int, depths, types, max_tilt_deg: float, seed: int):
    """view -> the cloud sampler's candidates (``hgc.selection.cloud_sampler``), drawn from
    ``make_rng(seed, "cloud-sampler", view_id)``: the same view always gets the same ones."""
    def propose(view) -> GraspSet:
        return sample_cloud_grasps(hand, view.points, view.object_index, view.camera_pose[:3, 3], per_object,
                                   depths, types, max_tilt_deg, make_rng(seed, "cloud-sampler", view.view_id))
    return propose
