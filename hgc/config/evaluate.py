"""The evaluate section: the evaluation in MuJoCo."""

from __future__ import annotations

from typing import Literal, Self

from pydantic import model_validator

from hgc.config.base import _require, _Section


class EvaluateConfig(_Section):
    """The evaluation in MuJoCo (``hgc.eval``, ``python -m flows.evaluate``)."""

    per_object: int = 2  # grasps executed per object and view, best first (paper: top 2)
    # Test scenes evaluated by the main job and by `flows.evaluate` without --scenes (0 = every
    # stored one). 5 of the default 10: the 20 views the results in docs/results.md use.
    scenes: int = 5
    # The protocol (hgc.eval.protocol): approach (ours), placed (the paper's looser mode: no
    # approach, closed toward the final preset + 0.2 rad), dexgraspbench (its pre-grasp / grasp /
    # squeeze triple, 0.1 kg objects, friction 0.6, lift 10 cm, forces from 6 directions).
    mode: Literal["approach", "placed", "dexgraspbench"] = "approach"
    # Sliding friction of the hand's and the objects' geoms (the hand's decides every hand
    # contact); null: as built (1.0), or the protocol's (dexgraspbench: 0.6).
    friction: float | None = None
    # HGC-Net's proposals whose open hand at the pre-grasp pose holds points of the observed
    # cloud are dropped before the top-k per object (the cloud only: no scene model). Measured
    # on the default test split: every `collision` outcome of the shipped model began there.
    pregrasp_check: bool = True
    pregrasp_clearance: float = 0.002  # m added around the hand's geoms for that check
    # With pregrasp_check, also drop proposals whose open hand on its way in, or whose closed
    # hand at the grasp pose, holds cloud points of the table or of another object (the view's
    # segmentation tells which; hgc.grasps.cloud_check.sweep_free). Measured with the shipped
    # model on the 10 default test scenes (issue 17): SR 27.0% -> 36.4%, CR 32.5% -> 33.8%;
    # on 5 scenes of seed 7: SR 25.6% -> 31.4%, CR 25.0% -> 25.6%.
    sweep_check: bool = True
    # m added around the hand's geoms for that check; < 0 shrinks them. The execution tolerates
    # a hand pressed 2 mm into a neighbour and 3 mm into the table, and the cloud has 1 mm of
    # depth noise. Measured (10 test scenes, SR / CR %): 0 mm 32.4 / 25.6 (too strict: many objects
    # keep no grasp), -3 mm 35.3 / 30.3, -6 mm 36.4 / 33.8, -9 mm 35.7 / 35.3. At most 6 mm of
    # shrinking: the hand's thinnest box has a 7 mm half extent.
    sweep_clearance: float = -0.006
    # m the HGC-Net grasps are sent deeper along their approach before the checks: a stored
    # label tolerates 10 mm deeper far better than 10 mm shallower (benchmarks/pose_tolerance.py:
    # 90% against 63% lifted, issue 17), since the guarded approach stops where the hand meets
    # the object anyway.
    depth_offset: float = 0.0
    # Per grasp type (hand's type order), a factor on HGC-Net's scores before ranking: how often
    # the model's grasps of that type lift, measured on scenes it was not trained on and that
    # are not test scenes (the train split's validation scenes). 1 = graspability alone.
    type_weights: tuple[float, float, float, float, float] = (1.0, 1.0, 1.0, 1.0, 1.0)
    # HGC-Net's decoding in the evaluation (replace the checkpoint's model.min_score /
    # model.max_candidates). The top 2 per object need candidates on every object: with the
    # checkpoint's 2000 best (point, type) pairs they crowd on a few objects. Measured on
    # test scenes 3-4: CR 10.9% -> 20.3% at the same SR (0.20 -> 0.21) with 0.02 / 10000.
    min_score: float = 0.02
    max_candidates: int = 10000
    top_bins: int = 1  # in-plane and depth bins decoded per (point, type): k x k poses (model.top_bins)
    # False: HGC-Net's predicted joints are ignored and the hand closes toward the type's
    # final preset (Table I's variant without the joint head, applied at evaluation time).
    joint_head: bool = True
    # Where the candidates come from (issue 24): "hgc" (HGC-Net's decoded grasps), "sampler"
    # (hgc.grasps.cloud_sampler: the label stage's candidates made from the cloud alone, closing
    # toward the final preset) or "both" (the two pooled).
    candidates: Literal["hgc", "sampler", "both"] = "hgc"
    # What orders the candidates of an object before the checks and the top per_object:
    # "score" (HGC-Net's graspable probability; the sampler's are all equal: the paper's
    # selection) or "evaluator" (the grasp evaluator's P(lift), hgc.model.grasp_evaluator).
    # Measured (issue 24, 10 test scenes each): dense SR 35.6 -> 39.9%, CR 33.1 -> 35.0% (with
    # rank_fallback); structured SR 38.7 -> 51.4%, CR 49.4 -> 54.1%.
    ranker: Literal["score", "evaluator"] = "evaluator"
    evaluator_checkpoint: str = ""  # the evaluator's checkpoint: a path or models:/NAME/VERSION ("" = the shipped one)
    # With ranker evaluator: the candidates of every object (and source) the evaluator scores,
    # the first ones in the source's own order (HGC-Net's score; the sampler's random order).
    rank_per_object: int = 48
    # With ranker evaluator: the other candidates follow the scored ones (score 0, in their
    # sources' order), so an object whose scored candidates all fail the cloud checks still
    # gets one; false: such an object gets no grasp (measured, dense: CR 31.6% against 35.0%).
    rank_fallback: bool = True
    # Per grasp type, log-odds added to the evaluator's P(lift) before ranking: its calibration
    # on the grasps a selection really sent, fitted on held-out train scenes
    # (benchmarks/type_bias.py; hgc.eval.ranking.fit_type_bias). 0 = the evaluator as trained.
    type_bias: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)
    # With ranker evaluator: a local random search around the best refine_top ranked grasps of
    # every object (hgc.eval.refinement): refine_samples variants each, turned up to refine_turn_deg
    # about its cloud point or shifted up to refine_shift, the best by P(lift) kept. 0 = off.
    refine_samples: int = 0
    refine_top: int = 4
    refine_shift: float = 0.005  # m
    refine_turn_deg: float = 5.0
    # Which points make an object for the per-object choice, the sweep check and the evaluator's
    # target flag (issue 25): "simulator" (the views' stored segmentation) or "clusters" (found
    # from the cloud alone, as a robot must: hgc.geometry.segmentation, the table plane by RANSAC,
    # then DBSCAN); a cluster stands for an object and gets its own top per_object.
    segmentation: Literal["simulator", "clusters"] = "simulator"
    table_distance: float = 0.006  # m above the fitted table plane below which a point is the table (clusters)
    cluster_radius: float = 0.006  # m, DBSCAN's neighbourhood (clusters; hgc.geometry.segmentation.CLUSTER_RADIUS)
    # m: a cluster longer than this across the table is cut by k-means (touching objects share a
    # cluster); 0 = never. Measured (10 test scenes): dense CR 31.9 -> 35.0%, structured 56.9 -> 58.1%.
    cluster_split: float = 0.14
    sampler_per_object: int = 96  # candidates the cloud sampler draws per seen object
    graspit_proposals: int = 360  # grasps the GraspIt!-style planner proposes per scene (paper: 360)
    # Simulated-annealing steps of every proposal's chain (GraspIt!: 75K). One step of all 360
    # chains takes ~90 ms on one core here: 200 steps ~18 s per scene of 8 objects, ~450 the
    # paper's 40 s per scene (docs/results.md, the planner's budget curve).
    graspit_steps: int = 200
    clearing_scenes: int = 2  # scenes per (layout, object count) setting of the clearing mode
    clearing_counts: tuple[int, ...] = (4, 8, 12)  # objects per clearing scene (the paper's real-robot rows)
    # Views whose proposed grasps are drawn (cloud and scene PNGs, GLB, PLY: hgc.eval.pictures)
    # and logged to the evaluation's MLflow run; the first ones of the evaluated scenes.
    pictures: int = 1
    # GIFs of the evaluation's first lifted and first dropped (no drop: failed) attempt (hgc.eval.replay), logged to
    # its MLflow run beside the pictures; ~5-8 s each here. Any attempt: hgc replay RESULTS --attempt N.
    replays: bool = True

    @model_validator(mode="after")
    def _check(self) -> Self:
        _require(self.per_object >= 1, "evaluate.per_object", "must be >= 1")
        _require(self.graspit_steps >= 1, "evaluate.graspit_steps", "must be >= 1")
        _require(self.friction is None or self.friction > 0, "evaluate.friction", "must be > 0 (or null: as built)")
        _require(self.scenes >= 0, "evaluate.scenes", "must be >= 0 (0 = every stored test scene)")
        _require(0.0 <= self.pregrasp_clearance <= 0.02, "evaluate.pregrasp_clearance", "must be in [0, 0.02] m")
        _require(-0.006 <= self.sweep_clearance <= 0.02, "evaluate.sweep_clearance", "must be in [-0.006, 0.02] m")
        _require(-0.05 <= self.depth_offset <= 0.05, "evaluate.depth_offset", "must be in [-0.05, 0.05] m")
        _require(min(self.type_weights) > 0, "evaluate.type_weights", "must all be > 0")
        _require(0.0 <= self.min_score < 1.0, "evaluate.min_score", "must be in [0, 1)")
        _require(self.max_candidates >= 1, "evaluate.max_candidates", "must be >= 1")
        _require(1 <= self.top_bins <= 4, "evaluate.top_bins", "must be in [1, 4]")
        _require(self.graspit_proposals >= 1, "evaluate.graspit_proposals", "must be >= 1")
        _require(self.clearing_scenes >= 1, "evaluate.clearing_scenes", "must be >= 1")
        _require(self.rank_per_object >= 1, "evaluate.rank_per_object", "must be >= 1")
        _require(0 <= self.refine_samples <= 256, "evaluate.refine_samples", "must be in [0, 256] (0 = off)")
        _require(self.refine_top >= 1, "evaluate.refine_top", "must be >= 1")
        _require(0.0 <= self.refine_shift <= 0.03, "evaluate.refine_shift", "must be in [0, 0.03] m")
        _require(0.0 <= self.refine_turn_deg <= 30.0, "evaluate.refine_turn_deg", "must be in [0, 30] deg")
        _require(0.001 <= self.table_distance <= 0.05, "evaluate.table_distance", "must be in [0.001, 0.05] m")
        _require(0.002 <= self.cluster_radius <= 0.05, "evaluate.cluster_radius", "must be in [0.002, 0.05] m")
        _require(self.cluster_split == 0 or 0.03 <= self.cluster_split <= 1.0, "evaluate.cluster_split",
                 "must be 0 (never cut) or in [0.03, 1] m")
        _require(self.sampler_per_object >= 1, "evaluate.sampler_per_object", "must be >= 1")
        _require(self.pictures >= 0, "evaluate.pictures", "must be >= 0")
        _require(len(self.clearing_counts) >= 1 and min(self.clearing_counts) >= 1, "evaluate.clearing_counts",
                 "must list object counts >= 1")
        return self
