"""The train section: the training loop.

Every setting carries its meaning and range (``hgc settings train`` prints them).
"""

from __future__ import annotations

from typing import Literal, Self

from pydantic import Field, model_validator

from hgc.config.base import _require, _Section


class TrainConfig(_Section):
    """Training HGC-Net on the stored train-split views (``hgc.train``)."""

    # the data
    epochs: int = Field(20, ge=1, description="training epochs (~1 min each on 2 cores at 144 training views)")
    max_views: int = Field(0, ge=0, description="cap on training views per epoch (0 = every view)")
    views_per_scene: int = Field(
        0, ge=0, description="the first this many views of each training scene are trained on (0 = all): distinct "
        "views at the same training cost, with max_views fixed (validation keeps every view of its scenes)")
    val_scenes: int = Field(4, ge=0, description="train-split scenes held out for validation (their views are never "
                            "trained on)")
    batch_size: int = Field(2, ge=1, description="views per step (global: split over torch.distributed processes)")
    num_points: int = Field(20000, ge=64, description="points sampled from each view (paper: 20,000)")

    # the optimizer and the losses (hgc.model.losses)
    lr: float = Field(0.001, gt=0.0, description="Adam's learning rate")
    lr_decay: float = Field(0.5, gt=0.0, le=1.0, description="multiplies the learning rate every lr_decay_every "
                            "epochs (paper: halved)")
    lr_decay_every: int = Field(6, ge=1, description="epochs between learning-rate decays")
    weight_decay: float = Field(0.0, ge=0.0, description="Adam's weight decay")
    positive_weight: float = Field(10.0, ge=0.0, description="cross-entropy class weight of graspable points, "
                                   "negatives 1 (paper: 1 / 10)")
    pose_weight: float = Field(1.0, ge=0.0, description="weight of the wrist-pose terms (bins and residuals, or "
                               "geodesic)")
    joint_weight: float = Field(1.0, ge=0.0, description="weight of the joint MSE")
    rotate: bool = Field(True, description="augmentation: random rotation about the table's z axis")
    jitter: float = Field(0.001, ge=0.0, description="m, std of Gaussian point jitter (augmentation; 0 = none)")
    ignore_radius: float = Field(
        0.0, ge=0.0, description="m: labelled negatives this close to a positive of the same type are left out of "
        "the graspable loss (0 = every labelled point counts, as in the paper); metrics use all labels")
    negatives: Literal["labelled", "executed"] = Field(
        "labelled", description="object negatives the graspable loss uses: labelled (every labelled point, as "
        "stored) or executed (only where a grasp of that type was executed in the scene: the trial table, "
        "hgc.train.executed); metrics always use every label")
    graspable_target: Literal["binary", "robustness"] = Field(
        "binary", description="target of the graspable loss at positives: binary (1) or robustness (the label's "
        "robustness score, hgc.labels.robustness; needs scenes labelled with scenes.robustness_trials > 0)")

    # validation and the checkpoint
    val_success_every: int = Field(
        0, ge=0, description="every this many epochs (and at the last) the model's grasps on the validation scenes "
        "are executed in MuJoCo with the evaluation's protocol and selection (evaluate.*): metric "
        "val/sim/success_rate, ~1-2 min per check at 16 views on 2 cores; 0 = never")
    select: Literal["val_loss", "val_success"] = Field(
        "val_loss", description="what picks the best checkpoint (<out>.pt): val_loss (the total validation loss) or "
        "val_success (the validation SR in MuJoCo; needs val_success_every > 0 and val_scenes > 0)")
    init_from: str = Field(
        "", description="fine-tuning: start from the weights of this HGC-Net checkpoint (a path; shipped = the "
        "repo's) with a fresh optimizer and schedule, its model section matching this config's; empty = from "
        "scratch (--resume continues a killed run instead)")
    threads: int = Field(2, ge=1, description="torch CPU threads")
    device: str = Field("auto", description="auto (CUDA when present), cpu, cuda, cuda:1, ...")

    @model_validator(mode="after")
    def _check(self) -> Self:
        _require(self.select != "val_success" or (self.val_success_every > 0 and self.val_scenes > 0), "train.select",
                 "val_success needs train.val_success_every > 0 and train.val_scenes > 0")
        _require(self.device == "auto" or self.device == "cpu" or self.device.startswith("cuda"), "train.device",
                 "must be auto, cpu or cuda[:N]")
        return self
