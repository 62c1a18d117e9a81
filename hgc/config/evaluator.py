"""The evaluator section: the grasp evaluator and its training (``hgc.model.grasp_evaluator``).

Every setting carries its meaning and range (``hgc settings evaluator`` prints them).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from hgc.config.base import _Section


class EvaluatorConfig(_Section):
    """P(lift | cloud around a grasp, type), trained on every in-scene execution (``flows.train_evaluator``)."""

    # the network and its training (hgc.train.evaluator_loop)
    num_points: int = Field(128, ge=16, description="cloud points per grasp's hand-frame crop "
                            "(hgc.grasps.local_cloud)")
    width: int = Field(128, ge=16, description="the per-point MLP's widest layer")
    epochs: int = Field(8, ge=1, description="training epochs")
    batch_size: int = Field(256, ge=2, description="grasps per step (at least 2: batch norm)")
    lr: float = Field(0.001, gt=0.0, description="Adam's learning rate")
    weight_decay: float = Field(0.001, ge=0.0, description="Adam's weight decay")
    dropout: float = Field(0.3, ge=0.0, lt=1.0, description="dropout probability before the last layer, in "
                           "training")
    jitter: float = Field(0.001, ge=0.0, description="m, std of Gaussian jitter on the crop's points "
                          "(augmentation; 0 = none)")
    min_target_points: int = Field(
        20, ge=1, description="a (view, execution) pair is a sample only when the view shows at least this many "
        "points of the grasp's target (a robot proposes no grasp on an object it does not see)")
    val_scenes: int = Field(4, ge=0, description="train-split scenes held out for validation (the same last scenes "
                            "as train.val_scenes takes)")
    threads: int = Field(2, ge=1, description="torch CPU threads")

    # rounds on its own mistakes (hgc.train.evaluator_rounds)
    rounds: int = Field(
        0, ge=0, description="rounds after the first training: each runs the selection (selection.candidates, "
        "selection.per_object, ranked by the current evaluator) on round_scenes train scenes, executes its picks and "
        "explore_per_object random sampler grasps per object and view, adds the outcomes and trains again; 0 = the "
        "scenes stage's executions only")
    round_scenes: int = Field(12, ge=1, description="train scenes each round runs the selection on")
    explore_per_object: int = Field(1, ge=0, description="random cloud-sampler grasps each round executes per "
                                    "object and view")
    round_validation: bool = Field(True, description="each round's validation SR: the selection on the held-out "
                                   "train scenes, executed (~1 min per round at 16 views on 2 cores); false skips it")

    # HGC-Net's own candidates executed in the training scenes (hgc.train.generator_trials, hgc generator-trials)
    generator_per_object: int = Field(16, ge=1, description="the best passing HGC-Net candidates, by HGC-Net's "
                                      "score, executed per object and view")
    generator_views: int = Field(1, ge=0, description="the first this many views of each train scene give "
                                 "generator candidates (0 = every view)")
    data: Literal["offline", "generator", "mix"] = Field(
        "offline", description="what the evaluator learns from: offline (the scenes stage's executions), generator "
        "(HGC-Net's own executed candidates only) or mix (both, the generator's share set by generator_weight)")
    generator_weight: float = Field(0.5, gt=0.0, lt=1.0, description="with data mix: the share of each batch's "
                                    "sampling weight the generator's samples get (0.5 = half and half)")
    soft_trials: int = Field(
        0, ge=0, le=32, description="re-executions of every generator candidate, each with a small pose error and "
        "the sliding friction drawn from 0.5-1.0 (hgc.train.generator_trials.soft_lifts); 0 = none")
    labels: Literal["hard", "soft"] = Field(
        "hard", description="generator candidates' labels: hard (the first execution's outcome) or soft (the share "
        "of its 1 + soft_trials executions that lifted)")
    hard_negatives: int = Field(
        0, ge=0, le=16, description="executions of every lifted generator candidate turned by 30 deg or moved 2 cm "
        "back (hgc.train.generator_trials.HARD_NEGATIVE_ERRORS), stored as samples of their own; 0 = none")
    train_fraction: float = Field(
        1.0, gt=0.0, le=1.0, description="share of the training scenes (the first by scene id, validation scenes "
        "apart) whose executions the evaluator learns from: the points of a learning curve; 1.0 = all")
    hard_fraction: float = Field(1.0, gt=0.0, le=1.0, description="hard-example weighting: each step keeps this "
                                 "share of its batch's largest losses (GraspGen: 0.75); 1.0 = every sample")
