"""The selection section: the grasp selection that ``hgc predict`` and the evaluation share.

What turns one view's cloud into the grasps a robot (or MuJoCo) executes, best first
(``hgc.selection``): where the candidates come from (HGC-Net's decoding, the cloud sampler),
what ranks them (HGC-Net's score or the grasp evaluator, a refinement around the best), the
cloud checks, and how many of every object are kept. ``flows.evaluate``, ``hgc predict``,
training's MuJoCo validation and the evaluator's rounds all read it. Every setting carries its
meaning and range (``hgc settings selection`` prints them); the figures behind the defaults are
in docs/evaluation.md, docs/evaluator.md and docs/results.md.
"""

from __future__ import annotations

from typing import Literal, Self

from pydantic import Field, model_validator

from hgc.config.base import _require, _Section

Types5 = tuple[float, float, float, float, float]  # one value per grasp type, in the hand's type order


class SelectionConfig(_Section):
    """The grasp selection (``hgc.selection``) that the evaluation in MuJoCo and ``hgc predict``
    run: candidates -> ranker (and refinement) -> cloud checks -> the best ``per_object`` of
    every object."""

    # how many: the benchmark's top k, what hgc predict ranks per object
    per_object: int = Field(2, ge=1, description="grasps executed per object and view, best first (paper: top 2)")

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

    @model_validator(mode="after")
    def _check(self) -> Self:
        _require(min(self.type_weights) > 0, "selection.type_weights", "must all be > 0")
        return self
