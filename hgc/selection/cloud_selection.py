"""The evaluation's selection on one cloud outside the simulator: what ``hgc predict`` ranks.

``flows.evaluate`` sends MuJoCo the grasps of :func:`hgc.selection.methods.hgc_method_from_config`:
candidates (HGC-Net, the cloud sampler or both) -> ranker (the grasp evaluator's P(lift) or
HGC-Net's score) -> the cloud checks (pre-grasp, sweep) -> the best ``selection.per_object``
of every object. :func:`select_on_cloud` runs the same steps with the same settings on a
cloud a robot saw, where an object is a cluster (``hgc.perception.segmentation``) or a label of
a given segmentation, and keeps what the checks found, so a caller can list the grasps that
pass apart from those refused.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hgc.grasps.grasp_set import GraspSet
from hgc.hand import Hand
from hgc.selection.methods import check_per_object, hgc_method_from_config
from hgc.selection.top_k import pick_per_object


@dataclass(frozen=True)
class CloudView:
    """What a selection sees of a view (the fields of ``hgc.io.SceneView`` it reads).

    points: (N, 3) float32 m, table frame. object_index: (N,) int, the object (cluster) of each
    point, -1 = table or none. camera_pose: (4, 4) float camera -> table. view_id: names the
    view (seeds the cloud sampler's draw).
    """

    points: np.ndarray
    object_index: np.ndarray
    camera_pose: np.ndarray
    view_id: str = "cloud"


@dataclass(frozen=True)
class Selection:
    """The selection on one cloud.

    candidates: every ranked candidate, best first. picks: (object, row into ``candidates``)
    of the grasps that passed the checks, the best ``selection.per_object`` per object, in rank
    order. failed: row -> the check a checked candidate failed ("pregrasp" or "sweep").
    """

    candidates: GraspSet
    picks: list[tuple[int, int]]
    failed: dict[int, str]

    @property
    def passed(self) -> GraspSet:
        """The picked grasps, in rank order."""
        return self.candidates.select(np.array([k for _, k in self.picks], dtype=int))

    @property
    def refused(self) -> GraspSet:
        """The candidates a check refused, in rank order."""
        return self.candidates.select(np.array(sorted(self.failed), dtype=int))


def select_on_cloud(view: CloudView, predictor, scorer, hand: Hand, cfg,
                    obstacles: np.ndarray | None = None) -> Selection:
    """The evaluation's selection (``cfg.selection``; the cloud sampler from ``cfg.grasps``,
    ``cfg.scenes`` and ``cfg.run.seed``) on ``view``.

    Args: predictor: a ``GraspPredictor`` with the selection's decoding
        (``hgc.selection.methods.evaluation_predictor``; None with ``selection.candidates`` sampler).
        scorer: the grasp evaluator (``evaluation_scorer``) when ``selection.ranker`` is evaluator.
        obstacles: (M, 3) m, table frame, more points the hand must not hold in the cloud checks
            (what the camera saw outside the workspace: a wall, a robot), never proposed on
            nor scored; None: the view's cloud alone (the evaluation).
    """
    sel = cfg.selection
    candidates = hgc_method_from_config(predictor, hand, cfg, scorer, checked=False)(view)
    labels = np.asarray(view.object_index)
    if not sel.pregrasp_check:
        return Selection(candidates, pick_per_object(candidates, labels, sel.per_object), {})
    points = np.asarray(view.points, dtype=float)
    if obstacles is not None and len(obstacles):  # after the view's points: the grasps' indices keep their meaning
        points = np.vstack([points, np.asarray(obstacles, dtype=float)])
        labels = np.r_[labels, np.full(len(obstacles), -1, dtype=labels.dtype)]
    picks, failed = check_per_object(hand, candidates, points, labels, sel.per_object, sel.pregrasp_clearance,
                                     sel.sweep_check, sel.sweep_clearance)
    return Selection(candidates, picks, failed)
