"""The grasp file between a method and the benchmark: what the benchmark scores from a file is what
it scores from the method's grasps in memory, attempt for attempt; a file with a bad pose, an
unknown type or a missing object is refused in one line naming the file and the grasp."""

import numpy as np
import pytest

from hgc.eval.grasp_file import (
    GraspFileError,
    check_objects,
    read_grasp_file,
    target_poses,
    write_grasp_file,
    write_results_file,
)
from hgc.eval.protocol import score_views, summarize
from hgc.geometry import make_pose, matrix_to_quat
from hgc.grasps.grasp_set import GraspSet
from hgc.hand import load_hand
from hgc.io import SceneStore
from hgc.objects import ObjectLibrary
from hgc.selection.proposals import propose_views, target_of
from hgc.sim.camera import look_at
from tests.synthetic_views import write_resting_pair_view

POINTS = 300
TABLE_HALF = 0.4
FROM_MINUS_Y = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])  # palm: approach +y, fingers +x


@pytest.fixture(scope="module")
def scored(tmp_path_factory):
    """(store, library, hand, proposals, result, grasp file path) of two grasps on a stored view:
    a side grasp at the cylinder and one at the box, scored in memory."""
    root = tmp_path_factory.mktemp("grasp-file")
    objects = write_resting_pair_view(root, (-0.1, 0.1), POINTS, look_at([0.0, -0.8, 0.6], [0.0, 0.0, 0.05]))
    hand = load_hand()
    rows = []
    for t, (_, pose) in zip((4, 0), objects, strict=True):
        centre = pose[:3, 3] + np.array([0.0, -0.06, 0.0])
        palm = centre - FROM_MINUS_Y @ hand.palm_center
        rows.append((palm, matrix_to_quat(FROM_MINUS_Y), hand.grasp_type(t).final, t))
    grasps = GraspSet(np.stack([r[0] for r in rows]), np.stack([r[1] for r in rows]), np.stack([r[2] for r in rows]),
                      np.array([r[3] for r in rows]), np.array([0.9, 0.8]), np.array([POINTS, 2 * POINTS]))
    store, library = SceneStore(root, "test"), ObjectLibrary(root)
    proposals = propose_views(store, [0], lambda v: grasps, method="two")
    result = score_views(store, proposals, hand, library, TABLE_HALF)
    path = write_grasp_file(root / "grasps.npz", hand, proposals, target_poses(store, proposals))
    return store, library, hand, proposals, result, path


def test_proposals_keep_the_best_per_object_and_address_the_objects(scored):
    store, _, _, proposals, result, _ = scored
    assert proposals.views.tolist() == ["test-00000-v0"] and len(proposals) == 2
    assert proposals.object_index.tolist() == [0, 1] and proposals.method == "two"
    assert [a.object_index for a in result.attempts] == [0, 1] and result.pairs == 2


def test_a_file_scores_the_same_attempts_as_the_grasps_in_memory(scored, tmp_path):
    store, library, hand, proposals, result, path = scored
    back = read_grasp_file(path, hand)
    assert np.array_equal(back.palm_pose, proposals.palm_pose) and np.array_equal(back.joints, proposals.joints)
    again = score_views(store, back, hand, library, TABLE_HALF)
    assert [(a.outcome, a.lift, a.success) for a in again.attempts] == \
        [(a.outcome, a.lift, a.success) for a in result.attempts]
    first, second = summarize("m", result, hand.type_names), summarize("m", again, hand.type_names)
    assert {k: v for k, v in first.items() if k != "time_per_view_s"} == \
        {k: v for k, v in second.items() if k != "time_per_view_s"}
    # the results file (outcomes added) is a grasp file too: scored again, the same attempts
    results = write_results_file(tmp_path / "results.npz", hand, proposals, result.attempts)
    third = score_views(store, read_grasp_file(results, hand), hand, library, TABLE_HALF)
    assert [a.outcome for a in third.attempts] == [a.outcome for a in result.attempts]


def test_a_file_in_the_object_frame_layout_alone_is_read(scored, tmp_path):
    """Another benchmark's file: DexGraspBench's grasp_qpos in the object's frame with object_pose."""
    store, _, hand, proposals, _, path = scored
    with np.load(path) as z:
        keep = {k: z[k] for k in ("view_id", "object_index", "type", "grasp_qpos", "object_pose")}
    np.savez(tmp_path / "theirs.npz", **keep)
    theirs = read_grasp_file(tmp_path / "theirs.npz", hand)
    assert np.allclose(theirs.palm_pose, proposals.palm_pose, atol=1e-9)
    assert np.allclose(theirs.joints, hand.couple(proposals.joints)) and np.isnan(theirs.score).all()
    check_objects(tmp_path / "theirs.npz", theirs, store)


def _broken(path, tmp_path, **changes):
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    arrays.update(changes)
    arrays = {k: v for k, v in arrays.items() if v is not None}
    out = tmp_path / "broken.npz"
    np.savez(out, **arrays)
    return out


def _one_line(excinfo, *words):
    msg = str(excinfo.value)
    assert "\n" not in msg and all(w in msg for w in words), msg


def test_bad_files_are_refused_in_one_line_naming_the_grasp(scored, tmp_path):
    store, _, hand, proposals, _, path = scored
    skew = proposals.palm_pose.copy()
    skew[1, :3, :3] *= 1.5  # not a rotation
    with pytest.raises(GraspFileError) as e:
        read_grasp_file(_broken(path, tmp_path, palm_pose=skew), hand)
    _one_line(e, "broken.npz", "grasp 1", "rigid transform")
    with pytest.raises(GraspFileError) as e:
        read_grasp_file(_broken(path, tmp_path, type=np.array([0, 7])), hand)
    _one_line(e, "grasp 1", "type 7", "parallel_extension")
    with pytest.raises(GraspFileError) as e:
        read_grasp_file(_broken(path, tmp_path, view_id=None), hand)
    _one_line(e, "no 'view_id' array")
    with pytest.raises(GraspFileError) as e:
        read_grasp_file(_broken(path, tmp_path, joints=proposals.joints[:, :15], grasp_qpos=None), hand)
    _one_line(e, "joints", "20 joints")
    missing = read_grasp_file(_broken(path, tmp_path, object_index=np.array([0, 5])), hand)
    with pytest.raises(GraspFileError) as e:
        check_objects("broken.npz", missing, store)
    _one_line(e, "grasp 1", "object 5", "objects 0-1")
    elsewhere = read_grasp_file(_broken(path, tmp_path, view_id=np.array(["x-v0", "x-v0"]),
                                        views=np.array(["x-v0"])), hand)
    with pytest.raises(GraspFileError) as e:
        check_objects("broken.npz", elsewhere, store)
    _one_line(e, "view x-v0", "not in the scenes")
    (tmp_path / "text.npz").write_text("not an archive")
    with pytest.raises(GraspFileError) as e:
        read_grasp_file(tmp_path / "text.npz", hand)
    _one_line(e, "text.npz", "not a grasp file")


def test_a_cluster_grasp_goes_to_the_object_under_its_point():
    truth = np.array([-1, 2, 2, -1, 1, -1])
    clusters = np.array([0, 0, 0, 1, 1, 2])
    assert target_of(truth, clusters, 1) == 2  # on an object point: that object
    assert target_of(truth, clusters, 0) == 2  # a table point in cluster 0: the object most of it lies on
    assert target_of(truth, clusters, 5) == -1  # a cluster of table points only: no object
    assert make_pose(np.eye(3), np.zeros(3)).shape == (4, 4)
