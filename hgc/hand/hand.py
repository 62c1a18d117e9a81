"""The ``Hand``: a hand description plus its grasp types, MJCF, kinematics and collision model."""

from __future__ import annotations

from collections import OrderedDict
from functools import cached_property
from pathlib import Path

import numpy as np

from hgc.hand import hit_dlr2
from hgc.hand.collision import HandCollider
from hgc.hand.description import HandDescription
from hgc.hand.grasp_types import GraspType, load_grasp_types
from hgc.hand.kinematics import geom_poses, link_poses
from hgc.hand.mjcf import HandMJCF, hand_mjcf

PRESETS_DIR = Path(__file__).resolve().parents[2] / "conf" / "hands"
_BUILDERS = {"hit_dlr2": (hit_dlr2.build_hit_dlr2, hit_dlr2.FINGERS)}


class Hand:
    """A five-finger hand ready for simulation, kinematics and collision checks.

    Attributes:
        joint_names: 20 names, thumb first, [ABD, IN, OUT, TIP] per finger.
        actuator_names: 15 names of the position actuators (ABD, IN, OUT per finger).
        joint_limits: (20, 2) float radians.
        grasp_types: ordered mapping name -> GraspType (``init`` / ``final`` (20,) radians).
    """

    def __init__(self, desc: HandDescription, grasp_types: OrderedDict[str, GraspType]) -> None:
        self.description = desc
        self.name = desc.name
        self.joint_names: list[str] = list(desc.joint_names)
        self.actuator_names: list[str] = [f"a_{j}" for j in desc.actuated]
        self.joint_limits: np.ndarray = desc.joint_limits.copy()
        self.grasp_types = grasp_types
        self.actuated_index = np.array([self.joint_names.index(j) for j in desc.actuated], dtype=int)
        self.coupled_index = np.array([[self.joint_names.index(c.follower), self.joint_names.index(c.leader)]
                                       for c in desc.couplings], dtype=int)
        self.palm_center = desc.palm_center.copy()
        self.approach_axis = desc.approach_axis.copy()

    # ---------------------------------------------------------------- joints and types
    @property
    def type_names(self) -> list[str]:
        return list(self.grasp_types)

    def grasp_type(self, key: int | str) -> GraspType:
        """A grasp type by index (0-4) or name."""
        if isinstance(key, str):
            return self.grasp_types[key]
        return list(self.grasp_types.values())[int(key)]

    def init_joints(self, types: np.ndarray) -> np.ndarray:
        """(K, 20) initial presets (radians) for (K,) grasp-type indices."""
        return np.stack([t.init for t in self.grasp_types.values()])[np.asarray(types, dtype=int)]

    def couple(self, joints: np.ndarray) -> np.ndarray:
        """Joint vectors with every follower joint set from its leader (TIP = OUT).

        Args: joints: (..., 20) float radians. Returns: (..., 20) float, a copy.
        """
        q = np.array(joints, dtype=float, copy=True)
        for follower, leader in self.coupled_index:
            q[..., follower] = q[..., leader]
        return q

    def actuator_targets(self, joints: np.ndarray) -> np.ndarray:
        """(..., 15) actuator set-points from (..., 20) joint vectors (radians)."""
        return np.asarray(joints)[..., self.actuated_index]

    # ---------------------------------------------------------------- models
    def to_mjcf(self) -> str:
        """The hand alone (wrist mocap + weld), loadable by ``mujoco.MjModel.from_xml_string``."""
        return self.mjcf_parts().document(model_name=self.name)

    def mjcf_parts(self, prefix: str = "", pos=(0.0, 0.0, 0.3), quat=(1.0, 0.0, 0.0, 0.0)) -> HandMJCF:
        """MJCF fragments to embed the hand into a larger model (see ``hgc.hand.mjcf``)."""
        return hand_mjcf(self.description, prefix=prefix, pos=pos, quat=quat)

    def link_poses(self, palm_pose: np.ndarray, joints: np.ndarray) -> np.ndarray:
        """(B, L, 4, 4) world poses of every link; see ``hgc.hand.kinematics.link_poses``."""
        return link_poses(self.description, palm_pose, joints)

    def geom_poses(self, palm_pose: np.ndarray, joints: np.ndarray) -> np.ndarray:
        """(B, G, 4, 4) world poses of every collision geom."""
        return geom_poses(self.description, palm_pose, joints)

    def fingertip_positions(self, palm_pose: np.ndarray, joints: np.ndarray) -> np.ndarray:
        """(B, 5, 3) world positions of the fingertips (thumb first) for (B, 4, 4) poses and (B, 20) joints."""
        links = self.link_poses(np.asarray(palm_pose).reshape(-1, 4, 4), np.asarray(joints).reshape(-1, 20))
        idx = [self.link_names.index(name) for name, _ in self.description.fingertips]
        offset = np.array([o for _, o in self.description.fingertips])
        T = links[:, idx]
        return T[..., :3, 3] + T[..., :3, 1] * offset[None, :, None]

    @cached_property
    def link_names(self) -> list[str]:
        return [lk.name for lk in self.description.links]

    def collider(self) -> HandCollider:
        """A fresh FCL collision model (one per thread: FCL objects are mutable)."""
        return HandCollider(self.description)


def load_hand(name: str = "hit_dlr2", presets: str | Path | None = None) -> Hand:
    """Load a hand by name; grasp-type presets come from ``conf/hands/<name>.yaml``.

    Args:
        name: the hand; only "hit_dlr2" is defined.
        presets: another presets YAML to use instead of ``conf/hands/<name>.yaml``.
    """
    if name not in _BUILDERS:
        raise ValueError(f"unknown hand {name!r}; known: {', '.join(_BUILDERS)} (config key hand.name)")
    build, fingers = _BUILDERS[name]
    desc = build()
    path = Path(presets) if presets is not None else PRESETS_DIR / f"{name}.yaml"
    return Hand(desc, load_grasp_types(path, desc, fingers))
