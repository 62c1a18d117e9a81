"""Replaying evaluation attempts as GIFs (hgc.viz.replay, flows.replay).

A tiny evaluation built in code: a box and an upright cylinder resting on the table of one
stored test view, two grasps of the cylinder from the side (one closes on it and lifts
without it: ``dropped``; one starts inside it: ``collision``), judged by the evaluation's
protocol (``score_views``) and written as ``flows.evaluate --out`` writes them (JSON with
``scene_root``, ``mode``, ``friction``, ``grasps_file``; the .npz of ``write_results_file``).
"""

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from flows.options import run_main
from flows.replay import build_parser, main
from hgc.eval.grasp_file import write_results_file
from hgc.eval.protocol import score_views
from hgc.geometry import make_pose, matrix_to_quat
from hgc.grasps.grasp_set import GraspSet
from hgc.hand import load_hand
from hgc.io import SceneStore
from hgc.objects import ObjectLibrary
from hgc.selection.proposals import propose_views
from hgc.viz.replay import FRAME_HEIGHT, FRAME_WIDTH, read_attempt, read_results, replay_examples, replay_results
from tests.synthetic_views import write_resting_pair_view

REPO = Path(__file__).resolve().parents[2]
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


@pytest.fixture(scope="module")
def evaluation(tmp_path_factory):
    """(results JSON, attempts, store, library, hand) of the tiny evaluation."""
    root = tmp_path_factory.mktemp("replay")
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


def test_the_fixture_has_a_full_execution_and_an_early_stop(evaluation):
    _, attempts, *_ = evaluation
    assert attempts[0].outcome in ("dropped", "lifted") and attempts[1].outcome == "collision"


def test_replay_reproduces_the_stored_outcome_frame_by_phase(evaluation, tmp_path):
    results, attempts, *_, hand = evaluation
    r = replay_results(results, 0, hand, TABLE_HALF, tmp_path / "a0.gif", frame_every=FRAME_EVERY)
    assert r.reproduced and r.outcome == attempts[0].outcome
    assert np.isclose(r.lift, attempts[0].lift)
    order = list(dict.fromkeys(r.phases))  # each phase once, in the order seen
    assert order[:6] == ["pre-grasp", "approach", "close", "stalled", "squeeze", "lift"] and order[-1] == "end", order
    with Image.open(r.path) as gif:
        assert gif.n_frames == len(r.frames) and gif.size == (FRAME_WIDTH, FRAME_HEIGHT)
        assert gif.info["loop"] == 0
    assert r.path.stat().st_size < 3_000_000
    first = r.frames[0]
    assert (first[:30].min(axis=-1) > 200).sum() > 50  # the white captions on the dark band
    assert first[40:].std() > 5  # a scene below them


def test_old_grasps_files_rebuild_the_pose_from_the_object_frame(evaluation):
    results, attempts, store, _, hand = evaluation
    _, grasps = read_results(results)
    old = {k: v for k, v in grasps.items() if k not in ("palm_pose", "joints", "object_index", "score", "lift")}
    view = store.view(0)
    for n, a in enumerate(attempts):
        exact, rebuilt = read_attempt(grasps, n, view.objects), read_attempt(old, n, view.objects)
        assert np.array_equal(exact.palm_pose, a.palm_pose) and exact.object_index == a.object_index == 1
        assert np.allclose(rebuilt.palm_pose, a.palm_pose, atol=1e-12) and rebuilt.object_index == 1
        assert np.allclose(rebuilt.joints, hand.couple(a.joints)) and np.isnan(rebuilt.score)


def test_examples_one_gif_per_outcome_that_occurred(evaluation, tmp_path):
    _, attempts, store, lib, hand = evaluation
    paths = replay_examples(attempts, store, lib, hand, TABLE_HALF, tmp_path, outcomes=("no_contact", "collision"),
                            frame_every=FRAME_EVERY)
    assert [p.name for p in paths] == ["replay_collision_1.gif"]  # no attempt ended without contact
    with Image.open(paths[0]) as gif:
        assert gif.n_frames == 2  # the pre-grasp (inside the cylinder: a collision at once) and the end


def test_cli_replays_and_names_what_to_change(evaluation, tmp_path, capsys):
    results, *_ = evaluation
    gif = tmp_path / "one.gif"
    assert run_main(main, build_parser(), [str(results), "--attempt", "1", "--out", str(gif)], temporary_api=False) == 0
    out = capsys.readouterr().out
    assert "attempt 1: collision (stored: collision; reproduced)" in out and gif.is_file()
    assert run_main(main, build_parser(), [str(results), "--attempt", "2"], temporary_api=False) == 1
    assert "has 2 attempts (0 to 1)" in capsys.readouterr().err
    bare = tmp_path / "bare.json"
    bare.write_text(json.dumps({"scene_root": "x", "mode": "approach"}))
    assert run_main(main, build_parser(), [str(bare), "--attempt", "0"], temporary_api=False) == 1
    assert "re-run the evaluation with `python -m flows.evaluate --out" in capsys.readouterr().err
