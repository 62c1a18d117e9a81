"""The train section: the training loop."""

from __future__ import annotations

from typing import Literal, Self

from pydantic import model_validator

from hgc.config.base import _require, _Section


class TrainConfig(_Section):
    """Training HGC-Net on the stored train-split views (``hgc.train``)."""

    epochs: int = 20
    max_views: int = 0  # cap on training views per epoch (0 = all)
    # the first N views of each training scene are trained on (0 = all): distinct views at the
    # same training cost, with max_views fixed (validation keeps every view of its scenes)
    views_per_scene: int = 0
    val_scenes: int = 4  # train-split scenes held out for validation (their views are never trained on)
    batch_size: int = 2  # views per step (global: split over torch.distributed processes)
    num_points: int = 20000  # points sampled from each view (paper: 20,000)
    lr: float = 0.001  # Adam
    lr_decay: float = 0.5  # multiplies the learning rate every lr_decay_every epochs (paper: halved)
    lr_decay_every: int = 6
    weight_decay: float = 0.0
    positive_weight: float = 10.0  # cross-entropy weight of graspable points (paper: 1 / 10)
    pose_weight: float = 1.0  # weight of the wrist-pose terms (bins and residuals, or geodesic)
    joint_weight: float = 1.0  # weight of the joint MSE
    rotate: bool = True  # augmentation: random rotation about the table's z axis
    jitter: float = 0.001  # m, std of Gaussian point jitter (augmentation; 0 = none)
    # m: labelled negatives this close to a positive of the same type are left out of the
    # graspable loss (0 = every labelled point counts, as in the paper); metrics use all labels.
    ignore_radius: float = 0.0
    # Object negatives the graspable loss uses: "labelled" (every labelled point, as stored)
    # or "executed" (only where a grasp of that type was executed in the scene: the trial
    # table, hgc.train.executed). Metrics always use every label.
    negatives: Literal["labelled", "executed"] = "labelled"
    # Target of the graspable loss at positives: "binary" (1) or "robustness" (the label's
    # robustness score, hgc.labels.robustness; needs scenes labelled with robustness_trials > 0).
    graspable_target: Literal["binary", "robustness"] = "binary"
    # Every this many epochs (and at the last) the model's grasps on the validation scenes are
    # executed in MuJoCo with the evaluation's protocol and selection (evaluate.*): metric
    # val/sim/success_rate, ~1-2 min per check at 16 views on 2 cores. 0 = never.
    val_success_every: int = 0
    # What picks the best checkpoint (<out>.pt): "val_loss" (the total validation loss) or
    # "val_success" (the validation SR in MuJoCo; needs val_success_every > 0).
    select: Literal["val_loss", "val_success"] = "val_loss"
    # Fine-tuning: start from the weights of this HGC-Net checkpoint (a path; "shipped" = the
    # repo's) with a fresh optimizer and schedule; its model section must match this config's.
    # "" = from scratch. (--resume continues a killed run instead.)
    init_from: str = ""
    threads: int = 2  # torch CPU threads
    device: str = "auto"  # auto (CUDA when present), cpu, cuda, cuda:1, ...

    @model_validator(mode="after")
    def _check(self) -> Self:
        _require(self.epochs >= 1, "train.epochs", "must be >= 1")
        _require(self.max_views >= 0, "train.max_views", "must be >= 0 (0 = all views)")
        _require(self.views_per_scene >= 0, "train.views_per_scene", "must be >= 0 (0 = every view of a scene)")
        _require(self.val_scenes >= 0, "train.val_scenes", "must be >= 0")
        _require(self.batch_size >= 1, "train.batch_size", "must be >= 1")
        _require(self.num_points >= 64, "train.num_points", "must be >= 64")
        _require(self.lr > 0, "train.lr", "must be > 0")
        _require(0 < self.lr_decay <= 1, "train.lr_decay", "must be in (0, 1]")
        _require(self.lr_decay_every >= 1, "train.lr_decay_every", "must be >= 1")
        _require(self.weight_decay >= 0, "train.weight_decay", "must be >= 0")
        for key in ("positive_weight", "pose_weight", "joint_weight"):
            _require(getattr(self, key) >= 0, f"train.{key}", "must be >= 0")
        _require(self.jitter >= 0, "train.jitter", "must be >= 0")
        _require(self.ignore_radius >= 0, "train.ignore_radius", "must be >= 0")
        _require(self.val_success_every >= 0, "train.val_success_every", "must be >= 0 (0 = never)")
        _require(self.select != "val_success" or (self.val_success_every > 0 and self.val_scenes > 0), "train.select",
                 "val_success needs train.val_success_every > 0 and train.val_scenes > 0")
        _require(self.threads >= 1, "train.threads", "must be >= 1")
        _require(self.device == "auto" or self.device == "cpu" or self.device.startswith("cuda"), "train.device",
                 "must be auto, cpu or cuda[:N]")
        return self
