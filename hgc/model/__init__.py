"""HGC-Net: PointNet++ layers, per-type heads, losses, checkpoints and the grasp predictor."""

from hgc.grasps.grasp_set import GraspSet
from hgc.model.hgc_net import HGCNet
from hgc.model.predictor import GraspPredictor

__all__ = ["GraspPredictor", "GraspSet", "HGCNet"]
