"""The HIT-DLR-II-like hand: description, MJCF, kinematics, FCL collision, grasp types."""

from hgc.hand.grasp_types import GraspType
from hgc.hand.hand import Hand, load_hand

__all__ = ["GraspType", "Hand", "load_hand"]
