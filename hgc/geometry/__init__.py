"""Rigid transforms and point-set helpers (quaternions are [w, x, y, z], poses 4x4)."""

from hgc.geometry.transforms import (
    axis_angle_to_matrix,
    make_pose,
    matrix_to_quat,
    quat_multiply,
    quat_to_matrix,
    random_rotation,
    rotation_angle,
    transform_points,
)

__all__ = [
    "axis_angle_to_matrix",
    "make_pose",
    "matrix_to_quat",
    "quat_multiply",
    "quat_to_matrix",
    "random_rotation",
    "rotation_angle",
    "transform_points",
]
