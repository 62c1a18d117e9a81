"""Scene labels: object grasps moved into a scene, FCL-filtered, broadcast to cloud points."""

from hgc.labels.broadcast import PointLabels, broadcast_labels
from hgc.labels.scene_grasps import ObjectLabels, grasp_score, label_scene

__all__ = ["ObjectLabels", "PointLabels", "broadcast_labels", "grasp_score", "label_scene"]
