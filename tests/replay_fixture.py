"""The tiny evaluation that the replay tests replay (tests/viz/test_replay.py, tests/flows/test_replay_cli.py).

A box and an upright cylinder resting on the table of one stored test view, two grasps of the
cylinder from the side (one closes on it and lifts without it: ``dropped``; one starts inside
it: ``collision``), judged by the evaluation's protocol (``score_views``) and written as
``flows.evaluate --out`` writes them (JSON with ``scene_root``, ``mode``, ``friction``,
``grasps_file``; the .npz of ``write_results_file``). Each test module wraps
:func:`build_evaluation` in a fixture of its own.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hgc.eval.grasp_file import write_results_file
from hgc.eval.protocol import score_views
from hgc.geometry import make_pose, matrix_to_quat
from hgc.grasps.grasp_set import GraspSet
from hgc.hand import load_hand
from hgc.io import SceneStore
from hgc.objects import ObjectLibrary
from hgc.selection.proposals import propose_views
from tests.synthetic_views import write_resting_pair_view

TABLE_HALF = 0.4  # m, the smoke config's table
POINTS = 300  # per object and for the table patch
FRAME_EVERY = 0.08  # s between frames in these tests (the default renders twice as many)
# Palm -> world of a grasp from -y: palm x = world x, palm y = world -z, palm z (the approach) = world +y.
FROM_MINUS_Y = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
HALF_TURN = np.diag([-1.0, -1.0, 1.0])  # about the approach axis
GRASP_HEIGHT = 0.07  # m, the palm centre's height (the cylinder is ~14 cm tall)
CYLINDER_RADIUS = 0.021  # m, the smoke library's cylinder_000
# (type, rotation about the approach, palm centre's gap to the cylinder): found by trying: the
# precision sphere closes on the cylinder and lifts without it (dropped), the parallel extension
# starts with a finger inside it (collision)
GRASPS = [(3, HALF_TURN, 0.0), (0, np.eye(3), 0.0)]


def build_evaluation(root: Path):
    """(results JSON, attempts, store, library, hand) of the tiny evaluation, written under ``root``."""
    objects = write_resting_pair_view(root, (-0.1, 0.1), POINTS,
                                      make_pose(np.diag([1.0, -1.0, -1.0]), np.array([0.0, -0.4, 0.5])))
    lib = ObjectLibrary(root)
    hand = load_hand()
    cylinder = objects[1][1][:3, 3]
    rows = []
    for t, turn, gap in GRASPS:
        R = FROM_MINUS_Y @ turn
        centre = np.array([cylinder[0], cylinder[1] - CYLINDER_RADIUS - gap, GRASP_HEIGHT])
        rows.append((centre - R @ hand.palm_center, matrix_to_quat(R), hand.grasp_type(t).final, t))
    grasps = GraspSet(np.stack([r[0] for r in rows]), np.stack([r[1] for r in rows]), np.stack([r[2] for r in rows]),
                      np.array([r[3] for r in rows]), np.array([0.9, 0.8]), np.array([2 * POINTS, 2 * POINTS + 1]))
    store = SceneStore(root, "test")
    proposals = propose_views(store, [0], lambda v: grasps)
    attempts = score_views(store, proposals, hand, lib, TABLE_HALF).attempts
    npz = write_results_file(root / "results.npz", hand, proposals, attempts)
    results = root / "results.json"
    results.write_text(json.dumps({"scene_root": str(root), "mode": "approach", "friction": None,
                                   "grasps_file": str(npz)}))
    return results, attempts, store, lib, hand
