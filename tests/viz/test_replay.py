"""Replaying evaluation attempts as GIFs (hgc.viz.replay).

A tiny evaluation built in code (tests/replay_fixture.py): a box and an upright cylinder resting
on the table of one stored test view, two grasps of the cylinder from the side (one closes on it
and lifts without it: ``dropped``; one starts inside it: ``collision``), judged by the
evaluation's protocol (``score_views``) and written as ``flows.evaluate --out`` writes them.
The command line (flows.replay): tests/flows/test_replay_cli.py.
"""

import numpy as np
import pytest
from PIL import Image

from hgc.viz.replay import FRAME_HEIGHT, FRAME_WIDTH, read_attempt, read_results, replay_examples, replay_results
from tests.replay_fixture import FRAME_EVERY, TABLE_HALF, build_evaluation


@pytest.fixture(scope="module")
def evaluation(tmp_path_factory):
    """(results JSON, attempts, store, library, hand) of the tiny evaluation (tests/replay_fixture.py)."""
    return build_evaluation(tmp_path_factory.mktemp("replay"))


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
