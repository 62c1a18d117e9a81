"""Candidate figures from a grasps file: a hand-counted case."""

import numpy as np
import pytest

from hgc.eval.candidate_quality import candidate_figures


def test_figures_of_a_hand_counted_file():
    # pair A: ranks lift F, T, T; pair B: F, F, F; pair C: T. Ten pairs in the views, three with candidates.
    grasps = {"view_id": np.array(["v0", "v0", "v0", "v0", "v0", "v0", "v1"]),
              "object_index": np.array([0, 0, 0, 1, 1, 1, 0]),
              "success": np.array([False, True, True, False, False, False, True]),
              "type": np.array([0, 2, 2, 1, 1, 1, 4])}
    f = candidate_figures(grasps, pairs_total=10, top=2, type_names=["a", "b", "c", "d", "e"])
    assert f["candidates"] == 7 and f["lift_rate"] == pytest.approx(3 / 7)
    assert f["pairs_with_candidate"] == 3 and f["pairs_with_candidate_share"] == pytest.approx(0.3)
    # as ranked: A sends F, T; B sends F, F; C sends T -> 2 of 5, pairs done A and C
    assert f["ranked_sr"] == pytest.approx(2 / 5) and f["ranked_cr"] == pytest.approx(2 / 10)
    # perfect: A sends T, T; B F, F; C T -> 3 of 5
    assert f["perfect_sr"] == pytest.approx(3 / 5) and f["perfect_cr"] == pytest.approx(2 / 10)
    assert f["ranked_over_perfect"] == pytest.approx(2 / 3)
    assert f["per_rank"] == {0: pytest.approx(1 / 3), 1: pytest.approx(1 / 2), 2: pytest.approx(1 / 2)}
    assert f["per_type"]["c"]["lift_rate"] == 1.0 and f["per_type"]["d"]["lift_rate"] is None
    lo, hi = f["lift_rate_ci95"]
    assert lo < 3 / 7 < hi
