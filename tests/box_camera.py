"""A box on a table, rendered to depth camera files: the scene of the camera input tests
(tests/perception/test_camera_cloud.py) and of the predict flow's tests (tests/flows/test_predict.py).

Each test module wraps :func:`write_box_camera` in a fixture of its own.
"""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import numpy as np
from PIL import Image

from hgc.geometry import matrix_to_quat
from hgc.geometry.pinhole import Intrinsics
from hgc.sim.camera import look_at, render_depth

BOX_HALF = np.array([0.05, 0.04, 0.03])  # m, a box resting on the table top (z = 0)
BOX_CENTRE = np.array([0.03, -0.02, 0.03])
XML = f"""<mujoco><worldbody>
<geom type="box" size="0.4 0.4 0.02" pos="0 0 -0.02" group="0"/>
<geom type="box" size="{' '.join(map(str, BOX_HALF))}" pos="{' '.join(map(str, BOX_CENTRE))}" group="3"/>
</worldbody></mujoco>"""
SURFACE_TOL = 0.002  # m, as the camera tests


def box_sdf(p: np.ndarray, centre: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Signed distance of the points ``p`` (N, 3) to the box of ``centre`` and half sizes ``half``."""
    q = np.abs(p - centre) - half
    return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)


def write_box_camera(d: Path) -> tuple[Path, np.ndarray, Intrinsics, np.ndarray]:
    """(``d`` with depth.png / depth.npy / depth_mm.npy / pose.json / pose_quat.json, depth m,
    intrinsics, camera -> table pose) of the box on the table, rendered by the raycaster."""
    model = mujoco.MjModel.from_xml_string(XML)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    k = Intrinsics(160, 120, 150.0, 152.0, 81.0, 58.5)  # not square, off centre: the raycaster renders it
    pose = look_at([0.35, -0.3, 0.45], [0.0, 0.0, 0.0])
    depth, _ = render_depth(model, data, pose, k, backend="raycast")
    Image.fromarray(np.round(depth * 1000).astype(np.uint16)).save(d / "depth.png")
    np.save(d / "depth.npy", depth.astype(np.float32))
    np.save(d / "depth_mm.npy", depth.astype(np.float32) * 1000)
    (d / "pose.json").write_text(json.dumps({"camera_to_table": pose.tolist()}))
    (d / "pose_quat.json").write_text(json.dumps({"position": pose[:3, 3].tolist(),
                                                  "quaternion_wxyz": matrix_to_quat(pose[:3, :3]).tolist()}))
    return d, depth.astype(np.float64), k, pose
