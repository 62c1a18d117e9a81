"""The evaluate section: the evaluation in MuJoCo, and the selection it shares with ``hgc predict``.

Every setting carries its meaning and range (``hgc settings evaluate`` prints them); the figures
behind the defaults are in docs/evaluation.md and docs/results.md.
"""

from __future__ import annotations

from typing import Literal, Self

from pydantic import Field, model_validator

from hgc.config.base import _require, _Section

Types5 = tuple[float, float, float, float, float]  # one value per grasp type, in the hand's type order


class EvaluateConfig(_Section):
    """The evaluation in MuJoCo (``hgc.eval``, ``python -m flows.evaluate``) and the grasp selection
    (``hgc.selection``) that the evaluation and ``hgc predict`` run."""

    # the benchmark
    per_object: int = Field(2, ge=1, description="grasps executed per object and view, best first (paper: top 2)")
    scenes: int = Field(5, ge=0, description="test scenes evaluated without --scenes (0 = every stored one)")
    mode: Literal["approach", "approach_staircase", "placed", "paper_sim", "dexgraspbench"] = Field(
        "approach", description="the protocol (hgc.eval.physics): approach (ours: guarded approach, close, the squeeze "
        "settled at the force limit, a minimum-jerk lift), approach_staircase (the same with the execution before the "
        "smooth arm: 0.15 rad squeeze with the lift, the wrist stepped every 20 ms), placed (the paper's looser mode: "
        "no approach, closed toward the final preset + 0.2 rad), paper_sim (placed with the paper's public simulator's "
        "finger servos and viscosity, any object lifted counts: calibration only), dexgraspbench (its pre-grasp / "
        "grasp / squeeze triple, 0.1 kg objects, friction 0.6, forces from 6 directions)")
    friction: float | None = Field(
        None, gt=0, description="sliding friction of the hand's and the objects' geoms (the hand's decides every hand "
        "contact); null: as built (1.0), or the protocol's (dexgraspbench: 0.6)")

    # the cloud checks (hgc.selection.cloud_check): the cloud alone, no scene model
    pregrasp_check: bool = Field(
        True, description="drop grasps whose open hand at the pre-grasp pose holds points of the observed cloud "
        "(where every collision outcome of the shipped model began)")
    pregrasp_clearance: float = Field(0.002, ge=0.0, le=0.02,
                                      description="m added around the hand's geoms for the pre-grasp check")
    sweep_check: bool = Field(
        True, description="with pregrasp_check, also drop grasps whose open hand on its way in, or closed hand at the "
        "grasp, holds cloud points of the table or of another object")
    sweep_clearance: float = Field(
        -0.006, ge=-0.006, le=0.02, description="m added around the hand's geoms for the sweep check; < 0 shrinks "
        "them (the execution tolerates 2 mm into a neighbour, 3 mm into the table; the cloud has 1 mm noise; at most "
        "6 mm, the hand's thinnest box has a 7 mm half extent)")

    # HGC-Net's candidates
    depth_offset: float = Field(
        0.0, ge=-0.05, le=0.05, description="m HGC-Net's grasps are sent deeper along their approach before the "
        "checks (a label tolerates deeper far better than shallower: the guarded approach stops at the object)")
    type_weights: Types5 = Field(
        (1.0, 1.0, 1.0, 1.0, 1.0), description="per grasp type, a factor (> 0) on HGC-Net's scores before ranking; "
        "1 = graspability alone")
    min_score: float = Field(0.02, ge=0.0, lt=1.0, description="HGC-Net decoding: lowest graspable probability kept "
                             "(replaces the checkpoint's model.min_score)")
    max_candidates: int = Field(10000, ge=1, description="HGC-Net decoding: (point, type) pairs decoded; many, so that "
                                "every object gets candidates (replaces model.max_candidates)")
    top_bins: int = Field(1, ge=1, le=4, description="in-plane and depth bins decoded per (point, type): k x k poses")
    joint_head: bool = Field(True, description="false: ignore HGC-Net's joints, close toward the type's final preset "
                             "(Table I's variant without the joint head)")
    candidates: Literal["hgc", "sampler", "both"] = Field(
        "hgc", description="where candidates come from: hgc (HGC-Net's decoded grasps), sampler (made from the cloud "
        "alone, hgc.selection.cloud_sampler) or both, pooled")
    sampler_per_object: int = Field(96, ge=1, description="candidates the cloud sampler draws per seen object")

    # the ranker (hgc.selection.ranking) and refinement (hgc.selection.refinement)
    ranker: Literal["score", "evaluator"] = Field(
        "evaluator", description="what orders an object's candidates before the checks: score (HGC-Net's graspable "
        "probability, the paper's) or evaluator (the grasp evaluator's P(lift))")
    evaluator_checkpoint: str = Field("", description="the evaluator's checkpoint: a path or models:/NAME/VERSION "
                                      "(empty = the shipped one)")
    rank_per_object: int = Field(48, ge=1, description="with ranker evaluator: candidates per object (and source) "
                                 "scored, the first in the source's own order")
    rank_fallback: bool = Field(
        True, description="with ranker evaluator: unscored candidates follow the scored ones, so an object whose "
        "scored ones all fail the checks still gets one")
    type_bias: Types5 = Field(
        (0.0, 0.0, 0.0, 0.0, 0.0), description="per grasp type, log-odds added to the evaluator's P(lift) "
        "(fitted on held-out train scenes by benchmarks/type_bias.py); 0 = as trained")
    refine_samples: int = Field(0, ge=0, le=256, description="with ranker evaluator: variants tried around each of "
                                "the best refine_top grasps per object, the best by P(lift) kept; 0 = off")
    refine_inplane: int = Field(0, ge=0, le=36, description="with ranker evaluator: each of the best refine_top "
                                "grasps per object is also tried at this many evenly spaced in-plane angles about "
                                "its approach axis (12 = every 30 deg), the best by P(lift) kept; 0 or 1 = off")
    refine_top: int = Field(4, ge=1, description="grasps per object refined")
    refine_shift: float = Field(0.005, ge=0.0, le=0.03, description="m, largest shift of a refinement variant")
    refine_turn_deg: float = Field(5.0, ge=0.0, le=30.0, description="deg, largest turn of a refinement variant "
                                   "about its cloud point")

    # what makes an object (hgc.perception.segmentation)
    segmentation: Literal["simulator", "clusters"] = Field(
        "simulator", description="the points of an object for the per-object choice, the sweep check and the "
        "evaluator: simulator (the views' stored segmentation) or clusters (from the cloud alone: the table plane by "
        "RANSAC, then DBSCAN), as a robot must")
    table_distance: float = Field(0.006, ge=0.001, le=0.05,
                                  description="m above the fitted table plane below which a point is the table")
    cluster_radius: float = Field(0.006, ge=0.002, le=0.05, description="m, DBSCAN's neighbourhood")
    cluster_split: float = Field(0.14, ge=0.0, le=1.0, description="m: a cluster longer than this across the table "
                                 "is cut by k-means (touching objects share a cluster); 0 = never")

    # baselines and other protocols
    graspit_proposals: int = Field(360, ge=1, description="grasps the GraspIt!-style planner proposes per scene "
                                   "(paper: 360)")
    graspit_steps: int = Field(200, ge=1, description="simulated-annealing steps per proposal's chain (GraspIt!: "
                               "75K; ~90 ms per step of all 360 chains on one core)")
    clearing_scenes: int = Field(2, ge=1, description="scenes per (layout, object count) of the clearing mode")
    clearing_counts: tuple[int, ...] = Field((4, 8, 12), min_length=1, description="objects per clearing scene "
                                             "(the paper's real-robot rows)")

    # outputs
    pictures: int = Field(1, ge=0, description="views whose executed grasps are drawn (PNG, GLB, PLY) and logged to "
                          "the MLflow run, the first of the evaluated scenes")
    replays: bool = Field(True, description="GIFs of the first lifted and first dropped (or failed) attempt, logged "
                          "beside the pictures; any attempt: hgc replay RESULTS --attempt N")

    @model_validator(mode="after")
    def _check(self) -> Self:
        _require(min(self.type_weights) > 0, "evaluate.type_weights", "must all be > 0")
        _require(self.cluster_split == 0 or self.cluster_split >= 0.03, "evaluate.cluster_split",
                 "must be 0 (never cut) or in [0.03, 1] m")
        _require(min(self.clearing_counts) >= 1, "evaluate.clearing_counts", "must list object counts >= 1")
        return self
