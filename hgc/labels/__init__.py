"""Scene labels: grasps executed in each settled scene, kept when they lift, broadcast to cloud points."""

from hgc.labels.broadcast import PointLabels, broadcast_labels
from hgc.labels.scene_grasps import ObjectLabels, label_scene, lift_score

__all__ = ["ObjectLabels", "PointLabels", "broadcast_labels", "label_scene", "lift_score"]
