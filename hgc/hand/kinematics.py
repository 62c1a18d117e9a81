"""Batched forward kinematics of a hand description in numpy.

``link_poses`` is the fast, vectorised version; ``link_poses_reference`` walks the tree one
configuration at a time with plain matrices and is kept as the obvious reference the tests
compare against (and both against MuJoCo).
"""

from __future__ import annotations

import numpy as np

from hgc.geometry import axis_angle_to_matrix, make_pose, quat_to_matrix
from hgc.hand.description import HandDescription


def _offsets(desc: HandDescription) -> np.ndarray:
    """(L, 4, 4) fixed link-in-parent transforms at zero joint angle."""
    return np.stack([make_pose(quat_to_matrix(lk.quat), lk.pos) for lk in desc.links])


def _joint_values(desc: HandDescription, joints: np.ndarray) -> np.ndarray:
    """(B, L) joint angle of each link (0 for rigid links) from (B, J) joint vectors."""
    B = joints.shape[0]
    per_link = np.zeros((B, len(desc.links)))
    per_link[:, desc.joint_link_index] = joints
    return per_link


def link_poses(desc: HandDescription, palm_pose: np.ndarray, joints: np.ndarray) -> np.ndarray:
    """World poses of every link.

    Args:
        palm_pose: (B, 4, 4) or (4, 4) float, palm frame -> world (m).
        joints: (B, J) or (J,) float, radians, in ``desc.joint_names`` order. Coupled joints
            are taken as given (pass TIP = OUT for the physical hand).
    Returns:
        (B, L, 4, 4) float link frame -> world, in ``desc.links`` order (no batch axis if
        both inputs had none).
    """
    palm_pose = np.asarray(palm_pose, dtype=float)
    joints = np.asarray(joints, dtype=float)
    single = palm_pose.ndim == 2 and joints.ndim == 1
    P = palm_pose.reshape(-1, 4, 4)
    Q = joints.reshape(-1, joints.shape[-1])
    B = max(len(P), len(Q))
    palm_pose = np.broadcast_to(P, (B, 4, 4))
    joints = np.broadcast_to(Q, (B, Q.shape[1]))
    L = len(desc.links)
    offsets = _offsets(desc)
    q = _joint_values(desc, joints)
    axes = np.array([lk.axis for lk in desc.links])
    rot = np.broadcast_to(np.eye(4), (B, L, 4, 4)).copy()
    rot[:, :, :3, :3] = axis_angle_to_matrix(axes[None], q)  # (B, L, 3, 3)
    local = offsets[None] @ rot  # (B, L, 4, 4): link in parent
    out = np.empty((B, L, 4, 4))
    for i, lk in enumerate(desc.links):  # L is small (21); the batch axis is vectorised
        parent = palm_pose if lk.parent < 0 else out[:, lk.parent]
        out[:, i] = parent @ local[:, i]
    return out[0] if single else out


def link_poses_reference(desc: HandDescription, palm_pose: np.ndarray, joints: np.ndarray) -> np.ndarray:
    """Slow, obvious forward kinematics for one configuration.

    Args:
        palm_pose: (4, 4) float, palm -> world. joints: (J,) float, radians.
    Returns:
        (L, 4, 4) float link -> world.
    """
    angle = dict(zip(desc.joint_names, np.asarray(joints, dtype=float), strict=True))
    poses = []
    for lk in desc.links:
        T = np.eye(4)
        T[:3, :3] = quat_to_matrix(np.array(lk.quat))
        T[:3, 3] = lk.pos
        if lk.joint:
            J = np.eye(4)
            J[:3, :3] = axis_angle_to_matrix(np.array(lk.axis), angle[lk.joint])
            T = T @ J
        parent = np.asarray(palm_pose, dtype=float) if lk.parent < 0 else poses[lk.parent]
        poses.append(parent @ T)
    return np.stack(poses)


def geom_local_poses(desc: HandDescription) -> tuple[np.ndarray, np.ndarray]:
    """Every collision geom's pose in its link frame.

    Returns:
        link_index: (G,) int, the link of each geom (links' geoms in order).
        local: (G, 4, 4) float, geom frame -> link frame.
    """
    idx, local = [], []
    for i, lk in enumerate(desc.links):
        for g in lk.geoms:
            idx.append(i)
            local.append(make_pose(quat_to_matrix(g.quat), g.pos))
    return np.array(idx, dtype=int), np.stack(local)


def geom_poses(desc: HandDescription, palm_pose: np.ndarray, joints: np.ndarray) -> np.ndarray:
    """World poses of every collision geom.

    Args:
        palm_pose: (B, 4, 4) float, palm -> world. joints: (B, J) float, radians.
    Returns:
        (B, G, 4, 4) float geom frame -> world, geoms in link order.
    """
    links = link_poses(desc, np.asarray(palm_pose).reshape(-1, 4, 4),
                       np.asarray(joints).reshape(-1, len(desc.joint_names)))
    idx, local = geom_local_poses(desc)
    return links[:, idx] @ local[None]
