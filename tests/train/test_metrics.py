"""Validation metrics: AP against a slow reference, and the pose error measures."""

import numpy as np

from hgc.geometry import random_rotation
from hgc.train.metrics import average_precision, average_precision_reference, graspable_metrics, pose_errors


def test_average_precision_matches_reference_with_ties():
    rng = np.random.default_rng(0)
    for _ in range(20):
        s = np.round(rng.uniform(size=200), 1)  # many ties
        y = rng.uniform(size=200) < 0.2
        assert np.isclose(average_precision(s, y), average_precision_reference(s, y))


def test_average_precision_extremes():
    y = np.r_[np.ones(10, bool), np.zeros(90, bool)]
    assert np.isclose(average_precision(np.r_[np.ones(10), np.zeros(90)], y), 1.0)
    assert np.isnan(average_precision(np.ones(5), np.zeros(5, bool)))
    rng = np.random.default_rng(1)
    y = rng.uniform(size=20000) < 0.1
    assert abs(average_precision(rng.uniform(size=20000), y) - y.mean()) < 0.02  # chance level = positive rate


def test_graspable_metrics_per_type():
    scores = np.array([[0.9, 0.1], [0.8, 0.2], [0.2, 0.7], [0.1, 0.4]]).repeat(1, 0)
    scores = np.c_[scores, np.zeros((4, 3))]
    labels = np.zeros((4, 5), bool)
    labels[[0, 2], 0] = True
    labels[2, 1] = True
    m = graspable_metrics(scores, labels, ["a", "b", "c", "d", "e"])
    assert np.isclose(m["precision/a"], 0.5) and np.isclose(m["recall/a"], 0.5)
    assert np.isclose(m["ap/b"], 1.0) and np.isnan(m["ap/c"])
    assert np.isclose(m["ap/mean"], np.mean([m["ap/a"], m["ap/b"]]))


def test_pose_errors_zero_for_identical_and_known_for_turned():
    rng = np.random.default_rng(2)
    R = np.stack([random_rotation(rng) for _ in range(10)])
    e = pose_errors(R, R, np.zeros(10), np.zeros(10), np.zeros((10, 20)), np.zeros((10, 20)))
    assert e["approach_error_deg"] < 1e-4 and e["rotation_error_deg"] < 1e-4 and e["joint_mae_rad"] == 0
    c, s = np.cos(0.3), np.sin(0.3)
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    e = pose_errors(R @ Rz, R, np.full(10, 0.01), np.zeros(10), None, np.zeros((10, 20)))
    assert abs(e["approach_error_deg"]) < 1e-4  # a turn about the approach keeps it
    assert np.isclose(e["rotation_error_deg"], np.degrees(0.3)) and np.isclose(e["depth_error_mm"], 10)
    assert "joint_mae_rad" not in e


def test_pose_errors_by_elevation_band_split_where_the_labels_lie():
    from hgc.grasps.encoding import rotation_from_angles

    el = np.deg2rad(np.array([5.0, 10.0, 20.0, 45.0, 80.0, 90.0]))
    R = rotation_from_angles(np.linspace(0, 5, 6), el, np.zeros(6))
    c, s = np.cos(0.2), np.sin(0.2)
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    pred = R.copy()
    pred[:2] = R[:2] @ Rz  # only the two near-top-down labels are predicted wrong
    e = pose_errors(pred, R, np.zeros(6), np.zeros(6), None, np.zeros((6, 20)))
    assert np.isclose(e["rotation_error_deg/el_00_15"], np.degrees(0.2))
    assert e["rotation_error_deg/el_15_30"] < 1e-4 and e["rotation_error_deg/el_60_90"] < 1e-4
    assert np.isclose(e["positives_share/el_00_15"], 2 / 6) and np.isclose(e["positives_share/el_60_90"], 2 / 6)
    assert np.isclose(e["rotation_error_deg"], np.degrees(0.2) * 2 / 6)


def test_roc_auc_matches_pairwise_reference_with_ties():
    from hgc.train.metrics import roc_auc, roc_auc_reference

    rng = np.random.default_rng(3)
    for _ in range(10):
        s = np.round(rng.uniform(size=300), 1)
        y = rng.uniform(size=300) < 0.3
        assert np.isclose(roc_auc(s, y), roc_auc_reference(s, y))
    y = np.r_[np.ones(5, bool), np.zeros(5, bool)]
    assert roc_auc(np.r_[np.ones(5), np.zeros(5)], y) == 1.0 and roc_auc(np.r_[np.zeros(5), np.ones(5)], y) == 0.0
    assert np.isnan(roc_auc(np.ones(4), np.ones(4, bool)))


def test_calibration_of_calibrated_and_overconfident_probabilities():
    from hgc.train.metrics import calibration

    rng = np.random.default_rng(4)
    p = rng.uniform(size=50000)
    y = rng.uniform(size=50000) < p  # outcomes drawn at the stated probability
    good = calibration(p, y)
    assert good["ece"] < 0.01 and sum(good["count"]) == 50000
    bad = calibration(np.full(50000, 0.9), rng.uniform(size=50000) < 0.3)  # says 90%, lifts 30%
    assert abs(bad["ece"] - 0.6) < 0.02 and abs(bad["brier"] - (0.3 * 0.01 + 0.7 * 0.81)) < 0.01
    assert np.isnan(bad["rate"][0]) and bad["count"][9] == 50000


def test_top_k_precision_takes_the_best_k_of_each_group():
    from hgc.train.metrics import top_k_precision

    scores = np.array([0.9, 0.8, 0.1, 0.7, 0.6, 0.5, 0.95])
    labels = np.array([True, False, True, False, False, True, True])
    groups = np.array(["a", "a", "a", "b", "b", "b", "c"])
    # a: 0.9 (T), 0.8 (F); b: 0.7 (F), 0.6 (F); c: 0.95 (T) -> 2 of 5
    assert np.isclose(top_k_precision(scores, labels, groups, 2), 2 / 5)
    assert np.isclose(top_k_precision(scores, labels, groups, 1), 2 / 3)
